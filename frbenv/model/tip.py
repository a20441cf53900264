"""Wheel tip clearance margins: how close a station's wheel comes to its housing.

A design may give a radial tip clearance c (m) for named stations (``[tip_clearance_m]``,
docs/design-file.md). Over a record of the station's shaft displacement (x, y) from the bearing
centre line, the radial excursion is r = |x + i y| = √(x² + y²) and

    margin = c − max r     (m)

the smallest gap left between the wheel tip and the housing over the record. ``margin ≤ 0`` is a rub:
the rotor's orbit reaches the housing. The displacement is that of the shaft's centre line at the
station's node (rigid wheel, no wheel tilt or blade deflection, the housing concentric with the
bearing centre line); the margin is therefore an upper bound on the real gap.

Pure: numbers in, numbers out. ``frb runup`` calls `tip_margins` with its run-up's record;
any other record of station displacements can be given the same way. Steady points
(``frbenv.bifurcation.maps.steady_point``) keep the largest excursion of each speed's record
(the settled record each measurement kept, after its settling) and report
`largest_excursion_margins` of them: the smallest margin over the sweep (and the run-down).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Mapping, Sequence

import numpy as np

__all__ = ["TipMargin", "largest_excursion_margins", "max_excursion_m", "tip_margins"]


@dataclass(frozen=True)
class TipMargin:
    """The smallest tip margin of one station over a record (all lengths in m).

    Returned by `tip_margins` and `largest_excursion_margins`.

    Attributes
    ----------
    station : str
    tip_clearance_m : float
        The design's radial tip clearance c, m.
    max_excursion_m : float
        max √(x² + y²) over the record, m.
    margin_m : float
        ``tip_clearance_m - max_excursion_m``, m (≤ 0: a rub).
    index : int
        The sample (or the speed's entry) of the largest excursion.
    speed_rpm : float or None
        The speed there, rpm, when the record's speeds were given.
    rub : bool
        The orbit reaches the housing (``margin_m <= 0``).
    """

    station: str
    tip_clearance_m: float
    max_excursion_m: float          # max √(x² + y²) over the record
    margin_m: float                 # tip_clearance_m − max_excursion_m
    index: int                      # sample of the largest excursion
    speed_rpm: float | None = None  # speed at that sample, when the record's speeds were given

    @property
    def rub(self) -> bool:
        """True when the orbit reaches the housing (margin ≤ 0)."""
        return self.margin_m <= 0.0

    def to_dict(self) -> dict:
        """Plain data (JSON-ready), with ``rub``."""
        return {**asdict(self), "rub": self.rub}


def tip_margins(design, station_xy_m, station_names: Sequence[str] | None = None,
                speed_rpm=None) -> dict[str, TipMargin]:
    """Tip margin of every station of ``design`` that has a tip clearance and a record.

    Parameters
    ----------
    design : frbenv.model.design.Design
        Its ``tip_clearance_m`` (m, by station name) is used; stations without one are skipped.
    station_xy_m : array_like, shape (n, n_stations, 2) or (n_stations, 2), or mapping
        Shaft displacement (x, y) of the stations from the bearing centre line, m: the run-up layout
        ``RunUp.station_xy_m`` (samples × stations × 2), one steady point (stations × 2), or a
        mapping station name → array (..., 2).
    station_names : sequence of str, optional
        Station of each column of an array ``station_xy_m`` (default: the design's stations in order).
    speed_rpm : array_like, shape (n,), optional
        Speed of each sample, rpm: reported at the largest excursion.

    Returns
    -------
    dict
        Station name → `TipMargin`, in the order of ``design.tip_clearance_m``.

    Raises
    ------
    ValueError
        An array of another shape, a column count other than the station names', or a
        non-finite displacement.

    Examples
    --------
    Any object with ``tip_clearance_m`` and ``stations`` stands for the design here:

    >>> from types import SimpleNamespace
    >>> design = SimpleNamespace(tip_clearance_m={"nose": 200e-6}, stations={"nose": 0})
    >>> m = tip_margins(design, [[[30e-6, 40e-6]], [[0.0, 60e-6]]], speed_rpm=[1e5, 2e5])["nose"]
    >>> round(m.margin_m * 1e6, 1), m.index, m.speed_rpm, m.rub     # µm; the second sample
    (140.0, 1, 200000.0, False)
    """
    clearances: Mapping[str, float] = getattr(design, "tip_clearance_m", None) or {}
    if isinstance(station_xy_m, Mapping):
        records = {k: np.asarray(v, dtype=float).reshape(-1, 2) for k, v in station_xy_m.items()}
    else:
        xy = np.asarray(station_xy_m, dtype=float)
        if xy.ndim == 2:
            xy = xy[None]
        if xy.ndim != 3 or xy.shape[2] != 2:
            raise ValueError(f"station_xy_m must have shape (n, n_stations, 2) or (n_stations, 2), got {xy.shape}")
        names = list(design.stations) if station_names is None else list(station_names)
        if len(names) != xy.shape[1]:
            raise ValueError(f"station_xy_m has {xy.shape[1]} stations, station_names {len(names)}")
        records = {name: xy[:, i, :] for i, name in enumerate(names)}
    speeds = None if speed_rpm is None else np.asarray(speed_rpm, dtype=float).reshape(-1)
    out = {}
    for name, c in clearances.items():
        rec = records.get(name)
        if rec is None or len(rec) == 0:
            continue
        r = np.hypot(rec[:, 0], rec[:, 1])
        if not np.all(np.isfinite(r)):
            raise ValueError(f"station {name!r}: non-finite displacement in the record")
        i = int(np.argmax(r))
        rmax = float(r[i])
        at = None if speeds is None or len(speeds) != len(r) else float(speeds[i])
        out[name] = TipMargin(station=name, tip_clearance_m=float(c), max_excursion_m=rmax,
                              margin_m=float(c) - rmax, index=i, speed_rpm=at)
    return out


def max_excursion_m(xy_m) -> float:
    """Largest radial excursion of a record.

    Parameters
    ----------
    xy_m : array_like, shape (n, 2)
        Shaft displacement (x, y) of a station from the bearing centre line, m.

    Returns
    -------
    float
        max √(x² + y²) over the record, m; NaN for an empty record.
    """
    xy = np.asarray(xy_m, dtype=float).reshape(-1, 2)
    return float(np.max(np.hypot(xy[:, 0], xy[:, 1]))) if len(xy) else float("nan")


def largest_excursion_margins(design, excursion_m: Mapping[str, Sequence[float]],
                              speed_rpm: Sequence[float]) -> dict[str, TipMargin]:
    """Tip margins from the largest excursion at each of several speeds (a steady point's sweep).

    Parameters
    ----------
    design : frbenv.model.design.Design
        Its ``tip_clearance_m`` (m, by station name); stations without one are skipped.
    excursion_m : mapping str -> sequence of float
        Station name → the largest radial excursion (m) of the record at each speed (NaN: no record).
    speed_rpm : sequence of float
        The speed of each entry, rpm.

    Returns
    -------
    dict
        Station name → `TipMargin` at the speed of the largest excursion (``index`` its
        position in ``speed_rpm``), for the stations with a tip clearance and at least one record.

    Raises
    ------
    ValueError
        A station with a tip clearance whose excursions are missing or not one per speed.
    """
    clearances: Mapping[str, float] = getattr(design, "tip_clearance_m", None) or {}
    speeds = [float(v) for v in speed_rpm]
    out = {}
    for name, c in clearances.items():
        r = np.asarray(excursion_m.get(name, ()), dtype=float)
        if r.size != len(speeds):
            raise ValueError(f"station {name!r}: {r.size} excursions for {len(speeds)} speeds")
        if not np.isfinite(r).any():
            continue
        i = int(np.nanargmax(r))
        out[name] = TipMargin(station=name, tip_clearance_m=float(c), max_excursion_m=float(r[i]),
                              margin_m=float(c) - float(r[i]), index=i, speed_rpm=speeds[i])
    return out
