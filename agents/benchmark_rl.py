"""The policy baselines of ``frb benchmark`` (agents.benchmark): SAC or PPO trained on a task's
environment at the tabular fidelity (a linear task's: its live linear screen), then scored.

Training: ``steps`` environment steps on ``FrbVecEnv(task_id, n_envs)`` (frbenv.envs.task_env, the
training contexts drawn by the seeded environments), the hyperparameters of the one-shot design
environment's entry of ``agents/hyperparams/<algo>.yml``, seed ``seed``. Each training step is one
evaluation of the task: its nominal cost is charged (the tabular step stands in for the live
evaluation). Scoring: the deterministic policy's one design at each context of the split, at the run's
``fidelity``; the trace of a context is the policy's value (at the training fidelity) during training
(regret against evaluations, the training steps shared by every context), at 12 checkpoints spaced
geometrically from 100 steps to the end.
"""
from __future__ import annotations

import numpy as np

__all__ = ["run_policy"]

#: environments stepped together during training
N_ENVS = 8
#: score checkpoints over the training: this many, geometrically spaced from ``FIRST_CHECKPOINT`` steps
CHECKPOINTS = 12
FIRST_CHECKPOINT = 100


def _scores(task, model, ctxs, fidelity) -> list[dict]:
    out = []
    for c in ctxs:
        a, _ = model.predict(task.observation(c), deterministic=True)
        values = task.design_space.from_unit(np.asarray(a, dtype=float).reshape(-1))
        r = task.objective([values[n] for n in task.names], fidelity, c)
        out.append({"x": [values[n] for n in task.names], "value": r["value"] if r["feasible"] else -2.0,
                    "feasible": r["feasible"]})
    return out


def _pretrain_env(task, n_envs: int, seed: int):
    """The linear design environment over the task's rotor, design space and context ranges (the same
    observations and actions as the task's environment)."""
    from stable_baselines3.common.vec_env import VecMonitor

    from frbenv.envs.registration import DESIGN_ID
    from frbenv.evaluation.tasks.specs import CONTEXT_RANGES, rotor

    from .vecenv import FrbVecEnv
    ctx = dict(CONTEXT_RANGES) if task.spec.contextual else dict(task.spec.contexts[0])
    env = VecMonitor(FrbVecEnv(DESIGN_ID, n_envs, fidelity="linear", design=rotor(task.spec.rotor),
                               design_space=task.design_space, context=ctx))
    env.seed(int(seed) + 50_000)
    return env


def run_policy(task, method: str, seed: int, steps: int, fidelity: str, ctxs, *,
               pretrain_linear_steps: int = 0) -> list[dict]:
    """Train ``method`` ("sac" or "ppo") for ``steps`` and score it at ``ctxs`` (module docstring): one
    row per context as agents.benchmark's searches give. ``pretrain_linear_steps`` > 0: first train
    that many steps on the linear screen of the same rotor, design space and context ranges (the
    linear design environment), then go on on the task with a fresh replay buffer; those steps are
    charged at the linear screen's nominal cost (3 ms) and are not in the trace's steps."""
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecMonitor

    from .train import META_KEYS, _algo_class, _policy_kwargs, _set_threads, hyperparams
    from .vecenv import FrbVecEnv
    train_fidelity = "tabular" if "tabular" in task.fidelities else task.spec.metric   # linear tasks: the screen
    _set_threads()
    set_random_seed(int(seed))
    hp = hyperparams(method, "design")
    venv = VecMonitor(FrbVecEnv(task.id, N_ENVS, fidelity=train_fidelity))
    venv.seed(int(seed))
    venv.action_space.seed(int(seed))
    ctor = {k: v for k, v in hp.items() if k not in META_KEYS}
    if method == "sac" and hp.get("target_entropy_per_action") is not None and "target_entropy" not in hp:
        ctor["target_entropy"] = float(hp["target_entropy_per_action"]) * len(task.names)
    pre = _pretrain_env(task, N_ENVS, seed) if pretrain_linear_steps else None
    model = _algo_class(method)(hp["policy"], pre if pre is not None else venv, seed=int(seed), device="cpu",
                                verbose=0, policy_kwargs=_policy_kwargs(hp.get("policy_kwargs")), **ctor)
    if pre is not None:
        model.learn(total_timesteps=int(pretrain_linear_steps))
        pre.close()
        model.set_env(venv)
        if hasattr(model, "replay_buffer"):
            model.replay_buffer.reset()          # the linear rewards are another objective's
    first = min(FIRST_CHECKPOINT, int(steps))
    marks = sorted({int(round(v)) for v in np.geomspace(first, int(steps), CHECKPOINTS)})
    history: list[tuple[int, list[dict]]] = []

    class Checkpoints(BaseCallback):
        def _on_step(self) -> bool:
            while marks and self.num_timesteps >= marks[0]:
                history.append((marks.pop(0), _scores(task, self.model, ctxs, train_fidelity)))
            return True

    model.learn(total_timesteps=int(steps), callback=Checkpoints(), reset_num_timesteps=True)
    venv.close()
    final = _scores(task, model, ctxs, fidelity)
    cost = task.nominal_cost_s(fidelity)
    from frbenv.evaluation.tasks.specs import LINEAR_NOMINAL_COST_S
    pre_cost = pretrain_linear_steps * LINEAR_NOMINAL_COST_S
    rows = []
    for k, c in enumerate(ctxs):
        value = final[k]["value"]
        rows.append({"context": dict(c), "x": final[k]["x"], "value": value,
                     "regret": task.reference(c)["value"] - value, "normalised_score": task.normalised_score(value, c),
                     "evaluations": int(steps), "nominal_cost_s": steps * cost + pre_cost, "wall_s": float("nan"),
                     "pretrain_linear_steps": int(pretrain_linear_steps),
                     "trace_steps": [m for m, _ in history], "trace_value": [h[k]["value"] for _, h in history],
                     "trace_nominal_cost_s": [m * cost + pre_cost for m, _ in history]})
    return rows
