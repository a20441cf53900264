"""Design search on the baseline's linear screen: this package's BO vs random search, a Sobol
sequence, Optuna (TPESampler, GPSampler) and scikit-optimize gp_minimize, side by side in one run.

Problems (maximise the minimum log dec; the dense-grid optimum is the reference):
  (a) min log dec at the top speed (220 krpm) over inner × outer clearance multipliers;
  (b) (a) subject to friction power <= the nominal design's;
  (c) (b) over four parameters: inner, outer, inner_length, outer_length;
  (d) (a) at 60 krpm, where the baseline has a linearly stable region (extra, not in the issue).

Figures: evaluations until the best feasible value is within 0.005 of the dense-grid optimum
(">N": not within the budget), simple regret (optimum − best feasible) after 10/20/40
evaluations; median [IQR] over 10 seeds. Our BO runs with its defaults on every problem (nothing
tuned per problem); constraints: ours models the power with its own GP (probability of feasibility
× EI); the peers get the penalised objective v − 10·max(0, P/B − 1), the same penalty as the envs.

Run: python benchmarks/bench_search.py [--seeds 10] [--budget 40] [--problems a,b,c,d]
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

from frbenv.infra.store import EvaluationStore  # noqa: E402
from surrogate.design_loop import _where, reference_grid  # noqa: E402
from surrogate.problems import LinearProblem  # noqa: E402

CACHE = Path(__file__).resolve().parent / ".cache"
TOL = 0.005
PENALTY = 10.0


def make_problems(keys):
    out = {}
    for k in keys:
        if k == "a":
            out[k] = dict(label="(a) 2-D, 220 krpm", p=LinearProblem.make(None, ("inner", "outer")), constrained=False,
                          grid=41)
        elif k == "b":
            out[k] = dict(label="(b) 2-D, 220 krpm, power <= nominal", p=LinearProblem.make(None, ("inner", "outer")),
                          constrained=True, grid=41)
        elif k == "c":
            out[k] = dict(label="(c) 4-D (+ lengths), 220 krpm, power <= nominal",
                          p=LinearProblem.make(None, ("inner", "outer", "inner_length", "outer_length")),
                          constrained=True, grid=9)
        elif k == "d":
            out[k] = dict(label="(d) 2-D, 60 krpm (stable region)",
                          p=LinearProblem.make(None, ("inner", "outer"), speed_rpm=60_000.0), constrained=False,
                          grid=41)
        else:
            raise SystemExit(f"unknown problem {k!r}")
    return out


def nominal_power(p):
    return p([1.0] * len(p.names))["power_loss_w"]


# ------------------------------------------------------------------ searchers: each returns [(v, P), ...]
def run_ours(p, budget, seed, budget_w):
    from surrogate import BayesianOptimizer, ConstrainedOptimizer
    trace = []
    if budget_w is None:
        opt = BayesianOptimizer(p.bounds, names=p.names, seed=seed, budget=budget)
    else:
        opt = ConstrainedOptimizer(p.bounds, budget_w, names=p.names, seed=seed, budget=budget)
    while not opt.done:
        x = opt.ask()
        m = p(x)
        trace.append((m["min_logdec"], m["power_loss_w"]))
        if budget_w is None:
            opt.tell(x, m["min_logdec"])
        else:
            opt.tell(x, m["min_logdec"], [m["power_loss_w"]])
    return trace


def _penalised(m, budget_w):
    v = m["min_logdec"]
    if budget_w is not None:
        v -= PENALTY * max(0.0, m["power_loss_w"] / budget_w - 1.0)
    return v


def run_random(p, budget, seed, budget_w):
    rng = np.random.default_rng(seed)
    b = np.array(p.bounds)
    return [(m["min_logdec"], m["power_loss_w"]) for m in
            (p(b[:, 0] + rng.uniform(size=len(b)) * (b[:, 1] - b[:, 0])) for _ in range(budget))]


def run_sobol(p, budget, seed, budget_w):
    from scipy.stats import qmc
    b = np.array(p.bounds)
    U = qmc.Sobol(len(b), scramble=True, seed=seed).random_base2(int(math.ceil(math.log2(budget))))[:budget]
    return [(m["min_logdec"], m["power_loss_w"]) for m in (p(b[:, 0] + u * (b[:, 1] - b[:, 0])) for u in U)]


def _optuna(sampler_name, p, budget, seed, budget_w):
    import optuna
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    sampler = (optuna.samplers.TPESampler(seed=seed) if sampler_name == "tpe"
               else optuna.samplers.GPSampler(seed=seed))
    trace = []

    def objective(trial):
        x = [trial.suggest_float(n, lo, hi) for n, (lo, hi) in zip(p.names, p.bounds)]
        m = p(x)
        trace.append((m["min_logdec"], m["power_loss_w"]))
        return _penalised(m, budget_w)

    study = optuna.create_study(direction="maximize", sampler=sampler)
    study.optimize(objective, n_trials=budget)
    return trace


def run_tpe(p, budget, seed, budget_w):
    return _optuna("tpe", p, budget, seed, budget_w)


def run_optuna_gp(p, budget, seed, budget_w):
    return _optuna("gp", p, budget, seed, budget_w)


def run_skopt(p, budget, seed, budget_w):
    from skopt import gp_minimize
    trace = []

    def f(x):
        m = p(x)
        trace.append((m["min_logdec"], m["power_loss_w"]))
        return -_penalised(m, budget_w)

    gp_minimize(f, [tuple(b) for b in p.bounds], n_calls=budget, random_state=seed)
    return trace


def searchers():
    out = {"ours (BO, log-EI)": run_ours, "random": run_random, "Sobol": run_sobol,
           "Optuna TPE": run_tpe, "Optuna GPSampler": run_optuna_gp}
    try:
        import skopt  # noqa: F401
        out["skopt gp_minimize"] = run_skopt
    except ImportError:
        print("scikit-optimize is not installed: gp_minimize left out")
    return out


# ------------------------------------------------------------------ figures
def best_so_far(trace, budget_w):
    v = np.array([t[0] for t in trace])
    if budget_w is not None:
        v = np.where(np.array([t[1] for t in trace]) <= budget_w, v, -np.inf)
    return np.maximum.accumulate(v)


def fmt_med(a, digits=3):
    a = np.asarray(a, dtype=float)
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    f = (lambda x: f"{x:.{digits}f}") if digits else (lambda x: f"{x:.0f}")
    return f"{f(med)} [{f(q1)}, {f(q3)}]"


def fmt_evals(n, budget):
    a = np.array([x if x is not None else np.inf for x in n], dtype=float)
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    s = lambda x: f">{budget}" if not np.isfinite(x) else f"{x:.0f}"  # noqa: E731
    return f"{s(med)} [{s(q1)}, {s(q3)}] ({int(np.isfinite(a).sum())}/{len(a)} reached)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--budget", type=int, default=40)
    ap.add_argument("--problems", default="a,b,c,d")
    ap.add_argument("--note", default="", help="a line to add to the RESULTS.md section")
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    CACHE.mkdir(exist_ok=True)
    probs = make_problems(args.problems.split(","))
    meth = searchers()
    lines = [f"Budget {args.budget} evaluations, {args.seeds} seeds (0..{args.seeds - 1}); median [IQR]. "
             f"'to 0.005': evaluations until the best feasible min log dec is within 0.005 of the dense-grid "
             "optimum. Machine shared with 5 other engineers' jobs (loaded): wall times are indicative only.", ""]
    if args.note:
        lines += [args.note, ""]
    t_all = time.perf_counter()
    with EvaluationStore(CACHE / "bench_search.db") as st:
        for key, pr in probs.items():
            p = pr["p"]
            budget_w = nominal_power(p) if pr["constrained"] else None
            t0 = time.perf_counter()
            RX, rows = reference_grid(p, pr["grid"], st, progress=True)
            v = np.array([r["min_logdec"] for r in rows])
            P = np.array([r["power_loss_w"] for r in rows])
            feas = np.ones_like(v, bool) if budget_w is None else P <= budget_w
            i = int(np.argmax(np.where(feas, v, -np.inf)))
            opt_v, opt_x = float(v[i]), RX[i]
            where = _where(opt_x, p.bounds)
            active = "" if budget_w is None else (
                f"; power budget {budget_w:.1f} W " + ("active" if not (P[int(np.argmax(v))] <= budget_w) else
                                                      "not active (the unconstrained optimum is feasible)"))
            print(f"{pr['label']}: dense grid {pr['grid']}^{len(p.names)} in {time.perf_counter() - t0:.0f} s, "
                  f"optimum {opt_v:.4f} at {dict(zip(p.names, np.round(opt_x, 4)))} ({where}){active}")
            lines += [f"### {pr['label']}", "",
                      f"Dense-grid optimum ({pr['grid']} levels per parameter, {len(rows)} points): min log dec "
                      f"{opt_v:.4f} at " + ", ".join(f"{n} = {a:.3f}" for n, a in zip(p.names, opt_x))
                      + f" — {where} of the box{active}.", "",
                      "| method | evals to 0.005 | regret @10 | regret @20 | regret @40 | wall s/run |",
                      "|---|---|---|---|---|---|"]
            for name, fn in meth.items():
                reach, reg, walls = [], {10: [], 20: [], 40: []}, []
                for seed in range(args.seeds):
                    t1 = time.perf_counter()
                    trace = fn(p, args.budget, seed, budget_w)
                    walls.append(time.perf_counter() - t1)
                    bsf = best_so_far(trace, budget_w)
                    ok = np.flatnonzero(bsf >= opt_v - TOL)
                    reach.append(int(ok[0]) + 1 if ok.size else None)
                    for n in reg:
                        k = min(n, len(bsf)) - 1
                        reg[n].append(opt_v - bsf[k] if np.isfinite(bsf[k]) else np.inf)
                row = (f"| {name} | {fmt_evals(reach, args.budget)} | {fmt_med(reg[10])} | {fmt_med(reg[20])} | "
                       f"{fmt_med(reg[40])} | {np.median(walls):.1f} |")
                print(row, flush=True)
                lines.append(row)
            lines.append("")
    lines.append(f"Total wall time {time.perf_counter() - t_all:.0f} s.")
    record("bench_search: design search on the linear screen (BO vs random, Sobol, Optuna, skopt)", lines)


if __name__ == "__main__":
    main()
