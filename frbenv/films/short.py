"""Short-bearing (Ocvirk) π-film kernels: force, analytic Jacobians, friction torques.

All kernels are ``numba.njit(cache=True, nogil=True)``, take and return plain floats, allocate
nothing, and are callable from Python and from other numba code.

Conventions (docs/architecture.md, docs/validation.md §1): the journal centre is at (x, y) relative to the
bearing centre, moving at (vx, vy); the journal surface spins at ``omega_journal``, the bearing
surface at ``omega_bearing`` (rad/s, positive from +x toward +y); ω̄ = Ω_j + Ω_b. The film is
h(θ) = c − x cosθ − y sinθ and the pressure

    p(θ, z) = 3μ/h³ · (L²/4 − z²) · max(0, ω̄(y cosθ − x sinθ) + 2(ẋ cosθ + ẏ sinθ)).

Forces are the force the film exerts ON THE JOURNAL, F = −R ∫∫ p (cosθ, sinθ) dz dθ.

Closed form
-----------
With X = x/c, Y = y/c, Ẋ = ẋ/c, Ẏ = ẏ/c, the squeeze-plus-wedge term is a·n(θ) with
a = (ω̄Y + 2Ẋ, 2Ẏ − ω̄X) and n = (cosθ, sinθ). It is positive on exactly half the circle,
θ ∈ [α, α + π], α = atan2(a₂, a₁) + π in the notation of docs/validation.md §1
(a₁ = ω̄X − 2Ẏ, a₂ = ω̄Y + 2Ẋ); the middle of that arc is the unit vector t = a/|a|,
so no trigonometric function of α is ever evaluated (and a₂ = 0 needs no special case).
After the z-integration (L³/6),

    F = −k ∫_α^{α+π} n (n·a) / H³ dθ = −k J a,      k = μ R L³ / (2c²),  H = h/c,

and J = ½ ∇∇Φ with Φ(r) = ∫_α^{α+π} dθ / (1 − r·n) = (2/s)(π/2 + atan(q/s)),
s = √(1 − ε²), q = r·t (α held fixed). Writing Φ(ρ, q) with ρ = |r|², w = 1/s², D = s² + q²:

    Φ_ρ  = q w/D + T w^{3/2},                 T = π/2 + atan2(q, s),
    Φ_ρρ = 1.5 q w²/D + q w/D² + 1.5 T w^{5/2},
    Φ_ρρρ = 3.75 q w³/D + 2.5 q w²/D² + 2 q w/D³ + 3.75 T w^{7/2},
    Φ_ρq = 2/D²,  Φ_qq = −4q/D²,  Φ_ρρq = 4/D³,  Φ_ρqq = −8q/D³,  Φ_qqq = −4/D² + 16q²/D³,

    J = Φ_ρ I + 2Φ_ρρ r rᵀ + Φ_ρq (r tᵀ + t rᵀ) + ½ Φ_qq t tᵀ,
    F = −(k|a|/2) (c_t t + c_r r),  c_t = 2q w/D + 2T w^{3/2},
                                    c_r = 6q²w²/D + 4q²w/D² + 6qT w^{5/2} + 4/D².

Because n·a vanishes at both ends of the arc, moving the arc (α depends on the state) does
not change F to first order, so the Jacobians are exact without differentiating α:

    ∂F/∂Ẋ = −2k J,   ∂F/∂ω̄ = −k J (Y, −X),
    ∂F/∂X = −k [J P + ½|a| M],  P = [[0, ω̄], [−ω̄, 0]],
    M = c_r I + (8qΦ_ρρρ + 16/D³) r rᵀ + (4/D²) t tᵀ + 4Φ_ρρ (r tᵀ + t rᵀ).

Validity and contact
--------------------
The film model is valid for ε = |r|/c < 1. Inside the kernels ε is clamped to ``EPS_MAX``
(the state is projected radially onto ε = EPS_MAX, the velocity is kept), so every kernel
returns finite numbers for every finite input, including at and beyond contact; the position
Jacobians are those of the clamped function (zero radial stiffness beyond EPS_MAX). Callers
(run-up, equilibrium) check ε themselves and report contact. At |a| = 0 (journal centred and
at rest, or ω̄ = 0 and at rest) the force is zero and the Jacobians use t = (1, 0): F is not
differentiable there in general.

References
----------
Adiletta, Guido & Rossi (1996), Nonlinear Dynamics 10 (Cartesian closed form);
van de Vrande (2001), TU Eindhoven (polar I-integrals); docs/validation.md §1, §2, §4.
"""
from __future__ import annotations

import math

from numba import njit

__all__ = [
    "EPS_MAX",
    "short_bearing_force",
    "short_bearing_force_jacobian",
    "film_torques",
    "couette_torque",
]

#: Largest eccentricity ratio used inside the kernels (docs/validation.md §1 is valid for ε < 1).
EPS_MAX = 0.999

_HALF_PI = 0.5 * math.pi


@njit(cache=True, nogil=True)
def _clamped(X, Y):
    """Project (X, Y) radially onto ε ≤ EPS_MAX; return X, Y, ρ and the scale applied."""
    rho = X * X + Y * Y
    emax2 = EPS_MAX * EPS_MAX
    if rho > emax2:
        f = EPS_MAX / math.sqrt(rho)
        return X * f, Y * f, emax2, f
    return X, Y, rho, 1.0


@njit(cache=True, nogil=True)
def clamp_chain_rule(dxx, dxy, dyx, dyy, X, Y, f):
    """A position Jacobian [[dxx, dxy], [dyx, dyy]] taken at the clamped position (X, Y) (|r| =
    EPS_MAX, scale ``f`` = EPS_MAX/|r|, see `_clamped`) through the chain rule of the radial
    clamp, ∂r_c/∂r = f (I − r̂ r̂ᵀ); unchanged when f = 1 (no clamp)."""
    if f != 1.0:
        ie = 1.0 / EPS_MAX
        ux = X * ie
        uy = Y * ie
        pxx = f * (1.0 - ux * ux)
        pxy = -f * ux * uy
        pyy = f * (1.0 - uy * uy)
        dxx, dxy = dxx * pxx + dxy * pxy, dxx * pxy + dxy * pyy
        dyx, dyy = dyx * pxx + dyy * pxy, dyx * pxy + dyy * pyy
    return dxx, dxy, dyx, dyy


@njit(cache=True, nogil=True)
def short_bearing_force(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance):
    """Short-bearing (Ocvirk) π-film force on the journal.

    Parameters
    ----------
    x, y : float
        Journal centre relative to the bearing centre, m.
    vx, vy : float
        Journal centre velocity relative to the bearing centre, m/s.
    omega_journal, omega_bearing : float
        Spin of the journal and bearing surfaces, rad/s (positive from +x toward +y).
    mu : float
        Dynamic viscosity, Pa s.
    radius, length, clearance : float
        Film radius R, axial length L and radial clearance c, m.

    Returns
    -------
    fx, fy : float
        Force of the film on the journal, N. ε = √(x²+y²)/c is clamped to ``EPS_MAX`` inside;
        the result is finite for every finite input.

    References
    ----------
    Adiletta, Guido & Rossi (1996), Nonlinear Dynamics 10; docs/validation.md §1.

    Examples
    --------
    A 5 mm journal at half its 10 µm clearance below the centre (ε = 0.5), spinning at 20 000 rad/s
    in a film 4 mm long of 0.01 Pa s; the film pushes it up and, along the spin, sideways:

    >>> fx, fy = short_bearing_force(0.0, -5e-6, 0.0, 0.0, 20_000.0, 0.0, 0.01, 5e-3, 4e-3, 10e-6)
    >>> round(fx, 1), round(fy, 1)                              # N
    (386.9, 284.4)
    """
    ic = 1.0 / clearance
    X, Y, rho, _ = _clamped(x * ic, y * ic)
    wb = omega_journal + omega_bearing
    a1 = wb * Y + 2.0 * vx * ic
    a2 = 2.0 * vy * ic - wb * X
    am = math.sqrt(a1 * a1 + a2 * a2)
    if am == 0.0:
        return 0.0, 0.0
    iam = 1.0 / am
    tx = a1 * iam
    ty = a2 * iam
    q = X * tx + Y * ty
    s2 = 1.0 - rho
    s = math.sqrt(s2)
    i_s = 1.0 / s
    w = i_s * i_s
    w32 = w * i_s
    iD = 1.0 / (s2 + q * q)
    T = _HALF_PI + math.atan2(q, s)
    qq = q * q
    ct = 2.0 * (q * w * iD + T * w32)
    cr = (6.0 * qq * w * w + 4.0 * qq * w * iD) * iD + 6.0 * q * T * w32 * w + 4.0 * iD * iD
    g = -0.25 * mu * radius * length * length * length * ic * ic * am
    return g * (ct * tx + cr * X), g * (ct * ty + cr * Y)


@njit(cache=True, nogil=True)
def short_bearing_force_jacobian(x, y, vx, vy, omega_journal, omega_bearing,
                                 mu, radius, length, clearance):
    """Short-bearing π-film force on the journal and its exact Jacobians.

    Parameters are those of `short_bearing_force`.

    Returns
    -------
    fx, fy : float
        Force on the journal, N.
    dfx_dx, dfx_dy, dfy_dx, dfy_dy : float
        ∂F/∂(x, y), N/m (the stiffness is K = −∂F/∂q). Beyond ``EPS_MAX`` these are the
        derivatives of the clamped force (radial component zero).
    dfx_dvx, dfx_dvy, dfy_dvx, dfy_dvy : float
        ∂F/∂(ẋ, ẏ), N s/m (the damping is C = −∂F/∂q̇; symmetric).
    dfx_domega, dfy_domega : float
        ∂F/∂ω̄, N s, equal to ∂F/∂Ω_j and ∂F/∂Ω_b (F depends on Ω_j + Ω_b only).

    Notes
    -----
    Closed-form derivatives (module docstring); the arc start α needs no derivative because the
    integrand vanishes at both ends of the arc. Not differentiable at |a| = 0.
    """
    c = clearance
    ic = 1.0 / c
    X, Y, rho, f = _clamped(x * ic, y * ic)
    wb = omega_journal + omega_bearing
    a1 = wb * Y + 2.0 * vx * ic
    a2 = 2.0 * vy * ic - wb * X
    am = math.sqrt(a1 * a1 + a2 * a2)
    if am == 0.0:
        tx = 1.0
        ty = 0.0
    else:
        iam = 1.0 / am
        tx = a1 * iam
        ty = a2 * iam
    q = X * tx + Y * ty
    s2 = 1.0 - rho
    s = math.sqrt(s2)
    i_s = 1.0 / s
    w = i_s * i_s
    w32 = w * i_s
    iD = 1.0 / (s2 + q * q)
    iD2 = iD * iD
    iD3 = iD2 * iD
    T = _HALF_PI + math.atan2(q, s)
    # derivatives of Φ(ρ, q)
    p_r = q * w * iD + T * w32
    p_rr = 1.5 * q * w * w * iD + q * w * iD2 + 1.5 * T * w32 * w
    p_rrr = 3.75 * q * w * w * w * iD + 2.5 * q * w * w * iD2 + 2.0 * q * w * iD3 \
        + 3.75 * T * w32 * w * w
    p_rq = 2.0 * iD2
    p_qq = -4.0 * q * iD2
    # J = ½∇∇Φ (symmetric)
    jxx = p_r + 2.0 * p_rr * X * X + 2.0 * p_rq * X * tx + 0.5 * p_qq * tx * tx
    jyy = p_r + 2.0 * p_rr * Y * Y + 2.0 * p_rq * Y * ty + 0.5 * p_qq * ty * ty
    jxy = 2.0 * p_rr * X * Y + p_rq * (X * ty + tx * Y) + 0.5 * p_qq * tx * ty
    k = 0.5 * mu * radius * length * length * length * ic * ic
    # force F = −k J a
    fx = -k * (jxx * a1 + jxy * a2)
    fy = -k * (jxy * a1 + jyy * a2)
    # M = (∂_k ∇∇Φ) t, symmetric
    cr = 4.0 * q * p_rr + 2.0 * p_rq
    g_rr = 8.0 * q * p_rrr + 16.0 * iD3
    g_tt = 4.0 * iD2
    g_rt = 4.0 * p_rr
    mxx = cr + g_rr * X * X + g_tt * tx * tx + 2.0 * g_rt * X * tx
    myy = cr + g_rr * Y * Y + g_tt * ty * ty + 2.0 * g_rt * Y * ty
    mxy = g_rr * X * Y + g_tt * tx * ty + g_rt * (X * ty + tx * Y)
    ha = 0.5 * am
    kc = k * ic
    # ∂F/∂X = −k (J P + ½|a| M), (J P)[:, 0] = −ω̄ J[:, 1], (J P)[:, 1] = ω̄ J[:, 0]
    dxx = -kc * (-wb * jxy + ha * mxx)
    dxy = -kc * (wb * jxx + ha * mxy)
    dyx = -kc * (-wb * jyy + ha * mxy)
    dyy = -kc * (wb * jxy + ha * myy)
    dxx, dxy, dyx, dyy = clamp_chain_rule(dxx, dxy, dyx, dyy, X, Y, f)
    kv = 2.0 * kc
    return (fx, fy, dxx, dxy, dyx, dyy,
            -kv * jxx, -kv * jxy, -kv * jxy, -kv * jyy,
            -k * (jxx * Y - jxy * X), -k * (jxy * Y - jyy * X))


@njit(cache=True, nogil=True)
def couette_torque(eccentricity, omega_journal, omega_bearing, mu, radius, length, clearance):
    """Couette shear torque of the full 2π film, T = 2π μ R³ L (Ω_j − Ω_b) / (c √(1 − ε²)).

    The torque ON THE JOURNAL is −T and on the bearing +T (N m); ε is clamped to ``EPS_MAX``.
    docs/validation.md §4.

    Parameters
    ----------
    eccentricity : float
        ε = e / c.
    omega_journal, omega_bearing : float
        Surface spins, rad/s.
    mu : float
        Viscosity, Pa s.
    radius, length, clearance : float
        m.

    Returns
    -------
    float
        T, N m.
    """
    e = min(abs(eccentricity), EPS_MAX)
    return (2.0 * math.pi * mu * radius ** 3 * length * (omega_journal - omega_bearing)
            / (clearance * math.sqrt(1.0 - e * e)))


@njit(cache=True, nogil=True)
def film_torques(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance,
                 couette=True, pressure=True):
    """Friction torques of a film on its journal and bearing surfaces, and its power loss.

    Parameters
    ----------
    x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance : float
        As in `short_bearing_force` (SI units).
    couette : bool
        Include the Couette shear of the full 2π film, ∓2πμR³L(Ω_j − Ω_b)/(c√(1 − ε²)).
    pressure : bool
        Include the pressure-gradient shear of the π-film, −½(r × F)_z on each surface (r the
        journal centre relative to the bearing centre, F the film force on the journal).

    Returns
    -------
    torque_journal, torque_bearing : float
        Torque of the film on the journal and on the bearing, about their own centres, N m
        (positive from +x toward +y). With both terms, T_j + T_b = −(r × F)_z (moment balance of
        the film).
    power_loss : float
        Power the surfaces put into the film, W: −(T_j Ω_j + T_b Ω_b + F·v) (the F·v term with
        ``pressure`` only). Non-negative: the pressure part equals ½ k aᵀJa ≥ 0.

    Notes
    -----
    Derivation: shear stress at the journal surface μ(U_b − U_j)/h − (h/2R) ∂p/∂θ; integrating
    h ∂p/∂θ by parts over the π-film (p = 0 at its ends) gives ∫∫ p ∂h/∂θ = −(r × F)_z / R.
    ε is clamped to ``EPS_MAX`` in both terms. docs/validation.md §4.
    """
    c = clearance
    X, Y, rho, _ = _clamped(x / c, y / c)
    tj = 0.0
    tb = 0.0
    if couette:
        tc = (2.0 * math.pi * mu * radius ** 3 * length * (omega_journal - omega_bearing)
              / (c * math.sqrt(1.0 - rho)))
        tj -= tc
        tb += tc
    fv = 0.0
    if pressure:
        fx, fy = short_bearing_force(x, y, vx, vy, omega_journal, omega_bearing,
                                     mu, radius, length, clearance)
        half_rxf = 0.5 * c * (X * fy - Y * fx)
        tj -= half_rxf
        tb -= half_rxf
        fv = fx * vx + fy * vy
    return tj, tb, -(tj * omega_journal + tb * omega_bearing + fv)
