"""Steady whirl at constant speed: the limit cycle of the run-up model, or its forced response.

Method (without unbalance): **Newton multiple shooting** (4 arcs) on the autonomous model (rotor
modes, ring translations and ring spins; `frbenv.bifurcation.shooting`), period unknown,
phase condition ẋ = 0 of the first ring, from a settled integration (the equilibrium + a kick, a
large orbit) or directly from a neighbouring orbit (``start=``, ``settle_periods=0``). Chosen over
collocation and harmonic balance because it reuses the validated IMEX stepper (stiff ring films,
contact detection) unchanged, needs no harmonic truncation of orbits that reach outer ε ≈ 0.95,
and yields the Floquet multipliers from Newton's own Jacobian (the monodromy of the fixed-step
discrete flow map, from the variational equations integrated beside the state:
`frbenv.nonlinear.flow.Flow.tangent`). Measured on the baseline, one core: a variational
monodromy costs 0.034 s at 220 krpm (finite differences, the former method: 46 period
integrations, 0.26 s; benchmarks/bench_monodromy.py); the flow map is strongly nonlinear near ε ≈ 0.95 (single shooting: an exact
Newton step of 1.4 µm missed by 2.8 µm; 16 iterations cold), hence the arcs and a backtracking
line search. 60 krpm cold: 3 s, 4 iterations; 215 → 220 krpm warm: 2.3 s, 8 iterations, relative
residual 6e-10 (with the variational monodromy: 220 krpm warm from 215 in 0.25 s, cold 1.2 s, 17
iterations). Steps of 10 krpm fail past 80 krpm; 5 krpm steps follow the branch to 220 krpm.
Floquet multipliers come from a fresh monodromy at the converged orbit (one Jacobian more); the
trivial one is identified by its eigenvector's alignment with f(y₀), and the stability tolerance is
max(FLOQUET_TOL, 3 |μ_trivial − 1|).

Results on the baseline: the cylindrical whirl orbit is stable from the Hopf point (52.1 krpm in
this model, 52.04 in the linear screen) to ≈ 77 krpm, then loses stability to a complex pair
(torus: 1.67 at 80 krpm); at 220 krpm the orbit (229 Hz, 90.5 µm p-p at the nose) is unstable
(2.33, 1.62), and a long integration is quasi-periodic (main line 248 Hz, 92.8 µm).

With unbalance the response is quasi-periodic: a constant-speed adaptive integration warm-started
from the limit cycle (or the equilibrium), in windows of whole revolutions covering
``window_periods`` whirl periods, settled when the peak-to-peak at every station and the largest
film eccentricity change by less than ``settle_rtol`` between two windows
(`frbenv.bifurcation.forced`).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from frbenv.signal.orbit import orbit_size
from frbenv.model.checks import integer, real
from frbenv.model.design import Design, PlainJournalBearing
from frbenv.model.errors import ConvergenceError, InputError, InputTypeError
from frbenv.model.units import RAD_S_TO_HZ
from frbenv.bifurcation.shooting import SCALE_ATOL

__all__ = ["LimitCycle", "limit_cycle"]

#: a converged orbit smaller than this fraction of the outer clearance is the equilibrium
COLLAPSED = 1e-3
#: ring Newton tolerance of the shooting flow, × ring atol (the run-up's 1e-3 leaves jumps in
#: the flow map that spoil finite-difference monodromies; measured: 1e-7 gives columns that agree
#: to 1e-2 for FD steps 0.3–3 atol)
SHOOT_NEWTON_TOL = 1e-7
#: largest fixed step of the shooting integrations, s: at 60 krpm a step of 83 µs (1/12 rev) gives
#: a spurious multiplier pair 1.20, 40 µs 1.004, 20 µs 0.998 (the adaptive run stays on the orbit)
DEFAULT_STEP_S = 2e-5
#: floor of the stability tolerance: a non-trivial multiplier above 1 + max(FLOQUET_TOL,
#: FLOQUET_TRIVIAL_FACTOR × |μ_trivial − 1|) is unstable (the variational monodromy gives the trivial
#: multiplier to ~1e-7; the finite-difference one of flows without variational equations to ±3e-3)
FLOQUET_TOL = 1e-3
#: the stability tolerance as a multiple of the trivial multiplier's measured error
FLOQUET_TRIVIAL_FACTOR = 3.0


@dataclass(frozen=True, eq=False)
class LimitCycle:
    """A steady response at one constant speed (SI inside; rpm and Hz in names that say so).

    ``kind``: "periodic" (the autonomous orbit, Newton shooting), "quasi-periodic" (settled forced
    response with unbalance), "none" (``exists=False``: the start decayed to the stable
    equilibrium; ``min_logdec`` says how stable) or "failed" (``exists=False``: a cold start that
    did not converge; ``message`` says why). ``state`` is the orbit's kernel state on the section
    (pass the LimitCycle or it as ``start=`` of the next call). ``trivial_index``: position in
    ``floquet_multipliers`` of the trivial multiplier (the one whose eigenvector is the flow
    direction f(y₀); −1 if none); ``floquet_tol``: the stability tolerance used (max(FLOQUET_TOL,
    FLOQUET_TRIVIAL_FACTOR × |μ_trivial − 1|)).

    Attributes
    ----------
    speed_rpm : float
    exists : bool
    kind : str
        "periodic", "quasi-periodic", "none" or "failed" (above).
    stable : bool or None
        Orbital stability from the Floquet multipliers (periodic only; None otherwise).
    period_s, frequency_hz : float
        The orbit's period, s, and whirl frequency, Hz (quasi-periodic: the strongest
        sub-synchronous line at the first station; NaN if none).
    peak_to_peak : dict
        ``{station: (p-p x, p-p y, orbit size)}``, m (zeros where no orbit exists).
    station_nodes : dict
        ``{station: node}``.
    max_eccentricity : dict
        ``{bearing: {"inner": ε, "outer": ε}}``, the largest over the orbit.
    ring_speed_ratio : tuple of float
        Mean Ω_ring / Ω of each floating ring.
    floquet_multipliers : tuple of complex
        By decreasing modulus (periodic only).
    residual : float
        The relative shooting residual, or the last window's relative change (quasi-periodic).
    min_logdec : float
        The equilibrium's, from the linear screen.
    wall_s : float
        s.
    iterations : int
        Newton iterations, or settling windows (quasi-periodic).
    subsynchronous_share : float or None
        Quasi-periodic: the share of the first station's x power below 0.9 × 1X.
    message : str
    state : ndarray or None
        The orbit's kernel state on the section.
    trivial_index : int
    floquet_tol : float
    """

    speed_rpm: float
    exists: bool
    kind: str
    stable: bool | None
    period_s: float
    frequency_hz: float
    peak_to_peak: dict                 # station name -> (p-p x, p-p y, orbit size), m (frbenv.signal.orbit)
    station_nodes: dict                # station name -> node
    max_eccentricity: dict             # bearing -> {"inner": ε, "outer": ε}, max over the orbit
    ring_speed_ratio: tuple            # mean Ω_r/Ω per floating ring
    floquet_multipliers: tuple         # complex, by decreasing modulus (periodic only)
    residual: float                    # relative shooting residual, or last window change
    min_logdec: float                  # the equilibrium's (linear screen)
    wall_s: float
    iterations: int = 0
    subsynchronous_share: float | None = None   # forced response: power share below 0.9 × 1X
    message: str = ""
    state: np.ndarray | None = field(default=None, repr=False)
    trivial_index: int = -1
    floquet_tol: float = math.nan

    def peak_to_peak_m(self, station, direction: str = "x") -> float:
        """Peak-to-peak displacement (m) at a station (name or node), direction "x" or "y"."""
        if direction not in ("x", "y"):
            raise InputError(f"direction must be 'x' or 'y', got {direction!r}")
        name = station
        if not isinstance(station, str):
            by_node = {v: k for k, v in self.station_nodes.items()}
            if station not in by_node:
                raise InputError(f"no station at node {station!r}; stations: {self.station_nodes}")
            name = by_node[station]
        if name not in self.peak_to_peak:
            raise InputError(f"unknown station {station!r}; stations: {sorted(self.peak_to_peak)}")
        return self.peak_to_peak[name][0 if direction == "x" else 1] if self.exists else 0.0

    def orbit_size_m(self, station) -> float:
        """The orbit size (frbenv.signal.orbit.orbit_size, the one definition; m) at a station
        (name or node); 0 where no orbit exists."""
        self.peak_to_peak_m(station)                       # the same checks of the station
        name = station if isinstance(station, str) else {v: k for k, v in self.station_nodes.items()}[station]
        return self.peak_to_peak[name][2] if self.exists else 0.0

    def to_json(self) -> dict:
        """A JSON-ready dict (µm for the amplitudes, multipliers as [re, im])."""
        return {"speed_rpm": self.speed_rpm, "exists": self.exists, "kind": self.kind,
                "stable": self.stable, "period_s": self.period_s, "frequency_hz": self.frequency_hz,
                "peak_to_peak_um": {k: [v[0] * 1e6, v[1] * 1e6] for k, v in self.peak_to_peak.items()},
                "orbit_um": {k: v[2] * 1e6 for k, v in self.peak_to_peak.items()},
                "max_eccentricity": self.max_eccentricity,
                "ring_speed_ratio": list(self.ring_speed_ratio),
                "floquet_multipliers": [[float(m.real), float(m.imag)] for m in self.floquet_multipliers],
                "residual": self.residual, "min_logdec": self.min_logdec, "wall_s": self.wall_s,
                "iterations": self.iterations, "subsynchronous_share": self.subsynchronous_share,
                "trivial_index": self.trivial_index, "floquet_tol": self.floquet_tol,
                "message": self.message}


def _check_design(design) -> None:
    if not isinstance(design, Design):
        raise InputTypeError(f"design must be a frbenv Design, got {type(design).__name__}")
    if any(isinstance(b, PlainJournalBearing) for b in design.bearings):
        raise InputError(f"design {design.name!r} has plain journal bearings, which the run-up model "
                         "(and so limit_cycle) does not support")
    if not design.floating_ring_bearings:
        raise InputError(f"design {design.name!r} has no floating ring bearings: limit_cycle follows "
                         "the run-up model's ring whirl (use hopf_points for the linear screen)")


def _flows(design, speed_rpm, unbalance_scale, contact_limit, fixed_step_s):
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.settings import SolverSettings
    fa = Flow(design, speed_rpm, unbalance_scale=unbalance_scale, contact_limit=contact_limit)
    h = fixed_step_s or min(DEFAULT_STEP_S, fa.period_rev_s / 12.0)
    fh = Flow(design, speed_rpm, unbalance_scale=unbalance_scale, contact_limit=contact_limit,
              solver=SolverSettings(fixed_step_s=h), newton_tol=SHOOT_NEWTON_TOL)
    return fa, fh


def _start_state(flow, start, lin, design) -> np.ndarray:
    y = flow.y_eq.copy()
    nm, nr = flow.nm, flow.nr
    frbs = design.floating_ring_bearings
    if start is None or (isinstance(start, str) and start == "large"):
        big = start == "large"
        w = 2 * math.pi * float(lin.frequency_hz[lin.least_stable]) if lin.least_stable >= 0 \
            else 0.25 * flow.omega
        for k, b in enumerate(frbs):
            a = (0.3 * b.outer_clearance_m) if big else 1e-6
            j = 2 * nm + 4 * k
            y[j] += a
            if big:
                y[j + 3] += w * a            # forward circular whirl of the rings
        return y
    if isinstance(start, LimitCycle):
        if start.state is None:
            raise InputError("start: this LimitCycle carries no state (exists=False)")
        y0 = np.array(start.state, dtype=float)
        if y0.shape == (flow.n,):
            y0[2 * nm + 4 * nr:] *= flow.speed_rpm / start.speed_rpm   # ring spins scale with speed
        start = y0
    y0 = np.asarray(start, dtype=float)
    if y0.shape != (flow.n,) or not np.all(np.isfinite(y0)):
        raise InputError(f"start must be None, 'large', a LimitCycle or a finite state of length "
                         f"{flow.n}, got shape {y0.shape}")
    return y0.copy()


def _ring_size(flow, rows, design) -> float:
    """Largest ring excursion from its equilibrium over the rows, as a fraction of c_outer."""
    nm = flow.nm
    eq = flow.state_rows(flow.y_eq)[0]
    out = 0.0
    for k, b in enumerate(design.floating_ring_bearings):
        d = rows[:, nm + 2 * k:nm + 2 * k + 2] - eq[nm + 2 * k:nm + 2 * k + 2]
        out = max(out, float(np.max(np.hypot(d[:, 0], d[:, 1]))) / b.outer_clearance_m)
    return out


def _orbit_metrics(flow, rows, design):
    pp = {}
    for name, node in design.stations.items():
        R = flow.station_rows(node)
        xy = rows[:, :flow.nm] @ R.T
        pp[name] = (float(np.ptp(xy[:, 0])), float(np.ptp(xy[:, 1])), orbit_size(xy[:, 0] + 1j * xy[:, 1]))
    ecc = flow.eccentricities(rows).max(axis=0)
    emax = {b.name: {"inner": float(ecc[k, 0]), "outer": float(ecc[k, 1])}
            for k, b in enumerate(design.floating_ring_bearings)}
    ratio = tuple(float(v) for v in flow.ring_speed_ratio(rows).mean(axis=0))
    return pp, emax, ratio


def limit_cycle(design: Design, speed_rpm: float, *, unbalance_scale: float = 0.0, start=None,
                settle_periods: float = 40.0, tol: float = 1e-6, max_iter: int = 25,
                fixed_step_s: float | None = None, contact_limit: float = 0.98,
                window_periods: float = 20.0, settle_rtol: float = 0.01,
                max_windows: int = 12, segments: int = 4) -> LimitCycle:
    """The steady whirl of ``design`` at ``speed_rpm`` (see the module docstring for the method).

    ``start``: None (the equilibrium + a 1 µm ring kick), "large" (rings on a forward circular
    orbit of 0.3 × the outer clearance: the start for a subcritical case), a `LimitCycle`
    or a kernel state (a neighbouring orbit: continue a branch from a lower speed).
    ``settle_periods``: integration before shooting, in periods of the linear screen's least
    stable mode (0 to shoot from the start directly). ``fixed_step_s``: step of the shooting
    integrations (default min(20 µs, 1/12 revolution)). Raises InputError for bad inputs or designs without
    floating rings. A cold start (``start`` None or "large") that cannot converge (the settling run
    touches, no period, Newton fails) returns ``exists=False``, ``kind="failed"`` and the reason in
    ``message``; from a neighbouring orbit (``start`` a LimitCycle or a state, as continuation
    does) the same failures raise ConvergenceError.

    Parameters
    ----------
    design : Design
        With floating ring bearings and no plain journal bearing.
    speed_rpm : float
        > 0.
    unbalance_scale : float
        Multiplies the design's unbalances; > 0: the settled forced response ("quasi-periodic").
    start : None, "large", LimitCycle or ndarray
        Above.
    settle_periods : float
        Above.
    tol : float
        Relative residual of Newton shooting.
    max_iter : int
        Newton iterations.
    fixed_step_s : float, optional
        Above, s.
    contact_limit : float
        The film eccentricity ratio counted as contact.
    window_periods, settle_rtol, max_windows
        The forced response's windows (whirl periods each), their relative change when settled,
        and their largest number.
    segments : int
        Shooting arcs.

    Returns
    -------
    LimitCycle

    Raises
    ------
    InputTypeError
        ``design`` is not a `Design`.
    InputError
        Bad inputs, plain journal bearings or no floating ring bearing.
    ConvergenceError
        From a neighbouring orbit, when shooting fails; a forced response whose integration stops.
    """
    from frbenv.bifurcation.shooting import find_period, shoot, trivial_multiplier
    from frbenv.linear import stability
    t_wall = time.perf_counter()
    _check_design(design)
    speed_rpm = real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
    unbalance_scale = real(unbalance_scale, "unbalance_scale", low=0.0)
    settle_periods = real(settle_periods, "settle_periods", low=0.0)
    real(tol, "tol", low=0.0, low_open=True)
    integer(max_iter, "max_iter", low=1)
    if fixed_step_s is not None:
        real(fixed_step_s, "fixed_step_s", low=0.0, low_open=True)
    lin = stability(design, speed_rpm)
    min_logdec = float(lin.min_logdec)
    fa, fh = _flows(design, speed_rpm, 0.0, contact_limit, fixed_step_s)
    y = _start_state(fa, start, lin, design)
    f_lin = float(lin.frequency_hz[lin.least_stable]) if lin.least_stable >= 0 else fa.omega * RAD_S_TO_HZ / 4
    base = dict(speed_rpm=speed_rpm, station_nodes=dict(design.stations), min_logdec=min_logdec)

    def none(msg, it=0):
        if unbalance_scale > 0:
            from frbenv.bifurcation.forced import forced_response
            return forced_response(design, fa.y_eq, speed_rpm, unbalance_scale, base, f_lin,
                                   contact_limit=contact_limit, window_periods=window_periods,
                                   settle_rtol=settle_rtol, max_windows=max_windows, t_wall=t_wall)
        return LimitCycle(exists=False, kind="none", stable=None, period_s=math.nan,
                          frequency_hz=math.nan, peak_to_peak={k: (0.0, 0.0, 0.0) for k in design.stations},
                          max_eccentricity={}, ring_speed_ratio=(), floquet_multipliers=(),
                          residual=math.nan, wall_s=time.perf_counter() - t_wall, iterations=it,
                          message=msg, state=None, **base)

    cold = start is None or isinstance(start, str)

    def failed(msg, it=0):
        if not cold:
            raise ConvergenceError(msg)
        return LimitCycle(exists=False, kind="failed", stable=None, period_s=math.nan,
                          frequency_hz=math.nan, peak_to_peak={k: (0.0, 0.0, 0.0) for k in design.stations},
                          max_eccentricity={}, ring_speed_ratio=(), floquet_multipliers=(),
                          residual=math.nan, wall_s=time.perf_counter() - t_wall, iterations=it,
                          message=msg, state=None, **base)

    if settle_periods > 0:
        r = fa.integrate(y, settle_periods / f_lin, n_samples=int(20 * settle_periods) + 2)
        if not r.completed:
            return failed(f"limit_cycle at {speed_rpm:g} rpm: the settling run stopped "
                          f"({r.stop_reason}); start from a neighbouring orbit "
                          "(start=the LimitCycle of a lower speed)")
        half = len(r.rows) // 2
        a_first, a_last = _ring_size(fa, r.rows[:half], design), _ring_size(fa, r.rows[half:], design)
        if a_last < COLLAPSED or (min_logdec > 0 and a_last < 0.5 * a_first and a_last < 0.05):
            return none(f"the start decays to the equilibrium (ring orbit {a_first:.2e} → "
                        f"{a_last:.2e} of c_outer over {settle_periods:g} periods; min log dec "
                        f"{min_logdec:.3g})")
        y = r.y
    try:
        T, t_max, _ = find_period(fa, y, 6.0 / f_lin)
    except ConvergenceError as e:
        return failed(f"limit_cycle at {speed_rpm:g} rpm: {e}")
    y0 = fa.integrate(y, t_max).y if t_max > 0 else y
    res = shoot(fh, y0, T, tol=tol, max_iter=max_iter, segments=segments)
    if not res.converged:
        return failed(f"limit_cycle at {speed_rpm:g} rpm: Newton shooting did not converge in "
                      f"{res.iterations} iterations: {res.reason} (relative residual {res.residual:.2e})",
                      res.iterations)
    orbit = fh.integrate(res.y0, res.period_s, n_samples=400)
    if _ring_size(fh, orbit.rows, design) < COLLAPSED:
        return none(f"shooting collapsed onto the equilibrium (min log dec {min_logdec:.3g})",
                    res.iterations)
    mu, j, _ = trivial_multiplier(fh, res.y0, res.monodromy, fh.atol * SCALE_ATOL)
    ftol = max(FLOQUET_TOL, FLOQUET_TRIVIAL_FACTOR * abs(mu[j] - 1.0))
    rest = np.delete(mu, j)
    stable = bool(np.max(np.abs(rest)) < 1.0 + ftol)
    pp, emax, ratio = _orbit_metrics(fh, orbit.rows, design)
    cycle = LimitCycle(exists=True, kind="periodic", stable=stable, period_s=res.period_s,
                       frequency_hz=1.0 / res.period_s, peak_to_peak=pp, max_eccentricity=emax,
                       ring_speed_ratio=ratio, floquet_multipliers=tuple(complex(m) for m in mu),
                       residual=res.residual, wall_s=time.perf_counter() - t_wall,
                       iterations=res.iterations, state=res.y0.copy(), trivial_index=j,
                       floquet_tol=ftol, **base)
    if unbalance_scale == 0.0:
        return cycle
    from frbenv.bifurcation.forced import forced_response
    return forced_response(design, cycle.state, speed_rpm, unbalance_scale, base, cycle.frequency_hz,
                           contact_limit=contact_limit, window_periods=window_periods,
                           settle_rtol=settle_rtol, max_windows=max_windows, t_wall=t_wall)
