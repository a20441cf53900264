"""A task's live objective: the environments' `frbenv.evaluation.objective.Objective` made
with the task's rotor, design space and metric settings (one definition of each metric), its reference
grid, and the store key of each grid point (what the reference tables are keyed by)."""
from __future__ import annotations

from typing import Mapping

import numpy as np

from frbenv.evaluation.objective import Objective
from frbenv.evaluation.spaces import Box, design_space
from frbenv.evaluation.tasks.specs import TaskSpec, rotor

__all__ = ["grid_axes", "live_objective", "point_key", "task_space"]


def task_space(spec: TaskSpec) -> Box:
    """The task's design space as a `frbenv.evaluation.spaces.Box`."""
    return design_space({name: (lo, hi) for name, lo, hi in spec.design_space})


def live_objective(spec: TaskSpec, fidelity: str | None = None, *, store=None, cache_size: int = 4096) -> Objective:
    """The Objective of ``spec`` at ``fidelity`` ("linear" or "steady"; default the task's metric): the
    task's rotor and design space, the steady settings of the task (``spec.steady``)."""
    fidelity = spec.metric if fidelity is None else fidelity
    if fidelity not in ("linear", "steady"):
        raise ValueError(f"a task's live fidelity is 'linear' or 'steady', got {fidelity!r}")
    kw = {"steady": dict(spec.steady)} if fidelity == "steady" else {}
    return Objective(rotor(spec.rotor), task_space(spec), fidelity=fidelity, store=store, cache_size=cache_size, **kw)


def grid_axes(spec: TaskSpec) -> list[np.ndarray]:
    """The reference grid's axes: ``spec.table_grid`` points from low to high on each design axis."""
    return [np.linspace(lo, hi, spec.table_grid) for _, lo, hi in spec.design_space]


def point_key(objective: Objective, values: Mapping[str, float], context: Mapping[str, float]) -> tuple:
    """The store key triple of the task metric's unit evaluation of ``values`` at ``context``: the
    steady point's (Objective.steady_request), or the linear point's at the top speed. The objective
    must have a store (the keys are only built then)."""
    if objective.store is None:
        raise ValueError("point_key needs an objective made with a store")
    full = objective.full_values(values, context)
    if objective.fidelity == "steady":
        return objective.steady_request(full, float(context["speed_rpm"]), objective.steady.scale(context))[2]
    from frbenv.linear.system import LinearModel
    from frbenv.model.identity import linear_point_spec
    return linear_point_spec(objective.design, full, float(context["speed_rpm"]), band_hz=objective.band_hz,
                             model=LinearModel(pressure_torque=objective.pressure_torque))
