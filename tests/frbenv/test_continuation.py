"""Bifurcation diagrams (frbenv.bifurcation.continuation) and `frb bifurcation`."""
import json
import math

import numpy as np
import pytest

import frbenv
from frbenv.bifurcation import LimitCycle
from frbenv.bifurcation.continuation import Branch, _events, bifurcation, sweep
from frbenv.bifurcation.hopf import HopfPoint
from frbenv.model.errors import InputError

DESIGN = frbenv.load_design()
HOPF = 52_040.0        # the baseline's first Hopf point (cylindrical mode), linear screen


@pytest.fixture(scope="module")
def sweeps():
    grid = np.array([45_000.0, 60_000.0])
    up = sweep(DESIGN, grid)
    down = sweep(DESIGN, grid[::-1], start=up.state)
    return up.result, down.result


def test_sweeps_across_a_supercritical_hopf_point_have_no_hysteresis(sweeps):
    """Below the (supercritical) Hopf point the settled state is the equilibrium, above it a whirl at
    about the cylindrical mode's frequency (97 Hz at the Hopf point); sweeping back down, the whirl
    dies out again (no coexisting large orbit below Ω_H: no hysteresis)."""
    up, down = sweeps
    nose_up = up.orbit_size_m["compressor_nose"]
    assert nose_up[0] < 0.05e-6                      # 45 krpm: equilibrium (unbalance-free)
    assert nose_up[1] > 10e-6                        # 60 krpm: a whirl orbit
    assert 90.0 < up.frequency_hz[1] < 130.0
    assert up.frequency_hz[0] == 0.0
    assert down.direction == "down" and down.speed_rpm[0] == 60_000.0
    assert down.orbit_size_m["compressor_nose"][0] == pytest.approx(nose_up[1], rel=0.1)
    assert down.orbit_size_m["compressor_nose"][1] < 0.01 * nose_up[1]     # decaying to the equilibrium
    assert 0.2 < float(np.nanmean(up.ring_speed_ratio[1])) < 0.35
    assert up.contact is None and down.contact is None


def _cycle(rpm, mu, period=0.01):
    return LimitCycle(speed_rpm=rpm, exists=True, kind="periodic", stable=max(abs(m) for m in mu[1:]) < 1,
                      period_s=period, frequency_hz=1 / period, peak_to_peak={"n": (1e-6, 1e-6, 1e-6)},
                      station_nodes={"n": 0}, max_eccentricity={"b": {"inner": 0.3, "outer": 0.8}},
                      ring_speed_ratio=(0.2,), floquet_multipliers=tuple(complex(m) for m in mu),
                      residual=0.0, min_logdec=-1.0, wall_s=0.0)


@pytest.mark.parametrize("mu_a, mu_b, kind, f2", [
    (np.exp(0.3j) / 1.2, 1.2 * np.exp(0.3j), "neimark-sacker", 0.3 / (2 * math.pi * 0.01)),
    (-1 / 1.1, -1.1, "period-doubling", 50.0),
    (1 / 1.1, 1.1, "branch point", None),       # a real multiplier through +1, the branch going on
])
def test_secondary_bifurcations_are_classified_by_the_crossing_multiplier(mu_a, mu_b, kind, f2):
    """|μ| through 1 between two orbits at 100 and 110 krpm, at log|μ| = 0 → 105 krpm."""
    hp = HopfPoint(50_000.0, "cylindrical", 100.0, "destabilising", "supercritical")
    other = (lambda m: np.conj(m)) if np.iscomplexobj(mu_a) else (lambda m: 0.2)    # a pair, or one real
    a = _cycle(100_000.0, [1.0, mu_a, other(mu_a), 0.1])
    b = _cycle(110_000.0, [1.0, mu_b, other(mu_b), 0.1])
    folds, secondary = _events(Branch(hopf=hp, direction="up", cycles=(a, b), end="stop speed reached"), 0)
    events = folds + secondary
    assert len(events) == 1
    e = events[0]
    assert e["speed_rpm"] == pytest.approx(105_000.0, rel=1e-3)
    assert kind in e["kind"]
    if f2 is not None:
        assert e["frequency_hz"] == pytest.approx(f2, rel=1e-9)


@pytest.fixture(scope="module")
def near_hopf():
    return bifurcation(DESIGN, 50_000.0, 55_000.0, step_rpm=2000.0, min_step_rpm=1000.0, sweeps=False,
                       continuation="natural")


def test_natural_continuation_stops_at_the_fold_and_never_joins_a_settled_orbit(near_hopf):
    """Natural continuation from the cylindrical Hopf point (supercritical): a stable orbit just above
    it (at about the linear mode's frequency), whose amplitude grows with the speed (fast: the √ law
    holds only within a few hundred rpm, tested in test_bifurcation). Shooting from it fails 1 krpm
    further on: the branch folds back at 53.67 krpm (an S of two folds at 53.55-53.67 krpm that
    pseudo-arclength continuation passes, test_arclength). The orbit settled from it at the next
    speed lies on the upper part of the S: it starts a branch of its own, marked as a settled
    fallback, never joined to the first."""
    b = near_hopf
    assert [h.family for h in b.hopf] == ["cylindrical"]
    assert b.hopf[0].speed_rpm == pytest.approx(HOPF, abs=100)
    first, settled = b.branches
    assert first.method == "natural" and first.origin == "cold start"
    assert first.end.startswith("continuation stopped") and first.speed_rpm.max() < 53_674
    assert settled.origin.startswith("settled fallback") and settled.end == "stop speed reached"
    assert settled.speed_rpm.min() > 53_674
    for br in (first, settled):
        pp = np.array([c.peak_to_peak_m("compressor_nose", "x") for c in br.cycles])
        assert all(c.stable for c in br.cycles) and np.all(np.diff(pp) > 0)
    assert 90.0 < first.cycles[0].frequency_hz < 115.0
    (fold,) = b.folds                       # natural continuation: "possible turning point" where it stopped
    assert "possible turning point" in fold["kind"] and fold["branch"] == 0
    assert b.secondary == () and b.jumps == ()
    br = settled
    j = b.to_json()
    assert set(j) >= {"hopf", "branches", "folds", "secondary", "wall_s"}
    assert set(j["hopf"][0]) >= {"speed_rpm", "family", "frequency_hz", "criticality"}
    assert set(j["branches"][0]) >= {"speed_rpm", "orbit_um", "frequency_hz", "stable"}
    orbit = br.cycles[-1].orbit_size_m("compressor_nose")
    assert j["branches"][1]["orbit_um"]["compressor_nose"][-1] == pytest.approx(orbit * 1e6)
    assert j["branches"][1]["origin"].startswith("settled fallback")
    ppx, ppy = (br.cycles[-1].peak_to_peak_m("compressor_nose", a) for a in "xy")
    # the widest direction of a periodic orbit: at least its x and y p-p (to the 99 % range's 1e-3),
    # at most their diagonal
    assert max(ppx, ppy) * (1 - 1e-3) <= orbit <= np.hypot(ppx, ppy)


def test_cli_writes_figures_and_json(tmp_path, capsys):
    from frbenv.cli import main
    out = tmp_path / "b"
    assert main(["bifurcation", "--no-branches", "--speeds", "45000:60000", "--sweep-step-rpm", "15000",
                 "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [round(h["speed_rpm"], -2) for h in data["hopf"]] == [52_000.0]
    assert [s["direction"] for s in data["sweeps"]] == ["up", "down"]
    assert json.loads((out / "bifurcation.json").read_text()) == data
    for png in ("bifurcation.png", "frequencies.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, match", [
    (["--speeds", "60000:50000"], "LO 60000 must be below HI 50000"),
    (["--speeds", "abc"], "--speeds must be LO:HI"),
    (["--station", "nowhere"], "--station 'nowhere' is not a station"),
])
def test_cli_bad_inputs(tmp_path, capsys, argv, match):
    from frbenv.cli import main
    assert main(["bifurcation", "--out", str(tmp_path), *argv]) == 2
    assert match in capsys.readouterr().err


def test_bad_inputs_of_the_api():
    with pytest.raises(InputError, match="speeds_rpm must be"):
        sweep(DESIGN, [0.0, 1000.0])
    with pytest.raises(InputError, match="stop_rpm"):
        bifurcation(DESIGN, 60_000, 50_000)


# ------------------------------------------------------------------------ nonlinear maps
@pytest.fixture(scope="module")
def small_map(tmp_path_factory):
    from frbenv.bifurcation.maps import nonlinear_map
    db = tmp_path_factory.mktemp("nm") / "s.db"
    m = nonlinear_map(DESIGN, [0.9, 1.3], [1.0], fractions=(0.4, 1.0), store=db)
    return m, db


def test_nonlinear_map_points_are_the_sweeps_they_claim(small_map):
    """Each point is the settled state swept up (0.4, 1.0) × top speed, equal to a sweep of that
    design computed directly; the first Hopf speed is the linear screen's; the whirl is on above it."""
    from frbenv.bifurcation.hopf import hopf_points
    m, _ = small_map
    for i, inner in enumerate(m.x):
        d = DESIGN.with_clearances(inner=inner, outer=1.0)
        s = sweep(d, [88_000.0, 220_000.0], report="last").result
        assert m.top_pp_um[i, 0] == s.orbit_size_m["compressor_nose"][-1] * 1e6
        assert m.metrics["top_uncertainty_um"][i, 0] == s.uncertainty_m[-1] * 1e6
        assert m.pp_um_at[88_000.0][i, 0] == s.orbit_size_m["compressor_nose"][0] * 1e6 > 10.0
        h = [p for p in hopf_points(d, 22_000, 220_000, criticality=False) if p.direction == "destabilising"]
        assert m.metrics["first_hopf_rpm"][i, 0] == pytest.approx(h[0].speed_rpm, abs=20)
        assert m.metrics["whirl_onset_rpm"][i, 0] == 88_000.0
    s = m.summary()
    assert s["best_nonlinear"]["top_pp_um"] == pytest.approx(np.min(m.top_pp_um))
    assert s["best_linear"]["min_logdec"] == pytest.approx(np.max(m.linear_min_logdec))


def test_nonlinear_map_reads_back_from_its_store(small_map):
    from frbenv.bifurcation.maps import nonlinear_map
    from frbenv.infra.store import EvaluationStore
    m, db = small_map
    with EvaluationStore(db) as st:
        n = st.count()
    again = nonlinear_map(DESIGN, [0.9, 1.3], [1.0], fractions=(0.4, 1.0), store=db, with_linear=False)
    with EvaluationStore(db) as st:
        assert st.count() == n
    np.testing.assert_array_equal(again.top_pp_um, m.top_pp_um)


def test_nonlinear_map_cli_refuses_linear_only_options(tmp_path, capsys):
    from frbenv.cli import main
    assert main(["map", "--fidelity", "steady", "--film-model", "fdm", "--out", str(tmp_path)]) == 2
    assert "--fidelity steady takes short films" in capsys.readouterr().err
    assert main(["map", "--unbalance-scale", "0.25", "--out", str(tmp_path)]) == 2
    assert "--unbalance-scale applies to --fidelity steady" in capsys.readouterr().err
    assert main(["map", "--fidelity", "steady", "--unbalance-scale", "-1", "--out", str(tmp_path)]) == 2
    assert "--unbalance-scale" in capsys.readouterr().err


def test_runup_onsets_move_toward_the_hopf_speed_as_the_ramp_slows():
    """The ramp rates of 2, 5 and 10 s run-ups 10 → 220 krpm (105, 42, 21 krpm/s), run from 40 to
    110 krpm with the paper's unbalance (× 0.25): the whirl (nose p-p above 5 µm, against 0.5 µm of
    synchronous response) sets in later the faster the ramp, and the slowest onset is nearest the
    Hopf point (52 krpm): the run-up's onset is the Hopf point delayed by the growth time."""
    from frbenv.runup import simulate
    onsets = []
    for ramp_s in (2.0, 5.0, 10.0):
        rate = 210_000 / ramp_s
        r = simulate(DESIGN, 40_000, 110_000, 70_000 / rate, unbalance_scale=0.25)
        x = r.displacement("compressor_nose", "x")
        n = len(x) // 140                                    # blocks of 0.5 krpm
        pp = np.array([np.ptp(x[i * n:(i + 1) * n]) for i in range(140)])
        first = int(np.argmax(pp > 5e-6))
        assert pp[first] > 5e-6
        onsets.append(float(r.speed_rpm[first * n]))
    o2, o5, o10 = onsets
    assert o2 > o5 > o10 > HOPF
    assert o10 - HOPF < 0.6 * (o2 - HOPF)


def test_bad_inputs_of_maps_and_sweeps():
    from frbenv.bifurcation.maps import nonlinear_map
    with pytest.raises(InputError, match="fractions must rise strictly and end at 1.0"):
        nonlinear_map(DESIGN, [1.0], [1.0], fractions=(1.0, 0.5))
    import tomllib
    from frbenv.model.design import parse_design
    data = tomllib.loads(DESIGN.to_toml())
    data["bearing"] = [{"type": "linear", "name": f"b{k}", "node": n, "stiffness_n_m": [[1e7, 0], [0, 1e7]],
                        "damping_ns_m": [[100, 0], [0, 100]]} for k, n in enumerate((6, 11))]
    with pytest.raises(InputError, match="no floating ring bearings"):
        sweep(parse_design(data), [50_000.0])
