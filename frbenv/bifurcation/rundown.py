"""The largest settled whirl over the speed range, measured on the run-down from the top speed.

The operating-range metric (``steady_point(report="range")``, the ``over="range"`` objective): after
the sweep up to the top speed and the converged measurement there (the top-speed metric, unchanged),
the rotor runs down through the lower sweep speeds from the top speed's settled state, and the value
is the largest settled orbit size over all of them with its uncertainty: the largest of the measured
speeds, each converged or shown to stay below it (the interval of the largest holds the largest of all).

Why down, not up: on the way up a whirl near its Hopf point grows from rest over seconds (at 55 krpm
the baseline's takes 0.6–0.9 s from a 1 µm kick), so a converged value there costs more than the
whole top-speed metric, or is not reached at all; on the way down each speed starts on the whirl
branch it is on, a fraction of a clearance away from its attractor. Where whirl branches coexist
(hysteresis), the run-down keeps the branch the rotor decelerates on, the one a turbocharger coming
off top speed lives on.

Each lower speed is first **screened**: carried `SCREEN_SETTLE_S` from the previous speed's end
state, then one record of ``min_record_s`` (`frbenv.bifurcation.settled.measure` with no drift loop).

* a periodic screen (the orbit repeats itself within ``periodic_rtol``) is a converged measurement;
* a screen at rest, or whose orbit size is below ``(1 − margin)`` × (the largest value measured so
  far minus its uncertainty) and not growing over its record (its second half's size within
  ``trend_rtol`` of its first's), is **dominated**: it cannot be the largest, and its screened size
  is reported beside the measured ones, flagged, with no uncertainty;
* any other speed is measured by continuing the screen's record (``measure(prefix=...)``: a record
  that still drifts drops its first half and grows, as every measurement's does), until it converges
  or its value plus uncertainty is below the largest so far (``below_m``, tested after each chunk
  of the record once it spans its slow periods: then it cannot be the largest nor widen the largest
  value's interval, and is reported with its uncertainty, not converged);
* a speed whose record still drifts at ``max_record_s`` is dominated if its record's orbit size is
  below the dominance bound and not growing (reported with that size, flagged, not settled), else
  unsettled (the range has no value).

So a speed costs 0.10 s of simulated time unless it may hold the largest whirl. ``margin`` (default
`DOMINANCE_MARGIN`) covers what a short record of a modulated whirl misses of its converged size.
Cost on the baseline: benchmarks/RESULTS.md, bench_range (the run-down's version 2 against version 1:
the record of the screen was thrown away and a fresh one measured after it).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from frbenv.bifurcation.settled import SettledSettings, measure
from frbenv.model.design import Design
from frbenv.model.tip import max_excursion_m
from frbenv.signal.orbit import orbit_size

__all__ = ["DOMINANCE_MARGIN", "RUNDOWN_VERSION", "SCREEN_SETTLE_S", "Rundown", "rundown", "rundown_key"]

#: version of the run-down's procedure (in the store key of a ``report="range"`` steady point only, so
#: the top-speed metric's keys and the task tables stay): 2 screens after `SCREEN_SETTLE_S`, measures
#: by continuing the screen's record, bounds against the largest value after each chunk (1: below it
#: minus its uncertainty, at each doubling) and counts a speed still drifting at the cap far below the
#: largest as dominated (1: 0.04 s of settling, then a fresh record)
RUNDOWN_VERSION = 2
#: settling at each lower speed before its screen's record, s (the first half of a drifting
#: measurement is dropped as settling anyway). Measured on bench_range's 12 designs, 60 lower speeds
#: measured to the end: the screen's size over the measured one has median 1.008, 5th percentile 0.90,
#: minimum 0.877, above 1 − `DOMINANCE_MARGIN`
SCREEN_SETTLE_S = 0.02

#: a screened speed counts as dominated below (1 − this) × (largest measured value − its uncertainty).
#: Measured on bench_range's 12 baseline designs with version 1's screen (0.04 s of settling), 51 lower
#: sweep speeds with a whirl: the screen's size over the converged one has median 1.01 and 5th
#: percentile 0.88, the exceptions (down to 0.17) whirls collapsing and regrowing at the lowest speed,
#: all far below the largest; with version 2's screen: `SCREEN_SETTLE_S`
DOMINANCE_MARGIN = 0.15


@dataclass(frozen=True, eq=False)
class Rundown:
    """The run-down's speeds (rpm, falling, the top speed excluded) and what was found at each: orbit
    size at the station (m), its uncertainty (m, NaN where dominated), whether it was measured to a
    value (False: dominated, a screened size or a drifting record's), converged, settled; the largest film eccentricity
    (n, n_r, 2); the contact speed (rpm) or a numerical stop, which end the run-down; for the stations
    with a wheel tip clearance the largest radial excursion (m) over each speed's records (the screen
    and any measurement after it, frbenv.model.tip), NaN past a stop.

    Attributes
    ----------
    speed_rpm : ndarray (n,)
        Falling, rpm; the top speed excluded.
    size_m, uncertainty_m : ndarray (n,)
        The orbit size at the station and its uncertainty, m (the uncertainty NaN where dominated;
        both NaN past a stop).
    measured, converged, settled : ndarray (n,) of bool
        Measured to a value (False: dominated: a screened size, or the size of a record still
        drifting at the cap far below the largest), converged, settled.
    max_eccentricity : ndarray (n, n_rings, 2)
        The largest inner and outer film eccentricity ratios.
    contact : float or None
        The speed of a contact that ended the run-down, rpm.
    failed : str or None
        A numerical stop that ended it.
    excursion_m : dict
        ``{tip station: (n,)}``, the largest radial excursion, m.
    """

    speed_rpm: np.ndarray
    size_m: np.ndarray
    uncertainty_m: np.ndarray
    measured: np.ndarray
    converged: np.ndarray
    settled: np.ndarray
    max_eccentricity: np.ndarray
    contact: float | None
    failed: str | None
    excursion_m: dict = dataclasses.field(default_factory=dict)


def _growing(z: np.ndarray, rtol: float) -> bool:
    """Whether the record's second half is larger than its first by more than ``rtol``."""
    first, second = np.array_split(z, 2)
    return orbit_size(second) > (1.0 + rtol) * orbit_size(first)


def _dominated(m, rows_at: np.ndarray, nm: int, below_m: float, floor_m: float, rtol: float) -> tuple[float, bool]:
    """The orbit size (m) of a measurement's whole record, and whether it is dominated: at rest, or
    below ``below_m`` and not growing over the record (`_growing`)."""
    xy = m.rows[:, :nm] @ rows_at.T
    z = xy[:, 0] + 1j * xy[:, 1]
    size = m.settled.size_m if m.settled.settled else orbit_size(z)
    return size, bool(size <= floor_m or (size < below_m and not _growing(z, rtol)))


def rundown(design: Design, speeds_rpm, start: np.ndarray, t_s: float, from_rpm: float, *, largest_m: float,
            largest_uncertainty_m: float, station: str, floor_m: float, settings: SettledSettings | None = None,
            unbalance_scale: float = 0.0, contact_limit: float = 0.98,
            margin: float = DOMINANCE_MARGIN) -> Rundown:
    """Run down through ``speeds_rpm`` (falling) from the kernel state ``start`` at time ``t_s`` at
    ``from_rpm`` (module docstring). ``largest_m`` ± ``largest_uncertainty_m``: the value measured
    at ``from_rpm`` (the top speed's); ``floor_m``: the orbit size below which the rotor is at rest.

    Parameters
    ----------
    design : Design
    speeds_rpm : array_like
        The lower speeds, falling, rpm.
    start : ndarray
        Kernel state at ``from_rpm``.
    t_s : float
        Its time, s (the forcing phase is Ω t).
    from_rpm : float
        rpm.
    largest_m, largest_uncertainty_m : float
        m.
    station : str
        The measured station.
    floor_m : float
        m (`frbenv.bifurcation.settled.rest_floor_m`).
    settings : SettledSettings, optional
    unbalance_scale : float
        Multiplies the design's unbalances.
    contact_limit : float
        The film eccentricity ratio counted as contact.
    margin : float
        The dominance margin (module docstring).

    Returns
    -------
    Rundown
    """
    from frbenv.nonlinear.flow import Flow
    s = SettledSettings() if settings is None else settings
    screen = dataclasses.replace(s, settle_s=SCREEN_SETTLE_S, max_record_s=SCREEN_SETTLE_S + s.min_record_s,
                                 trend_rtol=1e9)
    speeds = np.asarray(speeds_rpm, dtype=float)
    n, n_r = speeds.size, len(design.floating_ring_bearings)
    size, unc = np.full(n, np.nan), np.full(n, np.nan)
    measured, converged, settled = (np.zeros(n, dtype=bool) for _ in range(3))
    ecc = np.full((n, n_r, 2), np.nan)
    best, best_unc = float(largest_m), float(largest_uncertainty_m) if math.isfinite(largest_uncertainty_m) else 0.0
    y, t, prev = np.asarray(start, dtype=float).copy(), float(t_s), float(from_rpm)
    contact = failed = None
    flow = None
    tips = [name for name in design.tip_clearance_m if name in design.stations]
    excursion = {name: np.full(n, np.nan) for name in tips}

    def excursions(rows):               # the largest radial excursion of each tip station in a record
        return [max_excursion_m(rows[:, :flow.nm] @ flow.station_rows(design.stations[name]).T) for name in tips]
    for i, rpm in enumerate(speeds):        # one setup; the lower speeds share its packed model (Flow.at_speed)
        flow = Flow(design, float(rpm), unbalance_scale=unbalance_scale, contact_limit=contact_limit) \
            if flow is None else flow.at_speed(float(rpm))
        y[2 * flow.nm + 4 * flow.nr:] *= rpm / prev           # ring spins scale with the speed
        t *= prev / rpm                                       # the same forcing phase Ω t
        rows_at = flow.station_rows(design.stations[station])
        m = measure(flow, y, t, rows_at, screen, floor_m)
        if m.stop_reason == "completed":
            st = m.settled
            size_i, dominated = _dominated(m, rows_at, flow.nm, (1.0 - margin) * (best - best_unc), floor_m,
                                           s.trend_rtol)
            ecc_i = flow.eccentricities(m.rows).max(axis=0)
            exc_i = excursions(m.rows)
            if not st.periodic and not dominated:        # it may hold the largest whirl: measure it
                m = measure(flow, m.y, m.t_s, rows_at, s, floor_m, below_m=best, prefix=m)
                if m.stop_reason == "completed":
                    ecc_i = np.maximum(ecc_i, flow.eccentricities(m.rows).max(axis=0))
                    exc_i = np.maximum(exc_i, excursions(m.rows))
                    size_i = m.settled.size_m
                    if not m.settled.settled:     # drifting at the cap: dominated if far below and not growing
                        size_i, dominated = _dominated(m, rows_at, flow.nm, (1.0 - margin) * (best - best_unc),
                                                       floor_m, s.trend_rtol)
                        size_i = size_i if dominated else math.nan
        if m.stop_reason != "completed":
            if m.stop_reason == "contact":
                contact = float(rpm)
            else:
                failed = f"{m.stop_reason} at {rpm:g} rpm"
            break
        st = m.settled
        ecc[i] = ecc_i
        for name, e in zip(tips, exc_i):
            excursion[name][i] = e
        size[i] = size_i
        measured[i] = st.periodic or not dominated
        unc[i] = st.uncertainty_m if measured[i] else math.nan
        converged[i], settled[i] = st.converged and measured[i], st.settled
        if measured[i] and math.isfinite(st.size_m) and st.size_m > best:
            best, best_unc = st.size_m, st.uncertainty_m
        y, t, prev = m.y.copy(), m.t_s, float(rpm)
    return Rundown(speed_rpm=speeds, size_m=size, uncertainty_m=unc, measured=measured, converged=converged,
                   settled=settled, max_eccentricity=ecc, contact=contact, failed=failed, excursion_m=excursion)


def rundown_key() -> dict:
    """The run-down's numbers for a ``report="range"`` store key: `RUNDOWN_VERSION`,
    `SCREEN_SETTLE_S` (s) and `DOMINANCE_MARGIN`."""
    return {"version": RUNDOWN_VERSION, "screen_settle_s": SCREEN_SETTLE_S, "dominance_margin": DOMINANCE_MARGIN}
