"""Run-ups on any rotor: frbenv's IMEX stepper against SciPy LSODA on the same right-hand side.

    python benchmarks/bench_any_rotor.py [--quick]

Side by side in one run, each rotor with the same model, start state, per-component tolerances
and output grid for both integrators (frbenv.nonlinear.runup.solve_ivp_runup drives the same
numba right-hand side):

* the light-journal Jeffcott rotor of the tests (tests/frbenv/data/light_journal_rotor.toml, after
  the peer code's rotor: 3 kg disk, 5 g journals, 25 mm journals, 50/70 µm clearances),
  0.6 → 60 krpm at 200 Hz/s (4.95 s), implicit journals chosen by ``implicit_journals="auto"``;
  and a short segment with the journals forced explicit, the partition the baseline uses;
* every rotor of the test suite: the baseline (10 → 220 krpm over 2 s and a 0.2 s segment), the
  light-journal rotor, the two-ring + linear-bearing rotor of test_runup_any_rotor.

Reported: wall time of each (numba compiled before timing), ratio IMEX / LSODA, steps, and the
peak-to-peak whirl at the disk / compressor nose over the last 10 % of the run for both. One BLAS
thread, one core. ``--quick``: shorter runs.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import copy  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

import frbenv  # noqa: E402
from frbenv.model.design import parse_design  # noqa: E402
from frbenv.nonlinear.runup import SolverSettings, simulate, solve_ivp_runup  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
LIGHT = ROOT / "tests" / "frbenv" / "data" / "light_journal_rotor.toml"


def two_rings_and_linear():
    """The baseline with a linear bearing mid-shaft (as test_runup_any_rotor._three("linear"))."""
    d = tomllib.loads(frbenv.load_design().to_toml())
    lin = {"type": "linear", "name": "middle", "node": 9, "stiffness_n_m": [[2e6, 0.0], [0.0, 2e6]],
           "damping_ns_m": [[50.0, 0.0], [0.0, 50.0]]}
    d["bearing"] = d["bearing"] + [lin]
    d["stations"] = dict(d["stations"], middle=9)
    return parse_design(copy.deepcopy(d))


def pp_tail(r, station):
    x = r.displacement(station, "x")
    return float(np.ptp(x[-max(len(x) // 10, 2):]))


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(quick: bool = False):
    light = frbenv.load_design(LIGHT)
    base = frbenv.load_design()
    lin = two_rings_and_linear()
    # compile both routes first
    simulate(light, 3000, 3100, 0.002)
    simulate(base, 50_000, 50_100, 0.002)
    solve_ivp_runup(base, 50_000, 50_100, 0.002)
    light_dur = (60_000 - 600) / 12_000 * (0.2 if quick else 1.0)
    cases = [
        ("light-journal Jeffcott, 0.6 → 60 krpm at 200 Hz/s", light, 600, 600 + 12_000 * light_dur,
         light_dur, "disk"),
        ("baseline 10 → 220 krpm in 2 s", base, 10_000, 220_000, 0.4 if quick else 2.0, "compressor_nose"),
        ("baseline 100 → 110 krpm in 0.2 s", base, 100_000, 110_000, 0.2, "compressor_nose"),
        ("two rings + linear bearing 50 → 60 krpm in 0.2 s", lin, 50_000, 60_000, 0.2, "compressor_nose"),
    ]
    lines = ["| rotor and run | IMEX s | journals | steps | LSODA s | IMEX / LSODA | p-p tail IMEX / LSODA µm |",
             "|---|---|---|---|---|---|---|"]
    for title, d, a, b, dur, station in cases:
        r, t_i = timed(lambda: simulate(d, a, b, dur))
        s, t_l = timed(lambda: solve_ivp_runup(d, a, b, dur))
        lines.append(f"| {title} | {t_i:.2f} | {'implicit' if r.settings['implicit_journals'] else 'explicit'} "
                     f"(λ_J {r.settings['journal_film_eigenvalue_1_s']:.2g} 1/s) | {r.settings['steps']} | "
                     f"{t_l:.2f} | **{t_i / t_l:.3f}** | {pp_tail(r, station) * 1e6:.3f} / "
                     f"{pp_tail(s, station) * 1e6:.3f} |")
        print(lines[-1], flush=True)
    # the light rotor with the baseline's partition (journals explicit) on a short segment
    seg = (3000, 3600, 0.05)
    ex, t_e = timed(lambda: simulate(light, *seg, solver=SolverSettings(implicit_journals=False)))
    im, t_m = timed(lambda: simulate(light, *seg, solver=SolverSettings(implicit_journals=True)))
    lines += ["", f"Light-journal rotor, 3.0 → 3.6 krpm in 0.05 s: journals explicit {t_e:.2f} s "
              f"({ex.settings['steps']} steps, {ex.settings['rejected']} rejected), implicit {t_m:.3f} s "
              f"({im.settings['steps']} steps): **{t_e / t_m:.0f}×**; p-p at the disk over the last 10 % "
              f"{pp_tail(ex, 'disk') * 1e6:.4f} vs {pp_tail(im, 'disk') * 1e6:.4f} µm."]
    record("Run-ups on any rotor: IMEX (implicit_journals='auto') vs SciPy LSODA, same RHS", lines)


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
