"""Hostile command-line inputs: every one gets ``frb CMD: error: <message naming the input>`` and
exit status 2, never a traceback, and fails before any long work (issue "reliability and safety").

Cases run in-process through :func:`frbenv.cli.main`; argparse's own usage errors (exit 2 with
``frb CMD: error:``) count as clean messages too.
"""
from __future__ import annotations

import copy
import importlib.util
import signal
import sqlite3
import tomllib

import numpy as np
import pytest

import frbenv
from frbenv.cli import main
from frbenv.model.design import dumps_toml


def _baseline() -> dict:
    return tomllib.loads(frbenv.load_design().to_toml())


def _mutate(fn):
    def make():
        data = copy.deepcopy(_baseline())
        fn(data)
        return dumps_toml(data)
    return make


def _set(path, value):
    def fn(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return _mutate(fn)


def _drop(path):
    def fn(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return _mutate(fn)


def _text(text):
    return lambda: text


# (case id, file content maker -> str | bytes, expected words in the message)
DESIGN_FILES = [
    ("empty", _text(""), "name"),
    ("binary", lambda: bytes(range(256)) * 4, "UTF-8"),
    ("latin1", lambda: 'name = "K\xfchler"\n'.encode("latin-1"), "UTF-8"),
    ("toml-syntax", _text("name = \n[[shaft]"), "not valid TOML"),
    ("name-number", _set(["name"], 3), "name"),
    ("max-speed-string", _set(["max_speed_rpm"], "fast"), "max_speed_rpm"),
    ("max-speed-nan", _set(["max_speed_rpm"], float("nan")), "max_speed_rpm"),
    ("max-speed-inf", _set(["max_speed_rpm"], float("inf")), "max_speed_rpm"),
    ("max-speed-negative", _set(["max_speed_rpm"], -1.0), "max_speed_rpm"),
    ("max-speed-bool", _set(["max_speed_rpm"], True), "max_speed_rpm"),
    ("typo-top-level", _set(["max_sped_rpm"], 1.0), "max_sped_rpm"),
    ("missing-oil", _drop(["oil"]), "oil"),
    ("missing-shaft", _drop(["shaft"]), "shaft"),
    ("shaft-not-array", _set(["shaft"], {"length_m": 0.1}), "shaft"),
    ("shaft-length-zero", _set(["shaft", 0, "length_m"], 0.0), "length_m"),
    ("shaft-length-nan", _set(["shaft", 0, "length_m"], float("nan")), "length_m"),
    ("shaft-diameter-negative", _set(["shaft", 2, "outer_diameter_m"], -0.006), "outer_diameter_m"),
    ("shaft-bore-too-big", _set(["shaft", 2, "inner_diameter_m"], 0.007), "inner_diameter_m"),
    ("shaft-typo", _set(["shaft", 1, "lenght_m"], 0.01), "lenght_m"),
    ("material-poisson", _set(["material", "poisson_ratio"], 0.7), "poisson_ratio"),
    ("material-modulus-negative", _set(["material", "youngs_modulus_pa"], -1e9), "youngs_modulus_pa"),
    ("material-density-string", _set(["material", "density_kg_m3"], "steel"), "density_kg_m3"),
    ("disk-node-outside", _set(["disk", 0, "node"], 999), "node"),
    ("disk-node-float", _set(["disk", 0, "node"], 1.5), "node"),
    ("disk-mass-negative", _set(["disk", 1, "mass_kg"], -0.05), "mass_kg"),
    ("disk-inertia-inf", _set(["disk", 1, "polar_inertia_kgm2"], float("inf")), "polar_inertia_kgm2"),
    ("bearing-node-outside", _set(["bearing", 0, "node"], 999), "node"),
    ("bearing-type-unknown", _set(["bearing", 0, "type"], "ball"), "type"),
    ("bearing-clearance-zero", _set(["bearing", 0, "inner_clearance_m"], 0.0), "inner_clearance_m"),
    ("bearing-clearance-huge", _set(["bearing", 0, "outer_clearance_m"], 1.0), "outer_clearance_m"),
    ("bearing-radius-string", _set(["bearing", 1, "journal_radius_m"], "4.5 mm"), "journal_radius_m"),
    ("bearing-ring-too-small", _set(["bearing", 0, "ring_outer_radius_m"], 0.004), "ring_outer_radius_m"),
    ("bearing-film-model", _set(["bearing", 0, "film_model"], "magic"), "film_model"),
    ("bearing-feed-unknown-key", _set(["bearing", 0, "feed"], {"nozzle": 1}), "nozzle"),
    ("bearing-duplicate-name", _set(["bearing", 1, "name"], "compressor_side"), "compressor_side"),
    ("bearing-length-nan", _set(["bearing", 0, "inner_length_m"], float("nan")), "inner_length_m"),
    ("oil-grade-unknown", _set(["oil", "grade"], "SAE99"), "grade"),
    ("oil-temperature-string", _set(["oil", "inlet_temperature_c"], "hot"), "inlet_temperature_c"),
    ("oil-temperature-nan", _set(["oil", "inlet_temperature_c"], float("nan")), "inlet_temperature_c"),
    ("oil-typo", _set(["oil", "inlet_temprature_c"], 90.0), "inlet_temprature_c"),
    ("unbalance-node-outside", _set(["unbalance", 0, "node"], 99), "node"),
    ("unbalance-magnitude-nan", _set(["unbalance", 0, "magnitude_kgm"], float("nan")), "magnitude_kgm"),
    ("station-node-outside", _set(["stations", "compressor_nose"], 99), "compressor_nose"),
    ("station-node-string", _set(["stations", "compressor_nose"], "front"), "compressor_nose"),
]

#: Each design file case through three commands: every entry point validates the same way.
DESIGN_COMMANDS = {"modal": ["modal", "{design}", "--speed-rpm", "100000"],
                   "map": ["map", "{design}", "--grid", "2", "--quiet", "--out", "{tmp}/out"],
                   "runup": ["runup", "{design}", "--duration-s", "0.01", "--quiet", "--out", "{tmp}/out"]}


#: A refused input is refused before the work: no case may take longer than this, s (the first
#: cases of a run also load the numba kernels from their cache).
CASE_TIME_LIMIT_S = 30


class _TookTooLong(Exception):
    pass


def _alarm(signum, frame):
    raise _TookTooLong(f"still running after {CASE_TIME_LIMIT_S} s: the input was not refused up front")


def _run(argv, capsys):
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(CASE_TIME_LIMIT_S)
    try:
        code = main(argv)
    except SystemExit as exc:          # argparse usage errors
        code = exc.code
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)
    err = capsys.readouterr().err
    return code, err


def _assert_clean(code, err, words, argv):
    assert code == 2, f"{argv}: exit {code}\n{err[-2000:]}"
    assert "Traceback" not in err, err[-3000:]
    assert "error:" in err, err
    for w in ([words] if isinstance(words, str) else words):
        assert w.lower() in err.lower(), f"{argv}: {err!r} does not name {w!r}"


@pytest.mark.parametrize("command", list(DESIGN_COMMANDS))
@pytest.mark.parametrize("case, content, words", DESIGN_FILES, ids=[c[0] for c in DESIGN_FILES])
def test_bad_design_file(case, content, words, command, tmp_path, capsys):
    path = tmp_path / f"{case}.toml"
    data = content()
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    argv = [a.replace("{design}", str(path)).replace("{tmp}", str(tmp_path)) for a in DESIGN_COMMANDS[command]]
    _assert_clean(*_run(argv, capsys), words, argv)


# (case id, argv with {tmp}, expected words) -- files made by the fixture below
OTHER = [
    ("design-missing", ["modal", "{tmp}/nope.toml", "--speed-rpm", "1"], "not found"),
    ("design-folder", ["modal", "{tmp}", "--speed-rpm", "1"], "folder"),
    # speeds
    ("modal-speed-negative", ["modal", "--speed-rpm", "-5"], "--speed-rpm"),
    ("modal-speed-nan", ["modal", "--speed-rpm", "nan"], "--speed-rpm"),
    ("modal-speed-inf", ["modal", "--speed-rpm", "inf"], "--speed-rpm"),
    ("modal-speed-huge", ["modal", "--speed-rpm", "1e9"], "--force"),
    ("modal-speed-text", ["modal", "--speed-rpm", "fast"], "--speed-rpm"),
    ("modal-speed-zero-frb", ["modal", "--speed-rpm", "0"], "speed_rpm"),
    ("modal-max-frequency-negative", ["modal", "--speed-rpm", "1e5", "--max-frequency-hz", "-5"],
     "--max-frequency-hz"),
    ("modal-max-frequency-nan", ["modal", "--speed-rpm", "1e5", "--max-frequency-hz", "nan"], "--max-frequency-hz"),
    ("map-speed-zero", ["map", "--grid", "2", "--speed-rpm", "0", "--out", "{tmp}/o"], "--speed-rpm"),
    ("map-speed-negative", ["map", "--grid", "2", "--speed-rpm", "-5", "--out", "{tmp}/o"], "--speed-rpm"),
    ("map-speed-nan", ["map", "--grid", "2", "--speed-rpm", "nan", "--out", "{tmp}/o"], "--speed-rpm"),
    ("map-speed-huge", ["map", "--grid", "2", "--speed-rpm", "1e9", "--out", "{tmp}/o"], "--force"),
    ("campbell-speeds-one", ["campbell", "--speeds", "1", "--out", "{tmp}/o"], "--speeds"),
    ("campbell-min-above-max", ["campbell", "--min-speed-rpm", "3e5", "--out", "{tmp}/o"], "--min-speed-rpm"),
    ("campbell-max-negative", ["campbell", "--max-speed-rpm", "-1", "--out", "{tmp}/o"], "--max-speed-rpm"),
    ("campbell-modes-zero", ["campbell", "--modes", "0", "--out", "{tmp}/o"], "--modes"),
    # grids and axes
    ("map-grid-zero", ["map", "--grid", "0", "--out", "{tmp}/o"], "--grid"),
    ("map-grid-one", ["map", "--grid", "1", "--out", "{tmp}/o"], "--grid"),
    ("map-grid-negative", ["map", "--grid", "-3", "--out", "{tmp}/o"], "--grid"),
    ("map-grid-huge", ["map", "--grid", "100000", "--out", "{tmp}/o"], ["--grid", "--force"]),
    ("map-grid-text", ["map", "--grid", "many", "--out", "{tmp}/o"], "--grid"),
    ("map-grid-float", ["map", "--grid", "4.5", "--out", "{tmp}/o"], "--grid"),
    ("map-axis-unknown", ["map", "--x", "nope", "--out", "{tmp}/o"], "--x"),
    ("map-axes-equal", ["map", "--grid", "2", "--x", "inner", "--y", "inner", "--out", "{tmp}/o"], "axes"),
    ("map-range-nan", ["map", "--grid", "2", "--x-range", "nan", "1", "--out", "{tmp}/o"], "inner"),
    ("map-range-one-value", ["map", "--x-range", "1", "--out", "{tmp}/o"], "--x-range"),
    ("map-workers-zero", ["map", "--grid", "2", "--workers", "0", "--out", "{tmp}/o"], "--workers"),
    ("map-fdm-grid-small", ["map", "--grid", "2", "--film-model", "fdm", "--fdm-grid", "3", "3", "--out", "{tmp}/o"],
     "n_theta"),
    ("map-film-model-unknown", ["map", "--film-model", "magic"], "--film-model"),
    ("map-out-is-a-file", ["map", "--grid", "2", "--out", "{tmp}/afile"], "--out"),
    # run-up options
    ("runup-inner-huge", ["runup", "--inner", "1000", "--duration-s", "0.01", "--out", "{tmp}/o"], "clearance"),
    ("runup-inner-zero", ["runup", "--inner", "0", "--duration-s", "0.01", "--out", "{tmp}/o"], "inner"),
    ("runup-inner-negative", ["runup", "--inner", "-1", "--duration-s", "0.01", "--out", "{tmp}/o"], "inner"),
    ("runup-inner-nan", ["runup", "--inner", "nan", "--duration-s", "0.01", "--out", "{tmp}/o"], "inner"),
    ("runup-outer-zero", ["runup", "--outer", "0", "--duration-s", "0.01", "--out", "{tmp}/o"], "outer"),
    ("runup-duration-zero", ["runup", "--duration-s", "0", "--out", "{tmp}/o"], "duration"),
    ("runup-duration-negative", ["runup", "--duration-s", "-1", "--out", "{tmp}/o"], "duration"),
    ("runup-duration-nan", ["runup", "--duration-s", "nan", "--out", "{tmp}/o"], "duration"),
    ("runup-start-zero", ["runup", "--start-rpm", "0", "--duration-s", "0.01", "--out", "{tmp}/o"], "start"),
    ("runup-start-negative", ["runup", "--start-rpm", "-100", "--duration-s", "0.01", "--out", "{tmp}/o"], "start"),
    ("runup-stop-huge", ["runup", "--stop-rpm", "1e9", "--duration-s", "0.01", "--out", "{tmp}/o"], "--force"),
    ("runup-stop-nan", ["runup", "--stop-rpm", "nan", "--duration-s", "0.01", "--out", "{tmp}/o"], "stop"),
    ("runup-rtol-zero", ["runup", "--rtol", "0", "--duration-s", "0.01", "--out", "{tmp}/o"], "rtol"),
    ("runup-rtol-negative", ["runup", "--rtol", "-1e-6", "--duration-s", "0.01", "--out", "{tmp}/o"], "rtol"),
    ("runup-atol-zero", ["runup", "--atol-m", "0", "--duration-s", "0.01", "--out", "{tmp}/o"], "atol"),
    ("runup-contact-limit-above-one", ["runup", "--contact-limit", "1.5", "--duration-s", "0.01", "--out",
                                       "{tmp}/o"], "contact_limit"),
    ("runup-contact-limit-zero", ["runup", "--contact-limit", "0", "--duration-s", "0.01", "--out", "{tmp}/o"],
     "contact_limit"),
    ("runup-samples-zero", ["runup", "--samples-per-rev", "0", "--duration-s", "0.01", "--out", "{tmp}/o"],
     "samples_per_rev"),
    ("runup-unbalance-negative", ["runup", "--unbalance-scale", "-1", "--duration-s", "0.01", "--out", "{tmp}/o"],
     "unbalance"),
    ("runup-unbalance-nan", ["runup", "--unbalance-scale", "nan", "--duration-s", "0.01", "--out", "{tmp}/o"],
     "unbalance"),
    ("runup-station-unknown", ["runup", "--station", "nope", "--duration-s", "0.01", "--out", "{tmp}/o"], "nope"),
    ("runup-bearing-unknown", ["runup", "--bearing", "nope", "--duration-s", "0.01", "--out", "{tmp}/o"], "nope"),
    ("runup-direction-bad", ["runup", "--direction", "z"], "--direction"),
    ("runup-out-is-a-file", ["runup", "--duration-s", "0.01", "--out", "{tmp}/afile"], "--out"),
    # waterfall inputs
    ("waterfall-missing", ["waterfall", "{tmp}/nope.csv", "--out", "{tmp}/o"], "nope.csv"),
    ("waterfall-folder", ["waterfall", "{tmp}", "--out", "{tmp}/o"], "folder"),
    ("waterfall-empty-csv", ["waterfall", "{tmp}/empty.csv", "--out", "{tmp}/o"], "empty.csv"),
    ("waterfall-csv-no-columns", ["waterfall", "{tmp}/nocols.csv", "--out", "{tmp}/o"], "nocols.csv"),
    ("waterfall-csv-text-values", ["waterfall", "{tmp}/textvals.csv", "--out", "{tmp}/o"], "textvals.csv"),
    ("waterfall-garbage-npz", ["waterfall", "{tmp}/garbage.npz", "--out", "{tmp}/o"], "garbage.npz"),
    ("waterfall-npz-wrong-arrays", ["waterfall", "{tmp}/wrong.npz", "--out", "{tmp}/o"], "wrong.npz"),
    ("waterfall-unknown-suffix", ["waterfall", "{tmp}/probe.xlsx", "--out", "{tmp}/o"], "probe.xlsx"),
    ("waterfall-max-frequency-negative", ["waterfall", "{tmp}/probe.csv", "--max-frequency-hz", "-1", "--out",
                                          "{tmp}/o"], "max_frequency_hz"),
    ("waterfall-compare-missing", ["waterfall", "{tmp}/probe.csv", "--compare", "{tmp}/nope.npz", "--out",
                                   "{tmp}/o"], "nope.npz"),
    # optimisation budgets, tolerances, parameters
    ("optimize-budget-zero", ["optimize", "--budget", "0", "--store", "{tmp}/s.db", "--out", "{tmp}/o"], "budget"),
    ("optimize-budget-negative", ["optimize", "--budget", "-3", "--store", "{tmp}/s.db", "--out", "{tmp}/o"],
     "budget"),
    ("optimize-budget-text", ["optimize", "--budget", "lots"], "--budget"),
    ("optimize-method-unknown", ["optimize", "--method", "magic"], "--method"),
    ("optimize-params-unknown", ["optimize", "--params", "inner,nope", "--store", "{tmp}/s.db", "--out", "{tmp}/o"],
     "nope"),
    ("optimize-bounds-count", ["optimize", "--bounds", "0.8,1.2", "--store", "{tmp}/s.db", "--out", "{tmp}/o"],
     "bounds"),
    ("optimize-bounds-reversed", ["optimize", "--bounds", "1.2,0.8,0.9,1.3", "--store", "{tmp}/s.db", "--out",
                                  "{tmp}/o"], "bounds"),
    ("optimize-bounds-text", ["optimize", "--bounds", "a,b,c,d"], "--bounds"),
    ("optimize-workers-zero", ["optimize", "--workers", "0", "--store", "{tmp}/s.db", "--out", "{tmp}/o"],
     "workers"),
    ("optimize-seed-negative", ["optimize", "--seed", "-1", "--store", "{tmp}/s.db", "--out", "{tmp}/o"], "seed"),
    ("optimize-tolerance-negative", ["optimize", "--method", "robust", "--tolerance", "-0.1", "--store",
                                     "{tmp}/s.db", "--out", "{tmp}/o"], "tolerance"),
    ("optimize-tolerance-huge", ["optimize", "--method", "robust", "--tolerance", "5", "--store", "{tmp}/s.db",
                                 "--out", "{tmp}/o"], "tolerance"),
    ("optimize-speed-negative", ["optimize", "--speed-rpm", "-1", "--store", "{tmp}/s.db", "--out", "{tmp}/o"],
     "speed"),
    ("optimize-power-budget-negative", ["optimize", "--method", "constrained", "--power-budget", "-5", "--store",
                                        "{tmp}/s.db", "--out", "{tmp}/o"], "power"),
    ("optimize-resume-nothing", ["optimize", "--resume", "--budget", "2", "--store", "{tmp}/s.db", "--campaign",
                                 "x", "--out", "{tmp}/o", "--reference-grid", "0", "--quiet"], "x"),
    # stores
    ("store-text-file", ["optimize", "--store", "{tmp}/notes.txt", "--budget", "2", "--out", "{tmp}/o"],
     "notes.txt"),
    ("store-folder", ["optimize", "--store", "{tmp}", "--budget", "2", "--out", "{tmp}/o"], "store"),
    ("store-foreign-sqlite", ["optimize", "--store", "{tmp}/foreign.db", "--budget", "2", "--out", "{tmp}/o"],
     "foreign.db"),
    ("store-random-bytes", ["optimize", "--store", "{tmp}/garbage.db", "--budget", "2", "--out", "{tmp}/o"],
     "garbage.db"),
    ("map-store-text-file", ["map", "--grid", "2", "--store", "{tmp}/notes.txt", "--out", "{tmp}/o"], "notes.txt"),
    ("map-store-foreign", ["map", "--grid", "2", "--store", "{tmp}/foreign.db", "--out", "{tmp}/o"], "foreign.db"),
    ("surrogate-fit-text-store", ["surrogate", "fit", "{tmp}/notes.txt", "--out", "{tmp}/m"], "notes.txt"),
    ("surrogate-fit-missing-store", ["surrogate", "fit", "{tmp}/nope.db", "--out", "{tmp}/m"], "nope.db"),
    # model files
    ("surrogate-check-text", ["surrogate", "check", "{tmp}/notes.txt"], "notes.txt"),
    ("surrogate-check-missing", ["surrogate", "check", "{tmp}/nope.npz"], "nope.npz"),
    ("surrogate-check-garbage-npz", ["surrogate", "check", "{tmp}/garbage.npz"], "garbage.npz"),
    ("evaluate-text-as-zip", ["evaluate", "{tmp}/notes.txt"], "notes.txt"),
    ("evaluate-missing", ["evaluate", "{tmp}/nope.zip"], "nope.zip"),
    ("evaluate-contexts-zero", ["evaluate", "{tmp}/nope.zip", "--contexts", "0"], "--contexts"),
    ("train-timesteps-zero", ["train", "--timesteps", "0", "--out", "{tmp}/o"], "--timesteps"),
    ("train-env-kwargs-not-json", ["train", "--env-kwargs", "{nope", "--out", "{tmp}/o"], "--env-kwargs"),
    ("train-surrogate-missing", ["train", "--fidelity", "surrogate", "--surrogate", "{tmp}/nope.npz", "--out",
                                 "{tmp}/o"], "nope.npz"),
    ("train-design-missing", ["train", "--design", "{tmp}/nope.toml", "--out", "{tmp}/o"], "nope.toml"),
    ("demo-grid-one", ["demo", "--grid", "1", "--out", "{tmp}/o"], "grid"),
    ("demo-duration-zero", ["demo", "--duration-s", "0", "--out", "{tmp}/o"], "duration_s"),
    ("demo-tolerance-huge", ["demo", "--tolerance", "3", "--out", "{tmp}/o"], "tolerance"),
]


@pytest.fixture
def files(tmp_path):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "notes.txt").write_text("these are notes, not a store\n" * 50)
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "nocols.csv").write_text("a,b\n1,2\n3,4\n")
    (tmp_path / "textvals.csv").write_text("time_s,speed_rpm,displacement_m\nx,y,z\n")
    (tmp_path / "garbage.npz").write_bytes(np.random.default_rng(0).bytes(4096))
    np.savez(tmp_path / "wrong.npz", a=np.arange(3))
    (tmp_path / "probe.xlsx").write_bytes(b"PK\x03\x04")
    t = np.linspace(0.0, 0.5, 5001)
    rpm = 10_000 + 2e5 * t
    x = 1e-5 * np.sin(np.cumsum(rpm / 60.0 * 2 * np.pi) * (t[1] - t[0]))
    with open(tmp_path / "probe.csv", "w") as fh:
        fh.write("time_s,speed_rpm,displacement_m\n")
        for row in zip(t, rpm, x):
            fh.write(",".join(f"{v:.9g}" for v in row) + "\n")
    db = sqlite3.connect(tmp_path / "foreign.db")
    db.execute("CREATE TABLE people (name TEXT)")
    db.commit()
    db.close()
    (tmp_path / "garbage.db").write_bytes(b"SQLite format 3\x00" + np.random.default_rng(1).bytes(8192))
    return tmp_path


#: the [rl] extra's modules; without them frb train and frb evaluate refuse, cleanly, naming the extra
RL = all(importlib.util.find_spec(m) is not None for m in ("torch", "stable_baselines3", "yaml"))


@pytest.mark.parametrize("case, argv, words", OTHER, ids=[c[0] for c in OTHER])
def test_bad_option_or_file(case, argv, words, files, capsys):
    argv = [a.replace("{tmp}", str(files)) for a in argv]
    code, err = _run(argv, capsys)
    if not RL and argv[0] in ("train", "evaluate") and "frbenv[rl]" in err:
        words = "pip install 'frbenv[rl]'"       # a core install: the command names the extra it needs
    _assert_clean(code, err, words, argv)


def test_the_catalogue_holds_at_least_130_cases():
    assert len(DESIGN_FILES) * len(DESIGN_COMMANDS) + len(OTHER) >= 130


def test_campbell_runs_with_its_defaults_on_a_rotor_on_films(tmp_path, capsys):
    """``frb campbell`` as typed: the speeds start at 2 % of the top speed (films carry no load at
    rest), and an explicit 0 is refused with the option named."""
    import json as _json
    from frbenv.cli import main as frb
    assert frb(["campbell", "--out", str(tmp_path), "--quiet", "--speeds", "8"]) == 0
    s = _json.loads((tmp_path / "campbell.json").read_text())
    assert s["speeds_rpm"][0] == 0.02 * s["speeds_rpm"][1] and s["speeds_rpm"][2] == 8
    capsys.readouterr()
    assert frb(["campbell", "--out", str(tmp_path), "--quiet", "--min-speed-rpm", "0"]) == 2
    assert "--min-speed-rpm" in capsys.readouterr().err


def test_modal_lists_the_band_an_engineer_reads_and_all_on_request(capsys):
    """``frb modal`` by default: modes up to 3 x the top speed's 1X (the baseline: 11 kHz, not 228);
    ``--all`` every FE mode; ``--json`` carries each ring's speed ratio, eccentricities and static load."""
    import json as _json
    from frbenv.cli import main as frb
    from frbenv.model.design import load_design
    top_hz = load_design().max_speed_rpm / 60.0
    assert frb(["modal", "--speed-rpm", "150000", "--json"]) == 0
    d = _json.loads(capsys.readouterr().out)
    f = [m["frequency_hz"] for m in d["modes"]]
    assert f and max(f) <= 3 * top_hz
    assert frb(["modal", "--speed-rpm", "150000", "--json", "--all"]) == 0
    assert max(m["frequency_hz"] for m in _json.loads(capsys.readouterr().out)["modes"]) > 10 * top_hz
    rings = d["floating_ring_bearings"]
    assert [r["bearing"] for r in rings] == ["compressor_side", "turbine_side"]
    assert all(0.1 < r["ring_speed_ratio"] < 0.5 and 0 <= r["inner_eccentricity"] < 1 and r["static_load_n"][1] < 0
               for r in rings)
