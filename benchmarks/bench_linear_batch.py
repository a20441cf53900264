"""The batched linear screen on threads (frbenv.linear.batch): 1 vs 2 threads, side by side.

In one process, interleaved repeats on the same 400 random designs at 220 krpm: the Python path
(``point_metrics(stability(...))`` per design: what ``evaluate_point`` ran before the compiled
kernel of frbenv.linear.point_kernel), a loop of ``evaluate_point`` (the kernel, one point per
call), ``screen_batch`` with 1 and with 2 threads (results checked bit-identical to the Python
path), then the 41 x 41 ``logdec_map`` in this process with 1 and 2 threads.
Targets of issue 14: 1 -> 2 threads >= 1.8x; <= 1 ms per linear point amortised; 41 x 41 map
<= 1.5 s on 2 cores.

    python benchmarks/bench_linear_batch.py [--repeat 3] [--no-record]
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import frbenv  # noqa: E402
from _common import record  # noqa: E402
from frbenv.linear import evaluate_point, logdec_map  # noqa: E402
from frbenv.linear.batch import screen_batch  # noqa: E402
from frbenv.linear.points import stability_point  # noqa: E402
from frbenv.linear.system import prepare  # noqa: E402
from frbenv.model.parameters import apply_parameters  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args()
    d = frbenv.load_design()
    speed = d.max_speed_rpm
    X = np.random.default_rng(0).uniform([0.78, 0.84], [1.65, 1.40], size=(a.points, 2))
    vals = [{"inner": x, "outer": y} for x, y in X]
    frozen = prepare(d)
    screen_batch(d, vals[:8], speed, threads=2)          # warm: kernels, threads
    gi, go = np.linspace(0.78, 1.65, 41), np.linspace(0.84, 1.40, 41)
    t = {"python": [], "loop": [], "batch1": [], "batch2": [], "map1": [], "map2": []}
    same = True
    points = [apply_parameters(d, v) for v in vals]
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        ref = [stability_point(p, speed, frozen=frozen) for p in points]
        t["python"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        same = same and [evaluate_point(d, v, speed, frozen=frozen) for v in vals] == ref
        t["loop"].append(time.perf_counter() - t0)
        for n in (1, 2):
            t0 = time.perf_counter()
            got = screen_batch(d, vals, speed, threads=n)
            t[f"batch{n}"].append(time.perf_counter() - t0)
            same = same and got == ref
        for n in (1, 2):
            t0 = time.perf_counter()
            logdec_map(d, gi, go, speed, threads=n)
            t[f"map{n}"].append(time.perf_counter() - t0)
    m = {k: statistics.median(v) for k, v in t.items()}
    from frbenv.linear.system import LinearModel, system_matrices
    import scipy.linalg
    M, C, K, *_ = system_matrices(d, speed, LinearModel(reduce=False))
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    t0 = time.perf_counter()
    for _ in range(20):
        scipy.linalg.eigvals(A)
    yard = (time.perf_counter() - t0) / 20
    per = {k: m[k] / a.points * 1e3 for k in ("python", "loop", "batch1", "batch2")}
    lines = ["| what | median wall | per point |", "|---|---|---|",
             f"| Python path, point_metrics(stability) ({a.points} designs; before) | {m['python']:.2f} s | "
             f"{per['python']:.2f} ms |",
             f"| evaluate_point loop (compiled kernel, one point per call) | {m['loop']:.2f} s | {per['loop']:.2f} ms |",
             f"| screen_batch, 1 thread | {m['batch1']:.2f} s | {per['batch1']:.2f} ms |",
             f"| screen_batch, 2 threads | {m['batch2']:.2f} s | {per['batch2']:.2f} ms |",
             f"| 41x41 logdec_map, 1 thread | {m['map1']:.2f} s | {m['map1'] / 1681 * 1e3:.2f} ms |",
             f"| 41x41 logdec_map, 2 threads | {m['map2']:.2f} s | {m['map2'] / 1681 * 1e3:.2f} ms |", "",
             f"1 -> 2 threads: batch {m['batch1'] / m['batch2']:.2f}x, map {m['map1'] / m['map2']:.2f}x "
             f"(target >= 1.8x); 1-thread batch vs the Python path {m['python'] / m['batch1']:.2f}x, 2 threads "
             f"{m['python'] / m['batch2']:.2f}x; results bit-identical to the Python path: "
             f"{same}. Targets: <= 1 ms per point amortised, 41x41 map <= 1.5 s on 2 cores; {a.repeat} interleaved "
             "repeats, medians.",
             f"Machine yardstick (as bench_linear): scipy.linalg.eigvals of the full {2 * n}x{2 * n} state matrix "
             f"{yard * 1e3:.2f} ms; 2-thread point / yardstick {per['batch2'] / (yard * 1e3):.3f}, map / yardstick "
             f"{m['map2'] / yard:.0f} (this machine's speed varies several-fold between days: compare ratios; at the "
             f"4.21 ms yardstick of the issue's first measurements: {per['batch2'] / (yard * 1e3) * 4.21:.2f} ms per "
             f"point, map {m['map2'] / yard * 4.21e-3:.2f} s)."]
    if a.no_record:
        print("\n".join(lines))
    else:
        record("bench_linear_batch: batched linear screen, 1 vs 2 threads", lines)


if __name__ == "__main__":
    main()
