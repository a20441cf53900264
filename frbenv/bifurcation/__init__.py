"""Steady whirl of the nonlinear model and Hopf points of the linear screen.

``limit_cycle(design, speed_rpm)`` → `LimitCycle` (Newton shooting on the run-up model at
constant speed; the forced response with ``unbalance_scale``); ``hopf_points(design, lo, hi)`` →
list of `HopfPoint` (root-finding on the linear screen, criticality from the first Lyapunov
coefficient of the nonlinear vector field). Bifurcation diagrams: `frbenv.bifurcation.continuation`
(branches by pseudo-arclength continuation, `frbenv.bifurcation.arclength` and
`frbenv.bifurcation.rotor_branch`; events, `frbenv.bifurcation.events`; settled tori,
`frbenv.bifurcation.torus`).
"""
from frbenv.bifurcation.hopf import HopfPoint, hopf_points
from frbenv.bifurcation.limit_cycle import LimitCycle, limit_cycle

__all__ = ["HopfPoint", "LimitCycle", "hopf_points", "limit_cycle"]
