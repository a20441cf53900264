"""Invariant tori computed directly: an invariant circle of a Poincaré return map, by Newton.

A two-frequency torus of an autonomous flow cuts a section hyperplane ⟨a, y − c⟩ = 0 in a closed
curve u(θ), θ ∈ [0, 2π), on which the return map is a rotation by 2πρ (ρ the rotation number) in
a suitable parametrisation. The curve is represented by N (odd) points u_j = u(θ_j), θ_j = 2πj/N,
and their trigonometric interpolant U(θ); each point has its own return time T_j (s). Unknowns:
u_j (N × n), T_j (N) and ρ; equations (Schilder, Osinga & Vogt, SIAM J. Appl. Dyn. Syst. 4 (2005)
459; Schilder et al., Nonlinear Dyn. 51 (2008) 529, the section form):

* φ_{T_j}(u_j) = U(θ_j + 2πρ) = Σ_i R(ρ)_{ji} u_i (R the interpolant's shift matrix), N n equations;
* ⟨a, u_j − c⟩ = 0, N section conditions;
* the rotation phase Σ_j ⟨∂_θ u⁰(θ_j), u_j − u⁰_j⟩ = 0 against the guess u⁰ (the curve's
  parametrisation is otherwise free up to a shift in θ).

Newton on the square system, the Jacobian exact: ∂φ/∂y from the variational equations (one
integration with them per point), ∂φ/∂T = f(φ), the shift matrix and its ρ-derivative; scaled as
shooting (`frbenv.bifurcation.shooting`, ``Flow.atol`` × 1e4, the times by T̄/size); a trial
step is accepted only if it lowers ‖F‖ (halved up to 6 times). In this parametrisation the return
map is the rigid rotation θ → θ + 2πρ, so θ is uniformly distributed on the torus's section and
the torus's frequencies are exactly f₁ = 1/T̄ (T̄ the mean of the T_j) and f₂ = ρ/T̄, the latter
modulo f₁ (any ρ + k, and −ρ with the orientation reversed, describe the same torus).
`frbenv.bifurcation.torus.settled_torus`'s modulation (the dominant frequency of its whirl
cycles' sizes, one value a cycle) is folded into [0, f₁/2]: the comparable branch here is
``modulation_hz`` = min(ρ, 1 − ρ) f₁. The nodes' residual is zero at convergence by construction;
the truncation error is the **defect** at the midpoints θ_j + π/N (the interpolated curve and
return time mapped once, against the interpolant). Unlike integration, the solve finds unstable tori
too (the synthetic test's repelling torus).

`invariant_circle` is the generic solver on any `frbenv.bifurcation.families.Family` at a fixed
parameter; `invariant_torus` applies it to the run-up model at one speed, from a guess built out of
the section crossings of a long integration (`circle_from_crossings`), and measures the torus's
orbit size at a station (`frbenv.signal.orbit.orbit_size` over samples uniform in time on the
torus, the convention of `settled_torus`'s ``size_m``).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from frbenv.model.checks import real
from frbenv.model.errors import ConvergenceError, InputError

__all__ = ["InvariantCircle", "InvariantTorus", "circle_from_crossings", "invariant_circle",
           "invariant_torus", "shift_matrix"]

#: backtracking halvings of a Newton step that does not lower ‖F‖
HALVINGS = 6


@dataclass(frozen=True)
class InvariantCircle:
    """An invariant circle of a return map (module docstring); state units of the family, s.

    Attributes
    ----------
    points : ndarray (N, n)
        u_j = u(2πj/N) on the section.
    return_times_s : ndarray (N,)
        T_j, s.
    rotation : float
        ρ in [0, 1): the return map is θ → θ + 2πρ.
    mean_return_s : float
        T̄, the mean of the T_j, s (1/f₁).
    residual : float
        max |W(φ_{T_j}(u_j) − U(θ_j + 2πρ))| / max |W(u_j − ū)| at the nodes, W the family's 1/scale.
    defect : float
        The same at the midpoints θ_j + π/N (the truncation error; NaN if not computed).
    tail : float
        Largest amplitude of the highest harmonic over that of the first (smoothness: small when N is
        enough).
    n_points, iterations, integrations : int
        N, Newton iterations, flow integrations spent (with or without variational equations).
    converged : bool
    reason : str
        Why not converged ("" when converged).
    cost_s : float
        CPU time of the solve, s.
    """

    points: np.ndarray
    return_times_s: np.ndarray
    rotation: float
    mean_return_s: float
    residual: float
    defect: float
    tail: float
    n_points: int
    iterations: int
    integrations: int
    converged: bool
    reason: str
    cost_s: float

    def frequencies_hz(self) -> tuple[float, float, float]:
        """(f₁ = 1/T̄, ρ/T̄, min(ρ, 1 − ρ)/T̄), Hz: the whirl, the second frequency on the branch
        k = 0, and the folded branch that a once-a-cycle modulation shows."""
        f1 = 1.0 / self.mean_return_s
        return f1, self.rotation * f1, min(self.rotation, 1.0 - self.rotation) * f1


def shift_matrix(n_points: int, rho: float) -> tuple[np.ndarray, np.ndarray]:
    """(R, dR/dρ): the (N, N) matrix taking the values of a trigonometric interpolant at
    θ_j = 2πj/N to its values at θ_j + 2πρ, and its derivative in ρ (N odd).

    Parameters
    ----------
    n_points : int
        N, odd.
    rho : float
        The shift as a share of a turn.

    Returns
    -------
    (ndarray (N, N), ndarray (N, N))
    """
    N = int(n_points)
    K = (N - 1) // 2
    th = 2 * np.pi * np.arange(N) / N
    d = th[:, None] - th[None, :] + 2 * np.pi * rho
    k = np.arange(1, K + 1)[:, None, None]
    R = (1.0 + 2.0 * np.cos(k * d).sum(axis=0)) / N
    dR = (-4.0 * np.pi * (k * np.sin(k * d)).sum(axis=0)) / N
    return R, dR


def _derivative_matrix(N: int) -> np.ndarray:
    """∂/∂θ of the interpolant at the nodes (N odd)."""
    K = (N - 1) // 2
    th = 2 * np.pi * np.arange(N) / N
    d = th[:, None] - th[None, :]
    k = np.arange(1, K + 1)[:, None, None]
    return (-2.0 * (k * np.sin(k * d)).sum(axis=0)) / N


def _check_n(n_points) -> int:
    if not isinstance(n_points, (int, np.integer)) or n_points < 5 or n_points % 2 == 0:
        raise InputError(f"n_points must be an odd integer >= 5, got {n_points!r}")
    return int(n_points)


def _rotation(Z, rho0):
    """The rotation number near ``rho0`` at which the points Z (K, n), put in the order of kρ mod 1,
    lie along the shortest closed polyline: the conjugating order of points on an invariant circle
    (grids of 1/K², then 1/(20 K²))."""
    K = len(Z)

    def length(r):
        W = Z[np.argsort((np.arange(K) * r) % 1.0)]
        return float(np.linalg.norm(np.diff(W, axis=0, append=W[:1]), axis=1).sum())
    rho = rho0
    for half, step in ((0.05, 1.0 / K ** 2), (2.0 / K ** 2, 0.05 / K ** 2)):
        grid = np.arange(rho - half, rho + half, step)
        lengths = np.array([length(r) for r in grid])
        rho = float(grid[lengths <= lengths.min() * (1 + 1e-12)].mean())
    return rho % 1.0


def circle_from_crossings(points, times_s, n_points: int, scale=None) -> tuple[np.ndarray, np.ndarray, float]:
    """A guess of the invariant circle from K consecutive section crossings of one trajectory on
    (or near) the torus. On an invariant circle the k-th crossing lies at the conjugating angle
    θ_k = θ₀ + 2πkρ: ρ is first estimated from the points' angle in the plane of their two principal
    directions (whitened; the circular mean of its increments), then refined as the ρ at which the
    points put in the order of kρ mod 1 make the shortest closed polyline (a curve, not a scribble);
    the points and the return times are then fitted by least-squares Fourier series in θ_k and sampled
    at θ_j = 2πj/N.

    Parameters
    ----------
    points : array_like (K, n)
        Consecutive crossings, K ≥ 8.
    times_s : array_like (K,)
        Their times, s.
    n_points : int
        N, odd ≥ 5.
    scale : array_like (n,), optional
        State units (default ones).

    Returns
    -------
    (ndarray (N, n), ndarray (N,), float)
        The points, the return times (s) and ρ in [0, 1).

    Raises
    ------
    InputError
        Fewer than 8 crossings, mismatched shapes, times not increasing, a bad ``n_points``.
    """
    N = _check_n(n_points)
    P = np.asarray(points, dtype=float)
    t = np.asarray(times_s, dtype=float)
    if P.ndim != 2 or len(P) < 8 or t.shape != (len(P),) or not np.all(np.isfinite(P)):
        raise InputError("points must be (K, n) finite crossings with K >= 8 and times_s (K,)")
    if not np.all(np.diff(t) > 0):
        raise InputError("times_s must increase")
    D = np.ones(P.shape[1]) if scale is None else np.asarray(scale, dtype=float)
    Z = (P - P.mean(axis=0)) / D
    _, s, Vt = np.linalg.svd(Z, full_matrices=False)
    c1, c2 = Z @ Vt[0] / max(s[0], 1e-300), Z @ Vt[1] / max(s[1], 1e-300)
    rho0 = float(np.angle(np.mean(np.exp(1j * np.diff(np.arctan2(c2, c1))))) / (2 * np.pi)) % 1.0
    rho = _rotation(Z, rho0)
    m = max(1, min((N - 1) // 2, (len(P) - 2) // 4))
    theta = 2 * np.pi * ((np.arange(len(P)) * rho) % 1.0)

    def basis(a):
        cols = [np.ones_like(a)]
        for k in range(1, m + 1):
            cols += [np.cos(k * a), np.sin(k * a)]
        return np.stack(cols, axis=1)

    th = 2 * np.pi * np.arange(N) / N
    U = basis(th) @ np.linalg.lstsq(basis(theta), P, rcond=None)[0]
    T = basis(th) @ np.linalg.lstsq(basis(theta[:-1]), np.diff(t), rcond=None)[0]
    return U, T, rho


def invariant_circle(family, p, points, return_times_s, rotation: float, section, *, tol: float = 1e-8,
                     max_iter: int = 12, defect: bool = True) -> InvariantCircle:
    """The invariant circle of the return map of ``family`` at parameter ``p`` to the hyperplane
    ⟨a, y − c⟩ = 0 near the guess (module docstring). Never raises for a failure to converge:
    ``converged`` False and ``reason`` say why.

    Parameters
    ----------
    family : frbenv.bifurcation.families.Family
        ``arc(y, T, p, jacobian)``, ``derivative(y, p)``, ``n``, ``scale``.
    p : float
        The family's parameter.
    points : array_like (N, n)
        Guess of u_j at θ_j = 2πj/N (N odd ≥ 5), on the section.
    return_times_s : array_like (N,) or float
        Guess of T_j, s.
    rotation : float
        Guess of ρ (a share of a turn).
    section : (array_like (n,), array_like (n,))
        (a, c); a oriented with the flow (⟨a, f⟩ > 0 at the crossings).
    tol : float
        On the scaled Newton step and residual, relative to the circle's size.
    max_iter : int
    defect : bool
        Map the midpoints once after convergence (N integrations) for the truncation error.

    Returns
    -------
    InvariantCircle

    Raises
    ------
    InputError
        Mismatched shapes, an even or too small N, a bad ``tol`` or ``max_iter``.
    """
    c0 = time.process_time()
    U = np.array(points, dtype=float)
    n = int(family.n)
    if U.ndim != 2 or U.shape[1] != n or not np.all(np.isfinite(U)):
        raise InputError(f"points must be a finite (N, {n}) array")
    N = _check_n(len(U))
    T = np.broadcast_to(np.asarray(return_times_s, dtype=float), (N,)).copy()
    if not np.all(np.isfinite(T) & (T > 0)):
        raise InputError("return_times_s must be finite and > 0")
    tol = real(tol, "tol", low=0.0, low_open=True)
    if not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise InputError(f"max_iter must be an integer >= 1, got {max_iter!r}")
    try:
        a, c = (np.asarray(v, dtype=float).reshape(n) for v in section)
    except (TypeError, ValueError):
        raise InputError(f"section must be (a, c), two arrays of length {n}") from None
    scale = np.asarray(family.scale, dtype=float)
    rho = float(rotation)
    a_s = a * scale
    a_s = a_s / np.linalg.norm(a_s)
    Dth = _derivative_matrix(N)
    Z0 = U / scale
    w = (Dth @ Z0).ravel()
    w = w / max(np.linalg.norm(w), 1e-300)
    size = max(1.0, float(np.max(np.abs(Z0 - Z0.mean(axis=0)))))
    t_scale = float(T.mean()) / size
    Nn = N * n
    M_tot = Nn + N + 1
    counted = [0]

    def evaluate(U, T, rho, jac):
        ends = np.empty_like(U)
        blocks = []
        for j in range(N):
            ends[j], Mj = family.arc(U[j], float(T[j]), p, jac)
            counted[0] += 1
            if jac:
                blocks.append(Mj / scale[:, None] * scale[None, :])
        R, dR = shift_matrix(N, rho)
        Z = U / scale
        F = np.empty(M_tot)
        F[:Nn] = (ends / scale - R @ Z).ravel()
        F[Nn:Nn + N] = ((U - c) / scale) @ a_s
        F[-1] = w @ (Z - Z0).ravel()
        if not jac:
            return F, None
        J = np.zeros((M_tot, M_tot))
        J[:Nn, :Nn] = -np.kron(R, np.eye(n))
        for j in range(N):
            r = slice(j * n, (j + 1) * n)
            J[r, r] += blocks[j]
            J[r, Nn + j] = family.derivative(ends[j], p) / scale * t_scale
            J[Nn + j, r] = a_s
        J[:Nn, -1] = -(dR @ Z).ravel()
        J[-1, :Nn] = w
        return F, J

    def result(conv, reason, it, F):
        Z = U / scale
        amp = max(float(np.max(np.abs(Z - Z.mean(axis=0)))), 1e-300)
        res = float(np.max(np.abs(F[:Nn]))) / amp if F is not None else math.nan
        coef = np.fft.rfft(Z, axis=0)
        tail = float(np.max(np.abs(coef[-1])) / max(np.max(np.abs(coef[1])), 1e-300))
        dfc = math.nan
        if conv and defect:
            half = 0.5 / N
            Rh, _ = shift_matrix(N, half)
            Um, Tm = Rh @ U, Rh @ T
            Rm, _ = shift_matrix(N, rho + half)
            try:
                ends = np.array([family.arc(Um[j], float(Tm[j]), p, False)[0] for j in range(N)])
                counted[0] += N
                dfc = float(np.max(np.abs(ends / scale - Rm @ Z))) / amp
            except ConvergenceError:
                pass
        return InvariantCircle(points=U.copy(), return_times_s=T.copy(), rotation=rho % 1.0,
                               mean_return_s=float(T.mean()), residual=res, defect=dfc, tail=tail,
                               n_points=N, iterations=it, integrations=counted[0], converged=conv,
                               reason=reason, cost_s=time.process_time() - c0)

    try:
        F, J = evaluate(U, T, rho, True)
    except ConvergenceError as e:
        return result(False, f"the guess's integration stopped: {e}", 0, None)
    it = 0
    for it in range(1, max_iter + 1):
        try:
            dz = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return result(False, "singular Newton matrix", it, F)
        fn = float(np.linalg.norm(F))
        lam, accepted = 1.0, None
        for trial in range(HALVINGS + 1):
            Un = U + lam * dz[:Nn].reshape(N, n) * scale
            Tn = T + lam * dz[Nn:Nn + N] * t_scale
            rn = rho + lam * dz[-1]
            if np.all(Tn > 0):
                try:
                    Fn, Jn = evaluate(Un, Tn, rn, trial == 0)
                except ConvergenceError:
                    Fn = None
                if Fn is not None and float(np.linalg.norm(Fn)) < fn:
                    accepted = (Un, Tn, rn, Fn, Jn)
                    break
            lam *= 0.5
        if accepted is None:
            return result(False, "no damped Newton step lowers the residual (a guess outside the "
                                 "basin, or no smooth invariant circle there)", it, F)
        U, T, rho, F, Jn = accepted
        step = float(np.max(np.abs(lam * dz)))
        if step < tol * size and float(np.max(np.abs(F))) < 1e2 * tol * size:
            return result(True, "", it, F)
        if Jn is None:
            try:
                F, Jn = evaluate(U, T, rho, True)
            except ConvergenceError as e:
                return result(False, f"{e}", it, F)
        J = Jn
    return result(False, f"no convergence in {max_iter} Newton iterations", it, F)


@dataclass(frozen=True)
class InvariantTorus:
    """The invariant torus of the run-up model at one speed (module docstring); Hz, m, s.

    Attributes
    ----------
    speed_rpm : float
    station : str
    circle : InvariantCircle
        The solve (points: kernel states on the shooting section, the first ring's ẋ = 0 downwards).
    converged : bool
    reason : str
    whirl_hz, rotation, second_hz, modulation_hz : float
        f₁ = 1/T̄; ρ in [0, 1); ρ f₁ (the branch k = 0 of f₂, defined modulo f₁); min(ρ, 1 − ρ) f₁,
        the branch `settled_torus`'s modulation_hz shows. Hz (ρ a share of a turn).
    size_m, guess_size_m : float
        The orbit size at the station over the torus (NaN if not converged) and over the long
        integration that gave the guess, m.
    residual, defect : float
        As `InvariantCircle`.
    n_points, iterations : int
    guess_s, solve_s, size_s : float
        CPU time of the guess (settling and crossings), of the Newton solve and of the size, s.
    """

    speed_rpm: float
    station: str
    circle: InvariantCircle
    converged: bool
    reason: str
    whirl_hz: float
    rotation: float
    second_hz: float
    modulation_hz: float
    size_m: float
    guess_size_m: float
    residual: float
    defect: float
    n_points: int
    iterations: int
    guess_s: float
    solve_s: float
    size_s: float

    def to_json(self) -> dict:
        """A JSON-ready dict (µm for sizes; the circle's points left out)."""
        d = {k: getattr(self, k) for k in ("speed_rpm", "station", "converged", "reason", "whirl_hz",
                                           "rotation", "second_hz", "modulation_hz", "residual",
                                           "defect", "n_points", "iterations", "guess_s", "solve_s",
                                           "size_s")}
        d["size_um"], d["guess_size_um"] = self.size_m * 1e6, self.guess_size_m * 1e6
        return d


class _FlowFamily:
    """A fixed-step `frbenv.nonlinear.flow.Flow` as a `Family` at its own speed (p unused)."""

    def __init__(self, flow, scale):
        self.flow, self.n, self.scale = flow, flow.n, scale

    def arc(self, y, duration, p, jacobian=False):
        if jacobian:
            r, M = self.flow.tangent(y, duration)
        else:
            r, M = self.flow.integrate(y, duration), None
        if not r.completed:
            raise ConvergenceError(f"an integration stopped ({r.stop_reason}, peak eccentricity "
                                   f"{r.peak_eccentricity.max():.3f})")
        return r.y, M

    def derivative(self, y, p):
        return self.flow.derivative(y)


def _crossings(flow, y, period, count, k):
    """``count`` consecutive downward crossings of y[k] = 0 from ``y`` (a whirl of about ``period``
    s): states and times. Raises ConvergenceError if an integration stops."""
    def go(v, dt):
        r = flow.integrate(v, dt)
        if not r.completed:
            raise ConvergenceError(f"the crossings' integration stopped ({r.stop_reason})")
        return r.y
    chunk = period / 16
    pts, ts = [], []
    t, prev = 0.0, np.asarray(y, dtype=float)
    while len(pts) < count:
        nxt = go(prev, chunk)
        if prev[k] > 0 >= nxt[k]:
            tau = chunk * prev[k] / (prev[k] - nxt[k])
            for _ in range(3):                      # Newton on the crossing time
                q = go(prev, tau)
                tau = min(max(tau - q[k] / flow.derivative(q)[k], 0.01 * chunk), 1.5 * chunk)
            q = go(prev, tau)
            pts.append(q)
            ts.append(t + tau)
            prev, t = go(q, 0.75 * period), t + tau + 0.75 * period
        else:
            prev, t = nxt, t + chunk
    return np.array(pts), np.array(ts)


def _torus_size(family, circle, rows, period, arcs=96, per_rev=64):
    """Orbit size (m) at the station of samples uniform in time over the torus: ``arcs`` points of
    the interpolated circle, each integrated over its return time."""
    from frbenv.signal.orbit import orbit_size
    flow = family.flow
    N = circle.n_points
    m = arcs + (arcs % 2 == 0)
    th = np.arange(m) / m
    zs = []
    for s in th:
        R, _ = shift_matrix(N, s)
        u, T = R[0] @ circle.points, float(R[0] @ circle.return_times_s)
        r = flow.integrate(u, T, n_samples=max(8, int(round(per_rev * T / period))) + 1)
        if not r.completed:
            return math.nan
        z = r.rows[:-1, :flow.nm] @ rows.T
        zs.append(z[:, 0] + 1j * z[:, 1])
    return orbit_size(np.concatenate(zs))


def invariant_torus(design, speed_rpm: float, start, *, n_points: int = 21, station: str | None = None,
                    crossings: int = 120, settle_s: float = 0.1, tol: float = 1e-7, max_iter: int = 10,
                    contact_limit: float = 0.98, fixed_step_s: float | None = None) -> InvariantTorus:
    """The invariant torus of ``design`` at ``speed_rpm`` near the whirl settled from the LimitCycle
    ``start`` (an unstable orbit above a Neimark–Sacker point, as `settled_torus` takes it; its ring
    spins scaled to the speed): settle ``settle_s`` s from it (kicked off the orbit as
    `settled_torus` does), ``crossings`` section crossings (the first ring's ẋ = 0 downwards, the
    shooting section), a guess by `circle_from_crossings`, then `invariant_circle` with ``n_points``
    points on the fixed-step model of `frbenv.bifurcation.limit_cycle.limit_cycle` (step
    ``fixed_step_s``, default min(20 µs, 1/12 revolution)). Never raises for a failed solve.

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    speed_rpm : float
        > 0.
    start : LimitCycle
        With a state.
    n_points : int
        N, odd ≥ 5.
    station : str, optional
        Default: the compressor nose, else the first station.
    crossings : int
        ≥ 16.
    settle_s : float
        s, ≥ 0.
    tol : float
    max_iter : int
    contact_limit : float
    fixed_step_s : float, optional
        s.

    Returns
    -------
    InvariantTorus

    Raises
    ------
    InputError
        A bad speed, ``n_points``, ``crossings`` or ``settle_s``, a ``start`` without a state, an
        unknown station.
    """
    from frbenv.bifurcation.limit_cycle import DEFAULT_STEP_S, SHOOT_NEWTON_TOL
    from frbenv.bifurcation.shooting import SCALE_ATOL, section_index
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.result import default_station
    from frbenv.nonlinear.settings import SolverSettings
    from frbenv.signal.orbit import orbit_size
    rpm = real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
    N = _check_n(n_points)
    if not isinstance(crossings, (int, np.integer)) or crossings < 16:
        raise InputError(f"crossings must be an integer >= 16, got {crossings!r}")
    settle_s = real(settle_s, "settle_s", low=0.0)
    if getattr(start, "state", None) is None:
        raise InputError("start must be a LimitCycle with a state (an orbit of the branch)")
    stations = dict(design.stations)
    station = default_station(stations) if station is None else station
    if station not in stations:
        raise InputError(f"station {station!r} is not a station of {design.name!r} ({', '.join(stations)})")
    c0 = time.process_time()
    probe = Flow(design, rpm, contact_limit=contact_limit)
    h = fixed_step_s or min(DEFAULT_STEP_S, probe.period_rev_s / 12.0)
    flow = Flow(design, rpm, contact_limit=contact_limit, solver=SolverSettings(fixed_step_s=h),
                newton_tol=SHOOT_NEWTON_TOL)
    fam = _FlowFamily(flow, flow.atol * SCALE_ATOL)
    rows = flow.station_rows(stations[station])
    k = section_index(flow)
    a = np.zeros(flow.n)
    a[k] = -1.0                                    # downwards through ẋ = 0: the maximum of x
    y = np.array(start.state, dtype=float)
    nm, nr = flow.nm, flow.nr
    y[2 * nm + 4 * nr:] *= rpm / start.speed_rpm
    y[2 * nm] += 1e-3 * design.floating_ring_bearings[0].outer_clearance_m
    period = float(start.period_s)
    nan = math.nan

    def failed(reason, guess_s):
        circ = InvariantCircle(np.zeros((0, flow.n)), np.zeros(0), nan, nan, nan, nan, nan, N, 0, 0,
                               False, reason, 0.0)
        return InvariantTorus(rpm, station, circ, False, reason, nan, nan, nan, nan, nan, nan, nan, nan,
                              N, 0, guess_s, 0.0, 0.0)

    try:
        r = flow.integrate(y, settle_s) if settle_s > 0 else None
        if r is not None and not r.completed:
            raise ConvergenceError(f"settling stopped ({r.stop_reason})")
        P, ts = _crossings(flow, r.y if r is not None else y, period, int(crossings), k)
        rec = flow.integrate(P[0], float(ts[-1] - ts[0]), n_samples=int(64 * (ts[-1] - ts[0]) / period))
        zr = rec.rows[:, :nm] @ rows.T
        guess_size = orbit_size(zr[:, 0] + 1j * zr[:, 1])
    except ConvergenceError as e:
        return failed(f"no guess: {e}", time.process_time() - c0)
    U, T, rho = circle_from_crossings(P, ts, N, fam.scale)
    guess_s = time.process_time() - c0
    circ = invariant_circle(fam, rpm, U, T, rho, (a, np.zeros(flow.n)), tol=tol, max_iter=max_iter)
    c1 = time.process_time()
    size = _torus_size(fam, circ, rows, period) if circ.converged else nan
    size_s = time.process_time() - c1
    f1, f2, fm = circ.frequencies_hz() if circ.converged else (nan, nan, nan)
    return InvariantTorus(speed_rpm=rpm, station=station, circle=circ, converged=circ.converged,
                          reason=circ.reason, whirl_hz=f1, rotation=circ.rotation, second_hz=f2,
                          modulation_hz=fm, size_m=size, guess_size_m=guess_size, residual=circ.residual,
                          defect=circ.defect, n_points=N, iterations=circ.iterations, guess_s=guess_s,
                          solve_s=circ.cost_s, size_s=size_s)
