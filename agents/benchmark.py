"""Baselines on the benchmark tasks (frbenv.evaluation.tasks): ``frb benchmark TASK --method M``.

Every method gets the same budget of evaluations at each context of the split (the task's fixed
held-out contexts by default; a one-context task's one context) and a seed; it sees only
`frbenv.evaluation.tasks.Task.objective` at ``fidelity`` (``tabular`` by default on the steady
tasks, ``live`` to compute every evaluation). After each evaluation the incumbent is the best
feasible design seen so far; its value (the value the fidelity gave it) is scored against the
context's reference: regret and normalised score (0 a uniform random design on average, 1 the
reference optimum). An infeasible design is told to the optimisers at ``−2`` (in the steady value's
units: 4 (c_i + c_o), twice the amplitude reference, the penalty frb optimize --fidelity steady tells
its GP), never taken as the incumbent.

Methods (`METHODS`):

* ``random``: uniform designs (``numpy.random.default_rng(seed)``);
* ``sobol``: a scrambled Sobol sequence (``scipy.stats.qmc.Sobol(seed=seed)``);
* ``grid``: a full factorial grid of ``floor(budget^(1/d))`` points per axis (deterministic: every
  seed the same);
* ``bo``: frbenv's GP BO (`surrogate.bo.BayesianOptimizer`, log-EI, Sobol start);
* ``mfbo``: frbenv's multi-fidelity BO of ``frb optimize --fidelity steady --method mfbo`` (the linear
  screen on a 9 × 9 grid, then AR(1) co-kriging EI on the steady value; tasks with a ``linear`` and a
  steady fidelity only); its 81 linear evaluations are charged at their nominal cost;
* ``tpe``, ``gp``: Optuna's TPESampler and GPSampler (``seed=seed``; the ``[dev]`` extra has Optuna);
* ``linear-first``: the paper's method (Tian et al.) on a steady task: the linear screen's minimum log
  dec at the context's top speed on a grid of ``LINEAR_FIRST_LEVELS`` points per axis (charged at the
  linear screen's nominal cost), then the designs in the order of decreasing log dec, evaluated at the
  task's fidelity until the budget is spent (deterministic: every seed the same). It shows what
  trusting the linear proxy costs where it ranks designs the wrong way round;
* ``sac``, ``ppo``: stable-baselines3 trained on the task's environment at the tabular fidelity
  (training contexts), then its deterministic design at each context of the split scored at
  ``fidelity``: a policy pays its training evaluations once for every context (``budget`` is its
  training steps).

Each run's traces (per context: best-so-far value after each evaluation, cumulative nominal cost) are
kept, so regret against evaluations and against cost can be drawn from the saved runs.
"""
from __future__ import annotations

import json
import math
import time
import warnings
from pathlib import Path
from typing import Callable

import numpy as np

__all__ = ["METHODS", "SEARCH_METHODS", "aggregate", "default_budget", "run_benchmark", "run_method"]

SEARCH_METHODS = ("random", "sobol", "grid", "bo", "mfbo", "tpe", "gp", "linear-first")
METHODS = SEARCH_METHODS + ("sac", "ppo")
#: what an optimiser is told of an infeasible design (module docstring)
INFEASIBLE_TOLD = -2.0
#: the linear-first method's screening grid: points per design axis
LINEAR_FIRST_LEVELS = 9


def default_budget(task, method: str) -> int:
    """The default budget of ``method`` on ``task``.

    Parameters
    ----------
    task : Task
    method : str

    Returns
    -------
    int
        Evaluations per context (searches: 30 in 2-D, 60 in 4-D) or training steps (policies: 20 000).
    """
    if method in ("sac", "ppo"):
        return 20_000
    return 30 if len(task.names) <= 2 else 60


class _Counter:
    """The objective at one context as a search sees it: each call one evaluation, traced."""

    def __init__(self, task, context: dict, fidelity: str):
        self.task, self.context, self.fidelity = task, context, fidelity
        self.best_value, self.best_x = -math.inf, None
        self.trace, self.cost, self.spent_s = [], [], 0.0
        self.extra_cost_s = 0.0

    def __call__(self, x) -> float:
        r = self.task.objective(list(map(float, x)), self.fidelity, self.context)
        self.spent_s += r["cost_s"]
        if r["feasible"] and r["value"] > self.best_value:
            self.best_value, self.best_x = float(r["value"]), [float(v) for v in x]
        self.trace.append(self.best_value)
        self.cost.append(self.extra_cost_s + r["nominal_cost_s"] + (self.cost[-1] if self.cost else 0.0))
        return float(r["value"]) if r["feasible"] else INFEASIBLE_TOLD


def _random(task, f: _Counter, budget: int, seed: int) -> None:
    b = task.bounds
    for x in np.random.default_rng(seed).uniform(b[:, 0], b[:, 1], size=(budget, len(b))):
        f(x)


def _sobol(task, f: _Counter, budget: int, seed: int) -> None:
    from scipy.stats import qmc
    b = task.bounds
    with warnings.catch_warnings():           # a budget that is not a power of two: balance warning
        warnings.simplefilter("ignore", UserWarning)
        u = qmc.Sobol(len(b), scramble=True, seed=seed).random(budget)
    for x in b[:, 0] + u * (b[:, 1] - b[:, 0]):
        f(x)


def _grid(task, f: _Counter, budget: int, seed: int) -> None:
    b = task.bounds
    d = len(b)
    n = max(2, int(math.floor(budget ** (1.0 / d) + 1e-9)))
    axes = [np.linspace(lo, hi, n) for lo, hi in b]
    for x in np.array(np.meshgrid(*axes, indexing="ij")).reshape(d, -1).T[:budget]:
        f(x)


def _bo(task, f: _Counter, budget: int, seed: int) -> None:
    from sklearn.exceptions import ConvergenceWarning

    from surrogate.bo import BayesianOptimizer
    opt = BayesianOptimizer(task.bounds, names=task.names, budget=budget, seed=int(seed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        while not opt.done:
            x = opt.ask()
            opt.tell(x, f(x))


def _mfbo(task, f: _Counter, budget: int, seed: int) -> None:
    import tempfile

    from frbenv.evaluation.tasks.specs import rotor
    from frbenv.infra.store import EvaluationStore
    from surrogate.nonlinear_loop import SteadyProblem, _MultiFidelity
    if "linear" not in task.fidelities or task.spec.metric != "steady":
        raise ValueError(f"mfbo needs a task with a linear and a steady fidelity (frbenv/MultiFidelity2D-v0), "
                         f"not {task.id}")
    problem = SteadyProblem.make(rotor(task.spec.rotor), names=task.names, bounds=[tuple(r) for r in task.bounds],
                                 top_rpm=float(f.context["speed_rpm"]))
    with tempfile.TemporaryDirectory() as tmp, EvaluationStore(Path(tmp) / "lo.db") as st:
        loop = _MultiFidelity(problem, st, "benchmark-mfbo", [], int(seed), {})
    f.extra_cost_s = len(loop.X_lo) * task.nominal_cost_s("linear")      # charged with the first evaluation
    from sklearn.exceptions import ConvergenceWarning
    with warnings.catch_warnings():           # the co-kriging's scales at their bounds: expected, not news
        warnings.simplefilter("ignore", ConvergenceWarning)
        for _ in range(budget):
            x = loop.ask()
            loop.tell(x, f(x))
            f.extra_cost_s = 0.0


_LINEAR_OBJECTIVES: dict = {}


def _linear_first(task, f: _Counter, budget: int, seed: int) -> None:
    from frbenv.evaluation.tasks.live import live_objective
    from frbenv.evaluation.tasks.specs import LINEAR_NOMINAL_COST_S
    if task.spec.metric != "steady":
        raise ValueError(f"linear-first screens with the linear model, then measures the steady whirl: it needs "
                         f"a steady task, not {task.id}")
    lin = _LINEAR_OBJECTIVES.get(task.id)
    if lin is None:                  # one per task: its cache serves every seed (the method is deterministic)
        lin = _LINEAR_OBJECTIVES[task.id] = live_objective(task.spec, "linear")
    b = task.bounds
    axes = [np.linspace(lo, hi, LINEAR_FIRST_LEVELS) for lo, hi in b]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(b), -1).T
    if budget > len(grid):
        raise ValueError(f"linear-first evaluates at most its {len(grid)} screened designs per context, "
                         f"got a budget of {budget}")
    speed = float(f.context["speed_rpm"])
    logdec = np.array([lin.linear_point(lin.full_values(dict(zip(task.names, map(float, x))), f.context),
                                        speed)["min_logdec"] for x in grid])
    f.extra_cost_s = len(grid) * LINEAR_NOMINAL_COST_S      # charged with the first steady evaluation
    for x in grid[np.argsort(-logdec, kind="stable")][:budget]:
        f(x)
        f.extra_cost_s = 0.0


def _optuna(sampler: str):
    def run(task, f: _Counter, budget: int, seed: int) -> None:
        import optuna
        optuna.logging.set_verbosity(optuna.logging.WARNING)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")        # GPSampler is experimental: its warning is not news
            s = optuna.samplers.TPESampler(seed=seed) if sampler == "tpe" else optuna.samplers.GPSampler(seed=seed)
            study = optuna.create_study(direction="maximize", sampler=s)
            for _ in range(budget):
                trial = study.ask()
                x = [trial.suggest_float(n, lo, hi) for n, (lo, hi) in zip(task.names, task.bounds)]
                study.tell(trial, f(x))
    return run


SEARCHES: dict[str, Callable] = {"random": _random, "sobol": _sobol, "grid": _grid, "bo": _bo, "mfbo": _mfbo,
                                 "tpe": _optuna("tpe"), "gp": _optuna("gp"), "linear-first": _linear_first}


def _context_result(task, f: _Counter) -> dict:
    value = f.best_value if f.best_x is not None else INFEASIBLE_TOLD
    ref = task.reference(f.context)
    return {"context": f.context, "x": f.best_x, "value": value, "regret": ref["value"] - value,
            "normalised_score": task.normalised_score(value, f.context), "evaluations": len(f.trace),
            "nominal_cost_s": f.cost[-1] if f.cost else 0.0, "wall_s": f.spent_s,
            "trace_value": f.trace, "trace_nominal_cost_s": f.cost}


def run_method(task, method: str, seed: int, *, budget: int | None = None, fidelity: str | None = None,
               contexts="heldout") -> dict:
    """One run (one seed) of ``method`` on ``task`` (module docstring).

    Parameters
    ----------
    task : Task or str
    method : str
        One of `METHODS`.
    seed : int
    budget : int, optional
        Evaluations per context, or a policy's training steps; `default_budget` by default.
    fidelity : str, optional
        As `Task.objective`'s (``"live"`` computes every evaluation).
    contexts : "heldout" or "train"

    Returns
    -------
    dict
        ``task``, ``method``, ``seed``, ``fidelity``, ``budget``, ``contexts``, ``score`` (the mean
        normalised score), ``median_regret``, ``wall_s`` and ``per_context`` (each: the incumbent ``x``,
        value, regret, normalised score, evaluations, nominal cost, and the traces after each evaluation).

    Raises
    ------
    ValueError
        An unknown method, a budget below 1, or a method the task cannot run (mfbo, linear-first).
    """
    from frbenv.evaluation.tasks import Task
    task = task if isinstance(task, Task) else Task(task)
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    budget = default_budget(task, method) if budget is None else int(budget)
    if budget < 1:
        raise ValueError(f"budget must be >= 1, got {budget}")
    fid = task.resolve_fidelity(fidelity)
    ctxs = task.split(contexts)
    t0 = time.perf_counter()
    if method in ("sac", "ppo"):
        from agents.benchmark_rl import run_policy
        rows = run_policy(task, method, seed, budget, fid, ctxs)
    else:
        rows = []
        for c in ctxs:
            f = _Counter(task, dict(c), fid)
            SEARCHES[method](task, f, budget, int(seed))
            rows.append(_context_result(task, f))
    return {"task": task.id, "method": method, "seed": int(seed), "fidelity": fid, "budget": budget,
            "contexts": contexts, "score": float(np.mean([r["normalised_score"] for r in rows])),
            "median_regret": float(np.median([r["regret"] for r in rows])), "wall_s": time.perf_counter() - t0,
            "per_context": rows}


def run_benchmark(task_id: str, method: str, *, seeds: int = 10, budget: int | None = None,
                  fidelity: str | None = None, contexts="heldout", out: str | Path | None = None,
                  progress: bool = False) -> dict:
    """``seeds`` runs (seeds 0 … seeds − 1) of ``method`` on ``task_id``: `frb benchmark`'s one row.

    Parameters
    ----------
    task_id : str
    method : str
    seeds : int
    budget, fidelity, contexts
        As `run_method`'s.
    out : str or Path, optional
        A JSON file: each finished run is written at once and the runs already there are kept, so a
        killed benchmark resumes.
    progress : bool
        A line per finished seed on stdout.

    Returns
    -------
    dict
        `aggregate` of the runs.

    Raises
    ------
    ValueError
        ``out`` holds runs of another task, method, fidelity, budget or split.
    """
    from frbenv.evaluation.tasks import Task
    task = Task(task_id)
    fid = task.resolve_fidelity(fidelity)
    budget = default_budget(task, method) if budget is None else int(budget)
    path = Path(out) if out is not None else None
    runs = {}
    if path is not None and path.exists():
        old = json.loads(path.read_text())
        same = (old.get("task"), old.get("method"), old.get("fidelity"), old.get("budget"), old.get("contexts"))
        if same != (task.id, method, fid, budget, contexts):
            raise ValueError(f"{path} holds runs of {same}, not of {(task.id, method, fid, budget, contexts)}: "
                             f"give another --out")
        runs = {r["seed"]: r for r in old["runs"]}
    for seed in range(int(seeds)):
        if seed in runs:
            continue
        runs[seed] = run_method(task, method, seed, budget=budget, fidelity=fid, contexts=contexts)
        if progress:
            print(f"{task.id} {method} seed {seed}: score {runs[seed]['score']:.3f}, median regret "
                  f"{runs[seed]['median_regret']:.4f} ({runs[seed]['wall_s']:.0f} s)", flush=True)
        if path is not None:
            _write(path, task.id, method, fid, budget, contexts, runs)
    task.close()
    return aggregate([runs[s] for s in sorted(runs) if s < int(seeds)])


def _write(path: Path, task_id, method, fid, budget, contexts, runs) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.part")
    tmp.write_text(json.dumps({"task": task_id, "method": method, "fidelity": fid, "budget": budget,
                               "contexts": contexts, "runs": [runs[s] for s in sorted(runs)]}, default=float))
    tmp.replace(path)


def aggregate(runs: list[dict]) -> dict:
    """One row of the results table from a method's runs on one task.

    Parameters
    ----------
    runs : list of dict
        `run_method` results of one task and method.

    Returns
    -------
    dict
        ``iqm_score`` and its stratified-bootstrap ``ci95``, ``median_regret``,
        ``evaluations_per_context``, ``nominal_cost_s_per_context``, ``wall_s_per_run``, ``scores``.

    Raises
    ------
    ValueError
        No runs.
    """
    from frbenv.evaluation.tasks.stats import iqm, stratified_bootstrap_ci
    if not runs:
        raise ValueError("no runs to aggregate")
    scores = [r["score"] for r in runs]
    point, lo, hi = stratified_bootstrap_ci({runs[0]["task"]: scores}, iqm)
    rows = [c for r in runs for c in r["per_context"]]
    return {"task": runs[0]["task"], "method": runs[0]["method"], "fidelity": runs[0]["fidelity"],
            "budget": runs[0]["budget"], "seeds": len(runs), "iqm_score": point, "ci95": [lo, hi],
            "median_regret": float(np.median([c["regret"] for c in rows])),
            "evaluations_per_context": float(np.mean([c["evaluations"] for c in rows])),
            "nominal_cost_s_per_context": float(np.mean([c["nominal_cost_s"] for c in rows])),
            "wall_s_per_run": float(np.mean([r["wall_s"] for r in runs])), "scores": scores}
