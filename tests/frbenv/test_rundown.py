"""The operating-range metric (frbenv.bifurcation.rundown, ``steady_point(report="range")``): the top
speed's value unchanged, the largest over the run-down, dominated speeds below the largest by the
stated margin, a measured speed against an independent long record, and a measurement that stops
once it is below what its caller asks about (``measure(below_m=)``), a screen continued into a
measurement (``measure(prefix=)``) and the dominance of a speed still drifting at the cap."""
import dataclasses
import math

import numpy as np
import pytest

import frbenv
from frbenv.bifurcation.continuation import sweep
from frbenv.bifurcation.maps import steady_amplitude, steady_point, steady_point_key
from frbenv.bifurcation.rundown import DOMINANCE_MARGIN, RUNDOWN_VERSION, SCREEN_SETTLE_S, _dominated
from frbenv.bifurcation.settled import Measured, Settled, SettledSettings, measure, rest_floor_m
from frbenv.model.errors import InputError
from frbenv.model.parameters import apply_parameters
from frbenv.nonlinear.flow import Flow
from frbenv.signal.orbit import orbit_size

BASE = frbenv.load_design()
STATION = "compressor_nose"
TOP = BASE.max_speed_rpm


@pytest.fixture(scope="module")
def small_clearances():
    """(0.78, 0.84): a quasi-periodic whirl at every speed above the Hopf point, largest at the top."""
    values = {"inner": 0.78, "outer": 0.84}
    last = steady_point(BASE, values, TOP, station=STATION, report="last")
    rng = steady_point(BASE, values, TOP, station=STATION, report="range")
    return values, last, rng


def test_the_top_value_is_the_top_speed_metric_and_the_range_its_largest(small_clearances):
    _, last, rng = small_clearances
    assert rng["top_pp_um"] == last["top_pp_um"] and rng["top_uncertainty_um"] == last["top_uncertainty_um"]
    assert rng["pp_um"] == last["pp_um"]                      # the way up is the same
    pp, measured = rng["range_pp_um"], rng["range_measured"]
    assert len(pp) == len(rng["speeds_rpm"]) and pp[-1] == rng["top_pp_um"] and measured[-1]
    value, unc = steady_amplitude(rng, "range")
    assert value == max(pp) >= rng["top_pp_um"] and math.isfinite(unc)
    assert 70.0 < value < 82.0                               # bench_range: 75.8 ± 0.1 µm at 220 krpm
    largest = max(v for v, m in zip(pp, measured) if m)
    for v, m, u in zip(pp, measured, rng["range_uncertainty_um"]):
        assert math.isfinite(v)
        if m:
            assert math.isfinite(u)
        else:                                                # dominated: a screened size, well below
            assert math.isnan(u) and v < (1.0 - DOMINANCE_MARGIN) * largest
    assert not all(measured) and sum(measured) >= 3          # the lowest speeds screened, the upper measured


def test_a_measured_run_down_speed_agrees_with_a_long_independent_record(small_clearances):
    """The run-down's value at 0.85 × top against 0.6 s at that speed from the top speed's settled
    state, the size of the last 0.4 s: within 3 % plus the stated uncertainty."""
    values, _, rng = small_clearances
    d = apply_parameters(BASE, values)
    speeds = np.array(rng["speeds_rpm"])
    run = sweep(d, speeds, settings=SettledSettings(), report="last", station=STATION)
    flow = Flow(d, float(speeds[-2]))
    y = run.state.copy()
    y[2 * flow.nm + 4 * flow.nr:] *= speeds[-2] / speeds[-1]
    r = flow.integrate(y, 0.6, n_samples=int(0.6 * speeds[-2] / 60 * 24))
    assert r.completed
    xy = r.rows[:, :flow.nm] @ flow.station_rows(d.stations[STATION]).T
    z = xy[len(xy) // 3:, 0] + 1j * xy[len(xy) // 3:, 1]
    reference = orbit_size(z) * 1e6
    k = len(speeds) - 2
    assert rng["range_measured"][k]
    assert abs(rng["range_pp_um"][k] - reference) <= 0.03 * reference + rng["range_uncertainty_um"][k]


def test_range_points_have_their_own_store_key():
    keys = [steady_point_key(BASE, {"inner": 1.0, "outer": 1.0}, TOP, station=STATION, report=r)[2]
            for r in ("last", "range", "all")]
    assert [k["measurement"]["report"] for k in keys] == ["last", "range", "all"]
    # the run-down's own version and numbers in the range key only: the top-speed keys (task tables) stay
    assert keys[1]["measurement"]["rundown"] == {"version": RUNDOWN_VERSION, "screen_settle_s": SCREEN_SETTLE_S,
                                                 "dominance_margin": DOMINANCE_MARGIN}
    assert "rundown" not in keys[0]["measurement"] and "rundown" not in keys[2]["measurement"]
    with pytest.raises(InputError, match="report must be"):
        steady_point(BASE, {"inner": 1.0, "outer": 1.0}, TOP, station=STATION, report="down")


def test_a_measurement_below_what_its_caller_asks_about_stops_there():
    """At the top speed of (0.78, 0.84) the whirl is quasi-periodic: the default measurement doubles
    its record to convergence; asked only whether it is below +inf, it stops at its first value
    (the shortest record, bounded, not converged); below -inf it is the default measurement."""
    d = apply_parameters(BASE, {"inner": 0.78, "outer": 0.84})
    run = sweep(d, [0.85 * TOP, TOP], settings=SettledSettings(), report="last", station=STATION)
    flow = Flow(d, TOP)
    rows = flow.station_rows(d.stations[STATION])
    s = SettledSettings()
    full = measure(flow, run.state, run.t_s, rows, s, rest_floor_m(d)).settled
    assert not full.periodic and full.converged and not full.bounded and full.record_s > s.min_record_s
    same = measure(flow, run.state, run.t_s, rows, s, rest_floor_m(d), below_m=-math.inf).settled
    assert same == full
    quick = measure(flow, run.state, run.t_s, rows, s, rest_floor_m(d), below_m=math.inf).settled
    assert quick.bounded and quick.settled and not quick.converged
    assert quick.record_s < full.record_s and abs(quick.size_m - full.size_m) < 0.05 * full.size_m


def test_rest_floor_is_a_fraction_of_the_inner_clearance():
    assert rest_floor_m(BASE) == pytest.approx(2e-2 * BASE.floating_ring_bearings[0].inner_clearance_m, rel=1e-15)


def test_a_screen_continued_is_one_measurement():
    """The run-down's screen (settle, one record, no drift loop) continued by ``measure(prefix=)`` is
    the measurement that settles as long and records on, bit for bit: no record is thrown away."""
    d = apply_parameters(BASE, {"inner": 0.78, "outer": 0.84})
    run = sweep(d, [0.85 * TOP, TOP], settings=SettledSettings(), report="last", station=STATION)
    flow = Flow(d, TOP)
    rows, floor = flow.station_rows(d.stations[STATION]), rest_floor_m(d)
    s = SettledSettings()
    one = measure(flow, run.state, run.t_s, rows, dataclasses.replace(s, settle_s=SCREEN_SETTLE_S), floor)
    screen_settings = dataclasses.replace(s, settle_s=SCREEN_SETTLE_S, max_record_s=SCREEN_SETTLE_S + s.min_record_s,
                                          trend_rtol=1e9)
    screen = measure(flow, run.state, run.t_s, rows, screen_settings, floor)
    assert screen.settled.record_s == pytest.approx(s.min_record_s) and not screen.settled.periodic
    continued = measure(flow, screen.y, screen.t_s, rows, s, floor, prefix=screen)
    assert continued.settled == one.settled and continued.settled.record_s > s.min_record_s
    assert np.array_equal(continued.rows, one.rows) and np.array_equal(continued.y, one.y)


def _drifting(amplitude_m: np.ndarray) -> Measured:
    """A record drifting at the cap (unsettled) of a circular whirl with this amplitude per sample."""
    phase = np.linspace(0.0, 2 * np.pi * 40, amplitude_m.size)
    rows = np.column_stack([amplitude_m * np.cos(phase), amplitude_m * np.sin(phase)])
    nan = math.nan
    return Measured(Settled(nan, nan, False, False, False, 0.62, 0.02, 200.0, nan), rows[-1], 0.64, rows, "completed")


def test_a_speed_still_drifting_at_the_cap_is_dominated_only_far_below_and_not_growing():
    """A decaying whirl at 30 µm p-p and less, against a bound of 50 µm: dominated, its record's orbit
    size reported; the same whirl growing, or one above the bound, is not (the range is unsettled)."""
    n = 4000
    rows_at = np.eye(2)
    decaying = _drifting(np.linspace(15e-6, 10e-6, n))
    size, dominated = _dominated(decaying, rows_at, 2, 50e-6, 1e-9, 0.01)
    assert dominated and size == pytest.approx(orbit_size(decaying.rows[:, 0] + 1j * decaying.rows[:, 1]))
    assert 25e-6 < size <= 30e-6
    assert not _dominated(_drifting(np.linspace(10e-6, 15e-6, n)), rows_at, 2, 50e-6, 1e-9, 0.01)[1]
    assert not _dominated(decaying, rows_at, 2, 25e-6, 1e-9, 0.01)[1]
