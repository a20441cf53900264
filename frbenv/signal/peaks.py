"""Peak tracking on a waterfall: the synchronous (1X) line and the dominant sub-synchronous peaks of
every segment, their mode shape from the phase between the journals, and every threshold used
(`RegimeThresholds`)."""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from frbenv.signal.series import M_TO_UM, UM_TO_M, _as_1d
from frbenv.signal.waterfall import Waterfall, _segment_spectra

__all__ = ["RegimeThresholds", "Peaks", "shape_from_phase", "track_peaks"]


@dataclass(frozen=True)
class RegimeThresholds:
    """Every threshold of peak tracking and regime identification (written into the JSON).

    Sub-synchronous peaks are local maxima of a segment's spectrum with sub_band[0]·Ω ≤ |f| ≤
    sub_band[1]·Ω, |f| ≥ 2 resolution bins (clear of the detrend residue at 0 Hz) and outside the
    1X main lobe, above the segment's noise floor (``floor_factor`` × the median amplitude of the
    whole segment spectrum outside 0 Hz and the 1X lobe), and either

    * ≥ ``min_fraction_of_max`` × the waterfall's largest amplitude (any of the ``n_sub`` kept), or
    * the segment's largest such peak, with a lobe amplitude ≥ ``sub_over_sync`` × the segment's
      1X amplitude, or ≥ ``clearance_fraction`` × ``clearance_m`` (when a clearance is given):
      a whirl larger than the synchronous response, or a sizeable fraction of the clearance, is
      never dropped because a larger line elsewhere in the run-up sets the relative threshold.

    (Until issue 32 the floor was the median of the search band alone; at low speed the band is
    only a few resolution bins wide and a strong whirl's own main lobe raised that median above
    the whirl: the cv_turbo whirl of 49 µm at 18 krpm was dropped as below 5 × 17 µm.)

    Parameters
    ----------
    sub_band : (float, float)
        Search band of sub-synchronous peaks, fractions of the rotation frequency Ω, 0 < lo < hi < 1.
    min_fraction_of_max : float
        Relative to the waterfall's largest amplitude.
    floor_factor : float
        Relative to the segment's median amplitude (whole spectrum).
    sub_over_sync : float
        The segment's largest sub-synchronous peak is kept when ≥ this × its 1X amplitude ...
    clearance_fraction : float
        ... or ≥ this × ``clearance_m``.
    clearance_m : float or None
        Reference clearance, m (``frb runup``: the smallest inner clearance); None: no such rule.
    n_sub : int
        Sub-synchronous peaks kept per segment (largest first).
    cylindrical_max_phase_deg, conical_min_phase_deg : float
        |Δφ| between the journals ≤ the first: cylindrical (in phase); ≥ the second: conical
        (anti-phase); between: mixed; degrees.
    outer_max_ring_ratio : float
        A track is an outer-film whirl (Sub 3) when most of its onset segments have |f| ≤ this ×
        Ω_ring.
    assumed_ring_speed_ratio : float
        Ω_ring / Ω used when no ring speed is given (docs/validation.md §4).
    track_tolerance, track_resolution_bins : float
        A peak continues a track within this fraction of its frequency or this many resolution bins.
    track_max_gap : int
        Segments a track may miss and still continue.
    onset_segments : int
        Segments at a track's start that vote on its film.
    shape_switch_segments : int
        Hysteresis: a track's label changes (Sub 1 ↔ Sub 2) only after this many segments of the
        other definite shape.
    min_regime_segments : int
        Shorter runs of sub-synchronous labels merge into the previous regime.
    switch_ratio : float
        Hysteresis, ≥ 1: another track leads a segment only at ≥ this × the leading track's
        amplitude (or when the leading track ends).
    harmonic_tolerance : float
        A weaker peak at 2f, 3f, Ω − f or Ω − 2f of the largest one, within this fraction (or two
        resolution bins), is its harmonic or combination.
    clc_lock_tolerance : float
        Inner- and outer-film whirl frequencies within this fraction (or one resolution bin) are
        locked (CLC) ...
    clc_min_eccentricity : float
        ... when both films' peak eccentricity ratio in the segment is ≥ this, in (0, 1).

    Raises
    ------
    ValueError
        A threshold out of its range (named).
    """

    sub_band: tuple[float, float] = (0.04, 0.95)   # search band, fraction of the rotation frequency Ω
    min_fraction_of_max: float = 0.05              # relative to the largest amplitude of the waterfall
    floor_factor: float = 5.0                      # relative to the segment's median (whole spectrum)
    sub_over_sync: float = 1.0                     # the largest sub peak ≥ 1 × 1X is always kept
    clearance_fraction: float = 0.1                # ... or ≥ 10 % of clearance_m
    clearance_m: float | None = None               # reference clearance (frb runup: smallest inner clearance)
    n_sub: int = 3                                 # sub-synchronous peaks kept per segment (largest first)
    cylindrical_max_phase_deg: float = 60.0        # |Δφ| between journals ≤ 60° → cylindrical (in phase)
    conical_min_phase_deg: float = 120.0           # |Δφ| ≥ 120° → conical (anti-phase); between: mixed
    outer_max_ring_ratio: float = 0.65             # at a track's onset f/Ω_r ≤ 0.65 → outer-film whirl (Sub 3)
    assumed_ring_speed_ratio: float = 0.25         # Ω_r/Ω used when no ring speed is given (docs/validation.md §4)
    track_tolerance: float = 0.08                  # a peak continues a track within 8 % ...
    track_resolution_bins: float = 1.0             # ... or 1 resolution bin (3 until issue 32: at low speed
                                                   # 3 bins of 74 Hz linked a 283 Hz Sub 1 to a 364 Hz Sub 2)
    track_max_gap: int = 2                         # segments a track may miss and still continue
    onset_segments: int = 3                        # segments at a track's start that vote on its film
    shape_switch_segments: int = 4                 # hysteresis: a track's label changes (Sub 1 <-> Sub 2) only
                                                   # after 4 segments of the other definite shape
    min_regime_segments: int = 2                   # shorter runs of sub labels merge into the previous regime
    switch_ratio: float = 2.0                      # hysteresis: another track leads a segment only when
                                                   # ≥ 2 × the leading track's amplitude (or it ends)
    harmonic_tolerance: float = 0.03               # a weaker peak at 2f, 3f, Ω − f or Ω − 2f of the largest one
                                                   # (within 3 % or 2 resolution bins) is its harmonic/combination
    clc_lock_tolerance: float = 0.03               # inner and outer whirl within 3 % (or one resolution bin)
    clc_min_eccentricity: float = 0.6              # ... and both films' peak eccentricity ≥ 0.6 in the segment

    def __post_init__(self):
        lo, hi = self.sub_band
        if not 0.0 < lo < hi < 1.0:
            raise ValueError(f"sub_band must satisfy 0 < lo < hi < 1, got {self.sub_band}")
        for name in ("min_fraction_of_max", "floor_factor", "track_tolerance", "clc_lock_tolerance", "harmonic_tolerance",
                     "outer_max_ring_ratio", "assumed_ring_speed_ratio", "sub_over_sync", "clearance_fraction",
                     "track_resolution_bins"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if not self.switch_ratio >= 1:
            raise ValueError(f"switch_ratio must be >= 1, got {self.switch_ratio!r}")
        if self.clearance_m is not None and not (0 < self.clearance_m < 0.01):
            raise ValueError(f"clearance_m must be a clearance in m (0 < c < 0.01) or None, got {self.clearance_m!r}")
        if not 0 < self.cylindrical_max_phase_deg <= self.conical_min_phase_deg < 180:
            raise ValueError("need 0 < cylindrical_max_phase_deg <= conical_min_phase_deg < 180, got "
                             f"{self.cylindrical_max_phase_deg}, {self.conical_min_phase_deg}")
        if not 0 < self.clc_min_eccentricity < 1:
            raise ValueError(f"clc_min_eccentricity must be in (0, 1), got {self.clc_min_eccentricity}")
        for name in ("n_sub", "track_max_gap", "onset_segments", "min_regime_segments", "shape_switch_segments"):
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
    ratios, phase) and "" (shape) where fewer peaks passed the thresholds. Returned by
    `track_peaks`; n_seg is the waterfall's number of segments.

    Attributes
    ----------
    speed_rpm : ndarray (n_seg,)
        Mean rotor speed of each segment, rpm.
    resolution_hz : ndarray (n_seg,)
        Frequency resolution of each segment, Hz.
    sync_frequency_hz : ndarray (n_seg,)
        The 1X peak, interpolated, Hz.
    sync_amplitude_um : ndarray (n_seg,)
        1X amplitude from the energy of its main lobe, µm.
    frequency_hz : ndarray (n_seg, n_sub)
        Signed, Hz: < 0 a backward whirl (two-sided spectra of complex x + iy signals).
    amplitude_um : ndarray (n_seg, n_sub)
        From the energy of each peak's main lobe, µm.
    ratio : ndarray (n_seg, n_sub)
        |f| / Ω.
    ring_ratio : ndarray (n_seg, n_sub)
        |f| / Ω_ring (NaN without a ring speed).
    phase_deg : ndarray (n_seg, n_sub)
        Phase of the compressor- minus the turbine-side journal at the peak, degrees (NaN without
        journal signals).
    shape : ndarray (n_seg, n_sub) of str
        "cylindrical", "conical", "mixed" or "" (`shape_from_phase`).
    ring_speed_rpm : ndarray (n_seg,) or None
        Ring speed per segment, rpm, when given.
    global_max_um : float
        The waterfall's largest amplitude (the reference of ``min_fraction_of_max``), µm.
    present : ndarray (n_seg, n_sub) of bool
        Where a peak passed.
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
        """Where a sub-synchronous peak passed the thresholds, (n_seg, n_sub) bool."""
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


def _noise_floor(wf: Waterfall, j: int) -> float:
    """Median amplitude of segment j's whole spectrum outside 0 Hz (2 bins) and the 1X lobe, µm."""
    absf = np.abs(wf.frequency_hz)
    res = wf.resolution_hz[j]
    sel = (absf >= 2.0 * res) & (np.abs(absf - wf.speed_hz[j]) > _sync_lobe(wf, j) + res)
    return float(np.median(wf.amplitude_um[j, sel])) if sel.any() else 0.0


def _sub_half_width(wf: Waterfall, j: int, ratio: float) -> float:
    """Half-width of the lobe of a sub-synchronous line at ratio·Ω in segment j (sweep included), Hz."""
    return 2.0 * wf.resolution_hz[j] + 0.5 * ratio * wf.sweep_hz[j]


def _sub_candidates(wf: Waterfall, j: int, th: RegimeThresholds, global_max: float, n_keep: int,
                    sync_um: float | None = None):
    """Bins of the significant sub-synchronous local maxima of segment j, largest first.

    ``sync_um``: the segment's 1X amplitude; with it the largest local maximum is kept also when it
    exceeds ``sub_over_sync`` × 1X or ``clearance_fraction`` × ``clearance_m`` (see
    `RegimeThresholds`).
    """
    f, a = wf.frequency_hz, wf.amplitude_um[j]
    fr, res = wf.speed_hz[j], wf.resolution_hz[j]
    absf = np.abs(f)
    lobe = _sync_lobe(wf, j) + res
    search = ((absf >= th.sub_band[0] * fr) & (absf <= th.sub_band[1] * fr) & (absf >= 2.0 * res)
              & (np.abs(absf - fr) > lobe))
    idx = np.flatnonzero(search)
    if len(idx) < 3:
        return []
    floor = th.floor_factor * _noise_floor(wf, j)
    thr = max(th.min_fraction_of_max * global_max, floor)
    inner = idx[(idx > 0) & (idx < len(a) - 1)]
    cand = inner[(a[inner] > a[inner - 1]) & (a[inner] >= a[inner + 1]) & (a[inner] > floor)]
    cand = cand[np.argsort(-a[cand], kind="stable")]
    rescue = False
    if len(cand) and a[cand[0]] < thr and sync_um is not None:
        i = int(cand[0])
        amp = wf.lobe_amplitude_um(j, float(f[i]), _sub_half_width(wf, j, abs(f[i]) / fr))
        rescue = amp >= th.sub_over_sync * sync_um or (
            th.clearance_m is not None and amp >= th.clearance_fraction * th.clearance_m * M_TO_UM)
    kept: list[int] = []
    for i in cand:                                       # one peak per Hann main lobe
        if a[i] < thr and not (rescue and not kept):
            break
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
    """Mode shape of a whirl from the phase between the two journals.

    Parameters
    ----------
    phase_deg : float
        Phase Δφ between the two journals' whirl (compressor- minus turbine-side journal), degrees.
    thresholds : RegimeThresholds, optional
        ``cylindrical_max_phase_deg`` (60) and ``conical_min_phase_deg`` (120).

    Returns
    -------
    str
        'cylindrical' (|Δφ| ≤ 60°), 'conical' (|Δφ| ≥ 120°), 'mixed' between, '' for NaN.

    Examples
    --------
    >>> shape_from_phase(30.0), shape_from_phase(-150.0), shape_from_phase(90.0)
    ('cylindrical', 'conical', 'mixed')
    """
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
        cylindrical, anti-phase → conical (see `RegimeThresholds`).
    thresholds : RegimeThresholds, optional

    Returns
    -------
    Peaks
        1X frequency from a parabola through the log amplitudes, 1X and sub-synchronous amplitudes
        from the energy of the main lobe (`Waterfall.band_amplitude_um`), so a line smeared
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
        near_1x = 0.5 * wf.sweep_hz[j] + res            # the swept 1X line's peak lies within this of Ω
        band = np.flatnonzero((f >= fr - near_1x) & (f <= fr + near_1x))
        if fr > 0 and len(band):
            i = int(band[np.argmax(a[band])])
            sync_f[j] = _interp_peak(f, a, i) if 0 < i - band[0] < len(band) - 1 else fr   # edge: no peak
            sync_a[j] = wf.lobe_amplitude_um(j, sync_f[j], lobe)
        if fr <= 0:
            continue
        for k, i in enumerate(_sub_candidates(wf, j, th, gmax, m, sync_a[j])):
            fk = _interp_peak(f, a, i)
            r = abs(fk) / fr
            half = _sub_half_width(wf, j, r)
            freq[j, k], amp[j, k], ratio[j, k] = fk, wf.lobe_amplitude_um(j, fk, half), r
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
