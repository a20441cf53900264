"""Modal-solve speed: frbenv vs ROSS on the same rotor, side by side in one run.

    python benchmarks/bench_modal.py [--no-ross]

The rotor is tests/frbenv/data/ross_linear_rotor.toml (baseline shaft and disks on cross-coupled
linear bearings), which ROSS also models. ROSS runs in its own interpreter (ROSS_PYTHON, default
/work/rossvenv/bin/python) through benchmarks/ross_timing.py; it is never a dependency.
One BLAS thread for both, as in the map workers.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import median_time, record  # noqa: E402

from frbenv.model.design import load_design  # noqa: E402
from frbenv.linear import campbell, modal, stability  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ROTOR = ROOT / "tests" / "frbenv" / "data" / "ross_linear_rotor.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-ross", action="store_true")
    args = ap.parse_args()
    design = load_design(ROTOR)
    speed = 220_000.0
    t_modal = median_time(lambda: modal(design, speed), repeat=30)
    t_reduced = median_time(lambda: stability(design, speed), repeat=30)
    full, red = modal(design, speed, max_frequency_hz=3000), stability(design, speed, max_frequency_hz=3000)
    n = min(len(full.frequency_hz), len(red.frequency_hz))
    err_f = float(np.max(np.abs(red.frequency_hz[:n] / full.frequency_hz[:n] - 1)))
    err_ld = float(np.max(np.abs(red.logdec[:n] - full.logdec[:n])))
    t0 = time.perf_counter()
    campbell(design, np.linspace(0, speed, 100))
    t_campbell = time.perf_counter() - t0
    baseline = load_design()
    t_frb = median_time(lambda: stability(baseline, speed), repeat=30)
    t_frb_full = median_time(lambda: modal(baseline, speed), repeat=10)
    lines = ["| what | frbenv | ROSS | ratio ROSS/frbenv |", "|---|---|---|---|"]
    ross = None
    py = os.environ.get("ROSS_PYTHON", "/work/rossvenv/bin/python")
    if not args.no_ross and Path(py).exists():
        out = subprocess.run([py, str(ROOT / "benchmarks" / "ross_timing.py"), str(ROTOR)], capture_output=True,
                             text=True, timeout=1800)
        if out.returncode == 0:
            ross = json.loads(out.stdout.strip().splitlines()[-1])
    if ross:
        lines.append(f"| one modal solve, 220 krpm, full FE (68 DOF) | {t_modal * 1e3:.2f} ms | "
                     f"{ross['run_modal_median_s'] * 1e3:.2f} ms | {ross['run_modal_median_s'] / t_modal:.1f}x |")
        lines.append(f"| one modal solve, 220 krpm, Craig–Bampton reduced | {t_reduced * 1e3:.2f} ms | "
                     f"{ross['run_modal_median_s'] * 1e3:.2f} ms | {ross['run_modal_median_s'] / t_reduced:.1f}x |")
        lines.append(f"| Campbell, 100 speeds | {t_campbell:.2f} s | {ross['campbell_100_s']:.2f} s | "
                     f"{ross['campbell_100_s'] / t_campbell:.1f}x |")
    else:
        lines.append(f"| one modal solve, 220 krpm, full FE (68 DOF) | {t_modal * 1e3:.2f} ms | – | – |")
        lines.append(f"| Campbell, 100 speeds | {t_campbell:.2f} s | – | – |")
    lines += ["", f"Reduced vs full FE on modes below 3000 Hz: max frequency error {err_f:.1e}, "
              f"max log-dec difference {err_ld:.1e}.",
              f"Baseline FRB rotor at 220 krpm (ring equilibria + K/C + eigen-solution + labels): "
              f"{t_frb * 1e3:.2f} ms reduced (Craig–Bampton), {t_frb_full * 1e3:.2f} ms full FE."]
    if ross:
        lines.append(f"ROSS {ross['ross_version']}: {ross.get('method', '')}")
    record("bench_modal: modal solve and Campbell vs ROSS", lines)


if __name__ == "__main__":
    main()
