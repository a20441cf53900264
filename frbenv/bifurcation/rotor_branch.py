"""Whirl branches of the run-up model by pseudo-arclength continuation in speed
(`frbenv.bifurcation.arclength` on `RotorFamily`).

A branch starts **at its Hopf point**: the run-up model's equilibrium at its own Hopf speed plus a
small orbit along the critical eigenvector of its Jacobian (``HOPF_START_AMPLITUDE`` × the family's
amplitude), solved with that amplitude held and the speed free, so that the orbit is found on
whichever side it exists (above a supercritical Hopf point, below a subcritical one, whose branch then
folds back up: one branch, with its fold). When that start fails, a cold
`frbenv.bifurcation.limit_cycle.limit_cycle` just above the Hopf point (``origin`` "cold
start"). When the corrector fails at its smallest step, an orbit settled from the last one at the
next speed may start a new branch: it is marked ``origin`` "settled fallback" and never joined to the
branch before it (a settled orbit is an attractor, not necessarily the continued orbit). With
``period_doubling``, the doubled-period branch is started at each period-doubling point where a
stable orbit loses its stability as the speed rises (`frbenv.bifurcation.period_doubling`; at most
``MAX_PD_BRANCHES``, ``PD_MAX_ORBITS`` orbits each), its ``parent`` the located point.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np

from frbenv.bifurcation.arclength import Family, continue_orbits, first_point, hopf_start
from frbenv.model.errors import ConvergenceError

__all__ = ["RotorFamily", "arclength_branches", "HOPF_START_AMPLITUDE"]

#: the first orbit of a branch at its Hopf point: this share of RotorFamily.amplitude
HOPF_START_AMPLITUDE = 0.02
#: corrector tolerance (scaled Newton step, as limit_cycle's tol)
SHOOT_TOL = 1e-6
#: the predictor of the rotor's branches: the exact tangent of each orbit is at hand (its Jacobian gives
#: the Floquet multipliers), and on the baseline it needs a third fewer steps than the secant through the
#: folds at 115-129 krpm (124 steps and 35 rejected against 162 and 41, the same 10 folds)
PREDICTOR = "tangent"
#: orbits of one branch at most
MAX_ORBITS = 800
#: settled-fallback branches at most, after a branch that stopped
MAX_FALLBACKS = 2
#: a branch's smallest step, as a share of its largest (Δs_max = step_rpm / the Hopf speed)
MIN_STEP_SHARE = 1.0 / 1024
#: a Newton iterate above this × the family's top speed (and the design's) has diverged (an arc there
#: is a ConvergenceError, not a new model at that speed)
SPEED_CAP = 2.0
#: rows sampled over each arc of an orbit's Jacobian (both ends): `RotorFamily.cycle` reads the orbit
#: from them (m × (ARC_SAMPLES − 1) + 1 rows) instead of integrating it once more
ARC_SAMPLES = 101
#: doubled-period branches at most (period_doubling=True), orbits of each at most, and the distance of
#: their first orbit from the period-doubling orbit (arclength metric: a share of RotorFamily.amplitude)
MAX_PD_BRANCHES = 2
PD_MAX_ORBITS = 40
PD_START_STEP = 0.005


class RotorFamily(Family):
    """The run-up model of ``design`` at constant speed p (rpm) as a `frbenv.bifurcation.arclength.Family`:
    fixed-step flows (one step, ``fixed_step_s`` or min(20 µs, 1/12 revolution at ``max_rpm``), for the
    whole branch: a smooth family of discrete maps), the arc Jacobians from the variational equations
    (`frbenv.nonlinear.flow.Flow.tangent`, with the speed derivative as one more direction; forward
    differences for flows without them; an iterate above ``SPEED_CAP`` × the top speed has diverged). The state
    scale is that of Newton shooting at ``ref_rpm``; ``amplitude`` the scaled size of the rings on a
    circular orbit of the outer clearance (whirl orbits come to about half of it in this norm).

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    ref_rpm, max_rpm : float
        The reference speed of the state scale and the branch's top speed, rpm.
    contact_limit : float
        The film eccentricity ratio counted as contact.
    fixed_step_s : float, optional
        s.
    cache : int
        Flows kept, by speed.
    """

    def __init__(self, design, ref_rpm: float, max_rpm: float, *, contact_limit: float = 0.98,
                 fixed_step_s: float | None = None, cache: int = 6):
        from frbenv.bifurcation.limit_cycle import DEFAULT_STEP_S, SHOOT_NEWTON_TOL
        from frbenv.bifurcation.shooting import SCALE_ATOL, section_index
        from frbenv.nonlinear.settings import SolverSettings
        self.design = design
        self.contact_limit = float(contact_limit)
        self._p_cap = SPEED_CAP * max(float(ref_rpm), float(max_rpm), float(design.max_speed_rpm))
        rev = 60.0 / float(max(ref_rpm, max_rpm))
        self._solver = SolverSettings(fixed_step_s=fixed_step_s or min(DEFAULT_STEP_S, rev / 12.0))
        self._newton_tol = SHOOT_NEWTON_TOL
        self._flows: dict = {}
        self._arc_rows: dict = {}          # (start state bytes, duration, p) -> rows of the last arcs
        self._base = None
        self._cache = int(cache)
        ref = self.flow(ref_rpm)
        self.n, self.section = ref.n, section_index(ref)
        self.scale = ref.atol * SCALE_ATOL
        dev = np.zeros(ref.n)
        for k, b in enumerate(design.floating_ring_bearings):
            j = 2 * ref.nm + 4 * k
            dev[j] = dev[j + 1] = b.outer_clearance_m
            dev[j + 2] = dev[j + 3] = 0.25 * ref.omega * b.outer_clearance_m
        self.amplitude = float(np.linalg.norm(dev / self.scale))

    def flow(self, rpm: float):
        """The fixed-step `frbenv.nonlinear.flow.Flow` at ``rpm`` (a few kept)."""
        from frbenv.nonlinear.flow import Flow
        key = float(rpm)
        f = self._flows.get(key)
        if f is None:
            if len(self._flows) >= self._cache:
                self._flows.pop(next(iter(self._flows)))
            if self._base is None:
                self._base = Flow(self.design, key, contact_limit=self.contact_limit, solver=self._solver,
                                  newton_tol=self._newton_tol)
            f = self._flows[key] = self._base.at_speed(key)
        return f

    def arc(self, y, duration, p, jacobian: bool = False):
        """The flow map over ``duration`` (s) at ``p`` rpm and its Jacobian; ConvergenceError on a stop."""
        from frbenv.bifurcation.shooting import monodromy
        if not 0 < p <= self._p_cap:
            raise ConvergenceError(f"a Newton iterate reached a speed of {p:.0f} rpm")
        f = self.flow(p)
        if jacobian and f.tangent_supported:
            r, M = f.tangent(y, duration, n_samples=ARC_SAMPLES)
            self._keep_rows(y, duration, p, r)
        else:
            r, M = f.integrate(y, duration), None
        if not r.completed:
            raise ConvergenceError(f"an arc at {p:.0f} rpm stopped ({r.stop_reason}, peak eccentricity "
                                   f"{r.peak_eccentricity.max():.3f})")
        if jacobian and M is None:
            D = self.scale
            M = monodromy(f, np.asarray(y, dtype=float), duration, r.y, D) * D[:, None] / D[None, :]
        return r.y, M

    def arc_with_param(self, y, duration, p):
        """(end, its Jacobian, ∂end/∂p per rpm) of the flow map over ``duration`` (s) at ``p`` rpm,
        the speed derivative from the variational equations (one more direction); ∂end/∂p None for
        flows without them. ConvergenceError on a stop."""
        f = self.flow(p) if 0 < p <= self._p_cap else None
        if f is None or not f.speed_derivative_supported:      # thermal rings: a difference in speed
            return (*self.arc(y, duration, p, True), None)
        r, M, dy = f.tangent(y, duration, speed_derivative=True, n_samples=ARC_SAMPLES)
        if not r.completed:
            raise ConvergenceError(f"an arc at {p:.0f} rpm stopped ({r.stop_reason}, peak eccentricity "
                                   f"{r.peak_eccentricity.max():.3f})")
        self._keep_rows(y, duration, p, r)
        return r.y, M, dy

    def _keep_rows(self, y, duration, p, r) -> None:
        """Keep the output rows of a completed arc (the last 32 arcs: 8 orbits of 4), for `cycle`."""
        if not r.completed:
            return
        if len(self._arc_rows) >= 32:
            self._arc_rows.pop(next(iter(self._arc_rows)))
        self._arc_rows[(np.asarray(y, dtype=float).tobytes(), float(duration), float(p))] = r.rows

    def derivative(self, y, p) -> np.ndarray:
        """dy/dt of the model at ``p`` rpm."""
        return self.flow(p).derivative(y)

    def equilibrium(self, p) -> np.ndarray:
        """The static equilibrium of the model at ``p`` rpm."""
        return self.flow(p).y_eq

    def field_jacobian(self, y, p) -> np.ndarray:
        """∂f/∂y (the variational kernels' analytic Jacobians; central differences without them)."""
        f = self.flow(p)
        if f.tangent_supported:
            JE, JI = f.jacobians(y)
            return JE + JI
        return super().field_jacobian(y, p)

    def cycle(self, point, wall_s: float = 0.0):
        """The `frbenv.bifurcation.limit_cycle.LimitCycle` of an ArcPoint (its orbit sampled
        over one period for the amplitudes, eccentricities and ring speeds: the rows of its own arcs
        where its Jacobian was just taken, ARC_SAMPLES per arc, else one integration with the same
        m × (ARC_SAMPLES − 1) + 1 rows, which agree with them to ~1e-11 relative;
        ``min_logdec`` NaN, set by `arclength_branches` for the whole branch at once)."""
        from frbenv.bifurcation.limit_cycle import LimitCycle, _orbit_metrics
        rpm = point.param
        f = self.flow(rpm)
        m = len(point.states)
        arcs = [self._arc_rows.get((np.asarray(Y, dtype=float).tobytes(), float(point.period / m), float(rpm)))
                for Y in point.states]
        if all(a is not None for a in arcs):
            rows = np.concatenate([arcs[0]] + [a[1:] for a in arcs[1:]])
        else:
            rows = f.integrate(point.y0, point.period, n_samples=m * (ARC_SAMPLES - 1) + 1).rows
        pp, emax, ratio = _orbit_metrics(f, rows, self.design)
        return LimitCycle(speed_rpm=rpm, exists=True, kind="periodic", stable=point.stable,
                          period_s=point.period, frequency_hz=1.0 / point.period, peak_to_peak=pp,
                          station_nodes=dict(self.design.stations), max_eccentricity=emax,
                          ring_speed_ratio=ratio, floquet_multipliers=point.multipliers,
                          residual=point.residual, min_logdec=math.nan,
                          wall_s=wall_s, iterations=point.iterations, state=point.y0.copy(),
                          trivial_index=point.trivial_index, floquet_tol=point.floquet_tol)


def _max_ecc(c) -> float:
    return max(e for b in c.max_eccentricity.values() for e in b.values())


def _finish(design, cycles, points) -> list:
    """The cycles with the stability and multipliers their points got after tracing
    (arclength._fill_stability) and the linear screen's min log dec at their speeds (one batch)."""
    import dataclasses
    import warnings

    from frbenv.linear.batch import screen_batch
    from frbenv.linear.labels import UndampedModeWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UndampedModeWarning)
        lin = screen_batch(design, [{}] * len(cycles), [c.speed_rpm for c in cycles], threads=1)
    return [dataclasses.replace(c, stable=q.stable, floquet_multipliers=q.multipliers, trivial_index=q.trivial_index,
                                floquet_tol=q.floquet_tol, min_logdec=float(m.min_logdec))
            for c, q, m in zip(cycles, points, lin)]


def _trace(fam, start, system, hopf, lo, hi, ds_max, origin, lc_kw, progress, max_points=MAX_ORBITS,
           parent=None):
    """One arclength branch from ``start`` as a continuation.Branch."""
    from frbenv.bifurcation.continuation import Branch
    cycles = {}                    # by arclength (orbits added after tracing get theirs below)
    t_last = [time.perf_counter()]

    def on_point(q):
        now = time.perf_counter()
        c = fam.cycle(q, now - t_last[0])
        t_last[0] = now
        cycles[q.s] = c
        if progress:
            print(f"  {q.param:9.0f} rpm  {c.frequency_hz:7.2f} Hz  {'stable' if c.stable else 'unstable'}"
                  f"{'  (jump)' if q.jump else ''}", file=sys.stderr, flush=True)
        if _max_ecc(c) >= lc_kw.get("contact_limit", 0.98):
            return "contact: a film reached the contact limit on the orbit"
        return None

    ab = continue_orbits(fam, start, system, lo, hi, ds=ds_max / 4, ds_min=ds_max * MIN_STEP_SHARE,
                         ds_max=ds_max, on_point=on_point, tol=SHOOT_TOL, max_points=max_points,
                         min_size=0.75 * HOPF_START_AMPLITUDE * fam.amplitude, predictor=PREDICTOR)
    cycles = _finish(fam.design, [cycles[q.s] if q.s in cycles else fam.cycle(q) for q in ab.points], ab.points)
    folds = tuple({"speed_rpm": f["param"], "period_s": f["period"], "frequency_hz": 1.0 / f["period"],
                   "after": f["after"], "s": f["s"]} for f in ab.folds)
    jumps = tuple({"speed_rpm": j["param"], "from_rpm": j["from_param"], "index": j["index"],
                   "period_change": j["period_change"]} for j in ab.jumps)
    p0 = ab.points[0]
    direction = "up" if len(ab.points) < 2 or ab.points[1].param >= p0.param else "down"
    end = {"upper parameter bound reached": "stop speed reached",
           "lower parameter bound reached": "start speed reached"}.get(ab.end, ab.end)
    return Branch(hopf=hopf, direction=direction, cycles=tuple(cycles), end=end, method="pseudo-arclength",
                  origin=origin, arclength=tuple(q.s for q in ab.points),
                  dp_ds=tuple(q.dp_ds for q in ab.points), jumps=jumps, located_folds=folds, parent=parent,
                  stats={"steps": ab.steps, "rejected": ab.rejected, "residuals": ab.residuals,
                         "jacobians": ab.jacobians, "wall_s": ab.wall_s,
                         "max_correction_ratio": ab.max_correction}), ab


def _doubled(fam, system, ab, index, hopf, lo, hi, ds_max, lc_kw, progress) -> list:
    """The doubled-period branches at the period-doubling points of ``ab`` (the ``index``-th branch
    of the diagram) where a stable orbit loses its stability as the speed rises: module docstring."""
    from frbenv.bifurcation.period_doubling import doubled_start, locate_period_doubling, period_doubling_points
    out = []
    for i, k in period_doubling_points(ab.points):
        if len(out) >= MAX_PD_BRANCHES:
            break
        a, b = ab.points[i], ab.points[k]
        lo_q, hi_q = (a, b) if a.param <= b.param else (b, a)
        if not (lo_q.stable and not hi_q.stable):
            continue                      # only where a stable orbit loses its stability as the speed rises
        pd = locate_period_doubling(system, ab.points, i, k, tol=SHOOT_TOL)
        if pd is None:
            continue
        start = None
        for step in (PD_START_STEP, PD_START_STEP / 2):
            try:
                start, sys2 = doubled_start(system, pd, step=step, tol=SHOOT_TOL)
                break
            except ConvergenceError:
                continue
        if start is None:
            continue
        parent = {"branch": index, "speed_rpm": pd.param, "period_s": pd.period, "multiplier": pd.multiplier,
                  "residual": pd.residual, "kind": "period-doubling"}
        br, _ = _trace(fam, start, sys2, hopf, lo, hi, ds_max, f"period doubling at {pd.param:.0f} rpm", lc_kw,
                       progress, max_points=PD_MAX_ORBITS, parent=parent)
        out.append(br)
    return out


def arclength_branches(design, hopf, lo: float, hi: float, *, step_rpm: float, lc_kw: dict,
                       progress: bool = False, period_doubling: bool = False, first_index: int = 0) -> list:
    """The branch from the HopfPoint ``hopf`` (module docstring) traced over [``lo``, ``hi``] rpm,
    steps up to ``step_rpm`` (in the metric of `frbenv.bifurcation.arclength`, p_ref the Hopf
    speed), and any settled-fallback branches after it: a list of continuation.Branch.
    ``period_doubling``: also the doubled-period branches (module docstring), after their parent;
    ``first_index``: the diagram's index of the first branch returned (their parents' ``branch``).

    Parameters
    ----------
    design : Design
    hopf : HopfPoint
        Its ``model_speed_rpm`` (else ``speed_rpm``) and ``frequency_hz`` start the branch.
    lo, hi : float
        The speed range, rpm.
    step_rpm : float
    lc_kw : dict
        Keyword arguments of the `frbenv.bifurcation.limit_cycle.limit_cycle` calls (its
        ``contact_limit`` also ends a branch).
    progress : bool
        A line per orbit and per branch on stderr.
    period_doubling : bool
    first_index : int

    Returns
    -------
    list of Branch
    """
    from frbenv.bifurcation.limit_cycle import limit_cycle
    p_h = hopf.model_speed_rpm if math.isfinite(getattr(hopf, "model_speed_rpm", math.nan)) else hopf.speed_rpm
    p_h = min(max(p_h, lo), hi)
    fam = RotorFamily(design, p_h, hi,
                      contact_limit=lc_kw.get("contact_limit", 0.98))
    ds_max = step_rpm / p_h
    origin = "hopf"
    try:
        start, system = hopf_start(fam, p_h, 2 * math.pi * hopf.frequency_hz, amplitude=HOPF_START_AMPLITUDE)
        if not lo <= start.param <= hi:
            raise ConvergenceError(f"the first orbit lies at {start.param:.0f} rpm, outside the range")
    except ConvergenceError:
        start = None
        for frac in (0.25, 0.5, 1.0):
            rpm = p_h + frac * step_rpm
            if rpm > hi:
                continue
            c = limit_cycle(design, rpm, start="large", **lc_kw)
            if c.exists:
                try:
                    start, system = first_point(fam, c.state, c.period_s, rpm, p_ref=p_h)
                    origin = "cold start"
                    break
                except ConvergenceError:
                    continue
        if start is None:
            return []
    out = []
    for _ in range(MAX_FALLBACKS + 1):
        br, ab = _trace(fam, start, system, hopf, lo, hi, ds_max, origin, lc_kw, progress)
        out.append(br)
        if period_doubling:
            out += _doubled(fam, system, ab, first_index + len(out) - 1, hopf, lo, hi, ds_max, lc_kw, progress)
        if progress:
            print(f"branch from {hopf.speed_rpm:.0f} rpm ({hopf.family}, {origin}): {len(br.cycles)} orbits, "
                  f"{len(br.located_folds)} folds, {len(br.jumps)} jumps; {br.end}", file=sys.stderr, flush=True)
        if not br.end.startswith("continuation stopped") or len(ab.points) < 2:
            break
        last, before = ab.points[-1], ab.points[-2]
        up = last.param >= before.param
        nxt = last.param + (1 if up else -1) * 0.5 * step_rpm
        if not lo <= nxt <= hi:
            break
        try:
            c = limit_cycle(design, nxt, start=br.cycles[-1], settle_periods=30.0, **lc_kw)
        except ConvergenceError:
            break
        if not c.exists:
            break
        try:
            start, system = first_point(fam, c.state, c.period_s, nxt, direction=1.0 if up else -1.0, p_ref=p_h)
        except ConvergenceError:
            break
        origin = "settled fallback (not joined to the branch before it)"
    return out
