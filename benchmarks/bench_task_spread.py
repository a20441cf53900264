"""Is the design task degenerate? The per-context optima of the linear and the steady (nonlinear) task.

For each context of a grid over oil inlet temperature and top speed (the environments' context
ranges), the optimum of the inner x outer clearance grid, by the environments' own Objective (one
definition of each metric; batched evaluation on threads):

* ``linear``: min log dec at the top speed (the environments' default fidelity);
* ``steady``: minus the settled whirl's orbit size at the top speed (frbenv.evaluation.steady,
  default SteadySettings; contact or an unsettled whirl infeasible), a measurement with its
  uncertainty: "cells tied with it" counts the grid cells whose value the optimum does not beat by
  more than the two uncertainties (the optimum is a tie among them).

Printed and recorded: each context's optimum and value, and the spread of the optima (the largest
distance between two contexts' optima, in clearance multipliers). A spread of 0 means one constant
design is optimal everywhere: a policy needs no context. Writes benchmarks/task_spread.png.

    python benchmarks/bench_task_spread.py [--grid 7] [--store /tmp/spread.db] [--no-record]
"""
from __future__ import annotations

import argparse
import itertools
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import frbenv  # noqa: E402
from _common import record  # noqa: E402
from frbenv.evaluation.objective import Objective, design_space  # noqa: E402

TEMPERATURES_C = (90.0, 105.0, 120.0)
SPEED_FRACTIONS = (0.8, 0.9, 1.0)


def optima(fidelity: str, grid: int, store) -> tuple[list[dict], float]:
    d = frbenv.load_design()
    space = design_space(None)
    obj = Objective(d, space, fidelity=fidelity, store=store)
    b = space.as_dict()
    gi = np.linspace(*b["inner"], grid)
    go = np.linspace(*b["outer"], grid)
    X = np.array(list(itertools.product(gi, go)))
    rows, t0 = [], time.perf_counter()
    for T, f in itertools.product(TEMPERATURES_C, SPEED_FRACTIONS):
        ctx = {"inlet_temperature_c": T, "speed_rpm": f * d.max_speed_rpm, "unbalance_scale": 1.0}
        res = obj.evaluate_batch(X, [ctx] * len(X))
        v = np.array([-np.inf if r["terminated"] else r["raw"] for r in res])
        # the steady value's uncertainty, in the value's units (−A / amplitude_ref_m)
        u = np.array([float(r["metrics"].get("steady", {}).get("top_uncertainty_um", 0.0) or 0.0) * 1e-6
                      / obj.amplitude_ref_m if fidelity == "steady" else 0.0 for r in res])
        u = np.where(np.isfinite(u), u, 0.0)
        i = int(np.argmax(v))
        ties = np.isfinite(v) & (v >= v[i] - (u[i] + u))       # cells the optimum does not beat beyond both uncertainties
        rows.append({"T": T, "f": f, "inner": float(X[i, 0]), "outer": float(X[i, 1]), "value": float(v[i]),
                     "uncertainty": float(u[i]), "ties": int(ties.sum()) - 1,
                     "n_infeasible": int(np.sum(~np.isfinite(v)))})
        print(fidelity, rows[-1], flush=True)
    wall = time.perf_counter() - t0
    obj.close()
    return rows, wall


def spread(rows) -> float:
    P = np.array([[r["inner"], r["outer"]] for r in rows])
    return float(np.max(np.abs(P[:, None, :] - P[None, :, :]).max(axis=2)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", type=int, default=7)
    ap.add_argument("--store", default=None)
    ap.add_argument("--no-record", action="store_true")
    a = ap.parse_args()
    out, lines = {}, []
    for fid in ("linear", "steady"):
        out[fid] = optima(fid, a.grid, a.store)
    lines += [f"Grid {a.grid}x{a.grid} over inner 0.78-1.65 x outer 0.84-1.40; contexts: inlet temperature "
              f"{TEMPERATURES_C} degC x top speed {SPEED_FRACTIONS} of 220 krpm.", "",
              "| task | context (degC, x top) | optimum inner, outer | value (± uncertainty) | cells tied with it | "
              "infeasible cells |", "|---|---|---|---|---|---|"]
    for fid, (rows, wall) in out.items():
        for r in rows:
            lines.append(f"| {fid} | {r['T']:.0f}, {r['f']:.1f} | {r['inner']:.3f}, {r['outer']:.3f} | "
                         f"{r['value']:.3f}" + (f" ± {r['uncertainty']:.3f}" if r["uncertainty"] else "")
                         + f" | {r['ties']} | {r['n_infeasible']} |")
    lines.append("")
    for fid, (rows, wall) in out.items():
        lines.append(f"- {fid}: spread of the per-context optima {spread(rows):.3f} (max-norm, clearance "
                     f"multipliers); {len(rows) * a.grid ** 2} evaluations in {wall:.0f} s")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5.5, 4.4))
        for fid, mk in (("linear", "s"), ("steady", "o")):
            rows = out[fid][0]
            sc = ax.scatter([r["inner"] for r in rows], [r["outer"] for r in rows], c=[r["T"] for r in rows],
                            s=[40 + 200 * (r["f"] - 0.75) for r in rows], marker=mk, cmap="coolwarm",
                            edgecolors="k", label=f"{fid} optima")
        fig.colorbar(sc, ax=ax, label="oil inlet temperature (degC); size: top speed")
        ax.set_xlim(0.75, 1.68)
        ax.set_ylim(0.82, 1.42)
        ax.set_xlabel("inner clearance multiplier")
        ax.set_ylabel("outer clearance multiplier")
        ax.set_title("Per-context optima: linear (squares) vs steady whirl (circles)")
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(os.path.dirname(os.path.abspath(__file__)), "task_spread.png"), dpi=110)
    except ImportError:
        pass
    if a.no_record:
        print("\n".join(lines))
    else:
        record("bench_task_spread: per-context optima of the linear and the steady task", lines)


if __name__ == "__main__":
    main()
