"""Finite-difference Reynolds film (frbenv.films.fdm, equilibria frbenv.films.fdm_ring): limits,
convergence, symmetry, feeds, flows, torques, input checks, and the same interface as the short
bearing in the ring equilibrium (the film-model registry) and the linear screen."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from frbenv.films import fdm as R
from frbenv.films import registry
from frbenv.films.fdm_ring import film_equilibrium_fdm, ring_equilibrium_fdm
from frbenv.model.design import load_design, parse_design
from frbenv.model.errors import DesignError
from frbenv.films.short import short_bearing_force
from frbenv.films.ring import film_coefficients, ring_equilibrium

MU, RAD, C, W = 0.01, 0.01, 2e-5, 1000.0      # Pa s, m, m, rad/s


def _solve(x, y, vx=0.0, vy=0.0, wj=W, wb=0.0, ld=0.5, **kw):
    return R.solve_film(x * C, y * C, vx, vy, wj, wb, MU, RAD, ld * 2 * RAD, C, **kw)


def _rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


# ---------------------------------------------------------------------------------------------
# grid convergence
def test_grid_convergence_observed_order():
    """Full film and Gümbel: observed order 2.0 (the scheme's; Gümbel thanks to the sub-cell
    integration of the clipped field); Reynolds (PSOR free boundary): irregular, ≥ 1 overall."""
    grids = [(32, 8), (64, 16), (128, 32), (256, 64)]
    orders = {}
    for cav in ("none", "gumbel", "reynolds"):
        f = np.array([_solve(0.3, -0.4, cavitation=cav, grid=R.FdmGrid(*g), tol=1e-13,
                             max_iter=100000).force_n for g in grids])
        d = np.linalg.norm(np.diff(f, axis=0), axis=1)
        orders[cav] = (np.log2(d[:-1] / d[1:]), math.log2(d[0] / d[-1]) / 2.0)
        assert d[-1] < 4e-4 * np.linalg.norm(f[-1]), cav        # 128 → 256 changes F by < 0.04 %
    for cav in ("none", "gumbel"):
        p, _ = orders[cav]
        assert np.all(np.abs(p - 2.0) < 0.05), (cav, p)          # 2.011, 2.003; 2.009, 2.029
    assert orders["reynolds"][1] > 1.0, orders                   # 0.38, 4.05; 2.2 overall
    # default grid (48 x 12) against the Richardson extrapolation of the full film: < 0.2 %
    f48 = _solve(0.3, -0.4, cavitation="none").force_n
    f96 = _solve(0.3, -0.4, cavitation="none", grid=R.FdmGrid(96, 24)).force_n
    assert _rel(f48, (4 * f96 - f48) / 3) < 2e-3


# ---------------------------------------------------------------------------------------------
# limits
@pytest.mark.parametrize("state", [(0.3, -0.4, 0.0, 0.0, W, 0.0),          # journal spinning
                                   (-0.6, 0.2, 0.0, 0.0, 700.0, 300.0),    # both surfaces
                                   (0.5, 0.1, 4e-3, -6e-3, 800.0, 0.0),    # wedge + squeeze
                                   (0.2, 0.3, 0.0, 0.01, 0.0, 0.0)])       # pure squeeze
def test_short_bearing_limit(state):
    """Gümbel FDM → short_bearing_force as L/D → 0: < 0.2 % at L/D = 0.02, error ∝ (L/D)²."""
    x, y, vx, vy, wj, wb = state
    err = []
    for ld in (0.02, 0.05):
        fs = short_bearing_force(x * C, y * C, vx, vy, wj, wb, MU, RAD, ld * 2 * RAD, C)
        s = _solve(x, y, vx, vy, wj, wb, ld, cavitation="gumbel", grid=R.FdmGrid(192, 8))
        err.append(_rel(s.force_n, fs))
    assert err[0] < 2e-3, err
    assert err[1] < 1.2e-2, err
    assert 3.0 < err[1] / err[0] < 9.0, err          # (0.05/0.02)² = 6.25


def test_long_bearing_limit():
    """L/D → ∞: force per length → Sommerfeld (full film) and Gümbel (half film) closed forms.

    The end effect is O(D/L); the Richardson combination 2 f(2L) − f(L) removes it (< 0.5 %)."""
    eps = 0.5
    k = 6 * MU * W * RAD**3 / C**2
    ref = {"none": np.array([0.0, 2 * k * math.pi * eps / ((2 + eps**2) * math.sqrt(1 - eps**2))]),
           "gumbel": k * np.array([-2 * eps**2 / ((2 + eps**2) * (1 - eps**2)),
                                   math.pi * eps / ((2 + eps**2) * math.sqrt(1 - eps**2))])}
    for cav, fl in ref.items():
        per_len = {}
        for ld in (8, 16, 32):
            s = _solve(eps, 0.0, ld=ld, cavitation=cav, grid=R.FdmGrid(96, 4 * ld))
            per_len[ld] = s.force_n / (ld * 2 * RAD)
        e = {ld: _rel(f, fl) for ld, f in per_len.items()}
        assert e[8] > e[16] > e[32] and e[32] < 0.03, (cav, e)
        assert _rel(2 * per_len[32] - per_len[16], fl) < 5e-3, cav
    # mid-plane pressure of the long full film: Sommerfeld p(θ) (h = c(1 − ε cos θ) here)
    s = _solve(eps, 0.0, ld=32, cavitation="none", grid=R.FdmGrid(96, 128))
    th = s.theta_rad
    ps = -6 * MU * W * RAD**2 / C**2 * eps * np.sin(th) * (2 - eps * np.cos(th)) / (
        (2 + eps**2) * (1 - eps * np.cos(th))**2)
    assert np.max(np.abs(s.pressure_pa[:, 0] - ps)) < 0.01 * np.max(np.abs(ps))


# ---------------------------------------------------------------------------------------------
# surface speeds and squeeze
@pytest.mark.parametrize("cav", ["none", "gumbel", "reynolds"])
def test_only_the_sum_of_surface_speeds_loads_the_film(cav):
    a = _solve(0.4, 0.2, 1e-3, 0.0, 700.0, 300.0, cavitation=cav, tol=1e-12)
    b = _solve(0.4, 0.2, 1e-3, 0.0, 1000.0, 0.0, cavitation=cav, tol=1e-12)
    np.testing.assert_allclose(a.force_n, b.force_n, rtol=1e-9)
    # the Couette torque follows Ω_j − Ω_b: T_j + T_b = −(r × F)_z in both
    for s in (a, b):
        rxf = C * (0.4 * s.force_n[1] - 0.2 * s.force_n[0])
        assert s.torque_journal_nm + s.torque_bearing_nm == pytest.approx(-rxf, rel=1e-12, abs=1e-18)
    assert a.torque_journal_nm - a.torque_bearing_nm != pytest.approx(
        b.torque_journal_nm - b.torque_bearing_nm, rel=0.1)


def test_full_film_is_linear_in_wedge_and_squeeze():
    f_w = _solve(0.3, 0.5, 0.0, 0.0, W, 0.0, cavitation="none").force_n
    f_v = _solve(0.3, 0.5, 2e-3, -1e-3, 0.0, 0.0, cavitation="none").force_n
    f = _solve(0.3, 0.5, 2e-3, -1e-3, W, 0.0, cavitation="none").force_n
    np.testing.assert_allclose(f, f_w + f_v, rtol=1e-10)
    # squeeze of the half film at small L/D: the short bearing's velocity dependence
    fs = short_bearing_force(0.3 * C, 0.5 * C, 2e-3, -1e-3, 0.0, 0.0, MU, RAD, 0.04 * RAD, C)
    s = _solve(0.3, 0.5, 2e-3, -1e-3, 0.0, 0.0, ld=0.02, cavitation="gumbel", grid=R.FdmGrid(192, 8))
    assert _rel(s.force_n, fs) < 2e-3


def test_coefficients_tend_to_short_bearing():
    """K, C by perturbation of the Gümbel FDM film vs the closed form at L/D = 0.05 (0.8 %, 0.4 %)."""
    x, y, w = 0.3 * C, -0.5 * C, 2e4
    ks, cs = film_coefficients(x, y, w, 0.0, MU, RAD, 0.1 * RAD, C)
    k, c = R.film_coefficients_fdm(x, y, w, 0.0, MU, RAD, 0.1 * RAD, C, cavitation="gumbel",
                                   grid=R.FdmGrid(192, 8))
    assert _rel(k, ks) < 0.015 and _rel(c, cs) < 0.01, (_rel(k, ks), _rel(c, cs))


# ---------------------------------------------------------------------------------------------
# symmetry
@pytest.mark.parametrize("cav", ["none", "gumbel", "reynolds"])
def test_symmetric_pressures(cav):
    """Mirror half = full length (p(z) = p(−z)); reflection y → −y with reversed spin."""
    kw = dict(cavitation=cav, tol=1e-12, max_iter=50000)
    half = _solve(0.4, -0.3, 1e-3, 2e-3, **kw)
    full = _solve(0.4, -0.3, 1e-3, 2e-3, grid=R.FdmGrid(48, 12, symmetric=False), **kw)
    p = full.pressure_pa
    np.testing.assert_allclose(p, p[:, ::-1], atol=1e-9 * p.max())
    np.testing.assert_allclose(half.pressure_pa, p[:, 6:], atol=1e-8 * p.max())
    np.testing.assert_allclose(half.force_n, full.force_n, rtol=1e-7)
    # reflection about the x axis: (x, y, ẋ, ẏ, ω) → (x, −y, ẋ, −ẏ, −ω): p(θ) → p(−θ), F → (fx, −fy)
    m = R.solve_film(0.4 * C, 0.3 * C, 1e-3, -2e-3, -W, 0.0, MU, RAD, RAD, C, **kw)
    np.testing.assert_allclose(m.pressure_pa, np.roll(half.pressure_pa[::-1], 1, axis=0),
                               atol=1e-8 * p.max())
    np.testing.assert_allclose(m.force_n, half.force_n * (1, -1), rtol=1e-7)


def test_centred_fed_film_carries_no_load():
    for feed in (R.Feed("groove", groove_width_m=1e-3), R.Feed("holes", n_holes=4, hole_diameter_m=2e-3)):
        s = _solve(0.0, 0.0, feed=feed, supply_pressure_pa=3e5, cavitation="reynolds", tol=1e-12)
        assert np.all(np.abs(s.force_n) < 1e-8 * 3e5 * RAD * 2 * RAD), feed
        assert s.pressure_pa.min() >= 0.0 and s.max_pressure_pa == pytest.approx(3e5)


# ---------------------------------------------------------------------------------------------
# oil feed
def test_ambient_groove_splits_into_two_plain_films():
    """A groove at ambient pressure = two plain films of the land length (exact on the grid)."""
    L, w = 2 * RAD, 2e-3
    for cav in ("gumbel", "reynolds"):
        g = R.solve_film(0.3 * C, -0.5 * C, 0, 0, W, 0, MU, RAD, L, C, cavitation=cav, tol=1e-12,
                         grid=R.FdmGrid(48, 24), feed=R.Feed("groove", groove_width_m=w, pressure_pa=0.0))
        p = R.solve_film(0.3 * C, -0.5 * C, 0, 0, W, 0, MU, RAD, (L - w) / 2, C, cavitation=cav,
                         tol=1e-12, grid=R.FdmGrid(48, 12))
        np.testing.assert_allclose(g.force_n, 2 * p.force_n, rtol=1e-6)
        assert g.side_leakage_m3_s == pytest.approx(p.side_leakage_m3_s, rel=1e-6)


def test_ambient_holes_in_the_cavitated_zone_change_nothing():
    """Reynolds film: holes at ambient pressure inside the cavitated arc = the plain film."""
    plain = _solve(0.6, 0.0, cavitation="reynolds", tol=1e-12)
    cav_theta = plain.theta_rad[plain.pressure_pa[:, 0] <= 0.0]
    hole_deg = math.degrees(cav_theta[len(cav_theta) // 2])
    fed = _solve(0.6, 0.0, cavitation="reynolds", tol=1e-12,
                 feed=R.Feed("holes", n_holes=1, hole_diameter_m=1e-3, angle_deg=hole_deg),
                 supply_pressure_pa=0.0)
    np.testing.assert_allclose(fed.force_n, plain.force_n, rtol=1e-6)
    np.testing.assert_allclose(fed.pressure_pa, plain.pressure_pa, atol=1e-6 * plain.max_pressure_pa)
    # the same holes in the pressurised arc are sinks: less load
    worse = _solve(0.6, 0.0, cavitation="reynolds", tol=1e-12,
                   feed=R.Feed("holes", n_holes=1, hole_diameter_m=1e-3, angle_deg=hole_deg + 180.0),
                   supply_pressure_pa=0.0)
    assert np.linalg.norm(worse.force_n) < 0.95 * np.linalg.norm(plain.force_n)      # measured 0.92


def test_supply_pressure_effects():
    groove = R.Feed("groove", groove_width_m=1e-3)
    holes = R.Feed("holes", n_holes=2, hole_diameter_m=1.5e-3, angle_deg=90.0)
    # full film: a groove adds a θ-uniform pressure (no force); holes add a force linear in p_s
    f = [_solve(0.5, 0.2, feed=groove, supply_pressure_pa=ps, cavitation="none").force_n for ps in (0, 4e5)]
    np.testing.assert_allclose(f[1], f[0], rtol=1e-9)
    f = [_solve(0.5, 0.2, feed=holes, supply_pressure_pa=ps, cavitation="none", tol=1e-12).force_n
         for ps in (0, 2e5, 4e5)]
    np.testing.assert_allclose(f[2] - f[1], f[1] - f[0], rtol=1e-6)
    # cavitated film: supply refills the divergent arc; the film tends to the full (Sommerfeld) film
    full = _solve(0.5, 0.0, feed=groove, cavitation="none").force_n
    att = []
    for ps in (0.0, 1e5, 1e6, 1e8):
        s = _solve(0.5, 0.0, feed=groove, supply_pressure_pa=ps, cavitation="reynolds", tol=1e-10)
        att.append(math.atan2(s.force_n[1], -s.force_n[0]))       # angle from the restoring direction
    assert att == sorted(att) and att[-1] == pytest.approx(math.pi / 2, abs=1e-6)
    assert _rel(s.force_n, full) < 1e-6


def test_inner_supply_centrifugal_head():
    p = R.inner_supply_pressure_pa(2e5, 1000.0, 0.008, 0.0045, density_kg_m3=850.0)
    assert p == pytest.approx(2e5 - 0.5 * 850 * 1e6 * (0.008**2 - 0.0045**2))
    assert R.inner_supply_pressure_pa(2e5, 7000.0, 0.0081, 0.0045) == 0.0      # starved
    with pytest.raises(ValueError, match="ring_outer_radius_m"):
        R.inner_supply_pressure_pa(2e5, 10.0, 0.004, 0.0045)


# ---------------------------------------------------------------------------------------------
# outputs: flows, torques, power
def test_flows():
    L, w, ps = 2 * RAD, 2e-3, 2e5
    groove = R.Feed("groove", groove_width_m=w)
    s = R.solve_film(0, 0, 0, 0, W, 0, MU, RAD, L, C, feed=groove, supply_pressure_pa=ps)
    q = 2 * 2 * math.pi * RAD * C**3 * ps / (12 * MU * (L - w) / 2)      # two lands, Poiseuille
    assert s.side_leakage_m3_s == pytest.approx(q, rel=1e-9)
    assert s.feed_flow_m3_s == pytest.approx(q, rel=1e-9)
    # eccentric full film fed by holes: what the holes put in leaves at the lands (mass balance)
    holes = R.Feed("holes", n_holes=3, hole_diameter_m=1.5e-3, angle_deg=30.0)
    s = _solve(0.5, -0.2, feed=holes, supply_pressure_pa=ps, cavitation="none", tol=1e-12,
               grid=R.FdmGrid(96, 24))
    assert s.side_leakage_m3_s > 0 and s.feed_flow_m3_s == pytest.approx(s.side_leakage_m3_s, rel=0.02)
    plain = _solve(0.5, -0.2, cavitation="none")
    assert plain.feed_flow_m3_s == 0.0 and abs(plain.side_leakage_m3_s) < 1e-6 * q
    # the half film leaks (the Couette flux it pressurises leaves at the ends)
    assert _solve(0.5, -0.2, cavitation="gumbel").side_leakage_m3_s > 0.0


def test_torques_and_power():
    s = _solve(0.0, 0.0, wj=W, wb=200.0)
    couette = 2 * math.pi * MU * RAD**3 * RAD * (W - 200.0) / C
    assert s.torque_journal_nm == pytest.approx(-couette) and s.torque_bearing_nm == pytest.approx(couette)
    x, y, vx, vy = 0.5, -0.3, 1e-3, 2e-3
    s = _solve(x, y, vx, vy, wj=W, wb=200.0, cavitation="reynolds")
    e = math.hypot(x, y)
    half = 0.5 * C * (x * s.force_n[1] - y * s.force_n[0])
    tc = 2 * math.pi * MU * RAD**3 * RAD * (W - 200.0) / (C * math.sqrt(1 - e * e))
    assert s.torque_journal_nm == pytest.approx(-tc - half) and s.torque_bearing_nm == pytest.approx(tc - half)
    pw = -(s.torque_journal_nm * W + s.torque_bearing_nm * 200.0 + s.force_n @ (vx, vy))
    assert s.power_loss_w == pytest.approx(pw) and s.power_loss_w > 0


def test_warm_start_and_iterations():
    a = _solve(0.6, -0.2, cavitation="reynolds", tol=1e-10)
    b = _solve(0.6 + 1e-3, -0.2, cavitation="reynolds", tol=1e-10, p0=a.pressure_pa)
    c = _solve(0.6 + 1e-3, -0.2, cavitation="reynolds", tol=1e-10)
    assert b.converged and b.iterations < c.iterations
    np.testing.assert_allclose(b.force_n, c.force_n, rtol=1e-6)
    assert _solve(0.6, -0.2, cavitation="gumbel").iterations == 0       # direct solve, exact


# ---------------------------------------------------------------------------------------------
# bad input
def test_bad_input_raises():
    with pytest.raises(ValueError, match="x must be finite"):
        R.solve_film(math.nan, 0, 0, 0, W, 0, MU, RAD, RAD, C)
    with pytest.raises(ValueError, match="clearance must be > 0"):
        R.solve_film(0, 0, 0, 0, W, 0, MU, RAD, RAD, -C)
    with pytest.raises(ValueError, match="eccentricity ratio must be < 1"):
        _solve(0.8, 0.7)
    with pytest.raises(TypeError, match="x must be a number"):
        R.solve_film("0.1", 0, 0, 0, W, 0, MU, RAD, RAD, C)
    with pytest.raises(TypeError, match="n_theta must be an integer"):
        R.FdmGrid(48.0, 12)
    with pytest.raises(ValueError, match="cavitation"):
        _solve(0.1, 0.1, cavitation="elrod")
    with pytest.raises(ValueError, match="n_z must be even"):
        R.FdmGrid(48, 7)
    with pytest.raises(ValueError, match="hole_diameter_m"):
        _solve(0.1, 0.1, feed=R.Feed("holes", n_holes=1, hole_diameter_m=0.05))
    with pytest.raises(ValueError, match="type must be"):
        R.Feed("slot")
    with pytest.raises(ValueError, match="p0 must have"):
        _solve(0.1, 0.1, p0=np.zeros((3, 3)))
    with pytest.raises(ValueError, match="supply_pressure_pa"):
        _solve(0.1, 0.1, feed=R.Feed("groove"), supply_pressure_pa=-1.0)
    with pytest.raises(ValueError, match="unknown field"):
        R.bearing_feed_from_table({"outer": {"type": "groove"}, "presure_pa": 1.0})
    with pytest.raises(ValueError, match="load_n"):
        film_equilibrium_fdm((math.inf, 0.0), W, 0, MU, RAD, RAD, C)


# ---------------------------------------------------------------------------------------------
# same interface: design file, ring equilibrium, linear screen
_FEED_TOML = """
[[bearing]]
name = "b"
node = 1
journal_radius_m = 0.0045
inner_clearance_m = 1.5e-05
outer_clearance_m = 4.5e-05
inner_length_m = 0.005
outer_length_m = 0.005625
ring_outer_radius_m = 0.0081
film_model = "fdm"
[bearing.feed]
pressure_pa = 3e5
inner = { type = "holes", n_holes = 4, hole_diameter_m = 1e-3 }
outer = { type = "groove", groove_width_m = 1e-3 }
"""


def _design_data(bearing_toml: str) -> dict:
    import tomllib
    head = """name = "t"\nmax_speed_rpm = 1e5\n[material]\nyoungs_modulus_pa = 2e11\npoisson_ratio = 0.3
density_kg_m3 = 7800\n[[shaft]]\nlength_m = 0.05\nouter_diameter_m = 0.009\n[oil]\ngrade = "SAE20"
inlet_temperature_c = 100\n"""
    return tomllib.loads(head + bearing_toml)


def test_design_film_model_and_feed_round_trip(tmp_path):
    d = parse_design(_design_data(_FEED_TOML))
    b = d.bearings[0]
    assert b.film_model == "fdm" and b.feed.inner.n_holes == 4 and b.feed.supply_pa("outer") == 3e5
    d.to_toml(tmp_path / "a.toml")
    from frbenv.model.design import load_design as load
    d2 = load(tmp_path / "a.toml")
    assert d2 == d and d2.hash == d.hash and d2.to_toml() == d.to_toml()
    bad = _FEED_TOML.replace("n_holes = 4", "n_holes = 0")
    with pytest.raises(DesignError, match=r"\[\[bearing\]\] #0 'b'.*n_holes"):
        parse_design(_design_data(bad))
    with pytest.raises(DesignError, match="film_model"):
        parse_design(_design_data(_FEED_TOML.replace('"fdm"', '"long"')))
    with pytest.raises(DesignError, match="groove_width_m"):
        parse_design(_design_data(_FEED_TOML.replace("groove_width_m = 1e-3", "groove_width_m = 0.01")))


@pytest.fixture(scope="module")
def baseline():
    from frbenv.linear.system import prepare
    d = load_design()
    return d, prepare(d)


def test_ring_equilibrium_fdm_matches_short_at_small_ld(baseline):
    d, frozen = baseline
    b, load = d.floating_ring_bearings[1], frozen.loads_n[1]
    s = ring_equilibrium(b, d.oil, 220_000, load)
    e = ring_equilibrium(b, d.oil, 220_000, load, film_model="fdm")
    assert abs(e.ring_torque_nm) < 1e-9 * abs(e.inner.torque_bearing_nm)
    w = float(np.hypot(*load))
    np.testing.assert_allclose(e.inner.force_n, -np.asarray(load), atol=1e-7 * w)
    np.testing.assert_allclose(e.outer.force_n, -(np.asarray(load) + e.ring_weight_n), atol=1e-7 * w)
    assert e.ring_speed_ratio == pytest.approx(s.ring_speed_ratio, rel=0.01)        # 0.2559 vs 0.2579
    assert e.outer.eccentricity == pytest.approx(s.outer.eccentricity, rel=0.08)    # 0.396 vs 0.374
    with pytest.raises(TypeError, match="film_model='fdm'"):
        ring_equilibrium(b, d.oil, 220_000, load, grid=R.FdmGrid())
    # the fdm model alone (no short-bearing estimate) reaches the same equilibrium
    alone = ring_equilibrium_fdm(b, d.oil, 220_000, load)
    assert alone.ring_speed_ratio == pytest.approx(e.ring_speed_ratio, abs=1e-8)
    np.testing.assert_allclose(alone.ring_position_m, e.ring_position_m, rtol=1e-5)


def test_linear_screen_fdm_close_to_short_and_feed_direction(baseline):
    from frbenv.linear import logdec_map, stability
    from frbenv.linear.system import LinearModel
    d, frozen = baseline
    short = stability(d, 220_000, frozen=frozen)
    fdm = stability(d, 220_000, model=LinearModel(film_model="fdm"))
    # baseline L/D = 0.56 (inner), 0.35 (outer): measured Δ min log dec −0.050, Δλ ≤ 0.002
    assert fdm.min_logdec == pytest.approx(short.min_logdec, abs=0.1)
    for a, b in zip(fdm.equilibria, short.equilibria):
        assert a.ring_speed_ratio == pytest.approx(b.ring_speed_ratio, abs=0.005)
    def fed(feed):
        dd = d
        for b in d.floating_ring_bearings:
            dd = dd.replace_bearing(b.name, feed=feed, film_model="fdm")
        return stability(dd, 220_000, frozen=dataclasses.replace(frozen, design=dd))

    # a higher supply pressure at an outer-film groove refills the divergent film: the outer films
    # tend to full (Sommerfeld) films, with no direct stiffness: min log dec falls (−1.14 → −4.92)
    groove = [fed(R.BearingFeed(outer=R.Feed("groove", groove_width_m=1e-3), pressure_pa=ps))
              for ps in (2e5, 1e6)]
    assert groove[1].min_logdec < groove[0].min_logdec - 2.0
    assert groove[1].equilibria[1].ring_speed_ratio > groove[0].equilibria[1].ring_speed_ratio
    # a housing hole at the top pushes the ring down: the outer film runs more eccentric, the
    # ring slower, the rotor more stable (−2.74 → −1.43)
    hole = [fed(R.BearingFeed(outer=R.Feed("holes", n_holes=1, hole_diameter_m=1.5e-3, angle_deg=90.0),
                              pressure_pa=ps)) for ps in (2e5, 1e6)]
    for a, b in zip(hole[0].equilibria, hole[1].equilibria):
        assert b.outer.eccentricity > a.outer.eccentricity + 0.1 and b.ring_speed_ratio < a.ring_speed_ratio
        assert b.ring_position_m[1] < a.ring_position_m[1] < 0.0
    assert hole[1].min_logdec > hole[0].min_logdec + 1.0
    m = logdec_map(d, [0.9, 1.2], [1.0], 220_000, model=LinearModel(film_model="fdm", fdm_grid=(24, 6)))
    ms = logdec_map(d, [0.9, 1.2], [1.0], 220_000)
    np.testing.assert_allclose(m.min_logdec, ms.min_logdec, atol=0.15)


def test_cli_map_film_model_fdm(tmp_path, capsys):
    import json

    from frbenv.cli import main
    out = tmp_path / "map"
    rc = main(["map", "--film-model", "fdm", "--fdm-grid", "24", "6", "--grid", "2", "--quiet",
               "--out", str(out)])
    assert rc == 0 and (out / "logdec_map.png").is_file()
    summary = json.loads((out / "logdec_map.json").read_text())
    assert math.isfinite(summary["best"]["value"])
    assert main(["map", "--film-model", "fdm", "--fdm-grid", "24", "5", "--grid", "2", "--quiet",
                 "--out", str(out)]) == 2
    assert "n_z must be even" in capsys.readouterr().err


def test_single_film_equilibrium_fdm():
    """Static equilibrium of one FDM film: balances the load; tends to the short bearing's."""
    from frbenv.films.ring import film_equilibrium
    load = (3.0, -40.0)
    s = film_equilibrium(load, W * 20, 0.0, MU, RAD, 0.1 * RAD, C)
    e = film_equilibrium(load, W * 20, 0.0, MU, RAD, 0.1 * RAD, C, film_model="fdm", grid=R.FdmGrid(192, 8))
    np.testing.assert_allclose(e.force_n, -np.asarray(load), atol=1e-6)
    assert e.eccentricity == pytest.approx(s.eccentricity, rel=0.01)
    assert e.attitude_angle_rad == pytest.approx(s.attitude_angle_rad, rel=0.01)
    assert e.torque_journal_nm == pytest.approx(s.torque_journal_nm, rel=0.01)
    # the fdm model alone (no short-bearing estimate: Newton from ε = 0.3 along the load)
    alone = film_equilibrium_fdm(load, W * 20, 0.0, MU, RAD, 0.1 * RAD, C, grid=R.FdmGrid(192, 8))
    np.testing.assert_allclose(alone.position_m, e.position_m, rtol=1e-6, atol=1e-6 * C)


def test_film_model_registry_dispatch():
    """Both equilibria dispatch by name through frbenv.films.registry; unknown names and options
    the short model does not take are refused naming the field."""
    from frbenv.films.ring import film_equilibrium
    from frbenv.films.short_ring import film_equilibrium_short, ring_equilibrium_short
    assert registry.names() == ("short", "fdm")
    short, fdm = registry.film_model("short"), registry.film_model("fdm")
    assert (short.ring_equilibrium, short.film_equilibrium) == (ring_equilibrium_short, film_equilibrium_short)
    assert (fdm.ring_equilibrium, fdm.film_equilibrium, fdm.estimate) == (ring_equilibrium_fdm, film_equilibrium_fdm,
                                                                          "short")
    with pytest.raises(ValueError, match="film_model must be 'short' or 'fdm', got 'long'"):
        film_equilibrium((0.0, -1.0), W, 0.0, MU, RAD, RAD, C, film_model="long")
    with pytest.raises(TypeError, match=r"film_equilibrium: options \['grid'\] need film_model='fdm'"):
        film_equilibrium((0.0, -1.0), W, 0.0, MU, RAD, RAD, C, grid=R.FdmGrid())
    with pytest.raises(ValueError, match="already registered"):
        registry.register("fdm", lambda: fdm)


# ---------------------------------------------------------------------------------------------
# the run-up's film call: interleaved direct solve and force-only kernel give the same numbers
@pytest.mark.parametrize("feed,cav", [(None, "gumbel"), (None, "none"), (None, "reynolds"),
                                      ("groove", "gumbel"), ("holes", "gumbel")])
def test_runup_film_call_matches_fdm_film_bit_for_bit(feed, cav):
    """fdm_film_force with the run-up's larger work array (the m cyclic solves interleaved,
    fdm_solve_kernels._direct_batched) returns exactly fdm_film's force and torques with the
    plain work array, over eccentric, squeezing states of both surface speeds; a NaN state is
    reported as a failed solve."""
    from frbenv.films import fdm_kernels as rk
    fd = {None: None, "groove": R.Feed("groove", groove_width_m=1e-3),
          "holes": R.Feed("holes", n_holes=3, hole_diameter_m=1.5e-3, angle_deg=30.0)}[feed]
    g = R.make_grid(R.FdmGrid(48, 12), fd, cavitation=cav, tol=1e-10)
    m = int(g[rk.G_M])
    p0, w0, k0 = R.new_buffers(g)
    p1, _, k1 = R.new_buffers(g)
    w1 = np.zeros((rk.N_COLS + 4 + 4 * m, w0.shape[1]))
    rng = np.random.default_rng(3)
    for _ in range(20):
        e, a = rng.uniform(0.05, 0.9), rng.uniform(0.0, 2 * math.pi)
        x, y = e * C * math.cos(a), e * C * math.sin(a)
        vx, vy = rng.normal(0.0, 0.3 * C * W, 2)
        args = (x, y, vx, vy, W, 0.4 * W, MU, RAD, RAD, C, 2e5, 0.3)
        ref = rk.fdm_film(*args, False, g, p0, w0, k0)
        got = rk.fdm_film_force(*args, False, g, p1, w1, k1)
        assert ref[7] == rk.OK and got[4]
        assert (got[0], got[1], got[2], got[3]) == (ref[0], ref[1], ref[2], ref[3])
        if cav != "gumbel" or feed == "holes":       # fdm_film itself: the same field too
            np.testing.assert_array_equal(p1, p0)
    assert not rk.fdm_film_force(math.nan, 0.0, 0.0, 0.0, W, 0.0, MU, RAD, RAD, C, 0.0, 0.0,
                                 False, g, p1, w1, k1)[4]
