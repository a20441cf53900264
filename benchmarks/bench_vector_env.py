"""Vector environments: designs per second, N-env vector env vs N single envs stepped in a loop.

Side by side in one process, for N = 1, 8, 32, 128: ``gym.make_vec("frbenv/ClearanceDesign-v0",
num_envs=N, vectorization_mode="vector_entry_point", fidelity="linear")`` (one
Objective.evaluate_batch per step) against N ``gym.make`` environments stepped one after the other.
Every step is a new random design (each one computed, no cache hits); both reset every environment
after each step, so every step evaluates N designs. designs/s = N × steps / wall time.

    python benchmarks/bench_vector_env.py [--seconds 3] [--no-record]
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import frbenv.envs  # noqa: E402,F401
from _common import git_rev, record  # noqa: E402
from frbenv.linear.batch import default_threads  # noqa: E402

ENV_ID = "frbenv/ClearanceDesign-v0"
#: a three-speed steady sweep: on the baseline's 7 x 7 grid Spearman 0.98 with the default six-speed
#: one's top-speed whirl, 75 % of the cells within 5 %, the same optimum (docs/rl.md), at half the cost
SHORT_SWEEP = (0.55, 0.85, 1.0)


def vector_rate(n: int, seconds: float, seed: int = 0, fidelity: str = "linear", **kw) -> float:
    env = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", fidelity=fidelity, **kw)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        env.step(rng.uniform(-1, 1, size=(n, 2)))
        env.reset()
        steps += 1
    wall = time.perf_counter() - t0
    assert env.objective.stats["computed"] >= n * steps
    env.close()
    return n * steps / wall


def loop_rate(n: int, seconds: float, seed: int = 0, fidelity: str = "linear", **kw) -> float:
    envs = [gym.make(ENV_ID, fidelity=fidelity, **kw) for _ in range(n)]
    rng = np.random.default_rng(seed)
    for i, e in enumerate(envs):
        e.reset(seed=seed + i)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for e, a in zip(envs, rng.uniform(-1, 1, size=(n, 2))):
            e.step(a)
            e.reset()
        steps += 1
    wall = time.perf_counter() - t0
    for e in envs:
        e.close()
    return n * steps / wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0, help="wall time per configuration, s")
    ap.add_argument("--no-record", action="store_true", help="print only, do not append to RESULTS.md")
    args = ap.parse_args()
    vector_rate(1, 0.2)                       # warm-up: kernels, imports
    lines = ["| N | vector env (designs/s) | N single envs in a loop (designs/s) | ratio |", "|---|---|---|---|"]
    for n in (1, 8, 32, 128):
        v = vector_rate(n, args.seconds)
        s = loop_rate(n, args.seconds)
        lines.append(f"| {n} | {v:.0f} | {s:.0f} | {v / s:.2f} |")
        print(lines[-1], flush=True)
    lines += ["", "| N | steady fidelity, vector env (designs/s) | N single envs in a loop (designs/s) | ratio |",
              "|---|---|---|---|"]
    for n, sweep in ((2, None), (4, None), (4, SHORT_SWEEP)):
        kw = {} if sweep is None else {"steady": {"fractions": list(sweep)}}
        v = vector_rate(n, 4 * args.seconds, fidelity="steady", **kw)
        s = loop_rate(n, 4 * args.seconds, fidelity="steady", **kw)
        what = f"{n}" if sweep is None else f"{n}, sweep {', '.join(f'{f:g}' for f in sweep)}"
        lines.append(f"| {what} | {v:.2f} | {s:.2f} | {v / s:.2f} |")
        print(lines[-1], flush=True)
    lines += ["", f"git {git_rev()}; baseline design, one BLAS thread per analysis, one process; the vector env "
              "evaluates a step's N designs in one Objective.evaluate_batch: linear points on threads "
              "(frbenv.linear.batch), steady points one design per thread (frbenv.evaluation.batch.nonlinear_points); "
              f"threads: {default_threads()} (NUMBA_NUM_THREADS or the cores). Steady: the default sweep "
              "(6 speeds to the top) or the three-speed sweep, every step a new random design and context."]
    if args.no_record:
        print("\n".join(lines))
    else:
        record("Vector environments: linear and steady designs per second", lines)


if __name__ == "__main__":
    main()
