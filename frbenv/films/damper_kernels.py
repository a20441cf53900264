"""numba kernels of the short squeeze-film damper (`frbenv.films.damper`): force and Jacobians.

Film h = c − x cosθ − y sinθ (journal = ring at (x, y) relative to the housing, no spin); with the
end-seal parameter β the z-integrated pressure is μL³ (n·v)(1/h³ + β/c³), n = (cosθ, sinθ), on the
whole circle (``full``) or where n·v > 0 (π-film). Force on the journal F = −(μRL³/c³) M v:

* full film: M = π (I/s³ + 3 r rᵀ/s⁵) + βπ I,  s² = 1 − |r|², r = (x, y)/c;
* π-film:    M = J + β(π/2) I, J = ∫_arc n nᵀ/H³ dθ the short-bearing kernel's matrix at ω̄ = 0
  (`frbenv.films.short.short_bearing_force_jacobian`).

ε is clamped to ``EPS_MAX`` as in `frbenv.films.short` (finite output for every finite input).
"""
from __future__ import annotations

import math

from numba import njit

from frbenv.films.short import EPS_MAX, clamp_chain_rule, short_bearing_force_jacobian

__all__ = ["sfd_force", "sfd_force_jacobian"]


@njit(cache=True, nogil=True)
def sfd_force_jacobian(x, y, vx, vy, mu, radius, length, clearance, full, seal):
    """Force on the journal and its Jacobians.

    Returns ``fx, fy, dfx_dx, dfx_dy, dfy_dx, dfy_dy, dfx_dvx, dfx_dvy, dfy_dvx, dfy_dvy`` (N, N/m,
    N s/m). ``full``: 2π film (else π-film); ``seal``: β ≥ 0.
    """
    c = clearance
    k3 = mu * radius * length ** 3 / c ** 3
    if not full:
        r = short_bearing_force_jacobian(x, y, vx, vy, 0.0, 0.0, mu, radius, length, c)
        cs = k3 * seal * 0.5 * math.pi
        return (r[0] - cs * vx, r[1] - cs * vy, r[2], r[3], r[4], r[5],
                r[6] - cs, r[7], r[8], r[9] - cs)
    X = x / c
    Y = y / c
    rho = X * X + Y * Y
    f = 1.0
    emax2 = EPS_MAX * EPS_MAX
    if rho > emax2:
        f = EPS_MAX / math.sqrt(rho)
        X *= f
        Y *= f
        rho = emax2
    w = 1.0 / (1.0 - rho)
    w32 = w * math.sqrt(w)
    w52 = w32 * w
    w72 = w52 * w
    pi = math.pi
    mxx = pi * (w32 + 3.0 * w52 * X * X + seal)
    myy = pi * (w32 + 3.0 * w52 * Y * Y + seal)
    mxy = pi * 3.0 * w52 * X * Y
    fx = -k3 * (mxx * vx + mxy * vy)
    fy = -k3 * (mxy * vx + myy * vy)
    rv = X * vx + Y * vy
    # ∂(M v)_i/∂r_k = π[3 r_k w^{5/2} v_i + 15 r_k w^{7/2} r_i (r·v) + 3 w^{5/2} (δ_ik r·v + r_i v_k)]
    kc = -k3 / c * pi
    dxx = kc * (3.0 * X * w52 * vx + 15.0 * X * w72 * X * rv + 3.0 * w52 * (rv + X * vx))
    dxy = kc * (3.0 * Y * w52 * vx + 15.0 * Y * w72 * X * rv + 3.0 * w52 * (X * vy))
    dyx = kc * (3.0 * X * w52 * vy + 15.0 * X * w72 * Y * rv + 3.0 * w52 * (Y * vx))
    dyy = kc * (3.0 * Y * w52 * vy + 15.0 * Y * w72 * Y * rv + 3.0 * w52 * (rv + Y * vy))
    dxx, dxy, dyx, dyy = clamp_chain_rule(dxx, dxy, dyx, dyy, X, Y, f)
    return fx, fy, dxx, dxy, dyx, dyy, -k3 * mxx, -k3 * mxy, -k3 * mxy, -k3 * myy


@njit(cache=True, nogil=True)
def sfd_force(x, y, vx, vy, mu, radius, length, clearance, full, seal):
    """Force on the journal (fx, fy), N; arguments as `sfd_force_jacobian`."""
    r = sfd_force_jacobian(x, y, vx, vy, mu, radius, length, clearance, full, seal)
    return r[0], r[1]
