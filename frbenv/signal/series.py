"""Sampled series of run-ups and probe records: input checks, the sampling rate, unit factors and
the shared constants of the segmenting rules (docs/runup.md)."""
from __future__ import annotations

import numpy as np

__all__ = ["M_TO_UM", "UM_TO_M", "MIN_SEGMENT_SAMPLES", "DEFAULT_MIN_REVOLUTIONS", "SEGMENT_CAP_FRACTION",
           "DEFAULT_MAX_ORDER", "ZERO_PAD", "sample_rate_hz"]

M_TO_UM = 1e6
UM_TO_M = 1e-6
MIN_SEGMENT_SAMPLES = 32
DEFAULT_MIN_REVOLUTIONS = 10.0    # auto resolution: a segment spans at least 10 revolutions (≤ 0.1X bins)
SEGMENT_CAP_FRACTION = 0.25       # a segment never exceeds a quarter of the record (unless min_resolution_hz asks)
DEFAULT_MAX_ORDER = 3.0           # default max_frequency_hz: 3 × the top rotation frequency (capped at Nyquist)
ZERO_PAD = 4                      # FFT length ≥ 4 × the longest segment: grid ≤ ¼ resolution, Hann scalloping ≤ 1 %


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------
def _as_1d(name: str, value, *, complex_ok: bool = False) -> np.ndarray:
    a = np.asarray(value)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array, got shape {a.shape}")
    if np.iscomplexobj(a):
        if not complex_ok:
            raise TypeError(f"{name} must be real, got complex values")
        a = a.astype(complex)
    elif not np.issubdtype(a.dtype, np.number):
        raise TypeError(f"{name} must be numeric, got dtype {a.dtype}")
    else:
        a = a.astype(float)
    if not np.all(np.isfinite(a)):
        bad = int(np.flatnonzero(~np.isfinite(a))[0])
        raise ValueError(f"{name} has a non-finite value at index {bad}")
    return a


def _check_series(t_s, speed_rpm, signal_m):
    t = _as_1d("t_s", t_s)
    speed = _as_1d("speed_rpm", speed_rpm)
    x = _as_1d("signal_m", signal_m, complex_ok=True)
    if not (len(t) == len(speed) == len(x)):
        raise ValueError(f"t_s, speed_rpm and signal_m must have one length, got {len(t)}, {len(speed)}, {len(x)}")
    if len(t) < 2 * MIN_SEGMENT_SAMPLES:
        raise ValueError(f"need at least {2 * MIN_SEGMENT_SAMPLES} samples, got {len(t)}")
    if np.any(speed < 0):
        raise ValueError(f"speed_rpm must be >= 0, got {speed.min():g}")
    return t, speed, x


def sample_rate_hz(t_s) -> float:
    """Sampling rate of a uniformly sampled time vector (least-squares fit of t against index).

    Parameters
    ----------
    t_s : array
        Times, s.

    Returns
    -------
    float
        Samples per second, Hz.

    Raises
    ------
    ValueError
        The times are not increasing or a sample lies more than a quarter of a sampling interval
        off the uniform grid (gaps, jitter): resample such records first.

    Examples
    --------
    >>> import numpy as np
    >>> round(sample_rate_hz(np.arange(0.0, 0.1, 1e-4)))
    10000
    """
    t = np.asarray(t_s, dtype=float)
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.flatnonzero(d <= 0)[0])
        raise ValueError(f"t_s must be strictly increasing, t_s[{i + 1}] = {t[i + 1]:g} <= t_s[{i}] = {t[i]:g}")
    i = np.arange(len(t), dtype=float)
    dt, t0 = np.polyfit(i, t, 1)
    off = np.abs(t - (t0 + dt * i))
    if off.max() > 0.25 * dt:
        j = int(np.argmax(off))
        raise ValueError(f"t_s must be uniformly sampled: sample {j} is {off[j] / dt:.2f} intervals off the grid "
                         f"(interval {dt:g} s); resample the record first")
    return 1.0 / dt


def _check_fraction(name: str, value: float, lo: float, hi: float, *, hi_open: bool = False) -> float:
    v = float(value)
    if not (lo < v < hi if hi_open else lo < v <= hi):
        raise ValueError(f"{name} must be in ({lo:g}, {hi:g}{')' if hi_open else ']'}, got {value!r}")
    return v
