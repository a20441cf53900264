"""The design file's tables: each table's fields and types, and the checks every table passes
(known fields, required fields, types, finite numbers, signs), with messages naming the file, table
and field. Used by `frbenv.model.design.parse_design`; no design classes here."""
from __future__ import annotations

import math
from typing import Any

from frbenv.model.errors import DesignError

_TOP = {"name": str, "max_speed_rpm": float, "material": dict, "shaft": list, "disk": list,
        "bearing": list, "oil": dict, "unbalance": list, "stations": dict, "structural_damping": dict,
        "tip_clearance_m": dict}
_REQUIRED_TOP = ("name", "max_speed_rpm", "material", "shaft")
_MATERIAL = {"youngs_modulus_pa": float, "poisson_ratio": float, "density_kg_m3": float}
_SHAFT = {"length_m": float, "outer_diameter_m": float, "inner_diameter_m": float, "material": dict}
_DISK = {"name": str, "node": int, "mass_kg": float, "diametral_inertia_kgm2": float,
         "polar_inertia_kgm2": float}
_FRB = {"type": str, "name": str, "node": int, "journal_radius_m": float, "inner_clearance_m": float,
        "outer_clearance_m": float, "inner_length_m": float, "outer_length_m": float,
        "ring_outer_radius_m": float, "ring_mass_kg": float, "ring_polar_inertia_kgm2": float,
        "ring_density_kg_m3": float, "film_model": str, "feed": dict, "thermal": str, "heat_transfer": dict}
_SEMI = {**{k: v for k, v in _FRB.items() if k not in ("film_model", "feed", "thermal", "heat_transfer")},
         "damper_film": str, "damper_seal_length_m": float, "damper_seal_gap_m": float}
#: [bearing.heat_transfer] of frbenv.thermal (docs/thermal.md); all optional, in these units
_HEAT = {k: float for k in ("oil_specific_heat_j_kgk", "oil_density_kg_m3", "oil_conductivity_w_mk", "film_nusselt",
                            "ring_conductivity_w_mk", "shaft_htc_w_m2k", "housing_htc_w_m2k", "shaft_temperature_c",
                            "housing_temperature_c")}
_PLAIN = {"type": str, "name": str, "node": int, "journal_radius_m": float, "clearance_m": float,
          "length_m": float}
_LINEAR = {"type": str, "name": str, "node": int, "stiffness_n_m": list, "damping_ns_m": list}
_OIL = {"grade": str, "vogel": dict, "walther": dict, "inlet_temperature_c": float,
        "inlet_pressure_pa": float, "inner_film_temperature_rise_k": float,
        "outer_film_temperature_rise_k": float}
_VOGEL = {"a_pa_s": float, "b_k": float, "c_c": float}
_WALTHER = {"a": float, "b": float, "density_kg_m3": float}
_UNBALANCE = {"node": int, "magnitude_kgm": float, "phase_deg": float}
_DAMPING = {"alpha_1_s": float, "beta_s": float}


class _Ctx:
    """Where a value sits in a file, for messages: 'file: [[bearing]] #1 'name': field'."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, message: str) -> DesignError:
        return DesignError(f"{self.source}: {where}: {message}")


def _check_table(ctx: _Ctx, where: str, table: Any, schema: dict, required: tuple[str, ...]) -> dict:
    if not isinstance(table, dict):
        raise ctx.fail(where, f"must be a table, got {type(table).__name__}")
    for key in table:
        if key not in schema:
            raise ctx.fail(where, f"unknown field {key!r} (allowed: {', '.join(sorted(schema))})")
    for key in required:
        if key not in table:
            raise ctx.fail(where, f"missing field {key!r}")
    out = {}
    for key, value in table.items():
        kind = schema[key]
        if kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ctx.fail(where, f"field {key!r} must be a number, got {type(value).__name__} {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ctx.fail(where, f"field {key!r} must be finite, got {value!r}")
        elif kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ctx.fail(where, f"field {key!r} must be an integer, got {type(value).__name__} {value!r}")
        elif not isinstance(value, kind):
            raise ctx.fail(where, f"field {key!r} must be a {kind.__name__}, got {type(value).__name__} {value!r}")
        out[key] = value
    return out


def _positive(ctx: _Ctx, where: str, table: dict, *keys: str, allow_zero: bool = False) -> None:
    for key in keys:
        if key in table and table[key] is not None:
            v = table[key]
            if (v < 0) if allow_zero else (v <= 0):
                rule = ">= 0" if allow_zero else "> 0"
                raise ctx.fail(where, f"field {key!r} must be {rule}, got {v!r}")
