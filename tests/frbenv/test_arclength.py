"""Pseudo-arclength continuation of periodic orbits (frbenv.bifurcation.arclength), on a synthetic
normal form with a known fold and on the baseline rotor (frbenv.bifurcation.rotor_branch)."""
import math

import numpy as np
import pytest

import frbenv
from frbenv.bifurcation.arclength import FieldFamily, continue_orbits, first_point, hopf_start
from frbenv.model.errors import InputError

# the normal form of a subcritical Hopf point with a quintic term, in polar form
#   r' = r (μ + a r² − r⁴),  θ' = ω + b r²:
# its periodic orbits have r² = ρ with μ + a ρ − ρ² = 0: ρ = (a ± √(a² + 4μ))/2, a fold at μ = −a²/4
# (ρ = a/2); the period is 2π/(ω + b ρ) and the non-trivial Floquet multiplier exp(2ρ(a − 2ρ) T)
# (inner orbits ρ < a/2 unstable, outer ones stable)
A, B, OMEGA = 1.0, 0.5, 1.0


def _f(u, mu):
    x, y = u
    r = x * x + y * y
    g, w = mu + A * r - r * r, OMEGA + B * r
    return np.array([g * x - w * y, w * x + g * y])


def _jac(u, mu):
    x, y = u
    r = x * x + y * y
    g, w = mu + A * r - r * r, OMEGA + B * r
    gx, gy = 2 * x * (A - 2 * r), 2 * y * (A - 2 * r)
    wx, wy = 2 * B * x, 2 * B * y
    return np.array([[g + x * gx - y * wx, -w + x * gy - y * wy], [w + x * wx + y * gx, g + x * wy + y * gy]])


@pytest.fixture(scope="module")
def normal_form():
    fam = FieldFamily(_f, _jac, 2, section=1, amplitude=1.0, steps_per_arc=40)
    start, system = hopf_start(fam, 0.0, OMEGA, amplitude=0.05)
    return start, continue_orbits(fam, start, system, -1.0, 0.2, ds=0.02, ds_max=0.1, ds_min=1e-4)


def test_a_subcritical_normal_form_is_traced_through_its_fold(normal_form):
    """From the Hopf point at μ = 0 the branch runs down to its fold at μ = −a²/4 (found to 1e-6,
    asked 1e-4), turns back up as the stable outer branch and reaches μ = 0.2; every orbit has
    r² on the analytic branch and the analytic period and multiplier."""
    start, br = normal_form
    assert start.param < 0 and start.dp_ds < 0                # subcritical: the small orbit below μ = 0
    assert br.end == "upper parameter bound reached" and br.points[-1].param == pytest.approx(0.2, abs=1e-12)
    (fold,) = br.folds
    assert fold["param"] == pytest.approx(-A * A / 4, rel=1e-6)
    assert 2 * math.pi / fold["period"] == pytest.approx(OMEGA + B * A / 2, rel=1e-4)
    assert br.jumps == ()
    for q in br.points:
        rho = q.y0[0] ** 2 + q.y0[1] ** 2
        assert abs(q.y0[1]) < 1e-6                          # on the section
        assert q.param + A * rho - rho * rho == pytest.approx(0.0, abs=1e-6)
        assert q.period == pytest.approx(2 * math.pi / (OMEGA + B * rho), rel=1e-6)
        mu = np.delete(np.array(q.multipliers), q.trivial_index)
        assert abs(mu[0]) == pytest.approx(math.exp(2 * rho * (A - 2 * rho) * q.period), rel=1e-4, abs=1e-8)
        assert q.stable == (rho > A / 2)
    i = fold["after"]
    p = br.param
    assert np.all(np.diff(p[:i + 1]) < 0) and np.all(np.diff(p[i + 1:]) > 0)     # down, then back up
    assert br.points[i].dp_ds < 0 < br.points[i + 1].dp_ds


def test_the_branch_continues_at_a_fixed_parameter_start_and_refuses_bad_steps():
    """A start at a given parameter (first_point, fix "param") on the outer branch, followed down
    through the fold onto the inner branch; bad step bounds are refused."""
    fam = FieldFamily(_f, _jac, 2, section=1, steps_per_arc=40)
    rho = (A + math.sqrt(A * A - 4 * 0.2)) / 2                  # outer orbit at μ = −0.2
    q, system = first_point(fam, [math.sqrt(rho) * 1.02, 0.0], 2 * math.pi / (OMEGA + B * rho) * 0.98, -0.2,
                            direction=-1.0)
    assert q.y0[0] ** 2 == pytest.approx(rho, rel=1e-7) and q.stable
    br = continue_orbits(fam, q, system, -0.3, 0.0, ds=0.05, ds_max=0.1, ds_min=1e-4, max_points=40,
                         min_size=0.2)
    assert [round(f["param"], 6) for f in br.folds] == [-0.25]
    assert br.end.startswith("the orbit collapsed") or br.end == "upper parameter bound reached"
    assert not br.points[-1].stable
    with pytest.raises(InputError, match="ds_min"):
        continue_orbits(fam, q, system, -0.3, 0.0, ds=0.5, ds_max=0.1)
    with pytest.raises(InputError, match="predictor"):
        continue_orbits(fam, q, system, -0.3, 0.0, predictor="quadratic")
    with pytest.raises(InputError, match="p_min"):
        continue_orbits(fam, q, system, 0.0, -0.3)
    with pytest.raises(InputError, match="section"):
        FieldFamily(_f, _jac, 2, section=2)


def test_flow_at_speed_integrates_as_a_new_flow():
    """Flow.at_speed shares the packed model: its flow map, variational Jacobian, field and
    equilibrium equal a new Flow's at that speed bit for bit (the baseline, 100 and 180 krpm)."""
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.settings import SolverSettings
    d = frbenv.load_design()
    kw = dict(solver=SolverSettings(fixed_step_s=2e-5), newton_tol=1e-7)
    base = Flow(d, 60_000, **kw)
    y = base.y_eq.copy()
    y[2 * base.nm] += 5e-6
    for rpm in (100_000.0, 180_123.4):
        a, b = base.at_speed(rpm), Flow(d, rpm, **kw)
        assert a.speed_rpm == rpm and a.omega == b.omega
        np.testing.assert_array_equal(a.y_eq, b.y_eq)
        np.testing.assert_allclose(a.atol, b.atol, rtol=1e-15)
        np.testing.assert_array_equal(a.integrate(y, 2e-3).y, b.integrate(y, 2e-3).y)
        np.testing.assert_array_equal(a.tangent(y, 1e-3)[1], b.tangent(y, 1e-3)[1])
        np.testing.assert_array_equal(a.derivative(y), b.derivative(y))
    assert base.speed_rpm == 60_000 and base.integrate(y, 1e-3).completed      # the original untouched


@pytest.fixture(scope="module")
def near_hopf_arclength():
    from frbenv.bifurcation.continuation import bifurcation
    return bifurcation(frbenv.load_design(), 50_000.0, 58_000.0, step_rpm=5000.0, sweeps=False)


def test_the_baseline_branch_starts_at_its_hopf_point_and_passes_two_folds(near_hopf_arclength):
    """The baseline's cylindrical Hopf point (supercritical, 52.12 krpm in the run-up model): the
    branch starts there with a small stable orbit, grows, folds back at 53.67 krpm and forward again
    at 53.55 krpm (an S: three orbits coexist between, the middle one unstable), then runs stably to
    58 krpm. Both folds are reported, the frequency is continuous (each step's period change within
    the step), and the multiplier through +1 at each fold is the fold's, not a branch point."""
    b = near_hopf_arclength
    (br,) = b.branches
    assert br.method == "pseudo-arclength" and br.origin == "hopf" and br.end == "stop speed reached"
    c0 = br.cycles[0]
    assert c0.speed_rpm == pytest.approx(52_120, abs=60) and c0.stable
    assert c0.orbit_size_m("compressor_nose") < 8e-6
    folds = sorted(f["speed_rpm"] for f in b.folds)
    assert len(folds) == 2 and folds[0] == pytest.approx(53_548, abs=30) and folds[1] == pytest.approx(53_674, abs=30)
    assert b.jumps == () and b.secondary == ()
    i, k = (f["after"] for f in br.located_folds)
    assert all(c.stable for c in br.cycles[:i + 1]) and all(c.stable for c in br.cycles[k + 1:])
    assert not any(c.stable for c in br.cycles[i + 1:k + 1])
    assert br.cycles[-1].speed_rpm == 58_000.0
    T = np.array([c.period_s for c in br.cycles])
    s = np.array(br.arclength)
    from frbenv.bifurcation.arclength import PERIOD_JUMP_RATIO
    assert np.all(np.abs(np.diff(T)) / T[0] <= PERIOD_JUMP_RATIO * np.diff(s) * 1.5)
    j = b.to_json()
    assert j["branches"][0]["method"] == "pseudo-arclength" and len(j["branches"][0]["folds"]) == 2
    assert j["hopf"][0]["band"].startswith("(1 Hz, running speed]")
