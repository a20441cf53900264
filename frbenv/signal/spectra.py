"""Spectra of run-ups: waterfall, displacement envelope, peak tracking, sub-synchronous regimes.

Plain arrays in (``t_s``, ``speed_rpm``, ``signal_m``), frozen dataclasses out, so a simulated run-up
(``frbenv.nonlinear.runup.RunUp``, duck-typed) and a measured probe record (:func:`read_probe`) go through
the same code; :func:`analyse` does both in one call. No matplotlib here (see ``frbenv.plots.runup``).

Regimes follow the usual reading of FRB turbocharger waterfalls (Schweizer 2009, Nonlinear Dyn. 57;
Schweizer 2010, JSV 329; Tian et al., Cummins Turbo Technologies): Sub 1 = inner-film whirl of the
conical mode, Sub 2 = inner-film whirl of the cylindrical mode (often after a jump from Sub 1),
Sub 3 = outer-film whirl at a low frequency near ½Ω_r at high speed, CLC (critical limit cycle) =
inner- and outer-film whirls locked at one frequency with large amplitude. Every threshold used is a
field of :class:`RegimeThresholds` and is written into the JSON summary.
"""
from __future__ import annotations

import math
import dataclasses
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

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

    Raises ValueError when the times are not increasing or a sample lies more than a quarter of a
    sampling interval off the uniform grid (gaps, jitter): resample such records first.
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


# --------------------------------------------------------------------------------------------
# waterfall
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Waterfall:
    """Short-time amplitude spectra of one signal over a run-up (one row per segment).

    ``amplitude_um[j, k]`` is amplitude-correct for a sinusoid centred on bin k (window gain divided
    out, one-sided spectra doubled except at 0 Hz): a component A·cos(2πft) shows a peak of height
    A. Two-sided (complex x + iy) spectra run over negative and positive frequencies: forward whirl
    (+x toward +y, the sense of rotation) at f > 0, backward at f < 0; a circular forward orbit of
    radius r shows a peak r at +f.
    """

    t_s: np.ndarray             # (n_seg,) segment centre times, s
    speed_rpm: np.ndarray       # (n_seg,) mean rotor speed within each segment
    frequency_hz: np.ndarray    # (n_freq,) common grid (zero-padded FFT), ascending
    amplitude_um: np.ndarray    # (n_seg, n_freq) amplitude, µm
    phase_rad: np.ndarray       # (n_seg, n_freq) phase of the windowed FFT (float32), rad
    segment_s: np.ndarray       # (n_seg,) segment durations, s
    speed_change: np.ndarray    # (n_seg,) (max − min)/mean of the speed within each segment
    sweep_hz: np.ndarray        # (n_seg,) change of the 1X frequency within each segment, Hz
    enbw_hz: np.ndarray         # (n_seg,) equivalent noise bandwidth of each segment's window, Hz
    start: np.ndarray           # (n_seg,) first sample index of each segment
    stop: np.ndarray            # (n_seg,) one past the last sample index
    sample_rate_hz: float
    n_samples: int
    nfft: int
    two_sided: bool
    window: str
    max_frequency_hz: float
    settings: dict = field(default_factory=dict)
    label: str = ""

    @property
    def n_segments(self) -> int:
        return len(self.t_s)

    @property
    def resolution_hz(self) -> np.ndarray:
        """Frequency resolution 1/T of each segment, Hz (the Hann main lobe is ±2 of these)."""
        return 1.0 / self.segment_s

    @property
    def bin_hz(self) -> float:
        """Spacing of the common frequency grid, Hz."""
        return self.sample_rate_hz / self.nfft

    @property
    def speed_hz(self) -> np.ndarray:
        return self.speed_rpm / 60.0

    def segment_mean(self, values) -> np.ndarray:
        """Mean of a per-sample array (length ``n_samples``) over each segment."""
        v = np.asarray(values, dtype=float)
        if v.shape != (self.n_samples,):
            raise ValueError(f"values must have shape ({self.n_samples},) like the waterfall's signal, got {v.shape}")
        c = np.concatenate(([0.0], np.cumsum(v)))
        return (c[self.stop] - c[self.start]) / (self.stop - self.start)

    def segment_max(self, values) -> np.ndarray:
        """Maximum of a per-sample array over each segment."""
        v = np.asarray(values, dtype=float)
        if v.shape != (self.n_samples,):
            raise ValueError(f"values must have shape ({self.n_samples},) like the waterfall's signal, got {v.shape}")
        return np.array([v[a:b].max() for a, b in zip(self.start, self.stop)])

    def band_amplitude_um(self, j: int, f_lo: float, f_hi: float) -> float:
        """Amplitude of a component from the energy in [f_lo, f_hi] of segment j, µm.

        A = sqrt(Σ a_k² · Δf_bin / ENBW): exact for a sinusoid whose spectral line lies inside the
        band, also when it is smeared by a frequency sweep within the segment (energy is kept).
        """
        sel = (self.frequency_hz >= f_lo) & (self.frequency_hz <= f_hi)
        if not sel.any():
            return 0.0
        a = self.amplitude_um[j, sel]
        return float(math.sqrt(float(np.dot(a, a)) * self.bin_hz / self.enbw_hz[j]))


def _detrend(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Remove the straight line fitted by least squares weighted with the window ``w``.

    The weighted residual has Σ w·r = Σ w·t·r = 0, so a drifting static position leaves exactly
    nothing at 0 Hz, and the fit hardly sees oscillations of more than a couple of cycles (the
    window's sidelobes), where an unweighted fit over a few cycles tilts the line by several %.
    """
    n = len(x)
    tc = np.arange(n, dtype=float) - 0.5 * (n - 1)
    s0, s1, s2 = float(w.sum()), float(np.dot(w, tc)), float(np.dot(w, tc * tc))
    sx, stx = np.dot(w, x), np.dot(w * tc, x)
    den = s0 * s2 - s1 * s1
    return x - (sx * s2 - s1 * stx) / den - tc * ((s0 * stx - s1 * sx) / den)


def _get_window(name: str, n: int) -> np.ndarray:
    import scipy.signal
    try:
        return np.asarray(scipy.signal.get_window(name, n, fftbins=True), dtype=float)
    except ValueError as exc:
        raise ValueError(f"window {name!r} is not a scipy.signal window: {exc}") from None


def _segments(speed_rpm: np.ndarray, fs: float, *, max_speed_change: float, max_sweep_bins: float,
              min_resolution_hz: float | None, overlap: float) -> tuple[np.ndarray, np.ndarray]:
    """Variable-length segments [start, stop): see :func:`waterfall` for the rules."""
    n = len(speed_rpm)
    cap = max(MIN_SEGMENT_SAMPLES, int(SEGMENT_CAP_FRACTION * n))
    b = max(1, n // 8192)                                  # block extremes: cheap range max/min
    edges = np.arange(0, n, b)
    bmax = np.maximum.reduceat(speed_rpm, edges)
    bmin = np.minimum.reduceat(speed_rpm, edges)
    csum = np.concatenate(([0.0], np.cumsum(speed_rpm)))

    def stats(s: int, length: int):
        i0, i1 = s // b, (s + length - 1) // b + 1
        return bmax[i0:i1].max(), bmin[i0:i1].min(), (csum[s + length] - csum[s]) / length

    def ok(s: int, length: int) -> bool:
        hi, lo, mean = stats(s, length)
        d = hi - lo
        if d == 0.0:
            return True
        if mean <= 0.0:
            return False
        return d / mean <= max_speed_change and (d / 60.0) * (length / fs) <= max_sweep_bins

    if min_resolution_hz is not None:
        l_res_fixed = int(math.ceil(fs / min_resolution_hz))
        if l_res_fixed > n:
            raise ValueError(f"min_resolution_hz={min_resolution_hz:g} needs segments of {l_res_fixed / fs:g} s, "
                             f"longer than the record ({n / fs:g} s)")

    def largest(pred, hi: int) -> int:                     # largest length in [MIN, hi] with pred (monotone)
        lo = MIN_SEGMENT_SAMPLES
        if pred(hi):
            return hi
        if not pred(lo):
            return lo
        while hi - lo > max(1, lo // 128):
            mid = (lo + hi) // 2
            if pred(mid):
                lo = mid
            else:
                hi = mid
        return lo

    def with_resolution(s: int, length: int) -> int:       # rule 2
        if min_resolution_hz is not None:
            return max(length, l_res_fixed)
        f_rot = stats(s, length)[2] / 60.0
        l_res = cap if f_rot <= 0 else min(cap, int(math.ceil(DEFAULT_MIN_REVOLUTIONS * fs / f_rot)))
        return max(length, l_res)

    starts, stops = [], []
    s = 0
    while n - s >= MIN_SEGMENT_SAMPLES:
        length = with_resolution(s, largest(lambda m: ok(s, m), min(cap, n - s)))
        if s + length >= n:                                # last segment: the rules on windows ending at n
            length = largest(lambda m: ok(n - m, m), min(cap, n))
            length = min(n, with_resolution(n - length, length))
            if not starts or n - length > starts[-1]:
                starts.append(n - length)
                stops.append(n)
            break
        starts.append(s)
        stops.append(s + length)
        s += max(1, int(round((1.0 - overlap) * length)))
    if not starts:
        raise ValueError(f"the record ({n} samples) is too short for one segment")
    return np.asarray(starts, dtype=np.int64), np.asarray(stops, dtype=np.int64)


def _segment_spectra(x: np.ndarray, fs: float, starts, stops, nfft: int, window: str, max_frequency_hz: float):
    """(frequency_hz, amplitude (m), phase_rad, enbw_hz) of each detrended, windowed segment."""
    two_sided = np.iscomplexobj(x)
    if two_sided:
        freq = np.fft.fftshift(np.fft.fftfreq(nfft, 1.0 / fs))
    else:
        freq = np.fft.rfftfreq(nfft, 1.0 / fs)
    keep = np.flatnonzero(np.abs(freq) <= max_frequency_hz * (1 + 1e-12))
    freq = freq[keep]
    amp = np.empty((len(starts), len(keep)))
    phase = np.empty((len(starts), len(keep)), dtype=np.float32)
    enbw = np.empty(len(starts))
    windows: dict[int, np.ndarray] = {}
    for j, (a, b) in enumerate(zip(starts, stops)):
        length = int(b - a)
        w = windows.get(length)
        if w is None:
            w = windows[length] = _get_window(window, length)
        seg = _detrend(x[a:b], w) * w
        if two_sided:
            X = np.fft.fftshift(np.fft.fft(seg, nfft))[keep]
            scale = np.full(len(keep), 1.0 / w.sum())
        else:
            X = np.fft.rfft(seg, nfft)[keep]
            scale = np.full(len(keep), 2.0 / w.sum())
            scale[freq == 0.0] = 1.0 / w.sum()
            if nfft % 2 == 0:
                scale[freq == 0.5 * fs] = 1.0 / w.sum()
        amp[j] = np.abs(X) * scale
        phase[j] = np.angle(X)
        enbw[j] = fs * float(np.dot(w, w)) / float(w.sum()) ** 2
    return freq, amp, phase, enbw


def waterfall(t_s, speed_rpm, signal_m, *, max_speed_change: float = 0.02, min_resolution_hz: float | None = None,
              overlap: float = 0.5, window: str = "hann", max_frequency_hz: float | None = None,
              max_sweep_bins: float = 1.5, label: str = "", like: Waterfall | None = None) -> Waterfall:
    """Waterfall (short-time Fourier transform) of a displacement signal over a run-up.

    Each segment is linearly detrended (the static journal position drifts tens of µm over a
    run-up; least squares weighted with the window, so nothing of the drift is left at 0 Hz), windowed, zero-padded to one common FFT length (≥ 4 × the longest segment, so the
    grid is ≤ ¼ of the finest resolution and a Hann peak between grid points loses ≤ 1 %) and
    scaled to amplitude in µm.

    Segment length, from each segment's start:

    1. the longest with speed change (max − min)/mean ≤ ``max_speed_change`` **and** a 1X sweep of at
       most ``max_sweep_bins`` resolution bins (Δf_1X · T ≤ max_sweep_bins); the second rule matters
       for fast run-ups and keeps the Hann peak of a swept 1X line within 1.6 % of its amplitude
       at 1.5 bins (2.9 % at 2 bins, 6 % at 3 — measured on linear chirps);
    2. then lengthened where the resolution needs it: at least ``1/min_resolution_hz`` s, or, when
       that is None, at least 10 revolutions (resolution ≤ 0.1X, so a Hann peak at ≥ 0.25X stays
       clear of 1X and of 0 Hz);
    3. never longer than a quarter of the record unless ``min_resolution_hz`` asks for it.

    Parameters
    ----------
    t_s : (n,) array
        Uniformly sampled times, s.
    speed_rpm : (n,) array
        Rotor speed at each sample, rpm (≥ 0).
    signal_m : (n,) array
        Displacement, m. Real (one direction): one-sided spectrum. Complex x + iy: two-sided
        spectrum, forward whirl at positive, backward whirl at negative frequencies.
    max_speed_change : float
        Largest relative speed change within one segment (rule 1), default 2 %.
    min_resolution_hz : float or None
        Finest resolution required, Hz (rule 2); None: 10 revolutions per segment.
    overlap : float
        Overlap of consecutive segments, fraction of the segment length in [0, 1).
    window : str
        Any ``scipy.signal.get_window`` name; the amplitude scaling uses its coherent gain and the
        tracked amplitudes its ENBW, so any window is amplitude-correct (the lobe widths of the
        peak tracker assume Hann).
    max_frequency_hz : float or None
        Highest |frequency| kept, Hz; None: 3 × the top rotation frequency, capped at Nyquist.
    max_sweep_bins : float
        Largest 1X sweep within a segment in resolution bins (rule 1), default 1.5.
    label : str
        Name carried to plots ("measured", "simulated", ...).
    like : Waterfall, optional
        Reuse the segments, FFT length, window and frequency limit of another waterfall of the same
        record (same ``t_s``), e.g. for the phase between two journals.

    Returns
    -------
    Waterfall
    """
    t, speed, x = _check_series(t_s, speed_rpm, signal_m)
    fs = sample_rate_hz(t)
    if like is not None:
        if not isinstance(like, Waterfall):
            raise TypeError(f"like must be a Waterfall, got {type(like).__name__}")
        if like.n_samples != len(t) or not math.isclose(like.sample_rate_hz, fs, rel_tol=1e-9):
            raise ValueError(f"like: waterfall of a different record ({like.n_samples} samples at "
                             f"{like.sample_rate_hz:g} Hz, this one {len(t)} at {fs:g} Hz)")
        starts, stops, nfft, window = like.start, like.stop, like.nfft, like.window
        fmax, settings = like.max_frequency_hz, dict(like.settings)
    else:
        max_speed_change = _check_fraction("max_speed_change", max_speed_change, 0.0, 1.0)
        if not 0.0 <= float(overlap) < 1.0:
            raise ValueError(f"overlap must be in [0, 1), got {overlap!r}")
        if not float(max_sweep_bins) > 0:
            raise ValueError(f"max_sweep_bins must be > 0, got {max_sweep_bins!r}")
        if min_resolution_hz is not None and not float(min_resolution_hz) > 0:
            raise ValueError(f"min_resolution_hz must be > 0 Hz or None, got {min_resolution_hz!r}")
        if max_frequency_hz is not None and not float(max_frequency_hz) > 0:
            raise ValueError(f"max_frequency_hz must be > 0 Hz or None, got {max_frequency_hz!r}")
        if not isinstance(window, str):
            raise TypeError(f"window must be a window name (str), got {type(window).__name__}")
        starts, stops = _segments(speed, fs, max_speed_change=max_speed_change, max_sweep_bins=float(max_sweep_bins),
                                  min_resolution_hz=None if min_resolution_hz is None else float(min_resolution_hz),
                                  overlap=float(overlap))
        nfft = 1 << int(math.ceil(math.log2(ZERO_PAD * int((stops - starts).max()))))
        nyquist = 0.5 * fs
        if max_frequency_hz is None:
            top = speed.max() / 60.0
            fmax = nyquist if top <= 0 else min(nyquist, DEFAULT_MAX_ORDER * top)
        else:
            fmax = min(float(max_frequency_hz), nyquist)
        settings = {"max_speed_change": max_speed_change, "max_sweep_bins": float(max_sweep_bins),
                    "min_resolution_hz": min_resolution_hz,
                    "min_revolutions": DEFAULT_MIN_REVOLUTIONS if min_resolution_hz is None else None,
                    "overlap": float(overlap), "window": window, "detrend": "linear", "nfft": nfft}
    freq, amp, phase, enbw = _segment_spectra(x, fs, starts, stops, nfft, window, fmax)
    spans = [(speed[a:b].max(), speed[a:b].min(), speed[a:b].mean()) for a, b in zip(starts, stops)]
    hi, lo, mean = (np.array(v) for v in zip(*spans))
    change = np.divide(hi - lo, mean, out=np.zeros_like(mean), where=mean > 0)
    return Waterfall(t_s=0.5 * (t[starts] + t[stops - 1]), speed_rpm=mean, frequency_hz=freq,
                     amplitude_um=amp * M_TO_UM, phase_rad=phase, segment_s=(stops - starts) / fs,
                     speed_change=change, sweep_hz=(hi - lo) / 60.0, enbw_hz=enbw, start=starts, stop=stops,
                     sample_rate_hz=fs, n_samples=len(t), nfft=int(nfft), two_sided=bool(np.iscomplexobj(x)),
                     window=window, max_frequency_hz=float(fmax), settings=settings, label=label)


# --------------------------------------------------------------------------------------------
# displacement envelope vs speed
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Envelope:
    """Peak-to-peak displacement per speed bin (the paper's displacement-vs-speed plot)."""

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
        Subtract the quasi-static position first (:func:`quasi_static`, a Hann-weighted moving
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


# --------------------------------------------------------------------------------------------
# peak tracking
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RegimeThresholds:
    """Every threshold of peak tracking and regime identification (written into the JSON).

    Sub-synchronous peaks are local maxima of a segment's spectrum with sub_band[0]·Ω ≤ |f| ≤
    sub_band[1]·Ω, |f| ≥ 2 resolution bins (clear of the detrend residue at 0 Hz) and outside the
    1X main lobe, and amplitude ≥ ``min_fraction_of_max`` × the waterfall's largest amplitude and ≥
    ``floor_factor`` × the median amplitude of the search band in that segment.
    """

    sub_band: tuple[float, float] = (0.04, 0.95)   # search band, fraction of the rotation frequency Ω
    min_fraction_of_max: float = 0.05              # relative to the largest amplitude of the waterfall
    floor_factor: float = 5.0                      # relative to the segment's median in the search band
    n_sub: int = 3                                 # sub-synchronous peaks kept per segment (largest first)
    cylindrical_max_phase_deg: float = 60.0        # |Δφ| between journals ≤ 60° → cylindrical (in phase)
    conical_min_phase_deg: float = 120.0           # |Δφ| ≥ 120° → conical (anti-phase); between: mixed
    outer_max_ring_ratio: float = 0.65             # at a track's onset f/Ω_r ≤ 0.65 → outer-film whirl (Sub 3)
    assumed_ring_speed_ratio: float = 0.25         # Ω_r/Ω used when no ring speed is given (VALIDATION.md §4)
    track_tolerance: float = 0.08                  # a peak continues a track within 8 % (or 3 resolution bins)
    track_max_gap: int = 2                         # segments a track may miss and still continue
    onset_segments: int = 3                        # segments at a track's start that vote on its film
    min_regime_segments: int = 2                   # shorter runs of one label merge into the previous regime
    harmonic_tolerance: float = 0.03               # a weaker peak at 2f, 3f, Ω − f or Ω − 2f of the largest one
                                                   # (within 3 % or 2 resolution bins) is its harmonic/combination
    clc_lock_tolerance: float = 0.03               # inner and outer whirl within 3 % (or one resolution bin)
    clc_min_eccentricity: float = 0.6              # ... and both films' peak eccentricity ≥ 0.6 in the segment

    def __post_init__(self):
        lo, hi = self.sub_band
        if not 0.0 < lo < hi < 1.0:
            raise ValueError(f"sub_band must satisfy 0 < lo < hi < 1, got {self.sub_band}")
        for name in ("min_fraction_of_max", "floor_factor", "track_tolerance", "clc_lock_tolerance", "harmonic_tolerance",
                     "outer_max_ring_ratio", "assumed_ring_speed_ratio"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not 0 < self.cylindrical_max_phase_deg <= self.conical_min_phase_deg < 180:
            raise ValueError("need 0 < cylindrical_max_phase_deg <= conical_min_phase_deg < 180, got "
                             f"{self.cylindrical_max_phase_deg}, {self.conical_min_phase_deg}")
        if not 0 < self.clc_min_eccentricity < 1:
            raise ValueError(f"clc_min_eccentricity must be in (0, 1), got {self.clc_min_eccentricity}")
        for name in ("n_sub", "track_max_gap", "onset_segments", "min_regime_segments"):
            if not isinstance(getattr(self, name), (int, np.integer)) or getattr(self, name) < (
                    0 if name == "track_max_gap" else 1):
                raise ValueError(f"{name} must be a positive integer, got {getattr(self, name)!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["sub_band"] = list(self.sub_band)
        return d


@dataclass(frozen=True)
class Peaks:
    """Tracked peaks per segment: the synchronous (1X) line and up to ``n_sub`` sub-synchronous peaks.

    Sub-synchronous arrays are (n_seg, n_sub), largest amplitude first, NaN (frequency, amplitude,
    ratios, phase) and "" (shape) where fewer peaks passed the thresholds.
    """

    speed_rpm: np.ndarray            # (n_seg,)
    resolution_hz: np.ndarray        # (n_seg,)
    sync_frequency_hz: np.ndarray    # (n_seg,) interpolated 1X peak
    sync_amplitude_um: np.ndarray    # (n_seg,) from the energy of the 1X main lobe
    frequency_hz: np.ndarray         # (n_seg, n_sub) signed: < 0 backward whirl (two-sided spectra)
    amplitude_um: np.ndarray         # (n_seg, n_sub)
    ratio: np.ndarray                # (n_seg, n_sub) |f| / Ω
    ring_ratio: np.ndarray           # (n_seg, n_sub) |f| / Ω_r (NaN without ring speed)
    phase_deg: np.ndarray            # (n_seg, n_sub) phase of compressor- minus turbine-side journal
    shape: np.ndarray                # (n_seg, n_sub) "cylindrical" | "conical" | "mixed" | ""
    ring_speed_rpm: np.ndarray | None  # (n_seg,) or None
    global_max_um: float             # largest amplitude of the waterfall (threshold reference)

    @property
    def present(self) -> np.ndarray:
        return np.isfinite(self.frequency_hz)


def _interp_peak(f: np.ndarray, a: np.ndarray, i: int) -> float:
    """Frequency of a spectral peak at bin i, parabola through the log amplitudes of i−1, i, i+1."""
    if i <= 0 or i >= len(a) - 1 or min(a[i - 1], a[i], a[i + 1]) <= 0:
        return float(f[i])
    l0, l1, l2 = math.log(a[i - 1]), math.log(a[i]), math.log(a[i + 1])
    den = l0 - 2 * l1 + l2
    if den >= 0:
        return float(f[i])
    d = 0.5 * (l0 - l2) / den
    return float(f[i] + max(-1.0, min(1.0, d)) * (f[i + 1] - f[i]))


def _sync_lobe(wf: Waterfall, j: int) -> float:
    """Half-width of the (swept) 1X main lobe of segment j, Hz."""
    return 2.0 * wf.resolution_hz[j] + 0.5 * wf.sweep_hz[j]


def _sub_candidates(wf: Waterfall, j: int, th: RegimeThresholds, global_max: float, n_keep: int):
    """Bins of the significant sub-synchronous local maxima of segment j, largest first."""
    f, a = wf.frequency_hz, wf.amplitude_um[j]
    fr, res = wf.speed_hz[j], wf.resolution_hz[j]
    absf = np.abs(f)
    lobe = _sync_lobe(wf, j) + res
    search = ((absf >= th.sub_band[0] * fr) & (absf <= th.sub_band[1] * fr) & (absf >= 2.0 * res)
              & (np.abs(absf - fr) > lobe))
    idx = np.flatnonzero(search)
    if len(idx) < 3:
        return []
    floor = float(np.median(a[idx]))
    thr = max(th.min_fraction_of_max * global_max, th.floor_factor * floor)
    inner = idx[(idx > 0) & (idx < len(a) - 1)]
    cand = inner[(a[inner] > a[inner - 1]) & (a[inner] >= a[inner + 1]) & (a[inner] >= thr)]
    cand = cand[np.argsort(-a[cand], kind="stable")]
    kept: list[int] = []
    for i in cand:                                       # one peak per Hann main lobe
        if all(abs(f[i] - f[k]) > 2.0 * res for k in kept):
            kept.append(int(i))
        if len(kept) == n_keep:
            break
    return kept


def _global_max(wf: Waterfall) -> float:
    out = 0.0
    for j in range(wf.n_segments):
        sel = np.abs(wf.frequency_hz) >= 2.0 * wf.resolution_hz[j]
        if sel.any():
            out = max(out, float(wf.amplitude_um[j, sel].max()))
    return out


def _per_segment(wf: Waterfall, values, name: str) -> np.ndarray:
    v = np.asarray(values, dtype=float)
    if v.shape == (wf.n_samples,):
        return wf.segment_mean(v)
    if v.shape == (wf.n_segments,):
        return v
    raise ValueError(f"{name} must have one value per sample ({wf.n_samples}) or per segment "
                     f"({wf.n_segments}), got shape {v.shape}")


def _journal_spectra(wf: Waterfall, journals):
    """Complex spectra (n_seg, n_freq) of the two journal signals on the waterfall's segments."""
    if journals is None:
        return None
    if len(journals) != 2:
        raise ValueError(f"journals must be a pair (compressor side, turbine side), got {len(journals)} items")
    out = []
    for k, s in enumerate(journals):
        if isinstance(s, Waterfall):
            if not (np.array_equal(s.start, wf.start) and np.array_equal(s.stop, wf.stop) and s.nfft == wf.nfft):
                raise ValueError(f"journals[{k}]: waterfall on other segments; build it with like=<station waterfall>")
            amp_m, ph, freq = s.amplitude_um * UM_TO_M, s.phase_rad, s.frequency_hz
        else:
            x = _as_1d(f"journals[{k}]", s, complex_ok=True)
            if len(x) != wf.n_samples:
                raise ValueError(f"journals[{k}] has {len(x)} samples, the waterfall's signal {wf.n_samples}")
            freq, amp_m, ph, _ = _segment_spectra(x, wf.sample_rate_hz, wf.start, wf.stop, wf.nfft, wf.window,
                                                  wf.max_frequency_hz)
        if len(freq) != len(wf.frequency_hz) or not np.allclose(freq, wf.frequency_hz):
            raise ValueError(f"journals[{k}]: frequency grid differs from the station's (one real and one complex "
                             "signal?); pass both as real or both as complex x + iy")
        out.append(amp_m * np.exp(1j * ph.astype(float)))
    return out


def shape_from_phase(phase_deg: float, thresholds: RegimeThresholds | None = None) -> str:
    """'cylindrical' (|Δφ| ≤ 60°), 'conical' (|Δφ| ≥ 120°) or 'mixed'; '' for NaN (thresholds settable)."""
    th = thresholds or RegimeThresholds()
    if not np.isfinite(phase_deg):
        return ""
    p = abs(phase_deg)
    if p <= th.cylindrical_max_phase_deg:
        return "cylindrical"
    if p >= th.conical_min_phase_deg:
        return "conical"
    return "mixed"


def track_peaks(wf: Waterfall, *, ring_speed_rpm=None, journals=None,
                thresholds: RegimeThresholds | None = None) -> Peaks:
    """Synchronous and dominant sub-synchronous peaks of every segment.

    Parameters
    ----------
    wf : Waterfall
        Waterfall of the station signal.
    ring_speed_rpm : array, optional
        Ring speed per sample (``wf.n_samples``) or per segment, rpm; gives ``ring_ratio``.
    journals : (signal, signal), optional
        Compressor-side and turbine-side journal displacements (per-sample arrays, m, both real or
        both complex x + iy like the station signal; or waterfalls built with ``like=wf``). The
        phase Δφ of compressor minus turbine side at each peak gives the mode shape: in phase →
        cylindrical, anti-phase → conical (see :class:`RegimeThresholds`).
    thresholds : RegimeThresholds, optional

    Returns
    -------
    Peaks
        1X frequency from a parabola through the log amplitudes, 1X and sub-synchronous amplitudes
        from the energy of the main lobe (:meth:`Waterfall.band_amplitude_um`), so a line smeared
        by the speed sweep still gives its amplitude.
    """
    if not isinstance(wf, Waterfall):
        raise TypeError(f"wf must be a Waterfall, got {type(wf).__name__}")
    th = thresholds or RegimeThresholds()
    ring = None if ring_speed_rpm is None else _per_segment(wf, ring_speed_rpm, "ring_speed_rpm")
    spec = _journal_spectra(wf, journals)
    n, m = wf.n_segments, th.n_sub
    f, fs_ = wf.frequency_hz, wf.speed_hz
    sync_f, sync_a = np.zeros(n), np.zeros(n)
    freq, amp = np.full((n, m), np.nan), np.full((n, m), np.nan)
    ratio, rring, phase = np.full((n, m), np.nan), np.full((n, m), np.nan), np.full((n, m), np.nan)
    shape = np.full((n, m), "", dtype=object)
    gmax = _global_max(wf)
    for j in range(n):
        a, fr, res = wf.amplitude_um[j], fs_[j], wf.resolution_hz[j]
        lobe = _sync_lobe(wf, j)
        band = np.flatnonzero((f >= fr - lobe) & (f <= fr + lobe))
        if fr > 0 and len(band):
            i = int(band[np.argmax(a[band])])
            sync_f[j] = _interp_peak(f, a, i)
            sync_a[j] = wf.band_amplitude_um(j, sync_f[j] - lobe, sync_f[j] + lobe)
        if fr <= 0:
            continue
        for k, i in enumerate(_sub_candidates(wf, j, th, gmax, m)):
            fk = _interp_peak(f, a, i)
            r = abs(fk) / fr
            half = 2.0 * res + 0.5 * r * wf.sweep_hz[j]
            freq[j, k], amp[j, k], ratio[j, k] = fk, wf.band_amplitude_um(j, fk - half, fk + half), r
            if ring is not None and ring[j] > 0:
                rring[j, k] = abs(fk) * 60.0 / ring[j]
            if spec is not None:
                near = np.flatnonzero(np.abs(f - f[i]) <= res)
                ii = int(near[np.argmax(np.abs(spec[0][j, near]) + np.abs(spec[1][j, near]))])
                cross = spec[0][j, ii] * np.conj(spec[1][j, ii])
                if cross != 0:
                    phase[j, k] = math.degrees(float(np.angle(cross)))
                    shape[j, k] = shape_from_phase(phase[j, k], th)
    return Peaks(speed_rpm=wf.speed_rpm.copy(), resolution_hz=wf.resolution_hz, sync_frequency_hz=sync_f,
                 sync_amplitude_um=sync_a, frequency_hz=freq, amplitude_um=amp, ratio=ratio, ring_ratio=rring,
                 phase_deg=phase, shape=shape, ring_speed_rpm=ring, global_max_um=gmax)


# --------------------------------------------------------------------------------------------
# regimes
# --------------------------------------------------------------------------------------------
SYNC = "sync"
LABELS = ("Sub 1", "Sub 2", "Sub 3", "Sub 1/2")


@dataclass(frozen=True)
class FilmSignals:
    """Whirl of both films of one floating ring bearing, for the CLC check (per-sample arrays).

    ``inner_m`` = journal − ring displacement, ``outer_m`` = ring displacement (RUNUP_API.md), m,
    both real or both complex x + iy; eccentricity ratios of the inner and outer film.
    """

    name: str
    inner_m: np.ndarray
    outer_m: np.ndarray
    inner_eccentricity: np.ndarray
    outer_eccentricity: np.ndarray


@dataclass(frozen=True)
class Regime:
    """A contiguous run of segments with one dominant label ("sync" = synchronous only)."""

    label: str
    start_rpm: float
    stop_rpm: float
    n_segments: int
    frequency_hz: tuple[float, float]   # range of the dominant sub-synchronous frequency (NaN for sync)
    ratio: tuple[float, float]          # range of |f|/Ω
    ring_ratio: tuple[float, float]     # range of |f|/Ω_r
    shape: str                          # most frequent mode shape of the dominant peak ("" unknown)
    max_amplitude_um: float             # of the dominant sub peak (1X for sync)
    clc: bool

    @property
    def text(self) -> str:
        what = "synchronous only" if self.label == SYNC else self.label
        extra = " (CLC)" if self.clc else ""
        return f"{what} from {self.start_rpm / 1000:.0f} to {self.stop_rpm / 1000:.0f} krpm{extra}"


@dataclass(frozen=True)
class Transition:
    """A boundary between consecutive regimes: 'jump' (sub → other sub), 'onset' (sync → sub), 'end'."""

    speed_rpm: float
    from_label: str
    to_label: str
    kind: str
    frequency_before_hz: float
    frequency_after_hz: float


@dataclass(frozen=True)
class RegimeSummary:
    """Per-segment labels, contiguous regimes, transitions, components present, CLC flags, thresholds."""

    speed_rpm: np.ndarray          # (n_seg,)
    labels: np.ndarray             # (n_seg,) dominant label per segment (after merging short runs)
    present: tuple                 # (n_seg,) tuple of labels present per segment
    peak_labels: np.ndarray        # (n_seg, n_sub) label of each tracked sub peak ("" absent)
    track: np.ndarray              # (n_seg, n_sub) track id of each peak (-1 absent)
    film: np.ndarray               # (n_seg, n_sub) "inner" | "outer" | "harmonic" | ""
    clc: np.ndarray                # (n_seg,) bool
    clc_bearings: tuple            # (n_seg,) tuple of bearing names flagged
    peaks: Peaks
    regimes: tuple[Regime, ...]
    transitions: tuple[Transition, ...]
    components: dict               # label -> list of (start_rpm, stop_rpm) where present
    thresholds: RegimeThresholds
    ring_speed_source: str         # "given" | "assumed"
    shape_source: str              # "journals" | "not available"
    clc_evaluated: bool

    @property
    def jumps(self) -> tuple[Transition, ...]:
        return tuple(tr for tr in self.transitions if tr.kind == "jump")

    def describe(self) -> list[str]:
        """One sentence per regime, e.g. 'Sub 1 from 40 to 75 krpm'."""
        return [r.text for r in self.regimes]

    def to_json_dict(self) -> dict:
        def num(v):
            v = float(v)
            return v if math.isfinite(v) else None

        def rng(pair):
            return [num(pair[0]), num(pair[1])]

        th = self.thresholds.to_dict()
        th["ring_speed"] = ("given" if self.ring_speed_source == "given"
                            else f"assumed Omega_r/Omega = {self.thresholds.assumed_ring_speed_ratio:g}")
        th["mode_shape"] = self.shape_source
        th["clc"] = "evaluated" if self.clc_evaluated else "not evaluated (no film signals)"
        dom = self._dominant()
        return {
            "regimes": [{"label": r.label, "start_rpm": num(r.start_rpm), "stop_rpm": num(r.stop_rpm),
                         "n_segments": r.n_segments, "frequency_hz": rng(r.frequency_hz), "ratio": rng(r.ratio),
                         "ring_ratio": rng(r.ring_ratio), "shape": r.shape,
                         "max_amplitude_um": num(r.max_amplitude_um), "clc": r.clc, "text": r.text}
                        for r in self.regimes],
            "transitions": [{"speed_rpm": num(t.speed_rpm), "from": t.from_label, "to": t.to_label, "kind": t.kind,
                             "frequency_before_hz": num(t.frequency_before_hz),
                             "frequency_after_hz": num(t.frequency_after_hz)} for t in self.transitions],
            "components": {k: [[num(a), num(b)] for a, b in v] for k, v in self.components.items()},
            "clc": [{"start_rpm": num(a), "stop_rpm": num(b)} for a, b in _ranges(self.speed_rpm, self.clc)],
            "thresholds": th,
            "segments": {"speed_rpm": [num(v) for v in self.speed_rpm], "label": [str(v) for v in self.labels],
                         "sync_amplitude_um": [num(v) for v in self.peaks.sync_amplitude_um],
                         "sub_frequency_hz": [num(v) for v in dom[0]], "sub_amplitude_um": [num(v) for v in dom[1]],
                         "clc": [bool(v) for v in self.clc]},
        }

    def _dominant(self):
        """Frequency and amplitude of the largest sub peak of each segment (NaN if none)."""
        return self.peaks.frequency_hz[:, 0], self.peaks.amplitude_um[:, 0]


def _boundaries(speed: np.ndarray) -> np.ndarray:
    """Speed at the edges between consecutive segments (midpoints), with the ends at the end segments."""
    mid = 0.5 * (speed[1:] + speed[:-1])
    return np.concatenate(([speed[0]], mid, [speed[-1]]))


def _ranges(speed: np.ndarray, mask) -> list[tuple[float, float]]:
    """Speed ranges of the runs of True in ``mask`` (in time order)."""
    mask = np.asarray(mask, dtype=bool)
    edges = _boundaries(speed)
    out, j = [], 0
    while j < len(mask):
        if mask[j]:
            k = j
            while k + 1 < len(mask) and mask[k + 1]:
                k += 1
            out.append((float(edges[j]), float(edges[k + 1])))
            j = k + 1
        else:
            j += 1
    return out


def _runs(labels) -> list[tuple[str, int, int]]:
    out, j = [], 0
    while j < len(labels):
        k = j
        while k + 1 < len(labels) and labels[k + 1] == labels[j]:
            k += 1
        out.append((labels[j], j, k + 1))
        j = k + 1
    return out


def _tracks(peaks: Peaks, th: RegimeThresholds) -> np.ndarray:
    """Link peaks of consecutive segments into tracks (greedy, largest peak first)."""
    n, m = peaks.frequency_hz.shape
    track = np.full((n, m), -1, dtype=int)
    last: dict[int, tuple[int, float]] = {}                # track id -> (segment, frequency)
    next_id = 0
    for j in range(n):
        used: set[int] = set()
        for k in range(m):
            fk = peaks.frequency_hz[j, k]
            if not np.isfinite(fk):
                continue
            tol = max(th.track_tolerance * abs(fk), 3.0 * peaks.resolution_hz[j])
            best, best_d = -1, math.inf
            for tid, (jl, fl) in last.items():
                if tid in used or j - jl > th.track_max_gap + 1 or np.sign(fl) != np.sign(fk):
                    continue
                d = abs(fk - fl)
                if d <= tol and d < best_d:
                    best, best_d = tid, d
            if best < 0:
                best, next_id = next_id, next_id + 1
            track[j, k] = best
            used.add(best)
            last[best] = (j, fk)
    return track


def _clc_flags(wf: Waterfall, films, th: RegimeThresholds):
    n = wf.n_segments
    flags = np.zeros(n, dtype=bool)
    names: list[list[str]] = [[] for _ in range(n)]
    for film in films:
        if not isinstance(film, FilmSignals):
            raise TypeError(f"films must hold FilmSignals, got {type(film).__name__}")
        sub = []
        for part in ("inner_m", "outer_m"):
            x = _as_1d(f"films[{film.name!r}].{part}", getattr(film, part), complex_ok=True)
            if len(x) != wf.n_samples:
                raise ValueError(f"films[{film.name!r}].{part} has {len(x)} samples, the waterfall's signal "
                                 f"{wf.n_samples}")
            freq, amp, ph, enbw = _segment_spectra(x, wf.sample_rate_hz, wf.start, wf.stop, wf.nfft, wf.window,
                                                   wf.max_frequency_hz)
            w = Waterfall(t_s=wf.t_s, speed_rpm=wf.speed_rpm, frequency_hz=freq, amplitude_um=amp * M_TO_UM,
                          phase_rad=ph, segment_s=wf.segment_s, speed_change=wf.speed_change, sweep_hz=wf.sweep_hz,
                          enbw_hz=enbw, start=wf.start, stop=wf.stop, sample_rate_hz=wf.sample_rate_hz,
                          n_samples=wf.n_samples, nfft=wf.nfft, two_sided=bool(np.iscomplexobj(x)),
                          window=wf.window, max_frequency_hz=wf.max_frequency_hz)
            g = _global_max(w)
            dominant = []
            for j in range(n):
                c = _sub_candidates(w, j, th, g, 1)
                dominant.append(float(w.frequency_hz[c[0]]) if c else math.nan)
            sub.append(dominant)
        e_in = wf.segment_max(_as_1d("inner_eccentricity", film.inner_eccentricity))
        e_out = wf.segment_max(_as_1d("outer_eccentricity", film.outer_eccentricity))
        for j in range(n):
            fi, fo = sub[0][j], sub[1][j]
            if not (np.isfinite(fi) and np.isfinite(fo)) or np.sign(fi) != np.sign(fo):
                continue
            locked = abs(fi - fo) <= max(th.clc_lock_tolerance * abs(fo), wf.resolution_hz[j])
            if locked and e_in[j] >= th.clc_min_eccentricity and e_out[j] >= th.clc_min_eccentricity:
                flags[j] = True
                names[j].append(film.name)
    return flags, tuple(tuple(v) for v in names)


def identify_regimes(wf: Waterfall, *, ring_speed_rpm=None, journals=None, films=(),
                     thresholds: RegimeThresholds | None = None) -> RegimeSummary:
    """Label Sub 1 / Sub 2 / Sub 3 / synchronous per segment, contiguous regimes, jumps and CLC.

    Rules (thresholds from :class:`RegimeThresholds`, all in the JSON):

    1. Peaks: :func:`track_peaks`; a weaker peak at 2f, 3f, Ω − f or Ω − 2f of the segment's largest
       sub-synchronous peak f (within 3 % or 2 resolution bins) is a harmonic or combination tone of
       that limit cycle and gets no label; the others, from segment to segment within 8 % (or 3
       resolution bins), form tracks (gaps of up to 2 segments allowed).
    2. Film of a track, voted over its first 3 segments: outer-film whirl if f/Ω_r ≤ 0.65 at
       onset, else inner-film whirl. At onset an outer-film whirl runs near ½Ω_r and an inner-film
       whirl near ½(Ω + Ω_r) (VALIDATION.md §4); once locked to a rotor natural frequency a whirl
       keeps its film for the rest of its track even if its ratio drifts. Without ring speed
       Ω_r = 0.25 Ω is assumed.
    3. Label of a peak: outer → "Sub 3"; inner and conical (|Δφ| ≥ 120° between the journals) →
       "Sub 1"; inner and cylindrical (|Δφ| ≤ 60°) → "Sub 2"; inner with mixed or unknown shape
       (no journal signals, e.g. one measured probe) → "Sub 1/2".
    4. Segment label: the label of its largest sub-synchronous peak, "sync" if none passed; runs
       shorter than 2 segments merge into the previous run. Regime edges and transition speeds are
       midpoints between the centre speeds of the segments either side.
    5. CLC (needs ``films``): in a segment, the dominant sub-synchronous whirl of the inner film
       (journal − ring) and of the outer film (ring) are locked, |f_i − f_o| ≤ max(3 % of f, one
       resolution bin), and the peak eccentricity of both films in the segment is ≥ 0.6.

    Parameters
    ----------
    wf : Waterfall
        Waterfall of the station signal (e.g. the compressor nose).
    ring_speed_rpm : array, optional
        Mean ring speed per sample or per segment, rpm.
    journals : (signal, signal), optional
        Compressor- and turbine-side journal displacement, per sample (see :func:`track_peaks`).
    films : sequence of FilmSignals
        Per floating ring bearing, for the CLC check.
    thresholds : RegimeThresholds, optional
    """
    th = thresholds or RegimeThresholds()
    peaks = track_peaks(wf, ring_speed_rpm=ring_speed_rpm, journals=journals, thresholds=th)
    n, m = peaks.frequency_hz.shape
    harmonic = np.zeros((n, m), dtype=bool)                # nonlinear orbits: harmonics, combination tones
    for j in range(n):
        f0, fr = abs(peaks.frequency_hz[j, 0]), wf.speed_hz[j]
        for k in range(1, m):
            fk = abs(peaks.frequency_hz[j, k])
            if np.isfinite(f0) and np.isfinite(fk):
                tol = max(th.harmonic_tolerance * fk, 2.0 * wf.resolution_hz[j])
                harmonic[j, k] = min(abs(fk - c) for c in (2 * f0, 3 * f0, fr - f0, fr - 2 * f0)) <= tol
    masked = np.where(harmonic, np.nan, peaks.frequency_hz)
    track = _tracks(dataclasses.replace(peaks, frequency_hz=masked), th)
    ring_hz = (peaks.ring_speed_rpm / 60.0 if peaks.ring_speed_rpm is not None
               else th.assumed_ring_speed_ratio * wf.speed_hz)
    votes: dict[int, list[bool]] = {}
    for j in range(n):
        for k in range(m):
            tid = track[j, k]
            if tid >= 0 and len(votes.setdefault(tid, [])) < th.onset_segments and ring_hz[j] > 0:
                votes[tid].append(abs(peaks.frequency_hz[j, k]) / ring_hz[j] <= th.outer_max_ring_ratio)
    outer = {tid: sum(v) * 2 > len(v) for tid, v in votes.items()}
    film = np.full((n, m), "", dtype=object)
    plabel = np.full((n, m), "", dtype=object)
    for j in range(n):
        for k in range(m):
            tid = track[j, k]
            if harmonic[j, k]:
                film[j, k] = "harmonic"
            if tid < 0:
                continue
            film[j, k] = "outer" if outer.get(tid, False) else "inner"
            if film[j, k] == "outer":
                plabel[j, k] = "Sub 3"
            else:
                plabel[j, k] = {"conical": "Sub 1", "cylindrical": "Sub 2"}.get(peaks.shape[j, k], "Sub 1/2")
    raw = [plabel[j, 0] if plabel[j, 0] else SYNC for j in range(n)]    # column 0 is the largest peak
    labels = list(raw)
    changed = True
    while changed and len(_runs(labels)) > 1:              # merge short runs into the previous (or next) one
        changed = False
        runs = _runs(labels)
        for r, (lab, a, b) in enumerate(runs):
            if b - a < th.min_regime_segments:
                new = runs[r - 1][0] if r > 0 else runs[r + 1][0]
                labels[a:b] = [new] * (b - a)
                changed = True
                break
    present = tuple(tuple(sorted({str(v) for v in plabel[j] if v})) for j in range(n))
    clc, clc_names = (_clc_flags(wf, films, th) if films else (np.zeros(n, dtype=bool), tuple(() for _ in range(n))))
    edges = _boundaries(wf.speed_rpm)
    regimes = []
    for lab, a, b in _runs(labels):
        sel = [j for j in range(a, b) if plabel[j, 0] == lab] if lab != SYNC else []
        if sel:
            fr = np.abs(peaks.frequency_hz[sel, 0])
            rr, rg = peaks.ratio[sel, 0], peaks.ring_ratio[sel, 0]
            shapes = [s for s in peaks.shape[sel, 0] if s]
            shp = max(set(shapes), key=shapes.count) if shapes else ""
            amax = float(np.max(peaks.amplitude_um[sel, 0]))
            fpair = (float(fr.min()), float(fr.max()))
            rpair = (float(rr.min()), float(rr.max()))
            gpair = (float(np.min(rg)), float(np.max(rg))) if np.all(np.isfinite(rg)) else (math.nan, math.nan)
        else:
            fpair = rpair = gpair = (math.nan, math.nan)
            shp, amax = "", float(peaks.sync_amplitude_um[a:b].max())
        regimes.append(Regime(label=lab, start_rpm=float(edges[a]), stop_rpm=float(edges[b]), n_segments=b - a,
                              frequency_hz=fpair, ratio=rpair, ring_ratio=gpair, shape=shp, max_amplitude_um=amax,
                              clc=bool(clc[a:b].any())))
    transitions = []
    runs = _runs(labels)
    for (la, a0, a1), (lb, b0, b1) in zip(runs[:-1], runs[1:]):
        kind = "jump" if la != SYNC and lb != SYNC else ("onset" if la == SYNC else "end")
        transitions.append(Transition(speed_rpm=float(edges[a1]), from_label=la, to_label=lb, kind=kind,
                                      frequency_before_hz=float(abs(peaks.frequency_hz[a1 - 1, 0])),
                                      frequency_after_hz=float(abs(peaks.frequency_hz[b0, 0]))))
    components = {}
    for lab in LABELS:
        mask = [lab in p for p in present]
        if any(mask):
            components[lab] = _ranges(wf.speed_rpm, mask)
    return RegimeSummary(speed_rpm=wf.speed_rpm.copy(), labels=np.asarray(labels, dtype=object), present=present,
                         peak_labels=plabel, track=track, film=film, clc=clc, clc_bearings=clc_names, peaks=peaks,
                         regimes=tuple(regimes), transitions=tuple(transitions), components=components,
                         thresholds=th, ring_speed_source="given" if ring_speed_rpm is not None else "assumed",
                         shape_source="journals" if journals is not None else "not available",
                         clc_evaluated=bool(films))


# --------------------------------------------------------------------------------------------
# similarity of two waterfalls
# --------------------------------------------------------------------------------------------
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


# --------------------------------------------------------------------------------------------
# measured probe data
# --------------------------------------------------------------------------------------------
_CHANNELS = {"displacement": ("displacement_m", "displacement_um"),
             "x": ("displacement_x_m", "displacement_x_um"),
             "y": ("displacement_y_m", "displacement_y_um")}


@dataclass(frozen=True)
class Probe:
    """A measured (or exported) probe record; RunUp-like: ``t_s``, ``speed_rpm``, ``displacement()``."""

    t_s: np.ndarray
    speed_rpm: np.ndarray
    channels: dict              # "displacement" | "x" | "y" -> (n,) m
    path: str = ""
    ring_speed_rpm: np.ndarray | None = None

    @property
    def station_names(self) -> tuple[str, ...]:
        return ("probe",)

    def displacement(self, station=None, direction: str | None = None) -> np.ndarray:
        """Displacement, m: ``direction`` "x", "y", "xy" (complex x + iy) or None (the single channel,
        else x). ``station`` is accepted for RunUp compatibility and ignored (one probe)."""
        if direction is None:
            direction = "displacement" if "displacement" in self.channels else "x"
        if direction == "xy":
            if "x" not in self.channels or "y" not in self.channels:
                raise ValueError(f"{self.path or 'probe'}: direction 'xy' needs x and y channels, "
                                 f"have {sorted(self.channels)}")
            return self.channels["x"] + 1j * self.channels["y"]
        if direction not in self.channels:
            raise ValueError(f"{self.path or 'probe'}: no channel {direction!r}, have {sorted(self.channels)}")
        return self.channels[direction]


def _columns_from(path: Path, names: list[str], get) -> Probe:
    missing = [c for c in ("time_s", "speed_rpm") if c not in names]
    if missing:
        raise ValueError(f"{path}: missing column {missing[0]!r} (found: {', '.join(names)})")
    channels = {}
    for key, (m_name, um_name) in _CHANNELS.items():
        if m_name in names and um_name in names:
            raise ValueError(f"{path}: both {m_name!r} and {um_name!r} given; keep one")
        if m_name in names:
            channels[key] = _as_1d(f"{path}: column {m_name!r}", get(m_name))
        elif um_name in names:
            channels[key] = _as_1d(f"{path}: column {um_name!r}", get(um_name)) * UM_TO_M
    if not channels:
        raise ValueError(f"{path}: missing column 'displacement_m' (or displacement_um, or displacement_x_m and "
                         f"displacement_y_m, or their _um forms; found: {', '.join(names)})")
    if ("x" in channels) != ("y" in channels) and "displacement" not in channels:
        have = "x" if "x" in channels else "y"
        other = "y" if have == "x" else "x"
        raise ValueError(f"{path}: missing column 'displacement_{other}_m' (or _um) next to displacement_{have}")
    t = _as_1d(f"{path}: column 'time_s'", get("time_s"))
    speed = _as_1d(f"{path}: column 'speed_rpm'", get("speed_rpm"))
    ring = _as_1d(f"{path}: column 'ring_speed_rpm'", get("ring_speed_rpm")) if "ring_speed_rpm" in names else None
    for key, v in channels.items():
        if len(v) != len(t):
            raise ValueError(f"{path}: channel {key!r} has {len(v)} samples, time_s {len(t)}")
    if len(speed) != len(t) or (ring is not None and len(ring) != len(t)):
        raise ValueError(f"{path}: columns have different lengths")
    if np.any(speed < 0):
        raise ValueError(f"{path}: speed_rpm must be >= 0, got {speed.min():g}")
    try:
        sample_rate_hz(t)
    except ValueError as exc:
        raise ValueError(f"{path}: column 'time_s': {exc}") from None
    return Probe(t_s=t, speed_rpm=speed, channels=channels, path=str(path), ring_speed_rpm=ring)


def read_probe(path) -> Probe:
    """Read a probe record from CSV or NPZ.

    Columns (CSV header line, or NPZ keys): ``time_s``, ``speed_rpm`` and ``displacement_m`` or
    ``displacement_x_m`` and ``displacement_y_m`` (µm versions named ``*_um`` are converted to m);
    optional ``ring_speed_rpm``. CSV: comma-separated, one header line, lines starting with '#'
    ignored. Times must be uniformly sampled.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Unknown suffix, a missing or malformed column (named, with the file), non-uniform times.
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    suffix = p.suffix.lower()
    if suffix == ".npz":
        with np.load(p, allow_pickle=False) as z:
            names = list(z.files)
            if "station_xy_m" in names:
                raise ValueError(f"{p}: this is a simulated run-up (frbenv.nonlinear.runup.RunUp.save); use load_source()")
            data = {k: z[k] for k in names}
        return _columns_from(p, names, data.__getitem__)
    if suffix in (".csv", ".txt"):
        with open(p, encoding="utf-8") as fh:
            header = None
            n_skip = 0
            for line in fh:
                n_skip += 1
                if line.strip() and not line.lstrip().startswith("#"):
                    header = [h.strip() for h in line.split(",")]
                    break
        if header is None:
            raise ValueError(f"{p}: no header line")
        if len(set(header)) != len(header):
            dup = next(h for h in header if header.count(h) > 1)
            raise ValueError(f"{p}: duplicate column {dup!r}")
        try:
            data = np.loadtxt(p, delimiter=",", skiprows=n_skip, comments="#", ndmin=2)
        except ValueError as exc:
            raise ValueError(f"{p}: not numeric CSV below the header: {exc}") from None
        if data.shape[1] != len(header):
            raise ValueError(f"{p}: {data.shape[1]} values per row, header has {len(header)} columns")
        return _columns_from(p, header, lambda name: data[:, header.index(name)])
    raise ValueError(f"{p}: unknown probe file type {suffix!r} (use .csv or .npz)")


def write_probe(path, t_s, speed_rpm, *, displacement_m=None, x_m=None, y_m=None, ring_speed_rpm=None) -> Path:
    """Write a probe record as CSV or NPZ (by suffix) in the layout :func:`read_probe` reads, in m."""
    p = Path(path)
    cols = {"time_s": _as_1d("t_s", t_s), "speed_rpm": _as_1d("speed_rpm", speed_rpm)}
    if displacement_m is not None:
        cols["displacement_m"] = _as_1d("displacement_m", displacement_m)
    if (x_m is None) != (y_m is None):
        raise ValueError("x_m and y_m go together")
    if x_m is not None:
        cols["displacement_x_m"], cols["displacement_y_m"] = _as_1d("x_m", x_m), _as_1d("y_m", y_m)
    if len(cols) == 2:
        raise ValueError("give displacement_m or x_m and y_m")
    if ring_speed_rpm is not None:
        cols["ring_speed_rpm"] = _as_1d("ring_speed_rpm", ring_speed_rpm)
    n = len(cols["time_s"])
    for k, v in cols.items():
        if len(v) != n:
            raise ValueError(f"{k} has {len(v)} samples, t_s {n}")
    suffix = p.suffix.lower()
    if suffix == ".npz":
        np.savez(p, **cols)
    elif suffix in (".csv", ".txt"):
        np.savetxt(p, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="",
                   fmt="%.17g")
    else:
        raise ValueError(f"{p}: unknown probe file type {suffix!r} (use .csv or .npz)")
    return p


def load_source(path):
    """A probe CSV/NPZ (:class:`Probe`) or a simulated run-up NPZ (``frbenv.nonlinear.runup.RunUp.load``)."""
    p = Path(path)
    if p.suffix.lower() == ".npz" and p.is_file():
        with np.load(p, allow_pickle=False) as z:
            is_runup = "station_xy_m" in z.files
        if is_runup:
            from frbenv.nonlinear.runup import RunUp
            return RunUp.load(p)
    return read_probe(p)


# --------------------------------------------------------------------------------------------
# one call for a run-up or a probe record
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunUpSpectra:
    """Waterfall, regimes and displacement envelope of one station of a run-up or probe record."""

    waterfall: Waterfall
    regimes: RegimeSummary
    envelope: Envelope
    station: str
    direction: str


def _signal(source, station, direction: str) -> np.ndarray:
    if isinstance(source, Probe):
        return source.displacement(station, direction)
    if direction == "xy":
        return source.displacement(station, "x") + 1j * source.displacement(station, "y")
    return source.displacement(station, direction)


def analyse(source, *, station="compressor_nose", direction: str | None = "x", n_bins: int = 100,
            thresholds: RegimeThresholds | None = None, label: str = "", **waterfall_kw) -> RunUpSpectra:
    """Waterfall, regime summary and envelope of a run-up (RunUp-like) or a :class:`Probe`.

    From a simulated run-up (attributes of RUNUP_API.md) the ring speed (mean over the floating
    ring bearings of ``ring_speed_ratio`` × speed), the first and last journals (mode shape) and
    each bearing's film whirls and eccentricities (CLC) are used too; a probe gives only what it
    holds (ring speed if it has the column). ``direction``: "x", "y" or "xy" (complex, forward and
    backward whirl); for a single-channel probe None.
    """
    if isinstance(source, (str, Path)):
        source = load_source(source)
    for attr in ("t_s", "speed_rpm", "displacement"):
        if not hasattr(source, attr):
            raise TypeError(f"source must be a RunUp-like object or a Probe (no attribute {attr!r}), "
                            f"got {type(source).__name__}")
    if isinstance(source, Probe) and direction == "x" and "x" not in source.channels:
        direction = None
    t, speed = np.asarray(source.t_s, dtype=float), np.asarray(source.speed_rpm, dtype=float)
    sig = _signal(source, station, direction)
    name = "probe" if isinstance(source, Probe) else str(station)
    wf = waterfall(t, speed, sig, label=label, **waterfall_kw)
    ring = journals = None
    films = []
    if isinstance(source, Probe):
        ring = source.ring_speed_rpm
    elif hasattr(source, "ring_speed_ratio") and hasattr(source, "journal_xy_m"):
        rsr = np.asarray(source.ring_speed_ratio, dtype=float)
        if rsr.ndim == 2 and rsr.shape[1] > 0:
            ring = speed * rsr.mean(axis=1)
        jxy = np.asarray(source.journal_xy_m, dtype=float)
        pick = (lambda a: a[..., 0] + 1j * a[..., 1]) if np.iscomplexobj(sig) else (
            lambda a: a[..., 1] if direction == "y" else a[..., 0])
        if jxy.ndim == 3 and jxy.shape[1] >= 2:
            journals = (pick(jxy[:, 0]), pick(jxy[:, -1]))
        if hasattr(source, "ring_xy_m") and hasattr(source, "eccentricity"):
            rxy = np.asarray(source.ring_xy_m, dtype=float)
            ecc = np.asarray(source.eccentricity, dtype=float)
            names = tuple(getattr(source, "bearing_names", ())) or tuple(f"bearing{i}" for i in range(jxy.shape[1]))
            for i, bname in enumerate(names):
                films.append(FilmSignals(name=bname, inner_m=pick(jxy[:, i] - rxy[:, i]), outer_m=pick(rxy[:, i]),
                                         inner_eccentricity=ecc[:, i, 0], outer_eccentricity=ecc[:, i, 1]))
    regimes = identify_regimes(wf, ring_speed_rpm=ring, journals=journals, films=films, thresholds=thresholds)
    env = displacement_envelope(t, speed, sig, n_bins=n_bins, label=label)
    return RunUpSpectra(waterfall=wf, regimes=regimes, envelope=env, station=name,
                        direction=direction or "displacement")
