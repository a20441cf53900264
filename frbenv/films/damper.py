"""Short squeeze-film damper (SFD) of a semi-floating ring: the ring (journal) whirls in the
housing (bearing) without spinning; π-film (cavitated) or full 2π film, optional end seals.

Short-bearing Reynolds equation with the squeeze term only (no spin):

    ∂/∂z (h³/(12μ) ∂p/∂z) = ∂h/∂t,   h = c − x cosθ − y sinθ,   ∂h/∂t = −(ẋ cosθ + ẏ sinθ),

with the end condition of a seal that leaks κ·p per unit circumference, q_z(±L/2) = ±κ p(±L/2)
(κ → ∞: open ends, p = 0). Its solution (symmetric in z; the squeezed volume leaves through the
ends, q_z(L/2) = −ḣ L/2):

    p(θ, z) = (n·v) [6μ (L²/4 − z²)/h³ + L/(2κ)],   n = (cosθ, sinθ), v = (ẋ, ẏ),

kept where n·v > 0 for the π-film (cavitated where the gap opens; the arc of the short-bearing
π-film at ω̄ = 0) and everywhere for the full film. The seal enters through one dimensionless
number, β = c³/(2 μ κ L) (0: open ends), so that ∫p dz = μL³ (n·v) (1/h³ + β/c³). A seal of axial
length ℓ_s and leakage gap g_s (κ = g_s³/(12μℓ_s)) has β = 6 ℓ_s c³ / (L g_s³). For β ≫ 1 the
short-bearing assumption (axial pressure flow dominant) fails: a tightly sealed damper tends to
the long-bearing solution, which this model does not give (docs/thermal.md §5).

Force on the journal (the ring; docs/architecture.md sign convention) F = −R ∫∫ p n dz dθ
= −(μ R L³/c³) M v (`frbenv.films.damper_kernels`). For a centred circular orbit of radius
e = εc at whirl speed ω (closed forms, `circular_orbit_forces`):

    full film: F_r = 0,                    F_t = −(μRL³/c³) e ω π [(1 − ε²)^{-3/2} + β],
    π-film:    F_r = −(μRL³/c³) e ω 2ε/(1 − ε²)²,   F_t = −(μRL³/c³) e ω (π/2) [(1 − ε²)^{-3/2} + β],

i.e. C_tt = −F_t/(eω) = π μRL³/c³ (1 − ε²)^{-3/2} (full) and half of it (π-film), and the π-film's
radial force acts as a direct stiffness K_rr = −F_r/e = 2μRL³εω/(c³(1 − ε²)²)
(Vance, Rotordynamics of Turbomachinery, 1988, §4; San Andrés, Squeeze Film Dampers, Texas A&M
lecture notes, short-length open-ends SFD).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frbenv.films.damper_kernels import sfd_force, sfd_force_jacobian
from frbenv.films.state import frozen, positive
from frbenv.model.checks import real
from frbenv.model.errors import InputError
from frbenv.model.units import GRAVITY_M_S2

__all__ = ["FILMS", "SqueezeFilmJacobian", "CircularOrbitForces", "squeeze_film_force", "squeeze_film_jacobian",
           "squeeze_film_pressure", "circular_orbit_forces", "seal_parameter", "semi_floating_equilibrium"]

FILMS = ("pi", "full")


def _args(x, y, vx, vy, mu, radius, length, clearance, film, seal):
    vals = tuple(real(v, n) for v, n in ((x, "x_m"), (y, "y_m"), (vx, "vx_m_s"), (vy, "vy_m_s")))
    geo = (positive("mu", mu), positive("radius", radius), positive("length", length),
           positive("clearance", clearance))
    if film not in FILMS:
        raise InputError(f"film must be 'pi' (cavitated) or 'full' (2π), got {film!r}")
    beta = real(seal, "seal", low=0.0)
    return vals + geo + (film == "full", beta)


def squeeze_film_force(x_m, y_m, vx_m_s, vy_m_s, mu, radius, length, clearance, *, film: str = "pi",
                       seal: float = 0.0) -> tuple[float, float]:
    """Force of a short squeeze-film damper on its journal (the ring), N.

    Parameters
    ----------
    x_m, y_m, vx_m_s, vy_m_s : float
        Ring centre relative to the housing centre, m, and its velocity, m/s.
    mu, radius, length, clearance : float
        Viscosity Pa s; damper radius, axial length and radial clearance, m.
    film : {"pi", "full"}
        π-film (cavitated where the gap opens) or full 2π film (pressurised supply, no cavitation).
    seal : float
        End-seal parameter β = c³/(2μκL) ≥ 0 (0: open ends; module docstring).

    Returns
    -------
    (fx, fy) : float
        ε = |(x, y)|/c is clamped to ``frbenv.films.short.EPS_MAX`` inside.
    """
    return sfd_force(*_args(x_m, y_m, vx_m_s, vy_m_s, mu, radius, length, clearance, film, seal))


@dataclass(frozen=True)
class SqueezeFilmJacobian:
    """Force on the journal and its derivatives: ΔF = (∂F/∂q) Δq + (∂F/∂v) Δv (K = −∂F/∂q, C = −∂F/∂v)."""

    force_n: np.ndarray          # (2,)
    dforce_dq_n_m: np.ndarray    # (2, 2) [[∂fx/∂x, ∂fx/∂y], [∂fy/∂x, ∂fy/∂y]]
    dforce_dv_ns_m: np.ndarray   # (2, 2), symmetric


def squeeze_film_jacobian(x_m, y_m, vx_m_s, vy_m_s, mu, radius, length, clearance, *, film: str = "pi",
                          seal: float = 0.0) -> SqueezeFilmJacobian:
    """Analytic Jacobians of `squeeze_film_force` (same arguments). The π-film is not
    differentiable at v = 0 (its arc follows the direction of v)."""
    r = sfd_force_jacobian(*_args(x_m, y_m, vx_m_s, vy_m_s, mu, radius, length, clearance, film, seal))
    return SqueezeFilmJacobian(force_n=frozen(r[:2]), dforce_dq_n_m=frozen(np.reshape(r[2:6], (2, 2))),
                               dforce_dv_ns_m=frozen(np.reshape(r[6:10], (2, 2))))


def squeeze_film_pressure(theta, z, x_m, y_m, vx_m_s, vy_m_s, mu, length, clearance, *, film: str = "pi",
                          seal: float = 0.0):
    """Film pressure p(θ, z), Pa (gauge), of the damper (arrays broadcast; for checks and plots):
    p = (n·v)[6μ(L²/4 − z²)/h³ + μL²β/c³] (the seal's end pressure L/(2κ) = μL²β/c³), whose
    z-integral is μL³(n·v)(1/h³ + β/c³); zero where n·v ≤ 0 for the π-film. Not clamped in ε.
    """
    args = _args(x_m, y_m, vx_m_s, vy_m_s, mu, 1.0, length, clearance, film, seal)
    x, y, vx, vy, mu, _, L, c, full, beta = args
    th = np.asarray(theta, dtype=float)
    zz = np.asarray(z, dtype=float)
    nv = vx * np.cos(th) + vy * np.sin(th)
    h = c - x * np.cos(th) - y * np.sin(th)
    p = nv * (6.0 * mu * (0.25 * L * L - zz * zz) / h ** 3 + mu * L * L * beta / c ** 3)
    return p if full else np.where(nv > 0.0, p, 0.0)


@dataclass(frozen=True)
class CircularOrbitForces:
    """Closed-form forces of a centred circular orbit (radius εc, whirl ω) in the rotating frame."""

    radial_force_n: float        # along the line of centres (outward +)
    tangential_force_n: float    # along the whirl velocity (+: driving the whirl)
    damping_ns_m: float          # C_tt = −F_t/(e ω)
    stiffness_n_m: float         # K_rr = −F_r/e (π-film: positive, centring)


def circular_orbit_forces(eccentricity: float, whirl_rad_s: float, mu, radius, length, clearance, *,
                          film: str = "pi", seal: float = 0.0) -> CircularOrbitForces:
    """Closed-form forces of a short SFD on a centred circular orbit (module docstring)."""
    eps = real(eccentricity, "eccentricity", low=0.0, high=1.0, high_open=True)
    w = real(whirl_rad_s, "whirl_rad_s")
    mu, radius, length, clearance = (positive("mu", mu), positive("radius", radius), positive("length", length),
                                     positive("clearance", clearance))
    if film not in FILMS:
        raise InputError(f"film must be 'pi' (cavitated) or 'full' (2π), got {film!r}")
    beta = real(seal, "seal", low=0.0)
    k3 = mu * radius * length ** 3 / clearance ** 3
    s2 = 1.0 - eps * eps
    ctt = k3 * math.pi * (s2 ** -1.5 + beta)
    krr = 0.0
    if film == "pi":
        ctt *= 0.5
        krr = k3 * 2.0 * eps * abs(w) / (s2 * s2)
    e = eps * clearance
    return CircularOrbitForces(radial_force_n=-krr * e, tangential_force_n=-ctt * e * w,
                               damping_ns_m=ctt, stiffness_n_m=krr)


def seal_parameter(clearance: float, length: float, seal_length: float, seal_gap: float) -> float:
    """β of an end seal of axial length ``seal_length`` and leakage gap ``seal_gap`` (m):
    β = 6 ℓ_s c³ / (L g_s³) (κ = g_s³/(12μℓ_s): the viscosity cancels)."""
    c, L = positive("clearance", clearance), positive("length", length)
    ls, gs = positive("seal_length", seal_length), positive("seal_gap", seal_gap)
    return 6.0 * ls * c ** 3 / (L * gs ** 3)


def semi_floating_equilibrium(bearing, oil, speed_rpm: float, load_n, *, pressure_torque: bool = True,
                              viscosities_pa_s: tuple[float, float] | None = None,
                              gravity_m_s2: float = GRAVITY_M_S2):
    """Linearisation of a semi-floating ring bearing (ring spin 0) at ``speed_rpm``: a
    `frbenv.films.state.RingEquilibrium` with ``ring_speed_ratio`` 0.

    Assumption (docs/semi_floating.md §2): the **centred damper**. A squeeze film has no static
    stiffness (no centring spring), so it has no static equilibrium under the ring weight + load;
    the ring is taken at the housing centre, the outer film with K = 0 and the isotropic damping of
    the centred closed form, C = (π/2)(1 + β) μRL³/c³ (π-film) or π(1 + β) μRL³/c³ (full film)
    (`circular_orbit_forces` at ε → 0; β the end seals). Its ``force_n`` is nominal (−(load +
    ring weight)). The inner film is a plain journal (journal spin Ω against the ring at rest) in
    static equilibrium under ``load_n`` (short bearing, K and C).
    """
    from frbenv.films.short_ring import film_equilibrium_short
    from frbenv.films.state import FilmState, RingEquilibrium, ring_inputs
    (ri, ci, li, ro, co, lo, omega, wx, wy, mui, muo, wr_y) = ring_inputs(
        "semi_floating_equilibrium", bearing, speed_rpm, load_n, oil, viscosities_pa_s, gravity_m_s2)
    film = getattr(bearing, "damper_film", "pi")
    beta = float(getattr(bearing, "damper_seal", 0.0))
    inner = film_equilibrium_short((wx, wy), omega, 0.0, mui, ri, li, ci, pressure_torque=pressure_torque)
    c = circular_orbit_forces(0.0, 1.0, muo, ro, lo, co, film=film, seal=beta).damping_ns_m
    outer = FilmState(eccentricity=0.0, attitude_angle_rad=0.0, x_m=0.0, y_m=0.0,
                      force_n=frozen((-wx, -(wy + wr_y))), stiffness_n_m=frozen(np.zeros((2, 2))),
                      damping_ns_m=frozen(c * np.eye(2)), omega_journal_rad_s=0.0, omega_bearing_rad_s=0.0,
                      viscosity_pa_s=muo, torque_journal_nm=0.0, torque_bearing_nm=0.0, power_loss_w=0.0)
    return RingEquilibrium(
        bearing=getattr(bearing, "name", ""), speed_rpm=float(speed_rpm), ring_speed_ratio=0.0,
        ring_speed_rad_s=0.0, mu_inner_pa_s=mui, mu_outer_pa_s=muo, load_n=frozen((wx, wy)),
        ring_weight_n=frozen((0.0, wr_y)), inner=inner, outer=outer,
        journal_position_m=frozen((inner.x_m, inner.y_m)), ring_position_m=frozen((0.0, 0.0)),
        pressure_torque=bool(pressure_torque), evaluations=0)
