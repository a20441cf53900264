"""`frb demo --quick` end to end: every promised file, consistent numbers, and a re-run that reads
everything back from the evaluation store instead of recomputing it."""
import json
import subprocess
import sys

import numpy as np
import pytest

from frbenv.infra.store import EvaluationStore

PROMISED = ["report.md", "report.html", "summary.json", "evaluations.db", "logdec_map.npz", "logdec_map.csv",
            "fig3_logdec_map.png", "logdec_families.png", "search_convergence.png", "search_points.png",
            "fig4_displacement_overlay.png", "nonlinear_map.png", "nonlinear_map.npz", "bifurcation.png",
            "bifurcation.json"]
CORNER_FILES = ["waterfall_map.png", "waterfall_3d.png", "displacement_vs_speed.png", "orbits.png", "regimes.json"]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    proc = subprocess.run([sys.executable, "-m", "frbenv.cli", "demo", "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return out, proc


def test_demo_writes_every_promised_file(demo):
    out, proc = demo
    for name in PROMISED:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    for corner in ("MM", "MX", "XM", "XX"):
        for name in CORNER_FILES:
            assert (out / "corners" / corner / name).is_file(), (corner, name)
    for png in out.rglob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    html = (out / "report.html").read_text()
    summary = json.loads((out / "summary.json").read_text())
    # self-contained: every figure of the summary is embedded, none is linked
    assert html.count("data:image/png;base64,") == len(summary["figures"]) >= 11
    assert 'src="' not in html and "src='data:" in html
    assert "report.html" in proc.stdout


def test_demo_numbers_are_consistent(demo):
    out, _ = demo
    s = json.loads((out / "summary.json").read_text())
    z = np.load(out / "logdec_map.npz")["min_logdec"]
    assert z.shape == (9, 9)
    assert s["map"]["best"]["value"] == pytest.approx(z.max())
    # 10 Bayesian evaluations get within 0.05 of the 81-point grid optimum (map spread ≈ 1.1; the optimum is
    # the large-clearance corner) and cannot beat the true optimum by more than the grid's coarseness
    assert s["search"]["evaluations"] == 10
    assert z.max() - 0.05 <= s["search"]["best"]["value"] <= z.max() + 0.05
    assert len(s["runups"]) == 6
    dl = [r["min_logdec"] for r in s["runups"]]
    assert dl == sorted(dl) and dl[0] == pytest.approx(z.min()) and dl[-1] == pytest.approx(z.max())
    rc = s["rank_correlation"]
    assert np.isfinite(rc["spearman_logdec_vs_top_speed_amplitude"])
    # the linear ranking predicts when the nonlinear whirl sets in: less unstable points whirl later
    assert rc["spearman_logdec_vs_half_max_speed"] >= 0.8
    onsets = [r["half_max_speed_rpm"] for r in s["runups"]]
    assert onsets[-1] > onsets[0]
    c = {k["corner"]: k for k in s["corners"]}
    tol = s["robust"]["tolerance"]
    centre = s["robust"]["centre"]
    assert c["MX"]["inner"] == pytest.approx(centre["inner"] - tol)
    assert c["MX"]["outer"] == pytest.approx(centre["outer"] + tol)
    assert c["XM"]["inner"] == pytest.approx(centre["inner"] + tol)
    assert s["robust"]["worst_corner_min_logdec"] == pytest.approx(min(k["min_logdec"] for k in c.values()))
    # step 5: the nonlinear map beside the linear one, and the robust design's bifurcation diagram
    lm = s["landscape"]["nonlinear_map"]
    zn = np.load(out / "nonlinear_map.npz")["top_pp_um"]
    assert lm["grid"] == [3, 3] and zn.shape == (3, 3)
    assert lm["best_nonlinear"]["top_pp_um"] == pytest.approx(np.min(zn[np.isfinite(zn)]))
    assert -1.0 <= lm["spearman_logdec_vs_top_pp"] <= 1.0
    hopf = s["landscape"]["bifurcation"]["hopf"]
    assert hopf and 20_000 < hopf[0]["speed_rpm"] < 150_000
    for r in s["runups"] + s["corners"]:
        assert r["contact"] is None or r["top_speed_pp_um"] == float("inf")
        assert 0.0 < r["max_pp_um"] < 1e4


def test_demo_rerun_reads_back_from_the_store(demo):
    out, _ = demo
    with EvaluationStore(out / "evaluations.db") as store:
        before = store.count()
        runups = store.count("runup")
    assert runups == 10 and before > 20
    proc = subprocess.run([sys.executable, "-m", "frbenv.cli", "demo", "--quick", "--quiet", "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    with EvaluationStore(out / "evaluations.db") as store:
        assert store.count() == before
