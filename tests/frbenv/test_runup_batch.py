"""Run-up batches: same metrics in process and on a Dask LocalCluster on loopback, persisted and
read back, a run whose NPZ vanished is recomputed."""
import math

import numpy as np
import pytest

import frbenv
from frbenv.nonlinear.runup import RunUp
from frbenv.evaluation.runups import RunUpSettings, run_runups
from frbenv.infra.store import EvaluationStore

SETTINGS = RunUpSettings(start_rpm=40_000, stop_rpm=42_000, duration_s=0.02, unbalance_scale=1.0)
POINTS = [(1.0, 1.0), (1.3, 0.9)]


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    out = tmp_path_factory.mktemp("batch")
    rows = run_runups(frbenv.load_design(), POINTS, SETTINGS, out_dir=out / "runs", store=out / "e.db",
                      progress=False)
    return out, rows


def test_batch_metrics_match_the_runs(local):
    out, rows = local
    assert [r["npz"].endswith(f"P{k + 1}.npz") for k, r in enumerate(rows)] == [True, True]
    for r in rows:
        run = RunUp.load(r["npz"])
        x = run.displacement("compressor_nose", "x")
        assert r["contact"] is None and math.isfinite(r["top_speed_pp_um"])
        assert r["max_pp_um"] >= r["top_speed_pp_um"] > 0
        assert r["max_pp_um"] <= 1e6 * np.ptp(x) + 1e-9     # bins are within the whole record's range
        assert set(r["max_eccentricity"]) == set(run.bearing_names)
    # different clearances, different response
    assert rows[0]["top_speed_pp_um"] != pytest.approx(rows[1]["top_speed_pp_um"], rel=1e-3)


def test_batch_reads_back_and_recomputes_a_lost_artefact(local):
    out, rows = local
    again = run_runups(frbenv.load_design(), POINTS, SETTINGS, out_dir=out / "runs", store=out / "e.db",
                       progress=False)
    assert again == rows
    with EvaluationStore(out / "e.db") as st:
        created = {r.metrics["npz"]: r.created_at for r in st.records("runup")}
    (out / "runs" / "P2.npz").unlink()
    third = run_runups(frbenv.load_design(), POINTS, SETTINGS, out_dir=out / "runs", store=out / "e.db",
                       progress=False)
    assert (out / "runs" / "P2.npz").is_file()
    assert third[1]["top_speed_pp_um"] == pytest.approx(rows[1]["top_speed_pp_um"], rel=1e-9)
    with EvaluationStore(out / "e.db") as st:
        assert st.count("runup") == 2
        now = {r.metrics["npz"]: r.created_at for r in st.records("runup")}
    assert now[rows[0]["npz"]] == created[rows[0]["npz"]] and now[rows[1]["npz"]] >= created[rows[1]["npz"]]


def test_batch_on_a_dask_local_cluster(local, tmp_path):
    pytest.importorskip("distributed")
    _, rows = local
    on_dask = run_runups(frbenv.load_design(), POINTS, SETTINGS, out_dir=tmp_path / "runs",
                         store=tmp_path / "e.db", dask="local", workers=2, progress=False)
    for a, b in zip(on_dask, rows):
        assert a["top_speed_pp_um"] == pytest.approx(b["top_speed_pp_um"], rel=1e-9)
        for bearing, films in a["max_eccentricity"].items():
            assert films["inner"] == pytest.approx(b["max_eccentricity"][bearing]["inner"], rel=1e-9)


@pytest.mark.parametrize("bad, match", [({"duration_s": 0.0}, "duration_s"), ({"top_band": 1.5}, "top_band"),
                                        ({"rtol": float("nan")}, "rtol")])
def test_bad_settings(bad, match):
    with pytest.raises(ValueError, match=match):
        RunUpSettings(**bad)


def test_bad_points(tmp_path):
    with pytest.raises(ValueError, match="clearance multipliers"):
        run_runups(frbenv.load_design(), [(1.0, -1.0)], SETTINGS, out_dir=tmp_path, store=tmp_path / "e.db")
    with pytest.raises(ValueError, match="names"):
        run_runups(frbenv.load_design(), POINTS, SETTINGS, out_dir=tmp_path, store=tmp_path / "e.db",
                   names=["a", "a"])
