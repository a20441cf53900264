"""Inputs of the lumped thermal model of a floating ring bearing, with their defaults and sources.

A floating ring bearing's optional ``heat_transfer`` table (docs/design-file.md, docs/thermal.md)
overrides any of the defaults below; `thermal_inputs` reads it. SI units, °C only in the
names that say so.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Mapping

from frbenv.model.checks import real
from frbenv.model.errors import InputError, InputTypeError
from frbenv.model.feed import OIL_DENSITY_KG_M3

__all__ = ["ThermalInputs", "thermal_inputs", "DEFAULTS", "SOURCES"]

#: Default inputs (docs/thermal.md §2 gives the reasoning behind each).
DEFAULTS: dict[str, float | None] = {
    "oil_specific_heat_j_kgk": 2100.0,
    "oil_density_kg_m3": None,          # None: the feed's oil_density_kg_m3, else 850 kg/m³
    "oil_conductivity_w_mk": 0.13,
    "film_nusselt": 2.0,
    "ring_conductivity_w_mk": 58.0,
    "shaft_htc_w_m2k": 1000.0,
    "housing_htc_w_m2k": 1000.0,
    "shaft_temperature_c": None,        # None: the oil inlet temperature
    "housing_temperature_c": None,      # None: the oil inlet temperature
}

#: Where each default comes from (printed in docs/thermal.md).
SOURCES: dict[str, str] = {
    "oil_specific_heat_j_kgk": "Cragoe (1929, NBS Misc. Publ. 97) c_p = (1.684 + 0.00339 T_C)/sqrt(SG) kJ/(kg K): "
                               "2.0-2.2 kJ/(kg K) for SG 0.85-0.87 at 80-130 C",
    "oil_density_kg_m3": "frbenv.model.feed.OIL_DENSITY_KG_M3 (mineral oil near 100 C)",
    "oil_conductivity_w_mk": "mineral engine oils 0.12-0.14 W/(m K) at 100 C (Khonsari & Booser, Applied "
                             "Tribology, 2nd ed., ch. 2)",
    "film_nusselt": "conduction across half a laminar film with a linear profile: h = 2 k_oil / c",
    "ring_conductivity_w_mk": "bearing bronze C93200 (SAE 660), 58 W/(m K) (Copper Development Association)",
    "shaft_htc_w_m2k": "estimate: axial conduction of a 9 mm steel shaft (45 W/(m K)) over ~10 mm each way, "
                       "spread over the journal area: ~1e3-4e3 W/(m2 K); the lower end taken",
    "housing_htc_w_m2k": "estimate: conduction through ~5 mm of cast iron to an oil-wetted housing, in series with "
                         "its oil-side convection: ~1e3 W/(m2 K)",
    "shaft_temperature_c": "oil inlet temperature (shaft cooled by the drain oil; a hot turbine-side shaft "
                           "needs its own value)",
    "housing_temperature_c": "oil inlet temperature (oil- or water-cooled centre housing)",
}


@dataclass(frozen=True)
class ThermalInputs:
    """Heat-transfer inputs of one floating ring bearing (SI; temperatures in °C).

    ``shaft_htc_w_m2k`` and ``housing_htc_w_m2k`` are the solid-side coefficients from the journal
    and housing surfaces to the shaft and housing bulk at ``shaft_temperature_c`` and
    ``housing_temperature_c``; each acts in series with the film-side coefficient
    h_f = ``film_nusselt`` · ``oil_conductivity_w_mk`` / c. Zero coefficients cut a path.
    `thermal_inputs` builds them from `DEFAULTS` and the bearing's ``heat_transfer`` table;
    `replace` changes fields (the values are checked at construction).

    Attributes
    ----------
    oil_specific_heat_j_kgk : float
        c_p of the oil, J/(kg K), > 0.
    oil_density_kg_m3 : float
        kg/m³, > 0.
    oil_conductivity_w_mk : float
        Thermal conductivity of the oil, W/(m K), > 0.
    film_nusselt : float
        Nu of the film-side coefficient h_f = Nu k_oil / c, >= 0.
    ring_conductivity_w_mk : float
        Of the ring's material, W/(m K), >= 0 (0: no conduction through the ring).
    shaft_htc_w_m2k, housing_htc_w_m2k : float
        Solid-side heat-transfer coefficients at the journal and the housing bore, W/(m² K), >= 0.
    shaft_temperature_c, housing_temperature_c : float
        Bulk temperatures of the shaft and the housing, °C (default: the oil inlet temperature).
    """

    oil_specific_heat_j_kgk: float
    oil_density_kg_m3: float
    oil_conductivity_w_mk: float
    film_nusselt: float
    ring_conductivity_w_mk: float
    shaft_htc_w_m2k: float
    housing_htc_w_m2k: float
    shaft_temperature_c: float
    housing_temperature_c: float

    def __post_init__(self):
        for f in ("oil_specific_heat_j_kgk", "oil_density_kg_m3", "oil_conductivity_w_mk"):
            real(getattr(self, f), f"heat_transfer.{f}", low=0.0, low_open=True)
        for f in ("film_nusselt", "ring_conductivity_w_mk", "shaft_htc_w_m2k", "housing_htc_w_m2k"):
            real(getattr(self, f), f"heat_transfer.{f}", low=0.0)
        for f in ("shaft_temperature_c", "housing_temperature_c"):
            real(getattr(self, f), f"heat_transfer.{f}", low=-273.15, low_open=True)

    def replace(self, **changes: Any) -> "ThermalInputs":
        """These inputs with some fields changed (checked again)."""
        unknown = set(changes) - {f.name for f in dataclasses.fields(self)}
        if unknown:
            raise InputError(f"ThermalInputs.replace: unknown field(s) {sorted(unknown)}")
        return dataclasses.replace(self, **changes)


def thermal_inputs(bearing, oil, overrides: Mapping[str, float] | None = None) -> ThermalInputs:
    """The `ThermalInputs` of ``bearing``: `DEFAULTS`, then its ``heat_transfer`` table, then ``overrides``.

    Parameters
    ----------
    bearing : FloatingRingBearing
    oil : Oil
    overrides : mapping, optional
        Fields of `ThermalInputs` (SI, temperatures in °C).

    Returns
    -------
    ThermalInputs

    Raises
    ------
    InputError
        Unknown keys (named).
    InputTypeError
        A table that is not a mapping of numbers.
    """
    values: dict[str, Any] = dict(DEFAULTS)
    for where, table in (("heat_transfer", getattr(bearing, "heat_transfer", None)), ("overrides", overrides)):
        if table is None:
            continue
        if not isinstance(table, Mapping):
            raise InputTypeError(f"{where} must be a table of numbers, got {type(table).__name__}")
        unknown = set(table) - set(DEFAULTS)
        if unknown:
            raise InputError(f"{where}: unknown field(s) {sorted(unknown)} (allowed: {', '.join(sorted(DEFAULTS))})")
        values.update(table)
    t_in = real(getattr(oil, "inlet_temperature_c", None), "oil.inlet_temperature_c") \
        if oil is not None else None
    for key in ("shaft_temperature_c", "housing_temperature_c"):
        if values[key] is None:
            if t_in is None:
                raise InputError(f"heat_transfer.{key}: give it, or an oil with inlet_temperature_c")
            values[key] = t_in
    if values["oil_density_kg_m3"] is None:
        feed = getattr(bearing, "feed", None)
        values["oil_density_kg_m3"] = float(getattr(feed, "oil_density_kg_m3", OIL_DENSITY_KG_M3))
    return ThermalInputs(**{k: v for k, v in values.items()})
