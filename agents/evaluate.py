"""Evaluation of trained policies: regret against the per-context dense optimum, reward statistics.

Held-out contexts are drawn by the environment itself (``reset(seed=context_seed + i)``), with a
seed base (default 123_456) that training never uses (training envs are seeded from ``seed``,
evaluation envs from ``seed + 10_000``; contexts are continuous, so no context repeats).
The regret of a design at a context is ``optimum − reward`` on the regret's objective: the
*linear* one (the truth of a linear- or surrogate-trained policy), with the optimum from
`agents.search.dense_optimum` (21 × 21 grid plus L-BFGS-B polish by default), or, for a
policy trained at the steady fidelity (``regret="steady"``, its default), the steady
nonlinear reward (`frbenv.evaluation.steady`, the training's steady settings) with the
optimum of a 7 × 7 grid evaluated in one batch (`agents.search.grid_optimum`).

* Design env: one action per context (one linear evaluation).
* Tuning env: one episode of ``max_episode_steps`` moves (each one evaluation, plus the start
  design's linear features at reset); regret of the final and of the best design of the episode.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Mapping, Sequence

import numpy as np

__all__ = ["CONTEXT_SEED", "EvaluationReport", "PolicyFunction", "contexts", "evaluate", "optima", "optimum_grid",
           "regret_stats", "score"]

CONTEXT_SEED = 123_456


def contexts(env_kwargs: Mapping | None, n: int, seed: int = CONTEXT_SEED, env: str = "design") -> list[dict]:
    """``n`` operating contexts as the environment draws them (``reset(seed=seed + i)``).

    Parameters
    ----------
    env_kwargs : mapping or None
        The environment's arguments.
    n : int
    seed : int
    env : {"design", "tuning"}

    Returns
    -------
    list of dict
        ``{"inlet_temperature_c": °C, "speed_rpm": rpm, "unbalance_scale": ...}`` each.
    """
    from .train import env_id
    import frbenv.envs as fe
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"contexts must be an integer >= 1, got {n!r}")
    kw = {k: v for k, v in dict(env_kwargs or {}).items() if k not in ("surrogate", "fidelity")}
    e = fe.make_env(env_id(env), fidelity="linear", warm_up=False, **kw)
    out = []
    for i in range(int(n)):
        _, info = e.reset(seed=int(seed) + i)
        out.append(dict(info["context"]))
    e.close()
    return out


def optima(env_kwargs: Mapping | None, ctxs: Sequence[Mapping], *, grid: int = 21, polish: bool = True,
           progress: bool = False, fidelity: str = "linear") -> list:
    """The reference optimum at each context.

    Parameters
    ----------
    env_kwargs : mapping or None
        The environment's arguments (``surrogate`` and ``fidelity`` are ignored).
    ctxs : sequence of mapping
        Contexts (`contexts`).
    grid : int
        Points per axis.
    polish : bool
        Linear only: polish off the grid.
    progress : bool
        A progress bar.
    fidelity : {"linear", "steady"}
        `agents.search.dense_optimum` of the linear objective, or `agents.search.grid_optimum`
        of the steady nonlinear one.

    Returns
    -------
    list of SearchResult
        One per context.

    Raises
    ------
    ValueError
        Another fidelity.
    """
    from .search import ContextProblem, dense_optimum, grid_optimum
    if fidelity not in ("linear", "steady"):
        raise ValueError(f"optima: fidelity must be 'linear' or 'steady', got {fidelity!r}")
    kw = {k: v for k, v in dict(env_kwargs or {}).items() if k not in ("surrogate", "fidelity")}
    base = ContextProblem.from_env_kwargs(ctxs[0], {**kw, "fidelity": fidelity})
    it = ctxs
    if progress:
        from tqdm.auto import tqdm
        it = tqdm(ctxs, desc="dense optimum" if fidelity == "linear" else f"{fidelity} grid optimum", unit="context")
    if fidelity == "linear":
        return [dense_optimum(ContextProblem(base.objective, dict(c)), grid=grid, polish=polish) for c in it]
    return [grid_optimum(ContextProblem(base.objective, dict(c)), grid=grid) for c in it]


def regret_stats(regret) -> dict:
    """Median, quartiles, IQR, mean, min and max of per-context regrets.

    Parameters
    ----------
    regret : array
        One regret per context.

    Returns
    -------
    dict
        ``median``, ``q1``, ``q3``, ``iqr``, ``mean``, ``max``, ``min``.

    Examples
    --------
    >>> s = regret_stats([0.1, 0.2, 0.3, 0.4])
    >>> round(s["median"], 3), round(s["iqr"], 3)
    (0.25, 0.15)
    """
    r = np.asarray(regret, dtype=float)
    q1, med, q3 = np.percentile(r, [25, 50, 75])
    return {"median": float(med), "q1": float(q1), "q3": float(q3), "iqr": float(q3 - q1), "mean": float(r.mean()),
            "max": float(r.max()), "min": float(r.min())}


@dataclass(frozen=True)
class EvaluationReport:
    """Regret and reward of a policy on held-out contexts (``frb evaluate --json``: `as_dict`).

    ``regret`` (median, quartiles, IQR, mean, min, max: `regret_stats`) is optimum − policy reward
    on ``regret_fidelity``; ``reward`` and ``random_reward`` (mean, std, min, max) are in the
    environment's units (the min log dec at the linear fidelity), over the same contexts.

    Attributes
    ----------
    model, algo, env_id : str
        The policy evaluated.
    trained_fidelity, fidelity, regret_fidelity : str
        What it was trained on, what it acts on, what the regret is measured on.
    n_contexts : int
    regret, reward, random_reward : dict
        Statistics over the contexts (the regret of a tuning policy: its final design).
    optimum : dict
        Mean of the per-context optima, with their evaluations and wall time (s) per context.
    evaluations_per_context, policy_wall_s_per_context : float
        The policy's environment steps (an evaluation each) and wall time (s) per context.
    best_regret : dict or None
        Tuning: regret of the best design of the episode.
    per_context : list
        One row per context.
    """

    model: str
    algo: str
    env_id: str
    trained_fidelity: str
    fidelity: str
    n_contexts: int
    regret_fidelity: str         # "linear" or "steady": the objective regret is measured on
    regret: dict                 # stats of optimum − policy reward (final design for tuning)
    reward: dict                 # mean, std, min, max of the policy's reward
    random_reward: dict          # the same for uniform random designs at the same contexts
    optimum: dict                # mean of the dense optima, evaluations per context
    evaluations_per_context: float
    policy_wall_s_per_context: float
    best_regret: dict | None = None     # tuning: regret of the best design of the episode
    per_context: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)


def _stats(x) -> dict:
    x = np.asarray(x, dtype=float)
    return {"mean": float(x.mean()), "std": float(x.std()), "min": float(x.min()), "max": float(x.max())}


#: the per-context optimum's grid: points in all by default (the grid's points per axis scale with the
#: dimension: 21 in 2-D, 8 in 3-D, 5 in 4-D linear), the most it takes, and the cost of one point (s),
#: the stated basis of the estimate a refusal gives
OPTIMUM_POINTS = {"linear": 441, "steady": 49}
MAX_OPTIMUM_POINTS = {"linear": 20_000, "steady": 400}
POINT_COST_S = {"linear": 0.003, "steady": 1.0}


def optimum_grid(regret: str, dim: int, grid: int | None, n_contexts: int) -> int:
    """Points per axis of the per-context optimum's grid.

    Parameters
    ----------
    regret : {"linear", "steady"}
        The fidelity the optimum is found at.
    dim : int
        Design parameters.
    grid : int or None
        Given points per axis; None: the default for the dimension (`OPTIMUM_POINTS` in all).
    n_contexts : int
        For the estimate of the work a refusal states.

    Returns
    -------
    int

    Raises
    ------
    InputError
        More than `MAX_OPTIMUM_POINTS` points per context (with the work it would take).
    """
    from frbenv.model.errors import InputError
    if grid is None:
        grid = max(3, round(OPTIMUM_POINTS[regret] ** (1.0 / dim)))
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise InputError(f"--grid must be an integer >= 2, got {grid!r}")
    n = int(grid) ** dim
    if n > MAX_OPTIMUM_POINTS[regret]:
        hours = n * n_contexts * POINT_COST_S[regret] / 3600.0
        raise InputError(f"--grid {grid} in {dim}-D is {n} {regret} evaluations per context ({n_contexts} contexts: "
                         f"about {hours:.1f} h at {POINT_COST_S[regret]:g} s each); at most "
                         f"{MAX_OPTIMUM_POINTS[regret]} per context: give --grid "
                         f"{int(MAX_OPTIMUM_POINTS[regret] ** (1.0 / dim))} or less")
    return int(grid)


def evaluate(model, n_contexts: int = 20, *, fidelity: str | None = None, context_seed: int = CONTEXT_SEED,
             grid: int | None = None, polish: bool = True, optimum_results: Sequence | None = None,
             ctxs: Sequence[Mapping] | None = None, deterministic: bool = True,
             progress: bool = False, trust_file: bool = False, regret: str | None = None) -> EvaluationReport:
    """Evaluate a saved policy on held-out contexts: its regret against each context's optimum.

    ``optimum_results``/``ctxs`` reuse precomputed optima and contexts (a benchmark compares
    several methods on the same ones); otherwise ``n_contexts`` contexts are drawn from
    ``context_seed`` and their optima computed with ``grid`` (and ``polish``, linear only).

    Parameters
    ----------
    model : path, run directory, Agent or PolicyFunction
        A path is read with `agents.train.load_agent` (nothing unpickled; ``trust_file`` as there).
    n_contexts : int
        Contexts drawn when ``ctxs`` is not given.
    fidelity : {"linear", "surrogate", "steady"}, optional
        What the policy acts on ("nonlinear": deprecated name of "steady"); default "steady" for
        a policy trained there, else "linear".
    context_seed : int
        Seed of the contexts (`contexts`).
    grid : int, optional
        The optimum's grid points per axis (`optimum_grid`: by default about 441 points in all
        linear, 21 per axis in 2-D, 8 in 3-D, 5 in 4-D; about 50 steady, 7, 4, 3; refused beyond
        `MAX_OPTIMUM_POINTS`).
    polish : bool
        Polish the linear optimum off the grid (`agents.search.dense_optimum`).
    optimum_results, ctxs : sequence, optional
        Precomputed optima and contexts.
    deterministic : bool
        Act with the policy's deterministic action.
    progress : bool
        A progress bar over the contexts.
    trust_file : bool
        See `agents.files.load_model`.
    regret : {"linear", "steady"}, optional
        The objective the regret is measured on (default: "steady" for a policy trained at the
        steady fidelity, else "linear").

    Returns
    -------
    EvaluationReport
        Regret, reward and random-design statistics (mean, std, min, max), the optima and the
        evaluations spent per context (``as_dict()``: the JSON of ``frb evaluate --json``).
    """
    from .search import ContextProblem
    from .train import ENV_FIDELITY, Agent, load_agent, training_fidelity
    import frbenv.envs as fe
    agent = model if isinstance(model, (Agent, PolicyFunction)) else load_agent(model, trust_file=trust_file)
    trained_steady = ENV_FIDELITY.get(agent.config["fidelity"]) == "steady"   # "nonlinear" in older runs
    fidelity = ("steady" if trained_steady else "linear") if fidelity is None else training_fidelity(fidelity)
    if regret is None:
        regret = "steady" if trained_steady else "linear"
    regret = "steady" if regret == "nonlinear" else regret            # the deprecated name
    if regret not in ("linear", "steady"):
        raise ValueError(f"regret must be 'linear' or 'steady', got {regret!r}")
    truth_fidelity = ENV_FIDELITY[regret]
    base_kw = dict(agent.config.get("env_kwargs") or {})
    from frbenv.evaluation.objective import design_space
    dim = design_space(base_kw.get("design_space")).dim
    grid = optimum_grid(regret, dim, grid, n_contexts if ctxs is None else len(ctxs)) if optimum_results is None \
        else grid
    env_name = agent.config["env"]
    if ctxs is None:
        ctxs = contexts(base_kw, n_contexts, context_seed, env_name)
    ctxs = [dict(c) for c in ctxs]
    if optimum_results is None:
        optimum_results = optima(base_kw, ctxs, grid=grid, polish=polish, progress=progress, fidelity=truth_fidelity)
    if len(optimum_results) != len(ctxs):
        raise ValueError("optimum_results and ctxs differ in length")
    env = fe.make_env(agent.env_id, **agent.env_kwargs(fidelity))
    truth = None
    if ENV_FIDELITY[fidelity] != truth_fidelity:     # the policy acts on one objective, regret on another
        truth = ContextProblem.from_env_kwargs(ctxs[0], {**base_kw, "fidelity": truth_fidelity})
    rng = np.random.default_rng(int(context_seed))
    rows, rewards, regrets, best_regrets, random_rewards = [], [], [], [], []
    evals, wall = 0, 0.0
    for i, (c, opt) in enumerate(zip(ctxs, optimum_results)):
        t0 = time.perf_counter()
        obs, info = env.reset(seed=int(context_seed) + i, options={"context": c})
        steps, best, last_values = 0, -np.inf, None
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(agent.act(obs, deterministic))
            steps += 1
            values = info["parameters"]
            if truth is not None:
                r = truth.objective.evaluate(values, c)["reward"]
            best = max(best, r)
            last, last_values = r, values
            done = term or trunc
        wall += time.perf_counter() - t0
        evals += steps
        rewards.append(last)
        regrets.append(opt.value - last)
        best_regrets.append(opt.value - best)
        u = rng.uniform(-1.0, 1.0, size=env.unwrapped.design_space.dim)
        random_values = env.unwrapped.design_space.from_unit(u)
        ro = truth.objective if truth is not None else env.unwrapped.objective
        random_rewards.append(ro.evaluate(random_values, c)["reward"])
        rows.append({"context": c, "design": last_values, "reward": last, "optimum": opt.value,
                     "optimum_design": dict(zip(opt.names, opt.x)), "regret": opt.value - last,
                     "best_regret": opt.value - best, "steps": steps})
    env.close()
    tuning = env_name == "tuning"
    return EvaluationReport(
        model=agent.path, algo=agent.config["algo"], env_id=agent.env_id, trained_fidelity=agent.config["fidelity"],
        fidelity=fidelity, n_contexts=len(ctxs), regret_fidelity=regret, regret=regret_stats(regrets), reward=_stats(rewards),
        random_reward=_stats(random_rewards),
        optimum={"mean": float(np.mean([o.value for o in optimum_results])),
                 "evaluations_per_context": float(np.mean([o.n_evaluations for o in optimum_results])),
                 "wall_s_per_context": float(np.mean([o.wall_s for o in optimum_results]))},
        evaluations_per_context=evals / len(ctxs), policy_wall_s_per_context=wall / len(ctxs),
        best_regret=regret_stats(best_regrets) if tuning else None, per_context=rows)


@dataclass(frozen=True)
class PolicyFunction:
    """Any callable ``policy(observation) -> action`` as `evaluate` scores an SB3 run.

    Parameters
    ----------
    policy : callable
        ``policy(observation) -> action``, actions in [−1, 1] per design parameter.
    env : {"design", "tuning"}
    fidelity : str
        The environment's fidelity.
    options : dict
        The environment's other arguments.
    name : str
        Shown in reports.
    """

    policy: object
    env: str = "design"
    fidelity: str = "linear"
    options: dict = field(default_factory=dict)
    name: str = "policy function"

    @property
    def config(self) -> dict:
        return {"fidelity": self.fidelity, "env": self.env, "env_kwargs": dict(self.options), "algo": "callable"}

    @property
    def env_id(self) -> str:
        from .train import env_id
        return env_id(self.env)

    @property
    def path(self) -> str:
        return self.name

    def env_kwargs(self, fidelity: str | None = None) -> dict:
        """The environment's arguments at ``fidelity`` (default the policy's), as Agent.env_kwargs."""
        from .train import ENV_FIDELITY
        fid = fidelity or self.fidelity
        return {**dict(self.options), "fidelity": ENV_FIDELITY.get(fid, fid)}

    def act(self, obs, deterministic: bool = True) -> np.ndarray:
        return np.asarray(self.policy(obs), dtype=np.float32)


def score(policy, task=None, *, contexts="heldout", env: str = "design", fidelity: str | None = None,
          env_kwargs: Mapping | None = None, n_contexts: int = 20, **kwargs):
    """Regret of any callable ``policy(observation) -> action``.

    With ``task`` (a benchmark task's id or `frbenv.evaluation.tasks.Task`): at the task's fixed
    ``contexts``, the policy's design scored at ``fidelity`` against the task's reference, with
    normalised scores (random 0, optimum 1; `frbenv.evaluation.tasks.scoring.score_policy`).
    Without: on ``n_contexts`` contexts drawn as `evaluate` draws them, exactly as it scores a
    trained SB3 run (the same contexts for the same ``context_seed``, the same optimum, a
    random-design baseline beside it).

    Parameters
    ----------
    policy : callable
        ``policy(observation) -> action`` (observation and action as the environment's spaces).
    task : str or Task, optional
        A benchmark task.
    contexts : "heldout", "train" or list
        With ``task``: the task's contexts scored (default "heldout").
    env : {"design", "tuning"}
        Without ``task``: the environment.
    fidelity : str, optional
        With ``task``: default the task's (tabular on the steady tasks; "live" recomputes it);
        without: default "linear".
    env_kwargs : mapping, optional
        Without ``task``: environment arguments.
    n_contexts : int
        Without ``task``: contexts drawn.
    **kwargs
        Without ``task``: as `evaluate`'s (``grid``, ``regret``, ``context_seed``, ``ctxs``,
        ``optimum_results``, ...).

    Returns
    -------
    dict or EvaluationReport
        With ``task`` the task's score dict, else an `EvaluationReport`.

    Raises
    ------
    TypeError
        ``policy`` is not callable, or environment options are given with a ``task``.
    """
    if not callable(policy):
        raise TypeError(f"policy must be a callable observation -> action, got {type(policy).__name__}")
    if task is not None:
        if kwargs or env_kwargs:
            raise TypeError(f"score(policy, task): options {sorted(kwargs) + (['env_kwargs'] if env_kwargs else [])} "
                            f"belong to the environment scoring (without task); the task fixes them")
        from frbenv.evaluation.tasks.scoring import score_policy
        return score_policy(policy, task, contexts=contexts, fidelity=fidelity)
    fidelity = "linear" if fidelity is None else fidelity
    from .train import training_fidelity
    fn = PolicyFunction(policy, env=env, fidelity=training_fidelity(fidelity), options=dict(env_kwargs or {}),
                        name=getattr(policy, "__name__", type(policy).__name__))
    return evaluate(fn, n_contexts, **kwargs)
