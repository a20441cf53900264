"""Newton multiple shooting for periodic orbits of an autonomous `frbenv.nonlinear.flow.Flow`.

Unknowns: the start states of ``m`` arcs of the orbit (the first on the Poincaré section
``y[k] = 0``, ``k`` the first ring's ẋ) and the period T (s). Equations: each arc φ_{T/m}(y_i)
ends on y_{i+1} (cyclically) and the phase condition. Each arc's Jacobian is the derivative of the
fixed-step discrete flow map from the variational equations integrated beside the state
(`frbenv.nonlinear.flow.Flow.tangent`: one integration an arc; flows without them fall back
to forward differences, one integration per state component); ∂φ/∂T is f(φ)/m. The monodromy is
the product of the arcs' Jacobians. Newton with backtracking on ‖F‖ (a trial is accepted only if
it lowers ‖F‖; none does: a Broyden matrix is replaced by an exact one, an exact one ends the
solve); a full step that cut the residual 3× is followed by a Broyden update, any other by a fresh
Jacobian. Scaled by the flow's absolute tolerances (``Flow.atol``: metres for displacements,
atol × Ω for velocities) times ``SCALE_ATOL``; the period by T₀/max(1, |y₀ − y_eq|) (a relative
change of the period weighs as the same relative change of the orbit).
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from frbenv.model.errors import ConvergenceError

__all__ = ["ShootingResult", "shoot", "section_index", "find_period", "monodromy", "monodromy_variational",
           "trivial_multiplier"]

#: forward-difference step of the monodromy columns, in units of the flow's atol (≈ 1e-10 m)
FD_STEP_ATOL = 1.0
#: the scaled unknowns are y / (atol × this): O(1) for orbits of ~1 µm
SCALE_ATOL = 1e4
#: steps that raise ‖F‖ allowed in a row as probes out of a local minimum of ‖F‖ (watchdog)
WATCHDOG_STEPS = 3
_DEBUG = bool(os.environ.get("FRB_SHOOT_DEBUG"))


@dataclass(frozen=True)
class ShootingResult:
    """A converged (or best) shooting solution: state on the section, period, monodromy.

    Attributes
    ----------
    y0 : ndarray (n,)
        The state on the section, kernel units.
    period_s : float
        s.
    monodromy : ndarray (n, n)
        ∂φ_T/∂y0 in scaled units (the same eigenvalues, the Floquet multipliers, as the raw one).
    residual : float
        ‖W(φ_T(y0) − y0)‖∞ / ‖W(y0 − y_eq)‖∞, W = 1/atol.
    iterations : int
    integrations : int
        Arc integrations spent (finite-difference columns included).
    converged : bool
    reason : str
        Why not converged ("" when converged).
    """

    y0: np.ndarray           # state on the section, kernel units
    period_s: float
    monodromy: np.ndarray    # (n, n) ∂φ_T/∂y0 in scaled units (same eigenvalues as the raw one)
    residual: float          # ‖W(φ_T(y0) − y0)‖∞ / ‖W(y0 − y_eq)‖∞, W = 1/atol
    iterations: int
    integrations: int        # arc integrations spent (finite-difference columns included)
    converged: bool
    reason: str = ""         # why not converged ("" when converged)


def section_index(flow) -> int:
    """State index of the first ring's ẋ (the phase condition ẋ = 0).

    Returns
    -------
    int
    """
    return 2 * flow.nm + 2


def find_period(flow, y, span_s: float, samples: int = 2000) -> tuple[float, float, np.ndarray]:
    """Integrate ``span_s`` from ``y`` and read the whirl period from the first ring's x.

    Returns (period_s, t_max_s, y_end): the mean spacing of upward crossings of x through its
    mean, the time of the largest x within the first period (a point near the section ẋ = 0,
    ẍ < 0), and the end state.

    Returns
    -------
    (float, float, ndarray)

    Raises
    ------
    ConvergenceError
        The integration stopped, or fewer than three upward crossings (no whirl).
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
    """Scaled monodromy D⁻¹ (∂φ_T/∂y0) D by forward differences (n period integrations): the
    fallback of flows without variational equations, and the reference of the tests.

    Returns
    -------
    ndarray (n, n)

    Raises
    ------
    ConvergenceError
        A period integration stopped.
    """
    n = len(y0)
    Mm = np.empty((n, n))
    for j in range(n):
        yp = y0.copy()
        dj = FD_STEP_ATOL * flow.atol[j]
        yp[j] += dj
        Mm[:, j] = (_phi(flow, yp, T) - yT) / scale * (scale[j] / dj)
    return Mm


def monodromy_variational(flow, y0, T, scale) -> tuple[np.ndarray, np.ndarray]:
    """(φ_T(y0), scaled monodromy D⁻¹ (∂φ_T/∂y0) D) from the variational equations integrated
    beside the state (`frbenv.nonlinear.flow.Flow.tangent`; one integration).

    Returns
    -------
    (ndarray (n,), ndarray (n, n))

    Raises
    ------
    ConvergenceError
        The integration stopped.
    """
    r, M = flow.tangent(y0, T)
    if not r.completed:
        raise ConvergenceError(f"shooting at {flow.speed_rpm:g} rpm: a period integration stopped "
                               f"({r.stop_reason}, peak eccentricity {r.peak_eccentricity.max():.3f})")
    return r.y, M / scale[:, None] * scale[None, :]


def trivial_multiplier(flow, y0, Mm, scale) -> tuple[np.ndarray, int, float]:
    """(μ by decreasing modulus, index of the trivial multiplier, its eigenvector's alignment with
    the flow direction f(y0)): the trivial one is the multiplier whose eigenvector is most nearly
    parallel to f(y0) (scaled as the monodromy), |cos| in [0, 1].

    Returns
    -------
    (ndarray of complex, int, float)
    """
    mu, V = np.linalg.eig(Mm)
    order = np.argsort(-np.abs(mu))
    mu, V = mu[order], V[:, order]
    f = flow.derivative(y0) / scale
    cos = np.abs(V.conj().T @ f) / (np.linalg.norm(V, axis=0) * max(np.linalg.norm(f), 1e-300))
    j = int(np.argmax(cos))
    return mu, j, float(cos[j])


def _arcs(flow, Y, T, m, scale, jacobian: bool):
    """Ends of the m arcs from the rows of Y (period T, s) and, with ``jacobian``, each arc's
    scaled Jacobian: variational when the flow supports it (one integration an arc), else forward
    differences (n + 1). Raises ConvergenceError if an integration stops."""
    ends = np.empty_like(Y)
    blocks = []
    for i in range(m):
        if jacobian and flow.tangent_supported:
            ends[i], Mi = monodromy_variational(flow, Y[i], T / m, scale)
            blocks.append(Mi)
        else:
            ends[i] = _phi(flow, Y[i], T / m)
            if jacobian:
                blocks.append(monodromy(flow, Y[i], T / m, ends[i], scale))
    return ends, blocks


def shoot(flow, y0, T0, *, tol: float = 1e-7, max_iter: int = 10, segments: int = 4,
          final_monodromy: bool = True) -> ShootingResult:
    """Newton (multiple) shooting from the guess (``y0`` near the section, ``T0`` s) on ``flow``
    (a fixed-step `frbenv.nonlinear.flow.Flow`), the period cut into ``segments`` arcs
    whose start states are unknowns too (the flow map of one arc is far less nonlinear than
    that of the whole period: a wider Newton basin for the same Jacobian).
    ``tol``: on the scaled Newton step and the relative residual. ``final_monodromy``: take the
    monodromy (the Floquet multipliers) afresh at the converged orbit (one integration with the
    variational equations; else from the last exact Jacobian, an earlier iterate). Never raises
    for a failure to converge: ``converged`` False and ``reason`` say why.

    Parameters
    ----------
    flow : frbenv.nonlinear.flow.Flow
        Fixed-step.
    y0 : ndarray (n,)
        The guess's state, kernel units.
    T0 : float
        The guess's period, s.
    tol : float
    max_iter : int
        Newton iterations.
    segments : int
        Arcs.
    final_monodromy : bool

    Returns
    -------
    ShootingResult
    """
    n, m = flow.n, int(segments)
    k = section_index(flow)
    scale = flow.atol * SCALE_ATOL
    w_eq = flow.y_eq
    T = float(T0)
    N = m * n + 1
    size0 = max(1.0, float(np.max(np.abs(np.asarray(y0) - w_eq) / scale)))
    t_scale = T / size0              # the period unknown T/t_scale: a relative change of T counts
    integrations = 0                 # as the same relative change of the orbit
    Y = np.empty((m, n))
    Y[0] = y0
    try:
        for i in range(1, m):
            Y[i] = _phi(flow, Y[i - 1], T / m)
            integrations += 1
    except ConvergenceError as e:
        return _failed(Y[0], T, n, 0, integrations, f"the start's first period touches: {e}")

    def residual(Y, T, ends):
        F = np.empty(N)
        for i in range(m):
            F[i * n:(i + 1) * n] = (ends[i] - Y[(i + 1) % m]) / scale
        F[m * n] = Y[0, k] / scale[k]
        return F

    def jacobian(Y, T):
        """(arc ends, Newton matrix, monodromy) at (Y, T), counted in ``integrations``."""
        nonlocal integrations
        ends, blocks = _arcs(flow, Y, T, m, scale, True)
        integrations += m * cost
        J = np.zeros((N, N))
        for i in range(m):
            r = slice(i * n, (i + 1) * n)
            J[r, r] = blocks[i]
            c = ((i + 1) % m) * n
            J[r, c:c + n] -= np.eye(n)
            J[r, m * n] = flow.derivative(ends[i]) / scale / m * t_scale
        J[m * n, k] = 1.0
        Mm = np.eye(n)
        for Mi in blocks:
            Mm = Mi @ Mm
        return ends, J, Mm

    cost = 1 if flow.tangent_supported else n + 1       # integrations of one arc's Jacobian
    try:
        ends, J, Mm = jacobian(Y, T)
    except ConvergenceError as e:
        return _failed(Y[0], T, n, 0, integrations, f"the start's first period touches: {e}")
    F = residual(Y, T, ends)
    fresh = True
    watchdog = 0                     # probe steps taken since the best iterate (anchor)
    anchor = None
    converged = False
    reason = f"no convergence in {max_iter} Newton iterations"
    it = 0
    for it in range(1, max_iter + 1):
        if anchor is not None and watchdog >= WATCHDOG_STEPS and float(np.linalg.norm(F)) >= anchor[4]:
            Y, T, ends, F, _, Mm = anchor
            reason = (f"no damped Newton step lowers the residual, nor {WATCHDOG_STEPS} probe steps "
                      "beyond it (a local minimum of ‖F‖, or a start outside the basin)")
            break
        du = np.linalg.solve(J, -F)
        # backtracking on ‖F‖: the period stays positive; a trial ending in contact or not
        # lowering the residual is halved (the flow map is strongly nonlinear near ε ≈ 0.95)
        lam = 1.0
        if T + du[-1] * t_scale <= 0.5 * T:
            lam = 0.5 * T / abs(du[-1] * t_scale)
        f_norm = float(np.linalg.norm(F))
        best = None
        probe = None                          # the best trial that does not lower ‖F‖
        contact = 0
        for _ in range(8):
            Y_new = Y + lam * du[:-1].reshape(m, n) * scale
            T_new = T + lam * du[-1] * t_scale
            try:
                ends_new, _ = _arcs(flow, Y_new, T_new, m, scale, False)
            except ConvergenceError:
                ends_new = None
                contact += 1
            integrations += m
            if ends_new is not None:
                F_new = residual(Y_new, T_new, ends_new)
                fn = float(np.linalg.norm(F_new))
                if fn < f_norm and (best is None or fn < best[4]):
                    best = (Y_new, T_new, ends_new, F_new, fn, lam)
                elif fn >= f_norm and (probe is None or fn < probe[4]):
                    probe = (Y_new, T_new, ends_new, F_new, fn, lam)
                if fn <= (1.0 - 0.25 * lam) * f_norm:
                    break
            lam *= 0.5
        if best is None and not fresh:        # a Broyden matrix that failed: retry with an exact one
            try:
                ends, J, Mm = jacobian(Y, T)
            except ConvergenceError as e:
                reason = f"{e}"
                break
            fresh = True
            continue
        if best is None and probe is not None and watchdog < WATCHDOG_STEPS:
            # watchdog (Chamberlain et al. 1982): a step that raises ‖F‖ is taken only as a probe out
            # of a local minimum of ‖F‖; unless a later iterate gets below the best one within
            # WATCHDOG_STEPS steps, the solve returns to the best iterate and stops there
            if watchdog == 0:
                anchor = (Y, T, ends, F, f_norm, Mm)
            watchdog += 1
            best = probe
        elif best is None:
            if anchor is not None and anchor[4] < f_norm:
                Y, T, ends, F, _, Mm = anchor
            reason = ("every damped Newton step ends in contact" if contact == 8 else
                      "no damped Newton step lowers the residual (a local minimum of ‖F‖, "
                      "or a start outside the basin)")
            break
        elif anchor is not None and best[4] < anchor[4]:
            anchor = None                     # below the best iterate again: the probe worked
            watchdog = 0
        Y_new, T_new, ends_new, F_new, fn_new, lam = best
        scaled = lam * du
        step = float(np.max(np.abs(scaled)))
        if _DEBUG:
            print(f"shoot it {it}: |F| {np.max(np.abs(F)):.3e} -> {np.max(np.abs(F_new)):.3e}, "
                  f"step {step:.3e}, lam {lam:.3f}, T {T_new:.6e}")
        quadratic = lam == 1.0 and fn_new < 0.3 * f_norm
        dF = F_new - F
        Y, T, ends, F = Y_new, T_new, ends_new, F_new
        size = float(np.max(np.abs(Y[0] - w_eq) / scale))
        if step < tol * max(1.0, size) and float(np.max(np.abs(F))) < 1e3 * tol * max(1.0, size):
            converged = True
            reason = ""
            if final_monodromy:
                try:
                    _, _, Mm = jacobian(Y, T)
                except ConvergenceError:
                    pass
            break
        if quadratic:
            # quadratic convergence under way: Broyden's rank-one update is enough
            J = J + np.outer(dF - J @ scaled, scaled) / float(scaled @ scaled)
            fresh = False
        else:
            try:
                ends, J, Mm = jacobian(Y, T)
            except ConvergenceError as e:
                reason = f"{e}"
                break
            fresh = True
    amp = float(np.max(np.abs(Y[0] - w_eq) / flow.atol))
    rel = float(np.max(np.abs(F[:-1]) * SCALE_ATOL)) / max(amp, 1e-300)
    return ShootingResult(y0=Y[0].copy(), period_s=T, monodromy=Mm, residual=rel, iterations=it,
                          integrations=integrations, converged=converged, reason=reason)


def _failed(y0, T, n, it, integrations, reason) -> ShootingResult:
    return ShootingResult(y0=np.array(y0, dtype=float), period_s=float(T), monodromy=np.full((n, n), np.nan),
                          residual=float("nan"), iterations=it, integrations=integrations,
                          converged=False, reason=reason)
