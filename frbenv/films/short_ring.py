"""The short-bearing film model's equilibria: a floating ring bearing's static ring equilibrium and
one film's equilibrium and linear coefficients, in closed form (``film_model="short"``).

A floating ring bearing has two short-bearing films (docs/validation.md §1):

* inner film: journal = shaft (spin Ω), bearing = ring bore (spin Ω_r); radius
  ``journal_radius_m``, clearance ``inner_clearance_m``, length ``inner_length_m``;
* outer film: journal = ring (spin Ω_r), bearing = housing (at rest); radius
  ``ring_outer_radius_m``, clearance ``outer_clearance_m``, length ``outer_length_m``.

Static problem at a rotor speed Ω with the static load ``load_n`` = W that the rotor puts on the
journal (its gravity share is (0, −m g)): the inner film force on the journal is −W; the outer film
force on the ring is −(W + W_ring), W_ring = (0, −m_ring g); the ring spins at the speed where the
film torques on it cancel (docs/validation.md §4):

    T_ring = [C_i − ½ e_i W_i sin φ_i] + [−C_o − ½ e_o W_o sin φ_o] = 0,
    C = 2π μ R³ L (Ω_j − Ω_b) / (c √(1 − ε²)),

(the ½ e W sin φ = ½ (r × F)_z terms with ``pressure_torque``). For a static journal the short
bearing has the closed-form equilibrium of docs/validation.md §2; with z = ε/√(1 − ε²) the load
equation becomes

    z (1 + z²) √(16 z² + π²) = 4 W c² / (μ ω̄ R L³),    tan φ = π / (4 z),

a monotone equation solved by Newton in log z (no bracket, nearly centred and nearly touching films
alike). The ring speed ratio λ = Ω_r/Ω is then a scalar root of T_ring(λ) on (0, 1), found by Brent's
method (T_ring(1) < 0 always; T_ring(0⁺) > 0 unless the inner film's pressure torque beats its
Couette torque on a slow ring, i.e. L_i z_i / (4 R_i) > 1: ε_i > 0.96 at L_i/R_i = 1.1,
ε_i > 0.87 at L_i/R_i = 2.2, far outside short-bearing validity; then no forward ring speed
exists and `ConvergenceError` is raised). The torques reported in each
`FilmState` come from the same closed form (not clamped), so the ring
torque of a converged equilibrium is zero to rounding; they equal
`frbenv.films.short.film_torques` for ε < EPS_MAX.

Linearised films: ΔF = −K Δq − C Δq̇ in the fixed x–y frame, q = journal centre − bearing centre
(inner film: shaft − ring; outer film: ring − housing), from the closed form of Friswell et al.
(2010) §5.5 (docs/validation.md §2) rotated from "load along −y" to the actual load direction, so
upward and oblique loads work. ``film_coefficients(..., method="finite_difference")`` gives the
same from central differences of `frbenv.films.short.short_bearing_force`.

The public entry points with a ``film_model`` argument are `frbenv.films.ring.ring_equilibrium`
and `frbenv.films.ring.film_equilibrium` (through `frbenv.films.registry`); this module
knows nothing of the other film model.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from frbenv.films.short import short_bearing_force, short_bearing_force_jacobian
from frbenv.films.state import (FilmState, RingEquilibrium, fixed_ring_speed_ratio, frozen, load_pair, positive,
                                ring_inputs)
from frbenv.model.checks import real
from frbenv.model.errors import ConvergenceError, InputError
from frbenv.model.units import GRAVITY_M_S2

if TYPE_CHECKING:  # pragma: no cover
    from frbenv.model.design import FloatingRingBearing, Oil

__all__ = [
    "ring_equilibrium_short",
    "film_equilibrium_short",
    "film_coefficients",
    "ring_speed_ratio_centred",
    "film_eccentricity_from_load",
    "OK",
    "NO_FORWARD_ROOT",
    "NOT_CONVERGED",
]

_PI = math.pi
_PI2 = math.pi * math.pi

#: Kernel status codes of `_ring_kernel`.
OK, NO_FORWARD_ROOT, NOT_CONVERGED = 0, 1, 2

_LAM_LO = 1e-9        # lower end of the ring-speed-ratio bracket
_LAM_XTOL = 1e-14     # absolute tolerance on the ring speed ratio
_MAXITER = 200

# layout of the kernel's output vector
_N_FILM = 15          # eps, phi, x, y, kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy, tj, tb, power
_N_OUT = 3 + 2 * _N_FILM


# ---------------------------------------------------------------------------------------------
# numba kernels
@njit(cache=True, nogil=True)
def _film_z(wbar):
    """Solve z (1 + z²) √(16z² + π²) = 4 w̄ for z ≥ 0 (w̄ = W c²/(μ ω̄ R L³)); ε = z/√(1 + z²).

    Newton on ln g(e^u) = ln 4w̄, u = ln z. ln g is increasing and convex in u (slope 1…4), and
    min(4w̄/π, w̄^¼) is an upper bound of the root (g ≥ πz, g ≥ 4z⁴): Newton from there decreases
    monotonically to the root. Returns −1.0 if not converged (never seen).
    """
    if wbar <= 0.0:
        return 0.0
    target = math.log(4.0 * wbar)
    u = min(math.log(4.0 * wbar / _PI), 0.25 * math.log(wbar))
    for _ in range(100):
        z2 = math.exp(2.0 * u)
        g = u + math.log1p(z2) + 0.5 * math.log(16.0 * z2 + _PI2)
        slope = 1.0 + 2.0 * z2 / (1.0 + z2) + 16.0 * z2 / (16.0 * z2 + _PI2)
        du = (g - target) / slope
        u -= du
        if abs(du) <= 1e-15 * max(1.0, abs(u)):
            return math.exp(u)
    return -1.0


@njit(cache=True, nogil=True)
def _half_ewsinphi(load, clearance, z):
    """½ e W sin φ = ½ (r × F)_z of a static short-bearing film, N m (docs/validation.md §2, §4)."""
    return 0.5 * load * clearance * _PI * z / (math.sqrt(1.0 + z * z) * math.sqrt(16.0 * z * z + _PI2))


@njit(cache=True, nogil=True)
def _ring_torque(lam, omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt):
    """Torque of both films on the ring at ring speed ratio ``lam``, N m (+ spins it up).

    Returns torque, z_inner, z_outer. ``pt`` = 1.0 with the pressure torque, 0.0 without.
    """
    wbi = omega * (1.0 + lam)
    zi = _film_z(wi * ci * ci / (mui * wbi * ri * li * li * li))
    wbo = omega * lam
    zo = _film_z(wo * co * co / (muo * wbo * ro * lo * lo * lo))
    cpl_i = 2.0 * _PI * mui * ri ** 3 * li * omega * (1.0 - lam) * math.sqrt(1.0 + zi * zi) / ci
    cpl_o = 2.0 * _PI * muo * ro ** 3 * lo * wbo * math.sqrt(1.0 + zo * zo) / co
    t = cpl_i - cpl_o
    if pt != 0.0:
        t -= pt * (_half_ewsinphi(wi, ci, zi) + _half_ewsinphi(wo, co, zo))
    return t, zi, zo


@njit(cache=True, nogil=True)
def _ring_speed_ratio(omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt):
    """Ring speed ratio from the torque balance (Brent's method on (_LAM_LO, 1]).

    Returns (lam, status, n_evaluations).
    """
    a = _LAM_LO
    b = 1.0
    fa = _ring_torque(a, omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt)[0]
    fb = _ring_torque(b, omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt)[0]
    n = 2
    if fa <= 0.0:
        return a, NO_FORWARD_ROOT, n
    if fb >= 0.0:       # cannot happen for ω > 0 (Couette of the outer film > 0 at λ = 1)
        return b, NOT_CONVERGED, n
    c = a
    fc = fa
    d = b - a
    e = d
    for _ in range(_MAXITER):
        if (fb > 0.0) == (fc > 0.0):
            c = a
            fc = fa
            d = b - a
            e = d
        if abs(fc) < abs(fb):
            a = b
            b = c
            c = a
            fa = fb
            fb = fc
            fc = fa
        tol = 4.0 * 2.2e-16 * abs(b) + 0.5 * _LAM_XTOL
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b, OK, n
        if abs(e) < tol or abs(fa) <= abs(fb):
            d = m
            e = m
        else:
            s = fb / fa
            if a == c:
                p = 2.0 * m * s
                q = 1.0 - s
            else:
                q = fa / fc
                r = fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e = d
                d = p / q
            else:
                d = m
                e = m
        a = b
        fa = fb
        if abs(d) > tol:
            b += d
        else:
            b += tol if m > 0.0 else -tol
        fb = _ring_torque(b, omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt)[0]
        n += 1
    return b, NOT_CONVERGED, n


@njit(cache=True, nogil=True)
def _friswell(z):
    """w̄·a and w̄·b of docs/validation.md §2 (load along −y) as functions of z = ε/√(1−ε²).

    K = (μ ω̄ R L³ / c³) · w̄a,  C = (μ R L³ / c³) · w̄b, w̄ = W c²/(μ ω̄ R L³). Finite at z → 0.
    Returns (aw_xx, aw_xy, aw_yx, aw_yy, bw_xx, bw_xy, bw_yy).
    """
    z = max(z, 1e-150)
    s2 = 1.0 / (1.0 + z * z)          # 1 − ε²
    s = math.sqrt(s2)
    e = z * s                         # ε
    e2 = e * e
    wbar = 0.25 * z * (1.0 + z * z) * math.sqrt(16.0 * z * z + _PI2)
    h0 = 1.0 / (_PI2 * s2 + 16.0 * e2) ** 1.5
    hw = h0 * wbar
    # Friswell et al. (2010) eq. 5.61 (short bearing), a and b multiplied by w̄; the 1/ε terms
    # are written with w̄/ε = (1 + z²)^{3/2} √(16z² + π²)/4 so that z → 0 stays finite
    we = 0.25 * (1.0 + z * z) ** 1.5 * math.sqrt(16.0 * z * z + _PI2) * h0
    a_xx = hw * 4.0 * (_PI2 * (2.0 - e2) + 16.0 * e2)
    a_xy = we * _PI * (_PI2 * s2 * s2 - 16.0 * e2 * e2) / s
    a_yx = -we * _PI * (_PI2 * s2 * (1.0 + 2.0 * e2) + 32.0 * e2 * (1.0 + e2)) / s
    a_yy = hw * 4.0 * (_PI2 * (1.0 + 2.0 * e2) + 32.0 * e2 * (1.0 + e2) / s2)
    b_xx = we * 2.0 * _PI * s * (_PI2 * (1.0 + 2.0 * e2) - 16.0 * e2)
    b_xy = -hw * 8.0 * (_PI2 * (1.0 + 2.0 * e2) - 16.0 * e2)
    b_yy = we * 2.0 * _PI * (_PI2 * s2 * s2 + 48.0 * e2) / s
    return a_xx, a_xy, a_yx, a_yy, b_xx, b_xy, b_yy


@njit(cache=True, nogil=True)
def _film_fill(out, o, fx_req, fy_req, wj, wbear, mu, r, l, c, z, pt):
    """Write a static film's state at z into out[o:o+_N_FILM] (see _N_FILM for the layout).

    (fx_req, fy_req) is the film force on the journal at equilibrium (= −load).
    """
    wb = wj + wbear
    s = 1.0 / math.sqrt(1.0 + z * z)
    eps = z * s
    phi = math.atan2(_PI, 4.0 * z)                 # attitude angle, tan φ = π/(4z)
    gam = math.atan2(fy_req, fx_req)               # direction of the film force on the journal
    beta = gam - _PI + phi                         # direction of the journal centre
    x = c * eps * math.cos(beta)
    y = c * eps * math.sin(beta)
    aw_xx, aw_xy, aw_yx, aw_yy, bw_xx, bw_xy, bw_yy = _friswell(z)
    kk = mu * wb * r * l * l * l / (c * c * c)
    kc = mu * r * l * l * l / (c * c * c)
    # rotate the "load along −y" frame onto the actual load: R(θ) with θ = γ − π/2
    th = gam - 0.5 * _PI
    cs = math.cos(th)
    sn = math.sin(th)
    # K = R A Rᵀ for a general 2x2 A
    kxx = cs * cs * aw_xx - cs * sn * (aw_xy + aw_yx) + sn * sn * aw_yy
    kxy = cs * cs * aw_xy + cs * sn * (aw_xx - aw_yy) - sn * sn * aw_yx
    kyx = cs * cs * aw_yx + cs * sn * (aw_xx - aw_yy) - sn * sn * aw_xy
    kyy = sn * sn * aw_xx + cs * sn * (aw_xy + aw_yx) + cs * cs * aw_yy
    cxx = cs * cs * bw_xx - 2.0 * cs * sn * bw_xy + sn * sn * bw_yy
    cxy = (cs * cs - sn * sn) * bw_xy + cs * sn * (bw_xx - bw_yy)
    cyy = sn * sn * bw_xx + 2.0 * cs * sn * bw_xy + cs * cs * bw_yy
    # torques from the closed form (not clamped at EPS_MAX, consistent with the torque balance);
    # equal to frbenv.films.short.film_torques at the same state for ε < EPS_MAX
    cpl = 2.0 * _PI * mu * r ** 3 * l * (wj - wbear) * math.sqrt(1.0 + z * z) / c
    half = pt * _half_ewsinphi(math.sqrt(fx_req * fx_req + fy_req * fy_req), c, z)
    if wb < 0.0:
        half = -half
    tj = -cpl - half
    tb = cpl - half
    pw = -(tj * wj + tb * wbear)
    out[o + 0] = eps
    out[o + 1] = phi
    out[o + 2] = x
    out[o + 3] = y
    out[o + 4] = kk * kxx
    out[o + 5] = kk * kxy
    out[o + 6] = kk * kyx
    out[o + 7] = kk * kyy
    out[o + 8] = kc * cxx
    out[o + 9] = kc * cxy
    out[o + 10] = kc * cxy
    out[o + 11] = kc * cyy
    out[o + 12] = tj
    out[o + 13] = tb
    out[o + 14] = pw


@njit(cache=True, nogil=True)
def _ring_kernel(omega, ri, ci, li, mui, ro, co, lo, muo, wix, wiy, wox, woy, pt, lam_fixed, out):
    """Ring equilibrium into ``out`` (length _N_OUT): [λ, status, n_eval, inner film, outer film].

    (wix, wiy) is the load on the journal, (wox, woy) the load the outer film carries (journal
    load + ring weight). ``lam_fixed`` > 0 fixes the ring speed ratio, else the torque balance.
    """
    wi = math.sqrt(wix * wix + wiy * wiy)
    wo = math.sqrt(wox * wox + woy * woy)
    if lam_fixed > 0.0:
        lam = lam_fixed
        status = OK
        n = 0
    else:
        lam, status, n = _ring_speed_ratio(omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt)
    t, zi, zo = _ring_torque(lam, omega, ri, ci, li, mui, ro, co, lo, muo, wi, wo, pt)
    if zi < 0.0 or zo < 0.0:
        status = NOT_CONVERGED
        zi = max(zi, 0.0)
        zo = max(zo, 0.0)
    out[0] = lam
    out[1] = status
    out[2] = n
    wr = lam * omega
    _film_fill(out, 3, -wix, -wiy, omega, wr, mui, ri, li, ci, zi, pt)
    _film_fill(out, 3 + _N_FILM, -wox, -woy, wr, 0.0, muo, ro, lo, co, zo, pt)
    return status



# ---------------------------------------------------------------------------------------------
# results
def _film_state(out, o, force, wj, wb, mu) -> FilmState:
    f = out[o:o + _N_FILM]
    return FilmState(eccentricity=float(f[0]), attitude_angle_rad=float(f[1]),
                     x_m=float(f[2]), y_m=float(f[3]), force_n=frozen(force),
                     stiffness_n_m=frozen(f[4:8].reshape(2, 2)),
                     damping_ns_m=frozen(f[8:12].reshape(2, 2)),
                     omega_journal_rad_s=float(wj), omega_bearing_rad_s=float(wb),
                     viscosity_pa_s=float(mu), torque_journal_nm=float(f[12]),
                     torque_bearing_nm=float(f[13]), power_loss_w=float(f[14]))


def _film_args(mu, radius, length, clearance):
    return (positive("mu", mu), positive("radius", radius), positive("length", length),
            positive("clearance", clearance))


# ---------------------------------------------------------------------------------------------
# public API
def film_eccentricity_from_load(load_n: float, omega_sum: float, mu: float, radius: float,
                                length: float, clearance: float) -> tuple[float, float]:
    """Eccentricity ratio and attitude angle (rad) of a static short-bearing film.

    Solves S (L/D)² = (1 − ε²)² / (π ε √(16ε² + π²(1 − ε²))) with S = μ N L D (R/c)²/W,
    N = ω̄/2π, and tan φ = π√(1 − ε²)/(4ε) (docs/validation.md §2). ``load_n`` ≥ 0 is the load
    magnitude, N; ``omega_sum`` = ω̄ = Ω_j + Ω_b > 0, rad/s.
    """
    mu, radius, length, clearance = _film_args(mu, radius, length, clearance)
    omega_sum = positive("omega_sum", omega_sum)
    w = real(load_n, "load_n", low=0.0)
    z = _film_z(w * clearance**2 / (mu * omega_sum * radius * length**3))
    return z / math.sqrt(1.0 + z * z), math.atan2(math.pi, 4.0 * z)


def film_equilibrium_short(load_n, omega_journal: float, omega_bearing: float, mu: float,
                           radius: float, length: float, clearance: float, *,
                           pressure_torque: bool = True) -> FilmState:
    """Static equilibrium of a single short-bearing film under ``load_n`` and its K, C.

    Parameters
    ----------
    load_n : (float, float)
        External static load on the journal, N; the film force balances it (F = −load_n).
    omega_journal, omega_bearing : float
        Surface spins, rad/s; ω̄ = Ω_j + Ω_b must be > 0.
    mu, radius, length, clearance : float
        Viscosity Pa s; film radius, length, radial clearance, m.
    pressure_torque : bool
        Include ½(r × F)_z in the torques.

    Returns
    -------
    FilmState
        Closed-form equilibrium and coefficients (docs/validation.md §2, rotated by the load).
    """
    mu, radius, length, clearance = _film_args(mu, radius, length, clearance)
    wx, wy = load_pair("load_n", load_n)
    wj, wb = real(omega_journal, "omega_journal"), real(omega_bearing, "omega_bearing")
    if not wj + wb > 0.0:
        raise InputError("omega_journal + omega_bearing must be > 0 for a static "
                         f"film equilibrium, got {wj!r} + {wb!r}")
    w = math.hypot(wx, wy)
    z = _film_z(w * clearance**2 / (mu * (wj + wb) * radius * length**3))
    out = np.empty(_N_FILM)
    _film_fill(out, 0, -wx, -wy, wj, wb, mu, radius, length, clearance, z,
               1.0 if pressure_torque else 0.0)
    return _film_state(out, 0, (-wx, -wy), wj, wb, mu)


def film_coefficients(x_m: float, y_m: float, omega_journal: float, omega_bearing: float,
                      mu: float, radius: float, length: float, clearance: float, *,
                      method: str = "closed_form", rel_step: float = 1e-6
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping of a short-bearing film about a static journal position.

    Every static position (x, y) is the equilibrium under the load −F(x, y); the coefficients
    linearise the film force on the journal there: ΔF = −K Δq − C Δq̇.

    Parameters
    ----------
    x_m, y_m : float
        Journal centre relative to the bearing centre, m (ε < 1).
    omega_journal, omega_bearing, mu, radius, length, clearance : float
        As in `frbenv.films.short.short_bearing_force`.
    method : {"closed_form", "jacobian", "finite_difference"}
        "closed_form": docs/validation.md §2 (Friswell et al. 2010 §5.5) rotated by the load
        direction (needs ω̄ > 0); "jacobian": the analytic Jacobian kernel
        `frbenv.films.short.short_bearing_force_jacobian`; "finite_difference": central
        differences of `frbenv.films.short.short_bearing_force` with steps ``rel_step``·c and
        ``rel_step``·c·max(|ω̄|, 1 rad/s).

    Returns
    -------
    stiffness_n_m, damping_ns_m : numpy.ndarray
        (2, 2) each, [[·xx, ·xy], [·yx, ·yy]].
    """
    mu, radius, length, clearance = _film_args(mu, radius, length, clearance)
    x, y = load_pair("(x_m, y_m)", (x_m, y_m))
    wj, wb = real(omega_journal, "omega_journal"), real(omega_bearing, "omega_bearing")
    eps = math.hypot(x, y) / clearance
    if not eps < 1.0:
        raise InputError(f"eccentricity must be < 1 for film coefficients, got {eps!r}")
    args = (wj, wb, mu, radius, length, clearance)
    if method == "closed_form":
        if not wj + wb > 0.0:
            raise InputError("closed_form coefficients need omega_journal + omega_bearing > 0, "
                             f"got {wj + wb!r}; use method='jacobian'")
        z = eps / math.sqrt(1.0 - eps * eps)
        phi = math.atan2(math.pi, 4.0 * z)
        gam = math.atan2(y, x) + math.pi - phi      # direction of the film force on the journal
        out = np.empty(_N_FILM)
        _film_fill(out, 0, math.cos(gam), math.sin(gam), wj, wb, mu, radius, length, clearance,
                   z, 0.0)
        return out[4:8].reshape(2, 2).copy(), out[8:12].reshape(2, 2).copy()
    if method == "jacobian":
        r = short_bearing_force_jacobian(x, y, 0.0, 0.0, *args)
        return (-np.array([[r[2], r[3]], [r[4], r[5]]]),
                -np.array([[r[6], r[7]], [r[8], r[9]]]))
    if method == "finite_difference":
        h = rel_step * clearance
        hv = rel_step * clearance * max(abs(wj + wb), 1.0)
        k = np.empty((2, 2))
        cm = np.empty((2, 2))
        for j, (dx, dy) in enumerate(((h, 0.0), (0.0, h))):
            fp = short_bearing_force(x + dx, y + dy, 0.0, 0.0, *args)
            fm = short_bearing_force(x - dx, y - dy, 0.0, 0.0, *args)
            k[:, j] = -(np.array(fp) - np.array(fm)) / (2.0 * h)
        for j, (dvx, dvy) in enumerate(((hv, 0.0), (0.0, hv))):
            fp = short_bearing_force(x, y, dvx, dvy, *args)
            fm = short_bearing_force(x, y, -dvx, -dvy, *args)
            cm[:, j] = -(np.array(fp) - np.array(fm)) / (2.0 * hv)
        return k, cm
    raise InputError(f"method must be 'closed_form', 'jacobian' or 'finite_difference', "
                     f"got {method!r}")


def ring_speed_ratio_centred(mu_inner: float, mu_outer: float, inner_radius: float,
                             outer_radius: float, inner_length: float, outer_length: float,
                             inner_clearance: float, outer_clearance: float) -> float:
    """Ring speed ratio of centred films, Couette torques only (docs/validation.md §4).

    RSR = 1 / (1 + (μ_o/μ_i)(R_o/R_i)³(L_o/L_i)(c_i/c_o)).
    """
    return 1.0 / (1.0 + (mu_outer / mu_inner) * (outer_radius / inner_radius) ** 3
                  * (outer_length / inner_length) * (inner_clearance / outer_clearance))


def ring_equilibrium_short(bearing: "FloatingRingBearing", oil: "Oil | None", speed_rpm: float,
                           load_n, *, ring_speed_ratio: float | None = None,
                           pressure_torque: bool = True,
                           viscosities_pa_s: tuple[float, float] | None = None,
                           gravity_m_s2: float = GRAVITY_M_S2) -> RingEquilibrium:
    """Static equilibrium of a floating ring bearing with short-bearing films.

    Arguments as in `frbenv.films.ring.ring_equilibrium` (which dispatches here for
    ``film_model="short"``).

    Raises
    ------
    ConvergenceError
        No forward-spinning ring speed balances the torques (inner-film pressure torque larger
        than its Couette torque; short-bearing theory far outside its validity), or the solve
        did not converge; ``last`` holds the kernel output.
    """
    (ri, ci, li, ro, co, lo, omega, wx, wy, mui, muo, wr_y) = ring_inputs(
        "ring_equilibrium", bearing, speed_rpm, load_n, oil, viscosities_pa_s, gravity_m_s2)
    lam = fixed_ring_speed_ratio(ring_speed_ratio)
    lam_fixed = 0.0 if lam is None else lam
    out = np.empty(_N_OUT)
    status = _ring_kernel(omega, ri, ci, li, mui, ro, co, lo, muo, wx, wy, wx, wy + wr_y,
                          1.0 if pressure_torque else 0.0, lam_fixed, out)
    name = getattr(bearing, "name", "")
    if status == NO_FORWARD_ROOT:
        raise ConvergenceError(
            f"bearing {name!r} at {speed_rpm:g} rpm, load {wx:g}, {wy:g} N: no forward ring speed "
            f"balances the film torques (the inner film's pressure torque exceeds its Couette "
            f"torque at ε_i = {out[3]:.4f}); short-bearing theory is outside its validity here; "
            f"pass pressure_torque=False (ring_equilibrium, LinearModel, simulate, frb runup "
            f"--no-pressure-torque) or fix the ring speed ratio (ring_speed_ratio= of ring_equilibrium "
            f"and LinearModel; ring_speed= of simulate)", last=out.copy())
    if status != OK:
        raise ConvergenceError(f"bearing {name!r} at {speed_rpm:g} rpm: ring equilibrium did not "
                               f"converge", last=out.copy())
    lam = float(out[0])
    wr = lam * omega
    inner = _film_state(out, 3, (-wx, -wy), omega, wr, mui)
    outer = _film_state(out, 3 + _N_FILM, (-wx, -(wy + wr_y)), wr, 0.0, muo)
    ring = np.array([outer.x_m, outer.y_m])
    return RingEquilibrium(
        bearing=name, speed_rpm=float(speed_rpm), ring_speed_ratio=lam, ring_speed_rad_s=wr,
        mu_inner_pa_s=mui, mu_outer_pa_s=muo, load_n=frozen((wx, wy)),
        ring_weight_n=frozen((0.0, wr_y)), inner=inner, outer=outer,
        journal_position_m=frozen(ring + (inner.x_m, inner.y_m)), ring_position_m=frozen(ring),
        pressure_torque=bool(pressure_torque), evaluations=int(out[2]))
