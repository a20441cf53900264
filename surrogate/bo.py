"""Bayesian optimisation with an ask/tell interface (like Optuna's or scikit-optimize's).

`BayesianOptimizer` maximises by default (frbenv maximises the minimum log decrement). It starts
from a scrambled-Sobol design, then fits a `GPSurrogate` and maximises log-EI (or UCB) at every
ask. Proposals are a deterministic function of ``seed`` and the told history, so a campaign resumed
from its stored evaluations continues exactly where an uninterrupted run would have.
"""
from __future__ import annotations

import math
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc
from threadpoolctl import threadpool_limits

from ._common import as_point, as_value, check_bounds, check_names, derived_seed
from .acquisition import (
    log_expected_improvement,
    maximize_acquisition,
    propose_batch,
    upper_confidence_bound,
)
from .gp import GPSurrogate

__all__ = ["BayesianOptimizer", "Evaluation", "OptimizationResult", "ScalarDesign", "SequentialDesign",
           "maximize", "minimize", "run"]

STOP_REASONS = ("budget", "target", "stagnation")


@dataclass(frozen=True)
class Evaluation:
    """One told evaluation: inputs ``x`` (box units), objective ``y`` (as told), constraints ``g``,
    ``sd`` the standard deviation of y's observation noise when it was told (a measurement's
    reported uncertainty; 0: a noise-free evaluation).

    Returned by ``tell`` and kept, in told order, in an optimiser's history
    (``OptimizationResult.history``); `as_record` gives the store's record of it.

    Attributes
    ----------
    index : int
        Position in the told order, 0, 1, ...
    x : tuple of float
        The point, in the box's units (those of ``bounds``).
    y : float or tuple of float
        The objective value as told (its sign unchanged by ``maximize``); a tuple of the
        objectives for `ParetoOptimizer`.
    g : tuple of float or None
        Constraint values (`ConstrainedOptimizer`); None otherwise.
    sd : float
        Standard deviation of y's observation noise, in y's units (0: noise-free; a NaN told is 0).
    """

    index: int
    x: tuple[float, ...]
    y: float | tuple[float, ...]
    g: tuple[float, ...] | None = None
    sd: float = 0.0

    def as_record(self, names=None) -> dict:
        """``{"x": [...], "y": ..., ["g": [...]], ["sd": ...], ["names": [...]]}``, the store's record shape."""
        rec = {"x": list(self.x), "y": self.y if np.isscalar(self.y) else list(self.y)}
        if self.g is not None:
            rec["g"] = list(self.g)
        if self.sd:
            rec["sd"] = float(self.sd)
        if names is not None:
            rec["names"] = list(names)
        return rec


@dataclass(frozen=True)
class OptimizationResult:
    """Outcome of a search: the best point, its value and the whole history.

    Attributes
    ----------
    x : ndarray (d,)
        Best point, in the box's units.
    y : float
        Its value.
    names : tuple of str
    n_evaluations : int
    stop_reason : str or None
        Why the search stopped: "budget", "target" or "stagnation".
    history : tuple of Evaluation
    wall_s : float
        s.
    extra : dict
        The method's extras.
    """

    x: np.ndarray
    y: float
    names: tuple[str, ...]
    n_evaluations: int
    stop_reason: str | None
    history: tuple[Evaluation, ...]
    wall_s: float = float("nan")
    extra: dict = field(default_factory=dict)

    @property
    def best(self) -> dict:
        """``{name: value, ..., "value": y}`` (the shape ``frb optimize --json`` prints)."""
        return {**{n: float(v) for n, v in zip(self.names, self.x)}, "value": float(self.y)}

    @property
    def X(self) -> np.ndarray:
        return np.array([e.x for e in self.history], dtype=float).reshape(-1, len(self.names))

    @property
    def Y(self) -> np.ndarray:
        return np.array([e.y for e in self.history], dtype=float)


def _parse_history(history, d, names):
    """Pairs ``(x, y)``, ``(x, y, g)`` or dicts ``{"x", "y"[, "g"][, "sd"]}`` → list of (x, y, g, sd)."""
    out = []
    for i, h in enumerate(history):
        if isinstance(h, Mapping):
            if "x" not in h or "y" not in h:
                raise ValueError(f"history[{i}] must have keys 'x' and 'y', got {sorted(h)}")
            x, y, g, sd = h["x"], h["y"], h.get("g"), h.get("sd", 0.0)
        elif isinstance(h, Sequence) and len(h) in (2, 3) and not isinstance(h, str):
            x, y = h[0], h[1]
            g = h[2] if len(h) == 3 else None
            sd = 0.0
        else:
            raise TypeError(f"history[{i}] must be (x, y), (x, y, g) or a dict with 'x' and 'y', got {h!r}")
        out.append((as_point(x, d, names, f"history[{i}].x"), y, g, _noise_sd(sd, f"history[{i}].sd")))
    return out


def _noise_sd(sd, name: str = "sd") -> float:
    """A noise standard deviation: finite and >= 0 (NaN, an unknown uncertainty, counts as 0)."""
    if isinstance(sd, bool) or not isinstance(sd, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number >= 0, got {sd!r}")
    sd = float(sd)
    if math.isnan(sd):
        return 0.0
    if not math.isfinite(sd) or sd < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {sd!r}")
    return sd


class SequentialDesign:
    """Shared machinery of the ask/tell optimisers: bounds, initial design, history, pending
    points, stopping rules and reproducible seeding. Subclasses implement `_propose`.

    Parameters
    ----------
    bounds : array-like (d, 2)
        ``[(low, high), ...]`` of each input, in its units.
    names : sequence of str, optional
        Input names (``x0, x1, ...``).
    n_initial : int, optional
        Size of the scrambled-Sobol initial design; ``max(4, 2d + 1)`` by default.
    budget : int, optional
        Stop after this many told evaluations.
    patience : int, optional
        Stop when the incumbent has not improved by more than ``min_improvement`` for this many
        evaluations after the initial design.
    min_improvement : float
        What counts as an improvement for ``patience``, units of y.
    seed : int, optional
        All randomness derives from it and from the number of told/pending evaluations. With None
        a fresh seed is drawn once (``seed_`` holds it, for resuming).
    gp_params : dict, optional
        `GPSurrogate` parameters (``random_state`` and ``bounds`` are set here).
    n_candidates, n_starts : int
        Acquisition optimiser: Sobol candidates and L-BFGS-B starts.
    batch_strategy : {"constant_liar", "local_penalization"}
        How several pending points are kept apart.
    liar : {"mean", "worst", "best"}
        Fantasy value of the constant liar.
    history : iterable, optional
        Past evaluations to resume from: ``(x, y)`` pairs or ``{"x": ..., "y": ...}`` dicts.
    """

    _default_gp = {"n_restarts": 2}

    def __init__(self, bounds, *, names=None, n_initial=None, budget=None, patience=None,
                 min_improvement=0.0, seed=None, gp_params=None, n_candidates=1024, n_starts=4,
                 batch_strategy="constant_liar", liar="mean", history=None):
        self.bounds = check_bounds(bounds)
        self.d = self.bounds.shape[0]
        self.names = check_names(names, self.d)
        if n_initial is None:
            n_initial = max(4, 2 * self.d + 1)
        if not isinstance(n_initial, (int, np.integer)) or n_initial < 1:
            raise ValueError(f"n_initial must be an integer >= 1, got {n_initial!r}")
        self.n_initial = int(n_initial)
        for nm, v in (("budget", budget), ("patience", patience)):
            if v is not None and (not isinstance(v, (int, np.integer)) or v < 1):
                raise ValueError(f"{nm} must be None or an integer >= 1, got {v!r}")
        self.budget = None if budget is None else int(budget)
        self.patience = None if patience is None else int(patience)
        self.min_improvement = as_value(min_improvement, "min_improvement")
        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0])
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise TypeError(f"seed must be a non-negative integer or None, got {seed!r}")
        self.seed_ = int(seed)
        gp_params = dict(gp_params or {})
        for k in ("bounds", "random_state"):
            if k in gp_params:
                raise ValueError(f"gp_params must not set {k!r}: the optimiser sets it")
        self.gp_params = {**self._default_gp, **gp_params}
        self.n_candidates = int(n_candidates)
        self.n_starts = int(n_starts)
        if batch_strategy not in ("constant_liar", "local_penalization"):
            raise ValueError(f"batch_strategy must be 'constant_liar' or 'local_penalization', got {batch_strategy!r}")
        self.batch_strategy = batch_strategy
        self.liar = liar
        self._evals: list[Evaluation] = []
        self._pending: list[np.ndarray] = []
        self._model_cache: dict = {}
        if history is not None:
            for x, y, g, sd in _parse_history(history, self.d, self.names):
                self._tell_parsed(x, y, g, sd)

    # ------------------------------------------------------------------ state
    @property
    def history(self) -> tuple[Evaluation, ...]:
        """Told evaluations, in order."""
        return tuple(self._evals)

    @property
    def n_evaluations(self) -> int:
        return len(self._evals)

    @property
    def pending(self) -> np.ndarray:
        """Points handed out by `ask` and not yet told, (m, d)."""
        return np.array(self._pending, dtype=float).reshape(-1, self.d)

    @property
    def X(self) -> np.ndarray:
        return np.array([e.x for e in self._evals], dtype=float).reshape(-1, self.d)

    @property
    def remaining(self) -> int | None:
        """Evaluations left in the budget, pending ones counted as spent (None without budget)."""
        if self.budget is None:
            return None
        return max(0, self.budget - len(self._evals) - len(self._pending))

    # Subclasses give the scalar that is maximised per evaluation (None = not comparable).
    def _score(self, e: Evaluation) -> float | None:
        raise NotImplementedError

    def _target_reached(self) -> bool:
        return False

    @property
    def stop_reason(self) -> str | None:
        """"budget", "target", "stagnation" or None (keep going)."""
        if self.budget is not None and len(self._evals) >= self.budget:
            return "budget"
        if self._target_reached():
            return "target"
        if self.patience is not None and len(self._evals) >= self.n_initial + self.patience:
            scores = [self._score(e) for e in self._evals]
            scores = np.array([-np.inf if s is None else s for s in scores])
            if np.isfinite(scores).any():
                run = np.maximum.accumulate(scores)
                ref = run[-self.patience - 1]
                if not run[-1] > ref + self.min_improvement:
                    return "stagnation"
        return None

    @property
    def done(self) -> bool:
        """True once a stopping rule fired."""
        return self.stop_reason is not None

    # ---------------------------------------------------------------- ask/tell
    def _initial_point(self, i: int) -> np.ndarray:
        """Point ``i`` of the initial design (scrambled Sobol, seeded)."""
        m = max(1, int(math.ceil(math.log2(i + 1))))
        u = qmc.Sobol(self.d, scramble=True, seed=derived_seed(self.seed_, 0)).random_base2(m)[i]
        return self.bounds[:, 0] + u * (self.bounds[:, 1] - self.bounds[:, 0])

    def _can_model(self) -> bool:
        return len(self._evals) >= 2

    def ask(self, n: int | None = None) -> np.ndarray:
        """Next point(s) to evaluate: shape (d,) when ``n`` is None, else (n, d).

        Points already handed out and not yet told are kept apart from the new ones (constant liar
        or local penalisation), so parallel workers each get a different point.
        """
        q = 1 if n is None else n
        if not isinstance(q, (int, np.integer)) or q < 1:
            raise ValueError(f"n must be None or an integer >= 1, got {n!r}")
        # small dense algebra: BLAS threads only add overhead (and thrash on shared cores)
        with threadpool_limits(limits=1, user_api="blas"):
            return self._ask(n, q)

    def _ask(self, n, q):
        out = []
        while len(out) < q:
            k = len(self._evals) + len(self._pending)
            if k < self.n_initial or not self._can_model():
                x = self._initial_point(k)
                self._pending.append(x)
                out.append(x)
                continue
            rest = q - len(out)
            seed = derived_seed(self.seed_, 1, len(self._evals), len(self._pending))
            new = np.atleast_2d(self._propose(rest, self.pending, seed))
            new = np.clip(new, self.bounds[:, 0], self.bounds[:, 1])
            for x in new:
                if self._is_repeat(x):
                    # a (near) repeat of an evaluated or pending point teaches nothing: fill space instead
                    x = self._space_filling_point(seed)
                self._pending.append(x)
                out.append(x)
        arr = np.array(out, dtype=float)
        return arr[0] if n is None else arr

    repeat_spacing = 1e-4   # closer than this (max-norm, fraction of the box) to a known point = a repeat

    def _is_repeat(self, x) -> bool:
        known = [e.x for e in self._evals] + list(self._pending)
        if not known:
            return False
        width = self.bounds[:, 1] - self.bounds[:, 0]
        return bool(np.min(np.max(np.abs(np.asarray(known) - x) / width, axis=1)) < self.repeat_spacing)

    def _space_filling_point(self, seed) -> np.ndarray:
        """The scrambled-Sobol candidate farthest (max-norm, box units) from every known point."""
        width = self.bounds[:, 1] - self.bounds[:, 0]
        U = qmc.Sobol(self.d, scramble=True, seed=derived_seed(seed, 9)).random_base2(10)
        known = (np.array([e.x for e in self._evals] + list(self._pending)) - self.bounds[:, 0]) / width
        dist = np.min(np.max(np.abs(U[:, None, :] - known[None, :, :]), axis=2), axis=1)
        return self.bounds[:, 0] + U[int(np.argmax(dist))] * width

    def _tell_parsed(self, x, y, g, sd=0.0):
        y, g = self._check_told(y, g)
        for i, p in enumerate(self._pending):
            if np.allclose(p, x, rtol=0.0, atol=1e-12 * float(np.max(self.bounds[:, 1] - self.bounds[:, 0]))):
                del self._pending[i]
                break
        e = Evaluation(index=len(self._evals), x=tuple(float(v) for v in x), y=y, g=g, sd=_noise_sd(sd))
        self._evals.append(e)
        return e

    def _check_told(self, y, g):
        if g is not None:
            raise ValueError("this optimiser takes no constraint values g")
        return as_value(y), None

    def tell(self, x, y, sd: float = 0.0) -> Evaluation:
        """Record the value ``y`` observed at ``x`` (sequence, or mapping name → value); ``sd`` the
        standard deviation of its observation noise (the GP takes it as that point's own noise)."""
        return self._tell_parsed(as_point(x, self.d, self.names), y, None, sd)

    def _tell_value(self, x, value) -> Evaluation:
        """Tell what the objective returned (`run` calls this; subclasses unpack tuples)."""
        return self.tell(x, value)

    def forget_pending(self) -> None:
        """Drop pending points (e.g. after a worker was lost)."""
        self._pending.clear()

    # --------------------------------------------------------------- modelling
    def _fit(self, key, X, y) -> GPSurrogate:
        """GP on (X, y), cached per (key, number of evaluations); random_state from the seed. The
        objective's model (``key`` "f") takes each evaluation's told noise ``sd`` as its own noise."""
        ck = (key, len(self._evals))
        if ck not in self._model_cache:
            self._model_cache = {k: v for k, v in self._model_cache.items() if k[1] == len(self._evals)}
            rs = derived_seed(self.seed_, 2, len(self._evals), zlib.crc32(str(key).encode()))
            sd = np.array([e.sd for e in self._evals], dtype=float)
            noise = sd ** 2 if key == "f" and len(sd) == len(y) and sd.any() else None
            self._model_cache[ck] = GPSurrogate(bounds=self.bounds, input_names=self.names, random_state=rs,
                                                **self.gp_params).fit(X, y, noise_var=noise)
        return self._model_cache[ck]

    def recommend(self) -> Evaluation:
        """The evaluated point to recommend: the best posterior mean of the objective's GP among the
        evaluated (feasible) points, not the luckiest sample; ``best`` until a model can be fitted
        (fewer than three evaluations) or when every told noise is 0 (then the two agree up to the
        GP's small white noise, and ``best`` is exact)."""
        cands = [e for e in self._evals if self._score(e) is not None]
        if len(self._evals) < 3 or not cands or not any(e.sd for e in self._evals):
            return self.best
        y = np.array([float(np.asarray(e.y).reshape(-1)[0]) for e in self._evals])
        model = self._fit("f", self.X, self.sign * y)
        mean = model.predict(np.array([e.x for e in cands], dtype=float))
        return cands[int(np.argmax(mean))]

    def _propose(self, q, pending, seed):
        raise NotImplementedError

    def _batch(self, model, acq, q, pending, seed, x_init=None):
        return propose_batch(model, acq, q, self.bounds, strategy=self.batch_strategy, liar=self.liar,
                             X_pending=pending if len(pending) else None, seed=seed,
                             n_candidates=self.n_candidates, n_starts=self.n_starts, x_init=x_init)


class ScalarDesign(SequentialDesign):
    """An ask/tell design on one scalar objective: sense, target, best, result.

    Parameters
    ----------
    bounds : array-like (d, 2)
    maximize : bool
        Maximise (default) or minimise the told values.
    target : float, optional
        Stop once the best value reaches it (≥ when maximising, ≤ when minimising).
    **kwargs
        See `SequentialDesign`.
    """

    def __init__(self, bounds, *, maximize=True, target=None, **kwargs):
        self.maximize = bool(maximize)
        self.sign = 1.0 if self.maximize else -1.0
        self.target = None if target is None else as_value(target, "target")
        super().__init__(bounds, **kwargs)

    def _score(self, e):
        return self.sign * e.y

    def _target_reached(self):
        return self.target is not None and bool(self._evals) and self.sign * self.best.y >= self.sign * self.target

    @property
    def y(self) -> np.ndarray:
        """Told values, as told."""
        return np.array([e.y for e in self._evals], dtype=float)

    @property
    def best(self) -> Evaluation:
        """The best told evaluation (largest y when maximising)."""
        if not self._evals:
            raise ValueError("best: no evaluation has been told yet")
        return self._evals[int(np.argmax(self.sign * self.y))]

    def result(self, wall_s=float("nan")) -> OptimizationResult:
        """Best point, value and history so far."""
        b = self.best
        return OptimizationResult(x=np.array(b.x), y=float(b.y), names=self.names, n_evaluations=len(self._evals),
                                  stop_reason=self.stop_reason, history=self.history, wall_s=wall_s)


class BayesianOptimizer(ScalarDesign):
    """GP Bayesian optimisation with ask/tell; maximises by default.

    Parameters
    ----------
    bounds : array-like (d, 2)
        Box of the inputs, in their units.
    maximize : bool
        Maximise (default) or minimise the told values.
    acquisition : {"logei", "ucb"}
        Log expected improvement (Ament et al. 2023) or upper confidence bound μ + κσ.
    kappa : float
        UCB exploration weight.
    xi : float
        EI margin, units of y.
    target : float, optional
        Stop once the best value reaches it (≥ when maximising, ≤ when minimising).
    exploit_every : int or None
        Every ``exploit_every``-th model-based proposal (sequential asks only) is the maximiser of the
        posterior mean instead of the acquisition's, unless that point was already evaluated. Such
        greedy steps converge faster on the incumbent's basin (De Ath, Everson, Rahat & Fieldsend
        2021, "Greed is good: exploration and exploitation trade-offs in Bayesian optimisation",
        ACM TELO 1(1)). On Branin, 20 seeds, budget 30: evaluations to reach within 0.01 of the
        optimum, median 27.5 with None, 23 with 3. None: acquisition only.
    min_spacing : float
        A sequential proposal closer than this to an evaluated point (largest coordinate distance,
        as a fraction of the box width) is replaced by the point of largest posterior std: EI's
        repeats on a flat top waste evaluations. 0 disables.
    **kwargs
        See `SequentialDesign`: ``names, n_initial, budget, patience, min_improvement, seed,
        gp_params, n_candidates, n_starts, batch_strategy, liar, history``.

    Examples
    --------
    >>> f = lambda x: -(x[0] - 1.2) ** 2 - (x[1] - 1.1) ** 2     # stands in for a min log dec
    >>> opt = BayesianOptimizer([(0.78, 1.65), (0.84, 1.40)], names=("inner", "outer"), budget=12, seed=1)
    >>> while not opt.done:
    ...     x = opt.ask()
    ...     _ = opt.tell(x, f(x))                               # the Evaluation it records
    >>> round(opt.best.x[0], 1), round(opt.best.x[1], 1)
    (1.2, 1.1)
    """

    def __init__(self, bounds, *, maximize=True, acquisition="logei", kappa=2.0, xi=0.0, target=None,
                 exploit_every=3, min_spacing=1e-3, **kwargs):
        self.min_spacing = as_value(min_spacing, "min_spacing")
        if exploit_every is not None and (not isinstance(exploit_every, (int, np.integer)) or exploit_every < 1):
            raise ValueError(f"exploit_every must be None or an integer >= 1, got {exploit_every!r}")
        self.exploit_every = None if exploit_every is None else int(exploit_every)
        if acquisition not in ("logei", "ucb"):
            raise ValueError(f"acquisition must be 'logei' or 'ucb', got {acquisition!r}")
        self.acquisition = acquisition
        self.kappa = as_value(kappa, "kappa")
        self.xi = as_value(xi, "xi")
        if acquisition == "ucb" and kwargs.get("batch_strategy") == "local_penalization":
            raise ValueError("batch_strategy='local_penalization' needs a log acquisition: use acquisition='logei'")
        super().__init__(bounds, maximize=maximize, target=target, **kwargs)

    @property
    def model(self) -> GPSurrogate:
        """GP on the told values (in the maximised sense ``sign·y``)."""
        if not self._can_model():
            raise ValueError("model: at least two evaluations are needed")
        return self._fit("f", self.X, self.sign * self.y)

    def _acq(self, best):
        if self.acquisition == "logei":
            def acq(m, X):
                mu, sd = m._predict_unit(m._unit(X), True)
                return log_expected_improvement(mu, sd, best, xi=self.xi)
        else:
            def acq(m, X):
                mu, sd = m._predict_unit(m._unit(X), True)
                return upper_confidence_bound(mu, sd, kappa=self.kappa)
        return acq

    def _propose(self, q, pending, seed):
        model = self.model
        best = float(np.max(self.sign * self.y))
        k = len(self._evals) - self.n_initial
        if self.exploit_every is not None and q == 1 and len(pending) == 0 and k % self.exploit_every == self.exploit_every - 1:
            x = self._greedy(model, seed)
            if x is not None:
                return x[None, :]
        X = self._batch(model, self._acq(best), q, pending, seed, x_init=np.array(self.best.x))
        if self.min_spacing > 0 and q == 1 and len(pending) == 0 and self._too_close(X[0]):
            # the acquisition only offers a (near) repeat: nothing left to gain here, explore instead
            X = self._batch(model, _max_std, 1, pending, seed)
        return X

    def _too_close(self, x):
        width = self.bounds[:, 1] - self.bounds[:, 0]
        return bool(np.min(np.max(np.abs(self.X - x) / width, axis=1)) < self.min_spacing)

    def _greedy(self, model, seed):
        """Maximiser of the posterior mean, or None when it is (nearly) an evaluated point."""
        x, _ = maximize_acquisition(lambda X: model._predict_unit(model._unit(X), False), self.bounds,
                                    seed=seed, n_candidates=self.n_candidates, n_starts=self.n_starts,
                                    x_init=np.array(self.best.x))
        return None if self._too_close(x) else x



def _max_std(model, X):
    return np.log(model._predict_unit(model._unit(X), True)[1] + 1e-300)


def run(optimizer: SequentialDesign, fn: Callable, *, callback: Callable | None = None, batch_size: int = 1,
        executor=None, max_evaluations: int | None = None):
    """Drive an ask/tell optimiser until it is done.

    Parameters
    ----------
    optimizer : SequentialDesign
        Must have a budget, a target or a patience (or pass ``max_evaluations``).
    fn : callable
        ``fn(x: ndarray (d,)) -> value`` (what `tell` takes after ``x``: y, or (y, g) for the
        constrained optimiser, or a vector of objectives for the Pareto optimiser).
    callback : callable, optional
        ``callback(evaluation: Evaluation, optimizer)`` after every told evaluation (persist it).
    batch_size : int
        Points asked per round; evaluated with ``executor.map`` when an executor is given.
    executor : concurrent.futures.Executor, optional
        E.g. a ProcessPoolExecutor or ``dask.distributed.Client.get_executor()``.
    max_evaluations : int, optional
        Hard cap on new evaluations in this call.

    Returns
    -------
    wall_s : float
        Wall time of the loop, s.
    """
    if optimizer.budget is None and max_evaluations is None and optimizer.patience is None \
            and getattr(optimizer, "target", None) is None:
        raise ValueError("run: the optimiser has no budget, target or patience; pass max_evaluations")
    t0 = time.perf_counter()
    new = 0
    while not optimizer.done and (max_evaluations is None or new < max_evaluations):
        q = batch_size
        if optimizer.remaining is not None:
            q = min(q, optimizer.remaining)
        if max_evaluations is not None:
            q = min(q, max_evaluations - new)
        if q < 1:
            break
        X = optimizer.ask(q)
        values = list(executor.map(fn, list(X))) if executor is not None else [fn(x) for x in X]
        for x, v in zip(X, values):
            e = optimizer._tell_value(x, v)
            new += 1
            if callback is not None:
                callback(e, optimizer)
    return time.perf_counter() - t0


def maximize(fn: Callable, bounds, *, budget: int = 30, seed: int | None = None, callback=None,
             batch_size: int = 1, executor=None, **kwargs) -> OptimizationResult:
    """Maximise ``fn(x) -> float`` over the box with `BayesianOptimizer`.

    Parameters
    ----------
    fn : callable
        Objective of one point (ndarray (d,)).
    bounds : array-like (d, 2)
    budget : int
        Number of evaluations.
    seed : int, optional
    callback : callable, optional
        ``callback(evaluation, optimizer)`` after each evaluation.
    batch_size, executor
        Parallel evaluation, see `run`.
    **kwargs
        `BayesianOptimizer` options (``names, n_initial, acquisition, target, patience, history, ...``).
    """
    opt = BayesianOptimizer(bounds, maximize=True, budget=budget, seed=seed, **kwargs)
    wall = run(opt, fn, callback=callback, batch_size=batch_size, executor=executor)
    return opt.result(wall)


def minimize(fn: Callable, bounds, *, budget: int = 30, seed: int | None = None, callback=None,
             batch_size: int = 1, executor=None, **kwargs) -> OptimizationResult:
    """Minimise ``fn(x) -> float`` over the box with `BayesianOptimizer`.

    Parameters and result as `maximize`'s, with the sense reversed.

    Returns
    -------
    OptimizationResult
    """
    opt = BayesianOptimizer(bounds, maximize=False, budget=budget, seed=seed, **kwargs)
    wall = run(opt, fn, callback=callback, batch_size=batch_size, executor=executor)
    return opt.result(wall)
