"""The tabular fidelity against the measurements it interpolates, and its cost.

For each steady task's table (frbenv/data/tasks) with a grid of 41 per axis: every node not on its
21 x 21 sub-grid (1240 of 1681) is predicted from the sub-grid alone by the tabular interpolation
(frbenv.evaluation.tasks.table) and compared with the node's own measurement, the number a live
evaluation there gives (the table holds the store's records, the points computed live). Reported:
how often the feasibility agrees, the median and 90th percentile of |tabular - measured| (µm), and the
share of nodes within the tabular uncertainty plus the node's own uncertainty, with the interpolation
factor of the module (INTERPOLATION_FACTOR) and with 1 (the plain bilinear error of a quadratic). The
21-per-axis sub-grid has the spacing of the contextual task's 21 x 21 tables, so these shares are
what that task's tabular fidelity can promise between its nodes; the 41 x 41 tables' own spacing is
half of it.

With ``--live N``: N points between the 41 x 41 nodes of Steady2D (seeded), computed live beside the
tabular value. Cost: the tabular fidelity per call (one point, a batch of 10 000) and a vector
environment step on the table.

    python benchmarks/bench_tabular.py [--live 6] [--no-record]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

from _common import record  # noqa: E402


def sub_table(t, step: int, factor: float | None = None):
    """``t`` on every ``step``-th node only (a copy; its interpolation precomputed again)."""
    from frbenv.evaluation.tasks.table import ReferenceTable
    sub = ReferenceTable.__new__(ReferenceTable)
    sub.__dict__.update(t.__dict__)
    sub.axes = tuple(a[::step] for a in t.axes)
    for f in ("amplitude_um", "uncertainty_um", "status"):
        setattr(sub, f, getattr(t, f)[:, ::step, ::step])
    sub._prepare()
    return sub


def held_out_nodes(stem: str, factor: float) -> dict:
    import frbenv.evaluation.tasks.table as tb
    from frbenv.evaluation.tasks.table import DATA_DIR, ReferenceTable
    t = ReferenceTable.load(DATA_DIR / f"{stem}.npz")
    saved = tb.INTERPOLATION_FACTOR
    tb.INTERPOLATION_FACTOR = factor
    try:
        sub = sub_table(t, 2)
        X, Y = np.meshgrid(t.axes[0], t.axes[1], indexing="ij")
        held = np.ones_like(X, bool)
        held[::2, ::2] = False
        a, u, ok = sub.lookup(0, np.column_stack([X[held], Y[held]]))
    finally:
        tb.INTERPOLATION_FACTOR = saved
    true_ok = t.status[0][held] == 0
    both = ok & true_ok
    err = np.abs(a - t.amplitude_um[0][held])[both]
    bound = (u + np.nan_to_num(t.uncertainty_um[0][held]))[both]
    return {"n": int(held.sum()), "feasible_agree": float(np.mean(ok == true_ok)), "median_um": float(np.median(err)),
            "p90_um": float(np.percentile(err, 90)), "within": float(np.mean(err <= bound)),
            "median_bound_um": float(np.median(bound))}


def main() -> None:
    from frbenv.evaluation.tasks import TASKS, Task
    from frbenv.evaluation.tasks.table import INTERPOLATION_FACTOR
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--live", type=int, default=0, help="live points between the nodes of Steady2D (default 0)")
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args()
    stems = sorted({s.file_stem for s in TASKS.values() if s.metric == "steady" and s.table_grid == 41})
    lines = ["Each node of a 41 x 41 table off its 21 x 21 sub-grid predicted from the sub-grid (the contextual "
             "task's spacing) and compared with its own measurement:", "",
             "| table | factor | nodes | feasibility agrees | median abs. error (µm) | 90th pct (µm) | "
             "within u_tab + u_node | median u_tab + u_node (µm) |", "|---|---|---|---|---|---|---|---|"]
    for stem in stems:
        for factor in (1.0, INTERPOLATION_FACTOR):
            r = held_out_nodes(stem, factor)
            lines.append(f"| {stem} | {factor:g} | {r['n']} | {100 * r['feasible_agree']:.1f} % | {r['median_um']:.2f} | "
                         f"{r['p90_um']:.2f} | {100 * r['within']:.1f} % | {r['median_bound_um']:.2f} |")
    task = Task("Steady2D-v0")
    if a.live:
        lines += ["", f"Live points between the 41 x 41 nodes of Steady2D (seeded draws, the tabular fidelity's "
                      f"factor {INTERPOLATION_FACTOR:g}):", "",
                  "| inner | outer | tabular A ± u (µm) | live A ± u (µm) | gap (µm) | within | live cost (s) |",
                  "|---|---|---|---|---|---|---|"]
        rng = np.random.default_rng(2030)
        b = task.bounds
        for _ in range(a.live):
            x = rng.uniform(b[:, 0], b[:, 1])
            tab, live = task.objective(x, "tabular"), task.live(x)
            if not (tab["feasible"] and live["feasible"]):
                lines.append(f"| {x[0]:.4f} | {x[1]:.4f} | feasible {tab['feasible']} | feasible {live['feasible']} | "
                             f"- | {tab['feasible'] == live['feasible']} | {live['cost_s']:.1f} |")
                continue
            gap = abs(tab["amplitude_um"] - live["amplitude_um"])
            ok = gap <= tab["amplitude_uncertainty_um"] + live["amplitude_uncertainty_um"]
            lines.append(f"| {x[0]:.4f} | {x[1]:.4f} | {tab['amplitude_um']:.2f} ± {tab['amplitude_uncertainty_um']:.2f} | "
                         f"{live['amplitude_um']:.2f} ± {live['amplitude_uncertainty_um']:.2f} | {gap:.2f} | {ok} | "
                         f"{live['cost_s']:.1f} |")
    X = np.random.default_rng(0).uniform(task.bounds[:, 0], task.bounds[:, 1], size=(10_000, 2))
    task.objective(X[0], "tabular")
    t0 = time.perf_counter()
    for x in X[:2000]:
        task.objective(x, "tabular")
    one = (time.perf_counter() - t0) / 2000
    t0 = time.perf_counter()
    task.tabular_batch(X, task.contexts[0])
    batch = (time.perf_counter() - t0) / len(X)
    import gymnasium as gym

    import frbenv.envs  # noqa: F401
    venv = gym.make_vec("frbenv/Steady2D-v0", num_envs=64, vectorization_mode="vector_entry_point",
                        autoreset_mode="SameStep")
    venv.reset(seed=0)
    venv.step(venv.action_space.sample())
    t0 = time.perf_counter()
    for _ in range(50):
        venv.step(venv.action_space.sample())
    steps = 50 * 64 / (time.perf_counter() - t0)
    venv.close()
    t0 = time.perf_counter()
    s = 0.0
    for i in range(1_000_000):
        s += i * 0.5
    loop_ns = (time.perf_counter() - t0) * 1e3
    lines += ["", f"Cost: Task.objective(x, 'tabular') {one * 1e6:.0f} µs a call; tabular_batch {batch * 1e6:.2f} µs a "
                  f"point (10 000 points); the vector environment (64 envs, SameStep) {steps:.0f} steps/s. "
                  f"(This machine's speed: a plain Python loop step took {loop_ns:.0f} ns; other jobs ran beside.)"]
    if a.no_record:
        print("\n".join(lines))
    else:
        record("bench_tabular: the tabular fidelity against the measurements, and its cost", lines)


if __name__ == "__main__":
    main()
