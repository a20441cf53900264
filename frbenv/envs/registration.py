"""Registration of the frbenv environments with Gymnasium (idempotent, no plugin entry points):
the two clearance environments and the benchmark tasks (`TASK_IDS`, frbenv.envs.task_env).

``register_envs()`` imports ``gymnasium.envs.registration`` only; the environment modules are
loaded by ``gym.make`` through their entry-point strings, the vector environments
(frbenv.envs.vector) by ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``
through their ``vector_entry_point``.
"""
from __future__ import annotations

__all__ = ["ENV_IDS", "TASK_IDS", "register_envs", "make_env"]

DESIGN_ID = "frbenv/ClearanceDesign-v0"
TUNING_ID = "frbenv/ClearanceTuning-v0"
ENV_IDS = (DESIGN_ID, TUNING_ID)
TUNING_MAX_EPISODE_STEPS = 20
#: the benchmark tasks' ids (frbenv.evaluation.tasks.TASKS; listed here so that registering loads nothing)
TASK_IDS = ("frbenv/Linear2D-v0", "frbenv/Linear4DContextual-v0", "frbenv/Steady2D-v0", "frbenv/SteadyContextual-v0",
            "frbenv/MultiFidelity2D-v0", "frbenv/Steady2DHeavyWheels-v0", "frbenv/Steady2DSAE30-v0")

_SPECS = {
    # one-shot: the env terminates itself after its step; no TimeLimit (it would also truncate)
    DESIGN_ID: {"entry_point": "frbenv.envs.design_env:ClearanceDesignEnv", "max_episode_steps": None,
                "vector_entry_point": "frbenv.envs.vector:ClearanceDesignVectorEnv"},
    TUNING_ID: {"entry_point": "frbenv.envs.tuning_env:ClearanceTuningEnv",
                "max_episode_steps": TUNING_MAX_EPISODE_STEPS,
                "vector_entry_point": "frbenv.envs.vector:ClearanceTuningVectorEnv"},
    **{task_id: {"entry_point": "frbenv.envs.task_env:TaskDesignEnv", "max_episode_steps": None,
                 "vector_entry_point": "frbenv.envs.task_env:TaskDesignVectorEnv", "kwargs": {"task": task_id}}
       for task_id in TASK_IDS},
}


def register_envs() -> tuple[str, ...]:
    """Register ``frbenv/ClearanceDesign-v0``, ``frbenv/ClearanceTuning-v0`` and the benchmark tasks.

    Once per process; later calls do nothing (``import frbenv`` calls it).

    Returns
    -------
    tuple of str
        The two environments' ids (`ENV_IDS`; the tasks' are `TASK_IDS`).

    Examples
    --------
    >>> register_envs()
    ('frbenv/ClearanceDesign-v0', 'frbenv/ClearanceTuning-v0')
    """
    from gymnasium.envs.registration import register, registry
    for env_id, spec in _SPECS.items():
        if env_id not in registry:
            register(id=env_id, nondeterministic=False, **spec)
    return ENV_IDS


def make_env(env_id: str = DESIGN_ID, **kwargs):
    """``gymnasium.make(env_id, **kwargs)`` after `register_envs`.

    A module-level function, so ``functools.partial(make_env, env_id, **kwargs)`` is an env
    factory that worker processes (AsyncVectorEnv, SB3 SubprocVecEnv with forkserver or spawn)
    can unpickle and run without registering anything first.

    Parameters
    ----------
    env_id : str
        ``frbenv/ClearanceDesign-v0``, ``frbenv/ClearanceTuning-v0`` or a benchmark task's id.
    **kwargs
        The environment's arguments (its page's Arguments table).

    Returns
    -------
    gymnasium.Env
        Wrapped as ``gymnasium.make`` wraps it (``env.unwrapped`` is the frbenv class).

    Examples
    --------
    >>> env = make_env("frbenv/ClearanceDesign-v0")          # the linear screen at the top speed
    >>> obs, info = env.reset(seed=0)                         # a context: oil inlet, speed, unbalance
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.high)
    >>> round(float(reward), 2), terminated, truncated       # min log dec of the largest clearances
    (-1.66, True, False)
    """
    import gymnasium as gym
    register_envs()
    return gym.make(env_id, **kwargs)
