"""Surrogate pre-training: train on the surrogate fidelity, fine-tune on the linear one, and count
the linear evaluations each route needs to reach a given regret (one-shot design env).

`RegretTracker` (an SB3 callback) measures the deterministic policy's median regret on fixed
contexts every ``every`` steps against precomputed dense optima, on its own linear objective (those
evaluations are measurement, not training, and are not counted). On the design env one training
step is one reward evaluation, so at the linear fidelity the step count is the linear-evaluation
count; the pre-trained route is charged the surrogate's training map as well.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

__all__ = ["Curve", "RegretTracker", "evaluations_to_reach", "policy_regret", "sample_efficiency"]


def policy_regret(agent_or_model, env, ctxs: Sequence[Mapping], optimum_values: Sequence[float]) -> np.ndarray:
    """Regret of a deterministic one-shot policy at each context.

    Parameters
    ----------
    agent_or_model : Agent or SB3 model
        An `agents.train.Agent`, or an SB3 model (no observation normalisation).
    env : gymnasium.Env
        A linear design environment.
    ctxs : sequence of mapping
        Contexts, set through ``reset(options={"context": ...})``.
    optimum_values : sequence of float
        The optimum at each context.

    Returns
    -------
    ndarray
        Optimum − reward per context.
    """
    out = []
    for i, (c, opt) in enumerate(zip(ctxs, optimum_values)):
        obs, _ = env.reset(seed=i, options={"context": dict(c)})
        if hasattr(agent_or_model, "act"):
            a = agent_or_model.act(obs)
        else:
            a, _ = agent_or_model.predict(obs, deterministic=True)
        _, r, _, _, _ = env.step(a)
        out.append(float(opt) - float(r))
    return np.asarray(out)


@dataclass
class Curve:
    """Median regret at the checkpoints of one training run.

    Attributes
    ----------
    label : str
    steps : list of int
        Training steps so far.
    evaluations : list of int
        Linear evaluations charged so far.
    median, q1, q3 : list of float
        Regret over the held-out contexts.
    """

    label: str
    steps: list = field(default_factory=list)
    evaluations: list = field(default_factory=list)
    median: list = field(default_factory=list)
    q1: list = field(default_factory=list)
    q3: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)


def RegretTracker(curve: Curve, env, ctxs, optimum_values, every: int, offset_evaluations: int = 0,
                  linear_training: bool = True):
    """SB3 callback recording ``curve`` at the start and every ``every`` steps (and at the end).

    Parameters
    ----------
    curve : Curve
        Appended to.
    env : gymnasium.Env
        The linear design environment the regret is measured on (`policy_regret`).
    ctxs, optimum_values : sequence
        Contexts and their optima.
    every : int
        Training steps between checkpoints.
    offset_evaluations : int
        Linear evaluations charged before this run (e.g. a surrogate's map).
    linear_training : bool
        The run trains on the linear fidelity (its steps are charged as evaluations).

    Returns
    -------
    stable_baselines3 BaseCallback
    """
    from stable_baselines3.common.callbacks import BaseCallback

    class Tracker(BaseCallback):
        def _record(self):
            r = policy_regret(self.model, env, ctxs, optimum_values)
            n = self.num_timesteps
            curve.steps.append(int(n))
            curve.evaluations.append(int(offset_evaluations + (n if linear_training else 0)))
            q1, med, q3 = np.percentile(r, [25, 50, 75])
            curve.median.append(float(med))
            curve.q1.append(float(q1))
            curve.q3.append(float(q3))

        def _on_training_start(self):
            self._record()

        def _on_step(self) -> bool:
            if self.num_timesteps % every == 0:
                self._record()
            return True

        def _on_training_end(self):
            if not curve.steps or curve.steps[-1] != self.num_timesteps:
                self._record()
    return Tracker()


def evaluations_to_reach(curve: Curve, target: float) -> int | None:
    """Linear evaluations at the first checkpoint whose median regret is ≤ ``target``.

    Parameters
    ----------
    curve : Curve
    target : float
        Median regret.

    Returns
    -------
    int or None
        None: never reached.
    """
    for e, m in zip(curve.evaluations, curve.median):
        if m <= target:
            return int(e)
    return None


def sample_efficiency(env_kwargs: Mapping | None, ctxs: Sequence[Mapping], optimum_values: Sequence[float], *,
                      out: str | Path, algo: str = "sac", linear_steps: int = 3000, surrogate_steps: int = 3000,
                      finetune_steps: int = 2000, every: int = 250, seed: int = 0, surrogate=None,
                      targets: Sequence[float] = (0.1, 0.05, 0.02), linear_run=None,
                      progress: bool = False) -> dict:
    """Linear-only training vs surrogate pre-training + linear fine-tuning, same seed.

    Parameters
    ----------
    env_kwargs : mapping or None
        The design environment's arguments.
    ctxs, optimum_values : sequence
        Held-out contexts and their optima.
    out : str or Path
        Directory of the runs.
    algo : {"sac", "ppo"}
    linear_steps, surrogate_steps, finetune_steps : int
        Training steps of the linear-only route, the pre-training and the fine-tuning.
    every : int
        Steps between regret checkpoints.
    seed : int
    surrogate : optional
        The pre-training surrogate (default: `agents.train.fit_default_surrogate`).
    targets : sequence of float
        Median regrets to reach.
    linear_run : (TrainResult, Curve), optional
        An already recorded linear-only route (the benchmark reuses its one-shot policy's run).
    progress : bool

    Returns
    -------
    dict
        Both curves, the regret the linear-only route ends at, the evaluations each route needs
        to reach it and ``targets``, and the gain (linear-only evaluations / pre-trained
        evaluations, charged the surrogate's map).
    """
    from .train import fit_default_surrogate, train
    import frbenv.envs as fe
    out = Path(out)
    kw = dict(env_kwargs or {})
    env = fe.make_env("frbenv/ClearanceDesign-v0", fidelity="linear", **kw)
    if linear_run is None:
        lin_curve = Curve("linear only")
        lin = train(algo, "design", "linear", timesteps=linear_steps, seed=seed, out=out / "linear_only", env_kwargs=kw,
                    eval_freq=linear_steps, n_eval_episodes=5, progress=progress,
                    callback=RegretTracker(lin_curve, env, ctxs, optimum_values, every))
    else:
        lin, lin_curve = linear_run
    fit_points = 0
    if surrogate is None:
        surrogate, fit_points = fit_default_surrogate(kw, seed=seed)
    pre_curve = Curve("surrogate steps (no linear evaluations)")
    pre = train(algo, "design", "surrogate", timesteps=surrogate_steps, seed=seed, out=out / "surrogate", env_kwargs=kw,
                surrogate=surrogate, eval_freq=surrogate_steps, n_eval_episodes=5, progress=progress,
                callback=RegretTracker(pre_curve, env, ctxs, optimum_values, every, fit_points, linear_training=False))
    ft_curve = Curve("surrogate pre-trained, linear fine-tuning")
    ft = train(algo, "design", "linear", timesteps=finetune_steps, seed=seed, out=out / "finetuned", env_kwargs=kw,
               init_model=pre.model_path, eval_freq=finetune_steps, n_eval_episodes=5, progress=progress,
               callback=RegretTracker(ft_curve, env, ctxs, optimum_values, every, fit_points))
    env.close()
    final = lin_curve.median[-1]
    levels = {"linear-only final": final, **{f"{t:g}": t for t in targets}}
    reach = {}
    for name, t in levels.items():
        n_lin = evaluations_to_reach(lin_curve, t)
        n_pre = evaluations_to_reach(ft_curve, t)
        reach[name] = {"target": t, "linear_only": n_lin, "pretrained": n_pre,
                       "gain": (n_lin / n_pre) if n_lin is not None and n_pre else None}
    return {"linear_only": lin_curve.as_dict(), "surrogate_phase": pre_curve.as_dict(), "finetune": ft_curve.as_dict(),
            "surrogate_fit_evaluations": int(fit_points), "zero_shot_regret": pre_curve.median[-1],
            "linear_only_final_regret": final, "reach": reach,
            "wall_s": {"linear_only": lin.wall_s, "surrogate": pre.wall_s, "finetune": ft.wall_s},
            "steps": {"linear_only": lin.timesteps, "surrogate": surrogate_steps, "finetune": finetune_steps}}
