"""Linear point metrics: what maps, environments and searches keep of one linear evaluation.

:func:`metrics_of_modes` is the one definition (minimum log dec in the band, per family, the
limiting mode, the three least stable, the films' power); :func:`point_metrics` applies it to a
:class:`frbenv.linear.Stability`, :func:`evaluate_point` to a design point through the compiled
screen (:mod:`frbenv.linear.point_kernel`, bit-identical) where it covers the design.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frbenv.linear.modes import SHAPES, Stability, stability
from frbenv.model.design import Design

__all__ = ["PointMetrics", "evaluate_point", "metrics_of_modes", "point_metrics", "stability_point"]


@dataclass(frozen=True)
class PointMetrics:
    """What a map or an environment keeps of one linear evaluation."""

    min_logdec: float
    family_min_logdec: dict
    limiting_family: str
    limiting_frequency_hz: float
    power_loss_w: float
    least_stable: tuple      # up to three (frequency_ratio, logdec, family) of the least stable modes in band


def point_metrics(result: Stability) -> PointMetrics:
    """Reduce a :class:`Stability` to the metrics of maps and environments."""
    power = float(sum(eq.power_loss_w for eq in result.equilibria)) if result.equilibria else 0.0
    return metrics_of_modes(result.speed_rpm, result.band, result.frequency_hz, result.logdec, result.shape, power)


def metrics_of_modes(speed_rpm: float, band: tuple[float, float], frequency_hz: np.ndarray, logdec: np.ndarray,
                     shape: np.ndarray, power_loss_w: float) -> PointMetrics:
    """The one definition of the point metrics: modes sorted by frequency (Hz), their log decs and
    families, the band (lo, hi] Hz that counts, the films' power (W) at ``speed_rpm``."""
    lo, hi = band
    inside = np.flatnonzero((frequency_hz > lo) & (frequency_hz <= hi))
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
                           for k in order))


def evaluate_point(design: Design, values: dict, speed_rpm: float, *, band_hz=None, model=None,
                   frozen=None) -> PointMetrics:
    """Linear metrics of ``design`` with the named parameters ``values`` applied (frbenv.model.parameters):
    :func:`point_metrics` of :func:`stability`, computed by the compiled kernel of
    :mod:`frbenv.linear.point_kernel` where it covers the design (same numbers, bit for bit)."""
    from frbenv.linear.batch import screen_batch
    return screen_batch(design, [values], speed_rpm, band_hz=band_hz, model=model, threads=1, frozen=frozen)[0]


def stability_point(point: Design, speed_rpm: float, *, band_hz=None, model=None, frozen=None) -> PointMetrics:
    """:func:`point_metrics` of :func:`stability` of the design ``point`` (the Python path of
    :func:`evaluate_point`; ``frozen`` the prepared rotor of ``point``, any films)."""
    import dataclasses as _dc

    from frbenv.linear.system import prepare
    if frozen is None:
        frozen = prepare(point, model) if model is not None else prepare(point)
    else:
        frozen = _dc.replace(frozen, design=point)
    return point_metrics(stability(point, speed_rpm, band_hz=band_hz, model=model, frozen=frozen))
