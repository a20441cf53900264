"""Bearing models: the short-bearing (Ocvirk) film, the finite-difference Reynolds film, the
floating ring's equilibrium and film coefficients.

Modules: ``short`` (π-film kernels) and ``short_ring`` (its closed-form equilibria); ``fdm`` (the
finite-difference solver, kernels in ``fdm_*kernels``/``fdm_layout``) and ``fdm_ring`` (its
equilibria); ``state`` (the shared result types); ``registry`` (film models by name) and ``ring``
(``ring_equilibrium`` / ``film_equilibrium`` for either model). The two models import nothing of
each other.

The short-bearing kernels are re-exported here (``frbenv.films.short_bearing_force``).
"""
from frbenv.films.short import EPS_MAX, couette_torque, film_torques, short_bearing_force, short_bearing_force_jacobian

__all__ = ["EPS_MAX", "short_bearing_force", "short_bearing_force_jacobian", "film_torques", "couette_torque"]
