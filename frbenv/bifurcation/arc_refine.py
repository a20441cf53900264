"""Orbits added to a traced branch (`frbenv.bifurcation.arclength.continue_orbits`) where a
multiplier crossing of the unit circle between two neighbouring orbits cannot be classified from
them: the multiplier outside the circle at one end is real and its partner at the other end complex
(or the reverse), so that the pair changed its kind within the step (two real multipliers meeting
and leaving as a complex pair, next to a fold, ...) and the crossing's kind (fold, branch point,
period doubling or Neimark–Sacker) and place are not determined by the two. The interval is split
at the middle of their chord (an orbit on the hyperplane ⟨c, x − x_a⟩ = L/2, the corrector from
their Jacobians' mean, with its exact Jacobian and multipliers), down to ``REFINE_DEPTH`` levels.
Longer steps (fewer corrector iterations per step) cost nothing where the multipliers keep their
kinds."""
from __future__ import annotations

import numpy as np

from frbenv.bifurcation.arc_system import _chord, _point

__all__ = ["refine_crossings", "REFINE_DEPTH"]

#: an undetermined crossing is bisected at most this many times
REFINE_DEPTH = 3
#: a multiplier with |Im μ| above this share of |μ| is complex (as frbenv.bifurcation.events)
COMPLEX_SHARE = 0.05


def _nontrivial(q) -> np.ndarray:
    return np.delete(np.asarray(q.multipliers, dtype=complex), q.trivial_index)


def _undetermined(a, b) -> bool:
    """Whether a pair of multipliers crosses the circle between orbits a and b and changes its kind
    (real / complex) doing so."""
    from frbenv.bifurcation.events import _pairs
    if not (a.multipliers and b.multipliers) or b.jump:
        return False
    ma, mb = _nontrivial(a), _nontrivial(b)
    edge = 1.0 + max(a.floquet_tol, b.floquet_tol)
    for ia, ib in _pairs(ma, mb):
        ra, rb = abs(ma[ia]), abs(mb[ib])
        if (ra < edge) == (rb < edge):
            continue
        ca = abs(ma[ia].imag) > COMPLEX_SHARE * ra
        cb = abs(mb[ib].imag) > COMPLEX_SHARE * rb
        if ca != cb:
            return True
    return False


def _middle(sys_, a, b, tol):
    """The orbit half way along the chord of a and b, or None when the corrector fails."""
    chord = _chord(sys_, a, b)
    if chord is None:
        return None
    dx, L, c, row = chord
    J = 0.5 * (a.jac + b.jac)
    x, J, it, reason = sys_.correct(a.x + 0.5 * dx, row, row @ a.x + 0.5 * L, J, tol)
    if reason:
        return None
    s = a.s + sys_.norm(x - a.x)
    if not a.s < s < b.s:
        return None
    return _point(sys_, x, J, s, c, it, step=float(sys_.norm(x - a.x)))


def _split(sys_, a, b, tol, depth) -> list:
    """[orbits added between a and b ..., b]."""
    if depth <= 0 or not _undetermined(a, b):
        return [b]
    q = _middle(sys_, a, b, tol)
    if q is None:
        return [b]
    return _split(sys_, a, q, tol, depth - 1) + _split(sys_, q, b, tol, depth - 1)


def refine_crossings(sys_, pts: list, folds: list, jumps: list, tol: float) -> tuple[list, list, list]:
    """A branch's orbits with orbits added where a crossing is undetermined (module docstring).

    Parameters
    ----------
    sys_ : the branch's extended system
    pts : list of ArcPoint
        The orbits in the order traced (with their exact Jacobians).
    folds, jumps : list of dict
        As `frbenv.bifurcation.arc_system.ArcBranch` holds them.
    tol : float
        Corrector tolerance.

    Returns
    -------
    (points, folds, jumps)
        The folds' ``after`` (the orbit before the sign change of dp/ds) and the jumps' ``index``
        (the orbit reached) renumbered to the new points.
    """
    out = [pts[0]]
    new_index = {0: 0}
    for i in range(1, len(pts)):
        out += _split(sys_, out[-1], pts[i], tol, REFINE_DEPTH)
        new_index[i] = len(out) - 1
    if len(out) == len(pts):
        return pts, folds, jumps
    folds = [dict(f) for f in folds]
    for f in folds:
        lo, hi = new_index[f["after"]], new_index[f["after"] + 1]
        after = lo
        for j in range(lo, hi):
            if out[j].dp_ds * out[j + 1].dp_ds < 0:
                after = j
                break
        f["after"] = after
    jumps = [dict(j, index=new_index[j["index"]]) for j in jumps]
    return out, folds, jumps
