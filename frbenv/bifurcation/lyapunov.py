"""First Lyapunov coefficient of a Hopf point, by finite differences of a vector field.

For ẋ = f(x) with f(x0) = 0 and a simple pair λ = ±iω of A = ∂f/∂x (Kuznetsov, *Elements of
Applied Bifurcation Theory*, 3rd ed., eq. 3.20):

    l1 = Re[ p̄·C(q,q,q̄) − 2 p̄·B(q, A⁻¹B(q,q̄)) + p̄·B(q̄, (2iωI − A)⁻¹B(q,q)) ] / (2ω),

A q = iω q, Aᵀ p = −iω p, p̄·q = 1; B, C the second and third derivatives of f, taken by central
differences along (polarised) directions. l1 < 0: supercritical, l1 > 0: subcritical. The fields:
the run-up model at constant speed (``Flow.derivative``: modes, ring translations, ring spins) for
floating ring designs; for plain journal bearings `plain_bearing_field` (the linear screen's
rotor, nonlinear short-bearing π-films, dead static loads).
"""
from __future__ import annotations

import numpy as np

__all__ = ["first_lyapunov", "jacobian", "plain_bearing_field"]


def jacobian(f, x0, scale, *, e: float = 1e-3) -> np.ndarray:
    """D⁻¹ (∂f/∂x) D at ``x0`` by central differences (D = diag(scale); same eigenvalues).

    Parameters
    ----------
    f : callable
        ``f(x) -> ndarray (n,)``.
    x0, scale : array_like (n,)
        The point and each component's unit.
    e : float
        The difference step, in units of ``scale``.

    Returns
    -------
    ndarray (n, n)
    """
    x0 = np.asarray(x0, dtype=float)
    D = np.asarray(scale, dtype=float)
    n = len(x0)
    A = np.empty((n, n))
    for j in range(n):
        du = np.zeros(n)
        du[j] = e * D[j]
        A[:, j] = (f(x0 + du) - f(x0 - du)) / (2 * e) / D
    return A


def first_lyapunov(f, x0, scale, omega_hint: float, *, h: float = 0.05) -> tuple[float, complex]:
    """(l1, λ) of ``f`` at the equilibrium ``x0`` (``scale``: per-component unit, the coordinates
    are u = (x − x0)/scale; l1 is in these units, only its sign is meaningful). ``omega_hint``
    (rad/s) picks the eigenvalue nearest iω; ``h``: difference step in u (q normalised to 1).

    Parameters
    ----------
    f : callable
        ``f(x) -> ndarray (n,)``, the vector field.
    x0, scale : array_like (n,)
    omega_hint : float
        rad/s.
    h : float

    Returns
    -------
    (float, complex)
        l1 (< 0: supercritical, > 0: subcritical) and the critical eigenvalue λ ≈ iω, 1/s.

    Examples
    --------
    The Hopf normal form ż = iz − z|z|² in x, y (a stable limit cycle is born):

    >>> f = lambda x: np.array([-x[1] - x[0] * (x[0]**2 + x[1]**2), x[0] - x[1] * (x[0]**2 + x[1]**2)])
    >>> l1, lam = first_lyapunov(f, [0.0, 0.0], [1.0, 1.0], omega_hint=1.0)
    >>> bool(l1 < 0), round(lam.imag, 6)
    (True, 1.0)
    """
    x0 = np.asarray(x0, dtype=float)
    D = np.asarray(scale, dtype=float)
    n = len(x0)

    def F(u):
        return f(x0 + D * u) / D

    A = jacobian(f, x0, D)
    lam, V = np.linalg.eig(A)
    up = np.flatnonzero(lam.imag > 0)
    i = up[np.argmin(np.abs(lam[up] - 1j * omega_hint))]
    lc = lam[i]
    q = V[:, i] / V[np.argmax(np.abs(V[:, i])), i]
    lamT, W = np.linalg.eig(A.T)
    p = W[:, np.argmin(np.abs(lamT - np.conj(lc)))]
    p = p / np.conj(np.conj(p) @ q)            # p̄·q = 1
    F0 = F(np.zeros(n))

    def d2(v):
        return (F(h * v) - 2 * F0 + F(-h * v)) / h**2

    def d3(v):
        return (F(2 * h * v) - 2 * F(h * v) + 2 * F(-h * v) - F(-2 * h * v)) / (2 * h**3)

    def Br(a, b):                               # real symmetric bilinear form
        return (d2(a + b) - d2(a - b)) / 4.0

    def Bc(a, b):
        a1, a2, b1, b2 = a.real, a.imag, b.real, b.imag
        return Br(a1, b1) - Br(a2, b2) + 1j * (Br(a1, b2) + Br(a2, b1))

    a, b = q.real, q.imag
    caab = (d3(a + b) - d3(a - b) - 2 * d3(b)) / 6.0
    cabb = (d3(a + b) + d3(a - b) - 2 * d3(a)) / 6.0
    C = d3(a) + cabb + 1j * (caab + d3(b))
    w = lc.imag
    r1 = np.linalg.solve(A, Bc(q, np.conj(q)).real)
    r2 = np.linalg.solve(2j * w * np.eye(n) - A, Bc(q, q))
    val = np.conj(p) @ C - 2 * (np.conj(p) @ Bc(q, r1)) + np.conj(p) @ Bc(np.conj(q), r2)
    return float(val.real / (2 * w)), complex(lc)


def plain_bearing_field(design, speed_rpm: float):
    """(f, x0, scale) of a rotor on plain journal bearings (and linear ones) at ``speed_rpm``:
    state [q, q̇] in the linear screen's (reduced) coordinates, deviations from the static
    equilibrium; each film the short-bearing π-film at its equilibrium position plus q.

    Parameters
    ----------
    design : Design
        On plain journal bearings (and linear ones).
    speed_rpm : float

    Returns
    -------
    (callable, ndarray, ndarray)
        The field f, its equilibrium x0 and the components' scale, for `first_lyapunov`.
    """
    from frbenv.films.short import short_bearing_force
    from frbenv.linear.system import LinearModel, film_equilibria, prepare
    from frbenv.model.units import RPM_TO_RAD_S
    model = LinearModel()
    frozen = prepare(design, model)
    eqs = film_equilibria(frozen, speed_rpm, model)
    omega = speed_rpm * RPM_TO_RAD_S
    M, K = frozen.M, frozen.K
    Cg = frozen.C + omega * frozen.G
    Minv = np.linalg.inv(M)
    nd = M.shape[0]
    films = []
    for b, eq in zip(design.fluid_film_bearings, eqs):
        j = frozen.journal_rows[b.node]
        x_eq = np.asarray(eq.position_m, dtype=float)
        args = (omega, 0.0, eq.viscosity_pa_s, b.journal_radius_m, b.length_m, b.clearance_m)
        f_eq = np.array(short_bearing_force(x_eq[0], x_eq[1], 0.0, 0.0, *args))
        films.append((j, x_eq, args, f_eq))

    def f(u):
        q, v = u[:nd], u[nd:]
        force = -Cg @ v - K @ q
        for j, x_eq, args, f_eq in films:
            fx, fy = short_bearing_force(x_eq[0] + q[j], x_eq[1] + q[j + 1], v[j], v[j + 1], *args)
            force[j] += fx - f_eq[0]
            force[j + 1] += fy - f_eq[1]
        return np.concatenate([v, Minv @ force])

    c = min(b.clearance_m for b in design.fluid_film_bearings)
    scale = np.concatenate([np.full(nd, 1e-2 * c), np.full(nd, 1e-2 * c * omega)])
    return f, np.zeros(2 * nd), scale
