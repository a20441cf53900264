"""The ``frb`` command: parses, calls the public API, prints or writes."""
from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from frbenv.cli.common import (FidelityAction, add_colour_scale_arguments, float_list, save_figure, add_design_argument, add_film_model_arguments, add_force_argument,
                               add_pressure_torque_argument, check_grid,
                               check_speed, compile_notice, design_from_args, out_dir)
from frbenv.infra.jsonout import dumps_strict, emit


#: ``frb modal`` lists modes up to this multiple of the top speed's rotation frequency by default
MODAL_BAND_X = 3.0


def cmd_modal(args) -> int:
    from frbenv.linear import modal
    from frbenv.model.checks import real
    design = design_from_args(args)
    speed_rpm = check_speed(args.speed_rpm, design, force=args.force, allow_zero=True)
    if args.all:
        max_frequency_hz = math.inf
    elif args.max_frequency_hz is None:            # the band an engineer reads: up to 3 x the top speed's 1X
        max_frequency_hz = MODAL_BAND_X * design.max_speed_rpm / 60.0
    else:
        max_frequency_hz = real(args.max_frequency_hz, "--max-frequency-hz", low=0.0, low_open=True, finite=False)
    result = modal(design, speed_rpm, max_frequency_hz=max_frequency_hz, pressure_torque=args.pressure_torque)
    if args.json:
        emit(result.to_json_dict())
        return 0
    print(f"{'mode':>4} {'freq (Hz)':>11} {'log dec':>9} {'whirl':>9} {'shape':>12}   at {args.speed_rpm:g} rpm")
    for j, d in enumerate(result.to_json_dict()["modes"]):
        extra = f" ({d['ring']})" if "ring" in d else ""
        print(f"{j:>4} {d['frequency_hz']:>11.2f} {d['logdec']:>9.4f} {d['whirl']:>9} {d['shape']:>12}{extra}")
    from frbenv.linear.labels import warn_undamped
    undamped = result.undamped_modes()
    counted = result.in_band() & (args.include_undamped | ~result.undamped)
    if counted.any():
        j = int(np.flatnonzero(counted)[np.argmin(result.logdec[counted])])
        print(f"min log dec in ({result.band[0]:g}, {result.band[1]:g}] Hz: {result.logdec[j]:.4f} "
              f"(mode {j}, {result.families[j]} {result.whirl[j]}, {result.frequency_hz[j]:.1f} Hz)"
              + ("" if args.include_undamped or not undamped else ", undamped local modes left out"))
    for m in undamped:
        print(f"undamped local mode {m['frequency_hz']:.1f} Hz at {m['station']}: log dec {m['logdec']:.2e}")
    if not args.include_undamped:
        warn_undamped(undamped, "the min log dec", "--include-undamped")
    return 0


def cmd_campbell(args) -> int:
    from frbenv import plots
    from frbenv.linear import campbell
    from frbenv.model.checks import integer
    from frbenv.model.errors import InputError
    design = design_from_args(args)
    top = check_speed(args.max_speed_rpm, design, force=args.force, option="--max-speed-rpm") or design.max_speed_rpm
    films = bool(design.fluid_film_bearings)          # films carry no load at rest: start above 0
    low = (0.02 * top if films else 0.0) if args.min_speed_rpm is None else check_speed(
        args.min_speed_rpm, design, force=args.force, option="--min-speed-rpm", allow_zero=not films)
    if low >= top:
        raise InputError(f"--min-speed-rpm {low:g} must be below the top speed {top:g}")
    integer(args.speeds, "--speeds", low=2)
    integer(args.modes, "--modes", low=1)
    speeds = np.linspace(low, top, args.speeds)
    out = out_dir(args.out)
    result = campbell(design, speeds, n_modes=args.modes, progress=not args.quiet,
                      pressure_torque=args.pressure_torque)
    save_figure(plots.campbell(result), out / "campbell.png", dpi=130)
    save_figure(plots.logdec_vs_speed(result), out / "logdec_vs_speed.png", dpi=130)
    result.to_csv(out / "campbell.csv")
    from frbenv.linear.labels import warn_undamped
    undamped = result.undamped_modes()
    summary = {"design": design.name, "speeds_rpm": [float(speeds[0]), float(speeds[-1]), len(speeds)],
               "critical_speeds": result.critical_speeds(),
               "onset_speed_rpm": result.onset_speeds(include_undamped=args.include_undamped),
               "undamped_local_modes": undamped, "onset_includes_undamped": bool(args.include_undamped)}
    (out / "campbell.json").write_text(dumps_strict(summary, indent=2))
    print(f"wrote {out / 'campbell.png'}, logdec_vs_speed.png, campbell.csv, campbell.json")
    for c in summary["critical_speeds"]:
        print(f"critical speed {c['speed_rpm']:9.0f} rpm  ({c['frequency_hz']:7.1f} Hz, {c['shape']} {c['whirl']}, "
              f"log dec {c['logdec']:.3f}{', undamped local' if c['undamped_local'] else ''}"
              f"{'' if c['excited_by_unbalance'] else '; backward: unbalance does not excite it'})")
    for fam, rpm in summary["onset_speed_rpm"].items():
        print(f"onset of instability, {fam}: {rpm:.0f} rpm")
    for m in undamped:
        print(f"undamped local mode {m['frequency_range_hz'][0]:.0f}-{m['frequency_range_hz'][1]:.0f} Hz at "
              f"{m['station']} ({m['speed_range_rpm'][0]:.0f}-"
              f"{m['speed_range_rpm'][1]:.0f} rpm, |log dec| <= {m['logdec']:.1e})"
              + ("" if args.include_undamped else ": not in the onset report"))
    if not args.include_undamped:
        warn_undamped(undamped, "the onset report", "--include-undamped")
    return 0


def _nonlinear_map(args, design, x, y, speed_rpm, out) -> int:
    """``frb map --fidelity steady`` (frbenv.bifurcation.maps)."""
    from frbenv.bifurcation.maps import nonlinear_map
    from frbenv.plots import bifurcation as figs
    if args.film_model == "fdm" or not args.pressure_torque:
        from frbenv.model.errors import InputError
        raise InputError("--fidelity steady takes short films with pressure torques (the run-up model "
                         "defaults); --film-model fdm and --no-pressure-torque apply to the linear map")
    compile_notice("linear", "runup", quiet=args.quiet)
    from frbenv.model.checks import real
    unbalance = 0.0 if args.unbalance_scale is None else real(args.unbalance_scale, "--unbalance-scale", low=0.0)
    kw = {}
    if args.sweep is not None:
        kw["fractions"] = tuple(float_list(args.sweep, "--sweep"))
    m = nonlinear_map(design, x, y, x_name=args.x, y_name=args.y, speed_rpm=speed_rpm, workers=args.workers,
                      dask=args.dask, progress=not args.quiet, store=args.store, unbalance_scale=unbalance, **kw)
    save_figure(figs.nonlinear_map(m), out / "nonlinear_map.png", dpi=120)
    m.save(out / "nonlinear_map.npz")
    m.to_csv(out / "nonlinear_map.csv")
    summary = m.summary()
    (out / "nonlinear_map.json").write_text(dumps_strict(summary, indent=2))
    b = summary["best_nonlinear"]
    print(f"{len(x)}x{len(y)} nonlinear map at {m.speed_rpm:g} rpm in {m.wall_s:.1f} s -> {out}/")
    if b is None:
        print("nonlinear optimum: none (every grid point touched a film or failed)")
    else:
        print(f"nonlinear optimum: {args.x} = {b[args.x]:.3f}, {args.y} = {b[args.y]:.3f}: settled p-p "
              f"{b['top_pp_um']:.1f} µm at {m.station}; whirl onset {b['whirl_onset']}")
    on = summary["whirl_onset"]
    print(f"whirl onset inside the sweep at {100 * on['inside_sweep_fraction']:.0f} % of the grid, below its first "
          f"speed ({on['first_sweep_rpm']:.0f} rpm) at {100 * on['below_first_sweep_fraction']:.0f} %, none at "
          f"{100 * on['none_fraction']:.0f} %")
    if "best_linear" in summary:
        bl = summary["best_linear"]
        print(f"linear optimum: {args.x} = {bl[args.x]:.3f}, {args.y} = {bl[args.y]:.3f} (min log dec "
              f"{bl['min_logdec']:.3f}): settled p-p {bl['top_pp_um']:.1f} µm; Spearman(log dec, p-p) = "
              f"{summary['spearman_logdec_vs_top_pp']:+.2f}")
    return 0


def cmd_map(args) -> int:
    from frbenv import plots
    from frbenv.linear import logdec_map
    from frbenv.model.checks import integer
    from frbenv.model.parameters import PARAMETERS
    design = design_from_args(args)
    if args.workers is not None:
        integer(args.workers, "--workers", low=1)
    check_grid(args.grid, force=args.force, workers=args.workers)
    speed_rpm = check_speed(args.speed_rpm, design, force=args.force)
    out = out_dir(args.out)                       # a bad --out fails before the work, not after
    compile_notice("linear", *(("fdm",) if args.film_model == "fdm" else ()), quiet=args.quiet)
    x_range = args.x_range or PARAMETERS[args.x].default_range
    y_range = args.y_range or PARAMETERS[args.y].default_range
    x = np.linspace(*x_range, args.grid)
    y = np.linspace(*y_range, args.grid)
    if args.fidelity == "steady":
        return _nonlinear_map(args, design, x, y, speed_rpm, out)
    if args.unbalance_scale is not None:
        from frbenv.model.errors import InputError
        raise InputError("--unbalance-scale applies to --fidelity steady (the linear screen has no unbalance)")
    if args.sweep is not None:
        from frbenv.model.errors import InputError
        raise InputError("--sweep applies to --fidelity steady (the linear map is at one speed)")
    from frbenv.linear.system import LinearModel
    from frbenv.films.fdm import FdmGrid
    FdmGrid(*args.fdm_grid)            # bad grid -> ValueError before any work
    model = LinearModel(film_model=args.film_model, fdm_grid=tuple(args.fdm_grid), fdm_cavitation=args.cavitation,
                        pressure_torque=args.pressure_torque, include_undamped=args.include_undamped)
    result = logdec_map(design, speed_rpm=speed_rpm, x_name=args.x, y_name=args.y, x=x, y=y,
                        workers=args.workers, dask=args.dask, progress=not args.quiet, model=model,
                        store=args.store)
    save_figure(plots.logdec_map(result), out / "logdec_map.png", dpi=130)
    save_figure(plots.family_maps(result), out / "logdec_families.png", dpi=110)
    result.save(out / "logdec_map.npz")
    result.to_csv(out / "logdec_map.csv")
    summary = result.summary()
    (out / "logdec_map.json").write_text(dumps_strict(summary, indent=2))
    b = summary["best"]
    print(f"{len(x)}x{len(y)} map at {result.speed_rpm:g} rpm in {result.wall_s:.1f} s -> {out}/")
    print(f"best: {args.x} = {b[args.x]:.3f}, {args.y} = {b[args.y]:.3f}: min log dec {b['value']:.4f} "
          f"({b['family']}, {b['frequency_hz']:.1f} Hz); stable fraction {summary['stable_fraction']:.2f}")
    return 0


def cmd_warmup(args) -> int:
    """Compile (or load from numba's cache) every kernel a first map or run-up would compile."""
    import time

    from frbenv.cli.common import KERNELS, kernels_compiled
    from frbenv.linear import warm_up
    from frbenv.model.design import load_design
    from frbenv.runup import simulate
    design = load_design()
    stages = [("linear", "linear screen: films, ring equilibria and the compiled point", warm_up),
              ("runup", "run-up: film forces, right-hand side, IMEX stepper",
               lambda: simulate(design, 60_000, 60_000, 0.002, unbalance_scale=0.0))]
    if args.fdm:
        stages.append(("fdm", "finite-difference films",
                       lambda: simulate(design, 60_000, 60_000, 0.0005, unbalance_scale=0.0, film_model="fdm",
                                        fdm_grid=(24, 6))))
    total = time.perf_counter()
    for kind, what, run in stages:
        cached = kernels_compiled(kind)
        t0 = time.perf_counter()
        run()
        print(f"{what}: {'loaded from cache' if cached else 'compiled'} in {time.perf_counter() - t0:.1f} s "
              f"({len(KERNELS[kind])} modules)")
    print(f"kernels ready in {time.perf_counter() - total:.1f} s")
    return 0


def cmd_waterfall(args) -> int:
    from frbenv.plots.runup import write_report
    summary = write_report(args.file, out_dir(args.out), station=args.station, direction=args.direction,
                           simulated=args.compare, log=args.log, max_frequency_hz=args.max_frequency_hz)
    print(f"wrote {', '.join(summary['files'])} in {args.out}")
    for r in summary["regimes"]:
        print(f"  {r['text']}")
    for t in summary["transitions"]:
        print(f"  {t['kind']} {t['from']} -> {t['to']} at {t['speed_rpm']:.0f} rpm")
    if "compare" in summary:
        print(f"similarity to {summary['compare']['source']}: {summary['compare']['similarity']:.3f}")
    return 0


#: Entry-point group of the subcommands that layers above frbenv add (``register(subparsers)``,
#: kept light at import time; declared in pyproject.toml, so frbenv never names those layers).
COMMAND_GROUP = "frbenv.commands"


def _register_commands(sub) -> None:
    from importlib.metadata import entry_points

    from frbenv.cli import bifurcation, ross, runup, thermal
    from frbenv.ui import cli as ui
    runup.register(sub)
    bifurcation.register(sub)
    thermal.register(sub)
    ross.register(sub)             # `frb import-ross`: ROSS is imported when it runs, not here
    ui.register(sub)               # `frb ui`: its --help and parser import no web framework
    for ep in sorted(entry_points(group=COMMAND_GROUP), key=lambda e: e.name):
        ep.load()(sub)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="frb", description=(
        "Rotordynamic design of turbocharger rotors on floating ring bearings. "
        "Subcommands that analyse a design take an optional design TOML (default: the embedded baseline)."))
    from frbenv import __version__
    parser.add_argument("--version", action="version", version=f"frbenv {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("modal", help="damped modes at one speed",
                       description="Damped natural frequencies, log decrements, whirl and mode family at one speed.")
    add_design_argument(p)
    p.add_argument("--speed-rpm", type=float, required=True, help="rotor speed, rpm")
    p.add_argument("--max-frequency-hz", type=float, default=None,
                   help=f"list modes up to this frequency (default {MODAL_BAND_X:g} x the top speed's 1X)")
    p.add_argument("--all", action="store_true", help="every mode of the FE model (up to hundreds of kHz)")
    p.add_argument("--json", action="store_true", help="print JSON (layout in docs/architecture.md)")
    p.add_argument("--include-undamped", action="store_true",
                   help="count undamped local modes (no film damps them) in the min log dec")
    add_pressure_torque_argument(p)
    add_force_argument(p)
    p.set_defaults(func=cmd_modal)

    p = sub.add_parser("campbell", help="Campbell diagram over a speed range (PNG + CSV + JSON)",
                       description="Campbell diagram and log dec vs speed, critical speeds and onset speeds.")
    add_design_argument(p)
    p.add_argument("--min-speed-rpm", type=float, default=None,
                   help="default: 2 %% of the top speed with fluid-film bearings (they carry no load at rest), else 0")
    p.add_argument("--max-speed-rpm", type=float, default=None, help="default: the design's max_speed_rpm")
    p.add_argument("--speeds", type=int, default=45, help="number of speeds")
    p.add_argument("--modes", type=int, default=12, help="modes per speed (lowest frequencies)")
    add_pressure_torque_argument(p)
    p.add_argument("--out", default="frb-out/campbell", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--include-undamped", action="store_true",
                   help="count undamped local modes (no film damps them) in the onset report")
    add_force_argument(p)
    p.set_defaults(func=cmd_campbell)
    p = sub.add_parser("map", help="minimum log-dec map over two design parameters (paper Fig. 3)",
                       description="Minimum log decrement over a grid of two design parameters (default: inner x "
                                   "outer clearance multipliers over the paper's domain) at one speed. Writes "
                                   "logdec_map.png (3D surface + contour), logdec_families.png, .npz, .csv, .json.")
    add_design_argument(p)
    p.add_argument("--speed-rpm", type=float, default=None, help="default: the design's max_speed_rpm")
    p.add_argument("--grid", type=int, default=41, help="points per axis (default 41)")
    p.add_argument("--include-undamped", action="store_true",
                   help="count the undamped local modes (no film damps them: docs/linear.md) in min log dec; by "
                        "default they are left out, with a warning naming them and structural damping as the remedy")
    from frbenv.model.parameters import PARAMETERS
    p.add_argument("--x", default="inner", choices=list(PARAMETERS), help="x-axis parameter (default inner)")
    p.add_argument("--y", default="outer", choices=list(PARAMETERS), help="y-axis parameter (default outer)")
    p.add_argument("--x-range", type=float, nargs=2, default=None, metavar=("LO", "HI"))
    p.add_argument("--y-range", type=float, nargs=2, default=None, metavar=("LO", "HI"))
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: in this process)")
    p.add_argument("--dask", default=None, metavar="ADDRESS", help='"local" or a scheduler address tcp://host:8786')
    p.add_argument("--fidelity", choices=("linear", "steady", "nonlinear"), default="linear", action=FidelityAction,
                   help="linear: min log dec (default); steady: the settled whirl followed up the speed range "
                        "(p-p at the top speed, first Hopf speed, max film eccentricity; 1-3 s per point, writes "
                        "nonlinear_map.png/.npz/.csv/.json beside the linear optimum)")
    p.add_argument("--unbalance-scale", type=float, default=None,
                   help="--fidelity steady: the settled response with the design's unbalance times this "
                        "(default 0: the unbalance-free whirl)")
    p.add_argument("--sweep", default=None, metavar="F1,F2,...,1",
                   help="--fidelity steady: sweep speeds as fractions of the top speed, rising, ending at 1 "
                        "(default 0.25,0.4,0.55,0.7,0.85,1; the same points as frb optimize --fidelity steady "
                        "--sweep share the store)")
    add_film_model_arguments(p)
    add_pressure_torque_argument(p)
    p.add_argument("--store", default=None, metavar="FILE.db",
                   help="evaluation store (SQLite): rows persist as they finish; a re-run or resumed map reads them back")
    p.add_argument("--out", default="frb-out/map", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_force_argument(p)
    p.set_defaults(func=cmd_map)

    p = sub.add_parser("waterfall", help="waterfall and sub-synchronous regimes of a measured or simulated run-up",
                       description=(
                           "Reads a probe record (CSV or NPZ with time_s, speed_rpm and displacement_m, or "
                           "displacement_x_m and displacement_y_m; *_um columns in micrometres; optional "
                           "ring_speed_rpm) or a run-up NPZ written by `frb runup`, and writes the 3D and 2D "
                           "waterfalls, displacement vs speed, orbits and regimes.json (Sub 1/2/3, jumps, CLC, "
                           "thresholds). --compare adds measured vs simulated side by side, each normalised to "
                           "its own maximum, with a similarity score in [0, 1]."))
    p.add_argument("file", help="probe CSV/NPZ or run-up NPZ")
    p.add_argument("--out", default="frb-out/waterfall", help="output folder")
    p.add_argument("--station", default="compressor_nose",
                   help="station of a simulated run-up (FILE and --compare; a probe has one)")
    p.add_argument("--direction", choices=("x", "y", "xy"), default="x",
                   help="displacement direction; xy: complex x + iy (forward whirl > 0 Hz, backward < 0)")
    p.add_argument("--compare", metavar="SIM.npz", default=None, help="simulated run-up NPZ (RunUp.save)")
    p.add_argument("--max-frequency-hz", type=float, default=None,
                   help="top of the frequency axis (default 1.5 x the top rotation frequency)")
    add_colour_scale_arguments(p)
    p.set_defaults(func=cmd_waterfall)

    p = sub.add_parser("warmup", help="compile the numerical kernels ahead of the first map or run-up",
                       description="Compile (numba, cached on disk) the kernels of the linear screen and the run-up "
                                   "once after an install, so the first real command starts at once. About 1 min on "
                                   "2 cores; later runs load them from the cache in a few seconds.")
    p.add_argument("--fdm", action="store_true", help="also the finite-difference film kernels (about 40 s more)")
    p.set_defaults(func=cmd_warmup)

    _register_commands(sub)   # run-ups, then the entry points (heavy imports stay inside the commands)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run ``frb`` with ``argv``; user-data and domain errors (`FrbError`,
    ``OSError`` and, until every check raises an FrbError, ``ValueError``) print
    ``frb CMD: error: ...`` and return 2; anything else is a bug and keeps its traceback."""
    from frbenv.infra.jsonout import json_stdout
    from frbenv.infra.parallel import TaskError
    from frbenv.model.errors import FrbError
    parser = build_parser()
    args = parser.parse_args(argv)
    user_errors = (FrbError, OSError, ValueError)
    try:
        if getattr(args, "json", False):
            with json_stdout():            # stdout carries the JSON document alone; notes go to stderr
                return int(args.func(args) or 0)
        return int(args.func(args) or 0)
    except user_errors as exc:
        print(f"frb {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except TaskError as exc:          # a worker's user-data error is reported as such; a bug keeps its traceback
        if not isinstance(exc.__cause__, user_errors):
            raise
        print(f"frb {args.command}: error: {exc.__cause__}", file=sys.stderr)
        return 2


