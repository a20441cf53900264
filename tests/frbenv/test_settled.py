"""The settled whirl as a measurement (frbenv.bifurcation.settled) and the one orbit size
(frbenv.signal.orbit): closed forms, a converged value against a 1 s record, an unsettled orbit,
phase-continuous unbalance across sweep speeds, and a store key that carries every setting."""
import math

import numpy as np
import pytest

import frbenv
from frbenv.bifurcation.continuation import sweep
from frbenv.bifurcation.maps import SWEEP_FRACTIONS, STEADY_POINT_VERSION, steady_point_key
from frbenv.bifurcation.settled import SettledSettings, measure
from frbenv.model.errors import InputError
from frbenv.model.parameters import apply_parameters
from frbenv.nonlinear.flow import Flow
from frbenv.signal.orbit import orbit_size

DESIGN = frbenv.load_design()
STATION = "compressor_nose"


# ------------------------------------------------------------------------------- orbit size
def test_orbit_size_of_an_ellipse_is_its_major_axis():
    """x = a cos θ, y = b sin θ, rotated by 20°: the widest direction is the major axis 2a (the 99 %
    range of a sinusoid is its p-p to 1.2e-4; 36 directions every 5° to 1 − cos 2.5° = 1e-3)."""
    th = np.linspace(0, 2 * np.pi, 20_001)
    z = (3.0 * np.cos(th) + 1j * 1.0 * np.sin(th)) * np.exp(1j * np.radians(20.0))
    assert orbit_size(z) == pytest.approx(6.0, rel=1.2e-3)
    assert orbit_size(z) <= 6.0
    assert orbit_size(np.real(z)) == pytest.approx(np.ptp(np.real(z)), rel=2e-4)   # one probe direction


def test_orbit_size_prunes_directions_without_changing_a_bit():
    """The directions orbit_size skips (their full range below the largest 99 % range found) change
    nothing: equal, bit for bit, to every direction's order statistics, on whirls of any shape and
    length, noise, a constant and a real probe record."""
    rng = np.random.default_rng(7)
    unit = np.exp(-1j * np.linspace(0.0, np.pi, 36, endpoint=False))

    def every_direction(z):
        n = z.size
        p = (z[:, None] * unit).real if np.iscomplexobj(z) else z[:, None].astype(float)
        lo, hi = int(0.005 * (n - 1)), int(math.ceil(0.995 * (n - 1)))
        q = np.sort(p, axis=0)
        return float(np.max(q[hi] - q[lo]))
    for n in (511, 512, 2000, 9001):
        t = np.linspace(0.0, 40 * np.pi, n)
        for b in (1.0, 0.6, 0.05):
            z = (1 + 0.1 * np.sin(0.13 * t)) * (np.cos(t) + 1j * b * np.sin(t)) * np.exp(1j * rng.uniform(0, np.pi))
            z = 4e-5 * (z + 0.02 * (rng.normal(size=n) + 1j * rng.normal(size=n)))
            assert orbit_size(z) == every_direction(z)
            assert orbit_size(z.real) == every_direction(z.real)
        assert orbit_size(np.full(n, 1e-5 + 2e-5j)) == 0.0


def test_orbit_size_converges_with_the_record_where_the_largest_p_p_grows():
    """A whirl with a random-phase (irregular) component: the largest p-p over a record grows with
    its length, the 99 % range does not (to 1 %)."""
    rng = np.random.default_rng(4)
    t = np.arange(400_000) * 1e-5
    f = rng.uniform(150, 350, 40)
    ph = rng.uniform(0, 2 * np.pi, 40)
    z = np.exp(2j * np.pi * 240 * t) + 0.05 * (np.exp(1j * (2 * np.pi * f[:, None] * t + ph[:, None]))).sum(0)
    short, long_ = z[:20_000], z
    assert np.ptp(np.real(long_)) > 1.05 * np.ptp(np.real(short))
    assert orbit_size(short) == pytest.approx(orbit_size(long_), rel=0.01)


# -------------------------------------------------------------------- converged measurement
def _top_state(inner, outer):
    """The steady sweep's state at its last speed below the top, carried to the top speed."""
    d = apply_parameters(DESIGN, {"inner": inner, "outer": outer})
    top = d.max_speed_rpm
    run = sweep(d, [f * top for f in SWEEP_FRACTIONS[:-1]], report=[], station=STATION)
    flow = Flow(d, top)
    y = run.state.copy()
    y[2 * flow.nm + 4 * flow.nr:] *= top / run.speed_rpm
    return d, flow, y, run.t_s * run.speed_rpm / top


@pytest.mark.slow
@pytest.mark.parametrize("inner, outer", [(1.389, 0.84), (1.2, 1.2), (1.65, 1.40), (1.10625, 1.078)])
def test_converged_value_is_within_2_percent_of_a_1_s_record_and_its_uncertainty_covers_it(inner, outer):
    """Three quasi-periodic or irregular designs of the issue's plane (the best one of the old window's
    grid among them; (1.10625, 1.078), whose first records drift, came back unsettled while a drifting
    record restarted at one chunk): the converged orbit size against the same statistic over a 1 s record after
    0.5 s more settling, from the same sweep state (benchmarks/bench_settled.py measures twelve). Not
    (1.2, 0.84): its whirl is modulated at 3-13 Hz, slower than a 0.16 s record resolves, and on
    another BLAS kernel (OpenBLAS Prescott) its chaotic trajectory converges early 6 % low."""
    d, flow, y, t = _top_state(inner, outer)
    rows = flow.station_rows(d.stations[STATION])
    m = measure(flow, y, t, rows, SettledSettings(), 1e-2 * d.floating_ring_bearings[0].inner_clearance_m).settled
    assert m.settled and not m.periodic and math.isfinite(m.size_m)
    r = flow.integrate(y, 0.54, t0=t)
    rec = flow.integrate(r.y, 1.0, t0=t + 0.54, n_samples=int(flow.omega / (2 * np.pi) * 24))
    xy = rec.rows[:, :flow.nm] @ rows.T
    ref = orbit_size(xy[:, 0] + 1j * xy[:, 1])
    assert abs(m.size_m - ref) <= max(0.02 * ref, 1e-6)
    assert abs(m.size_m - ref) <= max(m.uncertainty_m, 1e-6)
    assert m.record_s + m.settle_s <= SettledSettings().max_record_s + 1e-9


def test_a_limit_cycle_is_recognised_as_periodic_in_a_few_whirl_periods():
    """60 krpm, just above the baseline's supercritical Hopf point (52 krpm), after 1 s from a kick:
    the stable limit cycle (105 Hz whirl), recognised by its repeating whirl cycles in the first
    record (at least four whirl periods), its size the p-p to 2e-3."""
    flow = Flow(DESIGN, 60_000.0)
    y = flow.y_eq.copy()
    y[2 * flow.nm] += 1e-6
    r = flow.integrate(y, 1.0)
    s = SettledSettings()
    m = measure(flow, r.y, 1.0, flow.station_rows(DESIGN.stations[STATION]), s, 1e-8)
    st = m.settled
    assert st.periodic and st.converged and st.record_s <= s.min_record_s + 1e-9
    assert st.uncertainty_m < 2e-3 * st.size_m
    assert 95.0 < abs(st.whirl_hz) < 115.0
    xy = m.rows[:, :flow.nm] @ flow.station_rows(DESIGN.stations[STATION]).T
    assert max(np.ptp(xy[:, 0]), np.ptp(xy[:, 1])) * (1 - 2e-3) <= st.size_m


def test_a_growing_orbit_is_unsettled_never_a_value():
    """52.6 krpm, just above the Hopf point: from a 1 µm kick the whirl grows slowly (σ ≈ +2 1/s),
    so every record drifts; at the cap the result is unsettled and its value NaN."""
    flow = Flow(DESIGN, 52_600.0)
    y = flow.y_eq.copy()
    y[2 * flow.nm] += 1e-6
    s = SettledSettings(max_record_s=0.3)
    m = measure(flow, y, 0.0, flow.station_rows(DESIGN.stations[STATION]), s, 1e-8).settled
    assert not m.settled and not m.converged and math.isnan(m.size_m)


def test_unbalance_forcing_keeps_its_phase_across_sweep_speeds():
    """With unbalance (forcing phase Ω t) a sweep through one repeated speed is one long integration:
    the state after [s, s] is the state after one run of the same total time, to the integrator's
    tolerance; restarting the phase at t = 0 (as sweeps did) lands elsewhere by orders more."""
    s = SettledSettings(carry_s=0.01, chunk_s=0.0051)      # 30.2 revolutions at 120 krpm in each half
    rpm = 120_000.0
    run = sweep(DESIGN, [rpm, rpm], settings=s, report=[], unbalance_scale=1.0)
    flow = Flow(DESIGN, rpm, unbalance_scale=1.0)
    y0 = flow.y_eq.copy()
    y0[2 * flow.nm] += s.kick_m
    total = 2 * (s.carry_s + s.chunk_s)
    assert run.t_s == pytest.approx(total, rel=1e-12)
    one = flow.integrate(y0, total)
    scale = DESIGN.floating_ring_bearings[0].inner_clearance_m
    q = slice(0, flow.nm)
    pos = lambda y: y[q] @ flow.station_rows(DESIGN.stations[STATION]).T     # noqa: E731
    gap = np.abs(pos(run.state) - pos(one.y)).max()
    assert gap < 1e-3 * scale
    half = flow.integrate(y0, total / 2)
    reset = flow.integrate(half.y, total / 2, t0=0.0)                         # the phase restarted
    assert np.abs(pos(reset.y) - pos(one.y)).max() > 30 * gap


def test_store_key_carries_every_setting_and_the_version():
    values = {"inner": 1.0, "outer": 1.0}
    base = steady_point_key(DESIGN, values, 220_000.0, station=STATION)
    assert base[2]["metric_version"] == STEADY_POINT_VERSION == 4
    assert base[2]["measurement"]["settled"] == SettledSettings().as_dict()
    for change in ({"chunk_s": 0.01}, {"settle_s": 0.1}, {"rtol": 0.02}, {"max_record_s": 0.32},
                   {"kick_m": 2e-6}, {"windows": 6}):
        other = steady_point_key(DESIGN, values, 220_000.0, station=STATION, settled=SettledSettings(**change))
        assert other != base, change
    assert steady_point_key(DESIGN, values, 220_000.0, station=STATION, report="all") != base
    with pytest.raises(InputError, match="report"):
        steady_point_key(DESIGN, values, 220_000.0, station=STATION, report="top")
    with pytest.raises(InputError, match="chunk_s"):
        SettledSettings(chunk_s=0.0)


def test_a_whirl_shrinking_toward_a_smaller_orbit_is_no_decay_to_rest():
    """(1.28025, 0.84) of the 41 x 41 grid: after the step to 220 krpm the 81 µm whirl shrinks for
    longer than the cap; log sizes on a falling line, but far above the rest floor, so it is
    unsettled (NaN), never 0 (a version of this metric took it for the equilibrium)."""
    from frbenv.bifurcation.maps import steady_point
    m = steady_point(DESIGN, {"inner": 1.28025, "outer": 0.84}, 220_000.0, station=STATION)
    assert m["top_pp_um"] != 0.0
    assert math.isnan(m["top_pp_um"]) or m["top_pp_um"] > 50.0
