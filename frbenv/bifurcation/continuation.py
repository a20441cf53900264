"""Bifurcation diagrams: periodic-orbit branches from the Hopf points, their Floquet stability and
secondary bifurcations, and up/down sweeps of the settled state (hysteresis).

Method
------
* **Hopf points** from `frbenv.bifurcation.hopf.hopf_points` (linear screen, the linear
  objective's band (1 Hz, running speed], a grid refined where the least damped log dec changes
  fast; criticality from the first Lyapunov coefficient at the run-up model's own Hopf speed).
* **Branches** (``continuation="arclength"``, the default): from each destabilising Hopf point the
  periodic orbit is followed by pseudo-arclength continuation in speed
  (`frbenv.bifurcation.rotor_branch` on `frbenv.bifurcation.arclength`): it starts at the
  Hopf point itself, passes folds (reported, the branch continuing back), flags branch jumps, and
  runs to the end of the speed range. An orbit settled by a fallback starts a separate branch
  (``origin``), never joined to the one before it. ``continuation="natural"``: the former
  natural-parameter continuation (`frbenv.bifurcation.natural`), which stops at folds or steps
  across them (flagged as possible jumps).
* **Events** (`frbenv.bifurcation.events`): folds (the speed turns), and between orbits with
  Floquet multipliers (the trivial one, by its eigenvector along the flow, left out) each
  multiplier crossing the unit circle, located by interpolation of log|μ| and classified:
  complex → Neimark–Sacker (the multipliers' angle frequency |arg μ|/(2πT), defined modulo 1/T),
  real negative → period doubling, real positive away from a fold → branch point (transcritical or
  pitchfork). Branch jumps are listed apart (``jumps``), never as bifurcations, and no crossing is
  interpolated across one.
* **Sweeps**: the settled state followed up and then down the speed grid: at each speed a
  constant-speed integration (`frbenv.nonlinear.flow.Flow`) from the previous speed's end
  state, settled and measured (`frbenv.bifurcation.settled`); the orbit size at every station, the largest film
  eccentricities and the dominant frequency of the first journal's x (FFT of the record). Where
  the two sweeps differ, the state depends on its history (hysteresis, jumps).
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from frbenv.model.checks import real
from frbenv.model.design import Design
from frbenv.model.errors import InputError, InputTypeError
from frbenv.signal.orbit import orbit_size

__all__ = ["Branch", "Sweep", "Bifurcation", "bifurcation", "sweep"]


@dataclass(frozen=True, eq=False)
class Branch:
    """A periodic-orbit branch: its Hopf point, the orbits by speed, and why it ended.

    Attributes
    ----------
    hopf : HopfPoint
        The Hopf point it starts from.
    direction : str
        "up" or "down" in speed (of its first step).
    cycles : tuple of LimitCycle
        The orbits, in the order traced; ``speed_rpm`` their speeds (rpm).
    end : str
        Why the continuation stopped.
    method : str
        "pseudo-arclength" (`frbenv.bifurcation.rotor_branch`) or "natural".
    origin : str
        How it started: "hopf", "cold start", "large-orbit start (...)", "period doubling at ... rpm"
        or "settled fallback (not joined ...)".
    arclength, dp_ds : tuple of float
        Pseudo-arclength: s of each orbit (the arclength module's metric) and dΩ/ds, rpm per unit
        s (its sign change is a fold).
    jumps : tuple of dict
        Flagged branch jumps: ``speed_rpm``, ``from_rpm``, ``index``, ``period_change``.
    located_folds : tuple of dict
        Folds located on the branch: ``speed_rpm``, ``period_s``, ``frequency_hz``, ``after``.
    stats : dict
        The continuation's work (steps, rejected steps, residuals, Jacobians).
    parent : dict or None
        A doubled-period branch: the period-doubling point it starts from (branch, speed_rpm, ...).
    """

    hopf: object                       # HopfPoint it starts from
    direction: str                     # "up" or "down" in speed (of its first step)
    cycles: tuple                      # LimitCycle, in the order traced
    end: str                           # why the continuation stopped
    method: str = "natural"            # "pseudo-arclength" (rotor_branch) or "natural"
    origin: str = "cold start"         # "hopf", "cold start" or "settled fallback (not joined ...)"
    arclength: tuple = ()              # pseudo-arclength: s of each orbit (arclength module's metric)
    dp_ds: tuple = ()                  # ... and dΩ/ds (rpm per unit s; its sign change is a fold)
    jumps: tuple = ()                  # flagged branch jumps: dicts speed_rpm, from_rpm, index, period_change
    located_folds: tuple = ()          # folds located on the branch: dicts speed_rpm, period_s, frequency_hz, after
    stats: dict = field(default_factory=dict)    # continuation work (steps, rejected, residuals, jacobians)
    parent: dict | None = None         # a doubled-period branch: the period-doubling point (branch, speed_rpm, ...)

    @property
    def speed_rpm(self) -> np.ndarray:
        """The orbits' speeds, rpm, in the order traced."""
        return np.array([c.speed_rpm for c in self.cycles])

    def to_json(self, stations) -> dict:
        """The branch in ``frb bifurcation``'s JSON, orbit sizes at ``stations`` in µm."""
        cs = self.cycles
        return {"hopf_speed_rpm": self.hopf.speed_rpm, "family": self.hopf.family,
                "direction": self.direction, "end": self.end,
                "speed_rpm": [c.speed_rpm for c in cs],
                "orbit_um": {s: [c.orbit_size_m(s) * 1e6 for c in cs] for s in stations},
                "frequency_hz": [c.frequency_hz for c in cs], "stable": [bool(c.stable) for c in cs],
                "max_eccentricity": [c.max_eccentricity for c in cs],
                "ring_speed_ratio": [list(c.ring_speed_ratio) for c in cs],
                "max_floquet_modulus": [_largest_nontrivial(c.floquet_multipliers, c.trivial_index)[0] for c in cs],
                "method": self.method, "origin": self.origin, "arclength": list(self.arclength),
                "dspeed_ds_rpm": list(self.dp_ds), "jumps": [dict(j) for j in self.jumps],
                "folds": [dict(f) for f in self.located_folds], "stats": dict(self.stats),
                "parent": None if self.parent is None else dict(self.parent)}


@dataclass(frozen=True, eq=False)
class Sweep:
    """The settled state followed along the speed grid in one direction ("up" or "down").

    ``orbit_size_m`` is the one orbit size (`frbenv.signal.orbit.orbit_size`) at every station;
    at the ``measured_station`` the reported speeds carry a converged measurement
    (`frbenv.bifurcation.settled`): ``uncertainty_m``, ``settled``, ``converged``, ``record_s``,
    ``slow_hz`` (the others: one chunk after settling, ``converged`` False).

    Attributes
    ----------
    direction : str
        "up" or "down".
    speed_rpm : ndarray (n,)
        The speeds in the order swept, rpm.
    orbit_size_m : dict
        ``{station: (n,)}`` orbit size, m (NaN past a stop).
    frequency_hz : ndarray (n,)
        Dominant frequency of the first journal's x, Hz (0: no whirl).
    max_eccentricity : ndarray (n, n_rings, 2)
        Largest inner and outer film eccentricity ratios of each record.
    contact : float or None
        The speed of a contact that ended the sweep, rpm.
    unsettled : int
        Reported speeds whose record still drifted at the cap.
    ring_speed_ratio : ndarray (n, n_rings) or None
        Mean Ω_ring / Ω of each record.
    failed : str or None
        A numerical stop (not a contact) that ended the sweep.
    measured_station : str
    uncertainty_m : ndarray (n,) or None
        Of the measured station's orbit size, m.
    settled, converged : ndarray (n,) of bool or None
    record_s : ndarray (n,) or None
        Recorded time behind each value, s.
    slow_hz : ndarray (n,) or None
        Modulation frequency of the orbit size, Hz (NaN: periodic or at rest).
    """

    direction: str
    speed_rpm: np.ndarray
    orbit_size_m: dict                 # station -> (n,) orbit size, m (NaN where unsettled)
    frequency_hz: np.ndarray           # dominant frequency of the first journal's x (0: no whirl)
    max_eccentricity: np.ndarray       # (n, n_rings, 2) inner/outer
    contact: float | None = None       # speed of a contact that ended the sweep, rpm
    unsettled: int = 0                 # reported speeds whose record still drifted at the cap
    ring_speed_ratio: np.ndarray | None = None   # (n, n_rings) mean Ω_r/Ω of the record
    failed: str | None = None          # a numerical stop (not a contact) that ended the sweep
    measured_station: str = ""
    uncertainty_m: np.ndarray | None = None      # (n,) at the measured station
    settled: np.ndarray | None = None            # (n,) bool
    converged: np.ndarray | None = None          # (n,) bool
    record_s: np.ndarray | None = None           # (n,) recorded time of the value, s
    slow_hz: np.ndarray | None = None            # (n,) modulation frequency (NaN: periodic or at rest)

    def to_json(self) -> dict:
        """The sweep in ``frb bifurcation``'s JSON (orbit sizes in µm)."""
        def lst(a):
            return None if a is None else np.asarray(a).tolist()
        return {"direction": self.direction, "speed_rpm": self.speed_rpm.tolist(),
                "orbit_um": {k: (v * 1e6).tolist() for k, v in self.orbit_size_m.items()},
                "measured_station": self.measured_station,
                "orbit_uncertainty_um": None if self.uncertainty_m is None else (self.uncertainty_m * 1e6).tolist(),
                "settled": lst(self.settled), "converged": lst(self.converged), "record_s": lst(self.record_s),
                "slow_hz": lst(self.slow_hz),
                "frequency_hz": self.frequency_hz.tolist(),
                "max_eccentricity": self.max_eccentricity.tolist(), "contact_rpm": self.contact,
                "failed": self.failed,
                "unsettled": self.unsettled,
                "ring_speed_ratio": None if self.ring_speed_ratio is None else self.ring_speed_ratio.tolist()}


@dataclass(frozen=True, eq=False)
class Bifurcation:
    """A bifurcation diagram of one design (see the module docstring); ``to_json()`` is the JSON of
    ``frb bifurcation``.

    Attributes
    ----------
    design : str
        The design's name.
    stations, bearings : tuple of str
        Its stations and floating ring bearings.
    start_rpm, stop_rpm : float
    hopf : tuple of HopfPoint
    branches : tuple of Branch
    folds : tuple of dict
        ``speed_rpm``, ``kind``, ``branch``.
    secondary : tuple of dict
        Secondary bifurcations: ``speed_rpm``, ``kind`` ("neimark-sacker", "period-doubling" or a
        branch point), ``branch``, ``multiplier`` ([re, im]), ``stabilising``,
        ``changes_stability`` (and ``frequency_hz`` but for a branch point).
    sweeps : tuple of Sweep
        Up and down, or none.
    wall_s : float
        s.
    settings : dict
    jumps : tuple of dict
        Branch jumps (never bifurcations): ``speed_rpm``, ``from_rpm``, ``kind``,
        ``period_change``, ``branch``.
    tori : tuple of dict
        Settled tori above Neimark–Sacker points (``Torus.to_json`` with ``branch``,
        ``ns_speed_rpm``).
    """

    design: str
    stations: tuple
    bearings: tuple
    start_rpm: float
    stop_rpm: float
    hopf: tuple
    branches: tuple
    folds: tuple                       # dicts: speed_rpm, kind, branch
    secondary: tuple                   # dicts: speed_rpm, kind, multiplier, frequency_hz, branch
    sweeps: tuple = ()
    wall_s: float = 0.0
    settings: dict = field(default_factory=dict)
    jumps: tuple = ()                  # dicts: speed_rpm, from_rpm, kind, period_change, branch (never bifurcations)
    tori: tuple = ()                   # settled tori above Neimark-Sacker points (Torus.to_json + branch, ns_speed_rpm)

    def hysteresis(self) -> list[dict]:
        """Speed ranges where the up and down sweeps settle in different states (`hysteresis`)."""
        return hysteresis(*self.sweeps) if len(self.sweeps) == 2 else []

    def to_json(self) -> dict:
        """The JSON of ``frb bifurcation``."""
        return {"design": self.design, "start_rpm": self.start_rpm, "stop_rpm": self.stop_rpm,
                "hysteresis": self.hysteresis(),
                "hopf": [{"speed_rpm": h.speed_rpm, "family": h.family, "frequency_hz": h.frequency_hz,
                          "direction": h.direction, "criticality": h.criticality,
                          "criticality_at_rpm": h.model_speed_rpm, "band": h.band} for h in self.hopf],
                "branches": [b.to_json(self.stations) for b in self.branches],
                "folds": list(self.folds), "secondary": list(self.secondary), "jumps": list(self.jumps),
                "tori": [dict(t) for t in self.tori],
                "sweeps": [s.to_json() for s in self.sweeps], "bearings": list(self.bearings),
                "settings": dict(self.settings), "wall_s": self.wall_s}


#: two sweep states differ when their orbit sizes differ by more than this share of the larger one,
#: by more than twice their uncertainties together and by more than HYSTERESIS_FLOOR_M
HYSTERESIS_RTOL = 0.2
#: orbit sizes below this are one state, at rest (a kicked local mode, m; a whirl is tens of µm)
HYSTERESIS_FLOOR_M = 1e-6


def hysteresis(up: Sweep, down: Sweep, floor_m: float = HYSTERESIS_FLOOR_M) -> list[dict]:
    """The speed ranges where an up and a down sweep over the same speeds settle in different states
    at the measured station (coexisting attractors: the state depends on the way there), each
    ``{"from_rpm", "to_rpm", "speed_rpm", "up_um", "down_um"}`` with the speed of the largest
    difference; states differ by `HYSTERESIS_RTOL` of the larger orbit, twice their
    uncertainties and ``floor_m`` (a speed either sweep did not reach or settle at is left out)."""
    if up.measured_station != down.measured_station:
        return []
    station = up.measured_station
    u = {float(r): (float(a), float(e) if up.uncertainty_m is not None and np.isfinite(e) else 0.0)
         for r, a, e in zip(up.speed_rpm, up.orbit_size_m[station],
                            up.uncertainty_m if up.uncertainty_m is not None else np.zeros(len(up.speed_rpm)))}
    d = {float(r): (float(a), float(e) if down.uncertainty_m is not None and np.isfinite(e) else 0.0)
         for r, a, e in zip(down.speed_rpm, down.orbit_size_m[station],
                            down.uncertainty_m if down.uncertainty_m is not None else np.zeros(len(down.speed_rpm)))}
    out, run = [], []
    for rpm in sorted(set(u) & set(d)):
        (a, ea), (b, eb) = u[rpm], d[rpm]
        if not (np.isfinite(a) and np.isfinite(b)):
            differs = False
        else:
            gap = abs(a - b)
            differs = gap > HYSTERESIS_RTOL * max(a, b) and gap > 2.0 * (ea + eb) and gap > floor_m
        if differs:
            run.append((rpm, a, b))
        elif run:
            out.append(run)
            run = []
    if run:
        out.append(run)
    result = []
    for r in out:
        rpm, a, b = max(r, key=lambda v: abs(v[1] - v[2]))
        result.append({"from_rpm": r[0][0], "to_rpm": r[-1][0], "speed_rpm": rpm, "up_um": a * 1e6,
                       "down_um": b * 1e6})
    return result


# ---------------------------------------------------------------------------------------------
def _largest_nontrivial(mu, trivial: int = -1) -> tuple[float, complex]:
    """(|μ|, μ) of the largest non-trivial Floquet multiplier: the trivial one left out, at index
    ``trivial`` (its eigenvector along the flow, LimitCycle.trivial_index), else the one nearest 1."""
    mu = np.asarray(mu, dtype=complex)
    if mu.size < 2:
        return math.nan, complex(math.nan)
    rest = np.delete(mu, trivial if 0 <= trivial < mu.size else int(np.argmin(np.abs(mu - 1.0))))
    j = int(np.argmax(np.abs(rest)))
    return float(abs(rest[j])), complex(rest[j])


def _events(branch: Branch, index: int) -> tuple[list, list]:
    """(folds, secondary) of a branch (`frbenv.bifurcation.events.branch_events` without its jumps)."""
    from frbenv.bifurcation.events import branch_events
    folds, secondary, _ = branch_events(branch, index)
    return folds, secondary


def bifurcation(design: Design, start_rpm: float, stop_rpm: float, *, step_rpm: float = 5000.0,
                min_step_rpm: float = 1250.0, sweeps: bool = True, sweep_step_rpm: float = 5000.0,
                settled=None, contact_limit: float = 0.98, hopf_step_rpm: float = 2000.0, branches: bool = True,
                all_hopf: bool = False, continuation: str = "arclength", tori: bool = True,
                period_doubling: bool = False, progress: bool = False) -> Bifurcation:
    """Bifurcation diagram of ``design`` between ``start_rpm`` and ``stop_rpm`` (module docstring).

    The Hopf scan (`frbenv.bifurcation.hopf.hopf_points`) counts the modes of the linear
    objective's band, (1 Hz, running speed], on a grid of ``hopf_step_rpm`` refined where the least
    damped log dec changes fast.

    Parameters
    ----------
    design : Design
        With floating ring bearings and no plain journal bearing.
    start_rpm, stop_rpm : float
        The speed range, rpm, 0 < start < stop.
    step_rpm, min_step_rpm : float
        "arclength": ``step_rpm`` is the largest step, in the arclength metric with the Hopf speed
        as the speed scale; "natural": the steps, rpm.
    sweeps : bool
        Add the up/down sweeps of the settled state on a grid of ``sweep_step_rpm`` (rpm).
    sweep_step_rpm : float
    settled : SettledSettings, optional
        Each sweep speed a converged measurement with these (default: settle 0.04 s, at most
        0.16 s per speed).
    contact_limit : float
        The film eccentricity ratio counted as contact, at most 0.99.
    hopf_step_rpm : float
        The Hopf scan's grid, rpm.
    branches : bool
        False: Hopf points and sweeps only.
    all_hopf : bool
        A branch from every destabilising Hopf point (default: from the first, where the
        equilibrium loses stability; the later ones start from an already unstable equilibrium).
    continuation : {"arclength", "natural"}
        Pseudo-arclength from each Hopf point (`frbenv.bifurcation.rotor_branch`), or
        natural-parameter continuation (`frbenv.bifurcation.natural`).
    tori : bool
        The settled torus (`frbenv.bifurcation.torus.settled_torus`) TORUS_OFFSET_RPM above each
        Neimark–Sacker point where a complex pair leaves the unit circle with rising speed (at most
        MAX_TORI, TORUS_SPACING_RPM apart).
    period_doubling : bool
        Arclength only: also the doubled-period branches where a stable orbit period-doubles
        (``Branch.parent`` the located point; `frbenv.bifurcation.period_doubling`).
    progress : bool

    Returns
    -------
    Bifurcation

    Raises
    ------
    InputTypeError
        ``design`` is not a `Design`.
    InputError
        Bad inputs, plain journal bearings or a design without floating rings.
    """
    from frbenv.bifurcation.events import branch_events
    from frbenv.bifurcation.hopf import hopf_points
    from frbenv.bifurcation.limit_cycle import _check_design
    t0 = time.perf_counter()
    _check_design(design)
    lo = real(start_rpm, "start_rpm", low=0.0, low_open=True)
    hi = real(stop_rpm, "stop_rpm", low=lo, low_open=True)
    step = real(step_rpm, "step_rpm", low=0.0, low_open=True)
    min_step = real(min_step_rpm, "min_step_rpm", low=0.0, low_open=True, high=step)
    if continuation not in ("arclength", "natural"):
        raise InputError(f"continuation must be 'arclength' or 'natural', got {continuation!r}")
    if period_doubling and continuation != "arclength":
        raise InputError("period_doubling needs continuation='arclength'")
    from frbenv.bifurcation.settled import SettledSettings
    settled = SettledSettings(settle_s=0.04, max_record_s=0.16) if settled is None else settled
    lc_kw = {"contact_limit": real(contact_limit, "contact_limit", low=0.0, low_open=True, high=0.99)}
    hopf = tuple(hopf_points(design, lo, hi, step_rpm=hopf_step_rpm, band_hz="objective", refine=True))
    traced = []
    sources = [h for h in hopf if h.direction == "destabilising"][:None if all_hopf else 1]
    for hp in (sources if branches else []):
        if continuation == "arclength":
            from frbenv.bifurcation.rotor_branch import arclength_branches
            traced += arclength_branches(design, hp, lo, hi, step_rpm=step, lc_kw=lc_kw, progress=progress,
                                         period_doubling=bool(period_doubling), first_index=len(traced))
        else:
            from frbenv.bifurcation.natural import natural_branches
            traced += natural_branches(design, hp, lo, hi, step_rpm=step, min_step_rpm=min_step, lc_kw=lc_kw,
                                       progress=progress)
    folds, secondary, jumps = [], [], []
    for i, b in enumerate(traced):
        f, s, j = branch_events(b, i)
        folds += f
        secondary += s
        jumps += j
    found = _tori(design, traced, secondary, lo, hi, settled_torus_at, contact_limit) if tori else []
    done = ()
    if sweeps:
        grid = np.linspace(lo, hi, max(2, math.ceil((hi - lo) / real(sweep_step_rpm, "sweep_step_rpm", low=0.0,
                                                                            low_open=True)) + 1))
        flows: dict = {}
        up = sweep(design, grid, settings=settled, contact_limit=contact_limit, flows=flows)
        down = sweep(design, grid[::-1], settings=settled, contact_limit=contact_limit, t0_s=up.t_s,
                     start=up.state, flows=flows)
        done = (up.result, down.result)
    method = ("pseudo-arclength in speed from each Hopf point, Newton multiple shooting (frbenv.bifurcation."
              "rotor_branch)" if continuation == "arclength" else "natural-parameter, Newton shooting")
    return Bifurcation(design=design.name, stations=tuple(design.stations),
                       bearings=tuple(b.name for b in design.floating_ring_bearings), start_rpm=lo,
                       stop_rpm=hi, hopf=hopf, branches=tuple(traced), folds=tuple(folds),
                       secondary=tuple(secondary), sweeps=done, wall_s=time.perf_counter() - t0, jumps=tuple(jumps),
                       tori=tuple(found),
                       settings={"step_rpm": step, "min_step_rpm": min_step, "settled": settled.as_dict(),
                                 "contact_limit": contact_limit, "continuation": method,
                                 "hopf_band": "(1 Hz, running speed]: the linear objective's default band",
                                 "hopf_grid": f"{hopf_step_rpm:g} rpm, refined where the least damped log dec "
                                              "changes fast (frbenv.bifurcation.hopf)"})


#: the settled torus is measured this far above a Neimark–Sacker point that destabilises a branch
TORUS_OFFSET_RPM = 2500.0
#: ... at most at this many points, this far apart
MAX_TORI = 3
TORUS_SPACING_RPM = 10_000.0


def settled_torus_at(design, branch, ns, rpm, contact_limit):
    """The settled torus at ``rpm`` from the branch orbit nearest it (frbenv.bifurcation.torus)."""
    from frbenv.bifurcation.torus import settled_torus
    c = min(branch.cycles, key=lambda c: abs(c.speed_rpm - rpm))
    return settled_torus(design, rpm, c, ns=ns, contact_limit=contact_limit)


def _tori(design, branches, secondary, lo, hi, measure, contact_limit) -> list:
    """The settled tori above the destabilising Neimark–Sacker points of the branches."""
    out = []
    for ns in secondary:
        if len(out) >= MAX_TORI:
            break
        if ns["kind"] != "neimark-sacker" or ns["stabilising"]:
            continue
        br = branches[ns["branch"]]
        rpm = ns["speed_rpm"] + TORUS_OFFSET_RPM      # the pair leaves the circle as the speed rises
        if not lo <= rpm <= hi or any(abs(t["ns_speed_rpm"] - ns["speed_rpm"]) < TORUS_SPACING_RPM for t in out):
            continue
        t = measure(design, br, ns, rpm, contact_limit)
        out.append({"branch": ns["branch"], "ns_speed_rpm": ns["speed_rpm"], **t.to_json()})
    return out


def _dominant_hz(x: np.ndarray, dt: float) -> float:
    """Frequency (Hz) of the largest spectral line of x (Hann window, the peak bin refined by a
    parabola through the log magnitudes of it and its neighbours: a fraction of a bin)."""
    spec = np.abs(np.fft.rfft((x - x.mean()) * np.hanning(len(x)))) + 1e-300
    k = int(np.argmax(spec[1:])) + 1
    shift = 0.0
    if 1 <= k < len(spec) - 1:
        a, b, c = np.log(spec[k - 1:k + 2])
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den != 0 else 0.0
    return float((k + shift) / (len(x) * dt))


@dataclass(frozen=True, eq=False)
class _SweepRun:
    result: Sweep
    state: np.ndarray | None       # the kernel state at the last speed
    speed_rpm: float
    t_s: float = 0.0               # its time (the forcing phase is Ω t)
    #: stations with a wheel tip clearance -> the largest radial excursion (m) of each speed's record
    excursion_m: dict = field(default_factory=dict)


def sweep(design: Design, speeds_rpm, *, settings=None, report="all", station: str | None = None,
          contact_limit: float = 0.98, unbalance_scale: float = 0.0, start=None, t0_s: float = 0.0,
          flows: dict | None = None) -> _SweepRun:
    """The settled state along ``speeds_rpm`` (in the given order), each speed integrated at constant
    speed from the previous one's end state, the ring spins scaled with the speed and the forcing
    phase Ω t carried on (phase-continuous unbalance: the time restarts at t = φ/Ω of the new speed).

    At the ``report`` speeds ("all", "last", or indices) the orbit size at ``station`` (default: the
    compressor nose, else the first station) is a converged measurement
    (`frbenv.bifurcation.settled.measure` with ``settings``, a
    `frbenv.bifurcation.settled.SettledSettings`); elsewhere the state is carried on for
    ``carry_s`` and one ``chunk_s`` read. ``start``: kernel state at the first speed (default: its
    equilibrium + a ``kick_m`` ring kick) at time ``t0_s``. Returns the Sweep in ``.result`` and the
    last state in ``.state`` (to sweep back), ``.t_s`` its time; for the stations with a wheel tip
    clearance (``design.tip_clearance_m``) ``.excursion_m``: the largest radial excursion √(x² + y²)
    (m) of each speed's record (frbenv.model.tip), NaN past a stop. ``flows``: a dict that keeps the
    `frbenv.nonlinear.flow.Flow` of each speed (with its keywords) for another sweep of the same
    design (the way back down visits the up sweep's speeds: the same Flows, the same numbers).

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    speeds_rpm : array_like
        Speeds > 0, rpm, in the order swept.
    settings : SettledSettings, optional
    report : "all", "last" or sequence of int
        The speeds measured to convergence.
    station : str, optional
        The measured station.
    contact_limit : float
        The film eccentricity ratio counted as contact.
    unbalance_scale : float
        Multiplies the design's unbalances.
    start : ndarray, optional
        Kernel state at the first speed.
    t0_s : float
        Its time, s.
    flows : dict, optional
        Flows by (speed, unbalance scale, contact limit), filled and reused; for one design only.

    Returns
    -------
    object
        With ``result`` (the `Sweep`), ``state``, ``speed_rpm`` and ``t_s`` (the last speed's
        state, speed and time; ``state`` None after a stop) and ``excursion_m``.

    Raises
    ------
    InputTypeError
        ``design`` or ``settings`` of the wrong type.
    InputError
        No floating ring bearings, bad speeds, ``report`` or ``station``.
    """
    from frbenv.bifurcation.settled import SettledSettings, measure
    from frbenv.model.tip import max_excursion_m
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.result import default_station
    if not isinstance(design, Design):
        raise InputTypeError(f"design must be a frbenv Design, got {type(design).__name__}")
    if not design.floating_ring_bearings:
        raise InputError(f"design {design.name!r} has no floating ring bearings: sweep follows the run-up "
                         "model's ring whirl")
    settings = SettledSettings() if settings is None else settings
    if not isinstance(settings, SettledSettings):
        raise InputTypeError(f"settings must be a SettledSettings, got {type(settings).__name__}")
    speeds = np.asarray(speeds_rpm, dtype=float)
    if speeds.ndim != 1 or speeds.size < 1 or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise InputError(f"speeds_rpm must be a 1-D sequence of finite speeds > 0, got {speeds_rpm!r}")
    if isinstance(report, str):
        if report not in ("all", "last"):
            raise InputError(f"report must be 'all', 'last' or speed indices, got {report!r}")
        reported = set(range(speeds.size)) if report == "all" else {speeds.size - 1}
    else:
        reported = {int(i) % speeds.size for i in report}
    stations = dict(design.stations)
    station = default_station(stations) if station is None else station
    if station not in stations:
        raise InputError(f"station {station!r} is not a station of {design.name!r} ({', '.join(stations)})")
    quick = dataclasses.replace(settings, settle_s=settings.carry_s, min_record_s=settings.chunk_s,
                                max_record_s=settings.carry_s + settings.chunk_s, trend_rtol=1e9)
    direction = "up" if speeds.size < 2 or speeds[-1] >= speeds[0] else "down"
    nan = np.full(speeds.size, np.nan)
    size = {s: nan.copy() for s in stations}
    unc, rec_s, slow, freq = nan.copy(), nan.copy(), nan.copy(), nan.copy()
    settled = np.zeros(speeds.size, dtype=bool)
    converged = np.zeros(speeds.size, dtype=bool)
    n_r = len(design.floating_ring_bearings)
    ecc = np.full((speeds.size, n_r, 2), np.nan)
    ratio = np.full((speeds.size, n_r), np.nan)
    y = None if start is None else np.asarray(start, dtype=float)
    t = float(t0_s)
    prev_rpm = speeds[0]
    contact = None
    failed = None
    unsettled = 0
    # below 2 % of the inner clearance the rotor is at rest (a whirl orbit is tens of %; what is left
    # there is a kick in a local mode that no film damps, e.g. the baseline's 3 kHz compressor-nose
    # mode, which grows by a few % per 0.1 s at 45 krpm from 0.1 µm: over the longest record, 0.64 s
    # after a whirl dies out, it passes 1 %)
    floor_m = 2e-2 * design.floating_ring_bearings[0].inner_clearance_m if n_r else 1e-9
    tips = [name for name in design.tip_clearance_m if name in stations]
    excursion = {name: nan.copy() for name in tips}
    for i, rpm in enumerate(speeds):
        key = (float(rpm), float(unbalance_scale), float(contact_limit))
        flow = None if flows is None else flows.get(key)
        if flow is None:
            flow = Flow(design, float(rpm), unbalance_scale=unbalance_scale, contact_limit=contact_limit)
            if flows is not None:
                flows[key] = flow
        if y is None:
            y = flow.y_eq.copy()
            y[2 * flow.nm] += settings.kick_m
        else:
            y = y.copy()
            y[2 * flow.nm + 4 * flow.nr:] *= rpm / prev_rpm       # ring spins scale with the speed
            t *= prev_rpm / rpm                                   # the same forcing phase Ω t
        m = measure(flow, y, t, flow.station_rows(stations[station]),
                    settings if i in reported else quick, floor_m)
        if m.stop_reason != "completed":
            if m.stop_reason == "contact":
                contact = float(rpm)
            else:
                failed = f"{m.stop_reason} at {rpm:g} rpm"
            break
        st = m.settled
        rows = m.rows
        for name, node in stations.items():          # the measured station's value is the measurement's
            size[name][i] = st.size_m if name == station else orbit_size(
                rows[:, :flow.nm] @ flow.station_rows(node).T @ np.array([1.0, 1j]))
        unc[i] = st.uncertainty_m if i in reported else math.nan
        rec_s[i], slow[i] = st.record_s, st.slow_hz
        settled[i], converged[i] = st.settled, st.converged and i in reported
        unsettled += i in reported and not st.settled
        ecc[i] = flow.eccentricities(rows).max(axis=0)
        ratio[i] = flow.ring_speed_ratio(rows).mean(axis=0)
        xj = rows[:, :flow.nm] @ flow.model.phib[0, 0]
        freq[i] = _dominant_hz(xj, m.dt_s) if np.ptp(xj) > floor_m else 0.0
        for name in tips:
            excursion[name][i] = max_excursion_m(rows[:, :flow.nm] @ flow.station_rows(stations[name]).T)
        y, t = m.y, m.t_s
        prev_rpm = rpm
    res = Sweep(direction=direction, speed_rpm=speeds, orbit_size_m=size, frequency_hz=freq,
                max_eccentricity=ecc, contact=contact, unsettled=unsettled, ring_speed_ratio=ratio,
                failed=failed, measured_station=station, uncertainty_m=unc, settled=settled,
                converged=converged, record_s=rec_s, slow_hz=slow)
    stopped = contact is not None or failed is not None
    return _SweepRun(result=res, state=None if stopped else y, speed_rpm=float(prev_rpm), t_s=t,
                     excursion_m=excursion)
