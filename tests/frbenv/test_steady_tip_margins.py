"""Tip margins of steady points (frbenv.bifurcation.maps.steady_point, continuation.sweep, rundown):
tip clearance − the largest radial excursion of the station's settled record, measured here on the
same record by frbenv.model.tip.tip_margins (the run-up's path); store keys of designs without tip
clearances unchanged."""
import dataclasses
import json
import hashlib

import pytest

import frbenv
from frbenv.bifurcation.continuation import sweep
from frbenv.bifurcation.maps import steady_point, steady_point_key
from frbenv.bifurcation.settled import SettledSettings, measure
from frbenv.model.tip import tip_margins
from frbenv.nonlinear.flow import Flow

SETTLED = SettledSettings(settle_s=0.04, max_record_s=0.16)
TIP = 250e-6                      # compressor nose tip clearance, m
RPM = 100_000.0                   # the baseline whirls here (tens of µm at the nose)


def _design():
    return dataclasses.replace(frbenv.load_design(), tip_clearance_m={"compressor_nose": TIP})


def _record_margin(d, rpm):
    """The margin on the record a one-speed sweep measures, from that record itself: the same start
    (equilibrium + the ring kick), the same measurement, then frbenv.model.tip.tip_margins."""
    flow = Flow(d, rpm, unbalance_scale=0.0, contact_limit=0.98)
    y = flow.y_eq.copy()
    y[2 * flow.nm] += SETTLED.kick_m
    node = d.stations["compressor_nose"]
    m = measure(flow, y, 0.0, flow.station_rows(node), SETTLED, 2e-2 * d.floating_ring_bearings[0].inner_clearance_m)
    assert m.stop_reason == "completed"
    xy = m.rows[:, :flow.nm] @ flow.station_rows(node).T
    return tip_margins(d, {"compressor_nose": xy})["compressor_nose"]


def test_steady_point_tip_margin_is_the_clearance_minus_the_records_largest_excursion():
    d = _design()
    ref = _record_margin(d, RPM)
    assert 10e-6 < ref.max_excursion_m < TIP                  # a whirl, and no rub
    run = sweep(d, [RPM], settings=SETTLED, report="last", station="compressor_nose")
    assert run.excursion_m["compressor_nose"][0] == pytest.approx(ref.max_excursion_m, rel=1e-12)
    p = steady_point(d, {}, RPM, station="compressor_nose", fractions=(1.0,), settled=SETTLED)
    tm = p["tip_margins"]["compressor_nose"]
    assert tm["margin_m"] == pytest.approx(TIP - ref.max_excursion_m, rel=1e-12, abs=1e-15)
    assert tm["tip_clearance_m"] == TIP and tm["speed_rpm"] == RPM and not tm["rub"]
    # the orbit size (p-p) is at most twice the largest excursion from the bearing centre line
    assert p["top_pp_um"] * 1e-6 <= 2 * ref.max_excursion_m * (1 + 1e-9)
    json.dumps(p["tip_margins"])                                   # plain data, as the store keeps it


def test_range_point_margin_covers_the_run_down_and_keys_carry_the_clearance():
    d = _design()
    fr = (0.8, 1.0)
    last = steady_point(d, {}, 1.25 * RPM, station="compressor_nose", fractions=fr, settled=SETTLED)
    rng = steady_point(d, {}, 1.25 * RPM, station="compressor_nose", fractions=fr, settled=SETTLED,
                       report="range")
    a, b = last["tip_margins"]["compressor_nose"], rng["tip_margins"]["compressor_nose"]
    assert b["margin_m"] <= a["margin_m"] + 1e-15               # the run-down's records are counted too
    assert b["speed_rpm"] in (RPM, 1.25 * RPM)
    assert b["margin_m"] == pytest.approx(TIP - b["max_excursion_m"], rel=1e-12)
    # a design with tip clearances gets its own key; one without keeps the key it had
    base = frbenv.load_design()
    key = steady_point_key(base, {}, 1.25 * RPM, station="compressor_nose", fractions=fr)
    assert "tip_clearance_m" not in key[2]
    assert steady_point_key(d, {}, 1.25 * RPM, station="compressor_nose", fractions=fr)[2][
        "tip_clearance_m"] == {"compressor_nose": TIP}
    assert "tip_margins" not in steady_point(base, {}, RPM, station="compressor_nose", fractions=(1.0,),
                                             settled=SETTLED)
    k = steady_point_key(base, {"inner": 1.1, "outer": 0.9}, base.max_speed_rpm, station="compressor_nose")
    assert hashlib.sha256(json.dumps(k, sort_keys=True, default=repr).encode()).hexdigest()[:16] == "8892819ad17f9de1"
