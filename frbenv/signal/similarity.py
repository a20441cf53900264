"""Similarity in [0, 1] of two run-up waterfalls (e.g. measured vs simulated)."""
from __future__ import annotations

import math

import numpy as np

from frbenv.signal.waterfall import Waterfall

__all__ = ["similarity"]


def _map_on_grid(wf: Waterfall, speeds: np.ndarray, f_edges: np.ndarray) -> np.ndarray:
    """Amplitude map on (speeds × frequency cells): max over the bins of each cell, linear in speed."""
    f = wf.frequency_hz
    pos = f >= 0
    fp, ap = f[pos], wf.amplitude_um[:, pos]
    cell = np.searchsorted(f_edges, fp, side="right") - 1
    ok = (cell >= 0) & (cell < len(f_edges) - 1)
    pooled = np.zeros((wf.n_segments, len(f_edges) - 1))
    for c in np.unique(cell[ok]):
        pooled[:, c] = ap[:, cell == c].max(axis=1)
    order = np.argsort(wf.speed_rpm, kind="stable")
    s, p = wf.speed_rpm[order], pooled[order]
    s, first = np.unique(s, return_index=True)
    p = p[first]
    return np.stack([np.interp(speeds, s, p[:, c]) for c in range(p.shape[1])], axis=1)


def similarity(waterfall_a: Waterfall, waterfall_b: Waterfall, *, n_speed: int = 120, n_frequency: int = 240,
               speed_range_rpm: tuple[float, float] | None = None,
               frequency_range_hz: tuple[float, float] | None = None) -> float:
    """Similarity in [0, 1] of two run-up waterfalls (e.g. measured vs simulated).

    Both amplitude maps are put on one grid (``n_speed`` speeds over the common speed range,
    ``n_frequency`` frequency cells over the common non-negative frequency range, max-pooled over
    the FFT bins of each cell, linear in speed), each is normalised to its own maximum (as the
    paper's Figs. 5 and 6 are drawn) and the score is their Pearson correlation, clipped at 0.
    1 = the same map up to scale; shifting or removing a component lowers it.

    Parameters
    ----------
    waterfall_a, waterfall_b : Waterfall
        From `frbenv.signal.waterfall.waterfall` (each with at least 2 segments).
    n_speed, n_frequency : int
        Cells of the common grid.
    speed_range_rpm, frequency_range_hz : (float, float), optional
        Limit the comparison (default: the common ranges).

    Returns
    -------
    float
        In [0, 1].

    Raises
    ------
    TypeError
        An argument is not a Waterfall.
    ValueError
        Fewer than 2 segments, no common speed range, or a bad frequency range.
    """
    for name, w in (("waterfall_a", waterfall_a), ("waterfall_b", waterfall_b)):
        if not isinstance(w, Waterfall):
            raise TypeError(f"{name} must be a Waterfall, got {type(w).__name__}")
        if w.n_segments < 2:
            raise ValueError(f"{name} has {w.n_segments} segment; need at least 2 to compare over speed")
    if speed_range_rpm is None:
        lo = max(waterfall_a.speed_rpm.min(), waterfall_b.speed_rpm.min())
        hi = min(waterfall_a.speed_rpm.max(), waterfall_b.speed_rpm.max())
    else:
        lo, hi = map(float, speed_range_rpm)
    if not hi > lo:
        raise ValueError(f"the waterfalls share no speed range (common range {lo:g} to {hi:g} rpm)")
    if frequency_range_hz is None:
        f_lo, f_hi = 0.0, min(waterfall_a.frequency_hz.max(), waterfall_b.frequency_hz.max())
    else:
        f_lo, f_hi = map(float, frequency_range_hz)
    if not f_hi > f_lo >= 0:
        raise ValueError(f"frequency_range_hz must satisfy 0 <= lo < hi, got ({f_lo:g}, {f_hi:g})")
    speeds = np.linspace(lo, hi, int(n_speed))
    edges = np.linspace(f_lo, f_hi, int(n_frequency) + 1)
    maps = []
    for name, w in (("waterfall_a", waterfall_a), ("waterfall_b", waterfall_b)):
        g = _map_on_grid(w, speeds, edges)
        if g.max() <= 0:
            raise ValueError(f"{name} is zero on the common grid")
        g = (g / g.max()).ravel()
        g = g - g.mean()
        if not np.any(g):
            raise ValueError(f"{name} is flat on the common grid; a correlation is undefined")
        maps.append(g)
    r = float(np.dot(maps[0], maps[1]) / math.sqrt(float(np.dot(maps[0], maps[0])) * float(np.dot(maps[1], maps[1]))))
    return min(1.0, max(0.0, r))
