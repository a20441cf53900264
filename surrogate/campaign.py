"""One entry point for a design campaign over any callable objective (what `frb optimize` calls).

``optimize(objective, bounds, method=...)`` runs Bayesian optimisation, robust (StableOPT),
constrained, Pareto (ParEGO), multi-fidelity, random or grid search with the same arguments, calls
``callback`` after every evaluation (persist it to the evaluation store there) and resumes from
``history`` (the stored evaluations of an interrupted campaign).
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._common import check_bounds, derived_seed
from .bo import BayesianOptimizer, Evaluation, ScalarDesign, run
from .constrained import ConstrainedOptimizer, ParetoOptimizer
from .robust import RobustOptimizer

__all__ = ["METHODS", "CampaignResult", "GridSearch", "RandomSearch", "optimize"]

METHODS = ("bo", "robust", "constrained", "pareto", "multifidelity", "random", "grid")


class RandomSearch(ScalarDesign):
    """Uniform random search with the ask/tell interface; point i depends only on (seed, i).

    Parameters
    ----------
    bounds : array-like (d, 2)
        ``[(low, high), ...]`` per input.
    **kwargs
        As `surrogate.bo.ScalarDesign`'s (``budget``, ``seed``, ``names``, ``maximize``, ``history``, ...).
    """

    def __init__(self, bounds, **kwargs):
        kwargs.setdefault("n_initial", 1)
        super().__init__(bounds, **kwargs)

    def _can_model(self):
        return False

    def _initial_point(self, i):
        u = np.random.default_rng(derived_seed(self.seed_, 3, i)).uniform(size=self.d)
        return self.bounds[:, 0] + u * (self.bounds[:, 1] - self.bounds[:, 0])


class GridSearch(ScalarDesign):
    """Full-factorial grid visited in row-major order; `ask` past the end repeats nothing: the
    design is then done.

    Parameters
    ----------
    bounds : array-like (d, 2)
        ``[(low, high), ...]`` per input (a level of 1: the middle).
    points_per_dim : int or sequence of int, optional
        Levels per input (default: floor(budget^(1/d)), at least 2).
    budget : int, optional
        At most this many points.
    **kwargs
        As `surrogate.bo.ScalarDesign`'s.

    Raises
    ------
    ValueError
        Neither ``points_per_dim`` nor ``budget``, or levels < 1.
    """

    def __init__(self, bounds, *, points_per_dim=None, budget=None, **kwargs):
        b = check_bounds(bounds)
        d = b.shape[0]
        if points_per_dim is None:
            if budget is None:
                raise ValueError("GridSearch needs points_per_dim or a budget")
            points_per_dim = max(2, int(math.floor(budget ** (1.0 / d) + 1e-9)))
        levels = np.atleast_1d(points_per_dim)
        if levels.size == 1:
            levels = np.full(d, int(levels[0]))
        if levels.size != d or np.any(levels < 1):
            raise ValueError(f"points_per_dim must be >= 1, one value or one per input, got {points_per_dim!r}")
        axes = [np.linspace(lo, hi, int(n)) if n > 1 else np.array([(lo + hi) / 2]) for (lo, hi), n in zip(b, levels)]
        self.grid = np.array(list(itertools.product(*axes)))
        n = len(self.grid) if budget is None else min(int(budget), len(self.grid))
        kwargs.setdefault("n_initial", 1)
        super().__init__(b, budget=n, **kwargs)

    def _can_model(self):
        return False

    def _initial_point(self, i):
        return self.grid[i % len(self.grid)].copy()


@dataclass(frozen=True)
class CampaignResult:
    """What a campaign found: best point (by name), its value, counts, time and method extras.

    Attributes
    ----------
    method : str
    x : ndarray (d,)
        Best point (robust: the robust optimum).
    y : float
        Its value (robust: the worst case over the tolerance box, measured when the corners were
        evaluated).
    names : tuple of str
    n_evaluations : int
        Objective evaluations, corners included.
    wall_s : float
        s.
    stop_reason : str or None
    history : tuple of Evaluation
    extra : dict
        Method extras (robust: ``extra["robust"]``, the box's corners and values).
    """

    method: str
    x: np.ndarray
    y: float
    names: tuple[str, ...]
    n_evaluations: int
    wall_s: float
    stop_reason: str | None
    history: tuple[Evaluation, ...]
    extra: dict = field(default_factory=dict)

    @property
    def best(self) -> dict:
        return {**{n: float(v) for n, v in zip(self.names, self.x)}, "value": float(self.y)}

    def as_json(self) -> dict:
        """``{"best": {...names, "value"}, "evaluations": N, "wall_s": T, "method", "stop_reason", ...}``."""
        out = {"best": self.best, "evaluations": self.n_evaluations, "wall_s": self.wall_s,
               "method": self.method, "stop_reason": self.stop_reason}
        out.update(_jsonable(self.extra))
        return out


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(a) for k, a in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(a) for a in v]
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    return v


def optimize(
    objective: Callable,
    bounds,
    *,
    method: str = "bo",
    budget: int = 30,
    seed: int | None = None,
    names=None,
    maximize: bool = True,
    callback: Callable | None = None,
    history=None,
    batch_size: int = 1,
    executor=None,
    tolerance=None,
    evaluate_corners: bool = True,
    constraint_max=None,
    n_objectives: int = 2,
    low_fidelity: Callable | None = None,
    n_low: int | None = None,
    **options,
) -> CampaignResult:
    """Run a design campaign on ``objective`` over the box ``bounds``.

    Parameters
    ----------
    objective : callable
        ``objective(x: ndarray (d,))`` → float (bo, robust, random, grid, multifidelity: the high
        fidelity), ``(y, g)`` (constrained) or a sequence of ``n_objectives`` values (pareto).
    bounds : array-like (d, 2)
        ``[(low, high), ...]`` per input, its units (clearance multipliers for frbenv).
    method : {"bo", "robust", "constrained", "pareto", "multifidelity", "random", "grid"}
    budget : int
        Objective evaluations in total, ``history`` included (robust: plus the 2^d + 1 corner and
        centre evaluations when ``evaluate_corners``; multifidelity: high-fidelity evaluations).
    seed : int, optional
        Same seed + same history → same proposals.
    names : sequence of str, optional
        Input names (``x0, x1, ...``), used in the result and in ``callback`` records.
    maximize : bool
        Sense (pareto: bool or one per objective).
    callback : callable, optional
        ``callback(record: dict)`` after every evaluation, ``record = {"x": [...], "y": ...,
        ["g": [...]], "names": [...], "method": ..., "index": i, "fidelity": "high"|"low",
        ["role": "corner"]}``; persist it to the store here.
    history : sequence, optional
        Past ``(x, y)`` pairs or ``{"x", "y"[, "g"]}`` dicts to resume from (not re-evaluated).
    batch_size : int
        Points per round (parallel workers); evaluated through ``executor.map`` when given.
    executor : concurrent.futures.Executor, optional
        Process pool or ``dask.distributed.Client.get_executor()``; the objective must pickle.
    tolerance : float or array-like (d,)
        ± tolerances (robust).
    evaluate_corners : bool
        Robust: evaluate the result's corners and centre and report them.
    constraint_max : float or array-like
        Constrained: upper limits of g.
    n_objectives : int
        Pareto: number of objectives.
    low_fidelity : callable
        Multifidelity: cheap ``fn(x) -> float`` correlated with ``objective``.
    n_low : int, optional
        Multifidelity: low-fidelity evaluations (default 10 × budget).
    **options
        Passed to the optimiser class (``n_initial, acquisition, target, patience, gp_params, ...``).

    Returns
    -------
    CampaignResult
        ``best`` (the point by name and its value), ``n_evaluations``, ``wall_s``, ``stop_reason``,
        ``history`` and the method's ``extra`` (robust: the tolerance box's corners).

    Raises
    ------
    ValueError
        An unknown ``method``, a ``budget`` that is not an integer >= 1, or a method's missing
        argument (robust: ``tolerance``; constrained: ``constraint_max``; multifidelity:
        ``low_fidelity``, and no ``history``).

    Examples
    --------
    >>> f = lambda x: -(x[0] - 0.3) ** 2 - (x[1] - 0.7) ** 2
    >>> r = optimize(f, [(0, 1), (0, 1)], method="grid", budget=25, names=["inner", "outer"])
    >>> r.best["inner"], r.best["outer"], r.n_evaluations       # the 5 x 5 grid's best point
    (0.25, 0.75, 25)
    >>> r = optimize(f, [(0, 1), (0, 1)], method="bo", budget=12, seed=0)
    >>> round(r.best["x0"], 1), round(r.best["x1"], 1)
    (0.3, 0.7)
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if not isinstance(budget, (int, np.integer)) or budget < 1:
        raise ValueError(f"budget must be an integer >= 1, got {budget!r}")
    if method == "multifidelity":
        if history is not None:
            raise ValueError("method='multifidelity' cannot resume from history yet")
        if low_fidelity is None:
            raise ValueError("method='multifidelity' needs low_fidelity (a cheap callable)")
        return _multifidelity(objective, low_fidelity, bounds, budget=int(budget), n_low=n_low, seed=seed,
                              names=names, maximize=maximize, callback=callback, **options)
    common = dict(names=names, budget=int(budget), seed=seed, history=history)
    if method == "bo":
        opt = BayesianOptimizer(bounds, maximize=maximize, **common, **options)
    elif method == "robust":
        if tolerance is None:
            raise ValueError("method='robust' needs tolerance (± per input)")
        opt = RobustOptimizer(bounds, tolerance, maximize=maximize, **common, **options)
    elif method == "constrained":
        if constraint_max is None:
            raise ValueError("method='constrained' needs constraint_max")
        opt = ConstrainedOptimizer(bounds, constraint_max, maximize=maximize, **common, **options)
    elif method == "pareto":
        opt = ParetoOptimizer(bounds, n_objectives, maximize=maximize, **common, **options)
    elif method == "random":
        opt = RandomSearch(bounds, maximize=maximize, **common, **options)
    else:
        opt = GridSearch(bounds, maximize=maximize, **common, **options)

    def record(e: Evaluation, fidelity="high", role=None):
        rec = e.as_record(opt.names)
        rec.update(method=method, index=e.index, fidelity=fidelity)
        if role is not None:
            rec["role"] = role
        return rec

    cb = None if callback is None else (lambda e, _opt: callback(record(e)))
    wall = run(opt, objective, callback=cb, batch_size=batch_size, executor=executor)
    res = opt.result(wall)
    extra = dict(res.extra)
    n_eval = res.n_evaluations
    x, y = res.x, res.y
    if method == "robust":
        t0 = time.perf_counter()
        rr = opt.robust_result()
        if evaluate_corners:
            measured = {}
            for k, p in rr.corners.items():
                v = float(objective(p))
                measured[k] = v
                n_eval += 1
                if callback is not None:
                    e = Evaluation(index=n_eval - 1, x=tuple(float(a) for a in p), y=v)
                    callback(record(e, role="corner"))
            rr = dataclasses.replace(rr, measured=measured)
        wall += time.perf_counter() - t0
        extra["robust"] = rr.as_dict()
        x = rr.x
        y = rr.measured_worst_case if rr.measured else rr.worst_case
    return CampaignResult(method=method, x=np.asarray(x), y=float(y), names=opt.names, n_evaluations=n_eval,
                          wall_s=wall, stop_reason=res.stop_reason, history=res.history, extra=extra)


def _multifidelity(objective, low_fidelity, bounds, *, budget, n_low=None, seed=None, names=None,
                   maximize=True, callback=None, n_initial=None, gp_params=None, n_candidates=1024,
                   n_starts=4):
    """Co-kriging BO: a Sobol design of cheap evaluations, a nested subset evaluated expensively,
    then log-EI on the co-kriging posterior picks each new high-fidelity point (where the low
    fidelity is evaluated too, keeping the designs nested)."""
    from scipy.stats import qmc

    from threadpoolctl import threadpool_limits

    from ._common import check_names

    b = check_bounds(bounds)
    d = b.shape[0]
    names = check_names(names, d)
    sign = 1.0 if maximize else -1.0
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1)[0])
    n_low = 10 * budget if n_low is None else int(n_low)
    n_init = max(3, d + 1) if n_initial is None else int(n_initial)
    if n_init > budget:
        n_init = budget
    if n_low < n_init:
        raise ValueError(f"n_low = {n_low} must be >= the high-fidelity initial design ({n_init})")
    t0 = time.perf_counter()
    m = max(1, int(math.ceil(math.log2(n_low))))
    U = qmc.Sobol(d, scramble=True, seed=derived_seed(seed, 0)).random_base2(m)[:n_low]
    X_lo = b[:, 0] + U * (b[:, 1] - b[:, 0])
    counter = itertools.count()

    def emit(x, v, fidelity):
        if callback is not None:
            callback({"x": [float(a) for a in x], "y": float(v), "names": list(names),
                      "method": "multifidelity", "index": next(counter), "fidelity": fidelity})

    y_lo = []
    for x in X_lo:
        v = float(low_fidelity(x))
        y_lo.append(v)
        emit(x, v, "low")
    y_lo = np.array(y_lo)
    X_hi = X_lo[:n_init].copy()
    y_hi = []
    for x in X_hi:
        v = float(objective(x))
        y_hi.append(v)
        emit(x, v, "high")
    y_hi = np.array(y_hi)
    history = [Evaluation(index=i, x=tuple(map(float, x)), y=float(v)) for i, (x, v) in enumerate(zip(X_hi, y_hi))]
    rho = None
    while len(y_hi) < budget:
        k = len(y_hi)
        with threadpool_limits(limits=1, user_api="blas"):  # small dense algebra: threads only thrash
            x = _cokriging_step(X_lo, y_lo, X_hi, y_hi, b, names, gp_params, seed, k, sign, n_candidates,
                                n_starts)
        rho = x[1]
        x = x[0]
        vl = float(low_fidelity(x))
        emit(x, vl, "low")
        vh = float(objective(x))
        emit(x, vh, "high")
        X_lo = np.vstack([X_lo, x])
        y_lo = np.append(y_lo, vl)
        X_hi = np.vstack([X_hi, x])
        y_hi = np.append(y_hi, vh)
        history.append(Evaluation(index=k, x=tuple(map(float, x)), y=vh))
    i = int(np.argmax(sign * y_hi))
    return CampaignResult(method="multifidelity", x=X_hi[i], y=float(y_hi[i]), names=names, n_evaluations=len(y_hi),
                          wall_s=time.perf_counter() - t0, stop_reason="budget", history=tuple(history),
                          extra={"n_low": int(len(y_lo)), "rho": rho})


def _cokriging_step(X_lo, y_lo, X_hi, y_hi, b, names, gp_params, seed, k, sign, n_candidates, n_starts):
    """Fit co-kriging on the data so far; return (next high-fidelity point, ρ)."""
    from .acquisition import log_expected_improvement, maximize_acquisition
    from .multifidelity import CoKriging

    ck = CoKriging(bounds=b, input_names=names, gp_params=gp_params, random_state=derived_seed(seed, 2, k) % (2**31))
    ck.fit(X_lo, sign * y_lo, X_hi, sign * y_hi)
    best = float(np.max(sign * y_hi))

    def acq(X):
        mu, sd = ck.predict(X, return_std=True)
        return log_expected_improvement(mu, sd, best)

    x, _ = maximize_acquisition(acq, b, seed=derived_seed(seed, 1, k), n_candidates=n_candidates,
                                n_starts=n_starts, x_init=X_hi[int(np.argmax(sign * y_hi))])
    return x, ck.rho_
