"""Thermal floating ring bearings: a lumped thermo-hydrodynamic model (one bulk temperature per film,
heat through the ring, to the shaft and the housing, carried away by the oil), solved with the ring
torque balance (docs/thermal.md).

Layer: above `frbenv.films`, below `frbenv.linear` and `frbenv.nonlinear`.
"""
from frbenv.thermal.curve import ThermalCurve, bearing_loads_n, film_viscosities_pa_s, thermal_curve, thermal_state
from frbenv.thermal.inputs import DEFAULTS, SOURCES, ThermalInputs, thermal_inputs
from frbenv.thermal.lumped import (Conductances, HeatBalance, ThermalState, bearing_thermal_state, conductances,
                                   film_flows)

__all__ = ["ThermalCurve", "ThermalState", "ThermalInputs", "HeatBalance", "Conductances", "thermal_state",
           "thermal_curve", "film_viscosities_pa_s", "bearing_thermal_state", "bearing_loads_n", "thermal_inputs",
           "conductances", "film_flows", "DEFAULTS", "SOURCES"]
