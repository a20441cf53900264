"""Bearing models: the short-bearing (Ocvirk) film, the finite-difference Reynolds film, the
floating ring's equilibrium and film coefficients.

The short-bearing kernels are re-exported here (``frbenv.films.short_bearing_force``).
"""
from frbenv.films.short import EPS_MAX, couette_torque, film_torques, short_bearing_force, short_bearing_force_jacobian

__all__ = ["EPS_MAX", "short_bearing_force", "short_bearing_force_jacobian", "film_torques", "couette_torque"]
