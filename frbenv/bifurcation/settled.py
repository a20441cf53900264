"""The settled whirl at one speed as a measurement: converged, with its uncertainty.

`measure` takes a state of the constant-speed model (`frbenv.nonlinear.flow.Flow`),
lets it settle and records it until the orbit size (`frbenv.signal.orbit.orbit_size`, the
one definition) at a station is a measurement:

1. **settle** ``settle_s`` from the given state (in a sweep: the previous speed's end state; at the
   sweep's speeds that are not reported the state is only carried on, ``carry_s``, and one chunk read);
2. **record** ``chunk_s`` at a time to ``min_record_s``, then keep doubling the record;
3. **periodic orbit**: the orbit sizes of the record's whirl cycles (the dominant whirl frequency's
   periods) agree to ``periodic_rtol`` and do not drift: the orbit repeats itself, and this record
   is the value (one chunk, a few tens of whirl periods);
4. **quasi-periodic or irregular whirl**: the value is the orbit size of the whole record, its
   uncertainty twice the standard error of the sizes of ``windows`` equal, consecutive windows of it
   (each window at least one period of the slow modulation, read from the spectrum of the whirl
   cycles' sizes); the record doubles until the value and the uncertainty each change by less than
   ``rtol`` × value on the last doubling and its two halves agree to ``rtol`` × value (or the
   uncertainty), up to ``max_record_s`` for settling and records together;
5. **unsettled**: a record whose whirl cycles' sizes drift (a growing or decaying envelope: the
   fitted change over the record above ``trend_rtol`` × value and three standard errors; the sizes
   averaged over whole slow periods once the record spans ``windows`` of them) keeps its second half
   and grows to twice its length, the first half counted as settling (a transient leaves the record,
   a modulation slower than the record comes to be seen whole); if it still drifts at the cap, the
   result is unsettled and its value
   NaN, never a number — unless the whirl cycles' sizes decay exponentially and are already down to
   ten times the rest floor (the whirl of a stable equilibrium dying out): then the settled state is
   the equilibrium, size 0.

A result reports the value, its uncertainty, whether it settled, whether it is periodic or converged,
the recorded time, the whirl frequency and the slow (modulation) frequency of the record.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from frbenv.model.errors import InputError
from frbenv.signal.orbit import orbit_size, projections

__all__ = ["REST_FLOOR_FRACTION", "SettledSettings", "Settled", "measure", "rest_floor_m"]

#: an orbit size below this fraction of the first FRB's inner clearance is the rotor at rest (its
#: equilibrium): a whirl orbit is tens of %; what is left below is a kick in a local mode that no film
#: damps (the baseline's 3 kHz compressor-nose mode grows past 1 % over a 0.64 s record at 45 krpm)
REST_FLOOR_FRACTION = 2e-2


@dataclass(frozen=True)
class SettledSettings:
    """Every number that changes a settled measurement (module docstring); times in s.
    ``max_record_s`` caps the whole time spent at one speed, settling included (with the defaults a
    value's record is at most 0.32 s).

    Parameters
    ----------
    settle_s : float
        Settling from the given state at a reported speed, s.
    carry_s : float
        Settling at a sweep speed that is not reported, s (then one chunk is read).
    chunk_s : float
        Record chunk, s, > 0 and at most ``max_record_s``.
    min_record_s : float
        The record before the quasi-periodic tests, s; it then doubles.
    rtol : float
        Convergence of a quasi-periodic value and its uncertainty, relative to the value.
    periodic_rtol : float
        Whirl cycles' sizes agreeing to this (relative): a periodic orbit.
    trend_rtol : float
        A fitted change over the record above this × value (and three standard errors): a drift.
    max_record_s : float
        Cap on settling and records together at one speed, s.
    windows : int
        Windows of the uncertainty (>= 2).
    samples_per_rev : int
        Recorded samples per revolution (>= 8).
    kick_m : float
        The ring kick of a sweep's start from the equilibrium, m.

    Raises
    ------
    InputError
        A negative or non-finite value, or a bad ``chunk_s``, ``windows`` or ``samples_per_rev``.

    Examples
    --------
    >>> SettledSettings(settle_s=0.04, max_record_s=0.16).as_dict()["chunk_s"]
    0.02
    """

    settle_s: float = 0.2
    carry_s: float = 0.04
    chunk_s: float = 0.02
    min_record_s: float = 0.08
    rtol: float = 0.01
    periodic_rtol: float = 2e-3
    trend_rtol: float = 0.01
    max_record_s: float = 0.64
    windows: int = 4
    samples_per_rev: int = 24
    kick_m: float = 1e-6

    def __post_init__(self):
        for name in ("settle_s", "carry_s", "chunk_s", "min_record_s", "rtol", "periodic_rtol", "trend_rtol", "max_record_s",
                     "kick_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise InputError(f"settled {name} must be a finite number >= 0, got {v!r}")
        if not self.chunk_s > 0 or self.max_record_s < self.chunk_s:
            raise InputError(f"settled chunk_s must be > 0 and at most max_record_s, got {self.chunk_s!r}, "
                             f"{self.max_record_s!r}")
        for name, low in (("windows", 2), ("samples_per_rev", 8)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < low:
                raise InputError(f"settled {name} must be an integer >= {low}, got {v!r}")

    def as_dict(self) -> dict:
        """The settings as plain numbers (what store keys and JSON carry)."""
        return {k: (int(v) if isinstance(v, (int, np.integer)) else float(v))
                for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class Settled:
    """One settled measurement (module docstring): orbit size and uncertainty in m, times in s.

    Attributes
    ----------
    size_m : float
        The orbit size, m; NaN when unsettled (or stopped).
    uncertainty_m : float
        Twice the standard error over windows, m (0 for a periodic orbit).
    settled : bool
        No drift left in the record.
    periodic : bool
        The orbit repeats itself within ``periodic_rtol``.
    converged : bool
        Periodic, or value and uncertainty changed by less than ``rtol`` on the last doubling.
    record_s : float
        The recorded time the value is taken over, s.
    settle_s : float
        Time spent settling at this speed, the drifting records included, s.
    whirl_hz : float
        Dominant whirl frequency of the record, Hz, signed (> 0 forward; 0 at rest).
    slow_hz : float
        Dominant modulation frequency of the whirl cycles' sizes, Hz (NaN if periodic).
    bounded : bool
        Ended once value + uncertainty was below the caller's ``below_m``.
    """

    size_m: float                # NaN when unsettled (or stopped)
    uncertainty_m: float         # twice the standard error over windows (0 for a periodic orbit's spread)
    settled: bool                # no drift left in the record
    periodic: bool               # the orbit repeats itself within periodic_rtol
    converged: bool              # periodic, or value and uncertainty changed < rtol on the last doubling
    record_s: float              # recorded time the value is taken over
    settle_s: float              # time spent settling at this speed (the drifting records included)
    whirl_hz: float              # dominant whirl frequency of the record (signed: > 0 forward), 0 at rest
    slow_hz: float               # dominant modulation frequency of the whirl cycles' sizes (NaN if periodic)
    bounded: bool = False        # ended once value + uncertainty was below the caller's ``below_m``

    def to_json(self) -> dict:
        """The fields as a JSON-ready dict."""
        return {k: (float(v) if isinstance(v, float) else v) for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True, eq=False)
class Measured:
    """A measurement with what the sweep needs from the same record."""

    settled: Settled
    y: np.ndarray                 # state at the end
    t_s: float                    # time at the end (the forcing phase is Ω t)
    rows: np.ndarray              # the recorded output rows (all stations can be read from them)
    stop_reason: str              # "completed", "contact", ...

    @property
    def dt_s(self) -> float:
        """Mean spacing of the recorded rows, s."""
        return self.settled.record_s / max(len(self.rows) - 1, 1)


def _whirl_hz(z: np.ndarray, dt: float) -> float:
    """Signed frequency (Hz) of the largest line of the complex record (Hann window, parabolic peak)."""
    spec = np.abs(np.fft.fft((z - z.mean()) * np.hanning(len(z)))) + 1e-300
    spec[0] = 1e-300
    k = int(np.argmax(spec))
    n = len(z)
    shift = 0.0
    a, b, c = np.log(spec[(k - 1) % n]), np.log(spec[k]), np.log(spec[(k + 1) % n])
    den = a - 2 * b + c
    if den != 0 and np.isfinite(den):
        shift = 0.5 * (a - c) / den
    f = (k + shift) / (n * dt)
    return float(f if k <= n // 2 else f - 1.0 / dt)


def _cycle_sizes(z: np.ndarray, dt: float, whirl_hz: float) -> np.ndarray:
    """The largest p-p over 36 directions of each of the record's consecutive whirl periods (rounded
    to whole samples): a cheap size per cycle for the periodicity, drift and modulation tests."""
    per = int(round(1.0 / abs(whirl_hz) / dt))
    n = len(z) // per if per >= 2 else 0
    if n < 2:
        return np.zeros(0)
    p = projections(z[:n * per]).reshape(n, per, -1)
    return (p.max(axis=1) - p.min(axis=1)).max(axis=1)


def _slow_hz(sizes: np.ndarray, whirl_hz: float) -> float:
    """Dominant frequency (Hz) of the whirl cycles' sizes (their modulation), NaN if too few cycles."""
    if len(sizes) < 8:
        return math.nan
    s = sizes - sizes.mean()
    spec = np.abs(np.fft.rfft(s * np.hanning(len(s))))
    if len(spec) < 3:
        return math.nan
    k = int(np.argmax(spec[1:])) + 1
    return float(k * abs(whirl_hz) / len(s))


def _drift(values: np.ndarray) -> tuple[float, float]:
    """Fitted change (least squares line) of ``values`` over their span, and its standard error."""
    i = np.arange(len(values), dtype=float)
    slope, icpt = np.polyfit(i, values, 1)
    span = len(values) - 1
    if len(values) < 3:
        return float(slope * span), math.inf
    res = values - (slope * i + icpt)
    se = math.sqrt(float(res @ res) / (len(values) - 2) / float(((i - i.mean()) ** 2).sum()))
    return float(slope * span), se * span


def _window_spread(z: np.ndarray, windows: int) -> tuple[float, np.ndarray]:
    """Twice the standard error of the record's orbit size over ``windows`` equal consecutive
    windows, and the windows' sizes."""
    v = np.array([orbit_size(part) for part in np.array_split(z, windows)])
    return 2.0 * float(np.std(v, ddof=1)) / math.sqrt(len(v)), v


def _record(xy: np.ndarray, recorded: float):
    """(z, dt, orbit size) of a record of (x, y) station rows spanning ``recorded`` s."""
    z = xy[:, 0] + 1j * xy[:, 1]
    return z, recorded / (len(z) - 1), orbit_size(z)


def _whirl(z: np.ndarray, dt: float):
    """(whirl Hz, the whirl cycles' sizes) of a record that is not at rest."""
    whirl = _whirl_hz(z, dt)
    return whirl, _cycle_sizes(z, dt, whirl)


def _spread(z: np.ndarray, value: float, whirl: float, cycles: np.ndarray, recorded: float, s: SettledSettings):
    """The tests at a doubling's end: (uncertainty, the windows' sizes, the slow modulation's Hz,
    whether each window spans a slow period, whether the record drifts)."""
    unc, v = _window_spread(z, s.windows)
    slow = _slow_hz(cycles, whirl)
    spans = not math.isfinite(slow) or recorded >= s.windows / slow
    drifting = _drifts(_trend_values(cycles, whirl, slow, s.windows) if len(cycles) >= 8 else v, s.trend_rtol, value)
    return unc, v, slow, spans, drifting


def _bounded(xy: np.ndarray, recorded: float, settling: float, s: SettledSettings, below_m: float):
    """A bounded result (`measure`'s ``below_m``) of the record of (x, y) rows at the station inside
    a doubling, or None: not drifting, each window spanning a slow period and value + uncertainty
    below ``below_m`` (the tests of a doubling's end, `_spread`)."""
    z, dt, value = _record(xy, recorded)
    whirl, cycles = _whirl(z, dt)
    unc, _, slow, spans, drifting = _spread(z, value, whirl, cycles, recorded, s)
    if not (spans and value + unc < below_m) or drifting:
        return None
    return Settled(value, unc, True, False, False, recorded, settling, whirl, slow, bounded=True)


def _decays_to_rest(sizes: np.ndarray, floor_m: float) -> bool:
    """Whether the cycles' sizes decay exponentially (log sizes on a falling line to 5 %) and are
    down to ten times the rest floor: the whirl of a stable equilibrium dying out, whose settled size
    is 0 (a large whirl shrinking for a while, toward a smaller orbit, is no decay to rest)."""
    if len(sizes) < 8 or np.any(sizes <= 0) or sizes[-1] > 10.0 * floor_m:
        return False
    i = np.arange(len(sizes), dtype=float)
    slope, icpt = np.polyfit(i, np.log(sizes), 1)
    res = np.log(sizes) - (slope * i + icpt)
    return bool(slope < 0 and slope * (len(sizes) - 1) < -0.1 and np.std(res) < 0.05)


def _trend_values(cycles: np.ndarray, whirl_hz: float, slow_hz: float, blocks: int) -> np.ndarray:
    """The values the drift test fits: the whirl cycles' sizes, or, when the record spans at least
    ``blocks`` periods of the slow modulation, their means over whole slow periods (a steady
    modulation is then no trend, and the means are nearly independent samples)."""
    if not math.isfinite(slow_hz) or slow_hz <= 0:
        return cycles
    per = int(math.ceil(abs(whirl_hz) / slow_hz))
    n = len(cycles) // per
    if n < blocks:
        return cycles
    return cycles[len(cycles) - n * per:].reshape(n, per).mean(axis=1)


def _drifts(values: np.ndarray, rtol: float, scale: float) -> bool:
    """Whether ``values`` drift: a fitted change above ``rtol`` × ``scale`` and three standard errors."""
    change, se = _drift(values)
    return abs(change) > rtol * scale and abs(change) > 3.0 * se


def rest_floor_m(design) -> float:
    """The orbit size (m) below which ``design``'s rotor counts as at rest: `REST_FLOOR_FRACTION`
    of its first floating ring bearing's inner clearance (1 nm without one).

    Parameters
    ----------
    design : Design

    Returns
    -------
    float
        m.

    Examples
    --------
    >>> from frbenv import load_design
    >>> round(rest_floor_m(load_design()) * 1e6, 2)     # µm: 2 % of the 15 µm inner clearance
    0.3
    """
    rings = design.floating_ring_bearings
    return REST_FLOOR_FRACTION * rings[0].inner_clearance_m if rings else 1e-9


def measure(flow, y0: np.ndarray, t0: float, station_rows: np.ndarray, settings: SettledSettings,
            floor_m: float, below_m: float = -math.inf, *, prefix: Measured | None = None) -> Measured:
    """The settled orbit size (module docstring) at the station whose (2, n_m) modal rows are
    ``station_rows``, from state ``y0`` at time ``t0`` (s); ``floor_m`` an orbit size below which the
    rotor counts as at rest (its equilibrium). ``below_m``: the caller needs only to know whether the
    value is below this: a record that no longer drifts, spans its slow periods and whose value plus
    uncertainty is below it ends there (settled, not converged, ``bounded``); with a finite
    ``below_m`` a doubling record is recorded a chunk at a time and this bound tested after each. ``prefix``: a completed
    measurement at this speed that ended at ``y0``, ``t0`` (a screen's): its record is the start of
    this one, its settling counts toward ``max_record_s`` and ``settle_s`` is not spent again.

    Parameters
    ----------
    flow : frbenv.nonlinear.flow.Flow
        The constant-speed model.
    y0 : ndarray
        Its kernel state.
    t0 : float
        s.
    station_rows : ndarray (2, n_m)
        The station's x and y rows over the modal coordinates.
    settings : SettledSettings
    floor_m : float
        m (`rest_floor_m`).
    below_m : float
        m.
    prefix : Measured, optional
        A record to continue (its ``rows`` end at ``y0``, ``t0``).

    Returns
    -------
    Measured
        ``settled`` (the `Settled` result), the end state ``y`` and time ``t_s``, the recorded
        output ``rows`` and the ``stop_reason`` ("completed", "contact", ...).
    """
    s = settings
    settle_s = s.settle_s if prefix is None else 0.0
    r = flow.integrate(y0, settle_s, t0=t0) if settle_s > 0 else None
    nan = math.nan
    if r is not None and not r.completed:
        return Measured(Settled(nan, nan, False, False, False, 0.0, settle_s, nan, nan), r.y, r.t_stop_s,
                        np.zeros((0, flow.nm + 3 * flow.nr)), r.stop_reason)
    y, t = (r.y, t0 + settle_s) if r is not None else (np.asarray(y0, dtype=float), t0)
    settling = settle_s
    per_s = flow.omega / (2 * math.pi) * s.samples_per_rev        # samples per second
    parts: list[np.ndarray] = []
    recorded = 0.0
    length = s.chunk_s
    previous = None
    if prefix is not None:                  # continue its record: test it before recording more
        parts, recorded, settling = [prefix.rows], prefix.settled.record_s, prefix.settled.settle_s
    looks = math.isfinite(below_m)          # a bound is asked for: looked for after each chunk of a doubling
    target = None                           # the record length that ends the doubling under way
    while True:
        if prefix is None:
            n = max(16, int(round(length * per_s)) + 1)
            rec = flow.integrate(y, length, t0=t, n_samples=n)
            if not rec.completed:
                rows = np.concatenate(parts + [rec.rows]) if parts else rec.rows
                return Measured(Settled(nan, nan, False, False, False, recorded, settling, nan, nan), rec.y,
                                rec.t_stop_s, rows, rec.stop_reason)
            parts.append(rec.rows if not parts else rec.rows[1:])
            y, t = rec.y, t + length
            recorded += length
        prefix = None
        if target is not None and recorded < target - 1e-12:       # inside a doubling: only the bound
            rows = np.concatenate(parts)
            out = _bounded(rows[:, :flow.nm] @ station_rows.T, recorded, settling, s, below_m)
            if out is not None:
                return Measured(out, y, t, rows, "completed")
            length = min(s.chunk_s, target - recorded)
            continue
        target = None
        if len(parts) > 1 and recorded < s.min_record_s - 1e-12:    # only the first chunk's periodic test
            length = min(s.chunk_s, s.min_record_s - recorded)
            continue
        rows = np.concatenate(parts)
        z, dt, value = _record(rows[:, :flow.nm] @ station_rows.T, recorded)
        if value <= floor_m:                      # at rest (the equilibrium): nothing to converge
            out = Settled(value, 0.0, True, True, True, recorded, settling, 0.0, nan)
            return Measured(out, y, t, rows, "completed")
        whirl, cycles = _whirl(z, dt)
        if len(cycles) >= 4:
            spread = float(np.ptp(cycles)) / float(cycles.mean())
            if spread <= s.periodic_rtol and abs(_drift(cycles)[0]) <= s.periodic_rtol * cycles.mean():
                out = Settled(value, float(np.ptp(cycles)) / 2, True, True, True, recorded, settling, whirl, nan)
                return Measured(out, y, t, rows, "completed")
        if recorded < s.min_record_s - 1e-12:
            length = min(s.chunk_s, s.min_record_s - recorded)
            continue
        # value: the whole record's orbit size (above); spans: each window spans a slow period
        unc, _, slow, spans, drifting = _spread(z, value, whirl, cycles, recorded, s)
        total = settling + recorded
        if drifting:
            # still settling, or modulated slower than the record spans: the first half counts as settling
            # and the record grows to twice its length (capped), so a slow modulation is seen whole
            drop = (len(rows) - 1) // 2
            tail = orbit_size(z[drop:])
            if tail <= floor_m:                          # the record's second half is at rest
                out = Settled(tail, 0.0, True, True, True, recorded, settling, 0.0, nan)
                return Measured(out, y, t, rows, "completed")
            dropped = recorded * drop / (len(rows) - 1)
            grow = min(2.0 * recorded, s.max_record_s - settling - dropped) - (recorded - dropped)
            if grow < s.chunk_s - 1e-12:
                if _decays_to_rest(cycles, floor_m):     # an exponential decay: the stable equilibrium, at rest
                    out = Settled(0.0, 0.0, True, True, True, recorded, settling, whirl, nan)
                else:
                    out = Settled(nan, nan, False, False, False, recorded, settling, whirl, slow)
                return Measured(out, y, t, rows, "completed")
            settling += dropped
            parts, recorded, length, previous = [rows[drop:]], recorded - dropped, grow, None
            if looks:
                target, length = recorded + grow, min(s.chunk_s, grow)
            continue
        first, second = np.array_split(z, 2)
        if spans and value + unc < below_m:                  # below what the caller asks about: enough
            out = Settled(value, unc, True, False, False, recorded, settling, whirl, slow, bounded=True)
            return Measured(out, y, t, rows, "completed")
        if previous is not None and spans and abs(value - previous[0]) <= s.rtol * value \
                and abs(unc - previous[1]) <= s.rtol * value \
                and abs(orbit_size(first) - orbit_size(second)) <= max(s.rtol * value, unc):
            out = Settled(value, unc, True, False, True, recorded, settling, whirl, slow)
            return Measured(out, y, t, rows, "completed")
        previous = (value, unc)                              # the record before it doubled
        if total + recorded > s.max_record_s:                # the cap: a value, flagged not converged
            out = Settled(value, unc, True, False, False, recorded, settling, whirl, slow)
            return Measured(out, y, t, rows, "completed")
        length = recorded                                    # double the record
        if looks:
            target, length = 2.0 * recorded, min(s.chunk_s, recorded)
