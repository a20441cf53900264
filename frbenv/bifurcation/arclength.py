"""Pseudo-arclength continuation of periodic orbits in one parameter (the speed), on any family of
autonomous flows: the run-up model (:class:`frbenv.bifurcation.rotor_branch.RotorFamily`) or a plain
Python vector field (:class:`FieldFamily`).

Unknowns ``x = (Y/D, T/T_ref, p/p_ref)``: the start states Y of ``m`` arcs of the orbit (multiple
shooting as :mod:`frbenv.bifurcation.shooting`; D the family's state scale), the period T and the
parameter p. Equations: each arc φ_{T/m}(Y_i; p) ends on Y_{i+1} (cyclically), the phase condition
Y_0[k] = 0 (k = ``Family.section``) and the **pseudo-arclength condition** ⟨t, x − x₀⟩ = Δs, t the
unit secant through the last two orbits (at the first orbit the tangent: the null vector of the
Jacobian), in the metric

    ‖Δx‖² = ‖ΔY/D‖² / (m A²) + (ΔT/T_ref)² + (Δp/p_ref)²

(A: ``Family.amplitude``, a typical orbit size in scaled units; T_ref, p_ref: the first orbit's
period and parameter). On a flat branch Δs ≈ Δp/p_ref.

* **Predictor**: the secant; after a flagged jump, the tangent at the new orbit.
* **Corrector**: Newton on the extended system from the exact Jacobian of the last orbit (arc
  Jacobians from the family's variational equations; ∂/∂p by a forward difference), Broyden updates,
  a fresh Jacobian when a step does not lower the residual; a trial is accepted only if it lowers ‖F‖.
* **Step control**: Δs × min(``NEWTON_TARGET``/iterations, ``ANGLE_TARGET_RAD``/α) (each factor in
  [0.5, 2]; α the angle between successive secants), within [Δs_min, Δs_max].
* **Jumps**: a step is rejected and halved when the corrected orbit lies farther than
  ``CORRECTION_RATIO`` × Δs from its predictor, when the period changes by more than
  ``PERIOD_JUMP_RATIO`` × Δs × T_ref, or when the secant turns by more than ``ANGLE_MAX_RAD``. At
  Δs_min such a step is kept and flagged as a **branch jump** (``ArcPoint.jump``): never a
  bifurcation; the predictor restarts from the tangent.
* **Folds**: the parameter component of the tangent changes sign between two orbits. The fold is
  located on the curve between them (orbits on the hyperplanes ⟨c, x − x_a⟩ = σ along their chord
  c; the extremum of p(σ) from a Hermite cubic, then parabolas through the three nearest solves),
  reported (``ArcBranch.folds``) and passed: the branch continues back.
* **Floquet multipliers** of every orbit from its exact monodromy (the product of the arc
  Jacobians), the trivial one by its eigenvector's alignment with f(y₀), the stability tolerance
  max(FLOQUET_TOL, 3 |μ_trivial − 1|) (as :func:`frbenv.bifurcation.limit_cycle.limit_cycle`).
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np

from frbenv.model.errors import ConvergenceError, InputError

__all__ = ["Family", "FieldFamily", "ArcPoint", "ArcBranch", "first_point", "hopf_start", "continue_orbits",
           "CORRECTION_RATIO", "PERIOD_JUMP_RATIO", "ANGLE_MAX_RAD"]

#: a corrected orbit farther than this × Δs (metric of the module docstring) from its predictor is a jump
CORRECTION_RATIO = 0.5
#: a step whose period change |ΔT|/T_ref exceeds this × Δs is a jump
PERIOD_JUMP_RATIO = 1.0
#: secants that turn by more than this (rad) between two steps: the step is rejected
ANGLE_MAX_RAD = 0.9
#: the step control aims at this angle between successive secants (rad)
ANGLE_TARGET_RAD = 0.45
#: ... and at this many corrector iterations
NEWTON_TARGET = 6
#: corrector iterations before a step is given up (halved)
MAX_CORRECTOR = 12
#: exact Jacobians one corrector may take (a predictor outside the basin: the step is halved instead)
MAX_REFRESH = 1
#: a corrector step that cuts ‖F‖ at least by this factor keeps its (Broyden-updated) matrix
CONTRACTION = 0.5
#: relative forward-difference step of ∂φ/∂p
PARAM_FD_REL = 1e-5
#: the corrector's last exact Jacobian stands for the converged orbit's when taken within this
#: (scaled max norm, × the orbit size for the states) of it (the multipliers then err by ~1e-6)
JAC_REUSE_TOL = 1e-4
#: an orbit smaller than this × Family.amplitude (scaled) has collapsed onto the equilibrium
COLLAPSE_RATIO = 1e-3


class Family:
    """A one-parameter family of autonomous flows ẏ = f(y; p) whose periodic orbits are continued.

    Subclasses set ``n`` (state length), ``section`` (the index k of the phase condition y[k] = 0),
    ``scale`` ((n,) state unit of the Newton unknowns), ``amplitude`` (a typical orbit size in those
    units: the metric's weight of the state) and implement :meth:`arc` and :meth:`derivative`;
    :meth:`equilibrium` (default the origin) and :meth:`field_jacobian` (default central differences)
    are used by :func:`hopf_start`."""

    n: int = 0
    section: int = 0
    scale: np.ndarray = None
    amplitude: float = 1.0

    def arc(self, y, duration, p, jacobian: bool = False):
        """(end state, ∂end/∂y or None): the flow map over ``duration`` from ``y`` at parameter ``p``;
        raises ConvergenceError if the integration stops (a contact)."""
        raise NotImplementedError

    def derivative(self, y, p) -> np.ndarray:
        """f(y; p)."""
        raise NotImplementedError

    def equilibrium(self, p) -> np.ndarray:
        """The equilibrium at ``p`` (its orbits' reference for sizes; default the origin)."""
        return np.zeros(self.n)

    def field_jacobian(self, y, p) -> np.ndarray:
        """∂f/∂y at ``y`` (default: central differences of :meth:`derivative`)."""
        from frbenv.bifurcation.lyapunov import jacobian
        D = np.asarray(self.scale, dtype=float)
        return jacobian(lambda v: self.derivative(v, p), y, D) * D[:, None] / D[None, :]


class FieldFamily(Family):
    """A plain Python vector field ``f(y, p)`` (with its Jacobian ``jacobian(y, p)``, (n, n)) as a
    :class:`Family`: each arc is ``steps_per_arc`` classical Runge–Kutta steps, its Jacobian the exact
    derivative of that discrete map (so the Newton matrix is exact and the multipliers converge with
    it). ``section``: index of the phase condition y[k] = 0; ``scale``: state unit (default ones);
    ``amplitude``: typical orbit size in those units; ``equilibrium(p)`` (default the origin)."""

    def __init__(self, f, jacobian, n: int, *, section: int = 0, scale=None, amplitude: float = 1.0,
                 steps_per_arc: int = 100, equilibrium=None):
        if not callable(f) or not callable(jacobian):
            raise InputError("FieldFamily needs callables f(y, p) and jacobian(y, p)")
        self.n = int(n)
        if not 0 <= int(section) < self.n:
            raise InputError(f"section must index the state (0..{self.n - 1}), got {section!r}")
        self.section = int(section)
        self.scale = np.ones(self.n) if scale is None else np.asarray(scale, dtype=float)
        if self.scale.shape != (self.n,) or not np.all(self.scale > 0):
            raise InputError(f"scale must be {self.n} positive numbers")
        self.amplitude = float(amplitude)
        self.steps = int(steps_per_arc)
        if self.steps < 1:
            raise InputError(f"steps_per_arc must be >= 1, got {steps_per_arc!r}")
        self._f, self._jac, self._eq = f, jacobian, equilibrium

    def derivative(self, y, p) -> np.ndarray:
        """f(y; p)."""
        return np.asarray(self._f(np.asarray(y, dtype=float), p), dtype=float)

    def field_jacobian(self, y, p) -> np.ndarray:
        """The given Jacobian ∂f/∂y."""
        return np.asarray(self._jac(np.asarray(y, dtype=float), p), dtype=float)

    def equilibrium(self, p) -> np.ndarray:
        """The given equilibrium at ``p`` (default the origin)."""
        return np.zeros(self.n) if self._eq is None else np.asarray(self._eq(p), dtype=float)

    def arc(self, y, duration, p, jacobian: bool = False):
        """RK4 over ``duration`` in ``steps_per_arc`` steps, with the exact Jacobian of those steps."""
        f, A = self._f, self._jac
        y = np.array(y, dtype=float)
        h = float(duration) / self.steps
        M = np.eye(self.n) if jacobian else None
        eye = np.eye(self.n)
        with np.errstate(over="ignore", invalid="ignore"):     # a diverging trial: ConvergenceError below
            return self._rk4(y, h, p, M, eye, f, A, jacobian)

    def _rk4(self, y, h, p, M, eye, f, A, jacobian):
        for _ in range(self.steps):
            k1 = f(y, p)
            k2 = f(y + 0.5 * h * k1, p)
            k3 = f(y + 0.5 * h * k2, p)
            k4 = f(y + h * k3, p)
            if jacobian:
                K1 = A(y, p)
                K2 = A(y + 0.5 * h * k1, p) @ (eye + 0.5 * h * K1)
                K3 = A(y + 0.5 * h * k2, p) @ (eye + 0.5 * h * K2)
                K4 = A(y + h * k3, p) @ (eye + h * K3)
                M = (eye + h / 6.0 * (K1 + 2 * K2 + 2 * K3 + K4)) @ M
            y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.all(np.isfinite(y)):
                raise ConvergenceError("FieldFamily: the integration diverged")
        return y, M


@dataclass(frozen=True, eq=False)
class ArcPoint:
    """One periodic orbit of a branch: ``param`` (p), ``period``, ``states`` ((m, n) arc starts; the
    first on the section), ``s`` (arclength from the branch's first orbit, the module's metric),
    ``dp_ds`` (dp/ds along the direction of travel: its sign change is a fold), the Floquet
    ``multipliers`` (by decreasing modulus), ``trivial_index``, ``floquet_tol``, ``stable``,
    corrector ``iterations``, relative ``residual``, ``jump`` (reached across a flagged branch jump)
    and ``correction`` (distance from its predictor / Δs)."""

    param: float
    period: float
    states: np.ndarray = field(repr=False)
    s: float
    dp_ds: float
    multipliers: tuple = field(repr=False)
    trivial_index: int
    floquet_tol: float
    stable: bool
    iterations: int
    residual: float
    jump: bool = False
    correction: float = 0.0
    step: float = 0.0            # Δs of the step that reached it
    turn: float = 0.0            # the step's turning angle (rad): secant vs predictor, tangent vs tangent
    x: np.ndarray = field(default=None, repr=False)          # the unknowns (module docstring)
    tangent: np.ndarray = field(default=None, repr=False)    # unit tangent, direction of travel
    jac: np.ndarray = field(default=None, repr=False)        # exact (N, N+1) Jacobian of F at x

    @property
    def y0(self) -> np.ndarray:
        """The orbit's state on the section."""
        return self.states[0]


@dataclass(frozen=True, eq=False)
class ArcBranch:
    """A branch traced by :func:`continue_orbits`: its ``points`` in the order traced, the located
    ``folds`` (dicts: ``param``, ``period``, ``s``, ``after``: index of the orbit before it), the
    flagged ``jumps`` (dicts: ``param``, ``index`` of the orbit reached), why it ``end``-ed, and the
    work: ``steps`` accepted, ``rejected`` steps (``rejected_by``: "corrector" failed, "jump" bound or
    "turn" too sharp), ``residuals`` and ``jacobians`` evaluated, ``wall_s``; ``max_correction``: the
    largest distance of an accepted orbit from its predictor / Δs."""

    points: tuple
    folds: tuple
    jumps: tuple
    end: str
    steps: int = 0
    rejected: int = 0
    residuals: int = 0
    jacobians: int = 0
    wall_s: float = 0.0
    max_correction: float = 0.0
    rejected_by: dict = field(default_factory=dict)

    @property
    def param(self) -> np.ndarray:
        """The parameter of each orbit."""
        return np.array([q.param for q in self.points])


class _System:
    """The extended shooting system of a family (module docstring) around reference scales."""

    def __init__(self, fam: Family, segments: int, T_ref: float, p_ref: float):
        self.fam, self.m, self.n = fam, int(segments), fam.n
        self.k = fam.section
        self.D = np.asarray(fam.scale, dtype=float)
        self.T_ref, self.p_ref = float(T_ref), float(p_ref)
        self.N = self.m * self.n + 1
        w = np.empty(self.N + 1)
        w[:self.m * self.n] = 1.0 / (self.m * fam.amplitude ** 2)
        w[-2:] = 1.0
        self.w = w
        self.residuals = 0
        self.jacobians = 0
        self.exact = None
        self.last_F = None

    def pack(self, Y, T, p) -> np.ndarray:
        return np.concatenate([(np.asarray(Y) / self.D).ravel(), [T / self.T_ref, p / self.p_ref]])

    def unpack(self, x):
        m, n = self.m, self.n
        return x[:m * n].reshape(m, n) * self.D, float(x[-2] * self.T_ref), float(x[-1] * self.p_ref)

    def norm(self, v) -> float:
        return float(np.sqrt(np.sum(self.w * v * v)))

    def dot(self, a, b) -> float:
        return float(np.sum(self.w * a * b))

    def size(self, x) -> float:
        """Largest scaled deviation of the section state from the equilibrium."""
        Y, _, p = self.unpack(x)
        return float(np.max(np.abs(Y[0] - self.fam.equilibrium(p)) / self.D))

    def _ends(self, Y, T, p, jacobian):
        ends, blocks = np.empty_like(Y), []
        for i in range(self.m):
            ends[i], M = self.fam.arc(Y[i], T / self.m, p, jacobian)
            blocks.append(M)
        return ends, blocks

    def _F(self, Y, ends):
        m, n = self.m, self.n
        F = np.empty(self.N)
        for i in range(m):
            F[i * n:(i + 1) * n] = (ends[i] - Y[(i + 1) % m]) / self.D
        F[-1] = Y[0, self.k] / self.D[self.k]
        return F

    def residual(self, x) -> np.ndarray:
        """F(x); raises ConvergenceError if an arc stops."""
        Y, T, p = self.unpack(x)
        if not T > 0:
            raise ConvergenceError("the period became negative")
        self.residuals += 1
        ends, _ = self._ends(Y, T, p, False)
        return self._F(Y, ends)

    def jacobian(self, x):
        """(F, J (N, N+1), scaled arc Jacobians) at x, exact (∂/∂p by a forward difference)."""
        Y, T, p = self.unpack(x)
        m, n, D = self.m, self.n, self.D
        self.jacobians += 1
        ends, blocks = self._ends(Y, T, p, True)
        dp = PARAM_FD_REL * max(abs(p), abs(self.p_ref))
        ends_p, _ = self._ends(Y, T, p + dp, False)
        J = np.zeros((self.N, self.N + 1))
        scaled = []
        for i in range(m):
            r = slice(i * n, (i + 1) * n)
            B = blocks[i] / D[:, None] * D[None, :]
            scaled.append(B)
            J[r, r] = B
            c = ((i + 1) % m) * n
            J[r, c:c + n] -= np.eye(n)
            J[r, -2] = self.fam.derivative(ends[i], p) / D / m * self.T_ref
            J[r, -1] = (ends_p[i] - ends[i]) / dp / D * self.p_ref
        J[m * n, self.k] = 1.0
        return self._F(Y, ends), J, scaled

    def tangent(self, J, orient) -> np.ndarray:
        """Unit null vector of J (metric), oriented along ``orient``."""
        A = np.vstack([J, orient * self.w])
        rhs = np.zeros(self.N + 1)
        rhs[-1] = 1.0
        try:
            v = np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            v = np.linalg.lstsq(A, rhs, rcond=None)[0]
        v /= self.norm(v)
        return v if self.dot(v, orient) >= 0 else -v

    def converged(self, dx, F, x, tol) -> bool:
        size = max(1.0, self.size(x))
        mn = self.m * self.n
        return (float(np.max(np.abs(dx[:mn]))) < tol * size and float(np.max(np.abs(dx[mn:]))) < tol
                and float(np.max(np.abs(F))) < 1e3 * tol * size)

    def correct(self, x, row, rhs, J, tol, max_iter=MAX_CORRECTOR):
        """Newton on [F(x); row·x − rhs] = 0 from ``x`` with the (N, N+1) matrix ``J`` (None: exact at
        x; else the last orbit's exact one, a chord): Broyden updates while each step cuts ‖F‖ by
        ``CONTRACTION`` or more (a residual costs ~1/10 of an exact Jacobian on the rotor), an exact
        Jacobian when one does not; a trial is accepted only if it lowers ‖F‖. Returns (x, J,
        iterations, reason: "" if converged); ``self.exact`` keeps the last exact (x, J, arc Jacobians)."""
        try:
            F = self.residual(x)
            fresh = J is None
            if fresh:
                F, J, blocks = self.jacobian(x)
                self.exact = (x.copy(), J, blocks)
        except ConvergenceError as e:
            return x, J, 0, f"{e}"
        J = J.copy()
        refreshes = 0
        for it in range(1, max_iter + 1):
            g = np.concatenate([F, [row @ x - rhs]])
            try:
                dx = np.linalg.solve(np.vstack([J, row]), -g)
            except np.linalg.LinAlgError:
                return x, J, it, "singular Newton matrix"
            f0 = float(np.linalg.norm(F))
            taken = None
            for lam in ((1.0, 0.5, 0.25) if fresh else (1.0,)):   # a stale matrix: refresh rather than damp
                xn = x + lam * dx
                try:
                    Fn = self.residual(xn)
                except ConvergenceError:
                    continue
                if float(np.linalg.norm(Fn)) < f0 or self.converged(lam * dx, Fn, xn, tol):
                    taken = (lam, xn, Fn)
                    break
            if taken is None:
                if fresh:
                    return x, J, it, "no Newton step lowers the residual"
                if refreshes >= MAX_REFRESH:
                    return x, J, it, f"no convergence with {MAX_REFRESH} fresh Jacobians"
                refreshes += 1
                try:
                    F, J, blocks = self.jacobian(x)
                except ConvergenceError as e:
                    return x, J, it, f"{e}"
                self.exact = (x.copy(), J.copy(), blocks)
                fresh = True
                continue
            lam, xn, Fn = taken
            step = xn - x
            x, F = xn, Fn
            if self.converged(step, F, x, tol):
                self.last_F = F
                return x, J, it, ""
            if float(np.linalg.norm(Fn)) < CONTRACTION * f0:
                J += np.outer(Fn - g[:-1] - J @ step, step) / float(step @ step)
                fresh = False
            elif refreshes >= MAX_REFRESH:
                return x, J, it, f"no convergence with {MAX_REFRESH} fresh Jacobians"
            else:
                refreshes += 1
                try:
                    F, J, blocks = self.jacobian(x)
                except ConvergenceError as e:
                    return x, J, it, f"{e}"
                self.exact = (x.copy(), J.copy(), blocks)
                fresh = True
        return x, J, max_iter, f"no convergence in {max_iter} corrector iterations"

    def near_exact(self, x, tol) -> bool:
        """Whether the last exact Jacobian was taken within JAC_REUSE_TOL of x (scaled, max norm)."""
        if self.exact is None:
            return False
        d = np.abs(x - self.exact[0])
        mn = self.m * self.n
        return bool(np.max(d[:mn]) <= JAC_REUSE_TOL * max(1.0, self.size(x)) and np.max(d[mn:]) <= JAC_REUSE_TOL)


def _floquet(sys_, x, blocks):
    """(multipliers by decreasing modulus, trivial index, stability tolerance, stable) from the
    scaled arc Jacobians at x."""
    from frbenv.bifurcation.limit_cycle import FLOQUET_TOL, FLOQUET_TRIVIAL_FACTOR
    Mm = np.eye(sys_.n)
    for B in blocks:
        Mm = B @ Mm
    Y, _, p = sys_.unpack(x)
    mu, V = np.linalg.eig(Mm)
    order = np.argsort(-np.abs(mu))
    mu, V = mu[order], V[:, order]
    f = sys_.fam.derivative(Y[0], p) / sys_.D
    cos = np.abs(V.conj().T @ f) / (np.linalg.norm(V, axis=0) * max(float(np.linalg.norm(f)), 1e-300))
    j = int(np.argmax(cos))
    ftol = max(FLOQUET_TOL, FLOQUET_TRIVIAL_FACTOR * abs(mu[j] - 1.0))
    rest = np.delete(mu, j)
    stable = bool(rest.size == 0 or np.max(np.abs(rest)) < 1.0 + ftol)
    return tuple(complex(v) for v in mu), j, float(ftol), stable


def _point(sys_, x, J, s, orient, iterations, *, exact=True, jump=False, correction=0.0, step=0.0) -> ArcPoint:
    """An ArcPoint at the converged x; ``exact``: with the exact Jacobian there (the Floquet
    multipliers; the corrector's last exact one when taken within JAC_REUSE_TOL), else the
    corrector's (Broyden) matrix gives the tangent and the multipliers are left for later."""
    F = sys_.last_F
    mu, j, ftol, stable = (), -1, math.nan, None
    if exact:
        if sys_.near_exact(x, 0.0):
            _, J, blocks = sys_.exact
        else:
            F, J, blocks = sys_.jacobian(x)
            sys_.exact = (x.copy(), J, blocks)
        mu, j, ftol, stable = _floquet(sys_, x, blocks)
    Y, T, p = sys_.unpack(x)
    # the tangent: the exact Jacobian's null vector; without it the secant (a Broyden matrix's null
    # vector can be far off the curve's direction)
    t = sys_.tangent(J, orient) if exact else orient / sys_.norm(orient)
    amp = max(sys_.size(x), 1e-300)
    res = float(np.max(np.abs(F[:-1]))) / amp if F is not None else math.nan
    return ArcPoint(param=p, period=T, states=Y.copy(), s=float(s), dp_ds=float(t[-1] * sys_.p_ref),
                    multipliers=mu, trivial_index=j, floquet_tol=ftol, stable=stable,
                    iterations=int(iterations), residual=res, jump=bool(jump), correction=float(correction),
                    step=float(step), x=x.copy(), tangent=t, jac=J)


def _signature(q: ArcPoint) -> tuple:
    """(real > +1, real < −1, complex) counts of the non-trivial multipliers outside the unit circle
    (beyond the orbit's stability tolerance)."""
    mu = np.delete(np.asarray(q.multipliers, dtype=complex), q.trivial_index)
    out = mu[np.abs(mu) > 1.0 + q.floquet_tol]
    real = np.abs(out.imag) <= 0.05 * np.abs(out)
    return int(np.sum(real & (out.real > 0))), int(np.sum(real & (out.real < 0))), int(np.sum(~real))


def _with_multipliers(sys_, q: ArcPoint) -> ArcPoint:
    """q with its exact Jacobian and Floquet multipliers."""
    _, J, blocks = sys_.jacobian(q.x)
    mu, j, ftol, stable = _floquet(sys_, q.x, blocks)
    return dataclasses.replace(q, multipliers=mu, trivial_index=j, floquet_tol=ftol, stable=stable, jac=J)


def _fill_stability(sys_, pts: list) -> list:
    """Multipliers at every orbit where the stability could change: between two orbits with
    multipliers and the same signature (:func:`_signature`) and no jump, the orbits between share
    their stability (multipliers left empty); elsewhere the middle orbit gets its multipliers, and so
    on down to neighbours."""
    pts = list(pts)
    todo = [i for i, q in enumerate(pts) if q.multipliers]
    if not todo or todo[0] != 0:
        pts[0] = _with_multipliers(sys_, pts[0])
    if not pts[-1].multipliers:
        pts[-1] = _with_multipliers(sys_, pts[-1])
    stack = []
    known = [i for i, q in enumerate(pts) if q.multipliers]
    stack = list(zip(known[:-1], known[1:]))
    while stack:
        i, k = stack.pop()
        if k - i < 2:
            continue
        if _signature(pts[i]) == _signature(pts[k]) and not any(q.jump for q in pts[i + 1:k + 1]):
            for j in range(i + 1, k):
                pts[j] = dataclasses.replace(pts[j], stable=pts[i].stable)
            continue
        mid = (i + k) // 2
        pts[mid] = _with_multipliers(sys_, pts[mid])
        stack += [(i, mid), (mid, k)]
    return pts


def _start_states(fam, y0, T, p, m):
    """The m arc starts of a guess: y0 and its integration over T/m, 2T/m, ..."""
    Y = np.empty((m, fam.n))
    Y[0] = y0
    for i in range(1, m):
        Y[i], _ = fam.arc(Y[i - 1], T / m, p, False)
    return Y


def first_point(family: Family, y0, period, param, *, direction: float = 1.0, segments: int = 4,
                tol: float = 1e-7, max_iter: int = 15, fix: str = "param", value: float | None = None,
                p_ref: float | None = None, T_ref: float | None = None):
    """The first orbit of a branch from a guess (``y0`` near the section, ``period``, ``param``), by
    Newton with ``fix`` held: "param" (p = ``param``: a periodic orbit at that parameter) or an index
    of the state (y0[j] = ``value``: an orbit of that amplitude, p free). Returns (ArcPoint, system)
    with its tangent oriented so that p grows with ``direction`` > 0 (fix "param") or the fixed
    component grows (an index); raises ConvergenceError when Newton fails."""
    m = int(segments)
    p_ref = abs(float(param) if p_ref is None else float(p_ref))
    T_ref = float(period) if T_ref is None else float(T_ref)
    sys_ = _System(family, m, T_ref, p_ref if p_ref > 0 else 1.0)
    Y = _start_states(family, np.asarray(y0, dtype=float), float(period), float(param), m)
    x = sys_.pack(Y, float(period), float(param))
    row = np.zeros(sys_.N + 1)
    if fix == "param":
        row[-1] = 1.0
        rhs = float(param) / sys_.p_ref
        orient = np.zeros(sys_.N + 1)
        orient[-1] = 1.0 if direction >= 0 else -1.0
    else:
        j = int(fix)
        row[j] = 1.0
        rhs = float(value) / sys_.D[j]
        orient = np.zeros(sys_.N + 1)
        orient[j] = 1.0
    x, J, it, reason = sys_.correct(x, row, rhs, None, tol, max_iter)
    if reason:
        raise ConvergenceError(f"first orbit: {reason}")
    return _point(sys_, x, J, 0.0, orient, it), sys_


def hopf_start(family: Family, param, omega, *, amplitude: float = 0.05, segments: int = 4,
               tol: float = 1e-7, max_iter: int = 15):
    """The first orbit of the branch born at a Hopf point near ``param`` (whirl ``omega``, rad/s):
    the equilibrium plus ``amplitude`` × ``Family.amplitude`` along the critical eigenvector of
    ∂f/∂y, solved with that amplitude held and p free (so the orbit is found on whichever side of the
    Hopf point it exists, sub- or supercritical). The tangent points away from the equilibrium.
    Returns (ArcPoint, system); raises ConvergenceError when Newton fails."""
    y_eq = family.equilibrium(param)
    D = np.asarray(family.scale, dtype=float)
    A = family.field_jacobian(y_eq, param)
    lam, V = np.linalg.eig(A / D[:, None] * D[None, :])
    up = np.flatnonzero(lam.imag > 0)
    if up.size == 0:
        raise ConvergenceError("hopf_start: the linearisation has no oscillating mode")
    i = up[np.argmin(np.abs(lam[up] - 1j * omega))]
    q = V[:, i]                                   # scaled units
    k = family.section
    rot = 1j * np.conj(q[k]) / abs(q[k]) if abs(q[k]) > 1e-12 * np.max(np.abs(q)) else 1.0
    v = (q * rot).real                            # v[k] = 0: on the section
    j = int(np.argmax(np.abs(v)))
    v = v / v[j] * amplitude * family.amplitude / math.sqrt(max(np.sum(v * v) / v[j] ** 2, 1.0))
    y0 = y_eq + v * D
    T = 2 * math.pi / float(lam[i].imag)
    return first_point(family, y0, T, param, segments=segments, tol=tol, max_iter=max_iter, fix=str(j),
                       value=float(y0[j]))


def _hermite_extremum(pa, pb, da, db, L) -> float:
    """σ in (0, L) of the extremum of the cubic Hermite through (0, pa, da) and (L, pb, db)."""
    # p(σ) = pa + da σ + c2 σ² + c3 σ³
    c2 = (3 * (pb - pa) / L - 2 * da - db) / L
    c3 = (da + db - 2 * (pb - pa) / L) / L ** 2
    roots = np.roots([3 * c3, 2 * c2, da]) if abs(c3) > 1e-300 else np.array([-da / (2 * c2)])
    roots = [float(r.real) for r in np.atleast_1d(roots) if abs(r.imag) < 1e-12 and 0 < r.real < L]
    return min(roots, key=lambda r: abs(r - L / 2)) if roots else L / 2


def _locate_fold(sys_, a: ArcPoint, b: ArcPoint, tol: float, max_solves: int = 2) -> dict | None:
    """The fold between orbits a and b (their dp/ds of opposite signs): module docstring."""
    dx = b.x - a.x
    L = sys_.norm(dx)
    c = dx / L
    row = c * sys_.w
    slope_a = a.tangent[-1] / max(sys_.dot(a.tangent, c), 1e-3)
    slope_b = b.tangent[-1] / max(sys_.dot(b.tangent, c), 1e-3)
    samples = [(0.0, a.x[-1], a.x), (L, b.x[-1], b.x)]
    sigma = _hermite_extremum(a.x[-1], b.x[-1], slope_a, slope_b, L)
    J = a.jac
    for _ in range(max_solves):
        u = sigma / L                              # Hermite interpolation of the whole state as guess
        h00, h10, h01, h11 = (2 * u ** 3 - 3 * u ** 2 + 1, u ** 3 - 2 * u ** 2 + u, -2 * u ** 3 + 3 * u ** 2,
                              u ** 3 - u ** 2)
        ta = a.tangent / max(sys_.dot(a.tangent, c), 1e-3)
        tb = b.tangent / max(sys_.dot(b.tangent, c), 1e-3)
        guess = h00 * a.x + h10 * L * ta + h01 * b.x + h11 * L * tb
        x, J, _, reason = sys_.correct(guess, row, row @ a.x + sigma, J, tol)
        if reason:
            break
        samples.append((sigma, x[-1], x))
        near = sorted(samples, key=lambda v: abs(v[0] - sigma))[:3]
        (s0, p0, _), (s1, p1, _), (s2, p2, _) = sorted(near, key=lambda v: v[0])
        if len({s0, s1, s2}) < 3:
            break
        coef = np.polyfit([s0, s1, s2], [p0, p1, p2], 2)
        if coef[0] == 0:
            break
        new = float(np.clip(-coef[1] / (2 * coef[0]), 0.0, L))
        if abs(new - sigma) < 1e-6 * L:
            sigma = new
            break
        sigma = new
    best = max(samples, key=lambda v: v[1]) if a.tangent[-1] > 0 else min(samples, key=lambda v: v[1])
    near = sorted(samples, key=lambda v: abs(v[0] - best[0]))[:3]
    ss = sorted(near, key=lambda v: v[0])
    p_fold, s_fold = best[1], best[0]
    if len({v[0] for v in ss}) == 3:
        coef = np.polyfit([v[0] for v in ss], [v[1] for v in ss], 2)
        if coef[0] != 0:
            s_v = -coef[1] / (2 * coef[0])
            if ss[0][0] <= s_v <= ss[-1][0]:
                s_fold, p_fold = float(s_v), float(np.polyval(coef, s_v))
    xf = best[2]
    _, T, _ = sys_.unpack(xf)
    return {"param": float(p_fold * sys_.p_ref), "period": T, "s": float(a.s + s_fold),
            "solves": len(samples) - 2}


def continue_orbits(family: Family, start: ArcPoint, system, p_min: float, p_max: float, *,
                    ds: float = 0.02, ds_min: float = 1e-4, ds_max: float = 0.1, max_points: int = 400,
                    tol: float = 1e-7, on_point=None, locate_folds: bool = True,
                    min_size: float | None = None, exact_every: int = 1, predictor: str = "secant") -> ArcBranch:
    """Follow the branch of periodic orbits from ``start`` (with its ``system``, from
    :func:`first_point` or :func:`hopf_start`) along its tangent, by pseudo-arclength continuation
    (module docstring), until the parameter leaves [``p_min``, ``p_max``] (the last orbit is solved at
    the bound), the orbit collapses onto the equilibrium (its scaled size below ``min_size``, default
    ``COLLAPSE_RATIO`` × ``Family.amplitude``: the branch is back at a Hopf point), ``max_points``
    orbits, a failure of the corrector at ``ds_min``, or ``on_point(point)`` returns a reason to stop
    (e.g. a contact). ``ds``/``ds_min``/``ds_max``: steps in the module's metric. ``exact_every``: the
    exact Jacobian (and the Floquet multipliers) at every that many orbits at least, the corrector's
    Broyden matrix in between; afterwards every orbit where the stability may change gets its
    multipliers (:func:`_fill_stability`), so that each change is bracketed by neighbouring orbits."""
    t0 = time.perf_counter()
    if not p_min < p_max:
        raise InputError(f"p_min {p_min!r} must be below p_max {p_max!r}")
    if not 0 < ds_min <= ds <= ds_max:
        raise InputError(f"steps must satisfy 0 < ds_min <= ds <= ds_max, got {ds_min!r}, {ds!r}, {ds_max!r}")
    if predictor not in ("secant", "tangent"):
        raise InputError(f"predictor must be 'secant' or 'tangent', got {predictor!r}")
    use_tangent = predictor == "tangent"
    sys_ = system
    pts = [start]
    folds, jumps = [], []
    steps = rejected = 0
    max_corr = 0.0
    pred = start.tangent
    end = f"{max_points} orbits"
    lo, hi = p_min / sys_.p_ref, p_max / sys_.p_ref
    since_exact = 0
    rejected_before = 0
    reject_reasons: dict = {}
    stop = on_point(start) if on_point is not None else None
    if stop:
        end = stop
    retried = False                # the tangent predictor tried after the secant failed
    while not stop and len(pts) < max_points:
        a = pts[-1]
        t = a.tangent if retried else pred
        x_pred = a.x + ds * t
        bound = None
        if x_pred[-1] > hi and t[-1] > 0:
            bound = hi
        elif x_pred[-1] < lo and t[-1] < 0:
            bound = lo
        if bound is not None:                     # the last orbit: at the bound exactly
            x_pred = a.x + (bound - a.x[-1]) / (x_pred[-1] - a.x[-1]) * ds * t
            row = np.zeros(sys_.N + 1)
            row[-1] = 1.0
            rhs = bound
        else:
            row = t * sys_.w
            rhs = row @ a.x + ds
        x, J, it, reason = sys_.correct(x_pred, row, rhs, a.jac, tol)
        smallest = ds / 2 < ds_min
        ok = not reason
        if ok:
            dist = sys_.norm(x - x_pred) / ds
            step_len = sys_.norm(x - a.x)
            turn = math.acos(max(-1.0, min(1.0, sys_.dot(x - a.x, t) / max(step_len, 1e-300))))
            jumped = bool(dist > CORRECTION_RATIO or abs(x[-2] - a.x[-2]) > PERIOD_JUMP_RATIO * ds)
            ok = smallest or not (jumped or turn > ANGLE_MAX_RAD)
        if not ok:
            why = "corrector" if reason else ("jump" if jumped else "turn")
            reject_reasons[why] = reject_reasons.get(why, 0) + 1
            if not retried and t is not a.tangent:
                retried = True            # the secant may lead astray after a sharp turn: the tangent
                rejected += 1
                continue
            retried = False
            if not smallest:
                ds /= 2
                rejected += 1
                continue
            end = (f"continuation stopped: the corrector fails at the smallest step ({reason or 'no orbit'}) "
                   f"near p = {a.param:.6g}")
            break
        retried = False
        exact = jumped or bound is not None or since_exact + 1 >= exact_every or sys_.near_exact(x, 0.0)
        # the new tangent points along the step; across a jump, along the old tangent
        orient = a.tangent if jumped else (x - a.x) / max(step_len, 1e-300)
        try:
            b = _point(sys_, x, J, a.s + step_len, orient, it, exact=exact, jump=jumped, correction=dist,
                       step=ds)
        except ConvergenceError as e:
            end = f"continuation stopped: the Jacobian at p = {x[-1] * sys_.p_ref:.6g} fails ({e})"
            break
        since_exact = 0 if exact else since_exact + 1
        turn = max(turn, math.acos(max(-1.0, min(1.0, sys_.dot(a.tangent, b.tangent)))))
        dp = x[-1] - a.x[-1]
        hidden = a.tangent[-1] * b.tangent[-1] > 0 and dp * a.tangent[-1] < 0 and not smallest
        if hidden or (turn > ANGLE_MAX_RAD and not smallest):
            # p moved against both end tangents (a fold pair inside the step), or the tangent turned
            # more than a step can follow: halve
            reject_reasons["turn"] = reject_reasons.get("turn", 0) + 1
            ds /= 2
            rejected += 1
            continue
        b = dataclasses.replace(b, turn=float(turn))
        steps += 1
        if b.jump:
            jumps.append({"param": b.param, "index": len(pts), "from_param": a.param,
                          "period_change": float(b.period / a.period - 1.0), "correction": dist})
        else:
            max_corr = max(max_corr, dist)
            if locate_folds and a.dp_ds * b.dp_ds < 0 and not a.jump:
                fold = _locate_fold(sys_, a, b, tol)
                if fold is not None:
                    fold["after"] = len(pts) - 1
                    folds.append(fold)
        pts.append(b)
        # the secant predicts the next step, unless the curve turned away from it within this step
        secant = (x - a.x) / max(step_len, 1e-300)
        pred = b.tangent if (use_tangent or b.jump or sys_.dot(secant, b.tangent) < math.cos(ANGLE_TARGET_RAD)) \
            else secant
        stop = on_point(b) if on_point is not None else None
        if stop:
            end = stop
            break
        if bound is not None:
            end = "upper parameter bound reached" if bound == hi else "lower parameter bound reached"
            break
        if sys_.size(x) < (COLLAPSE_RATIO * family.amplitude if min_size is None else min_size):
            end = "the orbit collapsed onto the equilibrium (back at a Hopf point)"
            break
        f_it = min(1.0, max(0.5, NEWTON_TARGET / max(it, 1)))       # many iterations: shrink
        f_ang = min(2.0, max(0.5, ANGLE_TARGET_RAD / max(turn, 1e-6)))  # the turn sets the growth
        grow = max(0.5, f_it * f_ang)
        if rejected > rejected_before:            # no growth right after a rejected step
            grow = min(grow, 1.0)
        rejected_before = rejected
        ds = min(ds_max, max(ds_min, ds * grow))
    pts = _fill_stability(sys_, pts)
    return ArcBranch(points=tuple(pts), folds=tuple(folds), jumps=tuple(jumps), end=end, steps=steps,
                     rejected=rejected, residuals=sys_.residuals, jacobians=sys_.jacobians,
                     wall_s=time.perf_counter() - t0, max_correction=max_corr, rejected_by=reject_reasons)
