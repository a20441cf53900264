"""Newton multiple shooting for periodic orbits of an autonomous :class:`frbenv.nonlinear.flow.Flow`.

Unknowns: the start states of ``m`` arcs of the orbit (the first on the Poincaré section
``y[k] = 0``, ``k`` the first ring's ẋ) and the period T (s). Equations: each arc φ_{T/m}(y_i)
ends on y_{i+1} (cyclically) and the phase condition. Each arc's Jacobian is taken by forward
differences of fixed-step integrations (a smooth discrete flow map), one per state component;
∂φ/∂T is f(φ)/m. The monodromy is the product of the arcs' Jacobians. Newton with backtracking on
‖F‖; a full step that cut the residual 3× is followed by a Broyden update, any other by a fresh
Jacobian. Scaled by the flow's absolute tolerances (``Flow.atol``: metres for displacements,
atol × Ω for velocities) times ``SCALE_ATOL``.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from frbenv.model.errors import ConvergenceError

__all__ = ["ShootingResult", "shoot", "section_index", "find_period", "monodromy"]

#: forward-difference step of the monodromy columns, in units of the flow's atol (≈ 1e-10 m)
FD_STEP_ATOL = 1.0
#: the scaled unknowns are y / (atol × this): O(1) for orbits of ~1 µm
SCALE_ATOL = 1e4
_DEBUG = bool(os.environ.get("FRB_SHOOT_DEBUG"))


@dataclass(frozen=True)
class ShootingResult:
    """A converged (or best) shooting solution: state on the section, period, monodromy."""

    y0: np.ndarray           # state on the section, kernel units
    period_s: float
    monodromy: np.ndarray    # (n, n) ∂φ_T/∂y0 in scaled units (same eigenvalues as the raw one)
    residual: float          # ‖W(φ_T(y0) − y0)‖∞ / ‖W(y0 − y_eq)‖∞, W = 1/atol
    iterations: int
    integrations: int        # period integrations spent (monodromy columns included)
    converged: bool


def section_index(flow) -> int:
    """State index of the first ring's ẋ (the phase condition ẋ = 0)."""
    return 2 * flow.nm + 2


def find_period(flow, y, span_s: float, samples: int = 2000) -> tuple[float, float, np.ndarray]:
    """Integrate ``span_s`` from ``y`` and read the whirl period from the first ring's x.

    Returns (period_s, t_max_s, y_end): the mean spacing of upward crossings of x through its
    mean, the time of the largest x within the first period (a point near the section ẋ = 0,
    ẍ < 0), and the end state.
    """
    r = flow.integrate(y, span_s, n_samples=samples)
    if not r.completed:
        raise ConvergenceError(f"period search at {flow.speed_rpm:g} rpm stopped: {r.stop_reason}")
    x = r.rows[:, flow.nm]
    xm = x - x.mean()
    up = np.flatnonzero((xm[:-1] < 0) & (xm[1:] >= 0))
    if len(up) < 3:
        raise ConvergenceError(f"no whirl period found at {flow.speed_rpm:g} rpm in {span_s:g} s")
    tc = r.t_s[up] - xm[up] * (r.t_s[up + 1] - r.t_s[up]) / (xm[up + 1] - xm[up])
    period = float(np.mean(np.diff(tc)))
    first = r.t_s < r.t_s[0] + period
    i = int(np.argmax(np.where(first, x, -np.inf)))
    t_max = float(r.t_s[i])
    if 0 < i < len(x) - 1:                               # parabolic refinement of the maximum
        a, b, c = x[i - 1], x[i], x[i + 1]
        den = a - 2 * b + c
        if den < 0:
            t_max += 0.5 * (a - c) / den * (r.t_s[1] - r.t_s[0])
    return period, t_max, r.y


def _phi(flow, y, T):
    r = flow.integrate(y, T)
    if not r.completed:
        raise ConvergenceError(f"shooting at {flow.speed_rpm:g} rpm: a period integration stopped "
                               f"({r.stop_reason}, peak eccentricity {r.peak_eccentricity.max():.3f})")
    return r.y


def monodromy(flow, y0, T, yT, scale) -> np.ndarray:
    """Scaled monodromy D⁻¹ (∂φ_T/∂y0) D by forward differences (n period integrations)."""
    n = len(y0)
    Mm = np.empty((n, n))
    for j in range(n):
        yp = y0.copy()
        dj = FD_STEP_ATOL * flow.atol[j]
        yp[j] += dj
        Mm[:, j] = (_phi(flow, yp, T) - yT) / scale * (scale[j] / dj)
    return Mm


def shoot(flow, y0, T0, *, tol: float = 1e-7, max_iter: int = 10, segments: int = 4,
          final_monodromy: bool = True) -> ShootingResult:
    """Newton (multiple) shooting from the guess (``y0`` near the section, ``T0`` s) on ``flow``
    (a fixed-step :class:`~frbenv.nonlinear.flow.Flow`), the period cut into ``segments`` arcs
    whose start states are unknowns too (the flow map of one arc is far less nonlinear than
    that of the whole period: a wider Newton basin for the same n integrations per Jacobian).
    ``tol``: on the scaled Newton step and the relative residual. ``final_monodromy``: take the
    monodromy (the Floquet multipliers) afresh at the converged orbit (n more integrations; else
    from the last exact Jacobian, an earlier iterate). Raises ConvergenceError if an integration
    stops (contact) on every damped step."""
    n, m = flow.n, int(segments)
    k = section_index(flow)
    scale = flow.atol * SCALE_ATOL
    w_eq = flow.y_eq
    T = float(T0)
    N = m * n + 1
    # initial arcs from one integration of the guess
    Y = np.empty((m, n))
    Y[0] = y0
    for i in range(1, m):
        Y[i] = _phi(flow, Y[i - 1], T / m)
    integrations = m - 1

    def residual(Y, T):
        ends = np.array([_phi(flow, Y[i], T / m) for i in range(m)])
        F = np.empty(N)
        for i in range(m):
            F[i * n:(i + 1) * n] = (ends[i] - Y[(i + 1) % m]) / scale
        F[m * n] = Y[0, k] / scale[k]
        return ends, F

    def jacobian(Y, T, ends):
        J = np.zeros((N, N))
        blocks = []
        for i in range(m):
            Mi = monodromy(flow, Y[i], T / m, ends[i], scale)
            blocks.append(Mi)
            r = slice(i * n, (i + 1) * n)
            J[r, r] = Mi
            c = ((i + 1) % m) * n
            J[r, c:c + n] -= np.eye(n)
            J[r, m * n] = flow.derivative(ends[i]) / scale / m
        J[m * n, k] = 1.0
        Mm = np.eye(n)
        for Mi in blocks:
            Mm = Mi @ Mm
        return J, Mm

    ends, F = residual(Y, T)
    J, Mm = jacobian(Y, T, ends)
    integrations += m + m * n
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        du = np.linalg.solve(J, -F)
        # backtracking on ‖F‖: the period stays positive, a trial ending in contact or raising
        # the residual is halved (the flow map is strongly nonlinear near ε ≈ 0.95)
        lam = 1.0
        if T + du[-1] <= 0.5 * T:
            lam = 0.5 * T / abs(du[-1])
        f_norm = float(np.linalg.norm(F))
        best = None
        for _ in range(8):
            Y_new = Y + lam * du[:-1].reshape(m, n) * scale
            T_new = T + lam * du[-1]
            try:
                ends_new, F_new = residual(Y_new, T_new)
            except ConvergenceError:
                ends_new = None
            integrations += m
            if ends_new is not None:
                if best is None or np.linalg.norm(F_new) < np.linalg.norm(best[3]):
                    best = (Y_new, T_new, ends_new, F_new, lam)
                if np.linalg.norm(F_new) <= (1.0 - 0.25 * lam) * f_norm:
                    break
            lam *= 0.5
        if best is None:
            raise ConvergenceError(f"shooting at {flow.speed_rpm:g} rpm: every damped Newton step "
                                   "ends in contact")
        Y_new, T_new, ends_new, F_new, lam = best
        step = lam * float(np.max(np.abs(du)))
        if _DEBUG:
            print(f"shoot it {it}: |F| {np.max(np.abs(F)):.3e} -> {np.max(np.abs(F_new)):.3e}, "
                  f"step {step:.3e}, lam {lam:.3f}, T {T_new:.6e}")
        s_ = lam * du
        quadratic = lam == 1.0 and np.linalg.norm(F_new) < 0.3 * f_norm
        dF = F_new - F
        Y, T, ends, F = Y_new, T_new, ends_new, F_new
        size = float(np.max(np.abs(Y[0] - w_eq) / scale))
        if step < tol * max(1.0, size) and float(np.max(np.abs(F))) < 1e3 * tol * max(1.0, size):
            converged = True
            if final_monodromy:
                _, Mm = jacobian(Y, T, ends)
                integrations += m * n
            break
        if quadratic:
            # quadratic convergence under way: Broyden's rank-one update is enough
            J = J + np.outer(dF - J @ s_, s_) / float(s_ @ s_)
        else:
            J, Mm = jacobian(Y, T, ends)
            integrations += m * n
    amp = float(np.max(np.abs(Y[0] - w_eq) / flow.atol))
    rel = float(np.max(np.abs(F[:-1]) * SCALE_ATOL)) / max(amp, 1e-300)
    return ShootingResult(y0=Y[0].copy(), period_s=T, monodromy=Mm, residual=rel, iterations=it,
                          integrations=integrations, converged=converged)
