"""First use on a fresh install: the numba compile time of the first run-up, side by side.

    python benchmarks/bench_compile.py [BEFORE_CHECKOUT] [--repeat 2]

Each measurement is a fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new
temporary folder, as after ``pip install``): the wall time of the first baseline run-up of 0.3 s
(``simulate(design, 10_000, 220_000, 0.3)``, what ``frb runup --duration-s 0.3`` integrates), then
of a second one in the same process (the simulation alone), and of ``frb runup --duration-s 0.3``
as the first command after an install. With an old checkout (``git worktree add /tmp/before REV``)
its first run-up is measured too, interleaved with this one.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CHILD = r"""
import json, time
t0 = time.perf_counter()
import frbenv
from frbenv.runup import simulate
t1 = time.perf_counter()
d = frbenv.load_design()
simulate(d, 10_000, 220_000, 0.3)
t2 = time.perf_counter()
simulate(d, 10_000, 220_000, 0.3)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_s": t2 - t1, "second_s": t3 - t2}))
"""


def _env(path: Path, cache: str) -> dict:
    return dict(os.environ, PYTHONPATH=str(path), NUMBA_CACHE_DIR=cache, OMP_NUM_THREADS="1",
                OPENBLAS_NUM_THREADS="1")


def first_runup(path: Path) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run([sys.executable, "-c", CHILD], env=_env(path, cache), cwd="/tmp",
                             capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def first_cli(path: Path) -> float:
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "frbenv.cli", "runup", "--duration-s", "0.3", "--quiet",
                        "--out", out], env=_env(path, cache), cwd="/tmp", capture_output=True, check=True)
        return time.perf_counter() - t0


def main(argv):
    before = Path(argv[0]).resolve() if argv and not argv[0].startswith("--") else None
    repeat = int(argv[argv.index("--repeat") + 1]) if "--repeat" in argv else 2
    rows = {"after": []}
    if before is not None:
        rows["before"] = []
    for _ in range(repeat):
        if before is not None:
            rows["before"].append(first_runup(before))
        rows["after"].append(first_runup(ROOT))
    cli = first_cli(ROOT)
    lines = ["Fresh numba cache per measurement (a first use after install), baseline run-up of 0.3 s "
             "(10 → 220 krpm ramp rate of the 2 s run), wall s:", "",
             "| checkout | import | first run-up (compile + run) | second run-up |", "|---|---|---|---|"]
    for name, rs in rows.items():
        for r in rs:
            lines.append(f"| {name} | {r['import_s']:.1f} | {r['first_s']:.1f} | {r['second_s']:.2f} |")
    best = {k: min(r["first_s"] for r in v) for k, v in rows.items()}
    if "before" in best:
        lines += ["", f"First run-up after / before (best): **{best['after'] / best['before']:.2f}**"]
    lines += ["", f"`frb runup --duration-s 0.3` as the first command after an install (imports, compile, "
              f"run, spectra, figures): {cli:.1f} s."]
    record("First use: compile time of the first run-up", lines)


if __name__ == "__main__":
    main(sys.argv[1:])
