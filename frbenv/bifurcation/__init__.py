"""Steady whirl of the nonlinear model and Hopf points of the linear screen.

``limit_cycle(design, speed_rpm)`` → :class:`LimitCycle` (Newton shooting on the run-up model at
constant speed; the forced response with ``unbalance_scale``); ``hopf_points(design, lo, hi)`` →
list of :class:`HopfPoint` (root-finding on the linear screen, criticality from the first Lyapunov
coefficient of the nonlinear vector field). Bifurcation diagrams: :mod:`frbenv.bifurcation.continuation`
(branches by pseudo-arclength continuation, :mod:`frbenv.bifurcation.arclength` and
:mod:`frbenv.bifurcation.rotor_branch`; events, :mod:`frbenv.bifurcation.events`; settled tori,
:mod:`frbenv.bifurcation.torus`).
"""
from frbenv.bifurcation.hopf import HopfPoint, hopf_points
from frbenv.bifurcation.limit_cycle import LimitCycle, limit_cycle

__all__ = ["HopfPoint", "LimitCycle", "hopf_points", "limit_cycle"]
