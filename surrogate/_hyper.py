"""Marginal-likelihood fit of the ``C · Matérn(ν) + White`` kernel, in closed form.

scikit-learn's generic kernel objects cost about a millisecond per likelihood evaluation on the
small data sets of a design loop; this module computes the same log marginal likelihood and its
gradient with a few NumPy array operations (ν ∈ {1/2, 3/2, 5/2}), so a Bayesian-optimisation step
refits in milliseconds. `tests/surrogate/test_gp.py` checks it against
`GaussianProcessRegressor.log_marginal_likelihood`.
"""
from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.linalg import cho_solve, cholesky
from scipy.optimize import minimize
from sklearn.exceptions import ConvergenceWarning

FAST_NU = (0.5, 1.5, 2.5)
JITTER = 1e-10  # GaussianProcessRegressor's default alpha, added to the diagonal


def _free_mask(kernel):
    """Which of (log c, log ℓ_1..d, log noise) are free, from the kernel's hyperparameters."""
    hyps = {h.name: h for h in kernel.hyperparameters}
    c = hyps["k1__k1__constant_value"]
    ls = hyps["k1__k2__length_scale"]
    noise = hyps["k2__noise_level"]
    d = kernel.k1.k2.length_scale
    d = np.size(d)
    return np.array([not c.fixed] + [not ls.fixed] * d + [not noise.fixed]), d


def log_marginal_likelihood(theta_full, U, y, nu, free, eval_gradient=True, alpha=0.0):
    """log p(y | U, θ) and its gradient in the free log-parameters.

    Parameters
    ----------
    theta_full : ndarray (d + 2,)
        ``[log c, log ℓ_1, ..., log ℓ_d, log noise]``.
    U : ndarray (n, d)
        Unit-cube inputs.
    y : ndarray (n,)
        Standardised targets.
    nu : float
        Matérn smoothness, one of 1/2, 3/2, 5/2.
    free : ndarray of bool (d + 2,)
        Entries of θ that are optimised (gradient returned for these only).
    alpha : float or ndarray (n,)
        Known noise variance of each target (standardised units), added to the diagonal.

    Returns
    -------
    lml : float
    grad : ndarray (free.sum(),), only with ``eval_gradient``
    """
    n, d = U.shape
    c = math.exp(theta_full[0])
    ls = np.exp(theta_full[1:1 + d])
    noise = math.exp(theta_full[-1])
    S = U / ls
    D = S[:, None, :] - S[None, :, :]                 # scaled differences (n, n, d)
    D2 = D * D
    r = np.sqrt(D2.sum(axis=2))
    if nu == 2.5:
        a = math.sqrt(5.0) * r
        e = np.exp(-a)
        M = (1.0 + a + a * a / 3.0) * e
        G = (5.0 / 3.0) * (1.0 + a) * e               # −(dM/dr)/r
    elif nu == 1.5:
        a = math.sqrt(3.0) * r
        e = np.exp(-a)
        M = (1.0 + a) * e
        G = 3.0 * e
    else:
        M = np.exp(-r)
        G = np.divide(M, r, out=np.zeros_like(r), where=r > 0)
    K = c * M
    K[np.diag_indices_from(K)] += noise + JITTER + alpha
    try:
        L = cholesky(K, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return (-np.inf, np.zeros(int(free.sum()))) if eval_gradient else -np.inf
    alpha = cho_solve((L, True), y, check_finite=False)
    lml = -0.5 * float(y @ alpha) - float(np.log(np.diag(L)).sum()) - 0.5 * n * math.log(2.0 * math.pi)
    if not eval_gradient:
        return lml
    W = np.outer(alpha, alpha) - cho_solve((L, True), np.eye(n), check_finite=False)
    g = np.empty(d + 2)
    g[0] = 0.5 * float(np.sum(W * (c * M)))
    g[1:1 + d] = 0.5 * c * np.einsum("ij,ij,ijk->k", W, G, D2)
    g[-1] = 0.5 * noise * float(np.trace(W))
    return lml, g[free]


def fit_hyperparameters(kernel, U, y, nu, n_restarts, rng, alpha=0.0):
    """Maximum-likelihood θ of ``kernel`` (C · Matérn + White) on (U, y).

    Starts from the kernel's initial θ and from ``n_restarts`` log-uniform draws inside the bounds
    (as GaussianProcessRegressor does); returns the kernel with the best θ and its LML.
    Warns (ConvergenceWarning) when a hyperparameter ends at a bound, except the white noise at its
    lower bound, which is a jitter floor. ``alpha``: known per-target noise variances (see
    `log_marginal_likelihood`).
    """
    free, d = _free_mask(kernel)
    full0 = np.concatenate([[math.log(kernel.k1.k1.constant_value)],
                            np.log(np.broadcast_to(kernel.k1.k2.length_scale, (d,))),
                            [math.log(kernel.k2.noise_level)]])
    bounds = kernel.bounds  # log-space bounds of the free entries, same order
    if not free.any():
        return kernel, log_marginal_likelihood(full0, U, y, nu, free, eval_gradient=False, alpha=alpha)

    def obj(t):
        full = full0.copy()
        full[free] = t
        lml, g = log_marginal_likelihood(full, U, y, nu, free, alpha=alpha)
        if not np.isfinite(lml):
            return 1e25, np.zeros_like(t)
        return -lml, -g

    starts = [full0[free]]
    for _ in range(int(n_restarts)):
        starts.append(rng.uniform(bounds[:, 0], bounds[:, 1]))
    best_t, best_f = None, np.inf
    for t0 in starts:
        res = minimize(obj, np.clip(t0, bounds[:, 0], bounds[:, 1]), jac=True, method="L-BFGS-B",
                       bounds=bounds)
        if res.fun < best_f:
            best_t, best_f = res.x, float(res.fun)
    fitted = kernel.clone_with_theta(best_t)
    _warn_bounds(fitted)
    return fitted, -best_f


def _warn_bounds(kernel):
    close = np.isclose(kernel.bounds, np.atleast_2d(kernel.theta).T)
    idx = 0
    for hyp in kernel.hyperparameters:
        if hyp.fixed:
            continue
        for dim in range(hyp.n_elements):
            if close[idx, 0] and hyp.name != "k2__noise_level":
                warnings.warn(f"GPSurrogate: dimension {dim} of {hyp.name} is at its lower bound "
                              f"{hyp.bounds[dim][0]:g}", ConvergenceWarning, stacklevel=5)
            elif close[idx, 1]:
                warnings.warn(f"GPSurrogate: dimension {dim} of {hyp.name} is at its upper bound "
                              f"{hyp.bounds[dim][1]:g}", ConvergenceWarning, stacklevel=5)
            idx += 1
