"""Nonlinear run-up speed: the baseline 10 → 220 krpm over 2 s simulated.

    python benchmarks/bench_runup.py [--quick]

Side by side in one run, all on the same model, start state, per-component tolerances and output
grid (30 samples/rev at 220 krpm):

* frbenv ``simulate`` (ARK5(4)8L[2]SA, implicit ring films + modal diagonal) at its defaults;
* the same with ARK4(3)6L[2]SA, and with the modal diagonal explicit;
* SciPy ``solve_ivp(method="LSODA")`` driving the same numba right-hand side
  (:func:`frbenv.nonlinear.runup.solve_ivp_runup`);
* a tight reference (rtol 1e-10, atol 1e-14 m) for the accuracy of each: the peak-to-peak
  envelope of the compressor-nose displacement (x and y) in 10 ms blocks, error relative to the
  largest envelope (median over blocks and maximum).

Also the stiffness that rules out an explicit scheme: the fastest eigenvalues of the linearised
system (full FE rotor + rings, frbenv.linear.system) along the run-up, and the step an explicit
ARK5(4) ERK would be held to by stability alone. One BLAS thread, one core.
"""
from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import record  # noqa: E402

from frbenv.model.design import load_design  # noqa: E402
from frbenv.linear.system import LinearModel, system_matrices  # noqa: E402
from frbenv.nonlinear.runup import ARK548, SolverSettings, simulate, solve_ivp_runup  # noqa: E402

START, STOP, DURATION = 10_000.0, 220_000.0, 2.0


def envelope(r, block_s=0.01):
    """Peak-to-peak of the compressor-nose x and y in consecutive blocks (n_blocks, 2), m."""
    x, y = r.displacement("compressor_nose", "x"), r.displacement("compressor_nose", "y")
    idx = np.array_split(np.arange(len(x)), int(round(DURATION / block_s)))
    return np.array([[np.ptp(x[i]), np.ptp(y[i])] for i in idx])


def env_error(r, ref):
    """(median, max) envelope error of ``r`` against the reference run ``ref``."""
    if r.contact is not None or len(r.t_s) != len(ref.t_s):
        return float("nan"), float("nan")
    ref_env = envelope(ref)
    e = envelope(r)
    rel = np.abs(e - ref_env) / ref_env.max()
    return float(np.median(rel)), float(rel.max())


def explicit_step_limit(design, speeds_rpm):
    """Fastest eigenvalue (most negative real part) of the linear system and the largest stable
    step of the ARK5(4)8L[2]SA explicit tableau for it (real-axis stability boundary)."""
    # real-axis stability boundary of the ERK: |R(z)| ≤ 1, R(z) = 1 + z bᵀ(I − zA)⁻¹ 1
    A, b = ARK548.ae, ARK548.b
    one = np.ones(len(b))
    zs = -np.linspace(0.01, 10, 2000)
    R = np.array([1 + z * b @ np.linalg.solve(np.eye(len(b)) - z * A, one) for z in zs])
    boundary = -zs[np.argmax(np.abs(R) > 1.0)]
    out = []
    for s in speeds_rpm:
        M, C, K, *_ = system_matrices(design, s, LinearModel(reduce=False))
        n = M.shape[0]
        Ms = np.linalg.solve(M, np.eye(n))
        Asys = np.block([[np.zeros((n, n)), np.eye(n)], [-Ms @ K, -Ms @ C]])
        lam = np.linalg.eigvals(Asys)
        fast = lam[np.argmin(lam.real)]
        out.append((s, fast, boundary / abs(fast)))
    return boundary, out


def timed(fn, repeat):
    walls, r = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), r


def main() -> None:
    quick = "--quick" in sys.argv
    d = load_design()
    t0 = time.perf_counter()
    simulate(d, 10_000, 10_000, 1e-3)                      # compile / load the numba cache
    solve_ivp_runup(d, 10_000, 10_000, 1e-4)
    t_warm = time.perf_counter() - t0

    t_ref, ref = timed(lambda: simulate(d, START, STOP, DURATION, solver=SolverSettings(rtol=1e-10, atol=1e-14)), 1)

    rows = []
    cases = [("frbenv ARK5(4)8L[2]SA (default: rtol 1e-6, atol 1e-10 m)", {}),
             ("frbenv ARK4(3)6L[2]SA", dict(method="ark436")),
             ("frbenv ARK5(4)8L[2]SA, modal diagonal explicit", dict(implicit_modes=False)),
             ("frbenv ARK5(4)8L[2]SA, rtol 1e-8, atol 1e-12 m", dict(rtol=1e-8, atol=1e-12))]
    for label, kw in cases:
        wall, r = timed(lambda: simulate(d, START, STOP, DURATION, solver=SolverSettings(**kw)), 1 if quick else 3)
        med, mx = env_error(r, ref)
        s = r.settings
        rows.append((label, wall, s["integration_wall_s"], s["steps"], s["rejected"], med, mx))
    t_default = rows[0][1]
    lsoda = []
    for rtol, atol in ((1e-6, 1e-10),) if quick else ((1e-6, 1e-10), (1e-7, 1e-11)):
        wall, r = timed(lambda: solve_ivp_runup(d, START, STOP, DURATION, solver=SolverSettings(rtol=rtol, atol=atol)),
                        1)
        med, mx = env_error(r, ref)
        s = r.settings
        lsoda.append((f"SciPy LSODA, same RHS (rtol {rtol:g}, atol {atol:g} m)", wall,
                      s["integration_wall_s"], s["rhs_evaluations"], s["jacobian_evaluations"], med, mx))
    boundary, stiff = explicit_step_limit(d, (10_000, 50_000, 100_000, 220_000))

    lines = [f"Baseline run-up {START / 1e3:.0f} → {STOP / 1e3:.0f} krpm over {DURATION:g} s simulated, "
             f"unbalance scale 1, 30 samples/rev at top speed ({len(ref.t_s)} samples), one core; "
             f"numba load/compile {t_warm:.1f} s (excluded). Reference: rtol 1e-10, atol 1e-14 m, "
             f"{ref.settings['steps']} steps, {t_ref:.1f} s.",
             "",
             "| solver | wall s (median) | integration s | steps | rejected | env. err median | env. err max |",
             "|---|---|---|---|---|---|---|"]
    for label, wall, tk, steps, rej, med, mx in rows:
        lines.append(f"| {label} | {wall:.2f} | {tk:.2f} | {steps} | {rej} | {med:.1e} | {mx:.1e} |")
    lines += ["", "| SciPy route | wall s | integration s | RHS evaluations | Jacobians | env. err median | "
              "env. err max | frbenv default faster by |", "|---|---|---|---|---|---|---|---|"]
    for label, wall, tk, nf, nj, med, mx in lsoda:
        lines.append(f"| {label} | {wall:.2f} | {tk:.2f} | {nf} | {nj} | {med:.1e} | {mx:.1e} | "
                     f"{wall / t_default:.1f}× |")
    lines += ["", f"Stiffness (linearised full system, fastest eigenvalue; ARK5(4) ERK real-axis "
              f"stability boundary {boundary:.2f}): " + "; ".join(
                  f"{s / 1e3:.0f} krpm: λ = {lam.real:.3g}{lam.imag:+.3g}i 1/s → explicit h ≤ {h * 1e6:.2f} µs "
                  f"({DURATION / h / 1e6:.1f} M steps for {DURATION:g} s)" for s, lam, h in stiff),
              "", f"Envelope: peak-to-peak of the compressor-nose x and y in 10 ms blocks, error "
              f"relative to the largest reference envelope; its maximum is set by the time of "
              f"regime jumps (sensitive to any perturbation), the median by the amplitudes. "
              f"Peak eccentricities (reference): {ref.max_eccentricity}."]
    record("bench_runup: nonlinear run-up 10 → 220 krpm", lines)


if __name__ == "__main__":
    main()
