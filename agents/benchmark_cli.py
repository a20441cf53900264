"""``frb benchmark TASK --method M --seeds 10 [--fidelity tabular|live]``: one row of the benchmark
tasks' results table (agents.benchmark), registered with ``frb train`` and ``frb evaluate`` by
agents.cli."""
from __future__ import annotations

import argparse

__all__ = ["cmd_benchmark", "register"]


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def cmd_benchmark(args) -> int:
    """Run ``--seeds`` seeds of one method on one task, write the runs, print the row."""
    from pathlib import Path

    from frbenv.evaluation.tasks import Task
    from frbenv.infra.jsonout import emit

    from .benchmark import METHODS, run_benchmark
    if args.method not in METHODS:
        raise ValueError(f"--method must be one of {', '.join(METHODS)}, got {args.method!r}")
    if args.method in ("sac", "ppo"):
        from .cli import require_rl
        require_rl("frb benchmark --method " + args.method)
    task = Task(args.task)                   # an unknown task: the error names the tasks
    fid = task.resolve_fidelity(args.fidelity)
    out = Path(args.out) if args.out else Path("frb-out") / "benchmark" / task.spec.file_stem / f"{args.method}-{fid}.json"
    row = run_benchmark(task.id, args.method, seeds=args.seeds, budget=args.budget, fidelity=fid,
                        contexts=args.contexts, out=out, progress=not args.quiet and not args.json)
    row["runs_file"] = str(out)
    if args.json:
        emit(row)
        return 0
    lo, hi = row["ci95"]
    unit = "training steps" if args.method in ("sac", "ppo") else "evaluations per context"
    print(f"{row['task']} {row['method']} ({row['fidelity']}, {row['budget']} {unit}, {row['seeds']} seeds, "
          f"{args.contexts} contexts)")
    print(f"normalised score (0 random, 1 reference optimum): IQM {row['iqm_score']:.3f}, 95 % interval "
          f"[{lo:.3f}, {hi:.3f}] (stratified bootstrap over the seeds)")
    print(f"median regret {row['median_regret']:.4g}; nominal cost {row['nominal_cost_s_per_context']:.4g} s per "
          f"context; wall {row['wall_s_per_run']:.1f} s per run; runs in {out}")
    return 0


def register(subparsers) -> None:
    """Add ``frb benchmark`` to the ``frb`` parser."""
    p = subparsers.add_parser(
        "benchmark", help="a baseline on a benchmark task, over seeds (one row of docs/tasks.md)",
        description=("Run a search or policy baseline on a benchmark task (frbenv.evaluation.tasks: "
                     "frbenv/Steady2D-v0, frbenv/SteadyContextual-v0, ...) at its held-out contexts, over "
                     "--seeds seeds, and print the interquartile mean of the normalised score (0 a uniform "
                     "random design, 1 the reference optimum) with its stratified-bootstrap 95 % interval. "
                     "Each finished seed is written to --out at once: a killed run resumes."))
    p.add_argument("task", help="task id, e.g. frbenv/Steady2D-v0 (the frbenv/ prefix may be left out)")
    p.add_argument("--method", required=True,
                   help="random, sobol, grid, bo, mfbo (tasks with a linear fidelity), tpe, gp (Optuna), "
                        "linear-first (the paper's method: the linear screen's 9 x 9 map, then the designs by "
                        "decreasing log dec; steady tasks), sac, ppo (trained on the tabular fidelity; the [rl] extra)")
    p.add_argument("--seeds", type=_positive_int, default=10, help="seeds 0..N-1 (default 10)")
    p.add_argument("--fidelity", default=None,
                   help="tabular (the steady tasks' default: the shipped table), live (the task's metric "
                        "computed, 1-3 s a steady evaluation), or a fidelity of the task (steady, linear)")
    p.add_argument("--budget", type=_positive_int, default=None,
                   help="evaluations per context (default 30 in 2-D, 60 in 4-D) or a policy's training steps "
                        "(default 20000)")
    p.add_argument("--contexts", choices=("heldout", "train"), default="heldout",
                   help="the task's fixed held-out contexts (default) or its training contexts")
    p.add_argument("--out", default=None, metavar="RUNS.json",
                   help="runs file (default frb-out/benchmark/<task>/<method>-<fidelity>.json)")
    p.add_argument("--json", action="store_true", help="print the row as JSON")
    p.add_argument("--quiet", action="store_true", help="no line per seed")
    p.set_defaults(func=cmd_benchmark)
