"""Finite-difference Reynolds film (film_model="fdm") vs the short-bearing closed form, side by side.

    python benchmarks/bench_reynolds.py [--steps 2000]

* µs per film solve at the default grid (48 x 12, mid-plane mirror) on the baseline's films at
  their 220 krpm equilibrium, along a whirl orbit sampled like a run-up's time steps: cold (direct
  solve, then PSOR) and warm-started from the previous step's field; Reynolds (PSOR), Gümbel
  (direct separable solve) and both with feed holes (point SOR); the short-bearing force kernel on the same
  states for the ratio (all from numba loops, no Python in between);
* ms per ring equilibrium (both films + ring speed + K, C by perturbation) and per linear point
  (``frbenv.linear.stability`` at 220 krpm with the rotor prepared), fdm vs short.

    python benchmarks/bench_reynolds.py --runup-only [--runup-s 2.0] [--save DIR]

* nonlinear run-up (``frbenv.nonlinear.runup.simulate``) of the baseline 10 → 220 krpm, fdm films vs short
  films side by side (unbalance ×0.25 as ``frb runup``); the Newton matrices of the fdm ring solve
  on a 0.2 s piece of the same ramp rate (100 → 121 krpm); and the short path before/after the fdm
  films were added (bench_runup's default row, in subprocesses, the pre-fdm package extracted from
  git commit c663b03), interleaved.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import median_time, record  # noqa: E402

from frbenv.films import fdm as R  # noqa: E402
from frbenv.films import fdm_kernels as rk  # noqa: E402
from frbenv.model.design import load_design  # noqa: E402
from frbenv.films.short import short_bearing_force  # noqa: E402
from frbenv.films.ring import ring_equilibrium  # noqa: E402
from frbenv.linear import stability  # noqa: E402
from frbenv.linear.system import LinearModel, prepare  # noqa: E402


@njit(cache=True)
def _orbit_fdm(xs, ys, vxs, vys, wj, wb, mu, r, l, c, ps, warm, grid, p, work, mask):
    fsum = 0.0
    iters = 0
    for k in range(xs.size):
        out = rk.fdm_film(xs[k], ys[k], vxs[k], vys[k], wj, wb, mu, r, l, c, ps, 0.0,
                          warm and k > 0, grid, p, work, mask)
        fsum += out[0] + out[1]
        iters += out[6]
    return fsum, iters


@njit(cache=True)
def _orbit_short(xs, ys, vxs, vys, wj, wb, mu, r, l, c):
    fsum = 0.0
    for k in range(xs.size):
        fx, fy = short_bearing_force(xs[k], ys[k], vxs[k], vys[k], wj, wb, mu, r, l, c)
        fsum += fx + fy
    return fsum


def _orbit(film, c, steps):
    """A sub-synchronous whirl of amplitude 0.1 c about the static position, 40 steps per period."""
    x0, y0 = film.x_m, film.y_m
    wh = 2 * math.pi * 500.0
    t = np.arange(steps) * (2 * math.pi / wh) / 40
    a = 0.1 * c
    xs, ys = x0 + a * np.cos(wh * t), y0 + a * np.sin(wh * t)
    return xs, ys, -a * wh * np.sin(wh * t), a * wh * np.cos(wh * t)


_BEFORE_AFTER = r"""
import sys, time
sys.path.insert(0, sys.argv[1])
import frbenv
from frbenv.nonlinear.runup import simulate
d = frbenv.load_design()
simulate(d, 10_000, 10_000, 1e-3)
t = time.perf_counter()
r = simulate(d, 10_000, 220_000, 2.0)
print(time.perf_counter() - t, r.settings["integration_wall_s"], r.settings["steps"], frbenv.__file__)
"""

PRE_FDM_COMMIT = "c663b03"


def _short_before_after(repeat: int = 2) -> list[str]:
    """bench_runup's default row (10 → 220 krpm, 2 s, unbalance ×1) with the pre-fdm kernels and
    with the current ones, each in a fresh process, interleaved."""
    import subprocess
    import tempfile
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "archive", PRE_FDM_COMMIT, "frbenv"], cwd=root, capture_output=True,
                              check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
        rows = {"before": [], "after": []}
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
        for _ in range(repeat):
            for tag, path in (("before", tmp), ("after", str(root))):
                e = env if tag == "before" else dict(os.environ)
                out = subprocess.run([sys.executable, "-c", _BEFORE_AFTER, path], capture_output=True, text=True,
                                     check=True, env=e).stdout.split()
                rows[tag].append((float(out[0]), float(out[1]), int(out[2])))
    lines = ["", "Short films, bench_runup's default row (10 → 220 krpm, 2 s, unbalance ×1) before "
             f"(git {PRE_FDM_COMMIT}, no fdm path) and after, fresh processes, interleaved:", "",
             "| kernels | wall s (each run) | integration s | steps |", "|---|---|---|---:|"]
    for tag in ("before", "after"):
        v = rows[tag]
        lines.append(f"| {tag} | {', '.join(f'{w:.2f}' for w, _, _ in v)} | "
                     f"{', '.join(f'{i:.2f}' for _, i, _ in v)} | {v[0][2]} |")
    b = min(i for _, i, _ in rows["before"])
    a = min(i for _, i, _ in rows["after"])
    lines.append(f"\nAfter / before (best integration time): {a / b:.3f}; identical step counts: "
                 f"{len({x[2] for x in rows['before'] + rows['after']}) == 1}.")
    return lines


_FDM_BEFORE_AFTER = r"""
import sys, time
sys.path.insert(0, sys.argv[1])
import frbenv
from frbenv.nonlinear.runup import simulate
d = frbenv.load_design()
dur = float(sys.argv[2])
stop = 10_000 + 210_000 * dur / 2.0
for fm in ("short", "fdm"):
    simulate(d, 10_000, 10_000, 1e-3, film_model=fm)
res = []
for fm in ("short", "fdm"):
    t = time.perf_counter()
    r = simulate(d, 10_000, stop, dur, unbalance_scale=0.25, film_model=fm)
    res += [time.perf_counter() - t, r.settings["steps"]]
pk = r.peak_eccentricity
print(*res, float(abs(pk).max()), frbenv.__file__)
"""

#: the fdm run-up before the run-up's film call was specialised (force-only Gümbel call,
#: interleaved cyclic solves, row-wise sub-cell force sums)
PRE_FAST_FILM_COMMIT = "95220f5"


def _fdm_before_after(duration_s: float) -> list[str]:
    """The run-up of runup_section (short and fdm films, same process) with the kernels of git
    PRE_FAST_FILM_COMMIT and with the current ones, fresh processes, interleaved."""
    import subprocess
    import tempfile
    root = Path(__file__).resolve().parents[1]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        arch = subprocess.run(["git", "archive", PRE_FAST_FILM_COMMIT, "frbenv"], cwd=root,
                              capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
        for tag, path in (("before", tmp), ("after", str(root))):
            # fresh numba caches: a cached caller does not see a changed callee module
            env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / f"numba-cache-{tag}"))
            out = subprocess.run([sys.executable, "-c", _FDM_BEFORE_AFTER, path, str(duration_s)],
                                 capture_output=True, text=True, check=True, env=env).stdout.split()
            rows[tag] = (float(out[0]), int(out[1]), float(out[2]), int(out[3]), float(out[4]))
    lines = ["", f"fdm run-up before (git {PRE_FAST_FILM_COMMIT}) and after the run-up's film call was "
             "specialised (force-only Gümbel call, interleaved cyclic solves), each with its short run in "
             "the same fresh process:", "",
             "| kernels | short wall s | fdm wall s | fdm steps | fdm / short | peak ε (fdm) |",
             "|---|---:|---:|---:|---:|---:|"]
    for tag, (ws, _, wf, nf, pk) in rows.items():
        lines.append(f"| {tag} | {ws:.2f} | {wf:.2f} | {nf} | **{wf / ws:.1f}×** | {pk:.6f} |")
    lines.append(f"\nfdm wall time after / before: {rows['after'][2] / rows['before'][2]:.2f}; identical fdm "
                 f"step counts and peak ε: {rows['after'][3] == rows['before'][3] and rows['after'][4] == rows['before'][4]}.")
    return lines


def runup_section(duration_s: float, save: str | None) -> list[str]:
    """fdm vs short run-up of the baseline, Newton matrices, short path before/after."""
    from frbenv.nonlinear.runup import FDM_JACOBIANS, SolverSettings, simulate
    from frbenv.spectra import analyse
    d = load_design()
    simulate(d, 10_000, 10_000, 1e-3)
    simulate(d, 10_000, 10_000, 1e-3, film_model="fdm")          # numba load / compile
    stop = 10_000 + 210_000 * duration_s / 2.0
    runs = {}
    for fm, grid in (("short", None), ("fdm", (48, 12)), ("fdm 32 x 8", (32, 8)), ("fdm 24 x 6", (24, 6))):
        kw = {} if grid is None else dict(film_model="fdm", fdm_grid=grid)
        simulate(d, 10_000, 10_000, 1e-4, **kw)
        t = time.perf_counter()
        r = simulate(d, 10_000, stop, duration_s, unbalance_scale=0.25, **kw)
        runs[fm] = (time.perf_counter() - t, r)
        if save:
            Path(save).mkdir(parents=True, exist_ok=True)
            r.save(Path(save) / f"runup_{fm.replace(' ', '')}.npz")
    ws, rs = runs["short"]
    wf, rf = runs["fdm"]
    lines = [f"Run-up of the baseline 10 → {stop / 1e3:.0f} krpm over {duration_s:g} s simulated, unbalance ×0.25, "
             "30 samples/rev, rtol 1e-6, atol 1e-10 m (defaults), one core:", "",
             "| films | wall s | integration s | steps | rejected | Newton iterations | film solves | "
             "µs / film solve (all of fdm's integration) | × short |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for fm, (w, r) in runs.items():
        st = r.settings
        n = st.get("fdm_solves")
        per = f"{st['integration_wall_s'] / n * 1e6:.1f}" if n else "–"
        lines.append(f"| {fm} | {w:.2f} | {st['integration_wall_s']:.2f} | {st['steps']} | {st['rejected']} | "
                     f"{st['newton_iterations']} | {n or '–'} | {per} | {w / ws:.1f} |")
    lines.append(f"\nfdm (default grid 48 x 12) / short wall time: **{wf / ws:.1f}×** (integration only "
                 f"{rf.settings['integration_wall_s'] / rs.settings['integration_wall_s']:.1f}×); film solves per step "
                 f"{rf.settings['fdm_solves'] / rf.settings['steps']:.1f}.")
    for fm, (_, r) in runs.items():
        e = r.max_eccentricity
        lines.append(f"- {fm}: contact {r.contact}; peak ε " + ", ".join(
            f"{b} inner {v['inner']:.3f} outer {v['outer']:.3f}" for b, v in e.items()))
        try:
            a = analyse(r, station="compressor_nose", direction="x")
            lines.append("  regimes: " + "; ".join(
                g.text + ("" if g.label == "sync" else f" ({g.frequency_hz[0]:.0f}–{g.frequency_hz[1]:.0f} Hz, "
                          f"{g.max_amplitude_um:.1f} µm)") for g in a.regimes.regimes))
        except ValueError as exc:     # too short a record
            lines.append(f"  regimes: – ({exc})")
    # Newton matrices on a 0.2 s piece of the ramp
    lines += ["", "Newton matrix of the fdm ring solve, 0.2 s of the same ramp rate (100 → 121 krpm, unbalance ×0.25):",
              "", "| Newton matrix | wall s | steps | Newton iterations / ring stage | film solves / step |",
              "|---|---:|---:|---:|---:|"]
    for jac in FDM_JACOBIANS:
        t = time.perf_counter()
        r = simulate(d, 100_000, 121_000, 0.2, unbalance_scale=0.25, film_model="fdm",
                     solver=SolverSettings(fdm_jacobian=jac))
        w = time.perf_counter() - t
        st = r.settings
        lines.append(f"| {jac}{' (default)' if jac == 'fd-step' else ''} | {w:.2f} | {st['steps']} | "
                     f"{st['newton_iterations'] / (st['steps'] * 7 * 2):.2f} | {st['fdm_solves'] / st['steps']:.1f} |")
    lines += _fdm_before_after(duration_s)
    lines += _short_before_after()
    lines.append(f"\nMachine shared with other jobs (load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores "
                 "at the end): absolute times move with the load, the ratios less.")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--runup-only", action="store_true", help="only the run-up section")
    ap.add_argument("--no-runup", action="store_true", help="skip the run-up section")
    ap.add_argument("--runup-s", type=float, default=2.0, help="simulated time of the run-up (ramp rate kept)")
    ap.add_argument("--save", default=None, help="folder for the two run-ups (runup_short.npz, runup_fdm.npz)")
    args = ap.parse_args()
    if not args.no_runup:
        record("bench_reynolds: run-up with fdm films vs short films", runup_section(args.runup_s, args.save))
    if args.runup_only:
        return
    d = load_design()
    frozen = prepare(d)
    b, load = d.floating_ring_bearings[1], frozen.loads_n[1]
    eq = ring_equilibrium(b, d.oil, 220_000, load)
    lines = ["Film solves along a whirl orbit (amplitude 0.1 c, 40 steps per period) about the 220 krpm",
             f"equilibrium of the baseline's turbine-side films, {args.steps} steps, default grid 48 x 12:", "",
             "| film | model | µs / solve | PSOR iterations / solve | × short |",
             "|---|---|---:|---:|---:|"]
    films = (("inner", eq.inner, b.journal_radius_m, b.inner_length_m, b.inner_clearance_m),
             ("outer", eq.outer, b.ring_outer_radius_m, b.outer_length_m, b.outer_clearance_m))
    holes = R.Feed("holes", n_holes=4, hole_diameter_m=1e-3)
    for name, film, r, l, c in films:
        xs, ys, vxs, vys = _orbit(film, c, args.steps)
        fargs = (film.omega_journal_rad_s, film.omega_bearing_rad_s, film.viscosity_pa_s, r, l, c)
        _orbit_short(xs, ys, vxs, vys, *fargs)
        t_short = median_time(lambda: _orbit_short(xs, ys, vxs, vys, *fargs), repeat=5) / args.steps
        lines.append(f"| {name} | short (closed form) | {t_short * 1e6:.3f} | – | 1 |")
        for label, cav, feed, ps in (("fdm Gümbel (direct)", "gumbel", None, 0.0),
                                     ("fdm Gümbel, 4 holes at 2 bar (SOR)", "gumbel", holes, 2e5),
                                     ("fdm Reynolds (PSOR)", "reynolds", None, 0.0),
                                     ("fdm Reynolds, 4 holes at 2 bar", "reynolds", holes, 2e5)):
            grid = R.make_grid(R.DEFAULT_GRID, feed, cavitation=cav, tol=1e-6)
            p, work, mask = R.new_buffers(grid)
            for warm in (False, True):
                if cav == "gumbel" and feed is None and warm:
                    continue
                run = lambda: _orbit_fdm(xs, ys, vxs, vys, *fargs, ps, warm, grid, p, work, mask)  # noqa: E731
                run()
                t = median_time(run, repeat=3, warmup=0) / args.steps
                it = run()[1] / args.steps
                tag = "" if (cav == "gumbel" and feed is None) else (", warm" if warm else ", cold")
                lines.append(f"| {name} | {label}{tag} | {t * 1e6:.1f} | {it:.1f} | {t / t_short:.0f} |")
    lines += ["", "Ring equilibrium (turbine side, 220 krpm) and linear point (stability at 220 krpm, rotor",
              "prepared), fdm at the default grid and Gümbel cavitation (the default) unless noted:", "",
              "| task | short, ms | fdm, ms | fdm / short |", "|---|---:|---:|---:|"]
    ts = median_time(lambda: ring_equilibrium(b, d.oil, 220_000, load), repeat=20)
    tf = median_time(lambda: ring_equilibrium(b, d.oil, 220_000, load, film_model="fdm"), repeat=5)
    lines.append(f"| ring equilibrium | {ts * 1e3:.3f} | {tf * 1e3:.1f} | {tf / ts:.0f} |")
    fdm_model = LinearModel(film_model="fdm")
    frozen_f = prepare(d, fdm_model)
    ts = median_time(lambda: stability(d, 220_000, frozen=frozen), repeat=10)
    tf = median_time(lambda: stability(d, 220_000, model=fdm_model, frozen=frozen_f), repeat=5)
    lines.append(f"| linear point | {ts * 1e3:.2f} | {tf * 1e3:.1f} | {tf / ts:.1f} |")
    reyn = LinearModel(film_model="fdm", fdm_cavitation="reynolds")
    frozen_r = prepare(d, reyn)
    tr = median_time(lambda: stability(d, 220_000, model=reyn, frozen=frozen_r), repeat=5)
    lines.append(f"| linear point, fdm Reynolds (PSOR) | {ts * 1e3:.2f} | {tr * 1e3:.1f} | {tr / ts:.1f} |")
    coarse = LinearModel(film_model="fdm", fdm_grid=(24, 6))
    frozen_c = prepare(d, coarse)
    tc = median_time(lambda: stability(d, 220_000, model=coarse, frozen=frozen_c), repeat=5)
    lines.append(f"| linear point, fdm grid 24 x 6 | {ts * 1e3:.2f} | {tc * 1e3:.1f} | {tc / ts:.1f} |")
    t0 = time.perf_counter()
    s_short = stability(d, 220_000, frozen=frozen)
    s_fdm = stability(d, 220_000, model=fdm_model, frozen=frozen_f)
    lines += ["", f"Baseline at 220 krpm: min log dec short {s_short.min_logdec:.4f}, fdm {s_fdm.min_logdec:.4f}; "
              "ring speed ratios short " + ", ".join(f"{e.ring_speed_ratio:.4f}" for e in s_short.equilibria)
              + ", fdm " + ", ".join(f"{e.ring_speed_ratio:.4f}" for e in s_fdm.equilibria)
              + f" ({time.perf_counter() - t0:.2f} s). Machine shared with other jobs (loaded)."]
    record("bench_reynolds: finite-difference Reynolds film vs short bearing", lines)


if __name__ == "__main__":
    main()
