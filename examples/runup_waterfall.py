"""Nonlinear run-up of the baseline and its waterfall with the sub-synchronous regimes.

    python examples/runup_waterfall.py [--out DIR] [--quick] [--inner 1.0 --outer 1.0]

Integrates the rotor on its two floating ring bearings (nonlinear films, free rings, unbalance,
gravity) from 10 krpm to top speed, then draws the waterfall and names the regimes it finds
(Sub 1 conical, Sub 2 cylindrical, Sub 3, critical limit cycle) with the speeds of their jumps.
"""
import argparse
from pathlib import Path

import frbenv
from frbenv.plots.runup import write_report
from frbenv.nonlinear.runup import simulate


def main(out: Path, quick: bool, inner: float, outer: float) -> None:
    design = frbenv.load_design().with_clearances(inner=inner, outer=outer)
    top = design.max_speed_rpm
    run = simulate(design, start_rpm=10_000, stop_rpm=top, duration_s=0.3 if quick else 2.0,
                   unbalance_scale=0.25, progress=not quick)
    print(f"run-up 10 -> {top / 1000:g} krpm in {run.wall_s:.1f} s wall; contact: {run.contact}")
    for bearing, films in run.max_eccentricity.items():
        print(f"  {bearing}: peak eccentricity inner {films['inner']:.2f}, outer {films['outer']:.2f}")
    out.mkdir(parents=True, exist_ok=True)
    run.save(out / "runup.npz")
    summary = write_report(run, out, label=f"inner {inner:g}, outer {outer:g}")
    for regime in summary["regimes"]:
        print("  " + regime["text"])
    print(f"wrote {', '.join(summary['files'])} in {out}")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("frb-out/example_runup"))
    ap.add_argument("--quick", action="store_true", help="0.3 s run-up instead of 2 s")
    ap.add_argument("--inner", type=float, default=1.0, help="inner clearance multiplier")
    ap.add_argument("--outer", type=float, default=1.0, help="outer clearance multiplier")
    args = ap.parse_args()
    main(args.out, args.quick, args.inner, args.outer)
