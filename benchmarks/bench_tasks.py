"""Baselines on the benchmark tasks (issue 30, item 3): every method on every task, 10 seeds each, and
the results page's table and figures from the saved runs.

Runs ``agents.benchmark.run_benchmark`` for each (task, method) into
``benchmarks/results/tasks/<task>/<method>-<fidelity>.json`` (each seed written as it finishes: a
killed run resumes), then, from those files only:

* the table: per task and method, the IQM of the runs' normalised scores (0 a uniform random design,
  1 the reference optimum) with its stratified-bootstrap 95 % interval, the median regret, the
  evaluations and nominal cost per context;
* the probability of improvement of each method over random search, and of BO over each method,
  over the tasks they share (stratified intervals);
* ``benchmarks/tasks_regret.png``: median normalised score of the incumbent against evaluations and
  against nominal cost, per task; ``benchmarks/tasks_profiles.png``: performance profiles.

    python benchmarks/bench_tasks.py [--tasks ID,ID] [--methods M,M] [--seeds 10] [--policy-steps N]
        [--rescore-live M,M] [--report-only] [--no-record]

``--rescore-live``: the final designs of those methods' tabular runs computed live (``Task.live``),
written beside the runs, and a table of tabular against live scores in the report.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from _common import record  # noqa: E402

ROOT = Path(__file__).resolve().parent
RESULTS = ROOT / "results" / "tasks"
#: the methods of each task (mfbo needs the multi-fidelity task's linear fidelity)
DEFAULT_TASKS = ("frbenv/Linear2D-v0", "frbenv/Linear4DContextual-v0", "frbenv/Steady2D-v0",
                 "frbenv/MultiFidelity2D-v0", "frbenv/Steady2DHeavyWheels-v0", "frbenv/Steady2DSAE30-v0",
                 "frbenv/SteadyContextual-v0")
SEARCHES = ("random", "sobol", "grid", "bo", "tpe", "gp")


def methods_of(task_id: str, wanted) -> list[str]:
    """The methods run on ``task_id``: the searches, mfbo on the multi-fidelity task, linear-first on the
    steady tasks, the policies on the contextual and the tabular tasks."""
    out = list(SEARCHES)
    if "MultiFidelity" in task_id:
        out.append("mfbo")
    if "Steady" in task_id or "MultiFidelity" in task_id:
        out.append("linear-first")        # the paper's method: a steady task's linear screen first
    out += ["ppo", "sac"]
    return [m for m in out if wanted is None or m in wanted]


def runs_file(task_id: str, method: str, fidelity: str) -> Path:
    return RESULTS / task_id.split("/")[-1] / f"{method}-{fidelity}.json"


def run_all(tasks, wanted, seeds, policy_steps=None) -> None:
    from agents.benchmark import run_benchmark
    from frbenv.evaluation.tasks import Task
    for tid in tasks:
        task = Task(tid)
        fid = task.default_fidelity
        for m in methods_of(tid, wanted):
            t0 = time.perf_counter()
            budget = policy_steps if m in ("sac", "ppo") else None
            row = run_benchmark(tid, m, seeds=seeds, fidelity=fid, budget=budget, out=runs_file(tid, m, fid),
                                progress=True)
            print(f"== {tid} {m}: IQM {row['iqm_score']:.3f} [{row['ci95'][0]:.3f}, {row['ci95'][1]:.3f}] "
                  f"({time.perf_counter() - t0:.0f} s)", flush=True)


def live_file(task_id: str, method: str, fidelity: str) -> Path:
    return runs_file(task_id, method, fidelity).with_suffix(".live.json")


def rescore_live(tasks, methods) -> None:
    """Re-score every run's final design live (``Task.live``: the steady metric computed, one call per
    design and context) for the tabular runs of ``methods`` on ``tasks``; each result is written as it
    arrives (``<method>-tabular.live.json``, keyed by seed and context: a killed re-scoring resumes)."""
    from frbenv.evaluation.tasks import Task
    for tid in tasks:
        task = Task(tid)
        if "tabular" not in task.fidelities:
            continue
        for m in methods:
            src = runs_file(tid, m, "tabular")
            if not src.exists():
                continue
            dst = live_file(tid, m, "tabular")
            done = json.loads(dst.read_text()) if dst.exists() else {}
            for r in json.loads(src.read_text())["runs"]:
                for k, c in enumerate(r["per_context"]):
                    key = f"{r['seed']}:{k}"
                    if c["x"] is None or (key in done and done[key].get("x") == c["x"]):
                        continue                   # no design to score, or this design already scored
                    live = task.live(c["x"], c["context"])
                    done[key] = {"x": c["x"], **{k2: live[k2] for k2 in (
                        "value", "uncertainty", "feasible", "amplitude_um", "amplitude_uncertainty_um", "cost_s")
                        if k2 in live}}
                    tmp = dst.with_suffix(".part")
                    tmp.write_text(json.dumps(done, default=float))
                    tmp.replace(dst)               # atomic: a kill leaves the previous file whole
            print(f"re-scored live: {tid} {m} ({len(done)} designs)", flush=True)


def _live_rows(rows) -> list[str]:
    """The table of the final designs re-scored live, beside their tabular scores."""
    from frbenv.evaluation.tasks import Task
    from frbenv.evaluation.tasks.stats import iqm, stratified_bootstrap_ci
    out = []
    for (tid, m), (row, runs) in sorted(rows.items()):
        path = live_file(tid, m, row["fidelity"])
        if row["fidelity"] != "tabular" or not path.exists():
            continue
        live = json.loads(path.read_text())
        task = Task(tid)
        tab_s, live_s, within, n = [], [], 0, 0
        for r in runs:
            t_scores, l_scores, agree = [], [], []
            for k, c in enumerate(r["per_context"]):
                t_scores.append(c["normalised_score"])
                if c["x"] is None:                 # no feasible design found: scored as the runs score it
                    l_scores.append(c["normalised_score"])
                    continue
                got = live.get(f"{r['seed']}:{k}")
                if got is None or got.get("x") != c["x"]:
                    break                          # not (or not this design) re-scored: the run is left out
                value = got["value"] if got["feasible"] else -2.0
                l_scores.append(task.normalised_score(value, c["context"]))
                tab = task.objective(c["x"], "tabular", c["context"])
                agree.append(bool(tab["feasible"] == got["feasible"] and (not got["feasible"] or abs(
                    tab["amplitude_um"] - got["amplitude_um"]) <= tab["amplitude_uncertainty_um"]
                    + got["amplitude_uncertainty_um"])))
            else:
                tab_s.append(float(np.mean(t_scores)))
                live_s.append(float(np.mean(l_scores)))
                n += len(agree)
                within += sum(agree)
        if not live_s:
            continue
        point, lo, hi = stratified_bootstrap_ci({tid: live_s}, iqm)
        out.append(f"| {tid} | {m} | {len(live_s)} | {iqm(tab_s):.3f} | {point:.3f} [{lo:.3f}, {hi:.3f}] | "
                   f"{within} / {n} |")
    if out:
        out = ["", "The final designs re-scored live (`Task.live`, the steady metric computed): IQM normalised "
               "score, tabular as reported above and live with its 95 % interval; designs whose tabular and live "
               "values agree within the two uncertainties (and in feasibility):", "",
               "| task | method | seeds | IQM tabular | IQM live [95 % CI] | agree |", "|---|---|---|---|---|---|"] + out
    return out


def load_rows():
    from agents.benchmark import aggregate
    rows = {}
    for p in sorted(RESULTS.glob("*/*.json")):
        if p.name.endswith(".live.json") or p.name.startswith("rl-"):     # re-scorings; bench_rl_question's routes
            continue
        d = json.loads(p.read_text())
        if d["runs"]:
            rows[(d["task"], d["method"])] = (aggregate(d["runs"]), d["runs"])
    return rows


def _curves(runs, key):
    """Median normalised score of the incumbent after each evaluation (or at each cost), over the runs'
    contexts."""
    from frbenv.evaluation.tasks import Task
    task = Task(runs[0]["task"])
    xs, ys = [], []
    for r in runs:
        for c in r["per_context"]:
            ref = task.reference(c["context"])
            v = np.array([t if np.isfinite(t) else -2.0 for t in c["trace_value"]], dtype=float)
            ys.append((v - ref["random_value"]) / (ref["value"] - ref["random_value"]))
            xs.append(np.asarray(c["trace_steps"] if "trace_steps" in c else np.arange(1, len(v) + 1), dtype=float)
                      if key == "evaluations" else np.asarray(c["trace_nominal_cost_s"], dtype=float))
    n = min(len(y) for y in ys)
    return np.median([x[:n] for x in xs], axis=0), np.median([y[:n] for y in ys], axis=0)


def report(no_record: bool) -> None:
    from frbenv.evaluation.tasks.stats import performance_profile, probability_of_improvement
    rows = load_rows()
    if not rows:
        print("no runs under", RESULTS)
        return
    lines = ["Normalised score of the incumbent (0: a uniform random design on average, 1: the task's reference "
             "optimum; above 1: better than the reference grid's best cell) at the held-out contexts; IQM over "
             "the seeds with its stratified-bootstrap 95 % interval. Budget: evaluations per context for the "
             "searches, training steps (shared by all contexts) for the policies; nominal cost per context (s).",
             "", "| task | method | fidelity | budget | seeds | IQM score [95 % CI] | median regret | nominal cost (s) |",
             "|---|---|---|---|---|---|---|---|"]
    for (tid, m), (row, _) in sorted(rows.items()):
        lo, hi = row["ci95"]
        lines.append(f"| {tid} | {m} | {row['fidelity']} | {row['budget']} | {row['seeds']} | "
                     f"{row['iqm_score']:.3f} [{lo:.3f}, {hi:.3f}] | {row['median_regret']:.4g} | "
                     f"{row['nominal_cost_s_per_context']:.4g} |")
    by_method: dict = {}
    from frbenv.evaluation.tasks import task_spec
    for (tid, m), (row, _) in rows.items():
        if task_spec(tid).table is not None and m != "mfbo":
            continue           # a task on another's table and context (MultiFidelity2D: Steady2D's) counts once
        by_method.setdefault(m, {})[tid] = row["scores"]
    lines += _live_rows(rows)
    lines += ["", "Probability of improvement P(X > Y) over the tasks both ran (Mann-Whitney, 95 % stratified interval; "
              "MultiFidelity2D, on Steady2D's table and context, counted once; grid and linear-first are "
              "deterministic, their seeds one run repeated):", ""]
    for x, y in [(m, "random") for m in by_method if m != "random"] + [("bo", m) for m in by_method if m not in ("bo",)]:
        if x not in by_method or y not in by_method or x == y:
            continue
        common = sorted(set(by_method[x]) & set(by_method[y]))
        if not common:
            continue
        p, lo, hi = probability_of_improvement({t: by_method[x][t] for t in common}, {t: by_method[y][t] for t in common})
        lines.append(f"- P({x} > {y}) = {p:.2f} [{lo:.2f}, {hi:.2f}] on {len(common)} task(s)")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import NullFormatter
        tasks = sorted({t for t, _ in rows})
        colours = {m: f"C{k}" for k, m in enumerate(SEARCHES + ("mfbo", "linear-first", "ppo", "sac"))}
        fig, axes = plt.subplots(2, len(tasks), figsize=(3.2 * len(tasks), 6), squeeze=False)
        for j, tid in enumerate(tasks):
            for m in sorted({m for t, m in rows if t == tid}):
                runs = rows[(tid, m)][1]
                for i, key in enumerate(("evaluations", "cost")):
                    x, y = _curves(runs, key)
                    axes[i, j].plot(x, y, marker="." if m in ("sac", "ppo") else None, label=m,
                                    color=colours.get(m))
            axes[0, j].set_title(tid.split("/")[-1], fontsize=8)
            for ax in axes[:, j]:
                ax.set_xscale("log")
                ax.xaxis.set_minor_formatter(NullFormatter())
            axes[1, j].set_xlabel("nominal cost per context (s)")
            axes[0, j].set_xlabel("evaluations (policies: training steps)")
        axes[0, 0].set_ylabel("median normalised score")
        axes[1, 0].set_ylabel("median normalised score")
        handles = {m: h for ax in axes.ravel() for h, m in zip(*ax.get_legend_handles_labels())}
        fig.legend(list(handles.values()), list(handles), loc="lower center", ncol=len(handles), fontsize=7)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        fig.savefig(ROOT / "tasks_regret.png", dpi=90)
        fig, ax = plt.subplots(figsize=(5, 3.6))
        taus = np.linspace(0, 1.05, 106)
        for m, sc in sorted(by_method.items()):
            ax.plot(taus, performance_profile(sc, taus), label=f"{m} ({len(sc)} tasks)")
        ax.set_xlabel("normalised score τ")
        ax.set_ylabel("fraction of runs with score > τ")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(ROOT / "tasks_profiles.png", dpi=100)
        lines += ["", "Figures: benchmarks/tasks_regret.png (median normalised score against evaluations and "
                  "nominal cost), benchmarks/tasks_profiles.png (performance profiles)."]
    except ImportError:
        pass
    if no_record:
        print("\n".join(lines))
    else:
        record("bench_tasks: baselines on the benchmark tasks", lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default=None, help="comma-separated task ids (default: all)")
    ap.add_argument("--methods", default=None, help="comma-separated methods (default: all of each task)")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--policy-steps", type=int, default=None, help="SAC/PPO training steps (default 20000)")
    ap.add_argument("--rescore-live", default=None, metavar="M,M",
                    help="re-score these methods' final designs live on the tasks (e.g. bo,sac,ppo,linear-first)")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args()
    tasks = DEFAULT_TASKS if a.tasks is None else tuple(t if t.startswith("frbenv/") else f"frbenv/{t}"
                                                        for t in a.tasks.split(","))
    wanted = None if a.methods is None else set(a.methods.split(","))
    if not a.report_only:
        run_all(tasks, wanted, a.seeds, a.policy_steps)
    if a.rescore_live:
        rescore_live(tasks, a.rescore_live.split(","))
    report(a.no_record)


if __name__ == "__main__":
    main()
