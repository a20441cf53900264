"""Linear screen speed: ms per design point and the 41x41 map wall time with 1 and 2 workers.

    python benchmarks/bench_linear.py

Side by side with the machine-speed yardstick ``scipy.linalg.eigvals`` on the full-size state
matrix of the baseline (144x144: 68 shaft DOFs + 4 ring DOFs). One BLAS thread per process.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import median_time, record  # noqa: E402

from frbenv.model.design import load_design  # noqa: E402
from frbenv.linear import evaluate_point, logdec_map, stability  # noqa: E402
from frbenv.linear.system import LinearModel, system_matrices  # noqa: E402


def main() -> None:
    d = load_design()
    speed = d.max_speed_rpm
    M, C, K, *_ = system_matrices(d, speed, LinearModel(reduce=False))
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    t_eig = median_time(lambda: scipy.linalg.eigvals(A), repeat=30)
    rng = np.random.default_rng(0)
    pts = rng.uniform([0.78, 0.84], [1.65, 1.40], size=(200, 2))
    it = iter(np.tile(pts, (5, 1)))
    t_point = median_time(lambda: evaluate_point(d, dict(zip(("inner", "outer"), next(it))), speed), repeat=200)
    t_full = median_time(lambda: stability(d, speed, model=LinearModel(reduce=False)), repeat=20)
    grid_i, grid_o = np.linspace(0.78, 1.65, 41), np.linspace(0.84, 1.40, 41)
    walls = {}
    for workers in (None, 2):
        t0 = time.perf_counter()
        logdec_map(d, grid_i, grid_o, speed, workers=workers)
        walls[workers] = time.perf_counter() - t0
    lines = ["| what | time |", "|---|---|",
             f"| yardstick: scipy.linalg.eigvals of the full {2 * n}x{2 * n} state matrix | {t_eig * 1e3:.2f} ms |",
             f"| one design point (equilibria + K/C + reduced eigen-solution + labels) | {t_point * 1e3:.2f} ms |",
             f"| one design point, full FE model | {t_full * 1e3:.2f} ms |",
             f"| 41x41 map, 1 process | {walls[None]:.1f} s |",
             f"| 41x41 map, 2 workers | {walls[2]:.1f} s |",
             "", f"Point / yardstick ratio: {t_point / t_eig:.2f}. Targets: <= 3 ms per point, <= 10 s per map "
                 "on 2 cores."]
    record("bench_linear: linear screen per point and per map", lines)


if __name__ == "__main__":
    main()
