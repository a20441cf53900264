"""``frb optimize`` and ``frb surrogate fit|check`` (registered through the "frbenv.commands" entry points in pyproject.toml)."""
from __future__ import annotations

import argparse
import collections
import sys
import warnings
from pathlib import Path

from frbenv.cli.common import FidelityAction
from frbenv.infra.jsonout import dumps_strict, emit

from ._common import BoundWarning

__all__ = ["register"]


def _floats(text: str) -> list[float]:
    try:
        return [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _names(text: str) -> list[str]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected comma-separated parameter names")
    return names


def register(sub) -> None:
    """Add ``frb optimize`` and ``frb surrogate`` to the ``frb`` subparsers ``sub`` (an entry point of
    the "frbenv.commands" group)."""
    from frbenv.cli.common import add_design_argument

    from .design_loop import METHODS

    p = sub.add_parser(
        "optimize", help="design search: BO, robust, multi-fidelity, constrained, Pareto, random, grid",
        description=(
            "Search the design space (default: inner x outer clearance multipliers) for the largest minimum "
            "log decrement at one speed (default: the design's top speed). Every evaluation is written to the "
            "SQLite store (--store) as it completes; --resume continues an interrupted campaign. Writes "
            "convergence.png (best so far vs evaluations, dense-grid optimum as a line), map.png (evaluated "
            "points over the dense-grid map), summary.json and evaluations.csv to --out. Methods: bo (GP + "
            "log-EI), robust (StableOPT over a +-tolerance box; reports the robust design and its MM, MX, XM, "
            "XX corners, first letter = first parameter, M = -tolerance, X = +tolerance), multifidelity "
            "(linear BO, then run-ups of top and contrasting candidates, AR(1) co-kriging, recommendation "
            "checked by a run-up; reports the rank correlation of linear log dec and run-up amplitude), "
            "constrained (friction power <= --power-budget), pareto (log dec vs power loss), random, grid. "
            "--fidelity steady searches on the nonlinear model instead: the settled whirl swept up the speed "
            "range (the metric and store key of 'frb map --fidelity steady'), minimising its p-p at the top "
            "speed (--over top) or the largest over the sweep (--over range); a film contact is infeasible "
            "(methods bo = constrained BO on the largest film eccentricity, robust = the same BO on the worst "
            "case over each design's +-tolerance box, kept inside the bounds (2^d + 1 steady points a design), "
            "mfbo = linear screen + co-kriging, random, grid; --levels N restricts "
            "the search to an N-level grid; --tolerance checks the best design's tolerance corners and says "
            "whether the box leaves the bounds). An optimum on a search bound is warned about."))
    add_design_argument(p)
    p.add_argument("--method", choices=METHODS + ("mfbo",), default="bo",
                   help="search method (default bo; mfbo only with --fidelity steady)")
    p.add_argument("--fidelity", choices=("linear", "steady", "nonlinear"), default="linear", action=FidelityAction,
                   help="linear: min log dec of the linear screen (default); steady: the settled whirl of the "
                        "nonlinear model (nonlinear: its deprecated name)")
    p.add_argument("--over", choices=("top", "range"), default="range",
                   help="steady: the largest settled whirl over the operating range (default: the top speed's, "
                        "then the run-down through the sweep speeds, each measured or shown to be smaller; "
                        "1.9-2.4x the cost of top) or the p-p at the top speed only (top)")
    p.add_argument("--sweep", type=_floats, default=None, metavar="F1,F2,...,1",
                   help="steady: sweep speeds as fractions of the top speed, rising, ending at 1 "
                        "(default 0.25,0.4,0.55,0.7,0.85,1)")
    p.add_argument("--station", default="compressor_nose", help="steady: the station whose orbit counts")
    p.add_argument("--bearing-type", choices=("floating_ring", "semi_floating"), default=None,
                   help="every ring bearing floating or semi-floating (ring spin 0, squeeze-film outer film), "
                        "same geometry (default: as the design file says)")
    p.add_argument("--thermal", choices=("off", "lumped"), default=None,
                   help="the lumped thermal model of the floating rings on or off (default: as the design file says)")
    p.add_argument("--levels", type=int, default=0,
                   help="steady: restrict proposals to a grid of this many levels per parameter (default 0: none)")
    p.add_argument("--budget", type=int, default=30, help="linear evaluations of the campaign (default 30)")
    p.add_argument("--params", type=_names, default=["inner", "outer"],
                   help="comma-separated design parameters (frbenv.model.parameters; default inner,outer)")
    p.add_argument("--bounds", type=_floats, default=None,
                   help="low,high per parameter, flattened (default: the parameters' default ranges)")
    p.add_argument("--speed-rpm", type=float, default=None, help="speed of the linear screen (default: top speed)")
    p.add_argument("--store", default="runs.db", help="SQLite evaluation store (default runs.db)")
    p.add_argument("--campaign", default=None, help="campaign name in the store (default optimize-METHOD-sSEED)")
    p.add_argument("--resume", action="store_true", help="continue the campaign from its stored evaluations")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--workers", type=int, default=1,
                   help="parallel linear evaluations in worker processes (default 1; the reference grid uses them "
                        "too; multifidelity run-ups run one after another)")
    p.add_argument("--dask", default=None, metavar="ADDRESS",
                   help='evaluate the linear batches on Dask: "local" (a LocalCluster on loopback) or '
                        'tcp://host:8786 (the reference grid and multifidelity run-ups stay local)')
    p.add_argument("--tolerance", type=_floats, default=None,
                   help="robust: +- tolerance per parameter, one value or one per parameter (default 0.05)")
    p.add_argument("--power-budget", default="nominal",
                   help="constrained: friction power limit in W, or 'nominal' (the nominal design's; default)")
    p.add_argument("--runups", type=int, default=6,
                   help="multifidelity: run-ups of candidates (half top, half contrasting; default 6)")
    p.add_argument("--runup-duration", type=float, default=0.1,
                   help="multifidelity: run-up duration, s, over the top 10%% of the speed (default 0.1)")
    p.add_argument("--unbalance-scale", type=float, default=0.25,
                   help="multifidelity: unbalance scale of the run-ups (default 0.25, as the paper)")
    p.add_argument("--reference-grid", type=int, default=None,
                   help="levels per parameter of the dense reference grid (default 21 in 2-D, else 0 = none)")
    p.add_argument("--out", default="optimize_out", help="output directory (default optimize_out)")
    p.add_argument("--json", action="store_true", help="print the JSON summary")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_optimize)

    s = sub.add_parser("surrogate", help="fit or check a GP surrogate of the min log dec",
                       description="GP surrogates (Matern 5/2, one length scale per input, small white noise) "
                                   "of the minimum log decrement.")
    ss = s.add_subparsers(dest="surrogate_command", required=True, metavar="ACTION")
    f = ss.add_parser("fit", help="fit a GP on log-dec maps (NPZ) or on a store's linear evaluations",
                      description="Fit a GP surrogate on one or more log-dec maps (frb map ... logdec_map.npz; "
                                  "several maps at several speeds make speed_rpm an input) or on the linear "
                                  "evaluations of an evaluation store (.db/.sqlite), then print its k-fold "
                                  "cross-validated error and save it with its metadata (NPZ of plain arrays + "
                                  "JSON; never a pickle).")
    f.add_argument("sources", nargs="+", help="MAP.npz file(s) or one STORE.db")
    f.add_argument("--speeds", type=_floats, default=None,
                   help="keep only these speeds, rpm (comma-separated; maps or store records)")
    f.add_argument("--campaign", default=None, help="store: only this campaign's evaluations")
    f.add_argument("--design-hash", default=None, metavar="HASH",
                   help="store: only the evaluations of this design (its hash, or a unique prefix of it, "
                        "or its name); needed when the store holds several designs")
    f.add_argument("--cv", type=int, default=5, help="folds of the cross-validation report (default 5; 0 = none)")
    f.add_argument("--max-samples", type=int, default=300,
                   help="fit on a space-filling subset of at most this many points that keeps the best one "
                        "(exact GPs cost O(n^3); default 300, 0 = all)")
    f.add_argument("--seed", type=int, default=0, help="random seed of the optimiser restarts (default 0)")
    f.add_argument("--out", required=True, help="model file to write (e.g. model.npz)")
    f.add_argument("--json", action="store_true", help="print the fit report as JSON")
    f.set_defaults(func=cmd_surrogate_fit)
    c = ss.add_parser("check", help="held-out error and a parity plot of a saved surrogate",
                      description="k-fold cross-validation of a saved surrogate on its own training data "
                                  "(refits per fold): RMSE, MAE, max error, R2, +-2 sigma coverage, and parity.png.")
    c.add_argument("model", help="model file written by 'frb surrogate fit'")
    c.add_argument("--cv", type=int, default=5, help="folds (default 5)")
    c.add_argument("--out", default="surrogate_check", help="directory for parity.png and check.json")
    c.add_argument("--json", action="store_true", help="print the report as JSON")
    c.set_defaults(func=cmd_surrogate_check)


def _design(args):
    """The design of the command line with its --bearing-type and --thermal settings."""
    from frbenv.cli.common import design_from_args
    from frbenv.model.variants import with_bearing_options
    return with_bearing_options(design_from_args(args), bearing_type=args.bearing_type, thermal=args.thermal)


def _bounds(args):
    if args.bounds is None:
        return None
    if len(args.bounds) != 2 * len(args.params):
        raise ValueError(f"--bounds needs low,high for each of {len(args.params)} parameter(s), "
                         f"got {len(args.bounds)} numbers")
    return list(zip(args.bounds[0::2], args.bounds[1::2]))


def _store_path(text: str) -> Path:
    """``--store`` as a path whose folder exists (created if missing), or a one-line error naming it."""
    store = Path(text)
    try:
        store.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OSError(f"--store {text}: cannot create its folder {str(store.parent)!r} ({exc.strerror})") from None
    return store


def cmd_optimize_nonlinear(args) -> int:

    from .nonlinear_loop import NONLINEAR_METHODS, SteadyProblem, run_nonlinear_campaign
    if args.method not in NONLINEAR_METHODS:
        raise ValueError(f"--fidelity steady takes --method {', '.join(NONLINEAR_METHODS)}, got {args.method!r}")
    kw = {"over": args.over, "station": args.station}
    if args.sweep is not None:
        kw["fractions"] = tuple(args.sweep)
        f = kw["fractions"]
        if not f or f[-1] != 1.0 or any(not 0 < v <= 1 for v in f) or any(b <= a for a, b in zip(f, f[1:])):
            raise ValueError(f"--sweep must rise strictly in (0, 1] and end at 1, got {args.sweep}")
    problem = SteadyProblem.make(_design(args), args.params, _bounds(args), args.speed_rpm, **kw)
    tol = args.tolerance if args.tolerance is not None or args.method != "robust" else [0.05]
    if tol is not None and len(tol) not in (1, len(args.params)):
        raise ValueError(f"--tolerance needs one value or one per parameter ({len(args.params)}), got {len(tol)}")
    store = _store_path(args.store)
    with warnings.catch_warnings():          # stated below, in words (and in the JSON's on_bounds)
        warnings.simplefilter("ignore", BoundWarning)
        s = run_nonlinear_campaign(problem, method=args.method, budget=args.budget, store=str(store),
                                   campaign=args.campaign, resume=args.resume, seed=args.seed, levels=args.levels,
                                   tolerance=(tol[0] if tol and len(tol) == 1 else tol) or 0.0, out=args.out,
                                   progress=not args.quiet)
    if args.json:
        emit(s)
        return 0
    print(f"steady {args.method}: {s['evaluations']} evaluations ({s['resumed_from']} resumed, "
          f"{s['n_contact']} contact) in {s['wall_s']:.1f} s -> {args.out}/")
    b = s["best"]
    if b is None:
        print("no feasible design: every evaluated point touched a film")
    else:
        print("best: " + ", ".join(f"{n} = {b[n]:.4f}" for n in args.params)
              + f": settled whirl {b['amplitude_um']:.1f} µm p-p ({args.over}), max film eccentricity "
                f"{b['max_eccentricity']:.3f}, first Hopf {b['first_hopf_rpm']:.0f} rpm")
    if "tolerance_check" in s:
        t = s["tolerance_check"]
        worst = t["worst_amplitude_um"]
        print(f"tolerance box {t['tolerance']}: " + ("contact at a corner" if worst is None
                                                     else f"worst corner {worst:.1f} µm p-p")
              + ("" if t["inside_bounds"] else f" (the box leaves the search bounds: {'; '.join(t['outside_bounds'])})"))
    for b in s.get("on_bounds") or ():
        print(f"warning: the optimum sits on the search bound {b}: the true optimum may lie beyond; widen --bounds",
              file=sys.stderr)
    return 0


def cmd_optimize(args) -> int:

    from .design_loop import run_design_campaign
    from .problems import LinearProblem

    if args.fidelity == "steady":
        return cmd_optimize_nonlinear(args)
    if args.method == "mfbo":
        raise ValueError("--method mfbo is the steady fidelity's multi-fidelity loop: add --fidelity steady "
                         "(the linear fidelity's is --method multifidelity)")
    bounds = _bounds(args)
    problem = LinearProblem.make(_design(args), args.params, bounds, args.speed_rpm)
    tol = args.tolerance or [0.05]
    if len(tol) not in (1, len(args.params)):
        raise ValueError(f"--tolerance needs one value or one per parameter ({len(args.params)}), got {len(tol)}")
    tol = tol[0] if len(tol) == 1 else tol
    power = args.power_budget
    if power != "nominal":
        try:
            power = float(power)
        except ValueError:
            raise ValueError(f"--power-budget must be 'nominal' or a power in W, got {power!r}") from None
    if args.runups < 3 and args.method == "multifidelity":
        raise ValueError(f"--runups must be >= 3 (rank correlation and co-kriging), got {args.runups}")
    store = _store_path(args.store)
    with warnings.catch_warnings():          # stated below, in words (and in the JSON's on_bounds)
        warnings.simplefilter("ignore", BoundWarning)
        summary = run_design_campaign(problem, method=args.method, budget=args.budget, store=str(store),
                                      campaign=args.campaign, resume=args.resume, seed=args.seed,
                                      workers=args.workers, dask=args.dask,
                                      tolerance=tol, power_budget=power, n_runups=args.runups,
                                      runup_duration_s=args.runup_duration, runup_unbalance=args.unbalance_scale,
                                      reference_points=args.reference_grid, out=args.out, progress=not args.quiet)
    if args.json:
        emit(summary)
        return 0
    b = summary["best"]
    names = args.params
    print(f"{args.method}: {summary['evaluations']} evaluations ({summary['resumed_from']} resumed) in "
          f"{summary['wall_s']:.1f} s -> {args.out}/")
    print("best: " + ", ".join(f"{n} = {b[n]:.4f}" for n in names) + f": value {b['value']:.4f}"
          + (f" ({summary['location']})" if "location" in summary else ""))
    if "reference" in summary:
        r = summary["reference"]
        print("dense-grid optimum: " + ", ".join(f"{n} = {r['best'][n]:.4f}" for n in names)
              + f": {r['best']['value']:.4f} ({r['location']})")
    if "robust" in summary:
        r = summary["robust"]
        print(f"robust design, tolerance {r['tolerance']}: worst corner {r['worst_corner']} "
              f"= {r['measured_worst_case']:.4f}")
        for k, v in r["measured"].items():
            print(f"  {k:>6}: " + ", ".join(f"{n} = {r['corners'][k][n]:.4f}" for n in names) + f": {v:.4f}")
    for bound in summary.get("on_bounds") or ():
        print(f"warning: the optimum sits on the search bound {bound}: the true optimum may lie beyond; widen "
              "--bounds", file=sys.stderr)
    if "multifidelity" in summary:
        m = summary["multifidelity"]
        print(f"run-ups: {len(m['runups'])} ({m['n_contact']} with contact); rank correlation linear log dec vs "
              f"run-up amplitude: {m.get('spearman_logdec_vs_amplitude')}; rho = {m.get('rho')}")
        if "recommendation" in m:
            rec = m["recommendation"]
            print("recommended: " + ", ".join(f"{n} = {rec[n]:.4f}" for n in names)
                  + f": amplitude {rec['amplitude_pp_m'] * 1e6 if rec['amplitude_pp_m'] else float('nan'):.1f} µm pp")
    if "pareto_front" in summary:
        print(f"Pareto front: {len(summary['pareto_front'])} designs")
    return 0


def _record_design(r) -> str:
    """What design a stored linear evaluation is of: its ``design_hash`` field, else ``name:NAME``."""
    h = r.design.get("design_hash")
    if isinstance(h, str) and h:
        return h
    name = r.design.get("name")
    return f"name:{name}" if isinstance(name, str) and name else "unidentified"


def _designs_listing(st, rows, campaign) -> str:
    """The designs among ``rows`` with their counts and campaigns, for a message."""
    counts = collections.Counter(row[3] for row in rows)
    keys = {row[4]: row[3] for row in rows}
    campaigns = collections.defaultdict(set)
    for c in ([st.campaign(campaign)] if campaign else st.campaigns()):
        for r in st.records(fidelity="linear", campaign=c.name):
            if r.key in keys:
                campaigns[keys[r.key]].add(c.name)
    return "; ".join(f"{d if d.startswith(('name:', 'unidentified')) else d[:12]}: {n} evaluation(s)"
                     + (f" (campaigns {', '.join(sorted(campaigns[d]))})" if campaigns[d] else "")
                     for d, n in counts.most_common())


def _fit_from_store(path, speeds, campaign, seed, max_samples=300, design_hash=None):
    from frbenv.infra.store import EvaluationStore

    from .gp import GPSurrogate
    from .problems import linear_view

    with EvaluationStore(path) as st:
        recs = st.records(fidelity="linear", campaign=campaign)
        rows = []
        for r in recs:
            if not isinstance(r.metrics, dict) or "min_logdec" not in r.metrics:
                continue
            params = {k: v for k, v in r.design.items() if k != "design_hash" and isinstance(v, (int, float))}
            if not params:
                continue
            rows.append((params, float(r.settings.get("speed_rpm", float("nan"))),
                         linear_view(r.metrics)["min_logdec"], _record_design(r), r.key))
        if speeds is not None:
            rows = [r for r in rows if any(abs(r[1] - s) <= 1e-6 * s for s in speeds)]
        where = ((f" in campaign {campaign!r}" if campaign else "") + (f" at speeds {speeds}" if speeds else ""))
        if not rows:
            raise ValueError(f"{path}: no linear evaluations with named design parameters{where}")
        designs = sorted({r[3] for r in rows})
        if design_hash is not None:
            chosen = [d for d in designs if d.startswith(design_hash) or d == f"name:{design_hash}"]
            if len(chosen) != 1:
                raise ValueError(f"{path}: --design-hash {design_hash!r} matches "
                                 f"{'no' if not chosen else len(chosen)} of the designs of its linear "
                                 f"evaluations{where}: {_designs_listing(st, rows, campaign)}")
            rows = [r for r in rows if r[3] == chosen[0]]
        elif len(designs) > 1:
            raise ValueError(f"{path} holds linear evaluations of {len(designs)} designs{where} "
                             f"(design hash: count): {_designs_listing(st, rows, campaign)}; a surrogate "
                             "fits one design: choose it with --design-hash HASH (a unique prefix is enough) "
                             "or --campaign NAME")
    design = rows[0][3]
    groups = collections.Counter(tuple(sorted(r[0])) for r in rows)     # old and new key layouts
    names = list(groups.most_common(1)[0][0])
    rows = [r for r in rows if sorted(r[0]) == names]
    # the linear point key names every design parameter (frbenv.model.identity): fit the varied ones
    varied = [n for n in names if len({r[0][n] for r in rows}) > 1]
    names = varied or names[:1]
    distinct_speeds = sorted({r[1] for r in rows})
    with_speed = len(distinct_speeds) > 1
    inputs = names + (["speed_rpm"] if with_speed else [])
    recs = [{"x": [r[0][n] for n in names] + ([r[1]] if with_speed else []), "y": r[2]} for r in rows]
    model = GPSurrogate.fit_records(recs, input_names=inputs, random_state=seed, max_samples=max_samples)
    model.metadata_.update(source="store", store=str(path), campaign=campaign, speed_rpm=distinct_speeds,
                           design_hash=design)
    return model


def cmd_surrogate_fit(args) -> int:
    import warnings

    from sklearn.exceptions import ConvergenceWarning

    from .gp import GPSurrogate

    srcs = [Path(s) for s in args.sources]
    for s in srcs:
        if not s.is_file():
            raise FileNotFoundError(f"{s}: no such file")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        if all(s.suffix == ".npz" for s in srcs):
            from frbenv.linear import LogDecMap
            maps = [LogDecMap.load(s) for s in srcs]
            if args.speeds is not None:
                maps = [m for m in maps if any(abs(m.speed_rpm - v) <= 1e-6 * v for v in args.speeds)]
                if not maps:
                    raise ValueError(f"no map at speeds {args.speeds}")
            model = GPSurrogate.fit_map(maps if len(maps) > 1 else maps[0], nonfinite="drop", random_state=args.seed,
                                        max_samples=args.max_samples or None)
            model.metadata_["files"] = [str(s) for s in srcs]
        elif len(srcs) == 1:
            model = _fit_from_store(srcs[0], args.speeds, args.campaign, args.seed, args.max_samples or None,
                                    getattr(args, "design_hash", None))
        else:
            raise ValueError("sources must be MAP.npz file(s) or one store file (.db/.sqlite)")
        report = model.cross_validate(k=min(args.cv, len(model.y_train_))) if args.cv else None
    if report is not None:
        model.metadata_["cross_validation"] = report.as_dict()
    out = model.save(args.out)
    info = {"model": str(out), "inputs": list(model.input_names_), "n_samples": int(len(model.y_train_)),
            "length_scales": model.length_scales_.tolist(), "cross_validation": report.as_dict() if report else None}
    if args.json:
        emit(info)
    else:
        print(f"GP on {info['n_samples']} samples, inputs {', '.join(info['inputs'])} -> {out}")
        if report is not None:
            print(report)
    return 0


def cmd_surrogate_check(args) -> int:
    import warnings

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from sklearn.exceptions import ConvergenceWarning

    from .gp import load

    model = load(args.model)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        rep = model.cross_validate(k=min(args.cv, len(model.y_train_)))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(4.8, 4.5))
    ax.errorbar(rep.y_true, rep.y_pred, yerr=2 * rep.y_std, fmt="o", ms=3, elinewidth=0.6, alpha=0.7,
                label="held-out ± 2σ")
    lo, hi = float(np.min(rep.y_true)), float(np.max(rep.y_true))
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    ax.set_xlabel("true min log dec")
    ax.set_ylabel("predicted (held out)")
    ax.set_title(f"{rep.k}-fold: RMSE {rep.rmse:.3g}, R² {rep.r2:.4f}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "parity.png", dpi=120)
    plt.close(fig)
    info = {"model": str(args.model), "inputs": list(model.input_names_), "metadata": model.metadata_,
            **rep.as_dict()}
    (out / "check.json").write_text(dumps_strict(info, indent=2, default=str))
    if args.json:
        emit(info)
    else:
        print(f"{args.model}: {rep}")
        print(f"wrote {out / 'parity.png'}, {out / 'check.json'}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    from frbenv.cli import main
    sys.exit(main())
