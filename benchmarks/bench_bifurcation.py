"""Limit cycles at constant speed: wall time per orbit, cold and warm-started, beside a run-up.

    python benchmarks/bench_bifurcation.py

Baseline design. The branch is followed up from 60 krpm in 20 krpm steps (each orbit warm-started
from the previous one); 220 krpm is timed warm (from the 200 krpm orbit) and cold (equilibrium +
kick, 40 settling periods); side by side with the 2 s run-up 10 → 220 krpm. One BLAS thread.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

import frbenv  # noqa: E402
from frbenv.bifurcation import hopf_points, limit_cycle  # noqa: E402
from frbenv.model.errors import ConvergenceError  # noqa: E402
from frbenv.runup import simulate  # noqa: E402


def _line(lc, how):
    mu = np.abs(np.array(lc.floquet_multipliers))
    return (f"| {lc.speed_rpm / 1e3:.0f} | {how} | {lc.wall_s:.2f} | {lc.iterations} | {lc.residual:.1e} | "
            f"{lc.frequency_hz:.1f} | {lc.peak_to_peak_m('compressor_nose') * 1e6:.1f} | "
            f"{'stable' if lc.stable else 'unstable'} | {', '.join(f'{m:.3f}' for m in mu[:3])} |")


def main() -> None:
    d = frbenv.load_design()
    limit_cycle(d, 60_000)                     # compile and warm the caches
    lines = ["| krpm | start | wall s | Newton it. | residual | f Hz | p-p nose µm | verdict | largest abs(μ) |",
             "|---|---|---|---|---|---|---|---|---|"]
    prev = limit_cycle(d, 60_000)
    lines.append(_line(prev, "cold"))
    for s in range(80_000, 220_001, 20_000):
        try:
            lc = limit_cycle(d, s, start=prev, settle_periods=0.0 if s < 220_000 else 0.0)
        except ConvergenceError as e:
            lines.append(f"| {s / 1e3:.0f} | warm | — | — | — | — | — | failed: {e} | |")
            break
        lines.append(_line(lc, "warm"))
        prev = lc
    t = time.perf_counter()
    try:
        lines.append(_line(limit_cycle(d, 220_000), "cold"))
    except ConvergenceError as e:
        lines.append(f"| 220 | cold | {time.perf_counter() - t:.2f} | — | — | — | — | failed: {e} | |")
    t = time.perf_counter()
    r = simulate(d, 10_000, 220_000, 2.0)
    lines.append("")
    lines.append(f"- 2 s run-up 10 → 220 krpm (unbalance × 1): {time.perf_counter() - t:.2f} s wall, "
                 f"stop: {getattr(r, 'stop_reason', 'completed')}")
    t = time.perf_counter()
    hp = hopf_points(d, 10_000, 220_000)
    lines.append(f"- hopf_points 10–220 krpm: {time.perf_counter() - t:.2f} s; "
                 + "; ".join(f"{p.family} {p.speed_rpm / 1e3:.2f} krpm {p.frequency_hz:.0f} Hz "
                             f"{p.direction} {p.criticality}" for p in hp))
    record("bifurcation: limit cycles (baseline)", lines)


if __name__ == "__main__":
    main()
