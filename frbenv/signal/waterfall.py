"""Waterfall (short-time Fourier transform) of a displacement signal over a run-up: variable-length
segments that follow the speed sweep, amplitude-correct spectra (`Waterfall`, `waterfall`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from frbenv.signal.series import (DEFAULT_MAX_ORDER, DEFAULT_MIN_REVOLUTIONS, M_TO_UM, MIN_SEGMENT_SAMPLES,
                                  SEGMENT_CAP_FRACTION, ZERO_PAD, _check_fraction, _check_series, sample_rate_hz)

__all__ = ["Waterfall", "waterfall"]


@dataclass(frozen=True)
class Waterfall:
    """Short-time amplitude spectra of one signal over a run-up (one row per segment).

    ``amplitude_um[j, k]`` is amplitude-correct for a sinusoid centred on bin k (window gain divided
    out, one-sided spectra doubled except at 0 Hz): a component A·cos(2πft) shows a peak of height
    A. Two-sided (complex x + iy) spectra run over negative and positive frequencies: forward whirl
    (+x toward +y, the sense of rotation) at f > 0, backward at f < 0; a circular forward orbit of
    radius r shows a peak r at +f.

    Attributes
    ----------
    t_s, speed_rpm : ndarray (n_seg,)
        Segment centre times, s, and mean rotor speed within each segment, rpm.
    frequency_hz : ndarray (n_freq,)
        The common frequency grid (zero-padded FFT), ascending, Hz.
    amplitude_um, phase_rad : ndarray (n_seg, n_freq)
        Amplitude, µm, and phase of the windowed FFT, rad.
    segment_s, speed_change, sweep_hz, enbw_hz : ndarray (n_seg,)
        Segment durations (s), relative speed change, change of the 1X frequency (Hz) and the
        window's equivalent noise bandwidth (Hz) within each segment.
    start, stop : ndarray (n_seg,)
        Sample index range of each segment.
    sample_rate_hz : float
    n_samples, nfft : int
    two_sided : bool
        Complex x + iy input (forward and backward whirl).
    window : str
    max_frequency_hz : float
    settings : dict
        The segmentation and spectrum settings used (speed change, sweep, resolution, overlap, window, nfft).
    label : str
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

    def lobe_amplitude_um(self, j: int, f_peak: float, half_hz: float) -> float:
        """Amplitude of the spectral line at ``f_peak`` (Hz) of segment j from the energy of its lobe, µm.

        As `band_amplitude_um` over [f_peak − half_hz, f_peak + half_hz], but the band stops,
        on either side, where the spectrum rises again after falling below half the line's height:
        the skirt of a larger neighbouring line (a whirl 5 resolution bins below a weak 1X) is not
        counted as energy of this one, while a line smeared flat by the speed sweep keeps all of it.
        """
        f, a = self.frequency_hz, self.amplitude_um[j]
        lo = int(np.searchsorted(f, f_peak - half_hz, side="left"))
        hi = int(np.searchsorted(f, f_peak + half_hz, side="right")) - 1
        if hi < lo:
            return 0.0
        i = min(max(int(np.argmin(np.abs(f - f_peak))), lo), hi)
        half = 0.5 * a[i]
        left = i
        while left > lo and not (a[left - 1] > a[left] and a[left] < half):
            left -= 1
        right = i
        while right < hi and not (a[right + 1] > a[right] and a[right] < half):
            right += 1
        b = a[left:right + 1]
        return float(math.sqrt(float(np.dot(b, b)) * self.bin_hz / self.enbw_hz[j]))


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
    """Variable-length segments [start, stop): see `waterfall` for the rules."""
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

    Examples
    --------
    A 10 µm synchronous component of a run-up from 30 to 60 krpm in 0.5 s, sampled at 10 kHz:

    >>> import numpy as np
    >>> t = np.arange(0.0, 0.5, 1e-4)
    >>> speed = np.linspace(30_000, 60_000, t.size)
    >>> x = 10e-6 * np.cos(2 * np.pi * np.cumsum(speed / 60.0) * 1e-4)
    >>> wf = waterfall(t, speed, x)
    >>> round(float(wf.amplitude_um.max()), 1)                  # µm, amplitude-correct
    10.0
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
