"""The ``runup`` fidelity's metric, defined once: its settings (`RunupSettings`), its compute
function (`runup_reward`), its value (`runup_value`) and its store key
(`runup_reward_key`, with `RUNUP_REWARD_VERSION`). The formula is in the
frbenv.evaluation.objective docstring."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from frbenv.evaluation.spaces import _finite, settings_from_any
from frbenv.model.design import Design

__all__ = ["RUNUP_REWARD_VERSION", "RunupSettings", "runup_reward", "runup_reward_key", "runup_value"]

#: version of the run-up reward's metrics in the store (its key's ``source``): change it whenever
#: their numbers or layout change, and the store recomputes every entry under the new key
RUNUP_REWARD_VERSION = "frbenv.envs/1"


@dataclass(frozen=True)
class RunupSettings:
    """The run-up behind the ``runup`` fidelity and its reward (frbenv.evaluation.objective docstring).

    The cost of the default 0.3 s run-up over the top 10 % of the speed: benchmarks/RESULTS.md,
    section "Costs and accuracies that docstrings quoted" (and benchmarks/bench_env.py).

    Parameters
    ----------
    duration_s : float
        Simulated time, s.
    band_fraction : float
        The run-up goes from (1 − band_fraction) × the top speed to the top speed.
    settle_fraction : float
        First part of the record left out of the reward.
    station : str
        Where the orbit size A is measured.
    amplitude_ref_m : float, optional
        The orbit size that scores −1, m (None: 2 (c_i + c_o) of the first FRB, nominal design).
    subsync_weight : float
        Weight of the sub-synchronous energy share S.
    subsync_max_ratio, floor_ratio : float
        S counts floor_ratio · f_rot < |f| ≤ subsync_max_ratio · f_rot (below the floor: drift).
    contact_penalty : float
        Raw reward of a contact or a numerical stop.
    runup : mapping
        Further keyword arguments of `frbenv.nonlinear.runup.simulate` (e.g. ``{"rtol": 1e-5}``,
        ``{"contact_limit": 0.95}``).
    """

    duration_s: float = 0.3
    band_fraction: float = 0.1        # run-up from (1 − band_fraction) × top speed to the top speed
    settle_fraction: float = 1.0 / 3.0   # first part of the record left out of the reward
    station: str = "compressor_nose"
    amplitude_ref_m: float | None = None  # None: 2 (c_i + c_o) of the first FRB, nominal design
    subsync_weight: float = 1.0
    subsync_max_ratio: float = 0.9     # sub-synchronous: |f| ≤ this × rotation frequency
    floor_ratio: float = 0.05          # |f| ≤ this × rotation frequency is drift, left out
    contact_penalty: float = -10.0
    runup: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        _finite("runup duration_s", self.duration_s)
        if not self.duration_s > 0:
            raise ValueError(f"runup duration_s must be > 0, got {self.duration_s!r}")
        for name, lo, hi in (("band_fraction", 0.0, 1.0), ("settle_fraction", 0.0, 1.0),
                             ("subsync_max_ratio", 0.0, 1.0), ("floor_ratio", 0.0, 1.0)):
            v = _finite(f"runup {name}", getattr(self, name))
            if not (lo <= v < hi):
                raise ValueError(f"runup {name} must be in [{lo:g}, {hi:g}), got {v!r}")
        if not self.floor_ratio < self.subsync_max_ratio:
            raise ValueError("runup floor_ratio must be < subsync_max_ratio")
        if self.amplitude_ref_m is not None and not _finite("runup amplitude_ref_m", self.amplitude_ref_m) > 0:
            raise ValueError(f"runup amplitude_ref_m must be > 0, got {self.amplitude_ref_m!r}")
        _finite("runup subsync_weight", self.subsync_weight)
        _finite("runup contact_penalty", self.contact_penalty)
        if not isinstance(self.station, (str, int)) or isinstance(self.station, bool):
            raise TypeError(f"runup station must be a station name or node, got {self.station!r}")
        if not isinstance(self.runup, Mapping):
            raise TypeError(f"runup settings' runup must be a mapping of simulate() keyword arguments, got {self.runup!r}")
        reserved = {"start_rpm", "stop_rpm", "duration_s", "unbalance_scale", "design", "progress"} & set(self.runup)
        if reserved:
            raise ValueError(f"runup settings' runup must not set {sorted(reserved)} (the environment sets them)")

    @classmethod
    def from_any(cls, spec) -> "RunupSettings":
        return settings_from_any(cls, spec, "runup")

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["runup"] = dict(self.runup)
        return d


def runup_reward_key(point: Design, s: RunupSettings, start_rpm: float, stop_rpm: float, unbalance_scale: float,
                     *, amplitude_ref_m: float, pressure_torque: bool) -> tuple[dict, str, dict]:
    """``(design, fidelity, settings)`` of the store key of `runup_reward`.

    Every setting that changes its value and `RUNUP_REWARD_VERSION` (the store's fidelity column
    keeps its old name, "nonlinear", so stored entries stay found). Arguments as `runup_reward`'s.

    Returns
    -------
    (dict, str, dict)
        For `frbenv.infra.store.evaluation_key`.
    """
    return (point.to_dict(), "nonlinear",
            {"source": RUNUP_REWARD_VERSION, "kind": "runup_reward", "start_rpm": float(start_rpm),
             "stop_rpm": float(stop_rpm), "unbalance_scale": float(unbalance_scale),
             "amplitude_ref_m": float(amplitude_ref_m), **s.as_dict(),
             **({} if pressure_torque else {"pressure_torque": False})})


def runup_value(metrics: Mapping) -> float | None:
    """What an optimiser or environment is told of stored run-up reward metrics.

    Parameters
    ----------
    metrics : mapping
        As `runup_reward` returns them.

    Returns
    -------
    float or None
        ``value``; None when infeasible (a film contact or a numerical stop).
    """
    v = metrics.get("value")
    return None if v is None else float(v)


def runup_reward(point: Design, s: RunupSettings, start_rpm: float, stop_rpm: float, unbalance_scale: float, *,
                 amplitude_ref_m: float, pressure_torque: bool) -> dict:
    """Run-up metrics and value of the ``runup`` fidelity (`frbenv.evaluation.objective` docstring).

    Parameters
    ----------
    point : Design
        The design with its parameters applied.
    s : RunupSettings
    start_rpm, stop_rpm : float
        The run-up's speeds, rpm.
    unbalance_scale : float
        × the design's unbalance.
    amplitude_ref_m : float
        The orbit size that scores −1, m.
    pressure_torque : bool
        Pressure torques in the ring torque balance.

    Returns
    -------
    dict
        The run-up metrics and ``value`` (None on contact or a numerical stop).
    """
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
