"""Short-bearing π-film kernels against closed forms and direct quadrature (docs/validation.md §1, §4)."""
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import integrate

from frbenv.films.short import (EPS_MAX, couette_torque, film_torques, short_bearing_force,
                          short_bearing_force_jacobian)

MU, R, L, C = 0.01, 4.5e-3, 4.5e-3, 15e-6
OMEGA = 1e4


# ---------------------------------------------------------------------------------------------
# reference: direct quadrature of the pressure of docs/validation.md §1, kept here on purpose
def _wedge(theta, x, y, vx, vy, wbar):
    return wbar * (y * np.cos(theta) - x * np.sin(theta)) + 2.0 * (vx * np.cos(theta) + vy * np.sin(theta))


def _zeros_of_wedge(x, y, vx, vy, wbar):
    # wedge = A cosθ + B sinθ vanishes at atan2(B, A) ± π/2: the only kinks of max(0, ·)
    b = math.atan2(2 * vy - wbar * x, wbar * y + 2 * vx)
    return sorted(((b - math.pi / 2) % (2 * math.pi), (b + math.pi / 2) % (2 * math.pi)))


def _force_scale(x, y, vx, vy, wbar, mu, radius, length, clearance):
    """A force that bounds |F| up to a factor O(1/(1 − ε)³): μRL³(|ω̄|c + 2|v|)/c³."""
    return mu * radius * length**3 * (abs(wbar) * clearance + 2 * math.hypot(vx, vy)) / clearance**3


def quadrature_force(x, y, vx, vy, omega_j, omega_b, mu, radius, length, clearance):
    """F = −R ∫∫ p (cosθ, sinθ) dz dθ, p = 3μ/h³ (L²/4 − z²) max(0, wedge); z by 3-point Gauss
    (exact for the parabola), θ by adaptive quadrature split at the kinks."""
    wbar = omega_j + omega_b
    zg, wg = np.polynomial.legendre.leggauss(3)
    z = 0.5 * length * zg
    zfac = float(np.sum(0.5 * length * wg * (length**2 / 4 - z**2)))   # = L³/6

    def p(theta):
        h = clearance - x * math.cos(theta) - y * math.sin(theta)
        return 3 * mu / h**3 * zfac * max(0.0, _wedge(theta, x, y, vx, vy, wbar))

    pts = _zeros_of_wedge(x, y, vx, vy, wbar)
    tol = 1e-14 * _force_scale(x, y, vx, vy, wbar, mu, radius, length, clearance) / radius
    out = []
    for trig in (math.cos, math.sin):
        v, _ = integrate.quad(lambda t: p(t) * trig(t), 0.0, 2 * math.pi, points=pts,
                              epsabs=tol, epsrel=1e-12, limit=400)
        out.append(-radius * v)
    return np.array(out)


def quadrature_pressure_torque(x, y, vx, vy, omega_j, omega_b, mu, radius, length, clearance):
    """Pressure-gradient shear torque on the journal, −(R/2) ∫ h ∂P/∂θ dθ with P = ∫p dz
    = μL³ max(0, G)/(2h³); ∂P/∂θ analytic (no integration by parts)."""
    wbar = omega_j + omega_b

    def integrand(t):
        ct, sn = math.cos(t), math.sin(t)
        h = clearance - x * ct - y * sn
        g = wbar * (y * ct - x * sn) + 2 * (vx * ct + vy * sn)
        if g <= 0.0:
            return 0.0
        dg = wbar * (-y * sn - x * ct) + 2 * (-vx * sn + vy * ct)
        dh = x * sn - y * ct
        dp = 0.5 * mu * length**3 * (dg / h**3 - 3 * g * dh / h**4)
        return h * dp

    pts = _zeros_of_wedge(x, y, vx, vy, wbar)
    tol = 1e-13 * _force_scale(x, y, vx, vy, wbar, mu, radius, length, clearance) * clearance / radius
    v, _ = integrate.quad(integrand, 0.0, 2 * math.pi, points=pts, epsabs=tol, epsrel=1e-12,
                          limit=400)
    return -0.5 * radius * v


def _random_state(rng, eps_max=0.95):
    e = rng.uniform(0.0, eps_max)
    th = rng.uniform(0, 2 * math.pi)
    vscale = C * OMEGA * rng.choice([0.0, 1e-3, 0.1, 1.0, 10.0])
    vx, vy = rng.normal(0.0, 1.0, 2) * vscale
    wj, wb = rng.uniform(-2e4, 2e4, 2) * rng.choice([0.0, 1.0], 2)
    return (e * C * math.cos(th), e * C * math.sin(th), vx, vy, wj, wb)


# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("eps, fx, fy", [(0.1, -1.859504, 14.531305), (0.5, -81.000000, 110.188311),
                                         (0.8, -900.000000, 530.143760)])
def test_steady_force_table(eps, fx, fy):
    """docs/validation.md §1 table: μ = 0.01 Pa s, R = L = 4.5 mm, c = 15 µm, Ω_j = 1e4 rad/s, journal at
    (εc, 0): forces to 1e-6 relative."""
    got = short_bearing_force(eps * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU, R, L, C)
    assert got == pytest.approx((fx, fy), rel=1e-6)


@pytest.mark.parametrize("eps", [1e-6, 0.05, 0.3, 0.7, 0.9, 0.98])
def test_steady_force_polar_closed_form(eps):
    """docs/validation.md §1: F_r = μΩR L³ε²/(c²(1−ε²)²) toward the centre, F_t = πμΩRL³ε/(4c²(1−ε²)^{3/2})
    ahead of the line of centres, with ω̄ = Ω_j + Ω_b (bearing spinning too), any position angle."""
    wj, wb, th = 7e3, 3e3, 2.1
    x, y = eps * C * math.cos(th), eps * C * math.sin(th)
    fr = MU * (wj + wb) * R * L**3 * eps**2 / (C**2 * (1 - eps**2) ** 2)
    ft = math.pi * MU * (wj + wb) * R * L**3 * eps / (4 * C**2 * (1 - eps**2) ** 1.5)
    er = np.array([math.cos(th), math.sin(th)])
    et = np.array([-math.sin(th), math.cos(th)])
    want = -fr * er + ft * et
    got = np.array(short_bearing_force(x, y, 0.0, 0.0, wj, wb, MU, R, L, C))
    assert np.abs(got - want).max() <= 1e-9 * np.abs(want).max()


def test_closed_form_matches_quadrature_random_states():
    """docs/validation.md §1: the closed form agrees with direct quadrature of the pressure to ≤ 1e-6
    relative over random states with ε < 0.95 (random velocities, spins of either sign, ω̄ = 0)."""
    rng = np.random.default_rng(20240601)
    worst = 0.0
    for _ in range(60):
        s = _random_state(rng)
        ref = quadrature_force(*s, MU, R, L, C)
        got = np.array(short_bearing_force(*s, MU, R, L, C))
        scale = np.abs(ref).max()
        if scale == 0.0:
            assert np.all(got == 0.0)
            continue
        worst = max(worst, np.abs(got - ref).max() / scale)
    assert worst <= 1e-6


@pytest.mark.parametrize("state", [
    (0.6 * C, 0.0, 0.0, 0.0, OMEGA, 0.0),          # a₂ = 0, a₁ > 0
    (-0.6 * C, 0.0, 0.0, 0.0, OMEGA, 0.0),         # a₂ = 0, a₁ < 0: the atan/sign form fails here
    (0.0, 0.6 * C, 0.0, 0.0, OMEGA, 0.0),
    (0.0, -0.6 * C, 0.0, 0.0, OMEGA, 0.0),
    (0.3 * C, 0.2 * C, 0.0, 0.0, -OMEGA, 0.0),     # reversed spin
    (0.3 * C, 0.2 * C, 0.0, 0.0, OMEGA, -OMEGA),   # ω̄ = 0, at rest: no force
    (0.3 * C, -0.4 * C, 0.1 * C * OMEGA, 0.0, 0.0, 0.0),   # pure squeeze
    (0.0, 0.0, 0.0, 0.2 * C * OMEGA, OMEGA, 0.0),  # centred, moving
    (0.5 * C, 0.0, 0.0, 0.5 * 0.5 * C * OMEGA, OMEGA, 0.0),  # half-speed whirl: a = 0
])
def test_closed_form_matches_quadrature_special_states(state):
    """docs/validation.md §1: robust start angle α = atan2(a₂, a₁) + π, including a₂ = 0 with a₁ < 0,
    reversed spins, ω̄ = 0 and the half-frequency whirl orbit where the wedge vanishes."""
    ref = quadrature_force(*state, MU, R, L, C)
    got = np.array(short_bearing_force(*state, MU, R, L, C))
    scale = _force_scale(*state[:4], state[4] + state[5], MU, R, L, C)
    assert np.abs(got - ref).max() <= 1e-9 * max(np.abs(ref).max(), scale)


def test_jacobians_match_central_differences():
    """Analytic ∂F/∂(x, y), ∂F/∂(ẋ, ẏ), ∂F/∂ω̄ of short_bearing_force_jacobian against central
    differences of short_bearing_force (≤ 1e-6 relative to the largest entry of each block)."""
    rng = np.random.default_rng(7)
    for _ in range(100):
        e = rng.uniform(0.0, 0.95)
        th = rng.uniform(0, 2 * math.pi)
        s = np.array([e * C * math.cos(th), e * C * math.sin(th), *(rng.normal(0, 1, 2) * C * 1e3)])
        wj, wb = rng.uniform(-2e4, 2e4, 2)
        r = np.array(short_bearing_force_jacobian(*s, wj, wb, MU, R, L, C))
        assert r[:2] == pytest.approx(short_bearing_force(*s, wj, wb, MU, R, L, C), rel=1e-13)
        ja = np.array([[r[2], r[3], r[6], r[7], r[10]], [r[4], r[5], r[8], r[9], r[11]]])
        jn = np.empty((2, 5))
        for k in range(5):
            if k < 2:
                h = 1e-7 * C
            elif k < 4:
                h = 1e-6 * max(abs(s[2]), abs(s[3]), C * 1e3)
            else:
                h = 1e-5 * abs(wj + wb)
            sp, sm = s.copy(), s.copy()
            wp = wm = 0.0
            if k < 4:
                sp[k] += h
                sm[k] -= h
            else:
                wp, wm = h, -h
            fp = np.array(short_bearing_force(*sp, wj + wp, wb, MU, R, L, C))
            fm = np.array(short_bearing_force(*sm, wj + wm, wb, MU, R, L, C))
            jn[:, k] = (fp - fm) / (2 * h)
        for block in (slice(0, 2), slice(2, 4), slice(4, 5)):
            scale = np.abs(jn[:, block]).max()
            assert np.abs(ja[:, block] - jn[:, block]).max() <= 1e-6 * scale


def test_damping_symmetric_and_positive_definite():
    """Short-bearing damping C = −∂F/∂q̇ = (μRL³/c³) ∫ n nᵀ/H³ over the π-arc: symmetric, positive
    definite (docs/validation.md §2 b tables are symmetric)."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        s = _random_state(rng)
        r = short_bearing_force_jacobian(*s, MU, R, L, C)
        cm = -np.array([[r[6], r[7]], [r[8], r[9]]])
        assert cm[0, 1] == cm[1, 0]
        assert np.all(np.linalg.eigvalsh(cm) > 0)


def test_centre_coefficients_closed_form():
    """At the centre, static: K = (μω̄RL³/c³)·[[0, π/4], [−π/4, 0]], C = (μRL³/c³)(π/2) I
    (limit ε → 0 of docs/validation.md §2: w̄·a, w̄·b with w̄ = πε/4)."""
    r = short_bearing_force_jacobian(0.0, 0.0, 0.0, 0.0, OMEGA, 0.0, MU, R, L, C)
    kk = MU * OMEGA * R * L**3 / C**3
    kc = MU * R * L**3 / C**3
    assert -np.array([[r[2], r[3]], [r[4], r[5]]]) == pytest.approx(
        kk * np.array([[0, math.pi / 4], [-math.pi / 4, 0]]), abs=1e-12 * kk)
    assert -np.array([[r[6], r[7]], [r[8], r[9]]]) == pytest.approx(kc * math.pi / 2 * np.eye(2), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# contact / clamping
@pytest.mark.parametrize("eps", [EPS_MAX, 0.9999, 1.0, 1.5, 1e3])
def test_defined_at_and_beyond_contact(eps):
    """ε ≥ EPS_MAX: ε is clamped (radial projection), never NaN; the force equals the force at
    ε = EPS_MAX on the same ray, and the Jacobians are those of the clamped map (checked by central
    differences)."""
    th = 0.7
    x, y = eps * C * math.cos(th), eps * C * math.sin(th)
    v = (0.3 * C * OMEGA, -0.2 * C * OMEGA)
    f = np.array(short_bearing_force(x, y, *v, OMEGA, 0.0, MU, R, L, C))
    fc = np.array(short_bearing_force(EPS_MAX * C * math.cos(th), EPS_MAX * C * math.sin(th), *v,
                                      OMEGA, 0.0, MU, R, L, C))
    assert np.all(np.isfinite(f)) and f == pytest.approx(fc, rel=1e-12)
    r = np.array(short_bearing_force_jacobian(x, y, *v, OMEGA, 0.0, MU, R, L, C))
    assert np.all(np.isfinite(r))
    torques = film_torques(x, y, *v, OMEGA, 0.0, MU, R, L, C)
    assert np.all(np.isfinite(torques))
    if eps > EPS_MAX * (1 + 1e-6):
        h = 1e-9 * eps * C
        for k, (dx, dy) in enumerate(((h, 0.0), (0.0, h))):
            fp = np.array(short_bearing_force(x + dx, y + dy, *v, OMEGA, 0.0, MU, R, L, C))
            fm = np.array(short_bearing_force(x - dx, y - dy, *v, OMEGA, 0.0, MU, R, L, C))
            col = (fp - fm) / (2 * h)
            assert np.array([r[2 + k], r[4 + k]]) == pytest.approx(col, rel=1e-4, abs=1e-6 * np.abs(col).max())


# ---------------------------------------------------------------------------------------------
# properties
eps_s = st.floats(0.0, 0.99)
ang_s = st.floats(0.0, 2 * math.pi)
vel_s = st.floats(-10.0, 10.0, allow_subnormal=False)       # in units of c·Ω
spin_s = st.floats(-3e4, 3e4)


@settings(max_examples=300, deadline=None)
@given(eps_s, ang_s, vel_s, vel_s, spin_s, spin_s)
def test_force_finite_below_099(eps, th, u, v, wj, wb):
    """Force and Jacobians are finite for every state with ε < 0.99."""
    s = (eps * C * math.cos(th), eps * C * math.sin(th), u * C * OMEGA, v * C * OMEGA, wj, wb)
    assert np.all(np.isfinite(short_bearing_force(*s, MU, R, L, C)))
    assert np.all(np.isfinite(short_bearing_force_jacobian(*s, MU, R, L, C)))


@settings(max_examples=300, deadline=None)
@given(eps_s, ang_s, vel_s, vel_s, spin_s, spin_s, ang_s)
def test_rotating_the_state_rotates_the_force(eps, th, u, v, wj, wb, phi):
    """Isotropy: F(Q r, Q v) = Q F(r, v) for every rotation Q."""
    x, y = eps * C * math.cos(th), eps * C * math.sin(th)
    vx, vy = u * C * OMEGA, v * C * OMEGA
    c, s = math.cos(phi), math.sin(phi)
    q = np.array([[c, -s], [s, c]])
    f = np.array(short_bearing_force(x, y, vx, vy, wj, wb, MU, R, L, C))
    xr, yr = q @ (x, y)
    vxr, vyr = q @ (vx, vy)
    fr = np.array(short_bearing_force(xr, yr, vxr, vyr, wj, wb, MU, R, L, C))
    assert np.abs(fr - q @ f).max() <= 1e-9 * max(np.abs(f).max(), 1e-300)


@settings(deadline=None)
@given(spin_s, spin_s)
def test_zero_force_at_centre_at_rest(wj, wb):
    """Centred journal at rest: no force, whatever the spins."""
    assert short_bearing_force(0.0, 0.0, 0.0, 0.0, wj, wb, MU, R, L, C) == (0.0, 0.0)


@settings(max_examples=300, deadline=None)
@given(eps_s, ang_s, vel_s, vel_s, spin_s)
def test_pure_squeeze_does_negative_work(eps, th, u, v, spin):
    """ω̄ = 0 (Ω_b = −Ω_j): the film only resists the motion, F·v < 0 for v ≠ 0."""
    assume(math.hypot(u, v) > 1e-9)
    vx, vy = u * C * OMEGA, v * C * OMEGA
    f = short_bearing_force(eps * C * math.cos(th), eps * C * math.sin(th), vx, vy, spin, -spin,
                            MU, R, L, C)
    assert f[0] * vx + f[1] * vy < 0.0


@settings(max_examples=200, deadline=None)
@given(eps_s, ang_s, vel_s, vel_s, spin_s, spin_s)
def test_torque_identities(eps, th, u, v, wj, wb):
    """docs/validation.md §4: the pressure torque on each surface is −½(r × F)_z, the torques on journal
    and bearing sum to −(r × F)_z (moment balance of the film), the Couette parts are ∓T, and
    the power loss is ≥ 0."""
    x, y = eps * C * math.cos(th), eps * C * math.sin(th)
    vx, vy = u * C * OMEGA, v * C * OMEGA
    fx, fy = short_bearing_force(x, y, vx, vy, wj, wb, MU, R, L, C)
    rxf = x * fy - y * fx
    tj_p, tb_p, p_p = film_torques(x, y, vx, vy, wj, wb, MU, R, L, C, False, True)
    tj_c, tb_c, p_c = film_torques(x, y, vx, vy, wj, wb, MU, R, L, C, True, False)
    tj, tb, p = film_torques(x, y, vx, vy, wj, wb, MU, R, L, C, True, True)
    scale = abs(tj_c) + abs(rxf) + 1e-300
    assert tj_p == pytest.approx(-0.5 * rxf, abs=1e-12 * scale)
    assert tb_p == pytest.approx(-0.5 * rxf, abs=1e-12 * scale)
    tc = couette_torque(eps, wj, wb, MU, R, L, C)
    assert (tj_c, tb_c) == pytest.approx((-tc, tc), abs=1e-12 * scale)
    assert tj + tb == pytest.approx(-rxf, abs=1e-12 * scale)
    assert p_c >= 0.0 and p_p >= -1e-12 * (abs(p_c) + abs(p_p) + 1e-300)
    assert p == pytest.approx(p_c + p_p, rel=1e-12, abs=1e-300)


def test_pressure_torque_matches_shear_quadrature():
    """The pressure part of the shear torque, −(R/2)∫ h ∂P/∂θ dθ by quadrature (no integration by
    parts), equals the kernel's −½(r × F)_z, ≤ 1e-6 relative (docs/validation.md §4 pressure term)."""
    rng = np.random.default_rng(11)
    for _ in range(25):
        s = _random_state(rng, 0.9)
        ref = quadrature_pressure_torque(*s, MU, R, L, C)
        tj, tb, _ = film_torques(*s, MU, R, L, C, False, True)
        assert tj == pytest.approx(ref, rel=1e-6, abs=1e-12 * abs(ref) + 1e-300)
        assert tb == tj


@pytest.mark.parametrize("eps", [0.0, 0.4, 0.9])
def test_couette_torque_closed_form(eps):
    """docs/validation.md §4: T = 2πμR³L(Ω_j − Ω_b)/(c√(1 − ε²)), against μR²L(ΔΩR)∫dθ/h by quadrature."""
    wj, wb = 2e4, 5e3
    integral, _ = integrate.quad(lambda t: 1.0 / (C * (1 - eps * math.cos(t))), 0, 2 * math.pi,
                                 epsabs=0, epsrel=1e-13)
    want = MU * R**3 * L * (wj - wb) * integral
    assert couette_torque(eps, wj, wb, MU, R, L, C) == pytest.approx(want, rel=1e-10)
    tj, tb, p = film_torques(eps * C, 0.0, 0.0, 0.0, wj, wb, MU, R, L, C, True, False)
    assert (tj, tb) == pytest.approx((-want, want), rel=1e-10)
    assert p == pytest.approx(want * (wj - wb), rel=1e-10)


def test_kernels_callable_from_numba():
    """The kernels compose inside other numba code (the run-up integrator calls them in a loop)."""
    from numba import njit

    @njit
    def total(n):
        acc = 0.0
        for i in range(n):
            e = 0.9 * i / n
            fx, fy = short_bearing_force(e * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU, R, L, C)
            r = short_bearing_force_jacobian(e * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU, R, L, C)
            t = film_torques(e * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU, R, L, C, True, True)
            acc += fy + r[0] * 0.0 + t[2] * 0.0
        return acc

    n = 100
    want = sum(short_bearing_force(0.9 * i / n * C, 0.0, 0.0, 0.0, OMEGA, 0.0, MU, R, L, C)[1]
               for i in range(n))
    assert total(n) == pytest.approx(want, rel=1e-12)
