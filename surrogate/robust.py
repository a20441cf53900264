"""Robust design under manufacturing tolerances: the worst case over a tolerance box.

A design ``x`` is built anywhere in the box ``[x − t, x + t]`` (``t`` the ± tolerance of each
parameter); its robust value is the worst response in that box. `RobustOptimizer` maximises it with
StableOPT (Bogunovic, Scarlett, Jegelka & Cevher 2018, "Adversarially robust optimization with
Gaussian processes", NeurIPS): pick ``x_t = argmax_x min_{δ∈box} UCB(x + δ)``, evaluate at
``x_t + δ_t`` with ``δ_t = argmin_{δ∈box} LCB(x_t + δ)``. The result names the box corners as the
paper on floating-ring clearances does: one letter per parameter, M = the parameter at its minimum
(x − t), X = at its maximum (x + t), first letter = first parameter (MM, MX, XM, XX for inner and
outer clearance).
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from ._common import as_point, check_bounds, derived_seed
from .acquisition import lower_confidence_bound, maximize_acquisition, upper_confidence_bound
from .bo import ScalarDesign
from .gp import GPSurrogate

__all__ = ["RobustOptimizer", "RobustResult", "box_offsets", "corner_names", "tolerance_box",
           "tolerance_corners", "worst_case"]


def _check_tolerance(tolerance, bounds):
    t = np.atleast_1d(np.asarray(tolerance, dtype=float))
    if t.shape == (1,) and bounds.shape[0] > 1:
        t = np.full(bounds.shape[0], t[0])
    if t.shape != (bounds.shape[0],):
        raise ValueError(f"tolerance must have one entry per input ({bounds.shape[0]}), got {t.shape[0]}")
    if not np.all(np.isfinite(t)) or np.any(t < 0):
        raise ValueError(f"tolerance must be finite and >= 0, got {t.tolist()}")
    width = bounds[:, 1] - bounds[:, 0]
    bad = np.flatnonzero(2 * t >= width)
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"tolerance[{i}] = ±{t[i]:g} leaves no room: the box is {width[i]:g} wide")
    return t


def corner_names(d: int) -> list[str]:
    """Corner labels in order: ``MM, MX, XM, XX`` for d = 2 (M = minus tolerance, X = plus).

    Parameters
    ----------
    d : int
        Inputs.

    Returns
    -------
    list of str
        2^d labels.

    Examples
    --------
    >>> corner_names(2)
    ['MM', 'MX', 'XM', 'XX']
    """
    return ["".join(c) for c in itertools.product("MX", repeat=d)]


def tolerance_box(x, tolerance) -> tuple[np.ndarray, np.ndarray]:
    """``(x − t, x + t)``.

    Parameters
    ----------
    x : array (d,)
        Centre, in the inputs' units.
    tolerance : float or array (d,)
        Half-widths t.

    Returns
    -------
    (ndarray, ndarray)
        Lower and upper corners.
    """
    x = np.asarray(x, dtype=float)
    t = np.broadcast_to(np.asarray(tolerance, dtype=float), x.shape)
    return x - t, x + t


def tolerance_corners(x, tolerance) -> dict[str, np.ndarray]:
    """The box's corners by name (``MM``, ``MX``, ``XM``, ``XX`` in 2-D; 2^d in general) and ``centre``.

    Parameters
    ----------
    x : array (d,)
        Centre, in the inputs' units (clearance multipliers for frbenv).
    tolerance : float or array (d,)
        Half-widths.

    Returns
    -------
    dict
        ``{label: point}``, labels of `corner_names`, then ``centre``.

    Examples
    --------
    >>> c = tolerance_corners([1.2, 1.1], 0.05)
    >>> list(c), [round(float(v), 2) for v in c["MX"]]
    (['MM', 'MX', 'XM', 'XX', 'centre'], [1.15, 1.15])
    """
    x = np.asarray(x, dtype=float)
    t = np.broadcast_to(np.asarray(tolerance, dtype=float), x.shape)
    out = {}
    for name in corner_names(x.size):
        sign = np.array([-1.0 if c == "M" else 1.0 for c in name])
        out[name] = x + sign * t
    out["centre"] = x.copy()
    return out


def box_offsets(tolerance, n_per_dim=None, *, max_points=1024) -> np.ndarray:
    """Offsets δ covering the box ``[−t, t]``: a full grid of ``n_per_dim`` levels per input when it
    has at most ``max_points`` points, else corners, face centres, centre and Sobol fill.

    ``n_per_dim`` defaults to 9 in 1-D, 5 in 2-D and 3 above. The grid always holds the corners
    and the centre.

    Parameters
    ----------
    tolerance : float or array (d,)
        Half-widths t.
    n_per_dim : int, optional
        Grid levels per input.
    max_points : int
        Largest full grid.

    Returns
    -------
    ndarray (n, d)
    """
    t = np.atleast_1d(np.asarray(tolerance, dtype=float))
    d = t.size
    if n_per_dim is None:
        n_per_dim = 9 if d == 1 else 5 if d == 2 else 3
    if n_per_dim < 2:
        raise ValueError(f"n_per_dim must be >= 2, got {n_per_dim}")
    if n_per_dim**d <= max_points:
        levels = np.linspace(-1.0, 1.0, int(n_per_dim))
        unit = np.array(list(itertools.product(levels, repeat=d)))
    else:
        corners = np.array(list(itertools.product([-1.0, 1.0], repeat=d)))
        faces = np.vstack([np.eye(d), -np.eye(d)])
        fill = 2.0 * qmc.Sobol(d, scramble=True, seed=0).random_base2(8) - 1.0
        unit = np.vstack([np.zeros((1, d)), corners, faces, fill])
    return unit * t


def worst_case(model: GPSurrogate, X, offsets, *, stat="mean", kappa=2.0):
    """Minimum over ``x + offsets`` of the model's mean, UCB or LCB, for each row of X.

    Returns
    -------
    value : ndarray (n,)
    argmin : ndarray (n,) of int
        Index into ``offsets`` of the worst point.
    """
    X = np.atleast_2d(X)
    n, m = X.shape[0], offsets.shape[0]
    P = (X[:, None, :] + offsets[None, :, :]).reshape(n * m, -1)
    mu, sd = model._predict_unit(model._unit(P), True)
    if stat == "mean":
        v = mu
    elif stat == "ucb":
        v = upper_confidence_bound(mu, sd, kappa=kappa)
    elif stat == "lcb":
        v = lower_confidence_bound(mu, sd, kappa=kappa)
    else:
        raise ValueError(f"stat must be 'mean', 'ucb' or 'lcb', got {stat!r}")
    v = v.reshape(n, m)
    k = np.argmin(v, axis=1)
    return v[np.arange(n), k], k


@dataclass(frozen=True)
class RobustResult:
    """A robust design: its centre, its tolerance box and the box's corners.

    ``worst_case`` is the model's worst posterior mean over the box (maximised sense restored, i.e.
    in the units and sign of the told values); ``predicted`` maps each corner and ``centre`` to the
    model's (mean, std); ``measured`` maps them to evaluated values when a campaign evaluated them.

    Attributes
    ----------
    x : ndarray (d,)
        The centre.
    tolerance : ndarray (d,)
        Half-widths.
    box : (ndarray, ndarray)
        Lower and upper corners.
    corners : dict
        ``{label: point}`` (`tolerance_corners`).
    names : tuple of str
    worst_case : float
    predicted, measured : dict
    n_evaluations : int
    maximize : bool
    """

    x: np.ndarray
    tolerance: np.ndarray
    box: tuple[np.ndarray, np.ndarray]
    corners: dict
    names: tuple[str, ...]
    worst_case: float
    predicted: dict
    n_evaluations: int
    maximize: bool = True
    measured: dict = field(default_factory=dict)

    @property
    def measured_worst_case(self) -> float | None:
        """Worst measured value over corners and centre (None when not measured)."""
        if not self.measured:
            return None
        v = list(self.measured.values())
        return float(min(v) if self.maximize else max(v))

    def as_dict(self) -> dict:
        """JSON-ready view: centre, tolerances, box and corners by input name."""
        named = lambda v: {n: float(a) for n, a in zip(self.names, v)}  # noqa: E731
        return {
            "x": named(self.x),
            "tolerance": named(self.tolerance),
            "box": {"low": named(self.box[0]), "high": named(self.box[1])},
            "corners": {k: named(v) for k, v in self.corners.items()},
            "worst_case": self.worst_case,
            "predicted": {k: {"mean": m, "std": s} for k, (m, s) in self.predicted.items()},
            "measured": dict(self.measured),
        }


class RobustOptimizer(ScalarDesign):
    """StableOPT: maximise the worst case of the response over a ± tolerance box.

    ``ask`` returns the point to *evaluate* (``x_t + δ_t``, inside the full bounds); the robust
    design is `robust_result()`. The designs' centres are confined to ``[low + t, high − t]`` so
    every box lies inside the bounds.

    Parameters
    ----------
    bounds : array-like (d, 2)
        Box of the inputs, in their units.
    tolerance : float or array-like (d,)
        ± tolerance of each input, its units.
    maximize : bool
        Maximise (default) or minimise the response; the worst case is the minimum (or maximum).
    kappa : float
        Confidence width of UCB/LCB, κ = √β.
    n_box : int, optional
        Levels per input of the grid that approximates the min over the box (`box_offsets`).
    **kwargs
        See `SequentialDesign` (``names, n_initial, budget, seed, history, ...``).
    """

    def __init__(self, bounds, tolerance, *, maximize=True, kappa=2.0, n_box=None, target=None, **kwargs):
        b = check_bounds(bounds)
        self.tolerance = _check_tolerance(tolerance, b)
        self.kappa = float(kappa)
        self.offsets = box_offsets(self.tolerance, n_box)
        self.centre_bounds = np.column_stack([b[:, 0] + self.tolerance, b[:, 1] - self.tolerance])
        kwargs.setdefault("n_candidates", 512)
        super().__init__(b, maximize=maximize, target=target, **kwargs)

    @property
    def model(self) -> GPSurrogate:
        if not self._can_model():
            raise ValueError("model: at least two evaluations are needed")
        return self._fit("f", self.X, self.sign * self.y)

    def _centre_search(self, model, stat, seed, x_init=None):
        def fun(X):
            return worst_case(model, X, self.offsets, stat=stat, kappa=self.kappa)[0]
        return maximize_acquisition(fun, self.centre_bounds, seed=seed, n_candidates=self.n_candidates,
                                    n_starts=self.n_starts, x_init=x_init)

    def _propose(self, q, pending, seed):
        model = self.model
        rng = np.random.default_rng(seed)
        out = []
        others = [p for p in pending]
        lie = float(np.mean(model.y_train_))
        for _ in range(q):
            m = model if not others else model.with_observations(np.vstack(others), np.full(len(others), lie))
            xc, _ = self._centre_search(m, "ucb", rng)
            _, k = worst_case(m, xc[None, :], self.offsets, stat="lcb", kappa=self.kappa)
            x = np.clip(xc + self.offsets[int(k[0])], self.bounds[:, 0], self.bounds[:, 1])
            out.append(x)
            others.append(x)
        return np.vstack(out)

    def robust_result(self) -> RobustResult:
        """The design whose worst posterior mean over its box is largest (smallest when minimising)."""
        model = self.model
        X = self.X
        inside = np.all((X >= self.centre_bounds[:, 0]) & (X <= self.centre_bounds[:, 1]), axis=1)
        x_init = X[inside] if inside.any() else None
        xc, v = self._centre_search(model, "mean", derived_seed(self.seed_, 4, len(self._evals)), x_init=x_init)
        corners = tolerance_corners(xc, self.tolerance)
        pts = np.vstack(list(corners.values()))
        mu, sd = model.predict(pts, return_std=True)
        predicted = {k: (float(self.sign * a), float(s)) for k, a, s in zip(corners, mu, sd)}
        return RobustResult(x=xc, tolerance=self.tolerance.copy(), box=tolerance_box(xc, self.tolerance),
                            corners=corners, names=self.names, worst_case=float(self.sign * v),
                            predicted=predicted, n_evaluations=len(self._evals), maximize=self.maximize)

    def robust_value(self, x) -> float:
        """Model's worst posterior mean over the box around ``x`` (units and sign of y)."""
        x = as_point(x, self.d, self.names)
        return float(self.sign * worst_case(self.model, x[None, :], self.offsets, stat="mean")[0][0])
