"""The reward of the ``nonlinear`` fidelity from one short run-up (frbenv.evaluation.objective)."""
from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from frbenv.model.design import Design

__all__ = ["runup_reward"]


def runup_reward(point: Design, s, start_rpm: float, stop_rpm: float, unbalance_scale: float, *,
                 amplitude_ref_m: float, pressure_torque: bool) -> dict:
    """Run-up metrics and value of the ``nonlinear`` fidelity (frbenv.evaluation.objective docstring):
    ``s`` the NonlinearSettings, speeds in rpm, ``amplitude_ref_m`` in m; ``value`` None on contact."""
    from frbenv.signal.envelope import quasi_static
    from frbenv.signal.orbit import orbit_size
    from frbenv.signal.series import UM_TO_M
    from frbenv.signal.waterfall import waterfall
    from frbenv.nonlinear.runup import SimulationError, SolverSettings, simulate
    out: dict[str, Any] = {"start_rpm": start_rpm, "stop_rpm": stop_rpm, "duration_s": s.duration_s,
                           "unbalance_scale": unbalance_scale, "contact": None, "diverged": None}
    try:
        solver, model_options = SolverSettings.split(s.runup)    # solver keys -> SolverSettings
        r = simulate(point, start_rpm, stop_rpm, s.duration_s, unbalance_scale=unbalance_scale,
                     solver=solver, pressure_torque=pressure_torque, **model_options)
        failure = r.failure()        # a numerical stop (simulate returns it, it does not raise)
        if failure is not None:
            raise failure
    except SimulationError as exc:
        out.update(value=None, diverged=str(exc), contact={
            "t_s": exc.t_s, "speed_rpm": exc.speed_rpm, "bearing": exc.bearing, "film": exc.film,
            "eccentricity": exc.eccentricity})
        return out
    out["max_eccentricity"] = r.max_eccentricity
    out["runup_wall_s"] = float(r.wall_s)
    if r.contact is not None:
        out.update(value=None, contact=dataclasses.asdict(r.contact))
        return out
    k = int(len(r.t_s) * s.settle_fraction)
    t, speed = r.t_s[k:], r.speed_rpm[k:]
    z = r.displacement(s.station, "x")[k:] + 1j * r.displacement(s.station, "y")[k:]
    amplitude_m = orbit_size(z - quasi_static(t, speed, z))     # the one orbit size, about the drifting centre
    wf = waterfall(t, speed, z)
    e_sub = e_all = 0.0
    peak_f, peak_a = 0.0, -1.0
    for j in range(wf.n_segments):
        f_rot = float(wf.speed_hz[j])
        lo, sub, top = s.floor_ratio * f_rot, s.subsync_max_ratio * f_rot, wf.max_frequency_hz
        e_sub += wf.band_amplitude_um(j, lo, sub) ** 2 + wf.band_amplitude_um(j, -sub, -lo) ** 2
        e_all += wf.band_amplitude_um(j, lo, top) ** 2 + wf.band_amplitude_um(j, -top, -lo) ** 2
        sel = (np.abs(wf.frequency_hz) > lo) & (np.abs(wf.frequency_hz) <= sub)
        if sel.any():
            i = int(np.argmax(np.where(sel, wf.amplitude_um[j], -1.0)))
            if wf.amplitude_um[j, i] > peak_a:
                peak_f, peak_a = float(wf.frequency_hz[i]), float(wf.amplitude_um[j, i])
    share = e_sub / e_all if e_all > 0 else 0.0
    out.update(amplitude_pp_m=amplitude_m, subsync_share=float(share),
               subsync_peak_frequency_hz=peak_f, subsync_peak_amplitude_m=max(peak_a, 0.0) * UM_TO_M,
               value=-amplitude_m / amplitude_ref_m - s.subsync_weight * float(share))
    return out
