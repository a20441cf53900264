"""Gaussian-process surrogate of a scalar design response (e.g. the minimum log decrement).

`GPSurrogate` wraps scikit-learn's `GaussianProcessRegressor` with what the design loops need:
inputs scaled to the unit cube by given or learned bounds, an anisotropic Matérn kernel plus a small
white-noise term, target standardisation, fits from log-dec maps and evaluation-store records, a
k-fold error report and data-only persistence (NPZ + JSON, no pickle) with training metadata.
"""
from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import solve_triangular
from sklearn.base import BaseEstimator, RegressorMixin, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, Matern, WhiteKernel
from sklearn.model_selection import KFold
from sklearn.utils import check_random_state
from threadpoolctl import threadpool_limits
from sklearn.utils.validation import check_is_fitted, validate_data

from ._common import check_bounds, check_names, library_versions, utc_now
from ._hyper import FAST_NU, JITTER, fit_hyperparameters
from .training_data import map_training_data, records_training_data

__all__ = ["GPSurrogate", "CrossValidationReport", "load", "map_training_data", "records_training_data",
           "space_filling_subset"]

#: Training-set size above which the map/record fits take a space-filling subset: an exact GP costs
#: O(n³) per likelihood evaluation (a 41 x 41 map, n = 1681, takes minutes to fit with restarts;
#: 300 points a few seconds), and a smooth log-dec surface is resolved long before that.
MAX_TRAINING_SAMPLES = 300


def space_filling_subset(X, m: int, *, keep=()) -> np.ndarray:
    """Indices of ``m`` rows of ``X`` chosen by greedy farthest-point sampling.

    Parameters
    ----------
    X : array (n, d)
        Distances are taken in the unit cube of ``X``'s own range.
    m : int
        Rows to choose.
    keep : sequence of int
        Rows chosen first (e.g. the best point).

    Returns
    -------
    ndarray of int
        Sorted.
    """
    X = np.asarray(X, dtype=float)
    n = len(X)
    if m >= n:
        return np.arange(n)
    if m < 1:
        raise ValueError(f"m must be >= 1, got {m!r}")
    lo, span = X.min(axis=0), np.ptp(X, axis=0)
    U = (X - lo) / np.where(span > 0, span, 1.0)
    chosen = list(dict.fromkeys(int(k) for k in keep)) or [0]
    dist = np.min(((U[:, None, :] - U[None, chosen, :]) ** 2).sum(axis=2), axis=1)
    while len(chosen) < m:
        k = int(np.argmax(dist))
        chosen.append(k)
        dist = np.minimum(dist, ((U - U[k]) ** 2).sum(axis=1))
    return np.sort(np.array(chosen[:m]))


def _subsample(X, y, max_samples, meta):
    """(X, y) reduced to ``max_samples`` space-filling rows that keep the best (largest) y."""
    if max_samples is None or len(y) <= max_samples:
        return X, y
    if not isinstance(max_samples, (int, np.integer)) or max_samples < 2:
        raise ValueError(f"max_samples must be an integer >= 2 or None, got {max_samples!r}")
    idx = space_filling_subset(X, int(max_samples), keep=[int(np.argmax(y))])
    meta["subsampled_from"] = int(len(y))
    return X[idx], y[idx]

FORMAT = "frbenv.surrogate.GPSurrogate"
#: 1: a joblib pickle (refused since: unpickling runs code); 2: NPZ of plain arrays + JSON metadata
FORMAT_VERSION = 2


@dataclass(frozen=True)
class CrossValidationReport:
    """Out-of-fold errors of a surrogate, in the units of ``y``.

    ``coverage_2sigma`` is the fraction of held-out targets inside mean ± 2·std, where std is the
    predictive standard deviation (latent std and fitted noise); about 0.95 for a calibrated model.

    Attributes
    ----------
    k, n_samples : int
        Folds and training points.
    rmse, mae, max_error, r2, coverage_2sigma : float
    y_true, y_pred, y_std : ndarray (n_samples,)
        Held-out targets, their out-of-fold predictions and predictive std.
    """

    k: int
    n_samples: int
    rmse: float
    mae: float
    max_error: float
    r2: float
    coverage_2sigma: float
    y_true: np.ndarray
    y_pred: np.ndarray
    y_std: np.ndarray

    def as_dict(self) -> dict:
        """The scalar figures as a plain dict (JSON-ready)."""
        return {
            "k": self.k,
            "n_samples": self.n_samples,
            "rmse": self.rmse,
            "mae": self.mae,
            "max_error": self.max_error,
            "r2": self.r2,
            "coverage_2sigma": self.coverage_2sigma,
        }

    def __str__(self) -> str:
        return (
            f"{self.k}-fold CV on {self.n_samples} samples: RMSE {self.rmse:.4g}, MAE {self.mae:.4g}, "
            f"max error {self.max_error:.4g}, R² {self.r2:.4f}, ±2σ coverage {self.coverage_2sigma:.1%}"
        )


class GPSurrogate(RegressorMixin, BaseEstimator):
    """Gaussian-process regression on inputs scaled to the unit cube.

    Kernel: ``C · Matérn(ν, one length scale per input) + White``, hyperparameters by maximum
    marginal likelihood with ``n_restarts`` random restarts. Targets are standardised when
    ``normalize_y`` (recommended). ``predict(..., return_std=True)`` returns the standard deviation
    of the latent function (the fitted white noise excluded; it is in ``noise_``).

    Parameters
    ----------
    bounds : array-like of shape (n_features, 2), optional
        ``[(low, high), ...]`` used to scale each input to [0, 1], in the inputs' units. Learned
        from the training inputs (min, max) when None.
    input_names : sequence of str, optional
        Names of the inputs (e.g. ``("inner", "outer")``); column names of a DataFrame, or
        ``x0, x1, ...`` when None.
    nu : float
        Matérn smoothness; 2.5 (twice differentiable) by default.
    length_scale_bounds : (float, float)
        Bounds of every length scale, in unit-cube units.
    noise : float
        Initial white-noise variance, in units of the standardised target (``normalize_y``).
    noise_bounds : (float, float) or "fixed"
        Bounds of the white-noise variance; the lower bound is a jitter that keeps the Cholesky
        factor well conditioned. Reaching it means the data are interpolated, which is expected for
        a deterministic response, so that one ConvergenceWarning is not passed on.
    normalize_y : bool
        Standardise the target (zero mean, unit variance) before fitting.
    n_restarts : int
        Random restarts of the marginal-likelihood optimiser.
    random_state : int, numpy.random.RandomState or None
        Seed of the restarts.

    Attributes
    ----------
    gp_ : GaussianProcessRegressor
        The fitted model, on unit-cube inputs and standardised targets.
    bounds_ : ndarray of shape (n_features, 2)
        Scaling bounds used.
    input_names_ : tuple of str
    X_train_, y_train_ : ndarray
        Training data, original units.
    y_offset_, y_scale_ : float
        Target standardisation (mean, std; 0 and 1 without ``normalize_y``).
    length_scales_ : ndarray
        Fitted length scales, unit-cube units.
    noise_ : float
        Fitted white-noise variance, units of y².
    log_marginal_likelihood_ : float
        Of the standardised targets.
    metadata_ : dict
        Input names, bounds, sample count, fit time (UTC) and library versions.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).uniform(size=(20, 2))
    >>> y = np.sin(6 * X[:, 0]) + X[:, 1] ** 2
    >>> gp = GPSurrogate(random_state=0).fit(X, y)
    >>> mean, std = gp.predict(X[:2], return_std=True)
    >>> bool(np.allclose(mean, y[:2], atol=1e-3)), mean.shape, std.shape    # it interpolates its data
    (True, (2,), (2,))
    """

    def __init__(
        self,
        *,
        bounds=None,
        input_names=None,
        nu=2.5,
        length_scale_bounds=(1e-3, 1e3),
        noise=1e-6,
        noise_bounds=(1e-8, 1e-1),
        normalize_y=True,
        n_restarts=2,
        random_state=None,
    ):
        self.bounds = bounds
        self.input_names = input_names
        self.nu = nu
        self.length_scale_bounds = length_scale_bounds
        self.noise = noise
        self.noise_bounds = noise_bounds
        self.normalize_y = normalize_y
        self.n_restarts = n_restarts
        self.random_state = random_state

    # ------------------------------------------------------------------ fitting
    def _kernel(self, d: int):
        return ConstantKernel(1.0, (1e-3, 1e3)) * Matern(
            length_scale=np.full(d, 0.3), length_scale_bounds=self.length_scale_bounds, nu=self.nu
        ) + WhiteKernel(noise_level=self.noise, noise_level_bounds=self.noise_bounds)

    def _check_params(self):
        if not isinstance(self.n_restarts, (int, np.integer)) or self.n_restarts < 0:
            raise ValueError(f"n_restarts must be an integer >= 0, got {self.n_restarts!r}")
        if not np.isscalar(self.nu) or not float(self.nu) > 0:
            raise ValueError(f"nu must be a positive number, got {self.nu!r}")
        if not np.isscalar(self.noise) or not float(self.noise) > 0:
            raise ValueError(f"noise must be a positive variance, got {self.noise!r}")

    def fit(self, X, y, noise_var=None):
        """Fit the GP to inputs ``X`` (n_samples, n_features) and targets ``y`` (n_samples,);
        ``noise_var`` (n_samples,), optional: the known observation-noise variance of each target
        (units of y²), a fixed per-point noise beside the fitted white noise (a measurement's
        reported uncertainty).

        Returns
        -------
        self : GPSurrogate
        """
        self._check_params()
        X, y = validate_data(self, X, y, y_numeric=True, dtype=np.float64)
        n, d = X.shape
        if self.bounds is None:
            lo, hi = X.min(axis=0), X.max(axis=0)
            hi = np.where(hi > lo, hi, lo + 1.0)  # a constant column: any width will do
            bounds = np.column_stack([lo, hi])
        else:
            bounds = check_bounds(self.bounds, "bounds")
            if bounds.shape[0] != d:
                raise ValueError(f"bounds has {bounds.shape[0]} rows but X has {d} features")
        names = self.input_names
        if names is None and hasattr(self, "feature_names_in_"):
            names = [str(c) for c in self.feature_names_in_]
        names = check_names(names, d, "input_names")

        if self.normalize_y:
            offset = float(np.mean(y))
            scale = float(np.std(y))
            scale = scale if scale > 0 else 1.0
        else:
            offset, scale = 0.0, 1.0
        U = (X - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])
        yn = (y - offset) / scale
        alpha, nv = 0.0, None
        if noise_var is not None:
            nv = np.asarray(noise_var, dtype=float).reshape(-1)
            if nv.shape != (n,) or not np.all(np.isfinite(nv)) or np.any(nv < 0):
                raise ValueError(f"noise_var must be {n} finite variances >= 0, got {noise_var!r}")
            alpha = nv / scale**2
        # below a few hundred samples BLAS threads cost more than they give
        limit = threadpool_limits(limits=1, user_api="blas") if n < 500 else contextlib.nullcontext()
        with limit:
            gp = self._fit_gp(U, yn, d, alpha)
        self.gp_ = gp
        self.bounds_ = bounds
        self.input_names_ = names
        self.X_train_ = X.copy()
        self.y_train_ = y.copy()
        self.noise_var_ = None if nv is None else nv.copy()      # the told per-point noise (y² units), or None
        self.y_offset_ = offset
        self.y_scale_ = scale
        self._set_fast()
        self.metadata_ = {
            "input_names": list(names),
            "bounds": bounds.tolist(),
            "n_samples": int(n),
            "n_features": int(d),
            "y_min": float(y.min()),
            "y_max": float(y.max()),
            "kernel": str(gp.kernel_),
            "fitted_at": utc_now(),
            "versions": library_versions(),
            "source": "arrays",
        }
        return self

    def _fit_gp(self, U, yn, d, alpha=0.0):
        extra = {} if np.isscalar(alpha) and alpha == 0.0 else {"alpha": JITTER + alpha}
        if float(self.nu) in FAST_NU:
            # closed-form likelihood and gradient (surrogate/_hyper.py), then one Cholesky
            kernel, _ = fit_hyperparameters(self._kernel(d), U, yn, float(self.nu), int(self.n_restarts),
                                            check_random_state(self.random_state), alpha=alpha)
            gp = GaussianProcessRegressor(kernel=kernel, optimizer=None, normalize_y=False, **extra).fit(U, yn)
        else:
            gp = GaussianProcessRegressor(
                kernel=self._kernel(d),
                normalize_y=False, **extra,
                n_restarts_optimizer=int(self.n_restarts),
                random_state=self.random_state,
            )
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                gp.fit(U, yn)
            _pass_on(caught)
        return gp

    @classmethod
    def fit_map(cls, maps, *, nonfinite="raise", max_samples=MAX_TRAINING_SAMPLES, **params) -> GPSurrogate:
        """Fit on one log-dec map, or on several maps at several speeds.

        Parameters
        ----------
        maps : map or sequence of maps
            Objects with ``inner`` (n_i,), ``outer`` (n_o,) clearance multipliers and ``min_logdec``
            (n_i, n_o); with several maps each needs ``speed_rpm``, which becomes a third input.
        nonfinite : {"raise", "drop"}
            What to do with NaN/inf map entries (failed points).
        max_samples : int or None
            Larger maps are fitted on a space-filling subset of this size that keeps the best
            point (``metadata_["subsampled_from"]`` then says how many there were); None: all.
        **params
            `GPSurrogate` parameters; ``input_names`` defaults to ``("inner", "outer"[, "speed_rpm"])``.
        """
        X, y, names, meta = map_training_data(maps, nonfinite=nonfinite)
        X, y = _subsample(X, y, max_samples, meta)
        params.setdefault("input_names", names)
        model = cls(**params).fit(X, y)
        model.metadata_.update(meta)
        return model

    @classmethod
    def fit_records(cls, records, *, input_names=None, max_samples=MAX_TRAINING_SAMPLES, **params) -> GPSurrogate:
        """Fit on evaluation-store records: dicts with ``x`` (list, or mapping name → value) and ``y``.

        Parameters
        ----------
        records : sequence of mapping
            E.g. ``[{"x": [1.1, 0.9], "y": 0.12}, ...]`` as written by ``frbenv.infra.store``.
        input_names : sequence of str, optional
            Input names (taken from the keys when ``x`` is a mapping).
        max_samples : int or None
            As for `fit_map`.
        """
        X, y, names = records_training_data(records, input_names=input_names)
        meta = {}
        X, y = _subsample(X, y, max_samples, meta)
        model = cls(input_names=names, **params).fit(X, y)
        model.metadata_.update(source="records", **meta)
        return model

    # --------------------------------------------------------------- prediction
    def _unit(self, X):
        return (X - self.bounds_[:, 0]) / (self.bounds_[:, 1] - self.bounds_[:, 0])

    def predict(self, X, return_std=False):
        """Posterior mean (and latent standard deviation) at ``X``, units of y.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
        return_std : bool

        Returns
        -------
        mean : ndarray of shape (n_samples,)
        std : ndarray of shape (n_samples,), only when ``return_std``
        """
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        return self._predict_unit(self._unit(X), return_std)

    def _predict_unit(self, U, return_std):
        """Mean (and latent std) at unit-cube points U, units of y; no validation."""
        gp = self.gp_
        fast = self._fast
        if fast is None:
            signal = gp.kernel_.k1  # C · Matérn: the latent process, without the white noise
            Kt = signal(U, gp.X_train_)
            prior_var = signal.diag(U)
        else:
            c, ls, Xs = fast
            diff = (U / ls)[:, None, :] - Xs[None, :, :]
            r = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
            Kt = _matern_of_r(r, c, self.nu)
            prior_var = np.full(U.shape[0], c)
        mean = (Kt @ gp.alpha_) * self.y_scale_ + self.y_offset_
        if not return_std:
            return mean
        V = solve_triangular(gp.L_, Kt.T, lower=True, check_finite=False)
        var = prior_var - np.einsum("ij,ij->j", V, V)
        return mean, np.sqrt(np.maximum(var, 0.0)) * self.y_scale_

    def _set_fast(self):
        # closed-form Matérn for ν in {1/2, 3/2, 5/2}: the kernel objects' call overhead dominates
        # the small predictions an acquisition optimiser makes
        if float(self.nu) in (0.5, 1.5, 2.5):
            k = self.gp_.kernel_.k1
            ls = np.broadcast_to(np.asarray(k.k2.length_scale, dtype=float), (self.gp_.X_train_.shape[1],))
            self._fast = (float(k.k1.constant_value), ls.copy(), self.gp_.X_train_ / ls)
        else:
            self._fast = None

    def with_observations(self, X, y) -> GPSurrogate:
        """A copy conditioned on extra observations, hyperparameters and scaling kept.

        Used for fantasies (constant liar): one Cholesky factorisation, no re-optimisation.
        """
        check_is_fitted(self)
        X = np.atleast_2d(np.asarray(X, dtype=float))
        y = np.atleast_1d(np.asarray(y, dtype=float))
        if X.shape[1] != self.n_features_in_ or X.shape[0] != y.shape[0]:
            raise ValueError(f"with_observations: X must be (m, {self.n_features_in_}) and y (m,), "
                             f"got {X.shape} and {y.shape}")
        new = clone(self)
        for k, v in self.__dict__.items():
            if k.endswith("_"):
                setattr(new, k, v)
        Xa = np.vstack([self.X_train_, X])
        ya = np.concatenate([self.y_train_, y])
        nv = getattr(self, "noise_var_", None)
        nv = None if nv is None else np.concatenate([nv, np.zeros(len(y))])     # fantasies: noise-free
        extra = {} if nv is None else {"alpha": JITTER + nv / self.y_scale_**2}
        gp = GaussianProcessRegressor(kernel=self.gp_.kernel_, optimizer=None, normalize_y=False, **extra)
        gp.fit(self._unit(Xa), (ya - self.y_offset_) / self.y_scale_)
        new.gp_, new.X_train_, new.y_train_, new.noise_var_ = gp, Xa, ya, nv
        new._set_fast()
        new.metadata_ = dict(self.metadata_, n_samples=int(len(ya)))
        return new

    # --------------------------------------------------------------- diagnostics
    @property
    def length_scales_(self) -> np.ndarray:
        check_is_fitted(self)
        return np.atleast_1d(self.gp_.kernel_.k1.k2.length_scale).astype(float)

    @property
    def noise_(self) -> float:
        check_is_fitted(self)
        return float(self.gp_.kernel_.k2.noise_level) * self.y_scale_**2

    @property
    def log_marginal_likelihood_(self) -> float:
        check_is_fitted(self)
        return float(self.gp_.log_marginal_likelihood_value_)

    def cross_validate(self, k=5, *, random_state=0) -> CrossValidationReport:
        """k-fold cross-validation of this model's settings on its own training data.

        The folds are refitted with the same parameters and the fitted ``bounds_``.

        Parameters
        ----------
        k : int
            Number of folds, 2 <= k <= n_samples.
        random_state : int or None
            Seed of the fold shuffle.
        """
        check_is_fitted(self)
        n = len(self.y_train_)
        if not isinstance(k, (int, np.integer)) or not 2 <= k <= n:
            raise ValueError(f"k must be an integer with 2 <= k <= n_samples = {n}, got {k!r}")
        pred = np.empty(n)
        std = np.empty(n)
        folds = KFold(n_splits=int(k), shuffle=True, random_state=random_state)
        for train, test in folds.split(self.X_train_):
            m = clone(self).set_params(bounds=self.bounds_, input_names=self.input_names_)
            nv = getattr(self, "noise_var_", None)
            m.fit(self.X_train_[train], self.y_train_[train], noise_var=None if nv is None else nv[train])
            mu, sd = m.predict(self.X_train_[test], return_std=True)
            pred[test] = mu
            std[test] = np.sqrt(sd**2 + m.noise_)
        y = self.y_train_
        err = pred - y
        ss_tot = float(np.sum((y - y.mean()) ** 2))
        r2 = 1.0 - float(np.sum(err**2)) / ss_tot if ss_tot > 0 else float("nan")
        return CrossValidationReport(
            k=int(k),
            n_samples=n,
            rmse=float(np.sqrt(np.mean(err**2))),
            mae=float(np.mean(np.abs(err))),
            max_error=float(np.max(np.abs(err))),
            r2=r2,
            coverage_2sigma=float(np.mean(np.abs(err) <= 2.0 * std)),
            y_true=y.copy(),
            y_pred=pred,
            y_std=std,
        )

    # -------------------------------------------------------------- persistence
    def save(self, path) -> Path:
        """Write the fitted model to ``path`` (data only, no pickle); returns the path.

        The file is an NPZ archive (``numpy.savez_compressed``, written to ``path`` as given; ``.npz``
        is the usual suffix) of plain float arrays (training inputs and targets, scaling bounds,
        kernel hyperparameters) and one JSON text entry ``meta`` (format, constructor parameters,
        input names, target standardisation, kernel parameters as plain numbers, metadata).
        `load` rebuilds the kernel from those numbers and refits the GP with them fixed
        (``optimizer=None``): the predictions equal the saved model's.
        """
        from ._gpfile import write

        check_is_fitted(self)
        return write(self, path)

    @classmethod
    def load(cls, path) -> GPSurrogate:
        """Read a model written by `save` (data only: nothing in the file is executed)."""
        return load(path)


def load(path) -> GPSurrogate:
    """Read a `GPSurrogate` written by `GPSurrogate.save`.

    The file is data only (NPZ read with ``allow_pickle=False``, JSON metadata); the GP is rebuilt
    with the saved hyperparameters held fixed and refitted to the saved training data, so nothing
    from the file is executed. Files of older frbenv versions (joblib, i.e. pickles) and anything
    else are refused (unpickling would run code from the file).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    GPSurrogate

    Raises
    ------
    InputError
        Not a file of `GPSurrogate.save` (e.g. an old joblib pickle).
    FileNotFoundError
        No such file.
    """
    from ._gpfile import read

    return read(path)


def _matern_of_r(r, c, nu):
    """Matérn covariance c·k(r) for ν = 1/2, 3/2, 5/2 (Rasmussen & Williams 2006, eq. 4.17)."""
    if nu == 0.5:
        return c * np.exp(-r)
    if nu == 1.5:
        a = math.sqrt(3.0) * r
        return c * (1.0 + a) * np.exp(-a)
    a = math.sqrt(5.0) * r
    return c * (1.0 + a + a * a / 3.0) * np.exp(-a)


def _pass_on(caught):
    """Re-emit caught warnings, except the white noise reaching its lower bound (a jitter floor)."""
    for w in caught:
        msg = str(w.message)
        if issubclass(w.category, ConvergenceWarning) and "noise_level" in msg and "lower bound" in msg:
            continue
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
