"""One run-up prepared and finished: validated arguments → packed model, equilibrium start state,
tolerances per state component and output grid (`_setup`); the kernels' output rows → a
`RunUp` (`_finish`). Shared by `frbenv.nonlinear.runup.simulate`
and `frbenv.nonlinear.lsoda.solve_ivp_runup`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from frbenv.model.checks import real
from frbenv.model.design import Design, LinearBearing, is_semi_floating
from frbenv.model.errors import InputError, InputTypeError
from frbenv.model.units import RAD_S_TO_RPM, RPM_TO_RAD_S
from frbenv.nonlinear import layout as lay
from frbenv.nonlinear.bearing_options import ThermalTable, check_semi_floating, thermal_table
from frbenv.nonlinear.modal_basis import modal_basis
from frbenv.nonlinear.equilibrium import static_equilibrium
from frbenv.nonlinear.model import FdmOptions, _Model, _pack, _perturbation, _profile, _rows, _speed_angle
from frbenv.nonlinear.result import FILMS, Contact, RunUp
from frbenv.nonlinear.rhs_kernels import speed_at
from frbenv.nonlinear.settings import JOURNAL_STIFF_1_S, SolverSettings
from frbenv.nonlinear.stepper_kernels import project
from frbenv.nonlinear.tableaux import METHODS, Tableau
from frbenv.rotor import assemble, static_deflection


@dataclass
class _Run:
    """Everything a solver needs for one run (built by _setup)."""

    design: Design
    model: _Model
    tab: Tableau
    tp: np.ndarray
    wp: np.ndarray
    php: np.ndarray
    kind: str
    y0: np.ndarray
    y_eq: np.ndarray
    atol_v: np.ndarray
    t_out: np.ndarray
    out: np.ndarray
    dt_out: float
    w_top: float
    w_start: float
    duration_s: float
    solver: SolverSettings
    contact_limit: float
    settings: dict
    thermal: ThermalTable | None = None     # thermal bearings' viscosities along the speed (bearing_options)
    equilibrium: object = None              # rpm -> the model's static equilibrium there (kernel state)


def _setup(design, start_rpm, stop_rpm, duration_s, *, solver, profile, unbalance_scale,
           contact_limit, ring_speed, n_modes, cutoff_hz, static_correction, perturbation, seed,
           gravity_m_s2, film_model, fdm_grid, fdm_cavitation, pressure_torque=True) -> _Run:
    """Validate the arguments, build the model, its equilibrium, tolerances and output grid."""
    if not isinstance(design, Design):
        raise InputTypeError(f"design must be a frbenv Design, got {type(design).__name__}")
    if not isinstance(solver, SolverSettings):
        raise InputTypeError(f"solver must be a SolverSettings, got {type(solver).__name__}")
    start_rpm = real(start_rpm, "start_rpm", low=0.0, low_open=True)
    stop_rpm = real(stop_rpm, "stop_rpm", low=0.0, low_open=True)
    duration_s = real(duration_s, "duration_s", low=0.0, low_open=True)
    unbalance_scale = real(unbalance_scale, "unbalance_scale", low=0.0)
    gravity_m_s2 = real(gravity_m_s2, "gravity_m_s2", low=0.0)
    contact_limit = real(contact_limit, "contact_limit", low=0.0, low_open=True)
    rtol, atol, samples_per_rev = solver.rtol, solver.atol, solver.samples_per_rev
    from frbenv.films.short import EPS_MAX
    if not contact_limit <= EPS_MAX:
        raise InputError(f"contact_limit must be in (0, {EPS_MAX}] (the film kernels clamp there), "
                         f"got {contact_limit!r}")
    tab = METHODS[solver.method]
    n_frb = len(design.floating_ring_bearings)
    if type(pressure_torque).__name__ not in ("bool", "bool_"):
        raise InputTypeError(f"pressure_torque must be a bool, got {type(pressure_torque).__name__} "
                             f"{pressure_torque!r}")
    pressure_torque = bool(pressure_torque)
    if film_model not in (None, "short", "fdm"):
        raise InputError(f"film_model must be None, 'short' or 'fdm', got {film_model!r}")
    film_models = tuple(film_model or getattr(b, "film_model", "short")
                        for b in design.floating_ring_bearings)
    for b, kind in zip(design.floating_ring_bearings, film_models):
        if kind not in ("short", "fdm"):
            raise InputError(f"bearing {b.name!r}: film_model must be 'short' or 'fdm', got {kind!r}")
    check_semi_floating(design, film_models)
    fdm_opts = None
    if "fdm" in film_models:
        from frbenv.films.fdm import CAVITATION_MODELS
        if fdm_cavitation not in CAVITATION_MODELS:
            raise InputError(f"fdm_cavitation must be one of {sorted(CAVITATION_MODELS)}, "
                             f"got {fdm_cavitation!r}")
        fdm_opts = FdmOptions(grid=tuple(int(v) for v in fdm_grid), cavitation=fdm_cavitation,
                              jacobian=solver.fdm_jacobian)
        if not pressure_torque:
            raise InputError("pressure_torque=False is a switch of the short-bearing ring torque; fdm "
                             "films take the ring torque from their friction torques (use "
                             "film_model='short', or ring_speed= a fixed ratio)")
    if isinstance(ring_speed, str):
        if ring_speed != "torque":
            raise InputError(f"ring_speed must be 'torque', a ratio in (0, 1] or one ratio per "
                             f"floating ring bearing, got {ring_speed!r}")
        ring_ratio = None
    else:
        values = list(ring_speed) if np.ndim(ring_speed) else [ring_speed] * n_frb
        if len(values) != n_frb:
            raise InputError(f"ring_speed: {len(values)} ratios given for {n_frb} floating ring bearings")
        ring_ratio = tuple(real(v, "ring_speed", low=0.0, low_open=True) for v in values)
        if not all(v <= 1.0 for v in ring_ratio):
            raise InputError(f"ring_speed ratios must be in (0, 1], got {ring_speed!r}")
        # a semi-floating ring does not spin whatever ratio is given for it
        ring_ratio = tuple(0.0 if is_semi_floating(b) else v for b, v in zip(design.floating_ring_bearings, ring_ratio))
    if not design.floating_ring_bearings and not any(isinstance(b, LinearBearing) for b in design.bearings):
        raise InputError(f"design {design.name!r} has no bearings to carry the rotor")
    if design.floating_ring_bearings and design.oil is None:
        raise InputError(f"design {design.name!r}: floating ring bearings need an [oil] table")

    tp, wp, php, kind = _profile(start_rpm, stop_rpm, duration_s, profile)
    w_top = float(wp.max())
    w_start = float(speed_at(0.0, tp, wp, php)[0])
    # output grid and its memory, before any work
    dt_out = 2 * math.pi / (samples_per_rev * w_top)
    n_out = int(math.floor(duration_s / dt_out + 1e-9)) + 1
    per_sample = 8 * (4 + 2 * len(design.stations) + 8 * n_frb)      # result arrays per sample
    need = n_out * per_sample * 2 + n_out * 8 * (30 + 3 * n_frb)     # + the modal rows (≈ 30 modes)
    if need > solver.max_output_bytes:
        raise InputError(
            f"the run-up would write {n_out:.4g} output samples ({duration_s:g} s at "
            f"{1 / dt_out:.4g} Hz: {samples_per_rev:g} per rev at {w_top * RAD_S_TO_RPM:.6g} rpm), "
            f"about {need / 1e9:.3g} GB of output arrays, above the budget of "
            f"{solver.max_output_bytes / 1e9:.3g} GB (SolverSettings.max_output_bytes); shorten "
            f"duration_s, lower samples_per_rev or raise the budget")

    rotor = assemble(design)
    if n_modes is None and cutoff_hz is None:
        cutoff_hz = 3.0 * max(design.max_speed_rpm * RPM_TO_RAD_S, w_top) / (2 * math.pi)
    corr = ()
    if static_correction:
        corr = [b.node for b in design.bearings] + [u.node for u in design.unbalance]
    basis = modal_basis(rotor, n_modes=n_modes, cutoff_hz=cutoff_hz, correction_nodes=corr)
    model = _pack(design, basis, rotor, unbalance_scale=unbalance_scale, ring_ratio=ring_ratio,
                  implicit_modes=solver.implicit_modes, gravity_m_s2=gravity_m_s2,
                  film_models=film_models, fdm_options=fdm_opts, pressure_torque=pressure_torque)
    nm, nr, n = model.nm, model.nr, model.n_state
    thermal = thermal_table(design, wp * RAD_S_TO_RPM, gravity_m_s2, pressure_torque)
    if thermal is not None:                 # the start viscosities; runup.simulate updates them per segment
        thermal.apply(model.bpar, w_start * RAD_S_TO_RPM)

    static = []                             # the guess's static deflection, the same at every speed

    def equilibrium(rpm):
        if not static:
            static.append(static_deflection(design, model.rotor))
        return static_equilibrium(model, design, rpm, ring_ratio, film_models, fdm_opts, pressure_torque,
                                  static[0])

    y = _start_state(equilibrium, model, design, w_start * RAD_S_TO_RPM, w_top * RAD_S_TO_RPM,
                     contact_limit)
    y_eq = y.copy()
    lam_j = _journal_film_eigenvalue(model, y_eq, w_start)
    jimp = _implicit_journals(solver, lam_j, film_models)
    model.ipar[lay.P_IMPLICIT_JOURNALS] = int(jimp)
    if perturbation is not None:
        y = y + _perturbation(model, perturbation, seed)

    # tolerances per component
    trans = np.r_[0:rotor.n_dof:4, 1:rotor.n_dof:4]
    phimax = np.abs(basis.phi[trans]).max(axis=0)
    atol_v = np.empty(n)
    atol_v[:nm] = atol / phimax
    atol_v[nm:2 * nm] = atol * w_top / phimax
    ci_min = min([b.inner_clearance_m for b in model.frbs] or [1.0])
    for k in range(nr):
        j = 2 * nm + 4 * k
        atol_v[j:j + 2] = atol
        atol_v[j + 2:j + 4] = atol * w_top
        atol_v[2 * nm + 4 * nr + k] = atol * w_top / ci_min

    # output grid
    t_out = np.minimum(np.arange(n_out) * dt_out, duration_s)
    nrow = nm + 3 * nr
    out = np.zeros((n_out, nrow))
    out[0, :nm] = y[:nm]
    for k in range(nr):
        out[0, nm + 2 * k:nm + 2 * k + 2] = y[2 * nm + 4 * k:2 * nm + 4 * k + 2]
        out[0, nm + 2 * nr + k] = y[2 * nm + 4 * nr + k]

    settings = {"design": design.name, "design_hash": design.hash, "start_rpm": start_rpm,
                "stop_rpm": stop_rpm, "duration_s": duration_s, "profile": kind,
                "unbalance_scale": unbalance_scale, "rtol": rtol, "atol_m": atol,
                "samples_per_rev": samples_per_rev, "sample_rate_hz": 1.0 / dt_out,
                "contact_limit": contact_limit, "pressure_torque": pressure_torque,
                "ring_speed": "torque" if ring_ratio is None else list(ring_ratio),
                "n_modes": nm, "cutoff_hz": cutoff_hz, "static_correction": bool(static_correction),
                "max_mode_hz": float(basis.frequency_hz.max()),
                "method": tab.name, "implicit_modes": solver.implicit_modes,
                "implicit_journals": jimp, "journal_film_eigenvalue_1_s": lam_j,
                "fixed_step_s": solver.fixed_step_s,
                "perturbation": None if perturbation is None else
                ("random %g" % perturbation if np.isscalar(perturbation) else "given"),
                "seed": seed, "gravity_m_s2": gravity_m_s2,
                "start_ring_speed_ratio": [float(y_eq[2 * nm + 4 * nr + k] / w_start) for k in range(nr)],
                "film_models": list(film_models),
                "thermal": "off" if thermal is None else thermal.settings(),
                "bearing_types": [b.type for b in design.floating_ring_bearings]}
    if fdm_opts is not None:
        settings.update(fdm_grid=list(fdm_opts.grid), fdm_cavitation=fdm_opts.cavitation,
                        fdm_jacobian=fdm_opts.jacobian)
    return _Run(design=design, model=model, tab=tab, tp=tp, wp=wp, php=php, kind=kind, y0=y,
                y_eq=y_eq, atol_v=atol_v, t_out=t_out, out=out, dt_out=dt_out, w_top=w_top,
                w_start=w_start, duration_s=duration_s, solver=solver, contact_limit=contact_limit,
                settings=settings, thermal=thermal, equilibrium=equilibrium)


def _finish(S: _Run, out: np.ndarray, peak: np.ndarray, contact: Contact | None, stats: dict,
            t_wall: float, first: int = 0, **stop) -> RunUp:
    """RunUp from the interpolated rows [η, ring x, y, ring spin] at S.t_out[first:first + len(out)]
    (``stop``: the RunUp's stop_reason, stop_info, checkpoint)."""
    model, design, basis = S.model, S.design, S.model.basis
    nm, nr = model.nm, model.nr
    names = tuple(b.name for b in model.frbs)
    if contact is not None:
        i = names.index(contact.bearing)
        f = FILMS.index(contact.film)
        peak[i, f] = max(peak[i, f], contact.eccentricity)
    m = len(out)
    t_s = S.t_out[first:first + m]
    out = np.ascontiguousarray(out)
    omega, angle = _speed_angle(t_s, S.tp, S.wp, S.php)
    stations = tuple(design.stations.items())
    st_rows = np.array([_rows(basis.phi, node) for _, node in stations]).reshape(-1, nm)
    station_xy = np.empty((m, 2 * len(stations)))
    project(out, np.ascontiguousarray(st_rows), nm, station_xy)
    station_xy = station_xy.reshape(m, len(stations), 2)
    jr = np.array([_rows(basis.phi, b.node) for b in model.frbs]).reshape(-1, nm)
    journal = np.empty((m, 2 * nr))
    project(out, np.ascontiguousarray(jr), nm, journal)
    journal = journal.reshape(m, nr, 2)
    ring = out[:, nm:nm + 2 * nr].reshape(m, nr, 2)
    ratio = out[:, nm + 2 * nr:] / omega[:, None]
    ci = np.array([b.inner_clearance_m for b in model.frbs])
    co = np.array([b.outer_clearance_m for b in model.frbs])
    ecc = np.stack([np.linalg.norm(journal - ring, axis=2) / ci,
                    np.linalg.norm(ring, axis=2) / co], axis=2) if nr else np.zeros((m, 0, 2))
    settings = dict(S.settings)
    settings.update(stats)
    return RunUp(t_s=t_s, speed_rpm=omega * RAD_S_TO_RPM,
                 station_names=tuple(k for k, _ in stations), station_nodes=tuple(v for _, v in stations),
                 station_xy_m=station_xy, bearing_names=names, journal_xy_m=journal, ring_xy_m=ring,
                 ring_speed_ratio=ratio, eccentricity=ecc, contact=contact, settings=settings,
                 wall_s=time.perf_counter() - t_wall, angle_rad=angle, peak_eccentricity=peak, **stop)


def _journal_film_eigenvalue(model, y, omega) -> float:
    """λ_J, 1/s: the largest max |eig(Φ_J Φ_Jᵀ C_inner)| over the bearings at state y and speed
    omega (rad/s) — the rate of a journal moving on its inner-film damping with its modal mass
    (SolverSettings.implicit_journals); 0 without floating rings."""
    from frbenv.films.short import short_bearing_force_jacobian
    nm, nr = model.nm, model.nr
    out = 0.0
    for k in range(nr):
        bp = model.bpar[k]
        q = model.phib[k] @ y[:nm]
        p = y[2 * nm + 4 * k:2 * nm + 4 * k + 2]
        omr = bp[lay.B_RATIO] * omega if model.ipar[lay.P_FIXED_RATIO] else y[2 * nm + 4 * nr + k]
        d = short_bearing_force_jacobian(q[0] - p[0], q[1] - p[1], 0.0, 0.0, omega, omr, bp[lay.B_MU_I],
                                         bp[lay.B_R_I], bp[lay.B_L_I], bp[lay.B_C_I])
        c = -np.array(d[lay.D_VXX:lay.D_VYY + 1]).reshape(2, 2)
        out = max(out, float(np.abs(np.linalg.eigvals(model.phib[k] @ model.phib[k].T @ c)).max()))
    return out


def _implicit_journals(solver: SolverSettings, lam_j: float, film_models) -> bool:
    """Whether the journals are implicit (SolverSettings.implicit_journals)."""
    choice = solver.implicit_journals
    if choice == "auto":
        return bool(lam_j > JOURNAL_STIFF_1_S and solver.implicit_modes and film_models
                    and all(k == "short" for k in film_models))
    if choice and not solver.implicit_modes:
        raise InputError("implicit_journals=True needs implicit_modes=True (the journals join the "
                         "implicit modal rows)")
    if choice and (not film_models or any(k != "short" for k in film_models)):
        raise InputError("implicit_journals=True needs short-bearing films on every floating ring "
                         f"bearing (film models: {list(film_models) or 'no floating rings'})")
    return bool(choice)


def _eccentricity(model, y) -> float:
    """Largest film eccentricity ratio of state y."""
    nm = model.nm
    e = 0.0
    for k, b in enumerate(model.frbs):
        j = 2 * nm + 4 * k
        journal = model.phib[k] @ y[:nm]
        ring = y[j:j + 2]
        e = max(e, float(np.hypot(*(journal - ring))) / b.inner_clearance_m,
                float(np.hypot(*ring)) / b.outer_clearance_m)
    return e


def _start_state(equilibrium, model, design, start_rpm, top_rpm, contact_limit) -> np.ndarray:
    """The static equilibrium at ``start_rpm``; refused (InputError, with the lowest workable start
    speed found by bisection) when a film of it is at or beyond the contact limit."""
    from frbenv.model.errors import ConvergenceError

    def ecc(rpm):
        try:
            return _eccentricity(model, equilibrium(rpm))
        except (ConvergenceError, np.linalg.LinAlgError):
            return math.inf

    failed = None
    try:
        y = equilibrium(start_rpm)
        e = _eccentricity(model, y)
    except ConvergenceError as exc:
        y, e, failed = None, math.inf, exc
    if e < contact_limit:
        return y
    hi = max(top_rpm, design.max_speed_rpm)
    if ecc(hi) >= contact_limit:
        if failed is not None:
            raise failed
        raise InputError(f"start speed {start_rpm:g} rpm: the static equilibrium has a film at "
                         f"eccentricity {e:.4g} ≥ contact_limit {contact_limit:g}, and no start speed up "
                         f"to {hi:g} rpm keeps the films below it")
    lo = start_rpm
    for _ in range(40):               # geometric bisection to 1 %
        if hi <= 1.01 * lo:
            break
        mid = math.sqrt(lo * hi)
        if ecc(mid) < contact_limit:
            hi = mid
        else:
            lo = mid
    why = (f"no static equilibrium ({failed})" if failed is not None else
           f"the static equilibrium puts a film at eccentricity {e:.4g}, at or beyond contact_limit "
           f"{contact_limit:g} (the run would start in contact)")
    raise InputError(f"start speed {start_rpm:g} rpm: {why}; the lowest workable start speed is about {math.ceil(hi):.0f} "
                     f"rpm (start_rpm / --start-rpm)")
