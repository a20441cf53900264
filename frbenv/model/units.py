"""Unit conversions at the edges (SI inside)."""
import math

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
RAD_S_TO_HZ = 1.0 / (2.0 * math.pi)
CELSIUS_TO_KELVIN = 273.15
GRAVITY_M_S2 = 9.80665
