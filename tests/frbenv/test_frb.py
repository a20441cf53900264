"""Floating ring bearing equilibrium and linearised films (docs/validation.md §2, §4)."""
import dataclasses
import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from frbenv.model.design import FloatingRingBearing, load_design
from frbenv.model.errors import ConvergenceError
from frbenv.films.short import EPS_MAX, film_torques, short_bearing_force
from frbenv.films.ring import (FilmState, RingEquilibrium, film_coefficients, film_eccentricity_from_load,
                        film_equilibrium, ring_equilibrium, ring_speed_ratio_centred)
from frbenv.rotor import static_deflection
from frbenv.model.units import GRAVITY_M_S2, RPM_TO_RAD_S

MU, R, L, C = 0.01, 4.5e-3, 4.5e-3, 15e-6
OMEGA = 1e4

BASE = FloatingRingBearing(name="frb", node=0, journal_radius_m=4.5e-3, inner_clearance_m=15e-6,
                           outer_clearance_m=45e-6, inner_length_m=5.0e-3, outer_length_m=5.625e-3,
                           ring_outer_radius_m=8.1e-3)
MU_I, MU_O = 3.5e-3, 4.2e-3


def load_for_eps(eps, mu=MU, omega=OMEGA, radius=R, length=L, clearance=C):
    """W from S(L/D)² = (1−ε²)²/(πε√(16ε² + π²(1−ε²))), S = μNLD(R/c)²/W (docs/validation.md §2)."""
    s_ld2 = (1 - eps**2) ** 2 / (math.pi * eps * math.sqrt(16 * eps**2 + math.pi**2 * (1 - eps**2)))
    s = s_ld2 / (length / (2 * radius)) ** 2
    return mu * omega / (2 * math.pi) * length * 2 * radius * (radius / clearance) ** 2 / s


TABLE_2 = [
    (0.1, (0.099191, -0.012693), [[2.5308, 9.7577], [-10.3811, 1.3284]],
     [[19.7905, -2.5325], [-2.5325, 20.4872]]),
    (0.3, (0.278503, -0.111517), [[2.4126, 2.6246], [-4.4825, 1.7949]],
     [[6.0612, -2.4270], [-2.4270, 8.1530]]),
    (0.5, (0.402862, -0.296146), [[2.2099, 0.8577], [-3.9766, 2.9233]],
     [[3.0539, -2.2450], [-2.2450, 6.6148]]),
]


@pytest.mark.parametrize("eps, pos, a, b", TABLE_2)
def test_validation_s2_equilibrium_and_coefficients(eps, pos, a, b):
    """docs/validation.md §2 (Friswell et al. 2010 §5.5): equilibrium (x/c, y/c) to 6 decimals and
    a = K c/W, b = C c ω̄/W to 4 decimals, load along −y, from the closed form (film_equilibrium)
    and from the analytic Jacobian and central differences of the nonlinear force."""
    w = load_for_eps(eps)
    fs = film_equilibrium((0.0, -w), OMEGA, 0.0, MU, R, L, C)
    assert fs.eccentricity == pytest.approx(eps, abs=1e-12)
    assert (fs.x_m / C, fs.y_m / C) == pytest.approx(pos, abs=5e-7)
    assert fs.stiffness_n_m * C / w == pytest.approx(np.array(a), abs=5e-5)
    assert fs.damping_ns_m * C * OMEGA / w == pytest.approx(np.array(b), abs=5e-5)
    for method in ("closed_form", "jacobian", "finite_difference"):
        k, c = film_coefficients(fs.x_m, fs.y_m, OMEGA, 0.0, MU, R, L, C, method=method)
        assert k * C / w == pytest.approx(np.array(a), abs=5e-5)
        assert c * C * OMEGA / w == pytest.approx(np.array(b), abs=5e-5)


@pytest.mark.parametrize("eps", [1e-7, 0.01, 0.2, 0.6, 0.8, 0.95, 0.99])
def test_closed_form_coefficients_equal_the_force_derivatives(eps):
    """The rotated closed form equals the analytic Jacobian (1e-10) and central differences (1e-6) of
    short_bearing_force at the equilibrium, from nearly centred to nearly touching."""
    w = load_for_eps(eps)
    fs = film_equilibrium((0.0, -w), OMEGA, 0.0, MU, R, L, C)
    kj, cj = film_coefficients(fs.x_m, fs.y_m, OMEGA, 0.0, MU, R, L, C, method="jacobian")
    kf, cf = film_coefficients(fs.x_m, fs.y_m, OMEGA, 0.0, MU, R, L, C, method="finite_difference",
                               rel_step=1e-7 * (1 - eps))
    for ref, tol in ((kj, 1e-10), (kf, 1e-6)):
        assert np.abs(fs.stiffness_n_m - ref).max() <= tol * np.abs(ref).max()
    for ref, tol in ((cj, 1e-10), (cf, 1e-6)):
        assert np.abs(fs.damping_ns_m - ref).max() <= tol * np.abs(ref).max()


@settings(max_examples=100, deadline=None)
@given(st.floats(-7.0, 3.0), st.floats(0.0, 2 * math.pi), st.floats(0.1, 0.9))
def test_any_load_direction(log10_w, angle, share):
    """Upward and oblique loads (a rotor hanging on one bearing): the film force at the equilibrium
    balances the load (1e-9) and the rotated closed form equals the force derivatives there."""
    w = 10.0**log10_w
    load = (w * math.cos(angle), w * math.sin(angle))
    wj, wb = share * OMEGA, (1 - share) * OMEGA
    fs = film_equilibrium(load, wj, wb, MU, R, L, C)
    f = short_bearing_force(fs.x_m, fs.y_m, 0.0, 0.0, wj, wb, MU, R, L, C)
    assert np.hypot(f[0] + load[0], f[1] + load[1]) <= 1e-9 * w
    kj, cj = film_coefficients(fs.x_m, fs.y_m, wj, wb, MU, R, L, C, method="jacobian")
    assert np.abs(fs.stiffness_n_m - kj).max() <= 1e-9 * np.abs(kj).max()
    assert np.abs(fs.damping_ns_m - cj).max() <= 1e-9 * np.abs(cj).max()


def test_sommerfeld_relation_over_many_decades():
    """docs/validation.md §2: ε solves S(L/D)² = (1−ε²)²/(πε√(16ε²+π²(1−ε²))) and tan φ = π√(1−ε²)/(4ε)
    from nearly centred (W → 0, solved in log space) to nearly touching films."""
    for w in np.logspace(-9, 5, 57):
        eps, phi = film_eccentricity_from_load(w, OMEGA, MU, R, L, C)
        assert 0.0 < eps < 1.0
        s_ld2 = MU * OMEGA / (2 * math.pi) * L * 2 * R * (R / C) ** 2 / w * (L / (2 * R)) ** 2
        rhs = (1 - eps**2) ** 2 / (math.pi * eps * math.sqrt(16 * eps**2 + math.pi**2 * (1 - eps**2)))
        assert rhs == pytest.approx(s_ld2, rel=1e-9)
        assert phi == pytest.approx(math.atan(math.pi * math.sqrt(1 - eps**2) / (4 * eps)), rel=1e-12)
    assert film_eccentricity_from_load(0.0, OMEGA, MU, R, L, C) == (0.0, math.pi / 2)


# ---------------------------------------------------------------------------------------------
# ring speed
@pytest.mark.parametrize("ci_over_co, rsr", [(0.5, 0.234), (1.0, 0.132), (1.96, 0.072)])
def test_rsr_centred_limit(ci_over_co, rsr):
    """docs/validation.md §4: R_o/R_i = 1.8, L_o/L_i = 1.125, equal viscosities: RSR = 0.234, 0.132, 0.072;
    the torque balance of nearly centred films (tiny load, no ring weight) gives the same ratio,
    with and without the pressure torque."""
    assert ring_speed_ratio_centred(1.0, 1.0, 1.0, 1.8, 1.0, 1.125, ci_over_co, 1.0) == pytest.approx(rsr, abs=5e-4)
    b = dataclasses.replace(BASE, ring_outer_radius_m=1.8 * BASE.journal_radius_m,
                            outer_length_m=1.125 * BASE.inner_length_m,
                            outer_clearance_m=BASE.inner_clearance_m / ci_over_co)
    want = ring_speed_ratio_centred(MU_I, MU_I, b.journal_radius_m, b.ring_outer_radius_m,
                                    b.inner_length_m, b.outer_length_m, b.inner_clearance_m,
                                    b.outer_clearance_m)
    for pt in (True, False):
        eq = ring_equilibrium(b, None, 100_000, (0.0, -1e-6), viscosities_pa_s=(MU_I, MU_I),
                              gravity_m_s2=0.0, pressure_torque=pt)
        assert eq.inner.eccentricity < 1e-6 and eq.outer.eccentricity < 1e-6
        assert eq.ring_speed_ratio == pytest.approx(want, rel=1e-9)


def test_eccentric_films_and_hot_inner_film_lower_rsr():
    """docs/validation.md §4: eccentric films and a hotter (thinner) inner film lower the ring speed ratio."""
    centred = ring_equilibrium(BASE, None, 50_000, (0.0, -1e-6), viscosities_pa_s=(MU_I, MU_O),
                               gravity_m_s2=0.0).ring_speed_ratio
    loaded = [ring_equilibrium(BASE, None, 50_000, (0.0, -w), viscosities_pa_s=(MU_I, MU_O)).ring_speed_ratio
              for w in (1.0, 5.0, 20.0)]
    assert centred > loaded[0] > loaded[1] > loaded[2]
    hot = ring_equilibrium(BASE, None, 50_000, (0.0, -1.0), viscosities_pa_s=(0.7 * MU_I, MU_O))
    assert hot.ring_speed_ratio < loaded[0]


def _check_equilibrium(eq: RingEquilibrium, b, load, mu_i, mu_o, g=GRAVITY_M_S2):
    """Independent checks with the film kernels: forces balance, torques on the ring cancel."""
    omega = eq.speed_rpm * RPM_TO_RAD_S
    wr = eq.ring_speed_ratio * omega
    assert eq.ring_speed_rad_s == pytest.approx(wr, rel=1e-15)
    fi = short_bearing_force(eq.inner.x_m, eq.inner.y_m, 0, 0, omega, wr, mu_i, b.journal_radius_m,
                             b.inner_length_m, b.inner_clearance_m)
    fo = short_bearing_force(eq.outer.x_m, eq.outer.y_m, 0, 0, wr, 0.0, mu_o, b.ring_outer_radius_m,
                             b.outer_length_m, b.outer_clearance_m)
    wi = math.hypot(*load)
    carried = (load[0], load[1] - b.ring_mass * g)
    assert abs(eq.ring_torque_nm) <= 1e-9 * abs(eq.inner.torque_bearing_nm)
    if eq.max_eccentricity >= EPS_MAX:       # beyond the kernels' clamp: nothing to compare with
        return False
    assert math.hypot(fi[0] + load[0], fi[1] + load[1]) <= 1e-9 * wi + 1e-300
    assert math.hypot(fo[0] + carried[0], fo[1] + carried[1]) <= 1e-9 * math.hypot(*carried) + 1e-300
    pt = eq.pressure_torque
    ti = film_torques(eq.inner.x_m, eq.inner.y_m, 0, 0, omega, wr, mu_i, b.journal_radius_m,
                      b.inner_length_m, b.inner_clearance_m, True, pt)
    to = film_torques(eq.outer.x_m, eq.outer.y_m, 0, 0, wr, 0.0, mu_o, b.ring_outer_radius_m,
                      b.outer_length_m, b.outer_clearance_m, True, pt)
    for fs, t in ((eq.inner, ti), (eq.outer, to)):
        assert (fs.torque_journal_nm, fs.torque_bearing_nm, fs.power_loss_w) == pytest.approx(t, rel=1e-9)
    assert abs(ti[1] + to[0]) <= 1e-9 * abs(ti[1])
    return True
    assert eq.journal_position_m == pytest.approx(eq.ring_position_m + eq.inner.position_m, rel=1e-15)


def test_ring_equilibrium_baseline():
    """Baseline at 100–220 krpm under its static reactions: forces and ring torques balance, and the
    ring speed ratio lies in the measured turbocharger range 0.2–0.35 (docs/validation.md §4, Deng)."""
    d = load_design()
    static = static_deflection(d)
    for b in d.floating_ring_bearings:
        load = static.load_on_bearing_n(b.name)
        for speed in (100_000, 220_000):
            eq = ring_equilibrium(b, d.oil, speed, load)
            _check_equilibrium(eq, b, load, eq.mu_inner_pa_s, eq.mu_outer_pa_s)
            assert 0.2 < eq.ring_speed_ratio < 0.35
            assert eq.power_loss_w > 0 and eq.inner.power_loss_w > eq.outer.power_loss_w
            assert eq.bearing == b.name and eq.max_eccentricity < 0.6


def test_equilibrium_grid():
    """Robust over clearance multipliers 0.5–2, lengths 0.5–2 (inner and outer independently),
    1–300 krpm, loads 0.05–50 N (down, up, oblique): every case converges with pressure_torque=False;
    with the pressure torque every case converges except where no forward ring speed exists, and
    for those the ring torque (from the film kernels at film equilibria) is shown negative on a
    grid of ring speed ratios over (0, 1), with ε_i > 0.9 at a slow ring: far outside short-bearing
    validity."""
    mults = (0.5, 1.0, 2.0)
    speeds = (1e3, 1e4, 1e5, 3e5)
    loads = (0.05, 0.5, 5.0, 50.0)
    no_root = 0
    n = 0
    checked = 0
    for (ci, co, li, lo), speed, w in itertools.product(itertools.product(mults, repeat=4), speeds, loads):
        b = dataclasses.replace(BASE, inner_clearance_m=BASE.inner_clearance_m * ci,
                                outer_clearance_m=BASE.outer_clearance_m * co,
                                inner_length_m=BASE.inner_length_m * li,
                                outer_length_m=BASE.outer_length_m * lo)
        ang = (-0.5 * math.pi, 0.5 * math.pi, 0.3)[n % 3]
        n += 1
        load = (w * math.cos(ang), w * math.sin(ang))
        eq = ring_equilibrium(b, None, speed, load, viscosities_pa_s=(MU_I, MU_O), pressure_torque=False)
        checked += _check_equilibrium(eq, b, load, MU_I, MU_O)
        assert 0.0 < eq.ring_speed_ratio < 1.0
        try:
            eq = ring_equilibrium(b, None, speed, load, viscosities_pa_s=(MU_I, MU_O))
        except ConvergenceError as err:
            no_root += 1
            assert "no forward ring speed" in str(err) and err.last is not None
            omega = speed * RPM_TO_RAD_S
            for lam in np.logspace(-6, 0, 13)[:-1]:
                fi = film_equilibrium(load, omega, lam * omega, MU_I, b.journal_radius_m,
                                      b.inner_length_m, b.inner_clearance_m)
                fo = film_equilibrium((load[0], load[1] - b.ring_mass * GRAVITY_M_S2), lam * omega, 0.0,
                                      MU_O, b.ring_outer_radius_m, b.outer_length_m, b.outer_clearance_m)
                assert fi.torque_bearing_nm + fo.torque_journal_nm < 0.0
                assert fi.eccentricity > (0.9 if lam < 1e-3 else 0.8)
            continue
        checked += _check_equilibrium(eq, b, load, MU_I, MU_O)
        assert 0.0 < eq.ring_speed_ratio < 1.0
    print(f"grid: {n} cases, {no_root} without a forward root, {checked} checked with the kernels")
    assert n == 1296 and no_root <= 0.02 * n and checked >= 0.9 * (2 * n - no_root)


def test_fixed_ring_speed_ratio():
    """ring_speed_ratio fixes Ω_r/Ω: the films still balance the loads; the ring torque is then not
    zero (it is what the torque balance would remove)."""
    load = (0.0, -3.0)
    eq = ring_equilibrium(BASE, None, 120_000, load, ring_speed_ratio=0.3, viscosities_pa_s=(MU_I, MU_O))
    assert eq.ring_speed_ratio == 0.3 and eq.evaluations == 0
    assert eq.ring_speed_rad_s == pytest.approx(0.3 * 120_000 * RPM_TO_RAD_S, rel=1e-15)
    free = ring_equilibrium(BASE, None, 120_000, load, viscosities_pa_s=(MU_I, MU_O))
    assert free.ring_speed_ratio < 0.3 and eq.ring_torque_nm < 0.0
    fi = short_bearing_force(eq.inner.x_m, eq.inner.y_m, 0, 0, eq.speed_rpm * RPM_TO_RAD_S,
                             eq.ring_speed_rad_s, MU_I, BASE.journal_radius_m, BASE.inner_length_m,
                             BASE.inner_clearance_m)
    assert fi == pytest.approx((0.0, 3.0), abs=1e-9)


def test_hanging_rotor_upward_load():
    """A rotor hanging on one bearing pushes the journal up: journal above the bearing centre, ring
    weight still down, both films' closed-form K and C equal central differences of the force."""
    load = (0.0, 2.0)
    eq = ring_equilibrium(BASE, None, 80_000, load, viscosities_pa_s=(MU_I, MU_O))
    _check_equilibrium(eq, BASE, load, MU_I, MU_O)
    assert eq.inner.y_m > 0.0
    assert eq.outer.force_n == pytest.approx((0.0, -(2.0 - BASE.ring_mass * GRAVITY_M_S2)), rel=1e-14)
    omega = eq.speed_rpm * RPM_TO_RAD_S
    films = ((eq.inner, omega, eq.ring_speed_rad_s, MU_I, BASE.journal_radius_m, BASE.inner_length_m,
              BASE.inner_clearance_m),
             (eq.outer, eq.ring_speed_rad_s, 0.0, MU_O, BASE.ring_outer_radius_m, BASE.outer_length_m,
              BASE.outer_clearance_m))
    for fs, *args in films:
        k, c = film_coefficients(fs.x_m, fs.y_m, *args, method="finite_difference")
        assert np.abs(fs.stiffness_n_m - k).max() <= 1e-6 * np.abs(k).max()
        assert np.abs(fs.damping_ns_m - c).max() <= 1e-6 * np.abs(c).max()


def test_result_types_and_immutability():
    eq = ring_equilibrium(BASE, None, 100_000, (0.0, -2.0), viscosities_pa_s=(MU_I, MU_O))
    assert isinstance(eq.inner, FilmState) and eq.inner.stiffness_n_m.shape == (2, 2)
    with pytest.raises(ValueError):
        eq.inner.stiffness_n_m[0, 0] = 1.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        eq.ring_speed_ratio = 0.5
    assert eq.ring_speed_rpm == pytest.approx(eq.ring_speed_ratio * 100_000, rel=1e-12)


def test_oil_from_design():
    """ring_equilibrium takes the film viscosities from the oil at inlet + rises."""
    d = load_design()
    b = d.floating_ring_bearings[0]
    from frbenv.model.oil import film_viscosities_pa_s
    eq = ring_equilibrium(b, d.oil, 150_000, (0.0, -1.0))
    assert (eq.mu_inner_pa_s, eq.mu_outer_pa_s) == film_viscosities_pa_s(d.oil)


@pytest.mark.parametrize("kw, err, match", [
    (dict(speed_rpm=0.0), ValueError, "speed_rpm"),
    (dict(speed_rpm=float("nan")), ValueError, "speed_rpm"),
    (dict(load_n=(0.0, float("inf"))), ValueError, "load_n"),
    (dict(load_n=(1.0, 2.0, 3.0)), ValueError, "load_n"),
    (dict(ring_speed_ratio=0.0), ValueError, "ring_speed_ratio"),
    (dict(ring_speed_ratio=1.5), ValueError, "ring_speed_ratio"),
    (dict(viscosities_pa_s=None), ValueError, "oil"),
    (dict(viscosities_pa_s=(0.0, 1e-3)), ValueError, "viscosities"),
    (dict(bearing=dataclasses.replace(BASE, inner_clearance_m=-1e-6)), ValueError, "inner_clearance_m"),
])
def test_bad_input(kw, err, match):
    args = dict(bearing=BASE, oil=None, speed_rpm=1e5, load_n=(0.0, -1.0), viscosities_pa_s=(MU_I, MU_O))
    args.update(kw)
    with pytest.raises(err, match=match):
        ring_equilibrium(args.pop("bearing"), args.pop("oil"), args.pop("speed_rpm"), args.pop("load_n"), **args)


def test_bad_film_coefficient_input():
    with pytest.raises(ValueError, match="eccentricity"):
        film_coefficients(C, 0.0, OMEGA, 0.0, MU, R, L, C)
    with pytest.raises(ValueError, match="omega"):
        film_coefficients(0.3 * C, 0.0, -OMEGA, 0.0, MU, R, L, C)
    with pytest.raises(ValueError, match="method"):
        film_coefficients(0.3 * C, 0.0, OMEGA, 0.0, MU, R, L, C, method="spline")
    with pytest.raises(ValueError, match="omega"):
        film_equilibrium((0.0, -1.0), 0.0, 0.0, MU, R, L, C)


def test_scalar_inputs_take_numpy_numbers_and_refuse_bools():
    """One validator (frbenv.model.checks.real): NumPy scalars pass bit for bit, bool and str are
    refused with a TypeError naming the field."""
    a = ring_equilibrium(BASE, None, 1e5, (0.0, -1.0), viscosities_pa_s=(MU_I, MU_O))
    b = ring_equilibrium(BASE, None, np.int64(100_000), (0.0, -1.0),
                         viscosities_pa_s=(np.float64(MU_I), np.float64(MU_O)))
    assert a.ring_speed_ratio == b.ring_speed_ratio and np.array_equal(a.journal_position_m, b.journal_position_m)
    with pytest.raises(TypeError, match="speed_rpm must be a number"):
        ring_equilibrium(BASE, None, True, (0.0, -1.0), viscosities_pa_s=(MU_I, MU_O))
    with pytest.raises(TypeError, match=r"viscosities_pa_s\[1\] must be a number"):
        ring_equilibrium(BASE, None, 1e5, (0.0, -1.0), viscosities_pa_s=(MU_I, "4e-3"))
    with pytest.raises(ValueError, match="gravity_m_s2 must be >= 0"):
        ring_equilibrium(BASE, None, 1e5, (0.0, -1.0), viscosities_pa_s=(MU_I, MU_O), gravity_m_s2=-1.0)


@pytest.mark.parametrize("module, forbidden", [("frbenv.films.short_ring", "frbenv.films.fdm"),
                                               ("frbenv.films.fdm_ring", "frbenv.films.short_ring"),
                                               ("frbenv.films.ring", "frbenv.films.fdm")])
def test_film_models_load_nothing_of_each_other(module, forbidden):
    """Neither film model imports the other; the dispatcher loads the fdm model on first use only."""
    import subprocess
    import sys
    code = f"import sys, {module}; print(sorted(m for m in sys.modules if m.startswith({forbidden!r})))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]"


def test_compile_check_follows_numba_cache_dir(tmp_path):
    """With NUMBA_CACHE_DIR set, the kernels are looked for there (an empty one: not compiled)."""
    import os
    import subprocess
    import sys
    code = ("from pathlib import Path; from frbenv.cli.common import _cache_dir, kernels_compiled; "
            "import frbenv.linear.point_kernel as m; "
            "print(kernels_compiled('linear'), Path(_cache_dir(m.__name__, Path(m.__file__))).is_relative_to(Path(%r)))"
            % str(tmp_path))
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path)),
                         capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.split() == ["False", "True"]
