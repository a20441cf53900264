"""Per-context search baselines: Bayesian optimisation, random search, grid search, dense-grid optimum.

Each searches one operating context on its own, through the same objective as the environments
(`frbenv.evaluation.objective.Objective`: linear min log dec, power-loss terms, tolerance box), so a
policy's one-shot design, a search's best design and the dense-grid optimum are scored alike::

    >>> from agents.search import ContextProblem, bo_search, dense_optimum
    >>> problem = ContextProblem.from_env_kwargs(
    ...     {"inlet_temperature_c": 125.0, "speed_rpm": 200_000.0, "unbalance_scale": 1.0})
    >>> bo_search(problem, budget=20, seed=0).value          # doctest: +SKIP
    >>> dense_optimum(problem, grid=21).value                # doctest: +SKIP

Regret of a design x at a context c is ``dense_optimum(c).value − f(x, c)`` (≥ 0 up to the
optimum's own accuracy: grid plus bounded L-BFGS-B polish, not a certificate).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

__all__ = ["ContextProblem", "SearchResult", "bo_search", "dense_optimum", "grid_search", "random_search",
           "SEARCHES"]


@dataclass
class ContextProblem:
    """The environment objective at one fixed operating context, as a function of the design.

    Parameters
    ----------
    objective : frbenv.evaluation.objective.Objective
        The reward definition (fidelity, power terms, tolerance); shared caches are fine.
    context : mapping
        ``{"inlet_temperature_c": °C, "speed_rpm": rpm, "unbalance_scale": -}``.

    Notes
    -----
    Calling the problem with a point ``x`` (design-space units, in ``names`` order) returns the
    environment's reward there and counts one evaluation (``n_evaluations``; cache hits of the
    objective count too: a search is charged for every point it asks for).
    """

    objective: object
    context: Mapping[str, float]
    n_evaluations: int = 0
    eval_wall_s: float = 0.0
    history: list = field(default_factory=list)

    @classmethod
    def from_env_kwargs(cls, context: Mapping[str, float], env_kwargs: Mapping | None = None) -> "ContextProblem":
        """The objective an environment made with ``env_kwargs`` would use, at ``context``.

        Only the objective's arguments of ``env_kwargs`` are used (``design``, ``fidelity``,
        ``design_space``, ``speeds``, ``family``, ``band_hz``, power and tolerance terms,
        ``surrogate*``, ``reward_scale``/``reward_offset``, ``cache_size``, ``store``, ``blas_threads``).
        """
        from frbenv.evaluation.objective import Objective, design_space, resolve_design, warm_up
        kw = dict(env_kwargs or {})
        keep = ("fidelity", "speeds", "family", "band_hz", "power_weight", "power_budget", "power_budget_penalty",
                "tolerance", "surrogate", "surrogate_inputs", "surrogate_kappa", "runup", "nonlinear", "reward_scale",
                "reward_offset", "cache_size", "store", "blas_threads", "pressure_torque", "steady", "bearing_type",
                "thermal")
        space = design_space(kw.get("design_space"))
        objective = Objective(resolve_design(kw.get("design")), space, **{k: kw[k] for k in keep if k in kw})
        warm_up(objective.fidelity)
        return cls(objective, dict(context))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.objective.space.names)

    @property
    def bounds(self) -> np.ndarray:
        """``[(low, high), ...]`` of the design space, (d, 2)."""
        s = self.objective.space
        return np.column_stack([s.low, s.high]).astype(float)

    def values(self, x) -> dict[str, float]:
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != len(self.names):
            raise ValueError(f"x must have {len(self.names)} entries ({', '.join(self.names)}), got {x.size}")
        if not np.all(np.isfinite(x)):
            raise ValueError(f"x must be finite, got {x.tolist()}")
        b = self.bounds
        return {n: float(v) for n, v in zip(self.names, np.clip(x, b[:, 0], b[:, 1]))}

    def evaluate(self, x) -> dict:
        """The objective's full result (``reward``, ``raw``, ``metrics``, ``cost_s``) at ``x``."""
        return self.objective.evaluate(self.values(x), self.context)

    def __call__(self, x) -> float:
        t0 = time.perf_counter()
        r = self.evaluate(x)["reward"]
        self.eval_wall_s += time.perf_counter() - t0
        self.n_evaluations += 1
        self.history.append(float(r))
        return float(r)

    def fork(self) -> "ContextProblem":
        """The same problem with fresh counters (caches shared)."""
        return ContextProblem(self.objective, dict(self.context))


@dataclass(frozen=True)
class SearchResult:
    """Best design a search found at one context.

    Attributes
    ----------
    method : str
    x : tuple of float
        Best point, in the design space's units, ``names`` order.
    names : tuple of str
    value : float
        The environment reward at ``x``.
    n_evaluations : int
        Objective evaluations charged to the search.
    wall_s, eval_wall_s : float
        Wall time of the whole search and of its objective evaluations, s.
    best_so_far : tuple of float
        Running maximum after each evaluation.
    """

    method: str
    x: tuple[float, ...]           # best point, design-space units, ``names`` order
    names: tuple[str, ...]
    value: float                   # environment reward at x
    n_evaluations: int             # objective evaluations charged to the search
    wall_s: float                  # wall time of the whole search (evaluations + search overhead), s
    eval_wall_s: float             # of which in the objective, s
    best_so_far: tuple[float, ...] = ()   # running maximum after each evaluation

    @property
    def best(self) -> dict:
        return {**dict(zip(self.names, self.x)), "value": self.value}

    def as_dict(self) -> dict:
        return {"method": self.method, "best": self.best, "evaluations": self.n_evaluations,
                "wall_s": self.wall_s, "eval_wall_s": self.eval_wall_s, "best_so_far": list(self.best_so_far)}


def _check_budget(budget) -> int:
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise ValueError(f"budget must be an integer >= 1, got {budget!r}")
    return int(budget)


def _result(method: str, problem: ContextProblem, X, y, t0: float) -> SearchResult:
    y = np.asarray(y, dtype=float)
    k = int(np.argmax(y))
    return SearchResult(method=method, x=tuple(float(v) for v in np.asarray(X[k])), names=problem.names,
                        value=float(y[k]), n_evaluations=problem.n_evaluations,
                        wall_s=time.perf_counter() - t0, eval_wall_s=problem.eval_wall_s,
                        best_so_far=tuple(float(v) for v in np.maximum.accumulate(np.asarray(problem.history))))


def bo_search(problem: ContextProblem, budget: int = 20, *, seed: int = 0, **bo_kwargs) -> SearchResult:
    """Per-context Bayesian optimisation (`surrogate.BayesianOptimizer`, log-EI, Sobol start).

    Parameters
    ----------
    problem : ContextProblem
    budget : int
        Evaluations.
    seed : int
    **bo_kwargs
        To the optimiser (``n_initial``, ``acquisition``, ``exploit_every``, ...).

    Returns
    -------
    SearchResult
    """
    from sklearn.exceptions import ConvergenceWarning
    from surrogate.bo import BayesianOptimizer
    budget = _check_budget(budget)
    problem = problem.fork()
    t0 = time.perf_counter()
    opt = BayesianOptimizer(problem.bounds, names=problem.names, budget=budget, seed=int(seed), **bo_kwargs)
    X, y = [], []
    with warnings.catch_warnings():     # GP scales at their bounds on these smooth maps: expected, not news
        warnings.simplefilter("ignore", ConvergenceWarning)
        while not opt.done:
            x = opt.ask()
            v = problem(x)
            opt.tell(x, v)
            X.append(x)
            y.append(v)
    return _result("bo", problem, X, y, t0)


def random_search(problem: ContextProblem, budget: int = 20, *, seed: int = 0) -> SearchResult:
    """Uniform random designs (``numpy.random.default_rng(seed)``), best of ``budget``.

    Parameters
    ----------
    problem : ContextProblem
    budget : int
        Evaluations.
    seed : int

    Returns
    -------
    SearchResult
    """
    budget = _check_budget(budget)
    problem = problem.fork()
    t0 = time.perf_counter()
    b = problem.bounds
    X = np.random.default_rng(seed).uniform(b[:, 0], b[:, 1], size=(budget, len(b)))
    y = [problem(x) for x in X]
    return _result("random", problem, X, y, t0)


def grid_search(problem: ContextProblem, budget: int = 20, *, seed: int | None = None) -> SearchResult:
    """A full factorial grid of ``floor(budget^(1/d))`` points per axis (edges included), best of it.

    Parameters
    ----------
    problem : ContextProblem
    budget : int
        At most this many evaluations.
    seed : optional
        Accepted for a uniform signature and ignored (the grid is deterministic).

    Returns
    -------
    SearchResult
    """
    budget = _check_budget(budget)
    problem = problem.fork()
    t0 = time.perf_counter()
    b = problem.bounds
    d = len(b)
    n = max(2, int(math.floor(budget ** (1.0 / d) + 1e-9))) if budget >= 2 ** d else 1
    axes = [np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)]) for lo, hi in b]
    X = np.array(np.meshgrid(*axes, indexing="ij")).reshape(d, -1).T
    y = [problem(x) for x in X]
    return _result("grid", problem, X, y, t0)


def dense_optimum(problem: ContextProblem, grid: int = 21, *, polish: bool = True, n_polish: int = 3,
                  workers: int | None = None) -> SearchResult:
    """Per-context reference optimum: a ``grid``-per-axis full grid, then bounded L-BFGS-B (finite
    differences) from the ``n_polish`` best grid points.

    A 21 × 21 grid plus polish costs the 441 grid points and a few L-BFGS-B evaluations (measured:
    benchmarks/RESULTS.md, section "Costs and accuracies that docstrings quoted"); the polish moves the optimum off the grid where it lies inside the box or on an
    edge. Corners are on the grid.

    Parameters
    ----------
    problem : ContextProblem
    grid : int
        Points per axis (>= 2).
    polish : bool
        Run the L-BFGS-B polish.
    n_polish : int
        Grid points it starts from.
    workers : optional
        Accepted for future parallel grids and unused.

    Returns
    -------
    SearchResult

    Raises
    ------
    ValueError
        ``grid`` is not an integer >= 2.
    """
    from scipy.optimize import minimize
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
    problem = problem.fork()
    t0 = time.perf_counter()
    b = problem.bounds
    d = len(b)
    axes = [np.linspace(lo, hi, int(grid)) for lo, hi in b]
    X = list(np.array(np.meshgrid(*axes, indexing="ij")).reshape(d, -1).T)
    y = [problem(x) for x in X]
    if polish:
        width = b[:, 1] - b[:, 0]

        def neg(u):        # search in unit coordinates: one finite-difference step fits every axis
            x = b[:, 0] + np.clip(u, 0.0, 1.0) * width
            v = problem(x)
            X.append(x)
            y.append(v)
            return -v
        for k in np.argsort(y)[::-1][:max(1, int(n_polish))]:
            u0 = (np.asarray(X[k]) - b[:, 0]) / width
            minimize(neg, u0, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d,
                     options={"maxiter": 30, "eps": 1e-4, "ftol": 1e-9})
    return _result(f"grid{grid}+polish" if polish else f"grid{grid}", problem, X, y, t0)


def grid_optimum(problem: ContextProblem, grid: int = 7) -> SearchResult:
    """Per-context reference optimum over a ``grid``-per-axis full grid, evaluated in one batch
    (`frbenv.evaluation.objective.Objective.evaluate_batch`: linear points in one compiled
    screen, nonlinear ones on threads). The nonlinear regret's optimum: no polish, whose finite
    differences of a settled response would cost hundreds of limit cycles per context."""
    if isinstance(grid, bool) or not isinstance(grid, (int, np.integer)) or grid < 2:
        raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
    problem = problem.fork()
    t0 = time.perf_counter()
    b = problem.bounds
    axes = [np.linspace(lo, hi, int(grid)) for lo, hi in b]
    X = list(np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(b), -1).T)
    evs = problem.objective.evaluate_batch([problem.values(x) for x in X], [problem.context] * len(X))
    y = [float(e["reward"]) for e in evs]
    problem.eval_wall_s += time.perf_counter() - t0
    problem.n_evaluations += len(y)
    problem.history.extend(y)
    return _result(f"grid{grid}", problem, X, y, t0)


SEARCHES: dict[str, Callable[..., SearchResult]] = {"bo": bo_search, "random": random_search, "grid": grid_search}
