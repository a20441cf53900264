"""The settled whirl as a measurement: accuracy against a 1 s record, and cost against the metric it
replaced, side by side in one run.

    python benchmarks/bench_settled.py [--before PATH] [--designs N] [--no-record]

Accuracy: for each design (inner, outer clearance multipliers of the baseline) the sweep of
``steady_point`` is run to its last speed below the top; from that state, at the top speed, the
converged measurement (:func:`frbenv.bifurcation.settled.measure`) and the reference: 0.5 s more of
settling, then a 1 s record, whose orbit size is the same statistic over a long record. A value
passes when it is within 2 % (or 1 µm) of the reference and its uncertainty covers the difference.

Cost (``--before PATH``, a checkout of the old metric, e.g. ``git worktree add /tmp/before 012dacd``):
``steady_point`` of the same designs in fresh processes on one core (``OMP/OPENBLAS/NUMBA`` one
thread), before and after alternately; the ratio of the total wall times.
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
#: the issue's six designs first, then more across the clearance plane (quasi-periodic ones among them)
DESIGNS = [(0.78, 0.84), (1.389, 0.84), (1.2, 0.84), (1.0, 1.0), (0.9, 1.1), (1.65, 1.40),
           (0.78, 1.40), (1.65, 0.84), (1.2, 1.2), (1.0, 0.84), (1.4, 1.1), (0.9, 0.9)]


def accuracy(design, inner: float, outer: float, station: str = "compressor_nose") -> dict:
    """Converged value and 1 s reference at the top speed, from the same sweep state (module docstring)."""
    import numpy as np

    from frbenv.bifurcation.continuation import sweep
    from frbenv.bifurcation.maps import SWEEP_FRACTIONS
    from frbenv.bifurcation.settled import SettledSettings, measure
    from frbenv.model.parameters import apply_parameters
    from frbenv.nonlinear.flow import Flow
    from frbenv.signal.orbit import orbit_size
    d = apply_parameters(design, {"inner": inner, "outer": outer})
    top = d.max_speed_rpm
    below = [f * top for f in SWEEP_FRACTIONS[:-1]]
    run = sweep(d, below, report=[], station=station)
    if run.state is None:
        return {"inner": inner, "outer": outer, "stopped": True}
    flow = Flow(d, top)
    y = run.state.copy()
    y[2 * flow.nm + 4 * flow.nr:] *= top / run.speed_rpm
    t = run.t_s * run.speed_rpm / top
    rows = flow.station_rows(d.stations[station])
    floor = 1e-3 * d.floating_ring_bearings[0].inner_clearance_m
    m = measure(flow, y, t, rows, SettledSettings(), floor).settled
    r = flow.integrate(y, 0.54, t0=t)
    n = int(1.0 * flow.omega / (2 * np.pi) * 24)
    rec = flow.integrate(r.y, 1.0, t0=t + 0.54, n_samples=n)
    xy = rec.rows[:, :flow.nm] @ rows.T
    ref = orbit_size(xy[:, 0] + 1j * xy[:, 1]) if rec.completed else float("nan")
    return {"inner": inner, "outer": outer, "value_um": m.size_m * 1e6, "uncertainty_um": m.uncertainty_m * 1e6,
            "reference_um": ref * 1e6, "settled": m.settled, "converged": m.converged, "periodic": m.periodic,
            "record_s": m.record_s, "settle_s": m.settle_s, "slow_hz": m.slow_hz}


CHILD = r"""
import json, sys, time
import frbenv
from frbenv.bifurcation.maps import steady_point
base = frbenv.load_design()
designs = json.loads(sys.argv[1])
steady_point(base, {"inner": 1.0, "outer": 1.0}, 60000.0, station="compressor_nose")   # compile/load
t0 = time.perf_counter()
for a, b in designs:
    steady_point(base, {"inner": a, "outer": b}, base.max_speed_rpm, station="compressor_nose")
print(json.dumps({"wall_s": time.perf_counter() - t0, "file": frbenv.__file__}))
"""


def cost(path: Path, designs) -> float:
    env = dict(os.environ, PYTHONPATH=str(path), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(designs)], env=env, cwd="/tmp",
                         capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(f"cost run on {path} failed:\n{out.stderr[-3000:]}")
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert Path(got["file"]).resolve().is_relative_to(path.resolve()), (got["file"], path)
    return got["wall_s"]


def main(argv):
    if "-h" in argv or "--help" in argv:
        print(__doc__)
        return
    import frbenv
    n = int(argv[argv.index("--designs") + 1]) if "--designs" in argv else len(DESIGNS)
    designs = DESIGNS[:n]
    base = frbenv.load_design()
    rows = []
    for a, b in designs:
        r = accuracy(base, a, b)
        rows.append(r)
        print(json.dumps(r), file=sys.stderr, flush=True)
    lines = ["Top-speed orbit size at the compressor nose (99 % range over 36 directions), baseline: the "
             "converged measurement against 0.5 s more settling and a 1 s record from the same sweep state.", "",
             "| inner | outer | value µm | ± µm | 1 s record µm | difference | covered | kind | recorded s | "
             "settling s | slow Hz |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    ok = 0
    for r in rows:
        if r.get("stopped"):
            lines.append(f"| {r['inner']} | {r['outer']} | contact | | | | | | | | |")
            continue
        diff = r["value_um"] - r["reference_um"]
        within = abs(diff) <= max(0.02 * r["reference_um"], 1.0)
        covered = abs(diff) <= max(r["uncertainty_um"], 1.0)
        ok += within
        kind = "periodic" if r["periodic"] else ("converged" if r["converged"] else
                                                  ("cap" if r["settled"] else "unsettled"))
        lines.append(f"| {r['inner']} | {r['outer']} | {r['value_um']:.1f} | {r['uncertainty_um']:.1f} | "
                     f"{r['reference_um']:.1f} | {100 * diff / r['reference_um']:+.1f} % | "
                     f"{'yes' if covered else 'no'} | {kind} | {r['record_s']:.2f} | {r['settle_s']:.2f} | "
                     f"{r['slow_hz']:.0f} |")
    lines += ["", f"Within 2 % (or 1 µm) of the 1 s record: **{ok} of {len(rows)}**."]
    if "--before" in argv:
        before = Path(argv[argv.index("--before") + 1])
        tb, ta = [], []
        for _ in range(2):
            tb.append(cost(before, designs))
            ta.append(cost(ROOT, designs))
        rev = subprocess.run(["git", "-C", str(before), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True).stdout.strip()
        lines += ["", f"Cost of `steady_point` on these {len(designs)} designs, one core, fresh processes "
                  f"alternately: before (git {rev}) {', '.join(f'{t:.2f}' for t in tb)} s, after "
                  f"{', '.join(f'{t:.2f}' for t in ta)} s; after / before (best): **{min(ta) / min(tb):.2f}**."]
    if "--no-record" in argv:
        print("\n".join(lines))
    else:
        record("Settled whirl: converged measurement against a 1 s record, and its cost", lines)


if __name__ == "__main__":
    main(sys.argv[1:])
