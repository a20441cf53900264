"""Events along a periodic-orbit branch (frbenv.bifurcation.continuation.Branch): folds, branch points,
period doubling, Neimark–Sacker points, and branch jumps, which are flagged and never called
bifurcations.

* **Fold**: the speed turns along the branch (located by the pseudo-arclength continuation,
  `frbenv.bifurcation.arclength`); the branch continues back. A real multiplier passes +1 there:
  that crossing is the fold's, not a separate event.
* **Crossings** of the unit circle between two orbits with Floquet multipliers and no jump between
  them: the non-trivial multipliers of the two orbits are paired by least total distance (so that a
  second multiplier leaving while the first is outside is seen), and each pair whose modulus passes
  1 + the stability tolerance (the larger of the two orbits' ``floquet_tol``) is a crossing, located
  by linear interpolation of log|μ| along the branch and classified by the multiplier outside: a
  complex pair → **Neimark–Sacker** (the multipliers' angle frequency |arg μ|/(2πT), defined modulo
  1/T), real and negative → **period doubling**, real and positive away from a fold → **branch point**
  (transcritical or pitchfork: a real multiplier through +1 while the branch goes on).
  ``changes_stability``: the orbit gains or loses its stability there (on an already unstable orbit a
  crossing is a further multiplier leaving or returning).
* **Branch jumps**: the continuation's flagged steps (``Branch.jumps``), and on natural-parameter
  branches a frequency step that the neighbours' trend does not predict (``NATURAL_JUMP_RTOL``).
  Crossings across a jump are not reported (the two orbits are on different branches).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["branch_events", "NATURAL_JUMP_RTOL"]

#: natural continuation: a frequency more than this share away from the linear extrapolation of the
#: two orbits before it is a (possible) branch jump
NATURAL_JUMP_RTOL = 0.02
#: a multiplier with |Im μ| above this share of |μ| is complex
COMPLEX_SHARE = 0.05


def _tol(c) -> float:
    from frbenv.bifurcation.limit_cycle import FLOQUET_TOL
    t = getattr(c, "floquet_tol", math.nan)
    return t if math.isfinite(t) else FLOQUET_TOL


def _nontrivial(c) -> np.ndarray:
    mu = np.asarray(c.floquet_multipliers, dtype=complex)
    j = getattr(c, "trivial_index", -1)
    if mu.size == 0:
        return mu
    return np.delete(mu, j if 0 <= j < mu.size else int(np.argmin(np.abs(mu - 1.0))))


def _pairs(ma: np.ndarray, mb: np.ndarray):
    """Index pairs of the multipliers of two neighbouring orbits, by least total distance."""
    from scipy.optimize import linear_sum_assignment
    n = min(ma.size, mb.size)
    if n == 0:
        return []
    cost = np.abs(ma[:, None] - mb[None, :])
    r, c = linear_sum_assignment(cost)
    return list(zip(r, c))


def _natural_jumps(cycles) -> set:
    """Indices i of natural-continuation orbits whose frequency departs from the extrapolation of
    orbits i − 2, i − 1 by more than NATURAL_JUMP_RTOL."""
    out = set()
    for i in range(2, len(cycles)):
        a, b, c = cycles[i - 2], cycles[i - 1], cycles[i]
        if b.speed_rpm == a.speed_rpm or i - 1 in out:      # no trend through a flagged step
            continue
        pred = b.frequency_hz + (b.frequency_hz - a.frequency_hz) * (c.speed_rpm - b.speed_rpm) / (
            b.speed_rpm - a.speed_rpm)
        if abs(c.frequency_hz - pred) > NATURAL_JUMP_RTOL * b.frequency_hz:
            out.add(i)
    return out


def _fold_crossing(fold_after, i, k, mu_a, mu_b, tol) -> bool:
    """Whether a real multiplier's crossing of +1 between orbits i and k is a fold's: a fold lies
    between them, or next to them with the multiplier of the orbit beside it within 10 × tol of 1
    (the crossing of 1 + tol then falls one interval off the fold)."""
    for f in fold_after:
        if i <= f < k:
            return True
        if f == i - 1 and abs(abs(mu_a) - 1.0) < 10 * tol:
            return True
        if f == k and abs(abs(mu_b) - 1.0) < 10 * tol:
            return True
    return False


def branch_events(branch, index: int) -> tuple[list, list, list]:
    """(folds, secondary, jumps) of ``branch`` (the ``index``-th of a diagram), each a list of dicts
    with ``speed_rpm``, ``kind`` and ``branch`` (module docstring).

    Parameters
    ----------
    branch : Branch
        Its ``cycles`` with their Floquet multipliers, ``method``, ``located_folds`` and ``jumps``.
    index : int
        Its position in the diagram (each event's ``branch``).

    Returns
    -------
    (list of dict, list of dict, list of dict)
        Folds (with ``frequency_hz`` and ``after``), secondary bifurcations (with ``multiplier``
        [re, im], ``stabilising``, ``changes_stability``; a Neimark–Sacker point also
        ``frequency_hz`` and ``frequency_modulo_hz``, a period doubling ``frequency_hz``) and branch
        jumps.
    """
    cs = branch.cycles
    arclength = getattr(branch, "method", "natural") == "pseudo-arclength"
    folds = [{"speed_rpm": f["speed_rpm"], "kind": "fold (the speed turns; the branch continues back)",
              "frequency_hz": f["frequency_hz"], "branch": index, "after": f["after"]}
             for f in getattr(branch, "located_folds", ())]
    fold_after = {f["after"] for f in folds}
    if arclength:
        jump_at = {j["index"] for j in branch.jumps}
        jumps = [{"speed_rpm": j["speed_rpm"], "from_rpm": j["from_rpm"], "kind": "branch jump (flagged, not a "
                  "bifurcation: the corrector reached another orbit at the smallest step)",
                  "period_change": j["period_change"], "branch": index} for j in branch.jumps]
    else:
        jump_at = _natural_jumps(cs)
        jumps = [{"speed_rpm": cs[i].speed_rpm, "from_rpm": cs[i - 1].speed_rpm,
                  "kind": "possible branch jump (natural continuation: the frequency steps off the trend)",
                  "period_change": cs[i].period_s / cs[i - 1].period_s - 1.0, "branch": index}
                 for i in sorted(jump_at)]
    secondary = []
    known = [i for i, c in enumerate(cs) if len(c.floquet_multipliers) > 1]
    for i, k in zip(known[:-1], known[1:]):
        if any(j in jump_at for j in range(i + 1, k + 1)):
            continue
        a, b = cs[i], cs[k]
        edge = math.log(1.0 + max(_tol(a), _tol(b)))
        ma, mb = _nontrivial(a), _nontrivial(b)
        for ia, ib in _pairs(ma, mb):
            la, lb = math.log(max(abs(ma[ia]), 1e-300)), math.log(max(abs(mb[ib]), 1e-300))
            if (la < edge) == (lb < edge):
                continue
            mu = mb[ib] if lb >= edge else ma[ia]      # the multiplier outside the circle
            if mu.imag < 0 and abs(mu.imag) > COMPLEX_SHARE * abs(mu):
                continue                              # its conjugate reports the pair
            t = (edge - la) / (lb - la)
            rpm = a.speed_rpm + t * (b.speed_rpm - a.speed_rpm)
            rising = b.speed_rpm >= a.speed_rpm
            gets_stable = (la > edge) == rising
            n_out = (int(np.sum(np.abs(ma) > 1.0 + max(_tol(a), _tol(b)))),
                     int(np.sum(np.abs(mb) > 1.0 + max(_tol(a), _tol(b)))))
            changes = min(n_out) == 0          # the orbit itself gains or loses its stability here
            if abs(mu.imag) > COMPLEX_SHARE * abs(mu):
                period = b.period_s
                secondary.append({"speed_rpm": rpm, "kind": "neimark-sacker", "branch": index,
                                  "multiplier": [mu.real, mu.imag],
                                  "frequency_hz": abs(math.atan2(mu.imag, mu.real)) / (2 * math.pi * period),
                                  # |arg μ|/(2πT) is defined only modulo 1/T: the torus' second frequency
                                  # is f2 + k/T or k/T − f2 for some integer k (a settled record tells which)
                                  "frequency_modulo_hz": 1.0 / period, "stabilising": gets_stable,
                                  "changes_stability": changes})
            elif mu.real < 0:
                secondary.append({"speed_rpm": rpm, "kind": "period-doubling", "branch": index,
                                  "multiplier": [mu.real, mu.imag], "frequency_hz": 0.5 / b.period_s,
                                  "stabilising": gets_stable, "changes_stability": changes})
            elif arclength and _fold_crossing(fold_after, i, k, ma[ia], mb[ib], max(_tol(a), _tol(b))):
                continue                              # the fold's own multiplier
            else:
                secondary.append({"speed_rpm": rpm, "kind": "branch point (transcritical or pitchfork: a real "
                                  "multiplier through +1 and the branch goes on)" + (
                                      "" if arclength else "; or a fold that natural continuation stepped across"),
                                  "branch": index, "multiplier": [mu.real, mu.imag], "stabilising": gets_stable,
                                  "changes_stability": changes})
    if branch.end.startswith("continuation stopped") and not arclength:
        folds.append({"speed_rpm": cs[-1].speed_rpm if cs else branch.hopf.speed_rpm,
                      "kind": "possible turning point: the branch could not be continued past this speed "
                              "(a fold, or a failure of the shooting solver)", "branch": index})
    return folds, secondary, jumps
