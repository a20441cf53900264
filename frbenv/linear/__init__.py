"""Linear screening: damped modes, Campbell diagrams and minimum-log-dec maps.

>>> from frbenv.linear import stability, logdec_map, campbell
"""
from frbenv.linear.maps import LogDecMap, logdec_map
from frbenv.linear.modes import (BENDING_RESIDUAL, RING_ENERGY_SHARE, SHAPES, Campbell, Stability,
                                 UndampedModeWarning, campbell, damped_modes, label_modes, logdec, modal,
                                 stability, warm_up, whirl_direction)
from frbenv.linear.points import PointMetrics, evaluate_point, point_metrics

__all__ = ["BENDING_RESIDUAL", "RING_ENERGY_SHARE", "SHAPES", "Campbell", "LogDecMap", "PointMetrics", "Stability",
           "UndampedModeWarning", "campbell", "damped_modes", "evaluate_point", "label_modes", "logdec", "logdec_map",
           "modal", "point_metrics", "stability", "warm_up", "whirl_direction"]
