"""Design agents for frbenv: stable-baselines3 policies (SAC, PPO) and per-context search baselines.

* `agents.train` — ``train(algo, env, fidelity, ...)`` with RL-Zoo-style YAML hyperparameters
  (``agents/hyperparams/*.yml``), EvalCallback best-model saving, VecNormalize, seeds; ``load_agent``.
* `agents.evaluate` — regret of a saved policy against the per-context dense optimum.
* `agents.pretrain` — surrogate pre-training + linear fine-tuning vs linear-only training.
* `agents.search` — per-context BO, random and grid search, dense-grid optimum.
* `agents.cli` — ``frb train`` and ``frb evaluate``.

Importing ``agents`` imports nothing heavy (torch and stable-baselines3 load inside the functions).
"""

__all__: list[str] = []     # use the submodules: agents.train, agents.evaluate, agents.search, ...
