"""A stable-baselines3 ``VecEnv`` over the batched frbenv environments (frbenv.envs.vector).

``FrbVecEnv("frbenv/ClearanceDesign-v0", num_envs=8, fidelity="linear")`` (or a benchmark task's id,
``FrbVecEnv("frbenv/SteadyContextual-v0", num_envs=8)``) evaluates the N actions
of a step with one ``Objective.evaluate_batch`` call, like the Gymnasium vector environment it
wraps, so ``SAC("MlpPolicy", FrbVecEnv(...))`` trains on it directly. SB3's conventions apply:
an environment whose episode ends is reset in the same step, its last observation in
``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]`` set for a truncation;
``seed()`` / ``set_options()`` apply at the next ``reset()``. Bad actions raise as in
frbenv.envs.vector (the batch is refused before any state change).
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from frbenv.envs.registration import DESIGN_ID, TUNING_ID

__all__ = ["FrbVecEnv"]


def _vector_env(env_id: str, num_envs: int, **kwargs):
    from frbenv.envs.registration import TASK_IDS
    from frbenv.envs.vector import ClearanceDesignVectorEnv, ClearanceTuningVectorEnv
    if env_id in TASK_IDS:                      # a benchmark task (frbenv.envs.task_env)
        from frbenv.envs.task_env import TaskDesignVectorEnv
        return TaskDesignVectorEnv(num_envs, task=env_id, **kwargs)
    classes = {DESIGN_ID: ClearanceDesignVectorEnv, TUNING_ID: ClearanceTuningVectorEnv}
    if env_id not in classes:
        raise ValueError(f"env_id must be one of {sorted(classes) + list(TASK_IDS)}, got {env_id!r}")
    return classes[env_id](num_envs, **kwargs)


class FrbVecEnv(VecEnv):
    """SB3 VecEnv of ``num_envs`` frbenv environments ``env_id``, evaluated in one batch a step.

    Parameters
    ----------
    env_id : str
        ``frbenv/ClearanceDesign-v0``, ``frbenv/ClearanceTuning-v0`` or a task's id.
    num_envs : int
    **kwargs
        Those of ``gym.make_vec(env_id, ...)``, e.g. ``fidelity``, ``store``, ``max_episode_steps``.
    """

    def __init__(self, env_id: str = DESIGN_ID, num_envs: int = 1, **kwargs):
        self.venv = _vector_env(env_id, num_envs, **kwargs)
        self.envs = self.venv.envs
        super().__init__(self.venv.num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        for i in range(self.num_envs):
            options = self._options[i] or None
            _, self.reset_infos[i] = self.venv.reset_env(i, seed=self._seeds[i], options=options)
        self.venv._started = True
        self._reset_seeds()
        self._reset_options()
        return self.venv._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = self.venv._check_actions(np.asarray(actions).reshape(
            (self.num_envs,) + self.action_space.shape))

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        actions, self._actions = self._actions, None
        stepped = self.venv.step_envs(actions, range(self.num_envs))
        obs = np.zeros_like(self.venv._obs)
        rewards = np.zeros(self.num_envs, dtype=np.float32)
        dones = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict] = []
        for i in range(self.num_envs):
            o, r, terminated, truncated, info = stepped[i]
            info = dict(info)
            rewards[i], dones[i] = r, terminated or truncated
            info["TimeLimit.truncated"] = bool(truncated and not terminated)
            if dones[i]:
                info["terminal_observation"] = np.asarray(o).copy()
                o, self.reset_infos[i] = self.venv.reset_env(i)
            obs[i] = o
            infos.append(info)
        return obs, rewards, dones, infos

    def close(self) -> None:
        self.venv.close()

    def _targets(self, indices) -> list:
        return [self.envs[i] for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(env, attr_name) for env in self._targets(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        for env in self._targets(indices):
            setattr(env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        return [getattr(env, method_name)(*method_args, **method_kwargs) for env in self._targets(indices)]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._targets(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]
