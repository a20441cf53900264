"""The extended shooting system of pseudo-arclength continuation (`frbenv.bifurcation.arclength`):
unknowns x = (Y/D, T/T_ref, p/p_ref), the residual F of the arcs and the phase condition, its exact
Jacobian (arc Jacobians from the family, ∂/∂T from the field, ∂/∂p from the family's variational
equations where it gives them, else by a forward difference), the
Newton–Broyden corrector, the orbits (`ArcPoint`) with their Floquet multipliers, and the
location of a fold between two orbits."""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from frbenv.model.errors import ConvergenceError

__all__ = ["ArcPoint", "ArcBranch"]

#: corrector iterations before a step is given up (halved)
MAX_CORRECTOR = 12
#: exact Jacobians one corrector may take (a predictor outside the basin: the step is halved instead)
MAX_REFRESH = 1
#: a corrector step that cuts ‖F‖ at least by this factor keeps its (Broyden-updated) matrix
CONTRACTION = 0.5
#: relative forward-difference step of ∂φ/∂p
PARAM_FD_REL = 1e-5
#: the corrector's last exact Jacobian gives the converged orbit's tangent when taken within this
#: (scaled max norm, × the orbit size for the states) of it; its multipliers come from the orbit's own
#: arc Jacobians (measured on the baseline's branch: a matrix taken within 1e-4 moves them by up to
#: 6e-3, median 9e-5, about 100 × the distance)
JAC_REUSE_TOL = 1e-4
#: the corrector's convergence test scales by the orbit size about the equilibrium at a speed within this
#: share of the iterate's (the equilibrium is a Newton solve of its own; at the accepted orbit: exact)
EQ_REUSE_REL = 1e-3
#: ... beyond it, within this share, the line through the two nearest kept equilibria (within twice
#: this share) stands for it there (the equilibrium is smooth in the speed: an error of O(Δp²))
EQ_EXTRAP_REL = 0.05
#: equilibria kept
EQ_CACHE = 64


@dataclass(frozen=True, eq=False)
class ArcPoint:
    """One periodic orbit of a branch (the family's units: rpm and s for the run-up model).

    Attributes
    ----------
    param, period : float
        p and T.
    states : ndarray (m, n)
        The arcs' start states, the first on the section (``y0``).
    s : float
        Arclength from the branch's first orbit (the module's metric).
    dp_ds : float
        dp/ds along the direction of travel (its sign change is a fold).
    multipliers : tuple of complex
        The Floquet multipliers, by decreasing modulus.
    trivial_index : int
    floquet_tol : float
        The stability tolerance used.
    stable : bool
    iterations : int
        Corrector iterations.
    residual : float
        Relative.
    jump : bool
        Reached across a flagged branch jump.
    correction : float
        Distance from its predictor / Δs.
    step, turn : float
        Δs of the step that reached it and the step's turning angle, rad (secant vs predictor,
        tangent vs tangent).
    x, tangent, jac : ndarray
        The unknowns (module docstring), the unit tangent (direction of travel) and the exact
        (N, N+1) Jacobian of F at x.
    """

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
    """A branch traced by `continue_orbits`.

    Attributes
    ----------
    points : tuple of ArcPoint
        In the order traced; ``param`` their parameters.
    folds : tuple of dict
        Located folds: ``param``, ``period``, ``s``, ``after`` (index of the orbit before it).
    jumps : tuple of dict
        Flagged jumps: ``param``, ``index`` of the orbit reached.
    end : str
        Why it ended.
    steps, rejected : int
        Steps accepted and rejected.
    residuals, jacobians : int
        Evaluated.
    wall_s : float
        s.
    max_correction : float
        The largest distance of an accepted orbit from its predictor / Δs.
    rejected_by : dict
        Rejections by cause: "corrector" failed, "jump" bound or "turn" too sharp.
    """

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

    def __init__(self, fam, segments: int, T_ref: float, p_ref: float):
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
        self._eq: dict = {}

    def pack(self, Y, T, p) -> np.ndarray:
        return np.concatenate([(np.asarray(Y) / self.D).ravel(), [T / self.T_ref, p / self.p_ref]])

    def unpack(self, x):
        m, n = self.m, self.n
        return x[:m * n].reshape(m, n) * self.D, float(x[-2] * self.T_ref), float(x[-1] * self.p_ref)

    def norm(self, v) -> float:
        return float(np.sqrt(np.sum(self.w * v * v)))

    def dot(self, a, b) -> float:
        return float(np.sum(self.w * a * b))

    def equilibrium(self, p: float, exact: bool = True) -> np.ndarray:
        """The family's equilibrium at ``p`` (kept); ``exact`` False: one at a speed within
        EQ_REUSE_REL of ``p`` will do, else within EQ_EXTRAP_REL the line through the two nearest
        (not kept)."""
        y = self._eq.get(p)
        if y is None and not exact and self._eq:
            near = sorted(self._eq, key=lambda v: abs(v - p))[:2]
            q = near[0]
            if abs(q - p) <= EQ_REUSE_REL * abs(p):
                y = self._eq[q]
            elif (len(near) == 2 and abs(q - p) <= EQ_EXTRAP_REL * abs(p)
                  and abs(near[1] - p) <= 2 * EQ_EXTRAP_REL * abs(p) and near[1] != q):
                r = (p - q) / (near[1] - q)
                return self._eq[q] + r * (self._eq[near[1]] - self._eq[q])
        if y is None:
            if len(self._eq) >= EQ_CACHE:
                self._eq.pop(next(iter(self._eq)))
            y = self._eq[p] = np.asarray(self.fam.equilibrium(p), dtype=float)
        return y

    def size(self, x, exact: bool = True) -> float:
        """Largest scaled deviation of the section state from the equilibrium (``exact`` False: the
        equilibrium as `equilibrium` with ``exact`` False gives it, for tolerances)."""
        Y, _, p = self.unpack(x)
        return float(np.max(np.abs(Y[0] - self.equilibrium(p, exact)) / self.D))

    def _ends(self, Y, T, p, jacobian, param=False):
        """(arc ends, arc Jacobians, ∂end/∂p of each arc or None); ``param``: with ∂/∂p where the family
        gives it (``arc_with_param``, e.g. the rotor's variational equations)."""
        ends, blocks, dps = np.empty_like(Y), [], []
        with_p = getattr(self.fam, "arc_with_param", None) if param else None
        for i in range(self.m):
            if with_p is not None:
                ends[i], M, dy = with_p(Y[i], T / self.m, p)
                dps.append(dy)
            else:
                ends[i], M = self.fam.arc(Y[i], T / self.m, p, jacobian)
            blocks.append(M)
        return ends, blocks, (dps if dps and all(v is not None for v in dps) else None)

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
        ends, _, _ = self._ends(Y, T, p, False)
        return self._F(Y, ends)

    def jacobian(self, x):
        """(F, J (N, N+1), scaled arc Jacobians) at x, exact (∂/∂p from the family's variational
        equations where it gives them, else by a forward difference)."""
        Y, T, p = self.unpack(x)
        m, n, D = self.m, self.n, self.D
        self.jacobians += 1
        ends, blocks, dps = self._ends(Y, T, p, True, param=True)
        if dps is None:
            dp = PARAM_FD_REL * max(abs(p), abs(self.p_ref))
            ends_p, _, _ = self._ends(Y, T, p + dp, False)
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
            J[r, -1] = (dps[i] if dps is not None else (ends_p[i] - ends[i]) / dp) / D * self.p_ref
        J[m * n, self.k] = 1.0
        return self._F(Y, ends), J, scaled

    def arc_jacobians(self, x) -> tuple[np.ndarray, list]:
        """(F, the scaled arc Jacobians) at x (no ∂/∂p): an orbit's multipliers where its tangent
        comes from a matrix taken near it."""
        Y, T, p = self.unpack(x)
        self.jacobians += 1
        ends, blocks, _ = self._ends(Y, T, p, True)
        return self._F(Y, ends), [B / self.D[:, None] * self.D[None, :] for B in blocks]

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
        size = max(1.0, self.size(x, exact=False))
        mn = self.m * self.n
        return (float(np.max(np.abs(dx[:mn]))) < tol * size and float(np.max(np.abs(dx[mn:]))) < tol
                and float(np.max(np.abs(F))) < 1e3 * tol * size)

    def correct(self, x, row, rhs, J, tol, max_iter=MAX_CORRECTOR):
        """Newton on [F(x); row·x − rhs] = 0 from ``x`` with the (N, N+1) matrix ``J`` (None: exact at
        x; else a chord: the last orbits' exact ones, extrapolated): a Newton step below the tolerance
        is taken without its residual (``last_F`` None); Broyden updates while each step cuts ‖F‖ by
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
            if self.converged(dx, F, x, tol):
                # the step itself is below the tolerance: x + dx is taken without its residual (the
                # orbit's exact Jacobian, taken next, evaluates it)
                self.last_F = None
                return x + dx, J, it, ""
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
        return bool(np.max(d[:mn]) <= JAC_REUSE_TOL * max(1.0, self.size(x, exact=False)) and np.max(d[mn:]) <= JAC_REUSE_TOL)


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


def _chord(sys_, a, b):
    """The chord from orbit ``a`` to orbit ``b`` of one branch: (dx, length in the system's norm, unit
    direction c, the hyperplane row c·w that holds a solve at an arclength along it), or None when the
    two orbits coincide."""
    dx = b.x - a.x
    L = sys_.norm(dx)
    if not L > 0:
        return None
    c = dx / L
    return dx, L, c, c * sys_.w


def _point(sys_, x, J, s, orient, iterations, *, exact=True, jump=False, correction=0.0, step=0.0) -> ArcPoint:
    """An ArcPoint at the converged x; ``exact``: with the exact Jacobian there (the Floquet
    multipliers; for the tangent the corrector's last exact one when taken within JAC_REUSE_TOL), else the
    corrector's (Broyden) matrix gives the tangent and the multipliers are left for later."""
    F = sys_.last_F
    mu, j, ftol, stable = (), -1, math.nan, None
    if exact:
        if sys_.near_exact(x, 0.0):     # its matrix gives the tangent; the multipliers are the orbit's own
            _, J, _ = sys_.exact
            F_own, blocks = sys_.arc_jacobians(x)
            F = F_own if F is None else F
        else:
            F, J, blocks = sys_.jacobian(x)
            sys_.exact = (x.copy(), J, blocks)
        mu, j, ftol, stable = _floquet(sys_, x, blocks)
    Y, T, p = sys_.unpack(x)
    # the tangent: the exact Jacobian's null vector; without it the secant (a Broyden matrix's null
    # vector can be far off the curve's direction)
    t = sys_.tangent(J, orient) if exact else orient / sys_.norm(orient)
    amp = max(sys_.size(x), 1e-300)       # for the relative residual (a reported number: the solved equilibrium)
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
    multipliers and the same signature (`_signature`) and no jump, the orbits between share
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
        if a.multipliers and b.multipliers:      # both exact: their Jacobians interpolated as the chord
            J = a.jac + u * (b.jac - a.jac)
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
