"""Periodic orbits with the variational monodromy vs today's finite-difference one, side by side.

    python benchmarks/bench_monodromy.py [--rounds 2] [--old-src DIR] [--old-label TEXT]

Baseline design, one BLAS thread, fresh processes alternately (new, old, new, old, ...; wall and
CPU time of each call): each
compiles on a 60 krpm orbit, then times 220 krpm cold (the equilibrium + a 1 µm kick, 40 settling
periods), 215 krpm warm from it and 220 krpm warm from 215 (``settle_periods=0``, as continuation
does). The old code is ``git archive HEAD frbenv`` unpacked in ``--old-src`` (default a temporary
folder) unless given. The new process also compares the Floquet multipliers of the warm 220 krpm
orbit with those of a finite-difference monodromy of the same orbit (max |Δμ| over matched pairs).
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

_CHILD = r'''
import json, sys, time
import numpy as np
import frbenv
from frbenv.bifurcation import limit_cycle
d = frbenv.load_design()
limit_cycle(d, 60_000)
out = {"src": frbenv.__file__}
t, u = time.perf_counter(), time.process_time(); c = limit_cycle(d, 220_000)
out["cold_220_s"], out["cold_220_cpu"] = time.perf_counter() - t, time.process_time() - u
out["cold_220_iterations"] = c.iterations
t, u = time.perf_counter(), time.process_time(); w = limit_cycle(d, 215_000, start=c, settle_periods=0)
out["warm_215_s"], out["warm_215_cpu"] = time.perf_counter() - t, time.process_time() - u
t, u = time.perf_counter(), time.process_time(); w2 = limit_cycle(d, 220_000, start=w, settle_periods=0)
out["warm_220_s"], out["warm_220_cpu"] = time.perf_counter() - t, time.process_time() - u
out["warm_220_iterations"] = w2.iterations
out["mu"] = [[m.real, m.imag] for m in w2.floquet_multipliers]
out["stable"] = w2.stable
out["frequency_hz"] = w2.frequency_hz
if sys.argv[1] == "new":
    from frbenv.bifurcation.limit_cycle import _flows
    from frbenv.bifurcation.shooting import SCALE_ATOL, monodromy, monodromy_variational
    _, fh = _flows(d, 220_000, 0.0, 0.98, None)
    scale = fh.atol * SCALE_ATOL
    t = time.perf_counter(); yT, Mv = monodromy_variational(fh, w2.state, w2.period_s, scale)
    out["variational_s"] = time.perf_counter() - t
    t = time.perf_counter(); Mf = monodromy(fh, w2.state, w2.period_s, yT, scale)
    out["finite_difference_s"] = time.perf_counter() - t
    mv, mf = np.linalg.eigvals(Mv), np.linalg.eigvals(Mf)
    out["max_dmu_fd"] = float(max(np.min(np.abs(mf - m)) for m in mv))
    out["trivial_variational"] = float(np.min(np.abs(mv - 1)))
    out["trivial_fd"] = float(np.min(np.abs(mf - 1)))
print("RESULT " + json.dumps(out))
'''


def _run(which: str, src: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    p = subprocess.run([sys.executable, "-c", _CHILD, which], env=env, capture_output=True, text=True,
                       cwd=str(src), check=True)
    line = [s for s in p.stdout.splitlines() if s.startswith("RESULT ")][-1]
    return json.loads(line[7:])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--old-src", default=None)
    ap.add_argument("--old-label", default="today (FD monodromy)", help="the old code's column heading")
    a = ap.parse_args()
    old = Path(a.old_src) if a.old_src else Path(tempfile.mkdtemp(prefix="frb_old_"))
    if not (old / "frbenv").exists():
        subprocess.run(f"git -C {ROOT} archive HEAD frbenv | tar -x -C {old}", shell=True, check=True)
    runs = {"new": [], "old": []}
    for _ in range(a.rounds):
        for which in ("new", "old"):
            runs[which].append(_run(which, ROOT if which == "new" else old))
            print(which, runs[which][-1], flush=True)
    keys = ("cold_220_s", "warm_215_s", "warm_220_s")
    med = {w: {k: statistics.median(r[k] for r in rs) for k in keys + tuple(x.replace("_s", "_cpu") for x in keys)
               if all(k in r for r in rs)} for w, rs in runs.items()}
    n0, o0 = runs["new"][0], runs["old"][0]
    mu_n = [complex(*m) for m in n0["mu"]]
    mu_o = [complex(*m) for m in o0["mu"]]
    lines = [f"| orbit | {a.old_label} s | new s | ratio | new CPU s | old CPU s | targets |",
             "|---|---|---|---|---|---|---|"]
    for key, what, target in (("warm_220_s", "220 krpm warm from 215", "≤ 0.3 s"),
                              ("cold_220_s", "220 krpm cold", "≤ 1 s"),
                              ("warm_215_s", "215 krpm warm from 220 cold", "")):
        cpu = key.replace("_s", "_cpu")
        lines.append(f"| {what} | {med['old'][key]:.2f} | {med['new'][key]:.2f} | "
                     f"{med['old'][key] / med['new'][key]:.1f}× | {med['new'].get(cpu, float('nan')):.2f} | "
                     f"{med['old'].get(cpu, float('nan')):.2f} | {target} |")
    lines += ["", f"- medians of {a.rounds} fresh processes each, alternately; Newton iterations "
              f"(new / old): cold {n0['cold_220_iterations']} / {o0['cold_220_iterations']}, warm "
              f"{n0['warm_220_iterations']} / {o0['warm_220_iterations']}",
              f"- one full-period monodromy at 220 krpm: variational {n0['variational_s']:.3f} s, "
              f"finite differences {n0['finite_difference_s']:.3f} s",
              f"- multipliers, variational vs finite differences on the same orbit: max |Δμ| "
              f"{n0['max_dmu_fd']:.1e}; trivial multiplier |μ − 1| {n0['trivial_variational']:.1e} "
              f"(variational) vs {n0['trivial_fd']:.1e} (FD)",
              f"- warm 220 krpm orbit: new {n0['frequency_hz']:.2f} Hz, largest |μ| "
              f"{max(abs(m) for m in mu_n):.4f}, stable {n0['stable']}; old {o0['frequency_hz']:.2f} Hz, "
              f"largest |μ| {max(abs(m) for m in mu_o):.4f}, stable {o0['stable']}"]
    record("bifurcation: periodic orbits, variational vs finite-difference monodromy (baseline)", lines)


if __name__ == "__main__":
    main()
