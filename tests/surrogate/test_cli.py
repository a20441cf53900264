"""`frb optimize` and `frb surrogate` on the baseline's linear screen (a few ms per point), with a
real SQLite store; kill-and-resume with a real subprocess and SIGKILL."""
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import frbenv
from frbenv.cli import main
from frbenv.infra.store import EvaluationStore
from surrogate.problems import LinearProblem

CAMPAIGN = f"optimize-bo-s0-{frbenv.load_design().hash[:12]}"   # the default: method, seed, design hash

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")

SPEED = "60000"   # the baseline has a stable region at 60 krpm (none at its 220 krpm top speed)


def _run(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def problem():
    return LinearProblem.make(None, ("inner", "outer"), None, float(SPEED))


def test_optimize_bo_finds_the_stable_region(tmp_path, capsys, problem):
    """15 evaluations at 60 krpm: a stable design (min log dec > 0.17) within 0.005 of the 9 × 9
    dense-grid optimum (0.177 at inner 1.48, outer 0.84: on the outer-clearance edge); every
    evaluation is in the store, the outputs are written."""
    db = tmp_path / "runs.db"
    s = _run(capsys, "optimize", "--method", "bo", "--budget", "15", "--speed-rpm", SPEED, "--store", str(db),
             "--out", str(tmp_path / "out"), "--reference-grid", "9", "--json", "--quiet")
    assert s["evaluations"] == 15 and s["method"] == "bo" and s["wall_s"] > 0
    assert s["best"]["value"] > 0.17 and s["regret"] < 0.005
    assert s["reference"]["location"] == "edge" and s["reference"]["best"]["outer"] == pytest.approx(0.84)
    assert set(s["best"]) >= {"inner", "outer", "value", "power_loss_w"}
    # the stored value is the physics, recomputed here
    direct = problem([s["best"]["inner"], s["best"]["outer"]])["min_logdec"]
    assert s["best"]["value"] == pytest.approx(direct, abs=1e-9)
    with EvaluationStore(db) as st:
        assert st.count(campaign=CAMPAIGN) == 15
        grid = [c.name for c in st.campaigns() if c.name.startswith("reference-grid-9-inner-outer-60000-")]
        assert len(grid) == 1 and problem.design.hash[:12] in grid[0]      # one grid, named by its design
        assert st.count(campaign=grid[0]) == 81
        n_linear = st.count(fidelity="linear")   # BO and grid share some points (corners)
    assert 81 < n_linear <= 96
    for f in ("convergence.png", "map.png", "summary.json", "evaluations.csv"):
        assert (tmp_path / "out" / f).stat().st_size > 0
    assert len((tmp_path / "out" / "evaluations.csv").read_text().splitlines()) == 16
    # an existing campaign needs --resume
    assert main(["optimize", "--budget", "15", "--speed-rpm", SPEED, "--store", str(db), "--out",
                 str(tmp_path / "out"), "--reference-grid", "0", "--quiet"]) == 2
    assert "--resume" in capsys.readouterr().err

    # frb surrogate fit on the store's distinct evaluations, then check
    model = tmp_path / "gp.joblib"
    fit = _run(capsys, "surrogate", "fit", str(db), "--speeds", SPEED, "--out", str(model), "--cv", "3", "--json")
    assert fit["inputs"] == ["inner", "outer"] and fit["n_samples"] == n_linear
    assert fit["cross_validation"]["r2"] > 0.99
    chk = _run(capsys, "surrogate", "check", str(model), "--cv", "3", "--out", str(tmp_path / "chk"), "--json")
    assert chk["rmse"] < 0.01 and (tmp_path / "chk" / "parity.png").stat().st_size > 0


def test_optimize_robust_corners_are_checked(tmp_path, capsys, problem):
    """Robust design with ±0.05 tolerances: the four corners (MM = both at −t, MX = inner −t and
    outer +t, ...) and the centre are evaluated; their values equal direct evaluations, the reported
    worst case is their minimum and the design's box lies inside the bounds."""
    s = _run(capsys, "optimize", "--method", "robust", "--budget", "12", "--speed-rpm", SPEED, "--tolerance",
             "0.05", "--store", str(tmp_path / "r.db"), "--out", str(tmp_path / "o"), "--reference-grid", "0",
             "--json", "--quiet")
    r = s["robust"]
    c = r["corners"]
    x = r["x"]
    assert c["MX"]["inner"] == pytest.approx(x["inner"] - 0.05) and c["MX"]["outer"] == pytest.approx(x["outer"] + 0.05)
    assert c["XM"]["inner"] == pytest.approx(x["inner"] + 0.05) and c["XM"]["outer"] == pytest.approx(x["outer"] - 0.05)
    for k in ("MM", "MX", "XM", "XX", "centre"):
        assert r["measured"][k] == pytest.approx(problem([c[k]["inner"], c[k]["outer"]])["min_logdec"], abs=1e-9)
    assert r["measured_worst_case"] == min(r["measured"].values()) == s["best"]["value"]
    assert c["MM"]["outer"] >= 0.84 - 1e-12 and c["XX"]["inner"] <= 1.65 + 1e-12
    assert r["measured_worst_case"] > 0.1      # a tolerance-checked stable design
    assert s["evaluations"] == 12


def test_optimize_constrained_and_pareto(tmp_path, capsys):
    """Power budget 30 W at 60 krpm (the nominal design loses 36 W): the best design respects it;
    the Pareto mode returns a mutually non-dominated front (max log dec, min power)."""
    db = str(tmp_path / "c.db")
    s = _run(capsys, "optimize", "--method", "constrained", "--budget", "12", "--speed-rpm", SPEED,
             "--power-budget", "30", "--store", db, "--out", str(tmp_path / "c"), "--reference-grid", "0",
             "--json", "--quiet")
    assert s["feasible"] and s["best"]["power_loss_w"] <= 30.0 and s["evaluations"] == 12
    p = _run(capsys, "optimize", "--method", "pareto", "--budget", "10", "--speed-rpm", SPEED, "--store", db,
             "--out", str(tmp_path / "p"), "--reference-grid", "0", "--json", "--quiet")
    front = p["pareto_front"]
    for a in front:
        assert not any(b["min_logdec"] >= a["min_logdec"] and b["power_loss_w"] <= a["power_loss_w"]
                       and (b["min_logdec"], b["power_loss_w"]) != (a["min_logdec"], a["power_loss_w"])
                       for b in front)
    assert (tmp_path / "p" / "pareto.png").stat().st_size > 0


def test_optimize_multifidelity_short_runups(tmp_path, capsys):
    """Linear BO (8 points), 3 short run-ups (0.02 s) of top and contrasting candidates, co-kriging,
    a checking run-up at the recommendation: rank correlation and ρ reported, overlay plotted."""
    s = _run(capsys, "optimize", "--method", "multifidelity", "--budget", "8", "--speed-rpm", SPEED, "--runups",
             "3", "--runup-duration", "0.02", "--store", str(tmp_path / "m.db"), "--out", str(tmp_path / "m"),
             "--reference-grid", "0", "--json", "--quiet")
    m = s["multifidelity"]
    roles = [r["role"] for r in m["runups"]]
    assert roles == ["top", "top", "contrast", "recommended"]
    assert all(r["amplitude_pp_m"] > 0 for r in m["runups"] if not r["contact"])
    assert np.isfinite(m["spearman_logdec_vs_amplitude"]) and np.isfinite(m["rho"])
    assert (tmp_path / "m" / "runups.png").stat().st_size > 0
    with EvaluationStore(tmp_path / "m.db") as st:
        # the recommendation may coincide with a candidate: its run-up is then reused, not repeated
        assert st.count(fidelity="nonlinear") == len({(r["inner"], r["outer"]) for r in m["runups"]})


def _count(db, campaign):
    try:
        with EvaluationStore(db) as st:
            return st.count(campaign=campaign) if st.campaign(campaign) is not None else 0
    except Exception:   # the file is being created
        return 0


def test_kill_and_resume_with_a_real_subprocess(tmp_path):
    """`frb optimize --store file.db` SIGKILLed after ≥ 5 stored evaluations, then `--resume`: every
    evaluation stored before the kill is still there, unchanged and in order, and the campaign
    ends with exactly the budget."""
    db = tmp_path / "runs.db"
    argv = [sys.executable, "-m", "frbenv.cli", "optimize", "--method", "bo", "--budget", "16", "--speed-rpm", SPEED,
            "--store", str(db), "--out", str(tmp_path / "o"), "--reference-grid", "0", "--quiet"]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    try:
        while _count(db, CAMPAIGN) < 5:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() - t0 < 120
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    with EvaluationStore(db) as st:
        before = [(r.key, r.metrics) for r in st.records(campaign=CAMPAIGN)]
    assert 5 <= len(before) < 16
    done = subprocess.run(argv + ["--resume", "--json"], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    s = json.loads(done.stdout)
    assert s["evaluations"] == 16 and s["resumed_from"] == len(before)
    with EvaluationStore(db) as st:
        after = [(r.key, r.metrics) for r in st.records(campaign=CAMPAIGN)]
    assert len(after) == 16 and after[:len(before)] == before
    assert len({k for k, _ in after}) == 16


def test_optimize_with_worker_processes(tmp_path, capsys, problem):
    """--workers 2: batch proposals (constant liar) evaluated in two processes, each stored as it
    completes; 9 distinct evaluations whose stored values are the physics."""
    db = tmp_path / "w.db"
    s = _run(capsys, "optimize", "--budget", "9", "--workers", "2", "--speed-rpm", SPEED, "--store", str(db),
             "--out", str(tmp_path / "w"), "--reference-grid", "0", "--json", "--quiet")
    assert s["evaluations"] == 9
    with EvaluationStore(db) as st:
        recs = st.records(campaign=CAMPAIGN)
    assert len({r.key for r in recs}) == 9
    r = recs[-1]
    assert r.metrics["min_logdec"] == pytest.approx(problem([r.design["inner"], r.design["outer"]])["min_logdec"],
                                                    abs=1e-9)
    assert os.getpid() not in {r.pid for r in recs}   # computed in the worker processes (pid stored)


def test_optimize_on_a_dask_local_cluster(tmp_path, capsys, problem):
    """--dask local: batches evaluated on a LocalCluster on loopback, stored by the client as they
    complete; the stored values are the physics and were computed in the Dask worker processes."""
    pytest.importorskip("distributed")
    db = tmp_path / "d.db"
    s = _run(capsys, "optimize", "--budget", "6", "--workers", "2", "--dask", "local", "--speed-rpm", SPEED,
             "--store", str(db), "--out", str(tmp_path / "d"), "--reference-grid", "0", "--json", "--quiet")
    assert s["evaluations"] == 6
    with EvaluationStore(db) as st:
        recs = st.records(campaign=CAMPAIGN)
    assert len({r.key for r in recs}) == 6 and os.getpid() not in {r.pid for r in recs}
    r = recs[-1]
    assert r.metrics["min_logdec"] == pytest.approx(problem([r.design["inner"], r.design["outer"]])["min_logdec"],
                                                    abs=1e-9)


def test_bo_through_the_design_environment(problem):
    """BO ask/tell on frbenv/ClearanceDesign-v0 (action box [−1, 1]², nominal context at 60 krpm):
    the reward of each step is the linear objective of the mapped design, and 12 steps find the
    stable region (reward > 0.15)."""
    from frbenv.envs import make_env
    from surrogate import BayesianOptimizer

    env = make_env(context={"inlet_temperature_c": 105.0, "speed_rpm": float(SPEED), "unbalance_scale": 1.0})
    opt = BayesianOptimizer([(-1.0, 1.0), (-1.0, 1.0)], seed=0, budget=12)
    env.reset(seed=0)
    while not opt.done:
        a = opt.ask()
        env.reset()
        _, reward, terminated, _, _ = env.step(a.astype(np.float32))
        assert terminated
        opt.tell(a, reward)
    a = np.array(opt.best.x, dtype=np.float32).astype(float)
    x = [0.78 + (a[0] + 1) / 2 * (1.65 - 0.78), 0.84 + (a[1] + 1) / 2 * (1.40 - 0.84)]
    assert opt.best.y > 0.15
    assert opt.best.y == pytest.approx(problem(x)["min_logdec"], abs=1e-6)
    env.close()


def test_surrogate_fit_on_maps_at_two_speeds(tmp_path, capsys):
    """frb surrogate fit on two 6 × 6 log-dec maps (60 and 120 krpm) makes speed a third input and
    predicts a 90-krpm map it never saw to an RMSE below 0.1 (measured 0.07; the two maps differ by more
    than 1 on average, so a speed-blind model is off by ~0.5); a map over (inner, inner_length) keeps
    those axes as inputs."""
    from frbenv.model.design import load_design
    from frbenv.linear import logdec_map
    from surrogate import load

    d = load_design()
    inner, outer = np.linspace(0.78, 1.65, 6), np.linspace(0.84, 1.40, 6)
    paths = []
    for rpm in (60_000.0, 120_000.0):
        logdec_map(d, inner=inner, outer=outer, speed_rpm=rpm).save(tmp_path / f"m{rpm:.0f}.npz")
        paths.append(str(tmp_path / f"m{rpm:.0f}.npz"))
    fit = _run(capsys, "surrogate", "fit", *paths, "--out", str(tmp_path / "gp.joblib"), "--cv", "3", "--json")
    assert fit["inputs"] == ["inner", "outer", "speed_rpm"] and fit["n_samples"] == 72
    gp = load(tmp_path / "gp.joblib")
    mid = logdec_map(d, inner=inner[1::2], outer=outer[1::2], speed_rpm=90_000.0)
    gi, go = np.meshgrid(mid.inner, mid.outer, indexing="ij")
    pred = gp.predict(np.column_stack([gi.ravel(), go.ravel(), np.full(gi.size, 90_000.0)]))
    z60, z120 = (np.load(p)["min_logdec"] for p in paths)
    assert np.mean(np.abs(z120 - z60)) > 1.0
    assert np.sqrt(np.mean((pred - mid.min_logdec.ravel()) ** 2)) < 0.1
    other = logdec_map(d, x_name="inner", y_name="inner_length", x=inner, y=np.linspace(0.8, 1.2, 4),
                       speed_rpm=60_000.0)
    other.save(tmp_path / "o.npz")
    fit = _run(capsys, "surrogate", "fit", str(tmp_path / "o.npz"), "--out", str(tmp_path / "o.joblib"), "--cv", "0",
               "--json")
    assert fit["inputs"] == ["inner", "inner_length"] and fit["n_samples"] == 24
