"""Natural-parameter continuation of the whirl orbit in speed (the diagram's former method, kept as
``bifurcation(..., continuation="natural")``): each orbit by Newton shooting
(`frbenv.bifurcation.limit_cycle.limit_cycle`) at the next speed from the previous one, the
step halved down to ``min_step_rpm`` when it fails. It cannot pass a fold: it stops there, or steps
onto a neighbouring orbit (a frequency step, flagged by `frbenv.bifurcation.events`).

When the direct start fails at the smallest step, an orbit settled from the last one a full step on
(30 whirl periods of integration, then shooting) is an attractor, not necessarily the continued orbit: it
ends the branch and starts a new one (``origin`` "settled fallback"), never joined to it.
"""
from __future__ import annotations

import sys

from frbenv.model.errors import ConvergenceError

__all__ = ["natural_branches"]

#: settled-fallback branches at most after a branch that stopped
MAX_FALLBACKS = 2


def _max_ecc(c) -> float:
    return max(e for b in c.max_eccentricity.values() for e in b.values())


def _trace(design, hopf, first, lo, hi, step, min_step, direction, lc_kw, origin):
    """(Branch, a settled orbit at the next speed or None): the branch from the LimitCycle ``first``
    in ``direction`` until lo/hi or a failure at the smallest step."""
    from frbenv.bifurcation.continuation import Branch
    from frbenv.bifurcation.limit_cycle import limit_cycle
    cycles = [first]
    sign = 1.0 if direction == "up" else -1.0
    h = step
    end = f"{'stop' if sign > 0 else 'start'} speed reached"
    settled = None
    far = None
    while True:
        cur = cycles[-1].speed_rpm
        if (sign > 0 and cur >= hi - 1e-6) or (sign < 0 and cur <= lo + 1e-6):
            break
        nxt = min(hi, cur + h) if sign > 0 else max(lo, cur - h)
        if h == step:
            far = nxt                    # where a settled fallback is tried (a full step on)
        try:
            c = limit_cycle(design, nxt, start=cycles[-1], settle_periods=0.0, max_iter=12, **lc_kw)
        except ConvergenceError as e:
            c, why = None, f"{e}"
        if c is None or not c.exists:
            if h / 2 >= min_step:
                h /= 2
                continue
            end = ("the orbit collapsed onto the equilibrium" if c is not None else
                   f"continuation stopped: Newton shooting from the last orbit fails at steps down to {min_step:g} "
                   f"rpm (a turning point, or the solver: {why})")
            if c is None:
                try:
                    s = limit_cycle(design, far, start=cycles[-1], settle_periods=30.0, max_iter=12, **lc_kw)
                    settled = s if s.exists else None
                except ConvergenceError:
                    settled = None
            break
        cycles.append(c)
        if _max_ecc(c) >= lc_kw.get("contact_limit", 0.98):
            end = "contact: a film reached the contact limit on the orbit"
            break
        h = min(step, 1.5 * h)
    return Branch(hopf=hopf, direction=direction, cycles=tuple(cycles), end=end, method="natural",
                  origin=origin), settled


def _first_cycle(design, hopf, lo, hi, step, direction, lc_kw):
    """The first orbit of a branch: above (up) or below (down) Ω_H, from a large orbit, then (up)
    from a small kick (near a supercritical Ω_H the kick grows too slowly to leave the
    equilibrium within the settling time, and shooting collapses onto it: measured on the
    baseline at Ω_H + 0.5 and + 1 krpm; the large start converges in 4–7 Newton iterations)."""
    from frbenv.bifurcation.limit_cycle import limit_cycle
    starts = ("large", None) if direction == "up" else ("large",)
    for frac in (0.5, 1.0, 2.0):
        rpm = hopf.speed_rpm + (frac * step if direction == "up" else -frac * step)
        if not lo <= rpm <= hi:
            continue
        for start in starts:
            try:
                c = limit_cycle(design, rpm, start=start, **lc_kw)
            except ConvergenceError:
                continue
            if c.exists:
                return c
    return None


def natural_branches(design, hopf, lo: float, hi: float, *, step_rpm: float, min_step_rpm: float, lc_kw: dict,
                     progress: bool = False) -> list:
    """The branches of the HopfPoint ``hopf`` by natural continuation over [``lo``, ``hi``] rpm: up,
    and for a subcritical point also down from a large-orbit start (its ``origin`` "large-orbit
    start": the outer branch, not the one born at the Hopf point); settled fallbacks as separate
    branches (module docstring). A list of continuation.Branch.

    Parameters
    ----------
    design : Design
    hopf : HopfPoint
    lo, hi : float
        The speed range, rpm.
    step_rpm, min_step_rpm : float
        The first step and the smallest after halving, rpm.
    lc_kw : dict
        Keyword arguments of every `frbenv.bifurcation.limit_cycle.limit_cycle` call.
    progress : bool
        A line per branch on stderr.

    Returns
    -------
    list of Branch
    """
    dirs = ["up"] + (["down"] if hopf.criticality == "subcritical" else [])
    out = []
    for d in dirs:
        first = _first_cycle(design, hopf, lo, hi, step_rpm, d, lc_kw)
        origin = "cold start" if d == "up" else "large-orbit start (the outer branch, not the Hopf point's own)"
        for _ in range(MAX_FALLBACKS + 1):
            if first is None:
                break
            br, first = _trace(design, hopf, first, lo, hi, step_rpm, min_step_rpm, d, lc_kw, origin)
            out.append(br)
            if progress:
                print(f"branch from {hopf.speed_rpm:.0f} rpm ({hopf.family}, {d}, {origin}): {len(br.cycles)} "
                      f"orbits, {br.end}", file=sys.stderr, flush=True)
            origin = "settled fallback (not joined to the branch before it)"
    return out
