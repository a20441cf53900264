"""Sub-synchronous regimes of a run-up waterfall: Sub 1 / Sub 2 / Sub 3 / synchronous per segment,
contiguous regimes, jumps and critical limit cycles (CLC).

Regimes follow the usual reading of FRB turbocharger waterfalls (Schweizer 2009, Nonlinear Dyn. 57;
Schweizer 2010, JSV 329; Tian et al., Cummins Turbo Technologies): Sub 1 = inner-film whirl of the
conical mode, Sub 2 = inner-film whirl of the cylindrical mode (often after a jump from Sub 1),
Sub 3 = outer-film whirl at a low frequency near ½Ω_r at high speed, Sub 1/2 = inner-film whirl
whose mode shape is mixed or unknown, CLC (critical limit cycle) = inner- and outer-film whirls
locked at one frequency with large amplitude (``PHYSICS``; docs/runup.md, "Regime labels"). Every
threshold used is a field of `RegimeThresholds` and is written into the
JSON summary. A segment is "synchronous only" only if no sub-synchronous line passed; a line larger
than the segment's 1X (or 10 % of a given clearance) always passes.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from frbenv.signal.peaks import Peaks, RegimeThresholds, _global_max, _sub_candidates, track_peaks
from frbenv.signal.series import M_TO_UM, _as_1d
from frbenv.signal.waterfall import Waterfall, _segment_spectra

__all__ = ["SYNC", "LABELS", "PHYSICS", "FilmSignals", "Regime", "Transition", "RegimeSummary", "identify_regimes"]


SYNC = "sync"
LABELS = ("Sub 1", "Sub 2", "Sub 3", "Sub 1/2")
#: what each label means physically (docs/runup.md, "Regime labels"); written into regimes.json
PHYSICS = {
    SYNC: "synchronous only: no sub-synchronous line passed the thresholds in these segments",
    "Sub 1": "inner-film (journal-ring) oil whirl of the conical mode (journals anti-phase)",
    "Sub 2": "inner-film (journal-ring) oil whirl of the cylindrical mode (journals in phase)",
    "Sub 3": "outer-film (ring-housing) oil whirl near 1/2 of the ring speed",
    "Sub 1/2": "inner-film oil whirl of mixed or unknown mode shape (no journal signals, or |dphi| in 60-120 deg)",
}


@dataclass(frozen=True)
class FilmSignals:
    """Whirl of both films of one floating ring bearing, for the CLC check (per-sample arrays).

    ``inner_m`` = journal − ring displacement, ``outer_m`` = ring displacement (docs/runup.md), m,
    both real or both complex x + iy; eccentricity ratios of the inner and outer film. Passed to
    `identify_regimes` (``films``), one per floating ring bearing; every array has one value per
    sample of the waterfall's signal.

    Parameters
    ----------
    name : str
        The bearing (named in ``RegimeSummary.clc_bearings``).
    inner_m : ndarray (n_samples,)
        Journal − ring displacement, m, real or complex x + iy.
    outer_m : ndarray (n_samples,)
        Ring displacement, m, of the same kind.
    inner_eccentricity, outer_eccentricity : ndarray (n_samples,)
        Eccentricity ratios e / c of the two films.
    """

    name: str
    inner_m: np.ndarray
    outer_m: np.ndarray
    inner_eccentricity: np.ndarray
    outer_eccentricity: np.ndarray


@dataclass(frozen=True)
class Regime:
    """A contiguous run of segments with one dominant label ("sync" = synchronous only).

    Attributes
    ----------
    label : str
        "sync" or one of `LABELS` ("Sub 1", "Sub 2", "Sub 3", "Sub 1/2"; their meaning: `PHYSICS`).
    start_rpm, stop_rpm : float
    n_segments : int
    frequency_hz, ratio, ring_ratio : (float, float)
        Range of the dominant sub-synchronous frequency (Hz), of |f|/Ω and of |f|/Ω_ring (NaN for sync).
    shape : str
        Most frequent mode shape of the leading peak ("" unknown).
    max_amplitude_um : float
        Of the leading sub-synchronous peak (1X for sync), µm.
    clc : bool
        A critical limit cycle: inner- and outer-film whirls locked at one frequency, both films
        highly eccentric.
    film : str
        "inner" or "outer" film of the leading track(s) ("" for sync).
    n_tracks : int
    max_sync_amplitude_um : float
        Largest 1X amplitude in the regime, µm.
    shape_ranges : tuple
        ``((shape, start_rpm, stop_rpm), ...)`` of the leading peak.
    """

    label: str
    start_rpm: float
    stop_rpm: float
    n_segments: int
    frequency_hz: tuple[float, float]   # range of the dominant sub-synchronous frequency (NaN for sync)
    ratio: tuple[float, float]          # range of |f|/Ω
    ring_ratio: tuple[float, float]     # range of |f|/Ω_r
    shape: str                          # most frequent mode shape of the leading peak ("" unknown)
    max_amplitude_um: float             # of the leading sub peak (1X for sync)
    clc: bool
    film: str = ""                      # "inner" | "outer" film of the leading track(s) ("" for sync)
    n_tracks: int = 0                   # tracks that led segments of this regime
    max_sync_amplitude_um: float = math.nan   # largest 1X amplitude in the regime
    shape_ranges: tuple = ()            # ((shape, start_rpm, stop_rpm), ...) of the leading peak

    @property
    def text(self) -> str:
        what = "synchronous only" if self.label == SYNC else self.label
        extra = " (CLC)" if self.clc else ""
        return f"{what} from {self.start_rpm / 1000:.0f} to {self.stop_rpm / 1000:.0f} krpm{extra}"


@dataclass(frozen=True)
class Transition:
    """A boundary between consecutive regimes.

    Attributes
    ----------
    speed_rpm : float
    from_label, to_label : str
    kind : str
        'jump' (sub → other sub on another whirl track), 'shape change' (sub → other sub along one
        track: its mode shape changed for good), 'onset' (sync → sub) or 'end' (sub → sync).
    frequency_before_hz, frequency_after_hz : float
    """

    speed_rpm: float
    from_label: str
    to_label: str
    kind: str
    frequency_before_hz: float
    frequency_after_hz: float


@dataclass(frozen=True)
class RegimeSummary:
    """Per-segment labels, contiguous regimes, transitions, components present, CLC flags, thresholds.

    Returned by `identify_regimes`; n_seg is the waterfall's number of segments, n_sub the
    sub-synchronous peaks kept per segment (``thresholds.n_sub``). `describe` gives one sentence
    per regime, ``to_json_dict`` the JSON summary (``regimes.json``).

    Attributes
    ----------
    speed_rpm : ndarray (n_seg,)
        Mean rotor speed of each segment, rpm.
    labels : ndarray (n_seg,) of str
        Dominant label of each segment ("sync" or one of `LABELS`), short runs merged.
    present : tuple (n_seg,) of tuple of str
        Labels of all tracked peaks present in each segment.
    peak_labels : ndarray (n_seg, n_sub) of str
        Label of each tracked sub-synchronous peak ("" absent).
    track : ndarray (n_seg, n_sub) of int
        Track id of each peak (-1 absent or a harmonic).
    film : ndarray (n_seg, n_sub) of str
        "inner", "outer", "harmonic" or "".
    leader : ndarray (n_seg,) of int
        Column of the leading track's peak (-1: none).
    clc : ndarray (n_seg,) of bool
        A critical limit cycle in the segment (False throughout without ``films``).
    clc_bearings : tuple (n_seg,) of tuple of str
        The bearings flagged in each segment.
    peaks : Peaks
        The tracked peaks (`track_peaks`).
    regimes : tuple of Regime
    transitions : tuple of Transition
    components : dict
        ``{label: [(start_rpm, stop_rpm), ...]}``: where each label is present, rpm.
    thresholds : RegimeThresholds
        Those used.
    ring_speed_source : str
        "given", or "assumed" (``thresholds.assumed_ring_speed_ratio``).
    shape_source : str
        "journals" or "not available".
    clc_evaluated : bool
        Film signals were given.
    jumps : tuple of Transition
        The transitions of kind "jump".
    """

    speed_rpm: np.ndarray          # (n_seg,)
    labels: np.ndarray             # (n_seg,) dominant label per segment (after merging short runs)
    present: tuple                 # (n_seg,) tuple of labels present per segment
    peak_labels: np.ndarray        # (n_seg, n_sub) label of each tracked sub peak ("" absent)
    track: np.ndarray              # (n_seg, n_sub) track id of each peak (-1 absent)
    film: np.ndarray               # (n_seg, n_sub) "inner" | "outer" | "harmonic" | ""
    leader: np.ndarray             # (n_seg,) column of the leading track's peak (-1: none)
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
        """The transitions of kind "jump" (from one whirl track to another)."""
        return tuple(tr for tr in self.transitions if tr.kind == "jump")

    def describe(self) -> list[str]:
        """One sentence per regime, e.g. 'Sub 1 from 40 to 75 krpm'."""
        return [r.text for r in self.regimes]

    def to_json_dict(self) -> dict:
        """The JSON summary: regimes, transitions, components, CLC ranges, thresholds and per-segment
        values (non-finite numbers as None)."""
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
        lead = self._leading()
        return {
            "regimes": [{"label": r.label, "start_rpm": num(r.start_rpm), "stop_rpm": num(r.stop_rpm),
                         "n_segments": r.n_segments, "frequency_hz": rng(r.frequency_hz), "ratio": rng(r.ratio),
                         "ring_ratio": rng(r.ring_ratio), "shape": r.shape,
                         "max_amplitude_um": num(r.max_amplitude_um), "clc": r.clc, "text": r.text,
                         "film": r.film, "physics": PHYSICS[r.label], "n_tracks": r.n_tracks,
                         "max_sync_amplitude_um": num(r.max_sync_amplitude_um),
                         "shape_ranges": [{"shape": v, "start_rpm": num(a), "stop_rpm": num(b)}
                                          for v, a, b in r.shape_ranges]}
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
                         "leading_frequency_hz": [num(v) for v in lead[0]],
                         "leading_amplitude_um": [num(v) for v in lead[1]],
                         "clc": [bool(v) for v in self.clc]},
        }

    def _dominant(self):
        """Frequency and amplitude of the largest sub peak of each segment (NaN if none)."""
        return self.peaks.frequency_hz[:, 0], self.peaks.amplitude_um[:, 0]

    def _leading(self):
        """Frequency and amplitude of the leading track's peak of each segment (NaN if none)."""
        rows = np.arange(len(self.leader))
        col = np.maximum(self.leader, 0)
        ok = self.leader >= 0
        return (np.where(ok, self.peaks.frequency_hz[rows, col], np.nan),
                np.where(ok, self.peaks.amplitude_um[rows, col], np.nan))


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
            tol = max(th.track_tolerance * abs(fk), th.track_resolution_bins * peaks.resolution_hz[j])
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


def _shape_states(shapes: list[str], amps: list[float], hold: int) -> list[str]:
    """Mode shape of each point of one track, with hysteresis: "conical", "cylindrical" or "".

    Starts from the amplitude-weighted majority of the definite shapes among the first 2·hold
    points ("" if none); switches only after ``hold`` definite points of the other shape with none of
    the current one between them (mixed or unknown points are neutral), and then from the first of
    those points on.
    """
    first = [(v, a) for v, a in zip(shapes[:2 * hold], amps[:2 * hold]) if v in ("conical", "cylindrical")]
    con = sum(a for v, a in first if v == "conical")
    cyl = sum(a for v, a in first if v == "cylindrical")
    state = "" if not first else ("conical" if con >= cyl else "cylindrical")
    out = []
    streak_shape, streak_start, count = "", 0, 0
    for i, v in enumerate(shapes):
        if v in ("conical", "cylindrical"):
            if v == state:
                count = 0
            else:
                if v != streak_shape or count == 0:
                    streak_shape, streak_start, count = v, i, 0
                count += 1
                if count >= hold:
                    out[streak_start:i] = [v] * (i - streak_start)
                    state, count = v, 0
        out.append(state)
    return out


def _peak_labels(peaks: Peaks, track: np.ndarray, outer: dict, th: RegimeThresholds) -> np.ndarray:
    """Label of every tracked peak: "Sub 3" along an outer-film track; along an inner-film track
    "Sub 1" (conical) or "Sub 2" (cylindrical) by `_shape_states` (hysteresis of
    ``shape_switch_segments``), "Sub 1/2" where no definite shape has been seen."""
    n, m = track.shape
    plabel = np.full((n, m), "", dtype=object)
    points: dict[int, list[tuple[int, int]]] = {}
    for j in range(n):
        for k in range(m):
            if track[j, k] >= 0:
                points.setdefault(int(track[j, k]), []).append((j, k))
    names = {"conical": "Sub 1", "cylindrical": "Sub 2", "": "Sub 1/2"}
    for tid, pts in points.items():
        if outer.get(tid, False):
            labs = ["Sub 3"] * len(pts)
        else:
            states = _shape_states([str(peaks.shape[j, k]) for j, k in pts],
                                   [float(peaks.amplitude_um[j, k]) for j, k in pts], th.shape_switch_segments)
            labs = [names[v] for v in states]
        for (j, k), lab in zip(pts, labs):
            plabel[j, k] = lab
    return plabel


def _leaders(peaks: Peaks, track: np.ndarray, th: RegimeThresholds) -> np.ndarray:
    """Column of the leading track of each segment (-1: no sub-synchronous peak), with hysteresis.

    The leading track keeps the lead while present, until another track reaches ``switch_ratio`` ×
    its amplitude; across a gap of up to ``track_max_gap`` segments it keeps it (the gap segments
    are led by the largest peak present, if any); after a longer gap, or at the start, the largest
    peak leads.
    """
    n = track.shape[0]
    lead = np.full(n, -1, dtype=int)
    current, last_seen = -1, -10**9
    for j in range(n):
        here = {int(t): k for k, t in enumerate(track[j]) if t >= 0}
        if not here:
            continue
        amp = {t: float(peaks.amplitude_um[j, k]) for t, k in here.items()}
        best = max(amp, key=amp.get)
        if current in here:
            if best != current and amp[best] >= th.switch_ratio * amp[current]:
                current = best
        elif current >= 0 and j - last_seen <= th.track_max_gap:
            lead[j] = here[best]                       # the leader's gap: not a change of regime
            continue
        else:
            current = best
        last_seen = j
        lead[j] = here[current]
    return lead


def _merge_short_runs(labels: list, min_segments: int) -> list:
    """Merge runs shorter than ``min_segments`` into a neighbouring run: a short synchronous run into
    the previous (or next) sub-synchronous one, a short sub-synchronous run into a neighbouring
    sub-synchronous run; a short sub-synchronous run between synchronous ones stays (a whirl is
    never relabelled synchronous)."""
    labels = list(labels)
    changed = True
    while changed:
        changed = False
        runs = _runs(labels)
        for r, (lab, a, b) in enumerate(runs):
            if b - a >= min_segments or len(runs) == 1:
                continue
            prev = runs[r - 1][0] if r > 0 else None
            nxt = runs[r + 1][0] if r + 1 < len(runs) else None
            if lab == SYNC:
                new = prev if prev is not None else nxt
            else:
                new = prev if prev not in (None, SYNC) else (nxt if nxt not in (None, SYNC) else None)
            if new is not None:
                labels[a:b] = [new] * (b - a)
                changed = True
                break
    return labels


def _shapes(peaks: Peaks, edges: np.ndarray, sel, col, hold: int):
    """Most frequent mode shape of the leading peaks ``(sel, col)`` and the speed ranges of each shape
    (runs shorter than ``hold`` segments merged into a neighbour), ((shape, start_rpm, stop_rpm), ...)."""
    shapes = [str(peaks.shape[j, c]) or "unknown" for j, c in zip(sel, col)]
    named = [v for v in shapes if v != "unknown"]
    main = max(set(named), key=named.count) if named else ""
    smooth = _merge_short_runs(shapes, hold) if len(shapes) > hold else shapes
    out = []
    for v, a, b in _runs(smooth):
        out.append((v, float(edges[sel[a]]), float(edges[sel[b - 1] + 1])))
    return main, tuple(out)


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

    Rules (thresholds from `RegimeThresholds`, all in the JSON; docs/runup.md "Regime labels"):

    1. Peaks: `track_peaks` (a segment's largest sub-synchronous line is always kept when it
       exceeds its 1X or 10 % of ``thresholds.clearance_m``); a weaker peak at 2f, 3f, Ω − f or
       Ω − 2f of the segment's largest sub-synchronous peak f (within 3 % or 2 resolution bins) is
       a harmonic or combination tone of that limit cycle and gets no label; the others, from
       segment to segment within 8 % (or 1 resolution bin), form tracks (gaps of up to 2 segments).
    2. Film of a track, voted over its first 3 segments: outer-film whirl if f/Ω_r ≤ 0.65 at
       onset, else inner-film whirl. At onset an outer-film whirl runs near ½Ω_r and an inner-film
       whirl near ½(Ω + Ω_r) (docs/validation.md §4); once locked to a rotor natural frequency a whirl
       keeps its film for the rest of its track even if its ratio drifts. Without ring speed
       Ω_r = 0.25 Ω is assumed.
    3. Label along a track: outer → "Sub 3"; inner → "Sub 1" while conical (|Δφ| ≥ 120° between
       the journals), "Sub 2" while cylindrical (|Δφ| ≤ 60°), with hysteresis: the label changes
       only after 4 segments of the other definite shape (mixed segments keep the label); an inner
       track with no definite shape (no journal signals, e.g. one measured probe) → "Sub 1/2".
    4. Segment label: the label of its leading track, "sync" if no peak passed. The leading track
       keeps the lead, with hysteresis, until another reaches 2 × its amplitude or it ends (gaps
       of up to 2 segments keep it). Runs shorter than 2 segments merge into a neighbouring run,
       except that a whirl is never merged into "sync". Regime edges and transition speeds are
       midpoints between the centre speeds of the segments either side. A change of label between
       two tracks is a "jump", along one track a "shape change".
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
        Compressor- and turbine-side journal displacement, per sample (see `track_peaks`).
    films : sequence of FilmSignals
        Per floating ring bearing, for the CLC check.
    thresholds : RegimeThresholds, optional

    Returns
    -------
    RegimeSummary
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
    for j in range(n):
        for k in range(m):
            if harmonic[j, k]:
                film[j, k] = "harmonic"
            if track[j, k] >= 0:
                film[j, k] = "outer" if outer.get(int(track[j, k]), False) else "inner"
    plabel = _peak_labels(peaks, track, outer, th)
    lead = _leaders(peaks, track, th)
    labels = [plabel[j, lead[j]] if lead[j] >= 0 else SYNC for j in range(n)]
    labels = _merge_short_runs(labels, th.min_regime_segments)
    present = tuple(tuple(sorted({str(v) for v in plabel[j] if v})) for j in range(n))
    clc, clc_names = (_clc_flags(wf, films, th) if films else (np.zeros(n, dtype=bool), tuple(() for _ in range(n))))
    edges = _boundaries(wf.speed_rpm)
    regimes = []
    for lab, a, b in _runs(labels):
        sel = [j for j in range(a, b) if lead[j] >= 0 and plabel[j, lead[j]] == lab] if lab != SYNC else []
        sync_max = float(peaks.sync_amplitude_um[a:b].max())
        if sel:
            col = lead[sel]
            fr = np.abs(peaks.frequency_hz[sel, col])
            rr, rg = peaks.ratio[sel, col], peaks.ring_ratio[sel, col]
            shp, shape_ranges = _shapes(peaks, edges, sel, col, th.shape_switch_segments)
            amax = float(np.max(peaks.amplitude_um[sel, col]))
            fpair = (float(fr.min()), float(fr.max()))
            rpair = (float(rr.min()), float(rr.max()))
            gpair = (float(np.min(rg)), float(np.max(rg))) if np.all(np.isfinite(rg)) else (math.nan, math.nan)
            films_of = {str(film[j, c]) for j, c in zip(sel, col)}
            ntr = len({int(track[j, c]) for j, c in zip(sel, col)})
        else:
            fpair = rpair = gpair = (math.nan, math.nan)
            shp, shape_ranges, amax, films_of, ntr = "", (), sync_max, set(), 0
        regimes.append(Regime(label=lab, start_rpm=float(edges[a]), stop_rpm=float(edges[b]), n_segments=b - a,
                              frequency_hz=fpair, ratio=rpair, ring_ratio=gpair, shape=shp, max_amplitude_um=amax,
                              clc=bool(clc[a:b].any()), film="/".join(sorted(films_of)), n_tracks=ntr,
                              max_sync_amplitude_um=sync_max, shape_ranges=shape_ranges))
    transitions = []
    runs = _runs(labels)

    def leading_hz(segments):                         # first segment of ``segments`` with a leading peak
        j = next((j for j in segments if lead[j] >= 0), None)
        return math.nan if j is None else float(abs(peaks.frequency_hz[j, lead[j]]))

    def leading_track(segments):
        j = next((j for j in segments if lead[j] >= 0), None)
        return -1 if j is None else int(track[j, lead[j]])

    for (la, a0, a1), (lb, b0, b1) in zip(runs[:-1], runs[1:]):
        kind = "jump" if la != SYNC and lb != SYNC else ("onset" if la == SYNC else "end")
        if kind == "jump" and leading_track(range(a1 - 1, a0 - 1, -1)) == leading_track(range(b0, b1)) >= 0:
            kind = "shape change"                      # one whirl track whose mode shape changed
        transitions.append(Transition(speed_rpm=float(edges[a1]), from_label=la, to_label=lb, kind=kind,
                                      frequency_before_hz=leading_hz(range(a1 - 1, a0 - 1, -1)) if la != SYNC
                                      else math.nan,
                                      frequency_after_hz=leading_hz(range(b0, b1)) if lb != SYNC else math.nan))
    components = {}
    for lab in LABELS:
        mask = [lab in p for p in present]
        if any(mask):
            components[lab] = _ranges(wf.speed_rpm, mask)
    return RegimeSummary(speed_rpm=wf.speed_rpm.copy(), labels=np.asarray(labels, dtype=object), present=present,
                         peak_labels=plabel, track=track, film=film, leader=lead, clc=clc, clc_bearings=clc_names, peaks=peaks,
                         regimes=tuple(regimes), transitions=tuple(transitions), components=components,
                         thresholds=th, ring_speed_source="given" if ring_speed_rpm is not None else "assumed",
                         shape_source="journals" if journals is not None else "not available",
                         clc_evaluated=bool(films))
