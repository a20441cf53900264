"""Scoring any policy on a task: ``score_policy(policy_fn, task, contexts="heldout")``.

A policy is any callable ``policy(observation) -> action``: the observation is the context on
[−1, 1] exactly as the task's environment gives it (`Task.observation`), the action the design
on [−1, 1] per parameter (clipped, then mapped onto the bounds). At each context of the split (the
fixed held-out contexts by default, or ``"train"``, or a list of contexts) the policy's one design is
scored at ``fidelity`` (the task's default, ``tabular`` on steady tasks; ``"live"`` recomputes it):
its value, regret against the context's reference and normalised score (0 a uniform random design on
average, 1 the reference optimum).
"""
from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from frbenv.evaluation.tasks.problem import Task
from frbenv.model.errors import InputError

__all__ = ["score_policy"]


def score_policy(policy, task, *, contexts="heldout", fidelity: str | None = None) -> dict:
    """The policy's designs on ``task`` at ``contexts`` (module docstring).

    Parameters
    ----------
    policy : callable
        ``policy(observation) -> action``: the context on [−1, 1] in, the design on [−1, 1] out.
    task : Task or str
    contexts : "heldout", "train" or sequence of dict
        Where the policy answers; the task's fixed held-out contexts by default.
    fidelity : str, optional
        As `Task.objective`'s.

    Returns
    -------
    dict
        ``task``, ``fidelity``, ``contexts``, ``per_context`` (each: context, x, value, uncertainty,
        feasible, regret, normalised_score, cost_s, nominal_cost_s), ``mean_normalised_score``,
        ``median_regret``, ``mean_regret``, ``feasible_fraction``.

    Raises
    ------
    InputError
        A policy that is not callable, or an action that is not finite or of the wrong shape.

    Examples
    --------
    >>> r = score_policy(lambda obs: [-1.0, -1.0], "frbenv/Steady2D-v0")     # the corner design
    >>> round(r["mean_normalised_score"], 3), round(r["median_regret"], 6)
    (1.0, 0.0)
    """
    if not callable(policy):
        raise InputError(f"policy must be a callable observation -> action, got {type(policy).__name__}")
    task = task if isinstance(task, Task) else Task(task)
    if isinstance(contexts, str):
        split, ctxs = contexts, task.split(contexts)
    elif isinstance(contexts, Sequence) and contexts:
        split, ctxs = "given", tuple(dict(c) for c in contexts)
    else:
        raise InputError(f"contexts must be 'heldout', 'train' or a non-empty list of contexts, got {contexts!r:.80}")
    fid = task.resolve_fidelity(fidelity)
    d = len(task.names)
    rows = []
    for ctx in ctxs:
        t0 = time.perf_counter()
        a = np.asarray(policy(task.observation(ctx)), dtype=float).reshape(-1)
        if a.shape != (d,) or not np.all(np.isfinite(a)):
            raise InputError(f"the policy must return {d} finite numbers in [-1, 1] ({', '.join(task.names)}), "
                             f"got {a.tolist()!r:.80}")
        values = task.design_space.from_unit(a)
        r = task.objective([values[n] for n in task.names], fid, ctx)
        rows.append({"context": dict(ctx), "x": values, "value": r["value"], "uncertainty": r["uncertainty"],
                     "feasible": r["feasible"], "regret": task.regret(r["value"], ctx),
                     "normalised_score": task.normalised_score(r["value"], ctx),
                     "cost_s": time.perf_counter() - t0, "nominal_cost_s": r["nominal_cost_s"]})
    reg = np.array([r["regret"] for r in rows])
    return {"task": task.id, "fidelity": fid, "contexts": split, "per_context": rows,
            "mean_normalised_score": float(np.mean([r["normalised_score"] for r in rows])),
            "median_regret": float(np.median(reg)), "mean_regret": float(reg.mean()),
            "feasible_fraction": float(np.mean([r["feasible"] for r in rows]))}
