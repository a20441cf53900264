"""What identifies a parameterised design point in the evaluation store (one definition for maps,
environments and searches): its full parameter values, its design hash, the linear point key.

The key itself is plain data, built by :func:`frbenv.infra.keys.linear_point_spec`.
"""
from __future__ import annotations

import dataclasses
from typing import Mapping

from frbenv.infra.keys import linear_point_spec as _spec
from frbenv.infra.keys import steady_point_spec as _steady_spec
from frbenv.model.design import Design
from frbenv.model.parameters import PARAMETERS, apply_parameters

__all__ = ["linear_point_spec", "point_identity", "point_parameters", "steady_point_spec"]


def point_parameters(design: Design, values: Mapping[str, float]) -> dict:
    """Every named parameter (frbenv.model.parameters) at this point, in its units: the given
    ``values``, the others at the design's own values (multipliers 1, its ring radius ratio,
    its oil inlet temperature in °C; ring radius ratio None without a floating ring bearing)."""
    out: dict = {}
    frbs = design.floating_ring_bearings
    for name in PARAMETERS:
        if name in values:
            out[name] = float(values[name])
        elif name == "ring_radius_ratio":
            out[name] = frbs[0].ring_outer_radius_m / frbs[0].journal_radius_m if frbs else None
        elif name == "inlet_temperature_c":
            out[name] = float(design.oil.inlet_temperature_c)
        else:
            out[name] = 1.0
    return out


def point_identity(design: Design, values: Mapping[str, float]) -> tuple[str, dict]:
    """(hash of the design with ``values`` applied, :func:`point_parameters`)."""
    return apply_parameters(design, values).hash, point_parameters(design, values)


def linear_point_spec(design: Design, values: Mapping[str, float], speed_rpm: float, *, band_hz=None,
                      model) -> tuple[dict, str, dict]:
    """Store key triple of the linear point metrics of ``design`` with ``values`` at ``speed_rpm``
    (rpm), modes in ``band_hz`` (Hz, None: the default band), ``model`` a
    :class:`frbenv.linear.system.LinearModel` (pass ``LinearModel()`` for the defaults)."""
    if not dataclasses.is_dataclass(model) or isinstance(model, type):
        raise TypeError(f"model must be a LinearModel instance (the defaults: LinearModel()), got {model!r}")
    point_hash, parameters = point_identity(design, values)
    return _spec(design_hash=design.hash, point_hash=point_hash, parameters=parameters, speed_rpm=speed_rpm,
                 band_hz=band_hz, model=dataclasses.asdict(model))


def steady_point_spec(design: Design, values: Mapping[str, float], top_rpm: float, *, station: str,
                      fractions, unbalance_scale: float = 0.0, criticality: bool = False, measurement: dict,
                      version: int) -> tuple[dict, str, dict]:
    """Store key triple of the steady point metrics (frbenv.bifurcation.maps.steady_point, whose
    ``steady_point_key`` calls this with its ``version``) of ``design`` with ``values``, swept to
    ``top_rpm`` (rpm) at the ``fractions`` of it; ``measurement`` every other number of the metric
    (the settled measurement's settings, the reported speeds) as plain data. A design with wheel tip
    clearances (``tip_clearance_m``) adds them to the settings, since its metrics then carry the tip
    margins (frbenv.model.tip): a point stored before they did is not read back; a design without
    one keeps its key."""
    point_hash, parameters = point_identity(design, values)
    settings = {"station": str(station), "fractions": [float(f) for f in fractions],
                "unbalance_scale": float(unbalance_scale), "criticality": bool(criticality),
                "measurement": dict(measurement)}
    if design.tip_clearance_m:
        settings["tip_clearance_m"] = {str(k): float(v) for k, v in sorted(design.tip_clearance_m.items())}
    return _steady_spec(design_hash=design.hash, point_hash=point_hash, parameters=parameters, top_rpm=top_rpm,
                        settings=settings, metric_version=version)
