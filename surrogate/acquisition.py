"""Acquisition functions and their optimisation.

The functions are plain functions of the posterior ``(mean, std)`` and the incumbent ``best``,
vectorised over points; the sense is maximisation unless ``maximize=False``. `maximize_acquisition`
searches the box with a dense scrambled-Sobol candidate set and polishes the best candidates with
L-BFGS-B; `propose_batch` returns ``q`` points for parallel workers (constant liar or local
penalisation).
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from scipy.optimize import minimize as _sp_minimize
from scipy.special import erfcx, log_ndtr, ndtr
from scipy.stats import qmc

from ._common import check_bounds, from_unit, to_unit

__all__ = [
    "expected_improvement",
    "log_expected_improvement",
    "probability_of_improvement",
    "upper_confidence_bound",
    "lower_confidence_bound",
    "probability_of_feasibility",
    "log_probability_of_feasibility",
    "maximize_acquisition",
    "propose_batch",
    "local_penalization",
]

_C1 = 0.5 * math.log(2.0 * math.pi)  # log √(2π)
_C2 = 0.5 * math.log(0.5 * math.pi)  # log √(π/2)
_Z_ASYMPTOTIC = -1.0 / math.sqrt(np.finfo(float).eps)  # below: log h(z) ≈ −z²/2 − c1 − 2 log|z|


def _check_mean_std(mean, std):
    mean = np.asarray(mean, dtype=float)
    std = np.asarray(std, dtype=float)
    if not np.all(np.isfinite(mean)):
        raise ValueError("mean must be finite")
    if not np.all(np.isfinite(std)) or np.any(std < 0):
        raise ValueError("std must be finite and >= 0")
    return np.broadcast_arrays(mean, std)


def _check_scalar(value, name):
    v = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def _improvement(mean, std, best, xi, maximize):
    mean, std = _check_mean_std(mean, std)
    best = _check_scalar(best, "best")
    xi = _check_scalar(xi, "xi")
    return (mean - best - xi) if maximize else (best - mean - xi), std


def _log1mexp(x):
    """log(1 − exp(x)) for x < 0, accurate on both sides of −log 2 (Mächler 2012)."""
    x = np.asarray(x, dtype=float)
    return np.where(x > -math.log(2.0), np.log(-np.expm1(np.minimum(x, -1e-300))), np.log1p(-np.exp(x)))


def log_h(z):
    """log(φ(z) + zΦ(z)), the log of EI at unit std, finite for every finite z.

    For z > −1 the direct form; for −1/√ε < z ≤ −1 the erfcx form of Ament et al. (2023),
    log h = −z²/2 − log√(2π) + log1mexp(log(erfcx(−z/√2)·|z|) + log√(π/2)); below that the
    asymptote −z²/2 − log√(2π) − 2 log|z|.

    References
    ----------
    Ament, Daulton, Eriksson, Balandat & Bakshy (2023), "Unexpected improvements to expected
    improvement for Bayesian optimization", NeurIPS, eq. (9).
    """
    z = np.asarray(z, dtype=float)
    out = np.empty_like(z)
    hi = z > -1.0
    mid = (~hi) & (z > _Z_ASYMPTOTIC)
    lo = ~(hi | mid)
    zh = z[hi]
    out[hi] = np.log(np.exp(-0.5 * zh * zh) / math.sqrt(2.0 * math.pi) + zh * ndtr(zh))
    zm = z[mid]
    out[mid] = -0.5 * zm * zm - _C1 + _log1mexp(np.log(erfcx(-zm / math.sqrt(2.0)) * np.abs(zm)) + _C2)
    zl = z[lo]
    out[lo] = -0.5 * zl * zl - _C1 - 2.0 * np.log(np.abs(zl))
    return out


def expected_improvement(mean, std, best, *, xi=0.0, maximize=True):
    """Expected improvement over ``best``: EI = σ·(zΦ(z) + φ(z)), z = (μ − best − ξ)/σ.

    Parameters
    ----------
    mean, std : array-like
        Posterior mean and standard deviation (std >= 0), units of y.
    best : float
        Incumbent (best observed value).
    xi : float
        Margin an improvement must exceed, units of y.
    maximize : bool
        Improvement means larger (True) or smaller (False) values.

    Returns
    -------
    ndarray
        EI, units of y; where std = 0 it is max(μ − best − ξ, 0). It underflows to 0 for
        z below about −38: use `log_expected_improvement` to rank such points.
    """
    imp, std = _improvement(mean, std, best, xi, maximize)
    out = np.maximum(imp, 0.0)
    pos = std > 0
    z = imp[pos] / std[pos]
    out[pos] = std[pos] * (z * ndtr(z) + np.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi))
    return out


def log_expected_improvement(mean, std, best, *, xi=0.0, maximize=True):
    """log EI, numerically stable for very negative z (Ament et al. 2023).

    Parameters are those of `expected_improvement`.

    Returns
    -------
    ndarray
        log σ + log h(z) where std > 0; where std = 0, log(max(μ − best − ξ, 0)), which is −inf
        when there is no improvement.
    """
    imp, std = _improvement(mean, std, best, xi, maximize)
    out = np.full(imp.shape, -np.inf)
    pos = std > 0
    out[pos] = np.log(std[pos]) + log_h(imp[pos] / std[pos])
    det = (~pos) & (imp > 0)
    out[det] = np.log(imp[det])
    return out


def probability_of_improvement(mean, std, best, *, xi=0.0, maximize=True):
    """P(y > best + ξ) (or P(y < best − ξ) when minimising) under the Gaussian posterior.

    Parameters
    ----------
    mean, std : array
        Posterior mean and standard deviation at the candidates.
    best : float
        Best value so far.
    xi : float
        Required improvement ξ (≥ 0).
    maximize : bool
        Sense.

    Returns
    -------
    ndarray
        In [0, 1].

    Examples
    --------
    >>> import numpy as np
    >>> probability_of_improvement(np.array([0.0, 1.0]), np.array([1.0, 1e-9]), 0.0)
    array([0.5, 1. ])
    """
    imp, std = _improvement(mean, std, best, xi, maximize)
    out = (imp > 0).astype(float)
    pos = std > 0
    out[pos] = ndtr(imp[pos] / std[pos])
    return out


def upper_confidence_bound(mean, std, *, kappa=2.0):
    """UCB = μ + κσ (Srinivas et al. 2010, with κ = √β).

    Parameters
    ----------
    mean, std : array
        Posterior mean and standard deviation.
    kappa : float
        κ ≥ 0.

    Returns
    -------
    ndarray
    """
    mean, std = _check_mean_std(mean, std)
    kappa = _check_scalar(kappa, "kappa")
    if np.any(kappa < 0):
        raise ValueError(f"kappa must be >= 0, got {kappa}")
    return mean + kappa * std


def lower_confidence_bound(mean, std, *, kappa=2.0):
    """LCB = μ − κσ.

    Parameters
    ----------
    mean, std : array
        Posterior mean and standard deviation.
    kappa : float
        κ ≥ 0.

    Returns
    -------
    ndarray
    """
    mean, std = _check_mean_std(mean, std)
    kappa = _check_scalar(kappa, "kappa")
    if np.any(kappa < 0):
        raise ValueError(f"kappa must be >= 0, got {kappa}")
    return mean - kappa * std


def probability_of_feasibility(mean, std, threshold):
    """P(g <= threshold) = Φ((threshold − μ)/σ) for a constraint g modelled by a GP.

    Parameters
    ----------
    mean, std : array
        The constraint GP's posterior mean and standard deviation.
    threshold : float
        Upper limit of g.

    Returns
    -------
    ndarray
        In [0, 1]; where std = 0, 1 if μ <= threshold, else 0.
    """
    mean, std = _check_mean_std(mean, std)
    threshold = _check_scalar(threshold, "threshold")
    margin = np.broadcast_to(threshold - mean, mean.shape)
    out = (margin >= 0).astype(float)
    pos = std > 0
    out[pos] = ndtr(margin[pos] / std[pos])
    return out


def log_probability_of_feasibility(mean, std, threshold):
    """log P(g <= threshold), stable far into the infeasible side (log Φ via ``log_ndtr``).

    Parameters are those of `probability_of_feasibility`.

    Returns
    -------
    ndarray
        ≤ 0.
    """
    mean, std = _check_mean_std(mean, std)
    threshold = _check_scalar(threshold, "threshold")
    margin = np.broadcast_to(threshold - mean, mean.shape)
    out = np.where(margin >= 0, 0.0, -np.inf)
    pos = std > 0
    out[pos] = log_ndtr(margin[pos] / std[pos])
    return out


# ----------------------------------------------------------------- optimisation
def _sobol(d, n, rng):
    m = max(1, int(math.ceil(math.log2(max(n, 2)))))
    return qmc.Sobol(d, scramble=True, seed=rng).random_base2(m)[:n]


def maximize_acquisition(
    fun: Callable[[np.ndarray], np.ndarray],
    bounds,
    *,
    n_candidates: int = 1024,
    n_starts: int = 4,
    x_init=None,
    seed=None,
    maxiter: int = 60,
    step: float = 1e-6,
):
    """Maximise a vectorised acquisition over a box.

    A scrambled-Sobol candidate set (plus ``x_init``) is evaluated in one batch; the ``n_starts``
    best distinct candidates are polished by L-BFGS-B on the unit cube, with forward-difference
    gradients evaluated in one batch per step.

    Parameters
    ----------
    fun : callable
        ``fun(X) -> values`` for X of shape (n, d) in the box's units; larger is better. Non-finite
        values count as −inf.
    bounds : array-like (d, 2)
    n_candidates, n_starts : int
    x_init : array-like (m, d), optional
        Extra starting candidates (e.g. the incumbent).
    seed : int, numpy.random.Generator or None
    maxiter : int
        L-BFGS-B iterations per start.
    step : float
        Finite-difference step on the unit cube.

    Returns
    -------
    x : ndarray (d,)
    value : float
    """
    b = check_bounds(bounds)
    d = b.shape[0]
    rng = np.random.default_rng(seed)

    def f_unit(U):
        v = np.asarray(fun(from_unit(np.clip(U, 0.0, 1.0), b)), dtype=float).reshape(-1)
        return np.where(np.isfinite(v), v, -np.inf)

    cand = _sobol(d, int(n_candidates), rng)
    if x_init is not None:
        xi = np.atleast_2d(np.asarray(x_init, dtype=float))
        cand = np.vstack([cand, np.clip(to_unit(xi, b), 0.0, 1.0)])
    vals = f_unit(cand)
    order = np.argsort(-vals, kind="stable")
    best_u, best_v = cand[order[0]].copy(), float(vals[order[0]])
    starts = []
    for i in order:
        if len(starts) >= n_starts or not np.isfinite(vals[i]):
            break
        if all(np.max(np.abs(cand[i] - s)) > 1e-3 for s in starts):
            starts.append(cand[i])
    eye = np.eye(d) * step

    def neg_and_grad(u):
        pts = np.vstack([u, np.clip(u + eye, 0.0, 1.0)])
        v = f_unit(pts)
        if not np.isfinite(v[0]):
            return 1e300, np.zeros(d)
        h = pts[1:] - u
        g = np.where(np.isfinite(v[1:]), (v[1:] - v[0]), 0.0) / np.maximum(np.diag(h), 1e-300)
        # at the upper face step backwards
        back = np.diag(h) <= 0
        if back.any():
            pb = np.clip(u - eye[back], 0.0, 1.0)
            vb = f_unit(pb)
            g[back] = np.where(np.isfinite(vb), v[0] - vb, 0.0) / step
        return -v[0], -g

    for s in starts:
        res = _sp_minimize(neg_and_grad, s, jac=True, method="L-BFGS-B", bounds=[(0.0, 1.0)] * d,
                           options={"maxiter": int(maxiter)})
        u = np.clip(res.x, 0.0, 1.0)
        v = float(f_unit(u[None, :])[0])
        if v > best_v:
            best_u, best_v = u, v
    return from_unit(best_u, b), best_v


def local_penalization(model, X_pending, best, *, lipschitz=None, bounds=None):
    """log-penalty of local penalisation (González et al. 2016) for pending points.

    Returns ``pen(X) -> sum_j log φ_j(X)`` with φ_j(x) = Φ((L‖x − x_j‖ − M + μ_j)/σ_j)
    (ball of radius (M − μ_j)/L around each pending point x_j), to add to a log-acquisition.

    Parameters
    ----------
    model : GPSurrogate
        Fitted on the maximised quantity.
    X_pending : array-like (m, d)
    best : float
        M, the largest value of the maximised quantity observed.
    lipschitz : float, optional
        L; estimated as the largest gradient norm of the posterior mean on a Sobol set when None.
    bounds : array-like (d, 2)
        Box for the Lipschitz estimate (the model's bounds by default).

    References
    ----------
    González, Dai, Hennig & Lawrence (2016), "Batch Bayesian optimization via local penalization",
    AISTATS, eqs. (3)–(5).
    """
    Xp = np.atleast_2d(np.asarray(X_pending, dtype=float))
    b = check_bounds(model.bounds_ if bounds is None else bounds)
    if lipschitz is None:
        U = _sobol(b.shape[0], 256, np.random.default_rng(0))
        X = from_unit(U, b)
        h = 1e-6 * (b[:, 1] - b[:, 0])
        m0 = model.predict(X)
        grads = np.column_stack([(model.predict(X + np.eye(len(h))[k] * h[k]) - m0) / h[k]
                                 for k in range(len(h))])
        lipschitz = float(np.max(np.linalg.norm(grads, axis=1)))
        lipschitz = lipschitz if lipschitz > 1e-12 else 1e-12
    mu, sd = model.predict(Xp, return_std=True)
    sd = np.maximum(sd, 1e-12 * max(model.y_scale_, 1e-300))

    def pen(X):
        X = np.atleast_2d(X)
        dist = np.linalg.norm(X[:, None, :] - Xp[None, :, :], axis=2)
        z = (lipschitz * dist - best + mu[None, :]) / (math.sqrt(2.0) * sd[None, :])
        # φ = ½ erfc(−z) = Φ(√2 z)
        return np.sum(log_ndtr(math.sqrt(2.0) * z), axis=1)

    return pen


def propose_batch(
    model,
    acquisition: Callable,
    q: int,
    bounds,
    *,
    strategy: str = "constant_liar",
    liar: str = "mean",
    X_pending=None,
    seed=None,
    **optimizer_options,
):
    """Propose ``q`` points to evaluate in parallel.

    Parameters
    ----------
    model : GPSurrogate
        Fitted on the maximised quantity.
    acquisition : callable
        ``acquisition(model, X) -> values`` in log space or any scale where adding a log-penalty is
        meaningful (log-EI, log-PoF sums); larger is better.
    q : int
        Number of points.
    bounds : array-like (d, 2)
    strategy : {"constant_liar", "local_penalization"}
        Constant liar (Ginsbourger et al. 2010): condition the GP on a fantasy value at each chosen
        point, hyperparameters kept. Local penalisation (González et al. 2016): multiply the
        acquisition by a penaliser around each chosen point.
    liar : {"mean", "worst", "best"}
        Fantasy value (of the maximised quantity) for the constant liar.
    X_pending : array-like (m, d), optional
        Points already handed out and not yet evaluated; they are treated like chosen points.
    seed : int, Generator or None
    **optimizer_options
        Passed to `maximize_acquisition`.

    Returns
    -------
    ndarray (q, d)
    """
    if not isinstance(q, (int, np.integer)) or q < 1:
        raise ValueError(f"q must be an integer >= 1, got {q!r}")
    if strategy not in ("constant_liar", "local_penalization"):
        raise ValueError(f"strategy must be 'constant_liar' or 'local_penalization', got {strategy!r}")
    if liar not in ("mean", "worst", "best"):
        raise ValueError(f"liar must be 'mean', 'worst' or 'best', got {liar!r}")
    b = check_bounds(bounds)
    rng = np.random.default_rng(seed)
    pending = [] if X_pending is None else [np.asarray(p, dtype=float) for p in np.atleast_2d(X_pending)]
    pending = [p for p in pending if p.size]
    chosen = []
    yt = model.y_train_
    lie = {"mean": float(np.mean(yt)), "worst": float(np.min(yt)), "best": float(np.max(yt))}[liar]
    best = float(np.max(yt))
    for _ in range(int(q)):
        others = pending + chosen
        if not others:
            m, pen = model, None
        elif strategy == "constant_liar":
            m, pen = model.with_observations(np.vstack(others), np.full(len(others), lie)), None
        else:
            m, pen = model, local_penalization(model, np.vstack(others), best)

        def fun(X, m=m, pen=pen):
            v = acquisition(m, X)
            return v if pen is None else v + pen(X)

        x, _ = maximize_acquisition(fun, b, seed=rng, **optimizer_options)
        chosen.append(x)
    return np.vstack(chosen)
