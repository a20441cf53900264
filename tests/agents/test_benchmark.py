"""frb benchmark (issue 30, item 3): baselines on the benchmark tasks, their statistics, resuming."""
import json

import numpy as np
import pytest
import scipy.stats

from agents.benchmark import aggregate, run_benchmark, run_method
from frbenv.evaluation.tasks.stats import iqm, performance_profile, probability_of_improvement, stratified_bootstrap_ci


def test_iqm_is_rliables_trimmed_mean():
    for n in (1, 4, 7, 10, 33):
        x = np.random.default_rng(n).normal(size=n)
        assert iqm(x) == pytest.approx(scipy.stats.trim_mean(x, 0.25))
    assert iqm([-100, 1, 1, 1, 1, 1, 1, 100]) == 1.0          # the tails do not move it


def test_bootstrap_interval_and_probability_of_improvement():
    rng = np.random.default_rng(0)
    a = {"t1": rng.normal(1.0, 0.1, 10), "t2": rng.normal(0.5, 0.1, 10)}
    b = {"t1": rng.normal(0.0, 0.1, 10), "t2": rng.normal(-0.5, 0.1, 10)}
    point, lo, hi = stratified_bootstrap_ci(a)
    assert lo < point < hi and hi - lo < 0.5
    p, plo, phi = probability_of_improvement(a, b)
    assert p == 1.0 and plo == 1.0                             # every run of a beats every run of b
    assert probability_of_improvement(b, a)[0] == 0.0
    assert probability_of_improvement(a, a)[0] == pytest.approx(0.5)
    assert list(performance_profile({"t": [0.2, 0.6, 1.0]}, [0.0, 0.5, 0.9])) == pytest.approx([1.0, 2 / 3, 1 / 3])
    with pytest.raises(ValueError, match="different tasks"):
        probability_of_improvement(a, {"t1": [0.0]})


def test_a_search_run_traces_its_incumbent_and_scores_it():
    r = run_method("Steady2DHeavyWheels-v0", "random", 3, budget=6)
    (c,) = r["per_context"]
    assert c["evaluations"] == 6 and len(c["trace_value"]) == 6
    assert all(b >= a for a, b in zip(c["trace_value"], c["trace_value"][1:]))     # best so far
    assert c["value"] == c["trace_value"][-1] and c["regret"] >= 0
    assert c["trace_nominal_cost_s"][-1] == pytest.approx(6 * 1.3)
    again = run_method("Steady2DHeavyWheels-v0", "random", 3, budget=6)
    assert again["per_context"][0]["x"] == c["x"]                                 # seeded
    grid = run_method("Steady2D-v0", "grid", 0, budget=9)["per_context"][0]
    assert grid["x"] == [0.78, 0.84] and grid["regret"] == 0.0                    # the corner optimum is on it


def test_linear_first_measures_the_linear_screens_best_design_first():
    """The paper's method: the first steady evaluation is the linear grid's largest min log dec (on the
    baseline the corner of the largest clearances, the opposite of the steady optimum), charged with
    the 9 x 9 linear screen; its score is no better than random search's here (the proxy misleads)."""
    from frbenv import load_design
    from frbenv.linear import evaluate_point
    (c,) = run_method("Steady2D-v0", "linear-first", 0, budget=1)["per_context"]
    assert c["x"] == [1.65, 1.40]
    assert c["trace_nominal_cost_s"] == pytest.approx([81 * 0.003 + 1.1])
    design = load_design()
    def logdec(i, o):
        return evaluate_point(design, {"inner": i, "outer": o, "inlet_temperature_c": 105.0}, 220_000.0).min_logdec
    best = logdec(1.65, 1.40)
    assert all(best > logdec(i, o) for i, o in ((0.78, 0.84), (1.215, 1.12), (1.65, 0.84), (0.78, 1.40)))
    assert run_method("Steady2D-v0", "linear-first", 5, budget=30)["score"] < 0.9    # BO: 1.000 (bench_tasks)
    with pytest.raises(ValueError, match="needs a steady task"):
        run_method("Linear2D-v0", "linear-first", 0, budget=2)
    with pytest.raises(ValueError, match="at most its 81 screened designs"):
        run_method("Steady2D-v0", "linear-first", 0, budget=82)


def test_the_benchmark_resumes_from_its_runs_file(tmp_path, monkeypatch):
    out = tmp_path / "runs.json"
    row = run_benchmark("Steady2DSAE30-v0", "sobol", seeds=2, budget=4, out=out)
    assert row["seeds"] == 2 and len(json.loads(out.read_text())["runs"]) == 2
    import agents.benchmark as bm
    monkeypatch.setattr(bm, "run_method", lambda *a, **k: (_ for _ in ()).throw(AssertionError("recomputed")))
    assert run_benchmark("Steady2DSAE30-v0", "sobol", seeds=2, budget=4, out=out)["scores"] == row["scores"]
    with pytest.raises(ValueError, match="holds runs of"):
        run_benchmark("Steady2DSAE30-v0", "sobol", seeds=2, budget=5, out=out)
    assert aggregate(json.loads(out.read_text())["runs"])["iqm_score"] == row["iqm_score"]


def test_frb_benchmark_prints_a_row_and_refuses_bad_options(tmp_path, capsys):
    pytest.importorskip("optuna", reason="the TPE method is Optuna's (a [dev] tool, not in a core install)")
    from frbenv.cli import main
    assert main(["benchmark", "Steady2D-v0", "--method", "tpe", "--seeds", "2", "--budget", "3",
                 "--out", str(tmp_path / "r.json"), "--json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["task"] == "frbenv/Steady2D-v0" and row["seeds"] == 2 and len(row["ci95"]) == 2
    assert main(["benchmark", "Steady2D-v0", "--method", "nope"]) == 2
    assert "--method must be one of" in capsys.readouterr().err
    assert main(["benchmark", "Steady2D-v0", "--method", "bo", "--fidelity", "runup"]) == 2
    assert "fidelity must be one of tabular, steady" in capsys.readouterr().err
