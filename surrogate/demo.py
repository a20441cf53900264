"""`frb demo`: the paper's whole method end to end on one design (default: the embedded baseline).

1. linear log-dec map over the inner/outer clearance plane at top speed (paper Fig. 3);
2. a surrogate-driven (Gaussian-process Bayesian) search of the stable region on the linear screen;
3. six points with marked differences in log dec → nonlinear run-ups → displacement-vs-speed overlay
   (Fig. 4) and the rank correlation between linear min log dec and nonlinear top-speed amplitude;
4. a robust design over its clearance tolerance box, with run-ups, waterfalls and regime summaries at
   the box corners MM, MX, XM, XX (first letter inner, second outer; M = minimum, X = maximum; Figs. 5–6);
5. ``report.md`` and a self-contained ``report.html`` with every figure, table and setting.

Application layer, like the CLI: it drives the physics core (frbenv) and the search loops
(``surrogate``, imported on use). Every evaluation goes into ``OUT/evaluations.db``
(`frbenv.infra.store.EvaluationStore`), so a re-run — or a run resumed after a kill — reads back
what was already computed instead of recomputing it.
"""
from __future__ import annotations

import base64
import dataclasses
import html
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frbenv.model.design import Design, load_design
from frbenv.model.parameters import PARAMETERS
from frbenv.infra.jsonout import dumps_strict

__all__ = ["DemoSettings", "QUICK", "run_demo"]

#: The paper's clearance domain (multipliers of the nominal clearances).
INNER_RANGE = PARAMETERS["inner"].default_range
OUTER_RANGE = PARAMETERS["outer"].default_range


@dataclass(frozen=True)
class DemoSettings:
    """Everything that changes the demo's results (written into the report).

    Clearances are multipliers of the design's nominal clearances; speeds in rpm; ``tolerance``
    is the ± half-width of the tolerance box in the same multipliers.
    """

    grid: int = 41                    # map points per axis
    speed_rpm: float | None = None    # screening speed (default: the design's max_speed_rpm)
    search_budget: int = 30           # linear evaluations of the Bayesian search
    robust_budget: int = 30           # linear evaluations of the robust search (plus box corners)
    n_points: int = 6                 # run-ups of contrasting points (step 3)
    start_rpm: float = 10_000.0
    stop_rpm: float | None = None     # default: the screening speed
    duration_s: float = 2.0           # simulated run-up time, s
    unbalance_scale: float = 0.25     # the paper screens with a quarter of the unbalance limits
    tolerance: float = 0.1            # ± clearance multiplier of the tolerance box
    rtol: float = 1e-6
    seed: int = 0
    nonlinear_grid: int = 9           # nonlinear map points per axis (step 5)
    bifurcation_branches: bool = False  # step 5: also trace the whirl branch (minutes; default: Hopf points + sweeps)
    workers: int | None = None        # worker processes for the map and the run-ups
    dask: str | None = None           # "local" or a scheduler address: map and run-ups on Dask
    quick: bool = False

    def __post_init__(self):
        for name in ("grid", "search_budget", "robust_budget", "n_points"):
            if int(getattr(self, name)) < 2:
                raise ValueError(f"{name} must be >= 2, got {getattr(self, name)!r}")
        for name in ("duration_s", "start_rpm", "unbalance_scale", "tolerance", "rtol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        span = min(INNER_RANGE[1] - INNER_RANGE[0], OUTER_RANGE[1] - OUTER_RANGE[0])
        if 2 * self.tolerance >= span:
            raise ValueError(f"tolerance ±{self.tolerance} does not fit in the clearance domain (width {span:.2f})")


#: `frb demo --quick`: coarse maps, small budgets and short (0.3 s) run-ups: about 1 min instead of 5.
QUICK = DemoSettings(grid=9, search_budget=10, robust_budget=10, duration_s=0.3, nonlinear_grid=3,
                     bifurcation_branches=False, quick=True)


class _Log:
    def __init__(self, verbose: bool):
        self.verbose = verbose
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if self.verbose:
            print(f"[{time.perf_counter() - self.t0:6.1f} s] {msg}", flush=True)


def _linear_objective(design: Design, speed_rpm: float, store, campaign: str):
    """x = (inner, outer) → min log dec at ``speed_rpm``, every evaluation stored."""
    from frbenv.linear import evaluate_point
    from frbenv.linear.system import LinearModel
    from frbenv.model.identity import linear_point_spec

    def objective(x) -> float:
        values = {"inner": float(x[0]), "outer": float(x[1])}
        spec = linear_point_spec(design, values, speed_rpm, model=LinearModel())   # the maps' and envs' key
        metrics = store.evaluate(*spec, lambda: dataclasses.asdict(evaluate_point(design, values, speed_rpm)),
                                 campaign=campaign)
        return float(metrics["min_logdec"])
    return objective


def _pick_contrasting(result, n: int) -> list[tuple[float, float, float]]:
    """``n`` grid points spread evenly in rank of min log dec (lowest to highest), as (inner, outer, δ)."""
    z = result.min_logdec
    order = np.argsort(z, axis=None)
    picks = np.unique(np.round(np.linspace(0, order.size - 1, n)).astype(int))
    out = []
    for k in order[picks]:
        i, j = np.unravel_index(k, z.shape)
        out.append((float(result.x[i]), float(result.y[j]), float(z[i, j])))
    return out


@dataclass
class _Demo:
    """What every stage of the demo shares: the design, settings, output folder, store and report."""

    design: Design
    settings: DemoSettings
    out: Path
    store: object
    log: _Log
    speed_rpm: float
    stop_rpm: float
    campaign_tag: str                                   # design hash: campaigns never mix designs
    figures: list = dataclasses.field(default_factory=list)
    timings: dict = dataclasses.field(default_factory=dict)

    def save(self, fig, name: str, caption: str, dpi: int = 110) -> None:
        import matplotlib.pyplot as plt
        fig.savefig(self.out / name, dpi=dpi)
        plt.close(fig)
        self.figures.append((name, caption))

    def runup_settings(self):
        from frbenv.evaluation.runups import RunUpSettings
        s = self.settings
        return RunUpSettings(start_rpm=s.start_rpm, stop_rpm=self.stop_rpm, duration_s=s.duration_s,
                             unbalance_scale=s.unbalance_scale, rtol=s.rtol)


def run_demo(out_dir="frb-demo", design: Design | None = None, settings: DemoSettings = DemoSettings(), *,
             verbose: bool = True) -> dict:
    """Run the whole method and write figures, tables, ``summary.json``, ``report.md`` and ``report.html``.

    Returns the summary dictionary (also written as ``summary.json``).
    """
    import warnings

    import matplotlib
    matplotlib.use("Agg")
    from sklearn.exceptions import ConvergenceWarning

    from frbenv.infra.store import EvaluationStore
    from frbenv.linear import warm_up

    design = load_design() if design is None else design
    s = settings
    speed = float(s.speed_rpm or design.max_speed_rpm)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "runups").mkdir(exist_ok=True)
    t_all = time.perf_counter()
    warm_up()
    with EvaluationStore(out / "evaluations.db") as store, warnings.catch_warnings():
        # GP hyperparameters at their bounds on the first few points: expected, not news
        warnings.simplefilter("ignore", ConvergenceWarning)
        demo = _Demo(design, s, out, store, _Log(verbose), speed, float(s.stop_rpm or speed), design.hash[:12])
        lmap, map_summary = _stage_map(demo)
        search = _stage_search(demo, lmap, map_summary)
        rows, rank_correlation = _stage_runups(demo, lmap)
        robust, corners = _stage_robust(demo)
        landscape = _stage_landscape(demo, robust)
    timings = demo.timings
    timings["total_s"] = time.perf_counter() - t_all
    summary = {"design": design.name, "design_hash": design.hash, "speed_rpm": speed,
               "settings": dataclasses.asdict(s), "map": map_summary, "search": search,
               "runups": rows, "rank_correlation": rank_correlation,
               "robust": robust, "corners": corners, "landscape": landscape, "timings_s": timings,
               "figures": [f for f, _ in demo.figures]}
    (out / "summary.json").write_text(dumps_strict(summary, indent=2, default=_json_default))
    md = _report_markdown(summary, demo.figures)
    (out / "report.md").write_text(md)
    (out / "report.html").write_text(_report_html(summary, demo.figures, out))
    demo.log(f"done in {timings['total_s']:.0f} s -> {out}/report.html")
    return summary


def _stage_map(demo: _Demo):
    """1. The linear log-dec map at the screening speed (read back from ``logdec_map.npz`` when it
    is of the same design, speed and grid)."""
    from frbenv import plots
    from frbenv.linear import LogDecMap, logdec_map
    s, t0 = demo.settings, time.perf_counter()
    demo.log(f"1/5 linear log-dec map {s.grid}x{s.grid} at {demo.speed_rpm / 1000:g} krpm")
    inner = np.linspace(*INNER_RANGE, s.grid)
    outer = np.linspace(*OUTER_RANGE, s.grid)
    cached = demo.out / "logdec_map.npz"
    lmap = None
    if cached.exists():
        old = LogDecMap.load(cached)
        if (old.design_hash == demo.design.hash and old.speed_rpm == demo.speed_rpm and np.array_equal(old.x, inner)
                and np.array_equal(old.y, outer)):
            lmap = old
    if lmap is None:
        lmap = logdec_map(demo.design, inner=inner, outer=outer, speed_rpm=demo.speed_rpm, workers=s.workers,
                          dask=s.dask, progress=demo.log.verbose)
        lmap.save(cached)
    lmap.to_csv(demo.out / "logdec_map.csv")
    demo.save(plots.logdec_map(lmap), "fig3_logdec_map.png", "Minimum log decrement at top speed (paper Fig. 3)")
    demo.save(plots.family_maps(lmap), "logdec_families.png", "Minimum log decrement per mode family", dpi=100)
    demo.timings["map_s"] = time.perf_counter() - t0
    return lmap, lmap.summary()


def _stage_search(demo: _Demo, lmap, map_summary: dict) -> dict:
    """2. A GP Bayesian search of the stable region on the linear screen, against the grid optimum."""
    import matplotlib.pyplot as plt

    import surrogate
    from frbenv import plots
    s, t0 = demo.settings, time.perf_counter()
    demo.log(f"2/5 Bayesian search of the stable region ({s.search_budget} linear evaluations)")
    bounds = np.array([INNER_RANGE, OUTER_RANGE])
    objective = _linear_objective(demo.design, demo.speed_rpm, demo.store, f"demo-bo-{demo.campaign_tag}")
    bo = surrogate.optimize(objective, bounds, method="bo", budget=s.search_budget, seed=s.seed,
                            names=("inner", "outer"))
    ys = np.array([e.y for e in bo.history], dtype=float)
    xs = np.array([e.x for e in bo.history], dtype=float)
    best_so_far = np.maximum.accumulate(ys)
    fig, ax = plt.subplots(figsize=(6.5, 4.2), layout="constrained")
    ax.plot(np.arange(1, len(ys) + 1), best_so_far, "o-", label="Bayesian search, best so far")
    ax.axhline(map_summary["best"]["value"], color="k", ls="--", label=f"{s.grid}x{s.grid} grid optimum")
    ax.set_xlabel("linear evaluations")
    ax.set_ylabel("min log dec at top speed")
    ax.legend()
    demo.save(fig, "search_convergence.png", "Bayesian search: best value so far vs linear evaluations")
    demo.save(plots.logdec_map(lmap, points=xs, title="Evaluated points of the Bayesian search"),
              "search_points.png", "Points evaluated by the search on the map", dpi=100)
    demo.timings["search_s"] = time.perf_counter() - t0
    return {"best": bo.best, "evaluations": bo.n_evaluations, "grid_best": map_summary["best"],
            "grid_evaluations": int(lmap.min_logdec.size),
            "gap_to_grid_best": float(map_summary["best"]["value"] - bo.y)}


def _stage_runups(demo: _Demo, lmap):
    """3. Run-ups at points of contrasting log dec, their displacement overlay (Fig. 4) and the rank
    correlations of linear min log dec with top-speed amplitude and with onset speed."""
    from frbenv.evaluation.runups import run_runups
    from frbenv.nonlinear.runup import RunUp
    from frbenv.plots import runup as plots_runup
    from frbenv.spectra import displacement_envelope
    s, t0 = demo.settings, time.perf_counter()
    points = _pick_contrasting(lmap, s.n_points)
    demo.log(f"3/5 {len(points)} run-ups {s.start_rpm / 1000:g}→{demo.stop_rpm / 1000:g} krpm in {s.duration_s:g} s "
             "at points of contrasting log dec")
    rows, envelopes = [], []
    names = [f"P{k + 1}" for k in range(len(points))]
    results = run_runups(demo.design, [(a, b) for a, b, _ in points], demo.runup_settings(),
                         out_dir=demo.out / "runups", store=demo.store, names=names,
                         campaign=f"demo-points-{demo.campaign_tag}", workers=s.workers, dask=s.dask,
                         progress=demo.log.verbose)
    for name, (a, b, dl), m in zip(names, points, results):
        r = RunUp.load(m["npz"])
        env = displacement_envelope(r.t_s, r.speed_rpm, r.displacement("compressor_nose", "x"), n_bins=60,
                                    label=f"{name} ({a:.2f}, {b:.2f}) δ={dl:.2f}")
        envelopes.append(env)
        rows.append({"point": name, "inner": a, "outer": b, "min_logdec": dl, **m})
    demo.save(plots_runup.displacement_vs_speed(envelopes, normalise=False,
                                                title="Compressor-nose displacement vs speed (paper Fig. 4)"),
              "fig4_displacement_overlay.png", "Run-ups at points of contrasting linear log dec (paper Fig. 4)")
    amps = np.array([row["top_speed_pp_um"] for row in rows])
    dls = np.array([row["min_logdec"] for row in rows])
    onsets = np.array([row["half_max_speed_rpm"] for row in rows])
    demo.timings["runups_s"] = time.perf_counter() - t0
    return rows, {"spearman_logdec_vs_top_speed_amplitude": _spearman(dls, amps),
                  "spearman_logdec_vs_half_max_speed": _spearman(dls, onsets), "points": len(rows)}


def _stage_robust(demo: _Demo):
    """4. A robust design over a ± tolerance clearance box, with run-ups, waterfalls and regimes at
    its corners MM, MX, XM, XX (first letter inner, second outer; M = minimum, X = maximum)."""
    import surrogate
    from frbenv.evaluation.runups import run_runups
    from frbenv.nonlinear.runup import RunUp
    from frbenv.plots import runup as plots_runup
    s, t0 = demo.settings, time.perf_counter()
    tol = s.tolerance
    demo.log(f"4/5 robust design over a ±{tol:g} clearance box ({s.robust_budget} linear evaluations + corners)")
    bounds = np.array([INNER_RANGE, OUTER_RANGE])
    rob_bounds = bounds + np.array([[tol, -tol], [tol, -tol]])
    robust_obj = _linear_objective(demo.design, demo.speed_rpm, demo.store, f"demo-robust-{demo.campaign_tag}")
    rob = surrogate.optimize(robust_obj, rob_bounds, method="robust", budget=s.robust_budget, seed=s.seed,
                             names=("inner", "outer"), tolerance=[tol, tol])
    centre = (float(rob.x[0]), float(rob.x[1]))
    box = {c: (float(v[0]), float(v[1])) for c, v in surrogate.tolerance_corners(centre, tol).items()
           if c != "centre"}
    results = run_runups(demo.design, list(box.values()), demo.runup_settings(), out_dir=demo.out / "runups",
                         store=demo.store, names=[f"corner_{c}" for c in box],
                         campaign=f"demo-corners-{demo.campaign_tag}", workers=s.workers, dask=s.dask,
                         progress=demo.log.verbose)
    corners = []
    for (cname, (a, b)), m in zip(box.items(), results):
        report = plots_runup.write_report(RunUp.load(m["npz"]), demo.out / "corners" / cname, label=cname, dpi=90)
        corners.append({"corner": cname, "inner": a, "outer": b, "min_logdec": robust_obj((a, b)), **m,
                        "regimes": [g["text"] for g in report["regimes"]],
                        "jumps": [f"{t['from']} → {t['to']} at {t['speed_rpm'] / 1000:.0f} krpm"
                                  for t in report["transitions"] if t["kind"] == "jump" and t["speed_rpm"]]})
        for fname, what in (("waterfall_map.png", "waterfall (speed vs frequency)"),
                            ("waterfall_3d.png", "3D waterfall")):
            demo.figures.append((f"corners/{cname}/{fname}", f"Corner {cname} ({a:.2f}, {b:.2f}): {what}"))
    demo.timings["robust_s"] = time.perf_counter() - t0
    robust = {"centre": {"inner": centre[0], "outer": centre[1]}, "tolerance": tol,
              "worst_corner_min_logdec": float(min(c["min_logdec"] for c in corners)),
              "evaluations": rob.n_evaluations}
    return robust, corners


def _stage_landscape(demo: _Demo, robust: dict) -> dict:
    """5. The nonlinear picture beside the linear one: the nonlinear map (settled whirl at top speed
    followed up from lower speed, frbenv.bifurcation.maps) with the linear optimum on it, and the
    bifurcation diagram of the robust design (Hopf points, whirl branch, up/down sweeps)."""
    from frbenv.bifurcation.continuation import bifurcation
    from frbenv.bifurcation.maps import nonlinear_map
    from frbenv.plots import bifurcation as figs
    s, t0 = demo.settings, time.perf_counter()
    n = s.nonlinear_grid
    demo.log(f"5/5 nonlinear map {n}x{n} and the bifurcation diagram of the robust design")
    fractions = (0.4, 0.7, 1.0) if s.quick else (0.25, 0.4, 0.55, 0.7, 0.85, 1.0)
    m = nonlinear_map(demo.design, np.linspace(*INNER_RANGE, n), np.linspace(*OUTER_RANGE, n),
                      speed_rpm=demo.speed_rpm, fractions=fractions, workers=s.workers, dask=s.dask,
                      progress=demo.log.verbose, store=demo.store)
    m.save(demo.out / "nonlinear_map.npz")
    demo.save(figs.nonlinear_map(m), "nonlinear_map.png",
              "Nonlinear map: settled whirl at top speed (followed up from lower speed) and the first Hopf speed, "
              "with the linear and the nonlinear optimum")
    c = robust["centre"]
    chosen = demo.design.with_clearances(inner=c["inner"], outer=c["outer"])
    b = bifurcation(chosen, demo.settings.start_rpm, demo.speed_rpm, branches=s.bifurcation_branches,
                    sweep_step_rpm=(demo.speed_rpm - demo.settings.start_rpm) / (5 if s.quick else 20))
    (demo.out / "bifurcation.json").write_text(dumps_strict(b.to_json(), indent=1, default=_json_default))
    demo.save(figs.diagram(b), "bifurcation.png",
              f"Bifurcation diagram of the robust design ({c['inner']:.2f}, {c['outer']:.2f})")
    demo.timings["landscape_s"] = time.perf_counter() - t0
    return {"nonlinear_map": m.summary(),
            "bifurcation": {"hopf": b.to_json()["hopf"], "secondary": list(b.secondary), "folds": list(b.folds),
                            "branches": len(b.branches), "wall_s": b.wall_s}}


def _spearman(a, b) -> float:
    """Spearman rank correlation; unlike `surrogate.spearman` a run that touched (inf amplitude)
    ranks last instead of being an error, and a constant side gives NaN (reported as "—")."""
    from scipy.stats import spearmanr
    a, b = np.asarray(a, float), np.asarray(b, float)
    if np.ptp(a) == 0 or np.ptp(b[np.isfinite(b)]) == 0:
        return float("nan")
    return float(spearmanr(a, b).statistic)


def _json_default(o):
    if isinstance(o, (np.generic,)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON-able: {type(o).__name__}")


def _fmt(v, nd=3) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return "∞" if math.isinf(v) else ("—" if math.isnan(v) else f"{v:.{nd}f}")
    return str(v)


def _tables(summary: dict) -> list[tuple[str, list[str], list[list[str]]]]:
    m, se = summary["map"], summary["search"]
    t1 = ("Linear screen and search", ["what", "inner", "outer", "min log dec", "evaluations"], [
        ["grid optimum", _fmt(m["best"]["inner"]), _fmt(m["best"]["outer"]), _fmt(m["best"]["value"], 4),
         str(se["grid_evaluations"])],
        ["Bayesian search", _fmt(se["best"]["inner"]), _fmt(se["best"]["outer"]), _fmt(se["best"]["value"], 4),
         str(se["evaluations"])]])
    t2 = ("Run-ups at contrasting points", ["point", "inner", "outer", "min log dec", "top-speed p-p (µm)",
                                            "max p-p (µm)", "half-max speed (krpm)", "peak ε inner", "peak ε outer",
                                            "contact"],
          [[r["point"], _fmt(r["inner"], 2), _fmt(r["outer"], 2), _fmt(r["min_logdec"]),
            _fmt(r["top_speed_pp_um"], 1), _fmt(r["max_pp_um"], 1), _fmt(r["half_max_speed_rpm"] / 1000, 0),
            _fmt(max(v["inner"] for v in r["max_eccentricity"].values()), 2),
            _fmt(max(v["outer"] for v in r["max_eccentricity"].values()), 2),
            "no" if not r["contact"] else f"{r['contact'].get('bearing', '')} {r['contact'].get('film', '')}"]
           for r in summary["runups"]])
    t3 = ("Tolerance-box corners of the robust design", ["corner", "inner", "outer", "min log dec",
                                                          "top-speed p-p (µm)", "regimes", "jumps"],
          [[c["corner"], _fmt(c["inner"], 2), _fmt(c["outer"], 2), _fmt(c["min_logdec"]),
            _fmt(c["top_speed_pp_um"], 1), "; ".join(c["regimes"]) or "—", "; ".join(c["jumps"]) or "none"]
           for c in summary["corners"]])
    nm = summary["landscape"]["nonlinear_map"]
    bn, bl = nm["best_nonlinear"] or {}, nm.get("best_linear", {})
    t4 = ("Nonlinear map beside the linear one (settled whirl at top speed)",
          ["optimum of", "inner", "outer", "min log dec", "settled p-p (µm)"],
          [["nonlinear map", _fmt(bn.get("inner"), 2), _fmt(bn.get("outer"), 2), "—", _fmt(bn.get("top_pp_um"), 1)],
           ["linear map (same grid)", _fmt(bl.get("inner"), 2), _fmt(bl.get("outer"), 2),
            _fmt(bl.get("min_logdec")), _fmt(bl.get("top_pp_um"), 1)]])
    return [t1, t2, t3, t4]


def _report_markdown(summary: dict, figures) -> str:
    s, rc, rb = summary["settings"], summary["rank_correlation"], summary["robust"]
    lines = [f"# frbenv demo: {summary['design']}", "",
             f"Screening speed {summary['speed_rpm'] / 1000:g} krpm; clearances are multipliers of the nominal ones "
             f"(inner {INNER_RANGE[0]}–{INNER_RANGE[1]}, outer {OUTER_RANGE[0]}–{OUTER_RANGE[1]}).", "",
             f"* Stable fraction of the map: {summary['map']['stable_fraction']:.2f}; "
             f"best grid point min log dec {summary['map']['best']['value']:.4f}.",
             f"* Bayesian search: {summary['search']['evaluations']} linear evaluations reached "
             f"{summary['search']['best']['value']:.4f} ({summary['search']['gap_to_grid_best']:+.4f} below the "
             f"{summary['search']['grid_evaluations']}-point grid optimum).",
             f"* Spearman rank correlation of linear min log dec with nonlinear top-speed amplitude over "
             f"{rc['points']} run-ups: {_fmt(rc['spearman_logdec_vs_top_speed_amplitude'], 2)} "
             "(negative = more damping, smaller whirl); with the speed at which the whirl reaches half its "
             f"maximum: {_fmt(rc['spearman_logdec_vs_half_max_speed'], 2)} (positive = more damping, later whirl).",
             f"* Robust design: inner {rb['centre']['inner']:.3f}, outer {rb['centre']['outer']:.3f} "
             f"± {rb['tolerance']:g}; worst linear min log dec over its corners {rb['worst_corner_min_logdec']:.4f}.",
             ""]
    for title, head, body in _tables(summary):
        lines += [f"## {title}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(row) + " |" for row in body]
        lines.append("")
    lines += ["## Figures", ""]
    for f, cap in figures:
        lines += [f"### {cap}", "", f"![{cap}]({f})", ""]
    lines += ["## Settings", "", "```json", json.dumps(s, indent=2), "```", "",
              "## Timings (s)", "", "| step | wall s |", "|---|---|"]
    lines += [f"| {k[:-2]} | {v:.1f} |" for k, v in summary["timings_s"].items()]
    return "\n".join(lines) + "\n"


def _report_html(summary: dict, figures, out: Path) -> str:
    """Self-contained HTML: the same content as report.md, figures embedded as base64 PNG."""
    e = html.escape
    md = _report_markdown(summary, [])
    intro = [ln for ln in md.split("\n## ")[0].splitlines()[2:] if ln.strip()]
    parts = ["<!doctype html><html><head><meta charset='utf-8'>",
             f"<title>frbenv demo: {e(summary['design'])}</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
             "font-size:90%}img{max-width:100%}pre{background:#f4f4f4;padding:1em}</style></head><body>",
             f"<h1>frbenv demo: {e(summary['design'])}</h1>"]
    parts += [f"<p>{e(ln.lstrip('* '))}</p>" for ln in intro]
    for title, head, body in _tables(summary):
        parts.append(f"<h2>{e(title)}</h2><table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>")
        parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in body]
        parts.append("</table>")
    parts.append("<h2>Figures</h2>")
    for f, cap in figures:
        data = base64.b64encode((out / f).read_bytes()).decode("ascii")
        parts.append(f"<figure><img alt='{e(cap)}' src='data:image/png;base64,{data}'>"
                     f"<figcaption>{e(cap)}</figcaption></figure>")
    parts.append(f"<h2>Settings</h2><pre>{e(json.dumps(summary['settings'], indent=2))}</pre>")
    parts.append("<h2>Timings (s)</h2><table>" + "".join(
        f"<tr><td>{e(k[:-2])}</td><td>{v:.1f}</td></tr>" for k, v in summary["timings_s"].items()) + "</table>")
    parts.append("</body></html>")
    return "\n".join(parts)


def register(sub) -> None:
    """Add ``frb demo`` to the CLI."""
    p = sub.add_parser("demo", help="the whole method end to end on the baseline (report.md + report.html)",
                       description=(
                           "Linear log-dec map at top speed (Fig. 3), Bayesian search of the stable region, "
                           "run-ups at six points of contrasting log dec (Fig. 4) with the linear/nonlinear rank "
                           "correlation, a robust design with run-ups and waterfalls at its tolerance-box corners "
                           "MM, MX, XM, XX (Figs. 5-6), and report.md + a self-contained report.html. Every "
                           "evaluation is stored in OUT/evaluations.db: a re-run or a resumed run reads back "
                           "what is done. Full run about 5 min on 2 cores (41x41 linear map, 2 s run-ups, 9x9 "
                           "nonlinear map); --quick about 1 min."))
    p.add_argument("design", nargs="?", default=None,
                   help="design TOML file (default: the embedded baseline turbocharger)")
    p.add_argument("--out", default="frb-demo", help="output folder (default frb-demo)")
    p.add_argument("--quick", action="store_true", help="coarse 9x9 map, small budgets, 0.3 s run-ups")
    p.add_argument("--grid", type=int, default=None, help="map points per axis (default 41; quick 9)")
    p.add_argument("--duration-s", type=float, default=None, help="simulated run-up time (default 2; quick 0.3)")
    p.add_argument("--tolerance", type=float, default=None, help="± clearance multiplier of the box (default 0.1)")
    p.add_argument("--workers", type=int, default=None, help="worker processes for the map and run-ups")
    p.add_argument("--dask", default=None, metavar="ADDRESS",
                   help='run the map and the run-ups on Dask: "local" or a scheduler address tcp://host:8786')
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(args) -> int:
    base = QUICK if args.quick else DemoSettings()
    changes = {k: v for k, v in {"grid": args.grid, "duration_s": args.duration_s, "tolerance": args.tolerance,
                                 "workers": args.workers, "dask": args.dask, "seed": args.seed}.items() if v is not None}
    settings = dataclasses.replace(base, **changes)
    design = load_design(args.design)
    summary = run_demo(args.out, design, settings, verbose=not args.quiet)
    rb = summary["robust"]
    print(f"map best {summary['map']['best']['value']:.4f}; search best {summary['search']['best']['value']:.4f} "
          f"in {summary['search']['evaluations']} evaluations; rank correlation of log dec with whirl onset "
          f"{_fmt(summary['rank_correlation']['spearman_logdec_vs_half_max_speed'], 2)}, with top-speed amplitude "
          f"{_fmt(summary['rank_correlation']['spearman_logdec_vs_top_speed_amplitude'], 2)}; robust design "
          f"({rb['centre']['inner']:.3f}, {rb['centre']['outer']:.3f}) ± {rb['tolerance']:g}")
    print(f"report: {Path(args.out) / 'report.html'}")
    return 0
