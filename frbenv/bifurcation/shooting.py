"""Newton shooting for periodic orbits of an autonomous :class:`frbenv.nonlinear.flow.Flow`.

Unknowns ``(y0, T)``: the orbit's state on the Poincaré section ``y0[k] = 0`` (``k`` a velocity
component: the first ring's ẋ) and the period T (s). Equations: ``φ_T(y0) − y0 = 0`` and the
phase condition ``y0[k] = 0``. The monodromy ``∂φ_T/∂y0`` is taken by forward differences of
fixed-step integrations (a smooth discrete flow map), one per state component; ``∂φ_T/∂T`` is
``f(φ_T(y0))``. The first Jacobian is exact, later iterations update it by Broyden's rank-one
rule and fall back to a fresh one when the residual stops falling. Everything is scaled by the
flow's absolute tolerances (``Flow.atol``: metres for displacements, atol × Ω for velocities).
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


def shoot(flow, y0, T0, *, tol: float = 1e-7, max_iter: int = 10) -> ShootingResult:
    """Newton shooting from the guess (``y0`` near the section, ``T0`` s) on ``flow``
    (a fixed-step :class:`~frbenv.nonlinear.flow.Flow`); ``tol``: on the scaled Newton step and
    the relative residual. Raises ConvergenceError if an integration stops (contact)."""
    n = flow.n
    k = section_index(flow)
    scale = flow.atol * SCALE_ATOL
    w_eq = flow.y_eq
    y = np.array(y0, dtype=float)
    T = float(T0)
    integrations = 0

    def residual(y, T):
        yT = _phi(flow, y, T)
        F = np.empty(n + 1)
        F[:n] = (yT - y) / scale
        F[n] = y[k] / scale[k]
        return yT, F

    def jacobian(y, T, yT):
        Mm = monodromy(flow, y, T, yT, scale)
        J = np.zeros((n + 1, n + 1))
        J[:n, :n] = Mm - np.eye(n)
        J[:n, n] = flow.derivative(yT) / scale
        J[n, k] = 1.0
        return J, Mm

    yT, F = residual(y, T)
    J, Mm = jacobian(y, T, yT)
    integrations += 1 + n
    converged = False
    it = 0
    for it in range(1, max_iter + 1):
        du = np.linalg.solve(J, -F)
        # backtracking on ‖F‖: the period stays positive, a trial ending in contact or raising
        # the residual is halved (the flow map is strongly nonlinear near ε ≈ 0.95)
        lam = 1.0
        if T + du[n] <= 0.5 * T:
            lam = 0.5 * T / abs(du[n])
        f_norm = float(np.linalg.norm(F))
        best = None
        for _ in range(8):
            y_new = y + lam * du[:n] * scale
            T_new = T + lam * du[n]
            try:
                yT_new, F_new = residual(y_new, T_new)
            except ConvergenceError:
                yT_new = None
            integrations += 1
            if yT_new is not None:
                if best is None or np.linalg.norm(F_new) < np.linalg.norm(best[3]):
                    best = (y_new, T_new, yT_new, F_new, lam)
                if np.linalg.norm(F_new) <= (1.0 - 0.25 * lam) * f_norm:
                    break
            lam *= 0.5
        if best is None:
            raise ConvergenceError(f"shooting at {flow.speed_rpm:g} rpm: every damped Newton step "
                                   "ends in contact")
        y_new, T_new, yT_new, F_new, lam = best
        step = lam * float(np.max(np.abs(du)))
        if _DEBUG:
            print(f"shoot it {it}: |F| {np.max(np.abs(F)):.3e} -> {np.max(np.abs(F_new)):.3e}, "
                  f"step {step:.3e}, lam {lam:.3f}, T {T_new:.6e}")
        s_ = lam * du
        if lam == 1.0 and np.linalg.norm(F_new) < 0.3 * f_norm:
            # quadratic convergence under way: Broyden's rank-one update is enough
            J = J + np.outer(F_new - F - J @ s_, s_) / float(s_ @ s_)
        else:
            J, Mm = jacobian(y_new, T_new, yT_new)
            integrations += n
        y, T, yT, F = y_new, T_new, yT_new, F_new
        amp = float(np.max(np.abs(y - w_eq) / flow.atol))
        rel = float(np.max(np.abs(yT - y) / flow.atol)) / max(amp, 1e-300)
        if step < tol * max(1.0, float(np.max(np.abs(y - w_eq) / scale))) and rel < 1e3 * tol:
            converged = True
            break
    amp = float(np.max(np.abs(y - w_eq) / flow.atol))
    rel = float(np.max(np.abs(yT - y) / flow.atol)) / max(amp, 1e-300)
    return ShootingResult(y0=y, period_s=T, monodromy=Mm, residual=rel, iterations=it,
                          integrations=integrations, converged=converged)
