"""``frb bifurcation``: Hopf points, periodic whirl branches with Floquet stability, secondary
bifurcations and up/down sweeps of the settled state (frbenv.bifurcation.continuation).

Writes into ``--out``: ``bifurcation.png`` (p-p at the station and the largest film eccentricities
against speed: branches stable solid / unstable dashed, sweeps, Hopf points, folds, secondary
bifurcations, a run-up's envelope with ``--runup``), ``frequencies.png`` (whirl frequency in Hz,
over Ω and over Ω_ring) and ``bifurcation.json`` (``Bifurcation.to_json()``; ``--json`` prints it).
"""
from __future__ import annotations

import argparse
from frbenv.cli.common import save_figure
from frbenv.infra.jsonout import dumps_strict, emit

__all__ = ["register"]


def register(subparsers) -> None:
    """Add the ``bifurcation`` subcommand."""
    from frbenv.cli.common import add_design_argument, add_force_argument
    p = subparsers.add_parser(
        "bifurcation", help="Hopf points, whirl branches, Floquet stability and hysteresis sweeps (PNG + JSON)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Bifurcation diagram of the nonlinear model at constant speeds: the Hopf points of the linear "
            "screen (with criticality), the periodic whirl orbit traced from the first (--all-hopf: from each) by "
            "pseudo-arclength continuation in speed (Newton multiple shooting, Floquet multipliers: stable or not; "
            "folds passed and reported, Neimark-Sacker, period-doubling and branch points; branch jumps flagged), "
            "and the settled state swept up and down the speed range (hysteresis). Writes bifurcation.png, "
            "frequencies.png and bifurcation.json into --out. Costs about 0.1 s per orbit and 0.07 s per sweep "
            "speed (the baseline from 40 to 220 krpm: 248 orbits and 2 x 37 sweep speeds, 32-40 s of CPU on one "
            "core, benchmarks/RESULTS.md)."))
    add_design_argument(p)
    p.add_argument("--inner", type=float, default=1.0, help="inner clearance multiplier (both bearings)")
    p.add_argument("--outer", type=float, default=1.0, help="outer clearance multiplier (both bearings)")
    p.add_argument("--speeds", default=None, metavar="LO:HI",
                   help="speed range, rpm (default 10000:the design's max_speed_rpm)")
    p.add_argument("--continuation", choices=("arclength", "natural"), default="arclength",
                   help="how a branch is followed: pseudo-arclength from the Hopf point, passing folds (default), "
                        "or natural-parameter continuation in speed (stops at folds or steps across them)")
    p.add_argument("--step-rpm", type=float, default=5000.0,
                   help="largest continuation step (default 5000; arclength: in its metric, the Hopf speed as scale)")
    p.add_argument("--min-step-rpm", type=float, default=None,
                   help="smallest continuation step before the branch is given up (default min(1250, step/2))")
    p.add_argument("--sweep-step-rpm", type=float, default=5000.0, help="speed step of the sweeps (default 5000)")
    p.add_argument("--no-sweeps", dest="sweeps", action="store_false", help="branches only")
    p.add_argument("--no-branches", dest="branches", action="store_false",
                   help="Hopf points and sweeps only (the cheap diagram)")
    p.add_argument("--all-hopf", action="store_true",
                   help="trace a branch from every destabilising Hopf point (default: the first, where the "
                        "equilibrium loses stability)")
    p.add_argument("--period-doubling-branches", action="store_true",
                   help="also trace the doubled-period orbit from each period-doubling point where a stable orbit "
                        "period-doubles (at most 2, 40 orbits each; arclength only; costs about as much again)")
    p.add_argument("--station", default=None,
                   help="station of the amplitude plot (default compressor_nose, else the first station)")
    p.add_argument("--runup", default=None, metavar="RUN.npz", help="a run-up (frb runup's runup.npz) to overlay")
    p.add_argument("--out", default="frb-out/bifurcation", help="output folder")
    p.add_argument("--json", action="store_true", help="print the JSON")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    add_force_argument(p)
    p.set_defaults(func=cmd_bifurcation)


def _speeds(text, design, force):
    from frbenv.cli.common import check_speed
    from frbenv.model.errors import InputError
    if text is None:
        return 10_000.0, float(design.max_speed_rpm)
    parts = str(text).split(":")
    if len(parts) != 2:
        raise InputError(f"--speeds must be LO:HI in rpm (e.g. 10000:220000), got {text!r}")
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise InputError(f"--speeds must be LO:HI in rpm (e.g. 10000:220000), got {text!r}") from None
    lo = check_speed(lo, design, force=force, option="--speeds LO")
    hi = check_speed(hi, design, force=force, option="--speeds HI")
    if not lo < hi:
        raise InputError(f"--speeds: LO {lo:g} must be below HI {hi:g}")
    return lo, hi


def cmd_bifurcation(args) -> int:
    from frbenv import plots  # noqa: F401  (matplotlib backend)
    from frbenv.bifurcation.continuation import bifurcation
    from frbenv.cli.common import compile_notice, design_from_args, out_dir
    from frbenv.model.errors import InputError
    from frbenv.nonlinear.result import default_station
    from frbenv.plots import bifurcation as figs
    base = design_from_args(args)
    design = base.with_clearances(args.inner, args.outer)
    lo, hi = _speeds(args.speeds, base, args.force)
    station = args.station or default_station(design.stations)
    if station not in design.stations:
        raise InputError(f"--station {station!r} is not a station of {design.name!r} "
                         f"(stations: {', '.join(design.stations)})")
    runup = None
    if args.runup is not None:
        from frbenv.nonlinear.result import RunUp
        runup = RunUp.load(args.runup)
    out = out_dir(args.out)
    compile_notice("linear", "runup", quiet=args.quiet)
    kw = {"all_hopf": True} if args.all_hopf else {}
    if not args.branches:
        kw["branches"] = False
    if args.period_doubling_branches:
        if args.continuation != "arclength":
            raise InputError("--period-doubling-branches needs --continuation arclength")
        kw["period_doubling"] = True
    from frbenv.model.checks import real
    step = real(args.step_rpm, "--step-rpm", low=0.0, low_open=True)
    min_step = min(1250.0, step / 2) if args.min_step_rpm is None else real(
        args.min_step_rpm, "--min-step-rpm", low=0.0, low_open=True, high=step)
    b = bifurcation(design, lo, hi, step_rpm=step, min_step_rpm=min_step, sweeps=args.sweeps,
                    sweep_step_rpm=args.sweep_step_rpm, progress=not args.quiet, continuation=args.continuation,
                    **kw)
    envelope = None
    if runup is not None:
        from frbenv.signal.envelope import displacement_envelope
        if station not in runup.station_names:
            raise InputError(f"--runup {args.runup}: the run-up has no station {station!r} "
                             f"(it has {', '.join(runup.station_names)})")
        envelope = displacement_envelope(runup.t_s, runup.speed_rpm, runup.displacement(station, "x"),
                                         label=f"({runup.settings.get('duration_s', '?')} s ramp)")
    save_figure(figs.diagram(b, station=station, envelope=envelope), out / "bifurcation.png", dpi=120)
    save_figure(figs.frequencies(b), out / "frequencies.png", dpi=120)
    data = b.to_json()
    (out / "bifurcation.json").write_text(dumps_strict(data, indent=1))
    if args.json:
        emit(data, indent=1)
        return 0
    for h in b.hopf:
        print(f"Hopf {h.speed_rpm:9.0f} rpm  {h.family:<12} {h.frequency_hz:7.1f} Hz  {h.direction}, {h.criticality}")
    for i, br in enumerate(b.branches):
        st = sum(bool(c.stable) for c in br.cycles)
        print(f"branch {i} from {br.hopf.speed_rpm:.0f} rpm ({br.origin}, {br.method}): {len(br.cycles)} orbits "
              f"{br.speed_rpm.min():.0f}-{br.speed_rpm.max():.0f} rpm, {st} stable, {len(br.located_folds)} folds; "
              f"{br.end}")
    for s in b.secondary:
        if "frequency_modulo_hz" in s:
            print(f"{s['kind']} at {s['speed_rpm']:.0f} rpm (multiplier angle frequency {s['frequency_hz']:.1f} Hz, "
                  f"defined modulo the orbit's {s['frequency_modulo_hz']:.1f} Hz)")
        else:
            print(f"{s['kind']} at {s['speed_rpm']:.0f} rpm (frequency {s['frequency_hz']:.1f} Hz)")
    for f in b.folds:
        print(f"fold at {f['speed_rpm']:.0f} rpm: {f['kind']}")
    for t in b.tori:
        verdict = {True: "stable (a kick returns to it)", False: "not stable to a kick", None: "unsettled"}[t["stable"]]
        kind = "quasi-periodic" if t["quasi_periodic"] else "periodic"
        print(f"settled whirl {t['speed_rpm']:.0f} rpm above the Neimark-Sacker point at {t['ns_speed_rpm']:.0f} rpm: "
              f"{kind}, {t['size_um']:.1f} ± {t['uncertainty_um']:.1f} µm, f1 {t['whirl_hz']:.1f} Hz, modulation "
              f"{t['modulation_hz']:.1f} Hz (multiplier angle {t['ns_frequency_hz']:.1f} Hz mod "
              f"{t['ns_modulo_hz']:.1f} Hz), {verdict}")
    for j in b.jumps:
        print(f"{j['kind']} at {j['speed_rpm']:.0f} rpm (from {j['from_rpm']:.0f} rpm, period change "
              f"{j['period_change'] * 100:+.3f} %)")
    if b.sweeps:
        hy = b.hysteresis()
        for h in hy:
            span = (f"{h['from_rpm']:.0f} rpm" if h["from_rpm"] == h["to_rpm"]
                    else f"{h['from_rpm']:.0f}-{h['to_rpm']:.0f} rpm")
            print(f"hysteresis {span}: the sweeps settle in different states, up {h['up_um']:.1f} µm vs down "
                  f"{h['down_um']:.1f} µm at {h['speed_rpm']:.0f} rpm")
        if not hy:
            print("no hysteresis: the up and down sweeps settle in the same states")
    print(f"wrote {out / 'bifurcation.png'}, frequencies.png, bifurcation.json ({b.wall_s:.1f} s)")
    return 0
