"""Bounded-work limits of a design: the one definition the ``frb`` commands (frbenv.cli.common,
which lets ``--force`` lift them) and the environments' contexts (frbenv.envs.checks) share."""
from __future__ import annotations

from frbenv.model.design import Design

__all__ = ["MAX_SPEED_RPM", "SPEED_LIMIT_MULTIPLE", "speed_limit_rpm", "speed_limit_text"]

#: Largest speed run without ``--force``, rpm, whatever the design.
MAX_SPEED_RPM = 500_000.0
#: Largest speed as a multiple of the design's ``max_speed_rpm``.
SPEED_LIMIT_MULTIPLE = 3.0


def speed_limit_rpm(design: Design) -> float:
    """min(3 x the design's max_speed_rpm, 500 krpm): the highest speed worth running."""
    return min(SPEED_LIMIT_MULTIPLE * design.max_speed_rpm, MAX_SPEED_RPM)


def speed_limit_text(design: Design) -> str:
    """The limit and where it comes from, for messages."""
    return (f"{speed_limit_rpm(design):g} rpm ({SPEED_LIMIT_MULTIPLE:g} x the design's max_speed_rpm "
            f"{design.max_speed_rpm:g}, at most {MAX_SPEED_RPM:g})")
