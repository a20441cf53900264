"""Branch switching at a period-doubling point of a branch traced by
`frbenv.bifurcation.arclength.continue_orbits`: the doubled-period orbit (period 2T) born where a
real Floquet multiplier passes −1.

* **Location**: between two orbits whose real negative multiplier lies on either side of −1 (by
  more than their stability tolerance or not), orbits on the hyperplanes ⟨c, x − x_a⟩ = σ of their
  chord c are solved (the corrector from their Jacobians interpolated) and σ is found by the
  Illinois variant of regula falsi on g(σ) = μ(σ) + 1 (μ the real multiplier nearest −1 of each
  orbit's exact monodromy), until |g| < ``PD_G_TOL`` or ``PD_MAX_SOLVES`` solves.
* **Switch**: the doubled system has 2m arcs over 2T. At the period-doubling orbit its Jacobian has
  two null vectors: the doubled primary orbit's tangent, and δ, the Floquet eigenvector v of μ = −1
  (shifted along f(y₀) onto the section) propagated through the arc Jacobians over two periods
  (v, ..., then −v, ...: a cycle of 2T, not of T). The first orbit of the new branch is solved on
  the hyperplane through x* + h w orthogonal to w, w the part of δ orthogonal to the doubled
  tangent (metric of `frbenv.bifurcation.arclength`), h = ``step``: the doubled primary orbit
  lies O(h²) off that hyperplane near x*, so the corrector finds the new orbit. Its tangent points
  along w, away from the primary orbit; it is then continued with the same machinery.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from frbenv.bifurcation.arc_system import _chord, _floquet, _point, _System
from frbenv.model.errors import ConvergenceError, InputError

__all__ = ["PeriodDoubling", "locate_period_doubling", "doubled_start", "period_doubling_points",
           "PD_G_TOL", "PD_MAX_SOLVES"]

#: the period-doubling point is located until |μ + 1| is below this (or PD_MAX_SOLVES solves)
PD_G_TOL = 1e-7
#: corrector solves at most in locating one period-doubling point
PD_MAX_SOLVES = 8
#: corrector runs (each from a fresh exact Jacobian at the best iterate) for the first doubled orbit
PD_RESTARTS = 4
#: a multiplier with |Im μ| above this share of |μ| is complex (as frbenv.bifurcation.events)
COMPLEX_SHARE = 0.05


@dataclasses.dataclass(frozen=True, eq=False)
class PeriodDoubling:
    """A located period-doubling point of a primary orbit (`locate_period_doubling`).

    Attributes
    ----------
    param : float
        The parameter (rpm for the run-up model).
    period : float
        The primary orbit's, s (or the family's time unit).
    multiplier : float
        Real, ≈ −1.
    residual : float
        |μ + 1|.
    solves : int
        Orbit solves spent.
    between : tuple of int
        Indices of the two orbits of the branch it lies between.
    x, tangent : ndarray
        The orbit's unknowns and its unit tangent (for `doubled_start`).
    blocks : tuple of ndarray
        Its scaled arc Jacobians (for `doubled_start`).
    """

    param: float
    period: float
    multiplier: float
    residual: float
    solves: int
    between: tuple
    x: np.ndarray = dataclasses.field(repr=False)
    blocks: tuple = dataclasses.field(repr=False)
    tangent: np.ndarray = dataclasses.field(repr=False)

    def to_json(self) -> dict:
        """The point as JSON-ready numbers (without the orbit)."""
        return {"param": self.param, "period": self.period, "multiplier": self.multiplier,
                "residual": self.residual, "solves": self.solves, "between": list(self.between)}


def _pd_multiplier(mu, trivial: int) -> float:
    """The real multiplier nearest −1 (NaN if none is real and negative), the trivial one left out."""
    rest = np.delete(np.asarray(mu, dtype=complex), trivial)
    real = rest[(np.abs(rest.imag) <= COMPLEX_SHARE * np.abs(rest)) & (rest.real < 0)]
    if real.size == 0:
        return math.nan
    return float(real[np.argmin(np.abs(real + 1.0))].real)


def period_doubling_points(points) -> list[tuple[int, int]]:
    """Where a real multiplier passes −1 along a branch.

    Parameters
    ----------
    points : sequence of ArcPoint
        A branch's orbits (``ArcBranch.points``).

    Returns
    -------
    list of (int, int)
        Index pairs (i, k) of neighbouring orbits with multipliers (no jump between) whose real
        negative multiplier nearest −1 lies on either side of −1.
    """
    known = [i for i, q in enumerate(points) if q.multipliers]
    out = []
    for i, k in zip(known[:-1], known[1:]):
        if any(q.jump for q in points[i + 1:k + 1]):
            continue
        ga = _pd_multiplier(points[i].multipliers, points[i].trivial_index) + 1.0
        gb = _pd_multiplier(points[k].multipliers, points[k].trivial_index) + 1.0
        if math.isfinite(ga) and math.isfinite(gb) and ga * gb < 0:
            out.append((i, k))
    return out


def _exact(sys_, x):
    """(multipliers, trivial index, scaled arc Jacobians, Jacobian) at x."""
    _, J, blocks = sys_.jacobian(x)
    mu, j, _, _ = _floquet(sys_, x, blocks)
    return mu, j, blocks, J


def locate_period_doubling(sys_, points, i: int, k: int, tol: float = 1e-7) -> PeriodDoubling | None:
    """The period-doubling point between two orbits of a branch (module docstring).

    Parameters
    ----------
    sys_ : the branch's extended system (from `frbenv.bifurcation.arclength.first_point`)
    points : sequence of ArcPoint
        The branch's orbits.
    i, k : int
        The two orbits (from `period_doubling_points`).
    tol : float
        Corrector tolerance (scaled Newton step).

    Returns
    -------
    PeriodDoubling or None
        None when a corrector solve fails or an orbit has no real negative multiplier.
    """
    a, b = points[i], points[k]
    chord = _chord(sys_, a, b)
    if chord is None:
        return None
    dx, L, c, row = chord
    ga = _pd_multiplier(a.multipliers, a.trivial_index) + 1.0
    gb = _pd_multiplier(b.multipliers, b.trivial_index) + 1.0
    lo, hi = (0.0, ga, a.x, None), (L, gb, b.x, None)
    best = lo if abs(ga) <= abs(gb) else hi
    solves, side = 0, 0
    Ja, Jb = a.jac, b.jac
    while abs(best[1]) > PD_G_TOL and solves < PD_MAX_SOLVES:
        s0, g0, s1, g1 = lo[0], lo[1], hi[0], hi[1]
        sigma = s0 - g0 * (s1 - s0) / (g1 - g0)
        if not s0 < sigma < s1:
            sigma = 0.5 * (s0 + s1)
        u = sigma / L
        guess = lo[2] + (sigma - s0) / (s1 - s0) * (hi[2] - lo[2])     # between the bracketing orbits
        x, _, _, reason = sys_.correct(guess, row, row @ a.x + sigma, Ja + u * (Jb - Ja), tol)
        solves += 1
        if reason:
            return None
        mu, j, blocks, _ = _exact(sys_, x)
        g = _pd_multiplier(mu, j) + 1.0
        if not math.isfinite(g):
            return None
        cur = (sigma, g, x, blocks)
        if g * g0 < 0:           # the root lies in [s0, σ]
            hi = cur
            if side == -1:
                lo = (lo[0], lo[1] / 2, lo[2], lo[3])      # Illinois: halve the stale end's value
            side = -1
        else:
            lo = cur
            if side == 1:
                hi = (hi[0], hi[1] / 2, hi[2], hi[3])
            side = 1
        if abs(g) < abs(best[1]):
            best = cur
    x = best[2]
    mu, j, blocks, J = _exact(sys_, x)
    m = _pd_multiplier(mu, j)
    _, T, p = sys_.unpack(x)
    return PeriodDoubling(param=p, period=T, multiplier=m, residual=abs(m + 1.0), solves=solves,
                          between=(i, k), x=x.copy(), blocks=tuple(blocks), tangent=sys_.tangent(J, c))


def doubled_start(sys_, pd: PeriodDoubling, *, step: float = 0.02, tol: float = 1e-7, max_iter: int = 15):
    """The first orbit of the doubled-period branch at a period-doubling point (module docstring).

    Parameters
    ----------
    sys_ : the primary branch's extended system
    pd : PeriodDoubling
        From `locate_period_doubling`.
    step : float
        h, the first orbit's distance from the period-doubling orbit (arclength metric; > 0).
    tol, max_iter
        Corrector tolerance and iterations.

    Returns
    -------
    (ArcPoint, system)
        The first orbit (period ≈ 2T, its tangent away from the primary orbit) and the doubled system
        (2m arcs, T_ref doubled), for `frbenv.bifurcation.arclength.continue_orbits`.

    Raises
    ------
    InputError
        For a step that is not positive.
    ConvergenceError
        When the corrector fails.
    """
    if not step > 0:
        raise InputError(f"step must be > 0, got {step!r}")
    fam, m, n, k = sys_.fam, sys_.m, sys_.n, sys_.k
    Y, T, p = sys_.unpack(pd.x)
    Mm = np.eye(n)
    for B in pd.blocks:
        Mm = B @ Mm
    mu, V = np.linalg.eig(Mm)
    v = V[:, int(np.argmin(np.abs(mu + 1.0)))].real
    f = fam.derivative(Y[0], p) / sys_.D
    if abs(f[k]) > 1e-12 * float(np.linalg.norm(f)):
        v = v - v[k] / f[k] * f              # onto the section: a shift along the flow
    sys2 = _System(fam, 2 * m, 2 * sys_.T_ref, sys_.p_ref)
    N2 = sys2.N
    x_d = np.concatenate([pd.x[:m * n], pd.x[:m * n], pd.x[-2:]])      # the primary orbit twice
    delta = np.zeros(N2 + 1)
    d = v.copy()
    for i in range(2 * m):                  # δ over two periods: v, ..., −v, ... (M v = −v)
        delta[i * n:(i + 1) * n] = d
        d = pd.blocks[i % m] @ d
    t = pd.tangent
    t_d = np.concatenate([t[:m * n], t[:m * n], t[-2:]])                # the doubled primary's tangent
    t_d /= sys2.norm(t_d)
    w = delta - sys2.dot(delta, t_d) * t_d
    w /= sys2.norm(w)
    x_g = x_d + step * w
    row = w * sys2.w
    x, it_all = x_g, 0
    for _ in range(PD_RESTARTS):           # near-singular there: fresh Jacobians from the best iterate
        x, J, it, reason = sys2.correct(x, row, row @ x_g, None, tol, max_iter)
        it_all += it
        if not reason:
            break
    it = it_all
    if reason:
        raise ConvergenceError(f"doubled-period orbit at p = {p:.6g}: {reason}")
    return _point(sys2, x, J, 0.0, w, it), sys2
