"""The largest settled whirl over the operating range against the top-speed-only metric: the default
``over="range"`` (``steady_point(report="range")``: the top speed's value, then the run-down through
the lower sweep speeds, each measured or shown to be smaller, frbenv.bifurcation.rundown), the
exhaustive way up (``report="all"``: every speed measured to convergence on the way up) and the top
speed only (``report="last"``): how often a value exists, and the cost ratios, side by side in one
process on one core.

    python benchmarks/bench_range.py [--repeats 2] [--no-record]

For each design (inner, outer clearance multipliers of the baseline) the three reports run one after
the other, ``repeats`` times in turn; a cost ratio is the ratio of the summed best times, wall and
CPU (``time.process_time``, this process's: on a shared machine the wall time also counts the waits
for a core, the CPU time does not). The run-down's share of the range's CPU and the part of it spent
integrating the rotor (``Flow.integrate``), which no implementation change can save without moving
a number, are timed beside it: ``floor`` = 1 + that integration / the top-only CPU.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402
from bench_settled import DESIGNS  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=2, help="rounds of the three reports (default 2)")
    ap.add_argument("--no-record", action="store_true", help="do not append to benchmarks/RESULTS.md")
    a = ap.parse_args(argv)
    import frbenv
    from frbenv.bifurcation import rundown as rundown_module
    from frbenv.bifurcation.maps import steady_amplitude, steady_point
    from frbenv.nonlinear.flow import Flow
    spent = {"rundown": 0.0, "integrate": 0.0, "inside": False}
    rundown_fn, integrate_fn = rundown_module.rundown, Flow.integrate

    def timed_rundown(*args, **kwargs):          # CPU of the run-down (steady_point imports it at each call)
        c0, spent["inside"] = time.process_time(), True
        try:
            return rundown_fn(*args, **kwargs)
        finally:
            spent["rundown"] += time.process_time() - c0
            spent["inside"] = False

    def timed_integrate(self, *args, **kwargs):  # CPU of the integration inside the run-down
        if not spent["inside"]:
            return integrate_fn(self, *args, **kwargs)
        c0 = time.process_time()
        try:
            return integrate_fn(self, *args, **kwargs)
        finally:
            spent["integrate"] += time.process_time() - c0
    rundown_module.rundown, Flow.integrate = timed_rundown, timed_integrate
    d = frbenv.load_design()
    top = d.max_speed_rpm
    steady_point(d, {"inner": 1.0, "outer": 1.0}, top, station="compressor_nose", fractions=(0.85, 1.0),
                 report="range")   # warm
    reports = ("last", "range", "all")
    best = {(x, r): math.inf for x in DESIGNS for r in reports}
    cpu = dict(best)
    down = {x: (math.nan, math.nan) for x in DESIGNS}      # (run-down, its integration) CPU of the best range run
    out = {}
    for _ in range(a.repeats):
        for x in DESIGNS:
            for r in reports:
                spent["rundown"] = spent["integrate"] = 0.0
                t0, c0 = time.perf_counter(), time.process_time()
                m = steady_point(d, {"inner": x[0], "outer": x[1]}, top, station="compressor_nose", report=r)
                best[x, r] = min(best[x, r], time.perf_counter() - t0)
                c = time.process_time() - c0
                if r == "range" and c < cpu[x, r]:
                    down[x] = (spent["rundown"], spent["integrate"])
                cpu[x, r] = min(cpu[x, r], c)
                out[x, r] = m
    rows, feasible = [], {"range": 0, "all": 0}
    fmt = (lambda v: "unsettled" if v is None else f"{v[0]:.1f} ± {v[1]:.1f}")     # noqa: E731
    for x in DESIGNS:
        topv = steady_amplitude(out[x, "last"], "top")
        cells = []
        for r in ("range", "all"):
            m = out[x, r]
            v = steady_amplitude(m, "range")
            feasible[r] += v is not None
            pp = m["range_pp_um"] if r == "range" else m["pp_um"]
            bad = [f"{s / 1e3:.0f}" for s, p in zip(m["speeds_rpm"], pp) if not math.isfinite(p)]
            where = "" if v is None else f"{m['speeds_rpm'][max(range(len(pp)), key=lambda k: pp[k])] / 1e3:.0f}"
            cells.append(f"{fmt(v)} | {where} | {', '.join(bad) or '-'}")
        screened = sum(not k for k in out[x, "range"]["range_measured"])
        rows.append(f"| {x[0]} | {x[1]} | {fmt(topv)} | {cells[0]} | {screened} | {cells[1]} | "
                    f"{best[x, 'last']:.2f} | {best[x, 'range']:.2f} | {best[x, 'all']:.2f} | "
                    f"{cpu[x, 'last']:.2f} | {cpu[x, 'range']:.2f} |")
    tot = {r: sum(best[x, r] for x in DESIGNS) for r in reports}
    tot_cpu = {r: sum(cpu[x, r] for x in DESIGNS) for r in reports}
    down_cpu, down_int = (sum(down[x][k] for x in DESIGNS) for k in (0, 1))
    lines = [f"The settled whirl over the default sweep (0.25-1 x {top:g} rpm) at the compressor nose, baseline: "
             f"the top speed only (report='last'), the largest over the run-down from it (report='range', the "
             f"default of frb optimize --fidelity steady; 'screened': lower speeds shown to be smaller, not measured "
             f"to convergence) and every speed measured on the way up (report='all'). Best of {a.repeats} per "
             f"design, one process, one core, in turn.", "",
             "| inner | outer | top only µm | range µm | at krpm | unsettled (krpm) | screened | way up µm | at krpm | "
             "unsettled (krpm) | top s | range s | way up s | top CPU s | range CPU s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
             *rows, "",
             f"A value on **{feasible['range']} of {len(DESIGNS)}** designs over the run-down, "
             f"{feasible['all']} of {len(DESIGNS)} on the way up. Cost: top only {tot['last']:.1f} s, range "
             f"{tot['range']:.1f} s, way up {tot['all']:.1f} s; **range / top {tot['range'] / tot['last']:.2f}**, "
             f"way up / top {tot['all'] / tot['last']:.2f}. CPU: top only {tot_cpu['last']:.1f} s, range "
             f"{tot_cpu['range']:.1f} s, way up {tot_cpu['all']:.1f} s; **range / top {tot_cpu['range'] / tot_cpu['last']:.2f} "
             f"in CPU**; the run-down {down_cpu:.1f} s of the range's CPU, {down_int:.1f} s of it integrating the "
             f"rotor: floor 1 + {down_int:.1f} / {tot_cpu['last']:.1f} = {1 + down_int / tot_cpu['last']:.2f}."]
    if a.no_record:
        print("\n".join(lines))
    else:
        record("Settled whirl over the speed range: value and cost", lines)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
