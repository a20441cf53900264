"""Nonlinear transient run-up of a rotor on floating ring bearings.

Model (paper Eq. 6; conventions and DOF order in docs/architecture.md)
----------------------------------------------------------------------
* Shaft: the free–free FE rotor of `frbenv.rotor.assemble` (no bearing stiffness) in modal
  coordinates: the four rigid-body modes plus the free–free bending modes of each plane up to a
  cut-off (default 3× the design's top speed frequency; 18 modes on the baseline), mass-normalised,
  ``q = Φ η``. Equations ``η̈ + (C_m + Ω G_m) η̇ + (Λ + Ω̇ G_m) η = Φᵀ f`` with the gyroscopic
  matrix G of the rotor (the Ω̇ term from the disk angular momentum, docs/validation.md §6).
* Each floating ring: translations x, y (mass ``ring_mass``) between the inner film (shaft in the
  ring bore) and the outer film (ring in the housing), both the nonlinear short-bearing π-film of
  `frbenv.films.short.short_bearing_force` (``film_model="short"``) or the finite-difference
  Reynolds film of `frbenv.films.fdm_kernels.fdm_film` (``film_model="fdm"``: per bearing
  from the design, or for all by ``simulate(..., film_model=...)``; feeds and supply pressures
  from the bearing's ``feed``); its spin Ω_r from ``I_r Ω̇_r`` = inner-film bearing torque +
  outer-film journal torque (Couette + pressure terms, docs/validation.md §4; fdm: the FDM friction
  torques), or a fixed ratio Ω_r = λΩ (``ring_speed=λ``).
* Thermal rings (``thermal = "lumped"``): film viscosities quasi-static along the speed, updated
  between integration segments; semi-floating rings (``type = "semi_floating"``): ring spin held at
  0, outer film the π-film squeeze damper, start centred at rest
  (`bearing_options`, docs/thermal.md §7, docs/semi_floating.md).
* Loads: gravity (−y) on shaft and rings; the design's unbalance planes with the run-up term
  F = U (φ̇² cos(φ+φ₀) + φ̈ sin(φ+φ₀), φ̇² sin(φ+φ₀) − φ̈ cos(φ+φ₀)) (docs/validation.md §6), scaled by
  ``unbalance_scale``; linear bearings of the design as −K q − C q̇ at their node.
* Start: the static equilibrium of this model at the start speed (Newton on the modal coordinates,
  ring positions and ring speeds, from `frbenv.films.ring.ring_equilibrium` as initial guess;
  three or more floating ring bearings: by continuation in the weight, `equilibrium`).

Integrator and why
------------------
The rings translating on their films are stiff: linearised about the baseline equilibrium their
eigenvalues are about −1e6 to −1e7 1/s, so an explicit Runge–Kutta method is held to steps below
about 1 µs by stability alone. The stepper is the additive (IMEX) Runge–Kutta method
ARK5(4)8L[2]SA of Kennedy & Carpenter (2003, Appl. Numer. Math. 44) — ERK for the non-stiff part,
L-stable stiffly accurate ESDIRK (γ = 41/200) for the stiff part — with:

* implicit: each ring's translation (4 unknowns: Newton on the 2 ring positions, velocity
  eliminated, with the analytic film Jacobians — fdm films: forward differences of the FDM force
  once per step, see ``fdm_jacobian``; two rings solved separately since each couples
  only to its journal through the explicit stage value of the shaft), and the diagonal modal
  terms η̇, −ω_k² η_k − c_k η̇_k (closed form per mode), which removes the step limit of the
  highest kept free–free mode at low speed and makes the unreduced model (``n_modes="all"``)
  usable;
* explicit: gyroscopics, Ω̇ term, film forces on the shaft, unbalance, gravity, ring spin.

Error control: embedded 4th-order solution, RMS norm with weights atol_i + rtol |y_i| (atol in
metres of physical displacement, scaled per mode; velocities by the top speed), PI step
controller. Output: quintic Hermite interpolation (value, velocity and acceleration at both ends
of a step) at a fixed sample rate.

Measured on the baseline 10→220 krpm over 2 s (benchmarks/bench_runup.py): see the ``settings``
of a result for the step counts and benchmarks/RESULTS.md for the figures behind the choice;
the API in docs/runup.md.

Modules: this one (`simulate`), `settings` (`SolverSettings`),
`prepare` (arguments → model, start state, tolerances, output grid → result),
`model` (the design packed for the kernels, equilibrium),
`modal_basis`, `tableaux`,
`result` (`RunUp`), `lsoda` (the SciPy
cross-check) and the numba kernels `film_kernels`,
`rhs_kernels`, `stepper_kernels` (array layouts in
`layout`).
"""
from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from frbenv.model.design import Design
from frbenv.model.errors import SimulationError
from frbenv.model.units import GRAVITY_M_S2, RAD_S_TO_RPM
from frbenv.nonlinear import layout as lay
from frbenv.nonlinear.layout import Controls, Record
from frbenv.nonlinear.lsoda import solve_ivp_runup
from frbenv.nonlinear.modal_basis import ModalBasis, modal_basis
from frbenv.nonlinear.model import FDM_JACOBIANS, FdmOptions
from frbenv.nonlinear.prepare import _finish, _setup
from frbenv.nonlinear.result import FILMS, Contact, RunUp
from frbenv.nonlinear.rhs_kernels import derivs, speed_at
from frbenv.nonlinear.settings import DEFAULT_SOLVER, DEFAULT_UNBALANCE_SCALE, SolverSettings
from frbenv.nonlinear.stepper_kernels import advance, track_eccentricity
from frbenv.nonlinear.tableaux import ARK436, ARK548

__all__ = ["Contact", "RunUp", "SimulationError", "ModalBasis", "modal_basis", "simulate", "FdmOptions",
           "FDM_JACOBIANS", "SolverSettings", "solve_ivp_runup", "ARK548", "ARK436",
           "DEFAULT_UNBALANCE_SCALE"]

#: tolerance of the ring Newton solves, as a fraction of the ring position atol
NEWTON_TOL = 1e-3


def simulate(design: Design, start_rpm: float, stop_rpm: float, duration_s: float, *,
             profile: None | Callable[[float], float] | tuple = None,
             unbalance_scale: float = DEFAULT_UNBALANCE_SCALE, contact_limit: float = 0.98,
             ring_speed: str | float = "torque", n_modes: int | str | None = None,
             cutoff_hz: float | None = None, static_correction: bool = False,
             perturbation: None | float | tuple = None, seed: int | None = None,
             gravity_m_s2: float = GRAVITY_M_S2, film_model: str | None = None,
             fdm_grid: tuple[int, int] = (48, 12), fdm_cavitation: str = "gumbel",
             pressure_torque: bool = True, solver: SolverSettings = DEFAULT_SOLVER,
             progress: bool = False, resume: RunUp | None = None) -> RunUp:
    """Nonlinear run-up of ``design`` from ``start_rpm`` to ``stop_rpm`` in ``duration_s``.

    The keywords describe the model; how it is integrated (tolerances, tableau, step limits,
    output rate) is ``solver`` (`SolverSettings`). See docs/runup.md.

    Parameters
    ----------
    design : frbenv.model.design.Design
        Rotor on floating ring (and optionally linear) bearings.
    start_rpm, stop_rpm : float
        Speeds at t = 0 and t = ``duration_s``, rpm (> 0). Equal: constant speed.
    duration_s : float
        Simulated time, s (> 0).
    profile : callable or (t_s, speed_rpm) arrays, optional
        Speed profile instead of the linear ramp: a function of t (s) returning rpm (sampled every
        0.5 ms, at least 2001 points, linear between), or a table covering [0, duration_s]
        (linear between its points). ``start_rpm``/``stop_rpm`` are then only checked.
    unbalance_scale : float
        Multiplies every unbalance of the design (≥ 0). Default
        `DEFAULT_UNBALANCE_SCALE` (1.0, the design's unbalance;
        ``frb runup`` uses the same; the paper screens with 1/4 of the limits: pass 0.25).
    contact_limit : float
        Eccentricity ratio at which a film is taken as touching; the run stops there and
        ``contact`` says where (in (0, frbenv.films.short.EPS_MAX]).
    ring_speed : "torque", float or sequence of floats
        "torque": ring spin from its torque balance (a state); a float in (0, 1] (or one per
        floating ring bearing) fixes Ω_r/Ω.
    n_modes, cutoff_hz : optional
        Modal reduction (see `modal_basis`); default cut-off 3× the top speed frequency of
        the design (``max_speed_rpm``) or of the run, whichever is higher. ``n_modes="all"``: the
        unreduced model.
    static_correction : bool
        Add the residual-flexibility vectors of the bearing and unbalance nodes to the modes
        (see `modal_basis`): more accurate against ``n_modes="all"`` at about 3× the steps (the
        correction vectors are stiff at the journals, where the film forces act explicitly;
        measured: benchmarks/RESULTS.md, section "Costs and accuracies that docstrings quoted"); default False.
    perturbation : float or (dq, dv) arrays, optional
        Initial deviation from the equilibrium: a float gives random journal and ring displacements
        of that many inner/outer clearances (``seed``); a pair gives displacements and velocities
        in the DOF layout of `frbenv.linear.stability` (shaft DOFs, then each ring's x, y),
        projected onto the modes.
    seed : int, optional
        Seed of the random perturbation.
    gravity_m_s2 : float
        Gravity along −y, m/s² (≥ 0).
    film_model : None, "short" or "fdm"
        Film model of every floating ring bearing; None (default): each bearing's ``film_model``
        of the design. "fdm": both films of a ring from the finite-difference Reynolds solver of
        `frbenv.films.fdm_kernels` (forces, and the ring torque from its friction torques;
        feeds and supply pressures from the bearing's ``feed`` table, the inner supply lowered by
        the ring's centrifugal head; ring feed holes are taken at ring angle 0, i.e. the hole
        pattern does not turn with the ring). The Newton matrix of its ring solve is
        ``solver.fdm_jacobian``.
    fdm_grid, fdm_cavitation : optional
        Grid (n_θ, n_z) and cavitation ("gumbel", "reynolds", "none") of the fdm films.
    pressure_torque : bool
        Include the pressure torques −½ (r × F)_z of both films in the ring torque balance (default
        True), as ``pressure_torque`` of `frbenv.films.ring.ring_equilibrium` and the linear
        screen; False: Couette torques only (start equilibrium too). Short-bearing films only.
    solver : SolverSettings
        Integrator settings: ``rtol``, ``atol``, ``samples_per_rev``, ``method``,
        ``implicit_modes``, ``fixed_step_s``, ``max_step_s``, ``max_steps``, ``fdm_jacobian``
        (defaults and units in `SolverSettings`).
    progress : bool
        Show a progress bar (tqdm) over simulated time.
    resume : RunUp, optional
        A run of the same design and arguments that stopped early (``stop_reason`` "max_steps" or
        "interrupted", or any with a ``checkpoint``): continue it from its last state to the same
        end. The result holds the whole run; with the same arguments it equals the uncut run bit for
        bit (the checkpoint carries the full stepper state: state, derivatives, step size,
        controller memory, counters, chunking, fdm pressure fields). ``solver.max_steps`` counts
        the accepted steps of this call.

    Returns
    -------
    RunUp
        Everything integrated up to the stop: ``stop_reason`` says why it ended ("completed",
        "contact", "max_steps", "diverged", "newton_failed", "interrupted" — Ctrl-C, taken between
        chunks of the integration), ``stop_info`` where (message, time, speed, the most eccentric
        film), ``checkpoint`` the state to ``resume`` from, ``failure()`` the SimulationError of a
        numerical stop. Its ``settings`` dict records the model options, the solver settings used
        and the step counts.

    Raises
    ------
    frbenv.model.errors.InputError, frbenv.model.errors.InputTypeError
        A bad argument (subclasses of ValueError and TypeError); the message names it. Also: a
        start speed whose static equilibrium is at the contact limit (with the lowest workable start
        speed), an output above ``solver.max_output_bytes``, a ``resume`` run of other arguments.
    frbenv.model.errors.ConvergenceError
        No static equilibrium to start from at any start speed up to the top one.

    Examples
    --------
    >>> from frbenv import load_design
    >>> r = simulate(load_design(), 50_000, 50_000, 0.01)      # 10 ms at a constant 50 krpm
    >>> r.stop_reason, len(r.t_s), r.displacement("compressor_nose", "x").shape
    ('completed', 251, (251,))
    """
    t_wall = time.perf_counter()
    S = _setup(design, start_rpm, stop_rpm, duration_s, solver=solver, profile=profile,
               unbalance_scale=unbalance_scale, contact_limit=contact_limit, ring_speed=ring_speed,
               n_modes=n_modes, cutoff_hz=cutoff_hz, static_correction=static_correction,
               perturbation=perturbation, seed=seed, gravity_m_s2=gravity_m_s2,
               film_model=film_model, fdm_grid=fdm_grid, fdm_cavitation=fdm_cavitation,
               pressure_torque=pressure_torque)
    ckpt = _checkpoint_of(resume, S) if resume is not None else None
    model, tab, tp, wp, php = S.model, S.tab, S.tp, S.wp, S.php
    nm, nr, n = model.nm, model.nr, model.n_state
    y, out, duration_s = S.y0.copy(), S.out, S.duration_s
    args = model.args(tp, wp, php)
    f0 = np.zeros((2, n))
    fm = np.zeros(2 * nm)
    have = np.zeros(max(nr, 1), dtype=np.int64)
    fcache = np.zeros((max(nr, 1), lay.NFC))
    frpar = model.fdm.frpar
    if ckpt is None:
        derivs(0.0, y, f0[0], f0[1], *args, fm, have, fcache)
    s = len(tab.b)
    fixed_step_s = solver.fixed_step_s
    max_step_s = solver.max_step_s
    h0 = fixed_step_s or min(1e-6, 2 * math.pi / S.w_top / 100)
    if max_step_s is None:
        max_step_s = 2 * math.pi / S.w_start / 8
    st = np.zeros(lay.NST)
    st[lay.ST_H] = h0
    st[lay.ST_ERR_PREV] = 1e-4
    emax = np.zeros((max(nr, 1), 2))
    if nr:
        track_eccentricity(out[0], nm, nr, model.phib, model.bpar, emax)    # the start state counts
    info = np.zeros(lay.NINFO)
    pos = np.array([1], dtype=np.int64)
    n_chunks = 100 if progress else max(1, min(20, int(duration_s / 0.01)))
    if S.thermal is not None:
        n_chunks = S.thermal.segments(n_chunks, duration_s, tp, wp)
    solves0 = float(frpar[:max(nr, 1), lay.F_SOLVES].sum())
    if ckpt is not None:           # the full stepper state of the stopped run
        y[:], f0[:], st[:], emax[:] = ckpt["y"], ckpt["f0"], ckpt["st"], ckpt["emax"]
        pos[0] = int(ckpt["pos"])
        n_chunks = int(ckpt["n_chunks"])
        solves0 = float(ckpt["fdm_solves0"])
        for name in ("fp", "fjac", "frpar"):
            getattr(model.fdm, name)[...] = ckpt[name]
    pos0 = 0 if ckpt is None else int(pos[0])      # first output row of this call's result
    rec = Record(S.t_out, out, pos, emax, info)
    ctl = Controls(gamma=tab.gamma, order=float(tab.embedded_order + 1), rtol=solver.rtol,
                   atol=S.atol_v, fixed_step=fixed_step_s or 0.0, h_max=float(max_step_s),
                   contact_limit=S.contact_limit, newton_tol=NEWTON_TOL,
                   max_steps=int(st[lay.ST_ACCEPTED]) + solver.max_steps)
    work = lay.new_work(s, n, nm, nr)._replace(fm=fm, have=have, fcache=fcache)
    butcher = tab.arrays
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=duration_s, unit="s", desc="run-up", initial=float(st[lay.ST_T]), bar_format=
                   "{l_bar}{bar}| {n:.3f}/{total:.3f} s simulated [{elapsed}<{remaining}]")
    status = lay.OK
    interrupted = False
    t_kernel = time.perf_counter()
    try:
        for ic in range(1, n_chunks + 1):
            t_end = duration_s * ic / n_chunks
            if t_end <= st[lay.ST_T]:        # done before the checkpoint
                continue
            if S.thermal is not None:       # quasi-static film temperatures (bearing_options)
                t_mid = 0.5 * (duration_s * (ic - 1) / n_chunks + t_end)
                S.thermal.apply(model.bpar, float(speed_at(t_mid, tp, wp, php)[0]) * RAD_S_TO_RPM)
            status = advance(t_end, st, y, f0, butcher, ctl, *args, rec, work)
            if bar is not None:
                bar.update(st[lay.ST_T] - bar.n)
            if status != lay.OK:
                break
    except KeyboardInterrupt:           # raised between kernel calls: the state is consistent
        interrupted = True
    finally:
        if bar is not None:
            bar.close()

    t_kernel = time.perf_counter() - t_kernel
    contact = None
    names = tuple(b.name for b in model.frbs)

    def rpm_at(t):
        return float(speed_at(t, tp, wp, php)[0] * RAD_S_TO_RPM)

    reason = "interrupted" if interrupted else lay.STOP_REASON[status]
    stop_info = None
    if status == lay.CONTACT and not interrupted:
        tc = float(info[lay.I_T])
        contact = Contact(t_s=tc, speed_rpm=rpm_at(tc), bearing=names[int(info[lay.I_RING])],
                          film=FILMS[int(info[lay.I_FILM])], eccentricity=float(info[lay.I_ECC]))
        stop_info = {"message": f"the {contact.film} film of {contact.bearing} reached the contact limit",
                     **vars(contact)}
    elif reason != "completed":
        tc = float(st[lay.ST_T])
        j = int(np.argmax(emax.max(axis=1))) if nr else 0
        f = int(np.argmax(emax[j])) if nr else 0
        what = {"diverged": "the state became non-finite or the step size collapsed",
                "newton_failed": "the ring Newton solve failed at the smallest step",
                "max_steps": f"max_steps = {solver.max_steps} accepted steps reached (resume= continues it)",
                "interrupted": "interrupted (KeyboardInterrupt; resume= continues it)"}[reason]
        verb = "diverged" if reason in ("diverged", "newton_failed") else "stopped"
        stop_info = {"message": (
            f"run-up of {design.name!r} {verb} at t = {tc:.6g} s, {rpm_at(tc):.6g} rpm: "
            f"{what} (step {float(st[lay.ST_H] if reason in ('max_steps', 'interrupted') else info[lay.I_H]):.3g} s; "
            f"largest film eccentricity so far: bearing "
            f"{names[j] if nr else '-'!r} {FILMS[f]} film, ε = {emax[j, f] if nr else 0:.4f})"),
            "t_s": tc, "speed_rpm": rpm_at(tc), "bearing": names[j] if nr else "", "film": FILMS[f],
            "eccentricity": float(emax[j, f]) if nr else 0.0}
    stats = {"steps": int(st[lay.ST_ACCEPTED]), "rejected": int(st[lay.ST_REJECTED]),
             "newton_iterations": int(st[lay.ST_NEWTON]),
             "newton_failures": int(st[lay.ST_NEWTON_FAILED]), "integration_wall_s": t_kernel}
    if nr and np.any(frpar[:nr, lay.F_IS_FDM] != 0.0):      # film solves of the integration
        stats["fdm_solves"] = int(frpar[:nr, lay.F_SOLVES].sum() - solves0)
    if resume is not None:
        stats["integration_wall_s"] += float(resume.settings.get("integration_wall_s", 0.0))
        stats["resumed"] = int(resume.settings.get("resumed", 0)) + 1
    checkpoint = {}
    if reason != "completed":
        checkpoint = {"y": y.copy(), "f0": f0.copy(), "st": st.copy(), "emax": emax.copy(),
                      "pos": np.int64(pos[0]), "n_chunks": np.int64(n_chunks),
                      "fdm_solves0": np.float64(solves0), "fp": model.fdm.fp.copy(),
                      "fjac": model.fdm.fjac.copy(), "frpar": model.fdm.frpar.copy()}
    r = _finish(S, out[pos0:int(pos[0])], emax[:nr].copy(), contact, stats, t_wall, first=pos0,
                stop_reason=reason, stop_info=stop_info, checkpoint=checkpoint)
    return r if resume is None else _joined(resume, r)


#: arguments a resumed run must share with the run it continues (settings keys)
_SAME = ("design_hash", "start_rpm", "stop_rpm", "duration_s", "profile", "unbalance_scale", "rtol",
         "atol_m", "samples_per_rev", "contact_limit", "ring_speed", "n_modes", "method",
         "implicit_modes", "implicit_journals", "fixed_step_s", "perturbation", "seed", "gravity_m_s2", "film_models",
         "pressure_torque")


def _checkpoint_of(resume, S) -> dict:
    """The checkpoint of ``resume``, checked against the run ``S`` it is to continue."""
    from frbenv.model.errors import InputError, InputTypeError
    if not isinstance(resume, RunUp):
        raise InputTypeError(f"resume must be a RunUp, got {type(resume).__name__}")
    if not resume.checkpoint:
        raise InputError(f"resume: the run has no checkpoint (stop_reason {resume.stop_reason!r}); only "
                         "a run that stopped early can be continued")
    diff = [k for k in _SAME if resume.settings.get(k) != S.settings.get(k)]
    if diff:
        raise InputError(f"resume: the run was made with other arguments ({', '.join(diff)}: "
                         f"{[resume.settings.get(k) for k in diff]} vs {[S.settings.get(k) for k in diff]}); "
                         "resume it with the arguments it was started with")
    ck = resume.checkpoint
    if ck["y"].shape != S.y0.shape or int(ck["pos"]) != len(resume.t_s):
        raise InputError("resume: the checkpoint does not match the run's model or its output")
    return ck


def _joined(first: RunUp, rest: RunUp) -> RunUp:
    """One RunUp of a run and its continuation (arrays concatenated; the rest's stop)."""
    from dataclasses import replace
    cat = {k: np.concatenate([getattr(first, k), getattr(rest, k)])
           for k in ("t_s", "speed_rpm", "station_xy_m", "journal_xy_m", "ring_xy_m", "ring_speed_ratio",
                     "eccentricity", "angle_rad")}
    return replace(rest, wall_s=first.wall_s + rest.wall_s, **cat)
