"""Linear point metrics: what maps, environments and searches keep of one linear evaluation.

`metrics_of_modes` is the one definition (minimum log dec in the band, per family, the
limiting mode, the three least stable, the films' power); `point_metrics` applies it to a
`frbenv.linear.Stability`, `evaluate_point` to a design point through the compiled
screen (`frbenv.linear.point_kernel`, bit-identical) where it covers the design.

Undamped local modes (`frbenv.linear.labels.undamped_local`: modes no film damps) are left out
of every metric unless ``LinearModel(include_undamped=True)``, and listed in ``undamped_modes``. A
point whose band holds undamped local modes only has no damped mode to rate: ``min_logdec`` = +inf
there, as for a band holding no mode (docs/linear.md). `warn_left_out` warns once per batch
where leaving them out changed a point's ``min_logdec``.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np

from frbenv.linear.modes import SHAPES, Stability, stability
from frbenv.model.design import Design

__all__ = ["PointMetrics", "evaluate_point", "metrics_of_modes", "point_metrics", "stability_point",
           "warn_left_out"]


@dataclass(frozen=True)
class PointMetrics:
    """What a map or an environment keeps of one linear evaluation.

    The metrics count the damped modes in the band, the undamped local modes only with
    ``LinearModel(include_undamped=True)``.

    Attributes
    ----------
    min_logdec : float
        Least log decrement in the band (negative: unstable; +inf if the band holds no mode).
    family_min_logdec : dict
        Least log decrement of each mode family (``cylindrical``, ``conical``, ``bending``, ``ring``).
    limiting_family : str
        Family of the least stable mode.
    limiting_frequency_hz : float
        Damped natural frequency of the least stable mode, Hz.
    power_loss_w : float
        Friction power of the films at the ring equilibria, W.
    least_stable : tuple
        Up to three ``(frequency_ratio, logdec, family)`` of the least stable modes in the band
        (frequency over running speed).
    undamped_modes : tuple
        ``(frequency_hz, logdec, station)`` of the undamped local modes in the band, counted or not.
    """

    min_logdec: float
    family_min_logdec: dict
    limiting_family: str
    limiting_frequency_hz: float
    power_loss_w: float
    least_stable: tuple      # up to three (frequency_ratio, logdec, family) of the least stable modes in band
    undamped_modes: tuple = ()   # (frequency_hz, logdec, station) of the undamped local modes in band


def point_metrics(result: Stability, include_undamped: bool = False) -> PointMetrics:
    """Reduce a `Stability` to the metrics of maps and environments.

    Parameters
    ----------
    result : Stability
        The damped modes of one design at one speed (`frbenv.linear.stability`).
    include_undamped : bool
        Count the undamped local modes (default: left out).

    Returns
    -------
    PointMetrics
    """
    power = float(sum(eq.power_loss_w for eq in result.equilibria)) if result.equilibria else 0.0
    station = result.station if result.station.size == result.logdec.size else None
    return metrics_of_modes(result.speed_rpm, result.band, result.frequency_hz, result.logdec, result.shape, power,
                            undamped=result._undamped(), station=station, include_undamped=include_undamped)


def metrics_of_modes(speed_rpm: float, band: tuple[float, float], frequency_hz: np.ndarray, logdec: np.ndarray,
                     shape: np.ndarray, power_loss_w: float, *, undamped: np.ndarray | None = None,
                     station: np.ndarray | None = None, include_undamped: bool = False) -> PointMetrics:
    """The one definition of the point metrics: modes sorted by frequency (Hz), their log decs and
    families, the band (lo, hi] Hz that counts, the films' power (W) at ``speed_rpm``; ``undamped``
    (bool per mode, None: none) marks the undamped local modes, left out unless ``include_undamped``,
    ``station`` where they move most."""
    lo, hi = band
    in_band = (frequency_hz > lo) & (frequency_hz <= hi)
    local = None if undamped is None or not undamped.any() else in_band & undamped
    inside = np.flatnonzero(in_band if include_undamped or local is None else in_band & ~local)
    if inside.size:
        j = int(inside[np.argmin(logdec[inside])])
        families = {}
        for family in SHAPES:
            sel = inside[shape[inside] == family]
            if sel.size:
                families[family] = float(logdec[sel].min())
    else:
        j, families = -1, {}
    order = inside[np.argsort(logdec[inside])][:3]
    speed_hz = speed_rpm / 60.0
    return PointMetrics(
        min_logdec=float(logdec[inside].min()) if inside.size else math.inf, family_min_logdec=families,
        limiting_family=str(shape[j]) if j >= 0 else "",
        limiting_frequency_hz=float(frequency_hz[j]) if j >= 0 else 0.0, power_loss_w=power_loss_w,
        least_stable=tuple((float(frequency_hz[k] / max(speed_hz, 1e-12)), float(logdec[k]), str(shape[k]))
                           for k in order),
        undamped_modes=() if local is None else tuple(
            (float(frequency_hz[k]), float(logdec[k]), "" if station is None else str(station[k]))
            for k in np.flatnonzero(local)))


def evaluate_point(design: Design, values: dict, speed_rpm: float, *, band_hz=None, model=None,
                   frozen=None) -> PointMetrics:
    """Linear metrics of ``design`` with the named parameters ``values`` applied.

    `point_metrics` of `stability`, computed by the compiled kernel of
    `frbenv.linear.point_kernel` where it covers the design (same numbers, bit for bit).
    Undamped local modes are left out (`warn_left_out`) unless ``model`` is a
    ``LinearModel(include_undamped=True)``.

    Parameters
    ----------
    design : Design
    values : dict
        Named parameters (`frbenv.model.parameters`): ``inner`` and ``outer`` are multipliers of
        the nominal clearances, ``inlet_temperature_c`` is in °C, ...
    speed_rpm : float
        Shaft speed, rpm.
    band_hz : (float, float), optional
        Frequency band of the modes counted, Hz (default: 1 Hz to the running speed).
    model : LinearModel, optional
        Film model options (default ``LinearModel()``).
    frozen : optional
        The design's prepared rotor (`frbenv.linear.system.prepare`), to skip preparing it again.

    Returns
    -------
    PointMetrics

    Raises
    ------
    ValueError
        An unknown parameter or a value out of its range; a negative speed (`InputError`).

    Examples
    --------
    >>> from frbenv import load_design
    >>> p = evaluate_point(load_design(), {"inner": 1.2, "outer": 1.1}, 220_000)
    >>> round(p.min_logdec, 1), p.limiting_family          # negative: unstable
    (-2.6, 'cylindrical')
    """
    from frbenv.linear.batch import screen_batch
    return screen_batch(design, [values], speed_rpm, band_hz=band_hz, model=model, threads=1, frozen=frozen,
                        _stacklevel=4)[0]


def stability_point(point: Design, speed_rpm: float, *, band_hz=None, model=None, frozen=None) -> PointMetrics:
    """`point_metrics` of `stability` of the design ``point`` (the Python path of
    `evaluate_point`; ``frozen`` the prepared rotor of ``point``, any films)."""
    import dataclasses as _dc

    from frbenv.linear.system import prepare
    if frozen is None:
        frozen = prepare(point, model) if model is not None else prepare(point)
    else:
        frozen = _dc.replace(frozen, design=point)
    result = stability(point, speed_rpm, band_hz=band_hz, model=model, frozen=frozen)
    return point_metrics(result, include_undamped=bool(model is not None and model.include_undamped))


_CLUSTER_RATIO = 1.25               # a station's left-out frequencies further apart than this: two modes
_WARNED: set = set()                 # (design hash, stations) already warned about in this process
_WARNED_LOCK = threading.Lock()


def warn_left_out(design: Design, points, stacklevel: int = 3) -> None:
    """One `UndampedModeWarning` for a batch of `PointMetrics`
    of ``design`` where leaving its undamped local modes out changed ``min_logdec`` (one of them had
    the least log dec, or they were all the band held): their frequency range, station and largest
    |log dec|, structural damping as the remedy. Once per design and stations in a process (the
    steps of an environment, the root finding of a Hopf search warn once)."""
    from frbenv.linear.labels import warn_undamped
    changed = [p for p in points if p.undamped_modes and min(ld for _, ld, _ in p.undamped_modes) < p.min_logdec]
    if not changed:
        return
    by_station: dict = {}
    for p in changed:
        for f, ld, where in p.undamped_modes:
            by_station.setdefault(where, []).append((f, ld))
    key = (design.hash, tuple(sorted(by_station)))
    with _WARNED_LOCK:
        if key in _WARNED:
            return
        if len(_WARNED) > 1024:
            _WARNED.clear()
        _WARNED.add(key)
    modes = []
    for where, found in by_station.items():      # one entry per station and frequency cluster
        found.sort()
        start = 0
        for i in range(1, len(found) + 1):
            if i == len(found) or found[i][0] > _CLUSTER_RATIO * found[i - 1][0]:
                f = [v for v, _ in found[start:i]]
                modes.append({"frequency_hz": float(np.median(f)), "frequency_range_hz": [f[0], f[-1]],
                              "station": where or "unknown station",
                              "logdec": max(abs(ld) for _, ld in found[start:i])})
                start = i
    n_inf = sum(1 for p in changed if p.min_logdec == math.inf)
    what = (f"the linear screen's min log dec at {len(changed)} of {len(points)} point(s), which they would "
            f"have set" + (f" (at {n_inf} of them the band holds no other mode: min log dec +inf there)"
                           if n_inf else ""))
    warn_undamped(modes, what, "LinearModel(include_undamped=True)", stacklevel=stacklevel + 1)
