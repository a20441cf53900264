"""Registration of the frbenv environments with Gymnasium (idempotent, no plugin entry points).

``register_envs()`` imports ``gymnasium.envs.registration`` only; the environment modules are
loaded by ``gym.make`` through their entry-point strings, the vector environments
(frbenv.envs.vector) by ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``
through their ``vector_entry_point``.
"""
from __future__ import annotations

__all__ = ["ENV_IDS", "register_envs", "make_env"]

DESIGN_ID = "frbenv/ClearanceDesign-v0"
TUNING_ID = "frbenv/ClearanceTuning-v0"
ENV_IDS = (DESIGN_ID, TUNING_ID)
TUNING_MAX_EPISODE_STEPS = 20

_SPECS = {
    # one-shot: the env terminates itself after its step; no TimeLimit (it would also truncate)
    DESIGN_ID: {"entry_point": "frbenv.envs.design_env:ClearanceDesignEnv", "max_episode_steps": None,
                "vector_entry_point": "frbenv.envs.vector:ClearanceDesignVectorEnv"},
    TUNING_ID: {"entry_point": "frbenv.envs.tuning_env:ClearanceTuningEnv",
                "max_episode_steps": TUNING_MAX_EPISODE_STEPS,
                "vector_entry_point": "frbenv.envs.vector:ClearanceTuningVectorEnv"},
}


def register_envs() -> tuple[str, ...]:
    """Register ``frbenv/ClearanceDesign-v0`` and ``frbenv/ClearanceTuning-v0`` (once per process;
    later calls do nothing). Returns the ids."""
    from gymnasium.envs.registration import register, registry
    for env_id, spec in _SPECS.items():
        if env_id not in registry:
            register(id=env_id, nondeterministic=False, **spec)
    return ENV_IDS


def make_env(env_id: str = DESIGN_ID, **kwargs):
    """``gymnasium.make(env_id, **kwargs)`` after :func:`register_envs`.

    A module-level function, so ``functools.partial(make_env, env_id, **kwargs)`` is an env
    factory that worker processes (AsyncVectorEnv, SB3 SubprocVecEnv with forkserver or spawn)
    can unpickle and run without registering anything first.
    """
    import gymnasium as gym
    register_envs()
    return gym.make(env_id, **kwargs)
