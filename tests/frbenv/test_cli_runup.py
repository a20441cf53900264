"""``frb runup``: short run-ups through the CLI; every promised file exists and the JSON parses."""
import json

import numpy as np
import pytest

import frbenv
from frbenv.cli import main
from frbenv.cli.runup import EXIT_CONTACT
from frbenv.nonlinear.runup import RunUp

FIGURES = ("waterfall_3d.png", "waterfall_map.png", "displacement_vs_speed.png", "orbits.png")


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runup")
    rc = main(["runup", "--inner", "0.9", "--outer", "1.1", "--bearing", "turbine", "--duration-s", "0.05",
               "--start-rpm", "20000", "--stop-rpm", "30000", "--out", str(out), "--quiet"])
    return rc, out


def test_short_runup_writes_everything(short_run, capsys):
    rc, out = short_run
    assert rc == 0
    for f in ("runup.npz", "regimes.json", "runup.json") + FIGURES:
        assert (out / f).is_file() and (out / f).stat().st_size > 0, f
    for f in FIGURES:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    s = json.loads((out / "runup.json").read_text())
    assert set(s["files"]) == {"runup.npz", "regimes.json", "runup.json", *FIGURES}
    assert s["contact"] is None and s["report_error"] is None
    assert s["reached_rpm"] == pytest.approx(30_000, rel=1e-3)
    # the multipliers went to the turbine-side bearing only
    d = frbenv.load_design()
    nominal = {b.name: b for b in d.floating_ring_bearings}
    assert s["clearances_m"]["turbine_side"]["inner"] == pytest.approx(0.9 * nominal["turbine_side"].inner_clearance_m)
    assert s["clearances_m"]["turbine_side"]["outer"] == pytest.approx(1.1 * nominal["turbine_side"].outer_clearance_m)
    assert s["clearances_m"]["compressor_side"]["inner"] == pytest.approx(nominal["compressor_side"].inner_clearance_m)
    r = RunUp.load(out / "runup.npz")
    assert r.speed_rpm[0] == pytest.approx(20_000) and r.speed_rpm[-1] == pytest.approx(30_000, rel=1e-3)
    assert s["max_eccentricity"] == r.max_eccentricity
    for e in r.max_eccentricity.values():
        assert 0.0 < e["inner"] < 0.98 and 0.0 < e["outer"] < 0.98
    reg = json.loads((out / "regimes.json").read_text())
    assert {"regimes", "transitions", "thresholds", "segments"} <= set(reg)
    assert [g["label"] for g in reg["regimes"]] == [g["label"] for g in s["regimes"]]
    assert np.all(np.isfinite(r.station_xy_m))


def test_contact_exit_code_and_report(tmp_path, capsys):
    """A huge unbalance: the run stops at contact, exit code 3, the contact is printed and stored."""
    rc = main(["runup", "--duration-s", "0.05", "--start-rpm", "60000", "--stop-rpm", "61000",
               "--unbalance-scale", "200", "--contact-limit", "0.9", "--out", str(tmp_path), "--quiet"])
    assert rc == EXIT_CONTACT == 3
    err = capsys.readouterr().err
    assert "CONTACT" in err and " rpm" in err
    s = json.loads((tmp_path / "runup.json").read_text())
    c = s["contact"]
    assert c["bearing"] in ("compressor_side", "turbine_side") and c["film"] in ("inner", "outer")
    assert c["eccentricity"] == pytest.approx(0.9, abs=1e-6) and 0 < c["t_s"] < 0.05
    assert c["bearing"] in err and f"{c['film']} film" in err
    assert RunUp.load(tmp_path / "runup.npz").contact is not None
    assert all((tmp_path / f).is_file() for f in s["files"])


def test_fdm_runup_through_the_cli(tmp_path, short_run, capsys):
    """--film-model fdm: every file written, the film models and fdm solver figures in runup.json,
    and a different (more eccentric) result from the short-film run of the same arguments."""
    rc = main(["runup", "--inner", "0.9", "--outer", "1.1", "--bearing", "turbine", "--duration-s", "0.05",
               "--start-rpm", "20000", "--stop-rpm", "30000", "--film-model", "fdm", "--fdm-grid", "32", "8",
               "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    out = capsys.readouterr().out
    assert "films fdm" in out
    s = json.loads((tmp_path / "runup.json").read_text())
    assert all((tmp_path / f).is_file() for f in s["files"]) and set(FIGURES) <= set(s["files"])
    assert s["film_models"] == {"compressor_side": "fdm", "turbine_side": "fdm"}
    assert s["solver"]["fdm_grid"] == [32, 8] and s["solver"]["fdm_cavitation"] == "gumbel"
    assert s["solver"]["fdm_solves"] > 20 * s["solver"]["steps"]
    ref = json.loads((short_run[1] / "runup.json").read_text())
    assert ref["film_models"] == {"compressor_side": "short", "turbine_side": "short"}
    for b in ("compressor_side", "turbine_side"):
        assert s["max_eccentricity"][b]["outer"] > ref["max_eccentricity"][b]["outer"]


@pytest.mark.parametrize("argv, match", [
    (["--film-model", "fdm", "--fdm-grid", "48", "5"], "n_z"),
    (["--bearing", "nowhere"], "--bearing"),
    (["--inner", "-1"], "inner"),
    (["--duration-s", "0"], "duration_s"),
])
def test_bad_input_exit_code_2(tmp_path, capsys, argv, match):
    assert main(["runup", "--out", str(tmp_path), "--quiet", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("frb runup: error:") and match in err


def test_help(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["runup", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for opt in ("--inner", "--outer", "--bearing", "--duration-s", "--start-rpm", "--stop-rpm",
                "--unbalance-scale", "--rtol", "--contact-limit", "--out", "--quiet", "--film-model",
                "--fdm-grid", "--cavitation"):
        assert opt in text
