"""Named design parameters: the axes of maps, environments and searches.

Each parameter maps a plain number onto a design. Clearance and length parameters are
**multipliers of the design's nominal values** (both bearings), as in the paper; the ring radius
ratio and the oil inlet temperature are absolute.

| name                  | meaning                                         | unit | paper domain |
|-----------------------|-------------------------------------------------|------|--------------|
| inner                 | inner clearance multiplier                      | –    | 0.78–1.65    |
| outer                 | outer clearance multiplier                      | –    | 0.84–1.40    |
| inner_length          | inner film length multiplier                    | –    | 0.8–1.2      |
| outer_length          | outer film length multiplier                    | –    | 0.8–1.2      |
| ring_radius_ratio     | ring outer radius / journal radius              | –    | 1.5–2.1      |
| inlet_temperature_c   | oil inlet temperature                           | °C   | 80–130       |
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Mapping

from frbenv.model.checks import real
from frbenv.model.design import Design, FloatingRingBearing


@dataclass(frozen=True)
class Parameter:
    name: str
    description: str
    unit: str
    default_range: tuple[float, float]
    apply: Callable[[Design, float], Design]


def _frb_scale(field: str) -> Callable[[Design, float], Design]:
    def apply(design: Design, value: float) -> Design:
        return dataclasses.replace(design, bearings=tuple(
            dataclasses.replace(b, **{field: getattr(b, field) * value}) if isinstance(b, FloatingRingBearing) else b
            for b in design.bearings))
    return apply


def _ring_radius_ratio(design: Design, value: float) -> Design:
    """New ring outer radius; a ring mass/inertia given in the file scales with the ring's geometry."""
    def resize(b: FloatingRingBearing) -> FloatingRingBearing:
        ri, ro, ro_new = b.journal_radius_m, b.ring_outer_radius_m, b.journal_radius_m * value
        area = (ro_new**2 - ri**2) / (ro**2 - ri**2)
        changes = {"ring_outer_radius_m": ro_new}
        if b.ring_mass_kg is not None:
            changes["ring_mass_kg"] = b.ring_mass_kg * area
        if b.ring_polar_inertia_kgm2 is not None:
            changes["ring_polar_inertia_kgm2"] = b.ring_polar_inertia_kgm2 * area * (ro_new**2 + ri**2) / (ro**2 + ri**2)
        return dataclasses.replace(b, **changes)
    return dataclasses.replace(design, bearings=tuple(
        resize(b) if isinstance(b, FloatingRingBearing) else b for b in design.bearings))


def _inlet_temperature(design: Design, value: float) -> Design:
    if design.oil is None:
        raise ValueError(f"design {design.name!r} has no [oil] table to set inlet_temperature_c on")
    return dataclasses.replace(design, oil=dataclasses.replace(design.oil, inlet_temperature_c=value))


PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("inner", "inner clearance multiplier", "-", (0.78, 1.65), _frb_scale("inner_clearance_m")),
    Parameter("outer", "outer clearance multiplier", "-", (0.84, 1.40), _frb_scale("outer_clearance_m")),
    Parameter("inner_length", "inner film length multiplier", "-", (0.8, 1.2), _frb_scale("inner_length_m")),
    Parameter("outer_length", "outer film length multiplier", "-", (0.8, 1.2), _frb_scale("outer_length_m")),
    Parameter("ring_radius_ratio", "ring outer radius / journal radius", "-", (1.5, 2.1), _ring_radius_ratio),
    Parameter("inlet_temperature_c", "oil inlet temperature", "degC", (80.0, 130.0), _inlet_temperature),
)}


def check_values(values: Mapping[str, float]) -> dict[str, float]:
    """``values`` checked without a design: known names, finite numbers, multipliers > 0 (the
    checks of `apply_parameters`, which a batch runs on every point before any work)."""
    out = {}
    for name, value in values.items():
        if name not in PARAMETERS:
            raise ValueError(f"unknown design parameter {name!r} (known: {', '.join(PARAMETERS)})")
        value = real(value, f"design parameter {name!r}")
        if PARAMETERS[name].unit == "-" and value <= 0:
            raise ValueError(f"design parameter {name!r} must be > 0, got {value!r}")
        out[name] = value
    return out


def apply_parameters(design: Design, values: Mapping[str, float]) -> Design:
    """The design with each named parameter set (see the module table); values must be finite."""
    for name, value in check_values(values).items():
        design = PARAMETERS[name].apply(design, value)
    if "ring_radius_ratio" in values:
        for b in design.floating_ring_bearings:
            if b.ring_outer_radius_m <= b.journal_radius_m + b.inner_clearance_m:
                raise ValueError(f"ring_radius_ratio {values['ring_radius_ratio']!r} leaves no ring in bearing {b.name!r}")
    return design
