"""The pure parts of ``frb ui`` (no browser): the rotor drawing, validators, the job manager, the
command's arguments, campaign helpers. Real designs and real computations, no fakes."""
from __future__ import annotations

import base64
import io
import signal
import subprocess
import sys

import numpy as np
import pytest

import frbenv
from frbenv.model.errors import FrbError, InputError


def test_rotor_shapes_are_to_scale():
    from frbenv.ui.geometry import node_positions_mm, rotor_shapes
    d = frbenv.load_design()
    s = rotor_shapes(d)
    z = node_positions_mm(d)
    assert s.length_mm == pytest.approx(117.0) == pytest.approx(z[-1])
    shaft = [r for r in s.rects if r.kind == "shaft"]
    assert len(shaft) == len(d.shaft)
    assert shaft[12].r1 == pytest.approx(9.0) and shaft[12].z0 == pytest.approx(z[12])
    rings = [r for r in s.rects if r.kind == "ring"]
    assert len(rings) == 4
    b = d.floating_ring_bearings[0]
    assert max(r.r1 for r in rings) == pytest.approx(b.ring_outer_radius_m * 1e3)
    assert rings[0].z1 - rings[0].z0 == pytest.approx(b.outer_length_m * 1e3)
    disks = [r for r in s.rects if r.kind == "disk"]
    assert len(disks) == len(d.disks)
    big = d.disks[3]          # compressor back face: r = sqrt(2 Ip / m)
    assert disks[3].r1 == pytest.approx(np.sqrt(2 * big.polar_inertia_kgm2 / big.mass_kg) * 1e3)
    stations = {m.label.split(" ")[0]: m.z_mm for m in s.markers if m.kind == "station"}
    assert stations["compressor_nose"] == 0.0 and stations["turbine_nose"] == pytest.approx(117.0)
    assert s.max_radius_mm >= disks[3].r1


def test_design_errors_are_placed_at_their_field(tmp_path):
    from frbenv.ui.validate import check_design_text, locate_field_error
    text = frbenv.load_design().to_toml()
    at = text.index("outer_clearance_m", text.index('name = "turbine_side"'))
    bad = text[:at] + "outer_clearance_m = -1e-05" + text[text.index("\n", at):]
    design, err = check_design_text(bad, tmp_path / "bad.toml")
    assert design is None
    assert err.field == "outer_clearance_m" and err.table == "[[bearing]] #1"
    assert bad.splitlines()[err.line - 1].startswith("outer_clearance_m = -1e-05")
    assert "bad.toml" in err.text() and f"line {err.line}" in err.text()
    syntax = locate_field_error("x.toml: not valid TOML: Invalid value (at line 2, column 17)", "")
    assert syntax.line == 2
    oil = text.replace("[oil]\n", "[oil]\nfoo = 3\n")
    _, err = check_design_text(oil, tmp_path / "oil.toml")
    assert err.table == "[oil]" and err.field == "foo" and err.line == oil.splitlines().index("foo = 3") + 1
    good, err = check_design_text(text, tmp_path / "good.toml")
    assert err is None and good.hash == frbenv.load_design().hash


def test_uploads_and_numbers_are_checked():
    from frbenv.ui.validate import check_grid, check_positive, check_speed_rpm, decode_upload, safe_name
    assert safe_name("../../etc/passwd") == "passwd"
    assert safe_name("my run (1).csv") == "my_run__1_.csv"
    assert safe_name("..") == "upload"
    data = "data:text/csv;base64," + base64.b64encode(b"a,b\n").decode()
    assert decode_upload(data, "x.csv") == b"a,b\n"
    for bad in ("nonsense", "data:text/csv,plain", "data:x;base64,@@@"):
        with pytest.raises(InputError):
            decode_upload(bad, "x.csv")
    assert check_grid(5) == 5 and check_grid(5.0) == 5
    for bad in (1, 1000, None, "5", True):
        with pytest.raises((FrbError, TypeError)):
            check_grid(bad)
    assert check_speed_rpm(0, 220_000, allow_zero=True) == 0.0
    for bad in (0, -1, float("nan"), 1e9, None):
        with pytest.raises(FrbError):
            check_speed_rpm(bad, 220_000)
    with pytest.raises(FrbError):
        check_positive(6.0, "inner", high=5.0)


def test_tolerance_corners():
    pytest.importorskip("dash", reason="the web interface is the [ui] extra")
    from frbenv.ui.cb_runups import corners
    got = {n: (round(a, 6), round(b, 6)) for n, a, b in corners(1.0, 1.2, 0.1)}
    assert got == {"MM": (0.9, 1.1), "MX": (0.9, 1.3), "XM": (1.1, 1.1), "XX": (1.1, 1.3)}


def test_job_manager_runs_real_work_in_worker_processes():
    from frbenv.ui import tasks
    from frbenv.ui.jobs import JobManager
    jm = JobManager(1)
    try:
        d = frbenv.load_design()
        ok = jm.submit("modes", "modes at 100 krpm", tasks.modes_at, d, {"inner": 1.0, "outer": 1.0}, 100_000.0,
                       progress=lambda: 0.5)
        bad = jm.submit("modes", "bad", tasks.modes_at, d, {"inner": -1.0}, 100_000.0)
        job = jm.wait(ok, 120)
        assert job.state == "done" and job.progress() == 1.0 and job.error is None
        from frbenv.linear import stability
        ref = stability(d, 100_000.0)
        assert job.result["min_logdec"] == pytest.approx(ref.min_logdec)
        assert len(job.result["modes"][0]["shape_x"]) == d.n_nodes
        failed = jm.wait(bad, 60)
        assert failed.state == "failed" and "must be > 0" in failed.error and failed.result is None
        assert [j.id for j in jm.jobs()] == [bad, ok]
        assert set(failed.summary()) == {"id", "kind", "label", "state", "progress", "elapsed_s", "error"}
        launched = jm.launch("cmd", "echo", [sys.executable, "-c", "print('hello')"])
        assert jm.wait(launched, 30).state == "done" and list(jm.get(launched).log) in ([], ["hello"])
    finally:
        jm.shutdown()
    with pytest.raises(RuntimeError):
        jm.submit("x", "x", tasks.finite, [1.0])
    with pytest.raises(ValueError):
        JobManager(0)


def _frb(capsys, *argv) -> tuple[int, str, str]:
    """``frb`` in this process: (exit code, stdout, stderr)."""
    from frbenv.cli.main import main
    try:
        code = main(list(argv))
    except SystemExit as exc:          # argparse: --help, bad option types
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


def test_frb_ui_arguments(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, _ = _frb(capsys, "ui", "--help")
    assert code == 0 and "127.0.0.1" in out and "--no-browser" in out
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("name = 1\n")
    not_store = tmp_path / "notes.db"
    not_store.write_text("not a database")
    for argv, what in ((["--port", "70000"], "--port"), (["--port", "x"], "invalid int"),
                       ([str(bad_toml)], "bad.toml"), (["--store", str(not_store)], "notes.db"),
                       (["--store", str(tmp_path / "no" / "s.db")], "does not exist"),
                       (["--workers", "0"], "--workers"), (["--host", " "], "--host")):
        code, _, err = _frb(capsys, "ui", "--no-browser", *argv)
        assert code == 2, (argv, err)
        assert "frb ui: error:" in err and what in err, (argv, err)
    assert not_store.read_text() == "not a database"
    done = subprocess.run([sys.executable, "-m", "frbenv.cli", "ui", "--no-browser", "--port", "-1"],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 2 and "frb ui: error: --port" in done.stderr


def test_registering_the_command_imports_no_dash():
    code = ("import sys; from frbenv.cli.main import build_parser; p = build_parser(); "
            "p.parse_args(['ui', '--no-browser']); print(any(m.split('.')[0] in ('dash', 'plotly', 'flask') "
            "for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


def test_campaign_helpers_on_a_real_map(tmp_path):
    pytest.importorskip("dash", reason="the web interface is the [ui] extra")
    from frbenv.infra.store import EvaluationStore
    from frbenv.linear import logdec_map
    from frbenv.ui.cb_campaigns import infer_map_grid, metric_of, optimize_argv, record_rows, to_csv, to_npz
    d = frbenv.load_design()
    x, y = np.linspace(0.8, 1.6, 3), np.linspace(0.9, 1.3, 2)
    store = tmp_path / "s.db"
    logdec_map(d, x, y, speed_rpm=150_000, store=store)
    with EvaluationStore(store) as st:
        (camp,) = st.campaigns()
        recs = st.records(campaign=camp.name)
    g = infer_map_grid(recs)
    assert (g["x_name"], g["y_name"]) == ("inner", "outer") and g["speed_rpm"] == 150_000
    np.testing.assert_allclose(g["x"], x)
    np.testing.assert_allclose(g["y"], y)
    assert g["design_hash"] == d.hash
    assert metric_of(recs[0])[0] == "min_logdec" and metric_of(recs[0])[2] is True
    rows = record_rows(recs)
    assert len(rows) == 6 and "metrics.min_logdec" in rows[0] and "design.inner" in rows[0]
    assert to_csv(rows).splitlines()[0].startswith("key,fidelity,seq")
    with np.load(io.BytesIO(to_npz(rows)), allow_pickle=False) as z:
        assert z["metrics.min_logdec"].shape == (6,) and z["key"].dtype.kind == "U"

    class Info:           # the fields of frbenv.infra.records.CampaignInfo that the command uses
        name, method = "optimize-bo-s0", "bo"
        settings = {"names": ["inner", "outer"], "bounds": [[0.78, 1.65], [0.84, 1.4]], "speed_rpm": 220000.0,
                    "seed": 0}
    argv = optimize_argv(Info, "s.db", 30, None, "out")
    assert argv[1:4] == ["-m", "frbenv.cli", "optimize"] and "--resume" in argv
    assert argv[argv.index("--bounds") + 1] == "0.78,1.65,0.84,1.4"
    parsed = __import__("frbenv.cli.main", fromlist=["build_parser"]).build_parser().parse_args(argv[3:])
    assert parsed.resume and parsed.campaign == "optimize-bo-s0" and parsed.budget == 30


def test_a_stored_nonlinear_map_reads_back(tmp_path):
    pytest.importorskip("dash", reason="the web interface is the [ui] extra")
    from frbenv.bifurcation.maps import nonlinear_map
    from frbenv.infra.store import EvaluationStore
    from frbenv.ui.cb_campaigns import infer_map_grid, metric_of
    from frbenv.ui.cb_nonlinear import nonlinear_map_from_records
    d = frbenv.load_design()
    store = tmp_path / "s.db"
    m = nonlinear_map(d, [0.9, 1.1], [1.0, 1.2], fractions=(0.7, 1.0), with_linear=False, store=store)
    with EvaluationStore(store) as st:
        (camp,) = st.campaigns()
        recs = st.records(campaign=camp.name)
    got = nonlinear_map_from_records(recs)
    assert (got["x_name"], got["y_name"]) == ("inner", "outer") and got["x"] == [0.9, 1.1]
    shown = np.where(np.isfinite(m.top_pp_um), m.top_pp_um, np.nan)      # contact (inf) is shown as a gap
    np.testing.assert_allclose(np.array(got["metrics"]["top_pp_um"], dtype=float), shown)
    assert got["speed_rpm"] == m.speed_rpm and got["best"]["top_pp_um"] == pytest.approx(m.best()["top_pp_um"])
    assert infer_map_grid(recs, speed_key="top_rpm")["x"] == pytest.approx([0.9, 1.1])
    assert metric_of(recs[0])[0] == "top_pp_um"


def test_frb_ui_stops_cleanly_on_sigint(tmp_path, ui_tools):
    """A real server (no browser): Ctrl-C ends it with exit code 0 and frees the port."""
    ui = ui_tools.start_ui(tmp_path)
    proc, port = ui.proc, ui.port
    proc.send_signal(signal.SIGINT)
    assert proc.wait(30) == 0
    assert not ui_tools.port_open(port)
