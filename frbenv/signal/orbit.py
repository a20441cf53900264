"""Orbit size: the one measure of how far a shaft station whirls, used by run-up rewards, steady
points and maps, limit cycles, bifurcation diagrams and the web interface.

``orbit_size(z)`` of a displacement record z = x + iy (m) is the largest, over 36 directions
(every 5°), of the range that the projected displacement stays within for 99 % of the samples
(between its order statistics at 0.5 % and 99.5 % of the samples). Why this one:

* it is a peak-to-peak in a probe's sense, whatever the orbit's orientation (an elliptic whirl's
  major axis), and needs no centre (it is no radius about an assumed equilibrium); 36 directions
  underestimate a width by at most 1 − cos 2.5° = 0.1 %;
* it converges as a record grows. The plain largest p-p of an irregular or quasi-periodic whirl
  keeps growing with the record (extreme values: on the baseline 83.6 µm over 20 ms windows, 88.3
  over 0.1 s, 91.7 over 1 s), so a p-p "of the settled whirl" would be a property of its window.
  The 99 % range is the same over 20 ms windows, 0.1 s and 1 s to within 1 % (the measurement
  behind this is in benchmarks/RESULTS.md, "settled whirl");
* on a periodic orbit it is the p-p to 0.02 % (a sinusoid of amplitude A stays inside
  ±A cos(0.005 π) for 99 % of the time).

A real record gives the same range of the real signal (one probe direction).
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["ORBIT_COVERAGE", "ORBIT_DIRECTIONS", "orbit_size", "projections"]

#: the share of samples inside the range (two tails of 0.5 %)
ORBIT_COVERAGE = 0.99
#: number of projection directions over 180°
ORBIT_DIRECTIONS = 36
_UNIT = np.exp(-1j * np.linspace(0.0, np.pi, ORBIT_DIRECTIONS, endpoint=False))
_TAILS = ((1.0 - ORBIT_COVERAGE) / 2, 1.0 - (1.0 - ORBIT_COVERAGE) / 2)
#: records of at least this many samples prune the directions before partitioning (same value)
_PRUNE_FROM = 512


def projections(z: np.ndarray) -> np.ndarray:
    """(..., 36) projections of complex displacements ``z`` on the orbit size's directions."""
    return (np.asarray(z)[..., None] * _UNIT).real


def orbit_size(z) -> float:
    """Orbit size (module docstring) of displacement samples ``z`` (m; complex x + iy, or real),
    in the unit of ``z``; 0.0 for fewer than two samples, NaN if any sample is not finite."""
    z = np.asarray(z)
    n = z.size
    if n < 2:
        return 0.0
    if not np.all(np.isfinite(z)):
        return math.nan
    # (36, n): each direction's samples contiguous for the partition (the values of projections(z).T)
    p = (_UNIT[:, None] * z.reshape(1, -1)).real if np.iscomplexobj(z) else z.reshape(1, -1).astype(float)
    lo, hi = int(_TAILS[0] * (n - 1)), int(math.ceil(_TAILS[1] * (n - 1)))
    if n < _PRUNE_FROM:
        part = np.partition(p, (lo, hi), axis=1)
        return float(np.max(part[:, hi] - part[:, lo]))
    # a direction's 99 % range is at most its full range: from the widest direction down, the
    # directions whose full range cannot beat the largest 99 % range found are not partitioned
    full = p.max(axis=1) - p.min(axis=1)
    best = -math.inf
    for k in np.argsort(-full, kind="stable"):
        if full[k] <= best:
            break
        part = np.partition(p[k], (lo, hi))
        best = max(best, float(part[hi] - part[lo]))
    return best
