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


def test_the_extrapolated_chord_is_nearer_the_next_orbits_jacobian(normal_form):
    """The corrector's chord (the last two orbits' exact Jacobians extrapolated along the branch) is
    nearer the next orbit's exact Jacobian than the last orbit's alone at every step of the normal
    form's branch away from its fold, in the median 4 times (an O(Δs²) error against O(Δs))."""
    from frbenv.bifurcation.arc_system import _System
    from frbenv.bifurcation.arclength import _chord
    _, br = normal_form
    fam = FieldFamily(_f, _jac, 2, section=1, amplitude=1.0, steps_per_arc=40)
    sys_ = _System(fam, 4, 1.0, 1.0)
    pts = br.points
    ratios = []
    for i in range(1, len(pts) - 1):
        if pts[i - 1].dp_ds * pts[i + 1].dp_ds < 0 or pts[i + 1].step < 0.5 * pts[i].step:
            continue                                     # a fold or a halved step within
        plain = np.linalg.norm(pts[i].jac - pts[i + 1].jac)
        extra = np.linalg.norm(_chord(sys_, list(pts[:i + 1]), pts[i + 1].x) - pts[i + 1].jac)
        ratios.append(extra / plain)
    assert len(ratios) >= 5 and max(ratios) < 0.75 and np.median(ratios) < 0.25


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
    at 53.55 krpm (an S: three orbits coexist between, the middle one unstable), regains its
    stability at a Neimark-Sacker point just above and runs stably to 58 krpm. Both folds are
    reported, the frequency is continuous (each step's period change within the step), and the
    multiplier through +1 at each fold is the fold's, not a branch point."""
    b = near_hopf_arclength
    (br,) = b.branches
    assert br.method == "pseudo-arclength" and br.origin == "hopf" and br.end == "stop speed reached"
    c0 = br.cycles[0]
    assert c0.speed_rpm == pytest.approx(52_120, abs=60) and c0.stable
    assert c0.orbit_size_m("compressor_nose") < 8e-6
    folds = sorted(f["speed_rpm"] for f in b.folds)
    assert len(folds) == 2 and folds[0] == pytest.approx(53_548, abs=30) and folds[1] == pytest.approx(53_674, abs=30)
    assert b.jumps == ()
    i, k = (f["after"] for f in br.located_folds)
    assert all(c.stable for c in br.cycles[:i + 1]) and not any(c.stable for c in br.cycles[i + 1:k + 1])
    # past the lower fold a second real multiplier is out: the two meet, and return inside as a complex
    # pair of small angle (a Neimark-Sacker point near 1:1) just above the fold; stable from there on
    # (the pairing of multipliers near 1:1 may also list the pair's passage inside the S, on orbits
    # unstable before and after: that one changes no stability)
    (ns,) = [s for s in b.secondary if s["changes_stability"]]
    assert ns["kind"] == "neimark-sacker" and ns["stabilising"]
    assert all(s["kind"] == "neimark-sacker" and folds[0] < s["speed_rpm"] < 54_000 for s in b.secondary)
    assert folds[1] < ns["speed_rpm"] < 54_000
    assert all(c.stable == (c.speed_rpm > ns["speed_rpm"]) for c in br.cycles[k + 1:])
    assert br.cycles[-1].speed_rpm == pytest.approx(58_000.0, abs=1e-6)   # the stop speed (rounding differs by CPU)
    T = np.array([c.period_s for c in br.cycles])
    s = np.array(br.arclength)
    from frbenv.bifurcation.arclength import PERIOD_JUMP_RATIO
    assert np.all(np.abs(np.diff(T)) / T[0] <= PERIOD_JUMP_RATIO * np.diff(s) * 1.5)
    j = b.to_json()
    assert j["branches"][0]["method"] == "pseudo-arclength" and len(j["branches"][0]["folds"]) == 2
    assert j["hopf"][0]["band"].startswith("(1 Hz, running speed]")


# ------------------------------------------------------------------------ events (synthetic orbits)
def _cyc(rpm, mu, period=0.01, trivial=0):
    from frbenv.bifurcation import LimitCycle
    mu = [complex(m) for m in mu]
    stable = max(abs(m) for i, m in enumerate(mu) if i != trivial) < 1.001
    return LimitCycle(speed_rpm=rpm, exists=True, kind="periodic", stable=stable, period_s=period,
                      frequency_hz=1 / period, peak_to_peak={"n": (1e-6, 1e-6, 1e-6)}, station_nodes={"n": 0},
                      max_eccentricity={"b": {"inner": 0.3, "outer": 0.8}}, ring_speed_ratio=(0.2,),
                      floquet_multipliers=tuple(mu), residual=0.0, min_logdec=-1.0, wall_s=0.0,
                      trivial_index=trivial, floquet_tol=1e-3)


def _branch(cycles, **kw):
    from frbenv.bifurcation.continuation import Branch
    from frbenv.bifurcation.hopf import HopfPoint
    hp = HopfPoint(50_000.0, "cylindrical", 100.0, "destabilising", "supercritical")
    kw.setdefault("method", "pseudo-arclength")
    return Branch(hopf=hp, direction="up", cycles=tuple(cycles), end="stop speed reached", **kw)


def test_events_pair_the_multipliers_and_tell_folds_from_branch_points():
    """A complex pair leaves the circle while a real multiplier is already outside (the largest-|μ|
    rule would miss it: it is not the largest); a real multiplier through +1 is a branch point on a
    stretch without a fold, the fold's own crossing where the speed turns; −1 is period doubling."""
    from frbenv.bifurcation.events import branch_events
    z = 0.3j
    cs = [_cyc(100e3, [1.0, 1.5, 0.9 * np.exp(z), 0.9 * np.exp(-z), 0.5]),
          _cyc(110e3, [1.0, 1.6, 1.1 * np.exp(z), 1.1 * np.exp(-z), 0.5]),     # NS at 105 krpm, 1.5 outside
          _cyc(120e3, [1.0, 1.6, 1.1 * np.exp(z), 1.1 * np.exp(-z), 1.2]),     # BP at ~117 krpm (no fold)
          _cyc(130e3, [1.0, 1.6, 1.1 * np.exp(z), 1.1 * np.exp(-z), 0.8]),     # back through +1 at a fold
          _cyc(125e3, [1.0, 1.6, 1.1 * np.exp(z), 1.1 * np.exp(-z), -1.3]),    # PD on the way back
          ]
    fold = {"speed_rpm": 131e3, "period_s": 0.01, "frequency_hz": 100.0, "after": 2, "s": 0.0}
    folds, secondary, jumps = branch_events(_branch(cs, located_folds=(fold,)), 0)
    assert [f["speed_rpm"] for f in folds] == [131e3] and "fold" in folds[0]["kind"] and jumps == []
    kinds = [(s["kind"].split(" (")[0], round(s["speed_rpm"] / 1e3, 1)) for s in secondary]
    edge = (math.log(1.001) - math.log(0.9)) / (math.log(1.1) - math.log(0.9))    # |μ| through 1 + floquet_tol
    assert kinds[0][0] == "neimark-sacker" and secondary[0]["speed_rpm"] == pytest.approx(100e3 + 10e3 * edge)
    assert kinds[1][0] == "branch point" and 115 < kinds[1][1] < 120
    assert [k for k, _ in kinds[2:]] == ["period-doubling"]           # the fold's +1 crossing is not an event
    assert secondary[0]["frequency_hz"] == pytest.approx(0.3 / (2 * math.pi * 0.01), rel=1e-9)
    assert secondary[0]["frequency_modulo_hz"] == pytest.approx(100.0)


def test_jumps_are_flagged_and_never_bifurcations():
    """Across a flagged jump no crossing is interpolated; natural continuation's frequency step off
    the trend (the baseline's 116 → 121 krpm, 153 → 163 Hz) is flagged as a possible jump."""
    from frbenv.bifurcation.events import branch_events
    cs = [_cyc(100e3, [1.0, 0.5]), _cyc(105e3, [1.0, 0.6]), _cyc(110e3, [1.0, 1.5])]
    jump = {"speed_rpm": 110e3, "from_rpm": 105e3, "index": 2, "period_change": -0.05}
    folds, secondary, jumps = branch_events(_branch(cs, jumps=(jump,)), 3)
    assert folds == [] and secondary == [] and len(jumps) == 1
    assert jumps[0]["branch"] == 3 and "branch jump" in jumps[0]["kind"]
    f = [143.06, 148.70, 153.22, 163.38, 167.05]
    cs = [_cyc(r, [1.0, 1.02], period=1 / v) for r, v in zip([105.9e3, 110.9e3, 115.9e3, 120.9e3, 125.9e3], f)]
    _, secondary, jumps = branch_events(_branch(cs, method="natural"), 0)
    assert [round(j["speed_rpm"]) for j in jumps] == [120_900] and "possible branch jump" in jumps[0]["kind"]


def test_the_refined_hopf_scan_finds_a_pair_within_one_step(monkeypatch):
    """A family whose log dec dips below 0 between two grid speeds (both +0.04 there): the plain
    2 krpm grid sees no sign change, the refined one both Hopf points; both report their band."""
    from frbenv.bifurcation import hopf
    from frbenv.linear.modes import SHAPES

    def g(r):
        return 0.04 - 0.2 * max(0.0, 1.0 - abs(r - 51_000.0) / 600.0)

    def table(design, speeds, band, include_undamped=False):
        return [{f: (g(r) if f == "cylindrical" else math.inf) for f in SHAPES} for r in speeds]

    monkeypatch.setattr(hopf, "_family_table", table)
    monkeypatch.setattr(hopf, "_family_logdec", lambda d, r, f, band: (g(r), 100.0, None))
    d = frbenv.load_design()
    assert hopf.hopf_points(d, 40_000, 60_000, criticality=False, band_hz="objective") == []
    pts = hopf.hopf_points(d, 40_000, 60_000, criticality=False, band_hz="objective", refine=True)
    assert [p.direction for p in pts] == ["destabilising", "restabilising"]
    assert pts[0].speed_rpm == pytest.approx(51_000 - 600 * (1 - 0.2), abs=15)
    assert pts[1].speed_rpm == pytest.approx(51_000 + 600 * (1 - 0.2), abs=15)
    assert all(p.band.startswith("(1 Hz, running speed]") for p in pts)
    with pytest.raises(InputError, match="band_hz"):
        hopf.hopf_points(d, 40_000, 60_000, band_hz="everything")


@pytest.mark.slow
def test_stability_along_the_baseline_branch_agrees_with_long_integrations():
    """The branch from the Hopf point to 80 krpm (through the S of folds at 53.55-53.67 krpm, the
    Neimark-Sacker point and the fold pair at 74.95-75.55 krpm); at five speeds its orbit is
    integrated from
    a perturbation of 1e-4 of its size for up to 120 periods by the run-up stepper (the model's fixed-step flow, as
    the continuation's: an adaptive run is a slightly different discretisation, which moves the steep
    orbits just above the Hopf point by a few %, so that its trajectory would drift to its own orbit):
    the distance from the orbit as a set (phase-free) stays within 5 % of the orbit size and 5 times
    the kick for the stable orbits, and passes 10 % for the unstable ones (the most unstable of each
    speed window) within the periods their multiplier predicts (the weakest, the middle of the S,
    |μ| 1.08 a period)."""
    from frbenv.bifurcation.continuation import bifurcation
    from frbenv.bifurcation.limit_cycle import DEFAULT_STEP_S
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.settings import SolverSettings
    d = frbenv.load_design()
    b = bifurcation(d, 50_000.0, 80_000.0, step_rpm=5000.0, sweeps=False)
    (br,) = b.branches
    assert br.end == "stop speed reached" and len(br.located_folds) == 4 and b.jumps == ()
    cs = br.cycles
    i_lo, i_hi = (f["after"] for f in br.located_folds[:2])

    def mu_max(c):
        return max(abs(m) for i, m in enumerate(c.floquet_multipliers) if i != c.trivial_index)

    def pick(lo, hi, stable):          # a stable orbit, or the most unstable one, in [lo, hi]
        inside = [c for c in cs if lo <= c.speed_rpm <= hi and c.stable == stable]
        return inside[0] if stable else max(inside, key=mu_max)
    middle = max(cs[i_lo + 1:i_hi + 1], key=mu_max)               # the S's unstable middle branch
    cases = [pick(52_300, 53_450, True), middle,
             pick(58_000, 64_000, True), pick(74_950, 75_550, False), pick(79_000, 80_000, False)]
    rng = np.random.default_rng(7)
    for c in cases:
        flow = Flow(d, c.speed_rpm, solver=SolverSettings(fixed_step_s=DEFAULT_STEP_S))
        D = flow.atol * 1e4
        Dr = flow.state_rows(D)[0]                         # the same units for the output rows
        eq = flow.state_rows(flow.y_eq)[0]
        orbit = (flow.integrate(c.state, c.period_s, n_samples=3000).rows - eq) / Dr
        size = float(np.max(np.linalg.norm(orbit, axis=1)))
        kick = rng.standard_normal(flow.n)
        y = c.state + 1e-4 * size * D * kick / np.linalg.norm(kick)
        mu = mu_max(c)
        dist = []                      # per period: the largest distance from the orbit (as a set) / its size
        for _ in range(120):
            r = flow.integrate(y, c.period_s, n_samples=25)
            y = r.y
            pts = (r.rows - eq) / Dr
            gap = np.sqrt(((pts[:, None, :] - orbit[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
            dist.append(float(gap.max()) / size)
            if dist[-1] > 30 * max(dist[:3]):
                break
        first = max(dist[:3])          # the kick as it shows in the positions
        if c.stable:
            assert mu < 1.0 and len(dist) == 120 and max(dist) < 5 * first, (c.speed_rpm, dist)
        else:
            assert mu > 1.05 and dist[-1] > 30 * first, (c.speed_rpm, dist)
            assert len(dist) <= 1.5 * math.log(30) / math.log(mu) + 10, (c.speed_rpm, mu, len(dist))


def test_the_settled_torus_above_the_neimark_sacker_point():
    """At 80 krpm the baseline's orbit is unstable to a complex pair (|μ| 1.67): the whirl settles on
    a torus around it: quasi-periodic, its main line within 1 % of the orbit's frequency, a slow
    modulation below half of it, an envelope a few % larger than the orbit, and stable (a kick of
    2 % returns to the same size within the uncertainties). At 60 krpm (a stable orbit) the settled
    whirl is that periodic orbit."""
    from frbenv.bifurcation import limit_cycle
    from frbenv.bifurcation.torus import settled_torus
    d = frbenv.load_design()
    c = limit_cycle(d, 80_000)
    assert c.exists and not c.stable
    mu = [m for i, m in enumerate(c.floquet_multipliers) if i != c.trivial_index][0]
    ns = {"frequency_hz": abs(np.angle(mu)) / (2 * math.pi * c.period_s), "frequency_modulo_hz": 1 / c.period_s}
    t = settled_torus(d, 80_000, c, ns=ns)
    assert t.settled and t.quasi_periodic and t.stable
    assert t.whirl_hz == pytest.approx(c.frequency_hz, rel=0.01)
    assert 0 < t.modulation_hz < 0.5 * t.whirl_hz
    orbit = c.orbit_size_m("compressor_nose")
    assert orbit < t.size_m < 1.1 * orbit
    assert abs(t.perturbed_size_m - t.size_m) < 2 * (t.uncertainty_m + t.perturbed_uncertainty_m) + 0.02 * t.size_m
    assert t.ns_modulo_hz == pytest.approx(c.frequency_hz) and t.match[1] in (1, -1)
    j = t.to_json()
    assert j["size_um"] == pytest.approx(t.size_m * 1e6) and "size_m" not in j
    p = limit_cycle(d, 60_000)
    t60 = settled_torus(d, 60_000, p)
    assert t60.settled and not t60.quasi_periodic and t60.stable
    assert t60.size_m == pytest.approx(p.orbit_size_m("compressor_nose"), rel=0.02)
    with pytest.raises(InputError, match="start"):
        settled_torus(d, 60_000, None)
