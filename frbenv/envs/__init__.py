"""Gymnasium environments over floating ring bearing designs.

* ``frbenv/ClearanceDesign-v0`` (`ClearanceDesignEnv`): one-shot contextual design.
* ``frbenv/ClearanceTuning-v0`` (`ClearanceTuningEnv`): iterative tuning, 20 steps.
* the benchmark tasks ``frbenv/Steady2D-v0``, ``frbenv/SteadyContextual-v0``, ... (`TASK_IDS`,
  `frbenv.envs.task_env.TaskDesignEnv`; docs/tasks.md).

Importing this package registers the ids with Gymnasium (idempotent; the one side effect of
this package, which only imports ``gymnasium.envs.registration``); the environment classes load
on first use. Worker processes can make them with ``gym.make("frbenv.envs:frbenv/ClearanceDesign-v0")``
(Gymnasium imports the module before the id) or ``functools.partial(frbenv.envs.make_env, id, ...)``.
The objective without Gymnasium is `frbenv.evaluation.objective.Objective`.
"""
from frbenv.envs.registration import ENV_IDS, TASK_IDS, make_env, register_envs

__all__ = ["ENV_IDS", "TASK_IDS", "ClearanceDesignEnv", "ClearanceTuningEnv", "make_env", "register_envs"]

register_envs()


def __getattr__(name):
    if name == "ClearanceDesignEnv":
        from frbenv.envs.design_env import ClearanceDesignEnv
        return ClearanceDesignEnv
    if name == "ClearanceTuningEnv":
        from frbenv.envs.tuning_env import ClearanceTuningEnv
        return ClearanceTuningEnv
    raise AttributeError(f"module 'frbenv.envs' has no attribute {name!r}")
