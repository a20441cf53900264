"""Pseudo-arclength continuation of periodic orbits in one parameter (the speed), on any family of
autonomous flows (`frbenv.bifurcation.families`): the run-up model
(`frbenv.bifurcation.rotor_branch.RotorFamily`) or a plain Python vector field
(`FieldFamily`). The extended system, its corrector and the fold location are in
`frbenv.bifurcation.arc_system`; the predictor, the step control and the loop here.

Unknowns ``x = (Y/D, T/T_ref, p/p_ref)``: the start states Y of ``m`` arcs of the orbit (multiple
shooting as `frbenv.bifurcation.shooting`; D the family's state scale), the period T and the
parameter p. Equations: each arc φ_{T/m}(Y_i; p) ends on Y_{i+1} (cyclically), the phase condition
Y_0[k] = 0 (k = ``Family.section``) and the **pseudo-arclength condition** ⟨t, x − x₀⟩ = Δs, t the
unit secant through the last two orbits (at the first orbit the tangent: the null vector of the
Jacobian), in the metric

    ‖Δx‖² = ‖ΔY/D‖² / (m A²) + (ΔT/T_ref)² + (Δp/p_ref)²

(A: ``Family.amplitude``, a typical orbit size in scaled units; T_ref, p_ref: the first orbit's
period and parameter). On a flat branch Δs ≈ Δp/p_ref.

* **Predictor**: the secant (``predictor="tangent"``: the tangent of the last orbit, the null vector
  of its exact Jacobian); the tangent when the secant and the new orbit's tangent disagree by more
  than ``ANGLE_TARGET_RAD``, after a flagged jump, and when the secant's corrector fails.
* **Corrector**: Newton on the extended system from the exact Jacobians of the last two orbits
  extrapolated linearly along the branch to the predictor (a chord; arc Jacobians from the family's
  variational equations, ∂/∂p from them too where the family gives it, else by a forward
  difference), Broyden updates while each step halves ‖F‖,
  one fresh exact Jacobian when a step does not (then the step is halved instead); a trial is
  accepted only if it lowers ‖F‖; a Newton step below the tolerance is taken without its residual
  (the orbit's exact Jacobian evaluates it).
* **Refinement**: where a multiplier pair crosses the unit circle and changes between real and
  complex within a step, orbits are added between (`frbenv.bifurcation.arc_refine`), so that
  the crossing's kind is determined by neighbouring orbits.
* **Step control**: Δs × ``ANGLE_TARGET_RAD``/α (α the step's turning angle: its secant against its
  predictor, and the tangents at its two ends; within [0.5, ``MAX_GROWTH``]), shrunk by
  ``NEWTON_TARGET``/iterations when the corrector needed more, no growth right after a rejected
  step, and after a corrector failure at Δs_f below ``FAIL_SHARE`` × Δs_f (that bound relaxing by
  ``FAIL_RELAX`` per step); within [Δs_min, Δs_max]. A step whose speed moved against both end tangents (a fold pair
  inside it) or that turned by more than ``ANGLE_MAX_RAD`` is halved.
* **Jumps**: a step is rejected and halved when the corrected orbit lies farther than
  ``CORRECTION_RATIO`` × Δs from its predictor, when the period changes by more than
  ``PERIOD_JUMP_RATIO`` × Δs × T_ref, or when the secant turns by more than ``ANGLE_MAX_RAD``. At
  Δs_min such a step is kept and flagged as a **branch jump** (``ArcPoint.jump``): never a
  bifurcation; the predictor restarts from the tangent.
* **Folds**: the parameter component of the tangent changes sign between two orbits. The fold is
  located on the curve between them (orbits on the hyperplanes ⟨c, x − x_a⟩ = σ along their chord
  c; the extremum of p(σ) from a Hermite cubic, then parabolas through the three nearest solves),
  reported (``ArcBranch.folds``) and passed: the branch continues back.
* **Floquet multipliers** of every orbit from its exact monodromy (the product of the arc
  Jacobians; with ``exact_every`` > 1 of every that many and wherever the stability may change
  between them), the trivial one by its eigenvector's alignment with f(y₀), the stability tolerance
  max(FLOQUET_TOL, 3 |μ_trivial − 1|) (as `frbenv.bifurcation.limit_cycle.limit_cycle`).
"""
from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from frbenv.bifurcation.arc_system import (ArcBranch, ArcPoint, _fill_stability, _locate_fold, _point, _start_states,
                                           _System)
from frbenv.bifurcation.arc_refine import refine_crossings
from frbenv.bifurcation.families import Family, FieldFamily
from frbenv.model.errors import ConvergenceError, InputError

__all__ = ["Family", "FieldFamily", "ArcPoint", "ArcBranch", "first_point", "hopf_start", "continue_orbits",
           "CORRECTION_RATIO", "PERIOD_JUMP_RATIO", "ANGLE_MAX_RAD"]

#: a corrected orbit farther than this × Δs (metric of the module docstring) from its predictor is a jump
CORRECTION_RATIO = 0.5
#: a step whose period change |ΔT|/T_ref exceeds this × Δs is a jump
PERIOD_JUMP_RATIO = 1.0
#: secants that turn by more than this (rad) between two steps: the step is rejected
ANGLE_MAX_RAD = 0.9
#: the step control aims at this angle between successive secants (rad)
ANGLE_TARGET_RAD = 0.45
#: ... and at this many corrector iterations
NEWTON_TARGET = 6
#: a step grows at most by this factor
MAX_GROWTH = 2.0
#: after a corrector failure at Δs the steps stay below this × Δs, that bound growing by FAIL_RELAX a step
FAIL_SHARE = 0.8
FAIL_RELAX = 1.25
#: an orbit smaller than this × Family.amplitude (scaled) has collapsed onto the equilibrium
COLLAPSE_RATIO = 1e-3


def _chord(sys_, pts: list, x_pred) -> np.ndarray:
    """The corrector's starting matrix at ``x_pred``: the last orbit's exact Jacobian, extrapolated
    linearly along the branch through the exact Jacobian of the orbit before it (J changes smoothly
    along the curve: the chord's error falls from O(Δs) to O(Δs²)), by the projection of the step on
    their secant, within [0, MAX_GROWTH]; the last one alone without two exact ones (or across a jump)."""
    a = pts[-1]
    if len(pts) < 2 or a.jump:
        return a.jac
    b = pts[-2]
    if not (a.multipliers and b.multipliers) or a.jac is None or b.jac is None:
        return a.jac
    d = a.x - b.x
    dd = sys_.dot(d, d)
    if not dd > 0:
        return a.jac
    r = min(MAX_GROWTH, max(0.0, sys_.dot(x_pred - a.x, d) / dd))
    return a.jac + r * (a.jac - b.jac)


def first_point(family: Family, y0, period, param, *, direction: float = 1.0, segments: int = 4,
                tol: float = 1e-7, max_iter: int = 15, fix: str = "param", value: float | None = None,
                p_ref: float | None = None, T_ref: float | None = None):
    """The first orbit of a branch from a guess (``y0`` near the section, ``period``, ``param``), by
    Newton with ``fix`` held: "param" (p = ``param``: a periodic orbit at that parameter) or an index
    of the state (y0[j] = ``value``: an orbit of that amplitude, p free). Returns (ArcPoint, system)
    with its tangent oriented so that p grows with ``direction`` > 0 (fix "param") or the fixed
    component grows (an index); raises ConvergenceError when Newton fails.

    Returns
    -------
    (ArcPoint, system)
        The orbit and the branch's extended system (for `continue_orbits`).

    Raises
    ------
    ConvergenceError
        Newton failed.
    """
    m = int(segments)
    p_ref = abs(float(param) if p_ref is None else float(p_ref))
    T_ref = float(period) if T_ref is None else float(T_ref)
    sys_ = _System(family, m, T_ref, p_ref if p_ref > 0 else 1.0)
    Y = _start_states(family, np.asarray(y0, dtype=float), float(period), float(param), m)
    x = sys_.pack(Y, float(period), float(param))
    row = np.zeros(sys_.N + 1)
    if fix == "param":
        row[-1] = 1.0
        rhs = float(param) / sys_.p_ref
        orient = np.zeros(sys_.N + 1)
        orient[-1] = 1.0 if direction >= 0 else -1.0
    else:
        j = int(fix)
        row[j] = 1.0
        rhs = float(value) / sys_.D[j]
        orient = np.zeros(sys_.N + 1)
        orient[j] = 1.0
    x, J, it, reason = sys_.correct(x, row, rhs, None, tol, max_iter)
    if reason:
        raise ConvergenceError(f"first orbit: {reason}")
    return _point(sys_, x, J, 0.0, orient, it), sys_


def hopf_start(family: Family, param, omega, *, amplitude: float = 0.05, segments: int = 4,
               tol: float = 1e-7, max_iter: int = 15):
    """The first orbit of the branch born at a Hopf point near ``param`` (whirl ``omega``, rad/s):
    the equilibrium plus ``amplitude`` × ``Family.amplitude`` along the critical eigenvector of
    ∂f/∂y, solved with that amplitude held and p free (so the orbit is found on whichever side of the
    Hopf point it exists, sub- or supercritical). The tangent points away from the equilibrium.
    Returns (ArcPoint, system); raises ConvergenceError when Newton fails.

    Returns
    -------
    (ArcPoint, system)
        The orbit and the branch's extended system (for `continue_orbits`).

    Raises
    ------
    ConvergenceError
        The linearisation has no oscillating mode, or Newton failed.
    """
    y_eq = family.equilibrium(param)
    D = np.asarray(family.scale, dtype=float)
    A = family.field_jacobian(y_eq, param)
    lam, V = np.linalg.eig(A / D[:, None] * D[None, :])
    up = np.flatnonzero(lam.imag > 0)
    if up.size == 0:
        raise ConvergenceError("hopf_start: the linearisation has no oscillating mode")
    i = up[np.argmin(np.abs(lam[up] - 1j * omega))]
    q = V[:, i]                                   # scaled units
    k = family.section
    rot = 1j * np.conj(q[k]) / abs(q[k]) if abs(q[k]) > 1e-12 * np.max(np.abs(q)) else 1.0
    v = (q * rot).real                            # v[k] = 0: on the section
    j = int(np.argmax(np.abs(v)))
    v = v / v[j] * amplitude * family.amplitude / math.sqrt(max(np.sum(v * v) / v[j] ** 2, 1.0))
    y0 = y_eq + v * D
    T = 2 * math.pi / float(lam[i].imag)
    return first_point(family, y0, T, param, segments=segments, tol=tol, max_iter=max_iter, fix=str(j),
                       value=float(y0[j]))


def continue_orbits(family: Family, start: ArcPoint, system, p_min: float, p_max: float, *,
                    ds: float = 0.02, ds_min: float = 1e-4, ds_max: float = 0.1, max_points: int = 400,
                    tol: float = 1e-7, on_point=None, locate_folds: bool = True,
                    min_size: float | None = None, exact_every: int = 1, predictor: str = "secant",
                    extrapolate: bool = True, refine: bool = True) -> ArcBranch:
    """Follow the branch of periodic orbits from ``start`` (with its ``system``, from
    `first_point` or `hopf_start`) along its tangent, by pseudo-arclength continuation
    (module docstring), until the parameter leaves [``p_min``, ``p_max``] (the last orbit is solved at
    the bound), the orbit collapses onto the equilibrium (its scaled size below ``min_size``, default
    ``COLLAPSE_RATIO`` × ``Family.amplitude``: the branch is back at a Hopf point), ``max_points``
    orbits, a failure of the corrector at ``ds_min``, or ``on_point(point)`` returns a reason to stop
    (e.g. a contact). ``ds``/``ds_min``/``ds_max``: steps in the module's metric. ``exact_every``: the
    exact Jacobian (and the Floquet multipliers) at every that many orbits at least, the corrector's
    Broyden matrix in between; afterwards every orbit where the stability may change gets its
    multipliers (`_fill_stability`), so that each change is bracketed by neighbouring orbits.
    ``extrapolate``: the corrector's chord is the exact Jacobians of the last two orbits extrapolated
    to the predictor (`_chord`; False: the last orbit's). ``refine``: orbits added where a
    multiplier pair crosses the unit circle and changes between real and complex within a step
    (`frbenv.bifurcation.arc_refine.refine_crossings`; ``on_point`` is not called for them).

    Returns
    -------
    ArcBranch

    Raises
    ------
    InputError
        ``p_min`` not below ``p_max``, steps not 0 < ``ds_min`` <= ``ds`` <= ``ds_max``, or an
        unknown ``predictor`` ("secant" or "tangent").
    """
    t0 = time.perf_counter()
    if not p_min < p_max:
        raise InputError(f"p_min {p_min!r} must be below p_max {p_max!r}")
    if not 0 < ds_min <= ds <= ds_max:
        raise InputError(f"steps must satisfy 0 < ds_min <= ds <= ds_max, got {ds_min!r}, {ds!r}, {ds_max!r}")
    if predictor not in ("secant", "tangent"):
        raise InputError(f"predictor must be 'secant' or 'tangent', got {predictor!r}")
    use_tangent = predictor == "tangent"
    sys_ = system
    pts = [start]
    folds, jumps = [], []
    steps = rejected = 0
    max_corr = 0.0
    pred = start.tangent
    end = f"{max_points} orbits"
    lo, hi = p_min / sys_.p_ref, p_max / sys_.p_ref
    since_exact = 0
    rejected_before = 0
    ds_fail = None                 # the smallest step whose corrector failed lately
    reject_reasons: dict = {}
    stop = on_point(start) if on_point is not None else None
    if stop:
        end = stop
    retried = False                # the tangent predictor tried after the secant failed
    while not stop and len(pts) < max_points:
        a = pts[-1]
        t = a.tangent if retried else pred
        x_pred = a.x + ds * t
        bound = None
        if x_pred[-1] > hi and t[-1] > 0:
            bound = hi
        elif x_pred[-1] < lo and t[-1] < 0:
            bound = lo
        if bound is not None:                     # the last orbit: at the bound exactly
            x_pred = a.x + (bound - a.x[-1]) / (x_pred[-1] - a.x[-1]) * ds * t
            row = np.zeros(sys_.N + 1)
            row[-1] = 1.0
            rhs = bound
        else:
            row = t * sys_.w
            rhs = row @ a.x + ds
        x, J, it, reason = sys_.correct(x_pred, row, rhs, _chord(sys_, pts, x_pred) if extrapolate else a.jac, tol)
        smallest = ds / 2 < ds_min
        ok = not reason
        if ok:
            dist = sys_.norm(x - x_pred) / ds
            step_len = sys_.norm(x - a.x)
            turn = math.acos(max(-1.0, min(1.0, sys_.dot(x - a.x, t) / max(step_len, 1e-300))))
            jumped = bool(dist > CORRECTION_RATIO or abs(x[-2] - a.x[-2]) > PERIOD_JUMP_RATIO * ds)
            ok = smallest or not (jumped or turn > ANGLE_MAX_RAD)
        if not ok:
            why = "corrector" if reason else ("jump" if jumped else "turn")
            reject_reasons[why] = reject_reasons.get(why, 0) + 1
            if not retried and t is not a.tangent:
                retried = True            # the secant may lead astray after a sharp turn: the tangent
                rejected += 1
                continue
            retried = False
            if not smallest:
                if why == "corrector":
                    ds_fail = ds if ds_fail is None else min(ds_fail, ds)
                ds /= 2
                rejected += 1
                continue
            end = (f"continuation stopped: the corrector fails at the smallest step ({reason or 'no orbit'}) "
                   f"near p = {a.param:.6g}")
            break
        retried = False
        exact = jumped or bound is not None or since_exact + 1 >= exact_every or sys_.near_exact(x, 0.0)
        # the new tangent points along the step; across a jump, along the old tangent
        orient = a.tangent if jumped else (x - a.x) / max(step_len, 1e-300)
        try:
            b = _point(sys_, x, J, a.s + step_len, orient, it, exact=exact, jump=jumped, correction=dist,
                       step=ds)
        except ConvergenceError as e:
            end = f"continuation stopped: the Jacobian at p = {x[-1] * sys_.p_ref:.6g} fails ({e})"
            break
        since_exact = 0 if exact else since_exact + 1
        turn = max(turn, math.acos(max(-1.0, min(1.0, sys_.dot(a.tangent, b.tangent)))))
        dp = x[-1] - a.x[-1]
        hidden = a.tangent[-1] * b.tangent[-1] > 0 and dp * a.tangent[-1] < 0 and not smallest
        if hidden or (turn > ANGLE_MAX_RAD and not smallest):
            # p moved against both end tangents (a fold pair inside the step), or the tangent turned
            # more than a step can follow: halve
            reject_reasons["turn"] = reject_reasons.get("turn", 0) + 1
            ds /= 2
            rejected += 1
            continue
        b = dataclasses.replace(b, turn=float(turn))
        steps += 1
        if b.jump:
            jumps.append({"param": b.param, "index": len(pts), "from_param": a.param,
                          "period_change": float(b.period / a.period - 1.0), "correction": dist})
        else:
            max_corr = max(max_corr, dist)
            if locate_folds and a.dp_ds * b.dp_ds < 0 and not a.jump:
                fold = _locate_fold(sys_, a, b, tol)
                if fold is not None:
                    fold["after"] = len(pts) - 1
                    folds.append(fold)
        pts.append(b)
        # the secant predicts the next step, unless the curve turned away from it within this step
        secant = (x - a.x) / max(step_len, 1e-300)
        pred = b.tangent if (use_tangent or b.jump or sys_.dot(secant, b.tangent) < math.cos(ANGLE_TARGET_RAD)) \
            else secant
        stop = on_point(b) if on_point is not None else None
        if stop:
            end = stop
            break
        if bound is not None:
            end = "upper parameter bound reached" if bound == hi else "lower parameter bound reached"
            break
        if sys_.size(x) < (COLLAPSE_RATIO * family.amplitude if min_size is None else min_size):
            end = "the orbit collapsed onto the equilibrium (back at a Hopf point)"
            break
        f_it = min(1.0, max(0.5, NEWTON_TARGET / max(it, 1)))       # many iterations: shrink
        f_ang = min(MAX_GROWTH, max(0.5, ANGLE_TARGET_RAD / max(turn, 1e-6)))  # the turn sets the growth
        grow = max(0.5, f_it * f_ang)
        if rejected > rejected_before:            # no growth right after a rejected step
            grow = min(grow, 1.0)
        rejected_before = rejected
        ds = min(ds_max, max(ds_min, ds * grow))
        if ds_fail is not None:          # not back to a step whose corrector failed, until it relaxes
            ds = max(ds_min, min(ds, FAIL_SHARE * ds_fail))
            ds_fail *= FAIL_RELAX
            if ds_fail >= ds_max:
                ds_fail = None
    pts = _fill_stability(sys_, pts)
    if refine:
        pts, folds, jumps = refine_crossings(sys_, pts, folds, jumps, tol)
    return ArcBranch(points=tuple(pts), folds=tuple(folds), jumps=tuple(jumps), end=end, steps=steps,
                     rejected=rejected, residuals=sys_.residuals, jacobians=sys_.jacobians,
                     wall_s=time.perf_counter() - t0, max_correction=max_corr, rejected_by=reject_reasons)
