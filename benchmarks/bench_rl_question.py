"""The RL question of issue 30, item 5, answered with numbers on a benchmark task (default
frbenv/SteadyContextual-v0): with budget no longer the excuse (the tabular fidelity: microseconds a
step),

* how many steady evaluations (training steps) SAC or PPO needs to match per-context BO at the task's
  held-out contexts;
* at how many contexts the policy breaks even in total cost;
* whether pre-training on the linear screen helps or hurts.

Per-context BO: frbenv's BO (agents.benchmark, method ``bo``), 30 evaluations at each held-out context,
its runs read from bench_tasks' runs file (``benchmarks/results/tasks/<task>/bo-tabular.json``; run
here if missing). Its target: the IQM over the seeds of the mean normalised score after 30 evaluations.
Policies: SAC and PPO trained on the tabular task environment (training contexts only) for up to
``--steps``, from scratch (the runs of ``frb benchmark --method sac|ppo``, shared with bench_tasks) and
after ``--pretrain`` steps on the linear screen (the linear design
environment of the same rotor, design space and context ranges), scored at the held-out contexts at
12 checkpoints. Steps to match: the first checkpoint whose IQM reaches BO's. Break-even: a policy
pays its training once and one evaluation per new context; BO pays 30 per context; so it breaks even
at N = steps / 29 contexts (nominal costs, equal per steady evaluation).

    python benchmarks/bench_rl_question.py [--task SteadyContextual-v0] [--seeds 10] [--steps 20000]
        [--pretrain 5000] [--bo-seeds 10] [--results DIR] [--no-record]
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from _common import record  # noqa: E402

ROOT = Path(__file__).resolve().parent
RESULTS = ROOT / "results" / "tasks"          # --results changes it
BO_BUDGET = 30


def _normalised(task, ctx, values) -> np.ndarray:
    ref = task.reference(ctx)
    v = np.asarray(values, dtype=float)
    return (v - ref["random_value"]) / (ref["value"] - ref["random_value"])


def bo_curve(task, seeds: int):
    """IQM over the seeds of BO's mean normalised score after each evaluation (the held-out contexts)."""
    from agents.benchmark import run_benchmark
    from frbenv.evaluation.tasks.stats import iqm
    path = RESULTS / task.spec.file_stem / "bo-tabular.json"
    run_benchmark(task.id, "bo", seeds=seeds, budget=BO_BUDGET, fidelity="tabular", out=path, progress=True)
    runs = json.loads(path.read_text())["runs"][:seeds]
    per_run = np.array([np.mean([_normalised(task, c["context"], c["trace_value"]) for c in r["per_context"]], axis=0)
                        for r in runs])
    return np.array([iqm(per_run[:, n]) for n in range(per_run.shape[1])])


def policy_runs(task, method: str, seeds: int, steps: int, pretrain: int) -> list[dict]:
    """Seeds of one route (resumable: each seed written to its runs file as it finishes). From scratch:
    the runs of ``frb benchmark --method sac|ppo`` (bench_tasks' runs file, shared)."""
    from agents.benchmark_rl import run_policy
    if not pretrain:
        from agents.benchmark import run_benchmark
        path = RESULTS / task.spec.file_stem / f"{method}-tabular.json"
        run_benchmark(task.id, method, seeds=seeds, budget=steps, fidelity="tabular", out=path, progress=True)
        return json.loads(path.read_text())["runs"][:seeds]
    route = f"pretrained{pretrain}"
    path = RESULTS / task.spec.file_stem / f"rl-{method}-{route}-{steps}.json"
    done = json.loads(path.read_text())["runs"] if path.exists() else []
    for seed in range(len(done), seeds):
        rows = run_policy(task, method, seed, steps, "tabular", task.heldout_contexts, pretrain_linear_steps=pretrain)
        done.append({"seed": seed, "per_context": rows})
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"task": task.id, "method": method, "route": route, "steps": steps, "runs": done},
                                   default=float))
        print(f"{task.id} {method} {route} seed {seed}: final mean score "
              f"{np.mean([r['normalised_score'] for r in rows]):.3f}", flush=True)
    return done[:seeds]


def policy_curve(task, runs) -> tuple[np.ndarray, np.ndarray]:
    """(checkpoint steps, IQM over the seeds of the mean normalised score there)."""
    from frbenv.evaluation.tasks.stats import iqm
    steps = np.asarray(runs[0]["per_context"][0]["trace_steps"])
    per_run = np.array([np.mean([_normalised(task, c["context"], c["trace_value"]) for c in r["per_context"]], axis=0)
                        for r in runs])
    return steps, np.array([iqm(per_run[:, k]) for k in range(per_run.shape[1])])


def main() -> None:
    from frbenv.evaluation.tasks import Task
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="SteadyContextual-v0")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--pretrain", type=int, default=5_000, help="linear pre-training steps (0: no such route)")
    ap.add_argument("--methods", default="sac,ppo")
    ap.add_argument("--bo-seeds", type=int, default=10)
    ap.add_argument("--results", default=None, help="runs directory (default benchmarks/results/tasks)")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args()
    global RESULTS
    if a.results:
        RESULTS = Path(a.results)
    task = Task(a.task)
    bo = bo_curve(task, a.bo_seeds)
    target = float(bo[-1])
    lines = [f"{task.id}, held-out contexts ({len(task.heldout_contexts)}), tabular fidelity, nominal cost "
             f"{task.nominal_cost_s('steady'):g} s per steady evaluation. Per-context BO ({BO_BUDGET} evaluations per "
             f"context, {a.bo_seeds} seeds): IQM normalised score {target:.3f} (after 5, 10, 20: "
             f"{bo[4]:.3f}, {bo[9]:.3f}, {bo[19]:.3f}).", "",
             "| policy | route | seeds | IQM score at 1k / 3k / 10k / end steps | steps to match BO | "
             "break-even contexts | steps to match BO after 10 | break-even contexts |",
             "|---|---|---|---|---|---|---|---|"]
    target10 = float(bo[9])
    for method in a.methods.split(","):
        for pre in ([0, a.pretrain] if a.pretrain else [0]):
            runs = policy_runs(task, method, a.seeds, a.steps, pre)
            steps, curve = policy_curve(task, runs)

            def at(n):
                if n > steps[-1]:
                    return "-"
                k = int(np.searchsorted(steps, n))
                return f"{curve[min(k, len(curve) - 1)]:.3f}"
            route = f"linear pre-training {pre} steps" if pre else "tabular from scratch"
            cells = []
            for tgt, budget in ((target, BO_BUDGET), (target10, 10)):
                hit = np.flatnonzero(curve >= tgt)
                match = int(steps[hit[0]]) if hit.size else None
                be = "-" if match is None else \
                    f"{(match + pre * 0.003 / task.nominal_cost_s('steady')) / (budget - 1):.0f}"
                cells += [f"{'not within ' + str(a.steps) if match is None else match}", be]
            lines.append(f"| {method} | {route} | {len(runs)} | {at(1000)} / {at(3000)} / {at(10_000)} / {curve[-1]:.3f} | "
                         + " | ".join(cells) + " |")
    lines += ["", "Steps to match: the first of 12 geometric checkpoints (100 … end) whose IQM over the seeds "
              "reaches BO's (after its 30 evaluations per context, or after its first 10: "
              f"{target10:.3f}); break-even: the number of new contexts at which training once (plus the "
              "pre-training's linear evaluations at 3 ms) costs what 29 (or 9) more evaluations per context cost BO."]
    if a.no_record:
        print("\n".join(lines))
    else:
        record(f"bench_rl_question: RL against per-context BO on {task.id}", lines)


if __name__ == "__main__":
    main()
