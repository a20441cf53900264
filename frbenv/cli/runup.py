"""``frb runup``: nonlinear run-up of a design, its waterfalls, orbits and sub-synchronous regimes.

Writes into ``--out``:

* ``runup.npz`` — the `frbenv.nonlinear.runup.RunUp` (``RunUp.load`` / ``frb waterfall`` read it);
* ``waterfall_3d.png``, ``waterfall_map.png`` (2D speed–frequency map with 1X and order lines),
  ``displacement_vs_speed.png`` (peak-to-peak at the compressor nose), ``orbits.png`` and
  ``regimes.json`` (Sub 1/2/3, jumps, CLC, thresholds) — `frbenv.plots.runup.write_report`;
* ``runup.json`` — the run: design, clearance multipliers, solver settings and step counts, peak
  eccentricity of every film, contact (or null), wall time, the regimes and jumps, the files, and
  ``tip_margins``: for each station with a tip clearance, tip clearance − the largest radial
  excursion max |x + iy| over the run-up (m; ``rub`` when ≤ 0, also printed as a warning).

Exit codes: 0 the run-up reached ``--stop-rpm``; **3** a film reached the contact limit — the run
stops there, everything computed up to the contact is written (figures only when the record is
long enough for a waterfall) and the contact (time, speed, bearing, film) is printed and stored in
``runup.json``; **4** the run stopped early at ``--max-steps`` or by Ctrl-C — what it integrated is
written (``runup.npz`` holds a checkpoint: ``--resume OUT/runup.npz`` with the same arguments
continues it); 2 bad input or a diverged integration (``frb runup: error: ...`` with time, speed,
bearing; what was integrated up to there is written first).
"""
from __future__ import annotations

import argparse
import sys
from frbenv.infra.jsonout import dumps_strict

#: exit code of a run-up that stopped at a film contact (results written)
EXIT_CONTACT = 3
#: exit code of a run-up stopped early by --max-steps or Ctrl-C (partial results and checkpoint written)
EXIT_STOPPED = 4


def register(subparsers) -> None:
    """Add the ``runup`` subcommand."""
    from frbenv.cli.common import add_design_argument, add_film_model_arguments, add_force_argument
    from frbenv.cli.common import add_colour_scale_arguments, add_pressure_torque_argument
    from frbenv.nonlinear.settings import DEFAULT_UNBALANCE_SCALE
    p = subparsers.add_parser(
        "runup", help="nonlinear run-up: waterfalls, orbits, Sub 1/2/3 and CLC regimes",
        description=(
            "Nonlinear transient run-up (frbenv.nonlinear.runup.simulate: modal FE rotor, both nonlinear films "
            "of every floating ring, ring spin from its torque balance, unbalance with the run-up "
            "term, gravity; IMEX ARK5(4)8L[2]SA) over a linear speed ramp, from the static "
            "equilibrium at the start speed. Writes runup.npz, waterfall_3d.png, waterfall_map.png, "
            "displacement_vs_speed.png, orbits.png, regimes.json and runup.json into --out and prints "
            "the regimes, jump speeds, peak film eccentricities and wall time. Exit code 0: reached "
            "the stop speed; 3: a film reached --contact-limit (where and when is printed; what was "
            "computed is written); 4: stopped early at --max-steps or by Ctrl-C (what was computed is "
            "written, --resume continues it); 2: bad input or a diverged integration."),
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    add_design_argument(p)
    p.add_argument("--inner", type=float, default=1.0, help="inner clearance multiplier (of the design's)")
    p.add_argument("--outer", type=float, default=1.0, help="outer clearance multiplier (of the design's)")
    p.add_argument("--bearing", default="both",
                   help="floating ring bearing(s) the multipliers apply to: compressor, turbine, both, "
                        "or a bearing name of the design")
    p.add_argument("--duration-s", type=float, default=2.0, help="simulated time of the ramp, s")
    p.add_argument("--start-rpm", type=float, default=10_000.0, help="speed at t = 0, rpm")
    p.add_argument("--stop-rpm", type=float, default=None,
                   help="speed at the end, rpm (default: the design's max_speed_rpm)")
    p.add_argument("--unbalance-scale", type=float, default=DEFAULT_UNBALANCE_SCALE,
                   help="multiplies the design's unbalance (the same default as simulate(); the paper's "
                        "run-ups: 0.25, 1/4 of the limits)")
    add_pressure_torque_argument(p)
    p.add_argument("--max-steps", type=int, default=None,
                   help="stop after this many accepted integrator steps (partial results and a checkpoint "
                        "are written, exit code 4; default: the solver's limit, 20 000 000)")
    p.add_argument("--resume", default=None, metavar="NPZ",
                   help="continue the stopped run in this runup.npz (same arguments as the run it continues)")
    p.add_argument("--implicit-journals", choices=("auto", "on", "off"), default="auto",
                   help="inner-film loads on the journals in the implicit part of the integrator (on), explicit "
                        "(off) or chosen from the journal's film eigenvalue at the start (auto, default: implicit "
                        "above 2e5 1/s, light journals; the baseline's are explicit)")
    p.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance of the integrator")
    p.add_argument("--atol-m", type=float, default=1e-10, help="absolute tolerance, m of displacement")
    p.add_argument("--contact-limit", type=float, default=0.98,
                   help="film eccentricity ratio taken as contact (the run stops there)")
    p.add_argument("--samples-per-rev", type=float, default=30.0, help="output samples per rev at top speed")
    p.add_argument("--station", default=None,
                   help="station of the waterfall and displacement plot (default: compressor_nose if the "
                        "design has it, else its first station)")
    p.add_argument("--direction", choices=("x", "y", "xy"), default="x",
                   help="displacement direction of the waterfall; xy: complex (forward/backward whirl)")
    p.add_argument("--max-frequency-hz", type=float, default=None,
                   help="top of the waterfall frequency axis (default: 1.5 x the top speed's 1X frequency)")
    add_colour_scale_arguments(p)
    add_film_model_arguments(p, "; fdm takes about 30x the short model's time at the default grid, "
                       "14x at --fdm-grid 32 8")
    p.add_argument("--out", default="frb-out/runup", help="output folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_force_argument(p)
    p.set_defaults(func=cmd_runup)


def _bearing_selection(design, choice: str):
    """None (all floating ring bearings) or the name of one, from compressor|turbine|both|NAME."""
    from frbenv.model.design import FloatingRingBearing
    names = [b.name for b in design.bearings if isinstance(b, FloatingRingBearing)]
    if not names:
        raise ValueError(f"design {design.name!r} has no floating ring bearing to run up")
    if choice == "both":
        return None
    if choice in names:
        return choice
    hits = [n for n in names if choice in ("compressor", "turbine") and n.startswith(choice)]
    if len(hits) != 1:
        raise ValueError(f"--bearing must be compressor, turbine, both or one of {names}, got {choice!r}")
    return hits[0]


def cmd_runup(args) -> int:
    import time

    import numpy as np

    from frbenv.cli.common import check_speed, compile_notice, design_from_args, out_dir
    from frbenv.model.checks import integer
    from frbenv.model.errors import InputError
    from frbenv.nonlinear.result import RunUp, default_station
    from frbenv.nonlinear.runup import SolverSettings, simulate

    t0 = time.perf_counter()
    base = design_from_args(args)
    which = _bearing_selection(base, args.bearing)
    design = base.with_clearances(args.inner, args.outer, bearing=which)
    check_speed(args.start_rpm, base, force=args.force, option="--start-rpm")
    stop = check_speed(args.stop_rpm, base, force=args.force, option="--stop-rpm")
    stop = base.max_speed_rpm if stop is None else stop
    station = args.station
    if station is None:
        station = default_station(design.stations, design.stations.values())
    elif station not in design.stations:
        raise InputError(f"--station {station!r}: the design has stations {list(design.stations)}")
    from frbenv.films.fdm import FdmGrid
    FdmGrid(*args.fdm_grid)            # bad grid -> ValueError before any work
    limits = {} if args.max_steps is None else {"max_steps": integer(args.max_steps, "--max-steps", low=1)}
    journals = {"auto": "auto", "on": True, "off": False}[args.implicit_journals]
    solver = SolverSettings(rtol=args.rtol, atol=args.atol_m, samples_per_rev=args.samples_per_rev,
                            implicit_journals=journals, **limits)
    resume = None if args.resume is None else RunUp.load(args.resume)
    out = out_dir(args.out)
    fdm = args.film_model == "fdm" or (args.film_model is None and any(
        getattr(b, "film_model", "short") == "fdm" for b in design.floating_ring_bearings))
    compile_notice("runup", *(("fdm",) if fdm else ()), quiet=args.quiet)
    r = simulate(design, args.start_rpm, stop, args.duration_s, unbalance_scale=args.unbalance_scale,
                 contact_limit=args.contact_limit, film_model=args.film_model,
                 fdm_grid=tuple(args.fdm_grid), fdm_cavitation=args.cavitation,
                 pressure_torque=args.pressure_torque, solver=solver, progress=not args.quiet,
                 resume=resume)
    r.save(out / "runup.npz")
    files = ["runup.npz"]
    report, report_error = None, None
    try:
        from frbenv.plots.runup import write_report
        inner = [b.inner_clearance_m for b in design.floating_ring_bearings]
        report = write_report(r, out, station=station, direction=args.direction, log=args.log,
                              max_frequency_hz=args.max_frequency_hz, clearance_m=min(inner) if inner else None,
                              label=f"{design.name} (inner {args.inner:g}, outer {args.outer:g})")
        files += report["files"]
    except ValueError as exc:          # too short a record for a waterfall (an early contact or stop)
        if r.completed:
            raise
        report_error = str(exc)
    from frbenv.model.tip import tip_margins
    margins = tip_margins(design, r.station_xy_m, r.station_names, r.speed_rpm)
    wall = time.perf_counter() - t0
    c = r.contact
    summary = {
        "design": design.name, "design_hash": design.hash,
        "clearance_multipliers": {"inner": args.inner, "outer": args.outer,
                                  "bearing": "both" if which is None else which},
        "clearances_m": {b.name: {"inner": b.inner_clearance_m, "outer": b.outer_clearance_m}
                         for b in design.floating_ring_bearings},
        "start_rpm": args.start_rpm, "stop_rpm": stop, "duration_s": args.duration_s,
        "unbalance_scale": args.unbalance_scale,
        "reached_rpm": float(r.speed_rpm[-1]) if len(r.speed_rpm) else args.start_rpm,
        "stop_reason": r.stop_reason, "stop_message": (r.stop_info or {}).get("message"),
        "pressure_torque": args.pressure_torque, "station": station,
        "contact": None if c is None else {"t_s": c.t_s, "speed_rpm": c.speed_rpm, "bearing": c.bearing,
                                           "film": c.film, "eccentricity": c.eccentricity},
        "max_eccentricity": r.max_eccentricity,
        # per station with a [tip_clearance_m]: margin_m = tip clearance - max |x + iy| over the run-up, m
        "tip_margins": {k: m.to_dict() for k, m in margins.items()},
        "regimes": [] if report is None else [
            {k: g[k] for k in ("label", "start_rpm", "stop_rpm", "shape", "max_amplitude_um", "clc", "text", "film",
                               "frequency_hz", "ratio", "max_sync_amplitude_um")}
            for g in report["regimes"]],
        "transitions": [] if report is None else report["transitions"],
        "clc": [] if report is None else report["clc"],
        "report_error": report_error,
        "film_models": dict(zip(r.bearing_names, r.settings.get("film_models", []))),
        "thermal": r.settings.get("thermal", "off"),
        "bearing_types": dict(zip(r.bearing_names, r.settings.get("bearing_types", []))),
        "solver": {k: r.settings[k] for k in ("method", "rtol", "atol_m", "n_modes", "implicit_journals",
                                              "journal_film_eigenvalue_1_s", "steps", "rejected",
                                              "integration_wall_s", "fdm_grid", "fdm_cavitation",
                                              "fdm_jacobian", "fdm_solves") if k in r.settings},
        "simulation_wall_s": r.wall_s, "wall_s": wall,
        "files": files + ["runup.json"],
    }
    (out / "runup.json").write_text(dumps_strict(summary, indent=2))

    print(f"run-up of {design.name!r} (inner x{args.inner:g}, outer x{args.outer:g}, "
          f"{'both bearings' if which is None else which}), {args.start_rpm:.0f} -> {stop:.0f} rpm in "
          f"{args.duration_s:g} s simulated, unbalance x{args.unbalance_scale:g}, films "
          f"{'/'.join(sorted(set(r.settings.get('film_models', ['short']))))}: "
          f"{r.settings.get('steps', '?')} steps, simulation {r.wall_s:.1f} s, total {wall:.1f} s wall")
    for g in summary["regimes"]:
        if g["label"] == "sync":
            print(f"  {g['text']} (1X up to {g['max_amplitude_um']:.1f} um)")
        else:
            print(f"  {g['text']}: {g['film']}-film whirl, {g['shape'] or 'shape unknown'}, "
                  f"{g['ratio'][0]:.2f}-{g['ratio'][1]:.2f} X, up to {g['max_amplitude_um']:.1f} um "
                  f"(1X up to {g['max_sync_amplitude_um']:.1f} um)")
    for t in summary["transitions"]:
        if t["kind"] == "jump":
            print(f"  jump {t['from']} -> {t['to']} at {t['speed_rpm']:.0f} rpm "
                  f"({t['frequency_before_hz']:.0f} -> {t['frequency_after_hz']:.0f} Hz)")
        elif t["kind"] == "shape change":
            print(f"  shape change {t['from']} -> {t['to']} at {t['speed_rpm']:.0f} rpm (one whirl track, "
                  f"{t['frequency_before_hz']:.0f} -> {t['frequency_after_hz']:.0f} Hz)")
    for rng in summary["clc"]:
        print(f"  CLC (critical limit cycle) from {rng['start_rpm']:.0f} to {rng['stop_rpm']:.0f} rpm")
    for name, e in r.max_eccentricity.items():
        print(f"  peak eccentricity {name}: inner film {e['inner']:.3f}, outer film {e['outer']:.3f}")
    for m in margins.values():
        at = "" if m.speed_rpm is None else f" at {m.speed_rpm:.0f} rpm"
        print(f"  tip margin {m.station}: {m.margin_m * 1e6:.1f} um (tip clearance {m.tip_clearance_m * 1e6:.1f} um "
              f"- largest radial excursion {m.max_excursion_m * 1e6:.1f} um{at})")
        if m.rub:
            print(f"WARNING: RUB at {m.station}: the orbit reaches {m.max_excursion_m * 1e6:.1f} um{at}, beyond the "
                  f"tip clearance {m.tip_clearance_m * 1e6:.1f} um (margin {m.margin_m * 1e6:.1f} um)")
    print(f"wrote {', '.join(summary['files'])} in {out}")
    if c is not None:
        msg = (f"CONTACT: the {c.film} film of {c.bearing} reached eccentricity {c.eccentricity:.3f} "
               f"(limit {args.contact_limit:g}) at t = {c.t_s:.4f} s, {c.speed_rpm:.0f} rpm; the run-up "
               f"stopped there" + (f" (no waterfall: {report_error})" if report_error else ""))
        print(msg, file=sys.stderr)
        return EXIT_CONTACT
    if r.stop_reason in ("max_steps", "interrupted"):
        print(f"STOPPED EARLY: {r.stop_info['message']}; the run-up up to there is written "
              f"(continue it: frb runup ... --resume {out / 'runup.npz'})"
              + (f" (no waterfall: {report_error})" if report_error else ""), file=sys.stderr)
        return EXIT_STOPPED
    if not r.completed:                # diverged: written, then an error (exit code 2)
        raise ValueError(f"{r.stop_info['message']}; what was integrated up to there is written in {out}")
    if len(r.t_s) and not np.isfinite(r.station_xy_m).all():     # never silently
        raise ValueError("the run-up produced non-finite displacements")
    return 0
