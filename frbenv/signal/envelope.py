"""Displacement envelope vs speed (the paper's displacement-vs-speed plot) and the quasi-static
(drifting) journal position it is measured from."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frbenv.signal.series import DEFAULT_MIN_REVOLUTIONS, M_TO_UM, SEGMENT_CAP_FRACTION, _as_1d, sample_rate_hz

__all__ = ["Envelope", "quasi_static", "displacement_envelope"]


@dataclass(frozen=True)
class Envelope:
    """Peak-to-peak displacement per speed bin (the paper's displacement-vs-speed plot).

    Attributes
    ----------
    speed_rpm : ndarray (n,)
        Mean speed of the samples in each non-empty bin, rpm.
    peak_to_peak_um : ndarray (n,)
        µm.
    label : str
    """

    speed_rpm: np.ndarray        # (n,) mean speed of the samples in each non-empty bin
    peak_to_peak_um: np.ndarray  # (n,) µm
    label: str = ""

    @property
    def normalised(self) -> np.ndarray:
        """Peak-to-peak divided by its maximum (0–1)."""
        top = self.peak_to_peak_um.max()
        return self.peak_to_peak_um / top if top > 0 else np.zeros_like(self.peak_to_peak_um)


def _peak_to_peak(z: np.ndarray) -> float:
    if not np.iscomplexobj(z):
        return float(z.max() - z.min())
    ang = np.exp(-1j * np.linspace(0.0, np.pi, 36, endpoint=False))
    p = (z[:, None] * ang[None, :]).real                  # projections on 36 directions
    return float((p.max(axis=0) - p.min(axis=0)).max())


def quasi_static(t_s, speed_rpm, signal, *, window_s: float | None = None) -> np.ndarray:
    """Quasi-static (drifting) position: a Hann-weighted moving straight-line fit of the signal.

    ``window_s`` default: 10 revolutions at the lowest speed (speeds below 5 % of the top count as
    5 %), capped at a quarter of the record. Components with ≥ 2 cycles in the window pass the
    Hann average with ≤ 2.7 % (its first sidelobe), 1X with ≥ 10 cycles with ≪ 1 %.

    Parameters
    ----------
    t_s, speed_rpm, signal : array
        Uniformly sampled times (s), shaft speed (rpm) and the signal (any unit).
    window_s : float, optional
        Fit window, s (> 0).

    Returns
    -------
    ndarray
        The drifting position, in the signal's unit.

    Raises
    ------
    ValueError
        ``window_s`` <= 0.
    """
    t = _as_1d("t_s", t_s)
    speed = _as_1d("speed_rpm", speed_rpm)
    x = _as_1d("signal", signal, complex_ok=True)
    fs = sample_rate_hz(t)
    duration = len(t) / fs
    if window_s is None:
        f_lo = max(float(speed.min()), 0.05 * float(speed.max())) / 60.0
        window_s = DEFAULT_MIN_REVOLUTIONS / f_lo if f_lo > 0 else math.inf
        window_s = min(window_s, SEGMENT_CAP_FRACTION * duration)
    elif not float(window_s) > 0:
        raise ValueError(f"window_s must be > 0 s, got {window_s!r}")
    m = min(max(3, int(round(float(window_s) * fs))), len(t))
    m -= 1 - m % 2                                         # odd: centred kernel
    import scipy.signal
    d = np.arange(m, dtype=float) - (m - 1) // 2
    k = np.hanning(m + 2)[1:-1]
    # straight line fitted with the Hann kernel's weights around every sample; within half a window
    # of the record's ends the line of the last full window is extended (a truncated kernel would
    # be biased by the oscillation, a plain average would lag a drift)
    h = (m - 1) // 2
    sx = scipy.signal.fftconvolve(x, k, mode="same")
    stx = scipy.signal.fftconvolve(x, -d * k, mode="same")     # Σ k(j−i)·(j−i)·x_j
    level, slope = sx / k.sum(), stx / float(np.dot(d * d, k))
    out = level.copy()
    n = len(t)
    i = np.arange(n)
    first, last = h, n - 1 - h
    if first <= last:
        out[:first] = level[first] + slope[first] * (i[:first] - first)
        out[last + 1:] = level[last] + slope[last] * (i[last + 1:] - last)
    return out


def displacement_envelope(t_s, speed_rpm, signal, *, n_bins: int = 100, detrend: bool = True,
                          label: str = "") -> Envelope:
    """Peak-to-peak displacement vs speed, in ``n_bins`` equal speed bins.

    Parameters
    ----------
    t_s, speed_rpm : (n,) arrays
        Uniformly sampled times (s) and rotor speed (rpm).
    signal : (n,) array
        Displacement, m; complex x + iy gives the largest peak-to-peak over 36 directions (the orbit's
        width, ≤ 0.4 % below the true one).
    n_bins : int
        Speed bins between the lowest and highest speed; bins with fewer than 3 samples are left out.
    detrend : bool
        Subtract the quasi-static position first (`quasi_static`, a Hann-weighted moving
        average over 10 revolutions at the lowest speed), so the drift of the journal's static
        position does not count as vibration. (A straight line fitted per bin would tilt by several
        % on bins holding only a few cycles.)
    """
    t = _as_1d("t_s", t_s)
    speed = _as_1d("speed_rpm", speed_rpm)
    x = _as_1d("signal", signal, complex_ok=True)
    if not (len(t) == len(speed) == len(x)):
        raise ValueError(f"t_s, speed_rpm and signal must have one length, got {len(t)}, {len(speed)}, {len(x)}")
    if not isinstance(n_bins, (int, np.integer)) or n_bins < 1:
        raise ValueError(f"n_bins must be a positive integer, got {n_bins!r}")
    if detrend:
        x = x - quasi_static(t, speed, x)
    lo, hi = float(speed.min()), float(speed.max())
    if hi == lo:
        idx = np.zeros(len(speed), dtype=int)
        n_bins = 1
    else:
        idx = np.minimum(((speed - lo) / (hi - lo) * n_bins).astype(int), n_bins - 1)
    order = np.argsort(idx, kind="stable")
    bounds = np.searchsorted(idx[order], np.arange(n_bins + 1))
    s_out, pp = [], []
    for k in range(n_bins):
        sel = order[bounds[k]:bounds[k + 1]]
        if len(sel) < 3:
            continue
        s_out.append(float(speed[sel].mean()))
        pp.append(_peak_to_peak(x[sel]) * M_TO_UM)
    return Envelope(speed_rpm=np.asarray(s_out), peak_to_peak_um=np.asarray(pp), label=label)
