"""How far the stored references move across BLAS kernels and CPU targets, and how far a slightly
wrong model moves them: the measurement behind the tolerances of tests/test_references.py.

    python benchmarks/bench_reference_spread.py [--no-record]

Runs ``tests/data/make_references.py``'s ``compute()`` in fresh processes, each with one setting:
this machine as it is; OpenBLAS forced to its Sandybridge and Prescott kernels
(``OPENBLAS_CORETYPE``); numba compiling for a generic x86-64 CPU (``NUMBA_CPU_NAME=generic``);
both of the last kinds together (what CI runs); and, as the "wrong model", the embedded design
with its inner clearances 1.0001x (a 0.01 % change). Each array is compared with
``tests/data/references.npz`` by the test's own measure, the largest difference scaled by the
array's largest magnitude, and shown against the tolerance the test allows.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHILD = r"""
import importlib.util, json, sys
import numpy as np
root = sys.argv[1]
spec = importlib.util.spec_from_file_location("make_references", root + "/tests/data/make_references.py")
mod = importlib.util.module_from_spec(spec); spec.loader.exec_module(mod)
design = None
if sys.argv[2] == "perturbed":
    import frbenv
    design = frbenv.load_design().with_clearances(1.0001, 1.0)
got = mod.compute(design)
ref = np.load(root + "/tests/data/references.npz")
out = {}
for name in ref.files:
    r, g = ref[name], got[name]
    out[name] = float(np.abs(g - r).max() / np.abs(r).max()) if g.shape == r.shape else float("inf")
print(json.dumps(out))
"""
SETTINGS = {
    "this machine": {},
    "OPENBLAS_CORETYPE=Sandybridge": {"OPENBLAS_CORETYPE": "Sandybridge"},
    "OPENBLAS_CORETYPE=Prescott": {"OPENBLAS_CORETYPE": "Prescott"},
    "NUMBA_CPU_NAME=generic": {"NUMBA_CPU_NAME": "generic"},
    "Sandybridge + generic (CI)": {"OPENBLAS_CORETYPE": "Sandybridge", "NUMBA_CPU_NAME": "generic"},
}


def run(env_extra: dict, mode: str = "nominal") -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NUMBA_CPU_NAME")}
    env.update(env_extra, PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", CHILD, str(ROOT), mode], env=env, cwd="/tmp",
                         capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(f"child failed ({env_extra}):\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv):
    sys.path.insert(0, str(ROOT / "tests"))
    from test_references import TOLERANCES
    cols = {label: run(extra) for label, extra in SETTINGS.items()}
    cols["wrong model: inner clearance x1.0001"] = run({}, "perturbed")
    names = sorted(next(iter(cols.values())))
    head = ["array", "tolerance"] + list(cols)
    lines = ["Largest difference from tests/data/references.npz, scaled by the array's largest magnitude, per "
             "setting (fresh process each). The tolerance is the test's; the last column is a model 0.01 % off.",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    worst_ok, least_wrong = 0.0, float("inf")
    for n in names:
        tol = TOLERANCES[n][0]
        row = [n, f"{tol:.0e}"] + [f"{cols[c][n]:.1e}" for c in cols]
        lines.append("| " + " | ".join(row) + " |")
        worst_ok = max(worst_ok, max(cols[c][n] / tol for c in SETTINGS))
        wrong = cols["wrong model: inner clearance x1.0001"][n]
        if wrong > 0:               # the output grid, speed schedule and step counts do not depend on it
            least_wrong = min(least_wrong, wrong / tol)
    lines += ["", f"Largest cross-setting difference / tolerance: **{worst_ok:.2g}** (must be < 1); "
              f"smallest wrong-model difference / tolerance: **{least_wrong:.3g}** (must be > 1; over the arrays "
              "that the clearance moves: not the output grid, the speed schedule or the step counts)."]
    if "--no-record" in argv:
        print("\n".join(lines))
    else:
        record("Stored references across BLAS kernels and CPU targets", lines)


if __name__ == "__main__":
    main(sys.argv[1:])
