"""Vector versions of the clearance environments: N environments, one batched evaluation per step.

``gym.make_vec("frbenv/ClearanceDesign-v0", num_envs=N, vectorization_mode="vector_entry_point",
fidelity="linear")`` (and the same for ``ClearanceTuning-v0``) gives a
`ClearanceDesignVectorEnv` / `ClearanceTuningVectorEnv`. They hold N single
environments (the classes of `frbenv.envs.design_env`, `frbenv.envs.tuning_env`) sharing
one `Objective` (its caches and store), and evaluate the N
actions of a step with one `Objective.evaluate_batch` call (frbenv.evaluation.batch).

Semantics (Gymnasium 1.x vector API): observations, rewards, terminations, truncations are
arrays of N; ``infos`` in Gymnasium's vector layout (each key with its ``_key`` mask).
``reset(seed=s)`` seeds environment i with ``s + i`` (a list gives one seed each), as
``SyncVectorEnv`` does, so environment i behaves exactly as ``gym.make(id, ...)`` reset with
seed ``s + i``. Autoreset (``autoreset_mode``, also ``metadata["autoreset_mode"]``): ``NEXT_STEP``
(the default) resets an environment on the step after its episode ended (its action ignored,
reward 0, no termination) and returns the reset observation and info; ``SAME_STEP`` resets it in
the step that ended the episode and returns the reset observation, the final observation and info
in ``infos["final_obs"]``, ``infos["final_info"]`` (as Gymnasium's SyncVectorEnv): for the one-step
design environment every transition is then a real one, with no filler steps. Episodes of the tuning environment are truncated
after ``max_episode_steps`` (default 20, as ``TimeLimit`` does for the single one).

Bad actions raise before any environment's state changes (the whole batch is refused and can
be stepped again with good actions): a batch not of shape (N, d) exactly ``ValueError``, one not
of real numbers (bool, complex, strings, objects) ``TypeError``, both naming the shape; NaN/±inf
``ValueError`` naming the environment index. ``render`` is not supported.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from frbenv.envs.checks import check_action
from frbenv.envs.design_env import ClearanceDesignEnv
from frbenv.envs.registration import TUNING_MAX_EPISODE_STEPS
from frbenv.envs.tuning_env import ClearanceTuningEnv

__all__ = ["ClearanceDesignVectorEnv", "ClearanceTuningVectorEnv"]


class _ClearanceVectorEnv(VectorEnv):
    """N single clearance environments sharing one Objective; one batched evaluation per step."""

    single_cls: type = ClearanceDesignEnv
    default_max_episode_steps: int | None = None
    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, *, max_episode_steps: int | None = None,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP, **kwargs):
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be {AutoresetMode.NEXT_STEP.value!r} or "
                             f"{AutoresetMode.SAME_STEP.value!r}, got {autoreset_mode!r}") from None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be {AutoresetMode.NEXT_STEP.value!r} or "
                             f"{AutoresetMode.SAME_STEP.value!r}, got {autoreset_mode!r}")
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is None:
            max_episode_steps = self.default_max_episode_steps
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool)
                                              or not isinstance(max_episode_steps, (int, np.integer))
                                              or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be None or an integer >= 1, got {max_episode_steps!r}")
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector environments do not render; make single environments with render_mode")
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        first = self.single_cls(**kwargs)
        rest = {**kwargs, "store": None, "warm_up": False}
        self.envs = [first]
        for _ in range(self.num_envs - 1):
            env = self.single_cls(**rest)
            env.objective.close()
            env.objective = first.objective          # one Objective: caches, store, stats
            self.envs.append(env)
        self.objective = first.objective
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_names = first.observation_names
        self.render_mode = None
        self._elapsed = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape, dtype=np.float32)
        self._started = False

    # ------------------------------------------------------------------ the two primitives
    def reset_env(self, i: int, *, seed: int | None = None, options: dict | None = None) -> tuple:
        """Reset environment ``i``: (observation, info)."""
        obs, info = self.envs[i].reset(seed=seed, options=options)
        self._elapsed[i] = 0
        self._autoreset[i] = False
        self._obs[i] = obs
        return obs, info

    def step_envs(self, actions, indices: Sequence[int]) -> dict[int, tuple]:
        """Step the environments ``indices`` with their rows of ``actions`` ((N, d)) in one
        batched evaluation: {i: (observation, reward, terminated, truncated, info)}. Every
        action is checked before any state changes (module docstring)."""
        pending = {}
        for i in indices:
            try:
                pending[i] = self.envs[i]._begin_step(actions[i])
            except (TypeError, ValueError) as exc:
                raise type(exc)(f"actions[{i}] (environment {i} of {self.num_envs}): {exc}") from None
        if not pending:
            return {}
        requests = [self.envs[i]._request(p) for i, p in pending.items()]
        need_linear = any(r[2] for r in requests)
        evs = self.objective.evaluate_batch([r[0] for r in requests], [r[1] for r in requests],
                                            need_linear=need_linear)
        out = {}
        for (i, p), ev in zip(pending.items(), evs):
            obs, reward, terminated, truncated, info = self.envs[i]._finish_step(p, ev)
            self._elapsed[i] += 1
            if self.max_episode_steps is not None and self._elapsed[i] >= self.max_episode_steps:
                truncated = True
            self._obs[i] = obs
            out[i] = (obs, reward, bool(terminated), bool(truncated), info)
        return out

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict | None = None):
        """Reset all environments (or those of ``options["reset_mask"]``); seeds as in SyncVectorEnv."""
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be None, an int or a list of {self.num_envs} seeds, got {seed!r}")
        mask = np.ones(self.num_envs, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            options = dict(options)
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({self.num_envs},) "
                                 f"with at least one True, got {mask!r}")
            if not self._started and not mask.all():
                raise RuntimeError("the first reset() must reset every environment")
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask):
            _, info = self.reset_env(int(i), seed=seeds[i], options=options)
            infos = self._add_info(infos, info, int(i))
        self._started = True
        return self._obs.copy(), infos

    def _check_actions(self, actions) -> np.ndarray:
        """The batch as an (N, d) float array: its shape and dtype checked here, each row's
        entries by its environment (naming its index)."""
        shape = (self.num_envs,) + self.single_action_space.shape
        return check_action(actions, shape, "actions (one row per environment)", finite=False)

    def step(self, actions):
        """One step of every environment; with NEXT_STEP those whose episode ended at the last step are
        reset instead, with SAME_STEP those whose episode ends now are reset at once (module docstring)."""
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = self._check_actions(actions)
        stepped = self.step_envs(a, [i for i in range(self.num_envs) if not self._autoreset[i]])
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        terminations = np.zeros(self.num_envs, dtype=np.bool_)
        truncations = np.zeros(self.num_envs, dtype=np.bool_)
        infos: dict[str, Any] = {}
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        for i in range(self.num_envs):
            if i in stepped:
                obs, rewards[i], terminations[i], truncations[i], info = stepped[i]
                if same_step and (terminations[i] or truncations[i]):
                    infos = self._add_info(infos, {"final_obs": obs, "final_info": info}, i)
                    _, info = self.reset_env(i)
            else:
                _, info = self.reset_env(i)
            infos = self._add_info(infos, info, i)
        self._autoreset = (terminations | truncations) if not same_step else np.zeros(self.num_envs, np.bool_)
        return self._obs.copy(), rewards, terminations, truncations, infos

    def close_extras(self, **kwargs):
        for env in self.envs:
            env.close()


class ClearanceDesignVectorEnv(_ClearanceVectorEnv):
    """N `ClearanceDesignEnv` in one batch (module docstring).

    Parameters
    ----------
    num_envs : int
        N.
    max_episode_steps : int, optional
        Default None: the episode is one step.
    autoreset_mode : gymnasium AutoresetMode
        ``NEXT_STEP`` (default) or ``SAME_STEP``.
    **kwargs
        Those of the single environment (its ``## Arguments`` table; ``render_mode`` excepted).
    """

    single_cls = ClearanceDesignEnv


class ClearanceTuningVectorEnv(_ClearanceVectorEnv):
    """N `ClearanceTuningEnv` in one batch (module docstring).

    Parameters
    ----------
    num_envs : int
        N.
    max_episode_steps : int, optional
        Default 20, as the registered single environment.
    autoreset_mode : gymnasium AutoresetMode
        ``NEXT_STEP`` (default) or ``SAME_STEP``.
    **kwargs
        Those of the single environment (its ``## Arguments`` table; ``render_mode`` excepted).
    """

    single_cls = ClearanceTuningEnv
    default_max_episode_steps = TUNING_MAX_EPISODE_STEPS

