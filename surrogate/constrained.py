"""Constraints and trade-offs: constrained BO and a two-objective (Pareto) mode.

`ConstrainedOptimizer` maximises f subject to g_j(x) <= c_j with one GP per constraint and the
acquisition log EI(f) + Σ log P(g_j <= c_j) (Gardner et al. 2014, "Bayesian optimization with
inequality constraints", ICML; Schonlau, Welch & Jones 1998), or Σ log P(feasible) alone until a
feasible point is known. `ParetoOptimizer` is ParEGO (Knowles 2006, "ParEGO: a hybrid algorithm
with on-line landscape approximation for expensive multiobjective optimization problems", IEEE TEC
10(1)): at each ask a random weight vector scalarises the normalised objectives with the augmented
Chebyshev function and log-EI proposes on a GP of that scalar.
"""
from __future__ import annotations

import numpy as np

from ._common import as_point, as_value, derived_seed
from .acquisition import log_expected_improvement, log_probability_of_feasibility
from .bo import Evaluation, OptimizationResult, SequentialDesign

__all__ = ["ConstrainedOptimizer", "ParetoOptimizer", "pareto_front", "hypervolume_2d"]


def _sense(maximize, m):
    s = np.atleast_1d(np.asarray(maximize, dtype=bool))
    if s.size == 1:
        s = np.full(m, bool(s[0]))
    if s.size != m:
        raise ValueError(f"maximize must be a bool or one bool per objective ({m}), got {maximize!r}")
    return np.where(s, 1.0, -1.0)


def pareto_front(Y, *, maximize=True) -> np.ndarray:
    """Indices of the non-dominated rows of Y, ordered by the first objective.

    Row a dominates row b when a is at least as good in every objective and better in one.

    Parameters
    ----------
    Y : array-like (n, m)
        Objective values.
    maximize : bool or sequence of bool
        Sense of each objective (True: larger is better).
    """
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2 or Y.shape[0] == 0:
        raise ValueError(f"Y must be a non-empty (n, m) array, got shape {Y.shape}")
    if not np.all(np.isfinite(Y)):
        raise ValueError("Y must be finite")
    S = Y * _sense(maximize, Y.shape[1])  # larger is better in every column
    ge = np.all(S[:, None, :] >= S[None, :, :], axis=2)
    gt = np.any(S[:, None, :] > S[None, :, :], axis=2)
    dominated = np.any(ge & gt, axis=0)
    idx = np.flatnonzero(~dominated)
    # exact duplicates are all kept; order by the first objective (best first)
    return idx[np.argsort(-S[idx, 0], kind="stable")]


def hypervolume_2d(Y, reference, *, maximize=True) -> float:
    """Area dominated by the points of Y (two objectives) and bounded by ``reference``.

    Parameters
    ----------
    Y : array (n, 2)
        Objective values.
    reference : (float, float)
        Worse than every point counted (points not better in both objectives than the reference
        add nothing).
    maximize : bool
        Sense of both objectives.

    Returns
    -------
    float

    Examples
    --------
    >>> import numpy as np
    >>> hypervolume_2d(np.array([[1.0, 2.0], [2.0, 1.0]]), (0.0, 0.0))
    3.0
    """
    Y = np.asarray(Y, dtype=float)
    if Y.ndim != 2 or Y.shape[1] != 2:
        raise ValueError(f"Y must be (n, 2), got shape {Y.shape}")
    s = _sense(maximize, 2)
    S = Y * s
    r = np.asarray(reference, dtype=float) * s
    S = S[np.all(S > r, axis=1)]
    if S.size == 0:
        return 0.0
    S = S[pareto_front(S, maximize=True)]  # first objective descending, so second ascending
    # union of rectangles [r0, a_i] × [r1, b_i]: Σ (a_i − r0)(b_i − b_{i−1}), b_0 = r1
    area, prev2 = 0.0, r[1]
    for a, b in S:
        if b > prev2:
            area += (a - r[0]) * (b - prev2)
            prev2 = b
    return float(area)


class ConstrainedOptimizer(SequentialDesign):
    """Maximise f subject to g_j(x) <= constraint_max_j, ask/tell.

    ``tell(x, y, g)`` takes the objective and the constraint values (scalar or one per
    constraint). Run with `surrogate.bo.run` on ``fn(x) -> (y, g)``.

    Parameters
    ----------
    bounds : array-like (d, 2)
    constraint_max : float or array-like (m,)
        Upper limit of each constraint, in its units.
    maximize : bool
        Sense of the objective.
    xi : float
        EI margin, units of y.
    target : float, optional
        Stop once the best *feasible* value reaches it.
    exploit_every : int or None
        Every ``exploit_every``-th model-based proposal (sequential asks) is the maximiser of the
        objective's posterior mean among points whose constraint means are within the limits (the
        greedy step of `BayesianOptimizer`), unless that point was already evaluated. On the 4-D
        problem (c) of benchmarks/bench_search.py, 10 seeds: evaluations to within 0.005 of the
        dense-grid optimum, median 28 (6/10 within 40) with None, 15.5 (9/10) with 3.
    **kwargs
        See `SequentialDesign`.
    """

    def __init__(self, bounds, constraint_max, *, maximize=True, xi=0.0, target=None, exploit_every=3,
                 **kwargs):
        if exploit_every is not None and (not isinstance(exploit_every, (int, np.integer)) or exploit_every < 1):
            raise ValueError(f"exploit_every must be None or an integer >= 1, got {exploit_every!r}")
        self.exploit_every = None if exploit_every is None else int(exploit_every)
        c = np.atleast_1d(np.asarray(constraint_max, dtype=float))
        if c.ndim != 1 or c.size < 1 or not np.all(np.isfinite(c)):
            raise ValueError(f"constraint_max must be a finite number or sequence, got {constraint_max!r}")
        self.constraint_max = c
        self.maximize = bool(maximize)
        self.sign = 1.0 if self.maximize else -1.0
        self.xi = as_value(xi, "xi")
        self.target = None if target is None else as_value(target, "target")
        super().__init__(bounds, **kwargs)

    def _check_told(self, y, g):
        if g is None:
            raise ValueError("tell: constraint values g are required")
        g = np.atleast_1d(np.asarray(g, dtype=float)).reshape(-1)
        if g.size != self.constraint_max.size:
            raise ValueError(f"g must have {self.constraint_max.size} entries, got {g.size}")
        if not np.all(np.isfinite(g)):
            raise ValueError(f"g must be finite, got {g.tolist()}")
        return as_value(y), tuple(float(v) for v in g)

    def tell(self, x, y, g, sd: float = 0.0) -> Evaluation:
        """Record objective ``y`` and constraint values ``g`` observed at ``x``; ``sd`` the standard
        deviation of y's observation noise (the objective's GP takes it as that point's own noise)."""
        return self._tell_parsed(as_point(x, self.d, self.names), y, g, sd)

    def _tell_value(self, x, value):
        try:
            y, g = value
        except (TypeError, ValueError) as exc:
            raise TypeError(f"the objective must return (y, g) for the constrained optimiser, got {value!r}") from exc
        return self.tell(x, y, g)

    @property
    def y(self) -> np.ndarray:
        return np.array([e.y for e in self._evals], dtype=float)

    @property
    def G(self) -> np.ndarray:
        """Told constraint values, (n, m)."""
        return np.array([e.g for e in self._evals], dtype=float).reshape(-1, self.constraint_max.size)

    @property
    def feasible(self) -> np.ndarray:
        """Mask of told evaluations that satisfy every constraint."""
        return np.all(self.G <= self.constraint_max, axis=1)

    def _score(self, e):
        return self.sign * e.y if np.all(np.asarray(e.g) <= self.constraint_max) else None

    def _target_reached(self):
        if self.target is None or not self.feasible.any():
            return False
        return self.sign * self.best.y >= self.sign * self.target

    @property
    def best(self) -> Evaluation:
        """Best feasible evaluation; the least violating one while none is feasible."""
        if not self._evals:
            raise ValueError("best: no evaluation has been told yet")
        feas = self.feasible
        if feas.any():
            s = np.where(feas, self.sign * self.y, -np.inf)
            return self._evals[int(np.argmax(s))]
        viol = np.max(self.G - self.constraint_max, axis=1)
        return self._evals[int(np.argmin(viol))]

    def _propose(self, q, pending, seed):
        X = self.X
        gps = [self._fit(("g", j), X, self.G[:, j]) for j in range(self.constraint_max.size)]
        feas = self.feasible
        if feas.any():
            fgp = self._fit("f", X, self.sign * self.y)
            best = float(np.max(self.sign * self.y[feas]))
        else:
            fgp, best = None, None
        cmax = self.constraint_max

        def acq(model, Xc):
            total = 0.0
            for j, g in enumerate(gps):
                mu, sd = g._predict_unit(g._unit(Xc), True)
                total = total + log_probability_of_feasibility(mu, sd, cmax[j])
            if fgp is not None:
                mu, sd = model._predict_unit(model._unit(Xc), True)
                total = total + log_expected_improvement(mu, sd, best, xi=self.xi)
            return total

        model = fgp if fgp is not None else gps[0]
        x_init = np.array(self.best.x) if feas.any() else None
        k = len(self._evals) - self.n_initial
        if (self.exploit_every is not None and fgp is not None and q == 1 and len(pending) == 0
                and k % self.exploit_every == self.exploit_every - 1):
            # greedy step (as BayesianOptimizer's exploit_every): the posterior-mean maximiser among
            # points that are feasible with probability >= 1/2
            def greedy(m, Xc):
                ok = np.ones(len(Xc), dtype=bool)
                for j, g in enumerate(gps):
                    ok &= g._predict_unit(g._unit(Xc), False) <= cmax[j]
                return np.where(ok, m._predict_unit(m._unit(Xc), False), -np.inf)
            x = self._batch(model, greedy, 1, pending, seed, x_init=x_init)
            width = self.bounds[:, 1] - self.bounds[:, 0]
            if np.min(np.max(np.abs(X - x[0]) / width, axis=1)) >= 1e-3:
                return x
        return self._batch(model, acq, q, pending, seed, x_init=x_init)

    def result(self, wall_s=float("nan")) -> OptimizationResult:
        b = self.best
        return OptimizationResult(x=np.array(b.x), y=float(b.y), names=self.names, n_evaluations=len(self._evals),
                                  stop_reason=self.stop_reason, history=self.history, wall_s=wall_s,
                                  extra={"feasible": bool(np.all(np.asarray(b.g) <= self.constraint_max)),
                                         "g": list(b.g), "constraint_max": self.constraint_max.tolist(),
                                         "n_feasible": int(self.feasible.sum())})


class ParetoOptimizer(SequentialDesign):
    """ParEGO: Pareto front of several objectives by random Chebyshev scalarisations.

    ``tell(x, y)`` takes one value per objective. At each ask, weights λ ~ Dirichlet(1) (seeded),
    objectives normalised to [0, 1] over the told values (0 = best), scalar
    s = max_i λ_i c_i + ρ Σ_i λ_i c_i, minimised through log-EI on a GP of −s.

    Parameters
    ----------
    bounds : array-like (d, 2)
    n_objectives : int
    maximize : bool or sequence of bool
        Sense of each objective.
    rho : float
        Augmentation weight of the Chebyshev function (0.05 in Knowles 2006).
    **kwargs
        See `SequentialDesign` (``patience`` is not available: there is no single incumbent).
    """

    def __init__(self, bounds, n_objectives=2, *, maximize=True, rho=0.05, **kwargs):
        if not isinstance(n_objectives, (int, np.integer)) or n_objectives < 2:
            raise ValueError(f"n_objectives must be an integer >= 2, got {n_objectives!r}")
        if kwargs.get("patience") is not None:
            raise ValueError("ParetoOptimizer has no single incumbent: patience is not available")
        self.n_objectives = int(n_objectives)
        self.senses = _sense(maximize, self.n_objectives)
        self.rho = as_value(rho, "rho")
        super().__init__(bounds, **kwargs)

    def _check_told(self, y, g):
        if g is not None:
            raise ValueError("ParetoOptimizer takes no constraint values g")
        v = np.atleast_1d(np.asarray(y, dtype=float)).reshape(-1)
        if v.size != self.n_objectives:
            raise ValueError(f"y must have {self.n_objectives} objective values, got {v.size}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"y must be finite, got {v.tolist()}")
        return tuple(float(a) for a in v), None

    @property
    def Y(self) -> np.ndarray:
        """Told objective values, (n, m)."""
        return np.array([e.y for e in self._evals], dtype=float).reshape(-1, self.n_objectives)

    def _score(self, e):
        return None

    def front(self) -> tuple[np.ndarray, np.ndarray]:
        """``(X, Y)`` of the non-dominated told evaluations, ordered by the first objective."""
        idx = pareto_front(self.Y, maximize=self.senses > 0)
        return self.X[idx], self.Y[idx]

    def scalarize(self, Y, weights) -> np.ndarray:
        """Augmented Chebyshev cost of rows of Y (0 = ideal), normalised by the told range."""
        S = np.asarray(Y, dtype=float) * self.senses
        told = self.Y * self.senses
        best, worst = told.max(axis=0), told.min(axis=0)
        span = np.where(best > worst, best - worst, 1.0)
        c = (best - S) / span
        w = np.asarray(weights, dtype=float)
        return np.max(w * c, axis=1) + self.rho * np.sum(w * c, axis=1)

    def _propose(self, q, pending, seed):
        rng = np.random.default_rng(derived_seed(seed, 5))
        out = []
        for i in range(q):
            w = rng.dirichlet(np.ones(self.n_objectives))
            s = -self.scalarize(self.Y, w)
            model = self._fit(("parego", seed, i), self.X, s)
            best = float(np.max(s))

            def acq(m, X, best=best):
                mu, sd = m._predict_unit(m._unit(X), True)
                return log_expected_improvement(mu, sd, best)

            others = np.vstack([pending] + out) if (len(pending) or out) else np.empty((0, self.d))
            out.append(self._batch(model, acq, 1, others, rng)[0:1])
        return np.vstack(out)

    def result(self, wall_s=float("nan")) -> OptimizationResult:
        """The front in ``extra`` (``"front_x"``, ``"front_y"``); ``x, y`` = the front's first point
        and its first objective."""
        X, Y = self.front()
        return OptimizationResult(x=X[0], y=float(Y[0, 0]), names=self.names, n_evaluations=len(self._evals),
                                  stop_reason=self.stop_reason, history=self.history, wall_s=wall_s,
                                  extra={"front_x": X.tolist(), "front_y": Y.tolist()})
