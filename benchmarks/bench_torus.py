"""The invariant torus computed directly (frbenv.bifurcation.invariant_torus) against the settled
torus (frbenv.bifurcation.torus.settled_torus): frequencies, envelopes and costs side by side.

1. The synthetic 4-D system of tests/frbenv/test_invariant_torus.py (closed-form torus r2 = √μ, f₁, ρ):
   error against N, cost.
2. The baseline at 80 and 105.2 krpm (above the Neimark–Sacker crossings of the branch, where the
   settled whirl is quasi-periodic): settled_torus; invariant_torus (N = 21, the guess from 0.1 s of
   settling); the section crossings of a long integration (20 s of settling, 240 crossings): whether
   they lie on a curve (median ratio of the second to the first singular value of each point's 8
   nearest neighbours: ≈ 0 on a curve, ≈ 1 on a surface), the best near-repeat after q returns (a
   phase locking), and at 80 krpm the invariant-circle solve from those better crossings.

    python benchmarks/bench_torus.py [--no-record]
"""
from __future__ import annotations

import importlib.util
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import git_rev, record  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _synthetic(lines):
    from scipy.integrate import solve_ivp

    from frbenv.bifurcation.invariant_torus import circle_from_crossings, invariant_circle
    spec = importlib.util.spec_from_file_location("tit", ROOT / "tests" / "test_invariant_torus.py")
    t = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(t)
    ev = lambda tt, y: t.SECTION[0] @ y      # noqa: E731
    ev.direction = 1
    sol = solve_ivp(lambda tt, y: t.Q @ t._fx(t.QI @ y, 1.0), (0, 300), t.Q @ np.array([1.2, 0, 0.3, 0.1]),
                    events=ev, rtol=1e-10, atol=1e-12, method="DOP853")
    te, ye = sol.t_events[0], sol.y_events[0]
    keep = (te > 60) & ((t.QI @ ye.T)[0] > 0)
    lines += ["### Synthetic torus (4-D normal form, tests/frbenv/test_invariant_torus.py; RK4, 160 steps a return)", "",
              "| N | converged | iterations | max abs(r2 − √μ) | f₁ rel. error | ρ error | defect | cost s |",
              "|---|---|---|---|---|---|---|---|"]
    for N in (11, 15, 21, 31):
        U, T, rho = circle_from_crossings(ye[keep], te[keep], N)
        c = invariant_circle(t.FAM, 1.0, U, T, rho, t.SECTION, tol=1e-10)
        X = t.QI @ c.points.T
        f1 = c.frequencies_hz()[0]
        drho = min(abs(c.rotation - t.RHO), abs(c.rotation - (1 - t.RHO)))
        lines.append(f"| {N} | {c.converged} | {c.iterations} | {np.max(np.abs(np.hypot(X[2], X[3]) - math.sqrt(t.MU))):.1e} "
                     f"| {abs(f1 / t.F1 - 1):.1e} | {drho:.1e} | {c.defect:.1e} | {c.cost_s:.1f} |")
    sol = solve_ivp(lambda tt, y: t.Q @ t._fx(t.QI @ y, 1.0), (0, 1700), t.Q @ np.array([1.2, 0, 0.3, 0.1]),
                    events=ev, rtol=1e-10, atol=1e-12, method="DOP853")
    te, ye = sol.t_events[0], sol.y_events[0]
    keep = (te > 60) & ((t.QI @ ye.T)[0] > 0)
    ratio, _ = _section_shape(ye[keep][:240], np.ones(4))
    lines += ["", f"Neighbour ratio (below) of {min(240, int(keep.sum()))} crossings of this torus: {ratio:.3f}.", ""]


def _section_shape(P, scale):
    Z = (P - P.mean(0)) / scale
    D = np.linalg.norm(Z[:, None] - Z[None], axis=2)
    ratios = []
    for i in range(len(Z)):
        X = Z[np.argsort(D[i])[1:9]]
        s = np.linalg.svd(X - X.mean(0), compute_uv=False)
        ratios.append(s[1] / s[0])
    rep = min((float(np.median(np.linalg.norm(Z[q:] - Z[:-q], axis=1))) / D.max(), q) for q in range(1, 40))
    return float(np.median(ratios)), rep


def _rotor(lines):
    import frbenv
    from frbenv.bifurcation import limit_cycle
    from frbenv.bifurcation import invariant_torus as it
    from frbenv.bifurcation.shooting import SCALE_ATOL, section_index
    from frbenv.bifurcation.torus import settled_torus
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.settings import SolverSettings
    d = frbenv.load_design()
    rows = []
    diag = []
    for rpm in (80_000.0, 105_200.0):
        c0 = time.process_time()
        lc = limit_cycle(d, rpm)
        c1 = time.process_time()
        mu = max(abs(m) for i, m in enumerate(lc.floquet_multipliers) if i != lc.trivial_index)
        st = settled_torus(d, rpm, lc)
        c2 = time.process_time()
        iv = it.invariant_torus(d, rpm, lc, n_points=21)
        rows.append(f"| {rpm / 1e3:.1f} | settled_torus | {st.whirl_hz:.2f} | {st.modulation_hz:.2f} | "
                    f"{st.size_m * 1e6:.1f} ± {st.uncertainty_m * 1e6:.1f} | quasi-periodic {st.quasi_periodic}, "
                    f"stable {st.stable} | {c2 - c1:.1f} |")
        f1 = 1 / iv.circle.mean_return_s if iv.circle.mean_return_s else math.nan
        fm = min(iv.circle.rotation, 1 - iv.circle.rotation) * f1
        rows.append(f"| {rpm / 1e3:.1f} | invariant_torus N = 21 (0.1 s settling) | {f1:.2f} (last iterate) | "
                    f"{fm:.2f} (last iterate) | {iv.guess_size_m * 1e6:.1f} (the guess's record) | converged "
                    f"{iv.converged}: {iv.reason or '-'}; residual {iv.residual:.2g}, tail {iv.circle.tail:.2g}, "
                    f"{iv.iterations} iterations | {iv.guess_s + iv.solve_s:.1f} |")
        flow = Flow(d, rpm, solver=SolverSettings(fixed_step_s=min(2e-5, 60 / rpm / 12)), newton_tol=1e-7)
        y = np.array(lc.state)
        y[2 * flow.nm] += 1e-3 * d.floating_ring_bearings[0].outer_clearance_m
        c3 = time.process_time()
        y = flow.integrate(y, 20.0).y
        P, ts = it._crossings(flow, y, lc.period_s, 240, section_index(flow))
        c4 = time.process_time()
        scale = flow.atol * SCALE_ATOL
        ratio, (rep, q) = _section_shape(P, scale)
        line = (f"- {rpm / 1e3:.1f} krpm: the orbit's largest non-trivial |μ| {mu:.3f} (limit_cycle "
                f"{c1 - c0:.1f} s); 20 s of settling and 240 crossings {c4 - c3:.1f} s: neighbour ratio "
                f"{ratio:.2f}, best near-repeat after q = {q} returns ({rep:.3f} of the section's diameter)")
        if rpm == 80_000.0:
            fam = it._FlowFamily(flow, scale)
            U, T, rho = it.circle_from_crossings(P, ts, 21, scale)
            a = np.zeros(flow.n)
            a[section_index(flow)] = -1.0
            cc = it.invariant_circle(fam, rpm, U, T, rho, (a, np.zeros(flow.n)), tol=1e-7, max_iter=10)
            line += (f"; invariant_circle N = 21 from these crossings: converged {cc.converged} "
                     f"({cc.reason or '-'}), residual {cc.residual:.2g}, tail {cc.tail:.2g}, ρ {cc.rotation:.4f}, "
                     f"{cc.iterations} iterations, {cc.cost_s:.1f} s")
            from frbenv.bifurcation.shooting import shoot, trivial_multiplier
            Z = (P - P.mean(0)) / scale
            dq = np.linalg.norm(Z[9:] - Z[:-9], axis=1)
            k = int(np.argmin(dq[-100:])) + len(dq) - 100
            c5 = time.process_time()
            r = shoot(flow, P[k], float(ts[k + 9] - ts[k]), segments=36, max_iter=25)
            mus, j, _ = trivial_multiplier(flow, r.y0, r.monodromy, scale)
            near = max((m for i, m in enumerate(mus) if i != j), key=abs)
            line += (f"; shooting a period-9 orbit from the crossing that repeats best (36 arcs): converged "
                     f"{r.converged}, relative residual {r.residual:.1e} after {r.iterations} iterations, "
                     f"period {r.period_s * 1e3:.3f} ms (9 × {r.period_s / 9 * 1e3:.4f}), trivial multiplier "
                     f"{abs(mus[j]):.4f}, largest other {abs(near):.4f} at {np.angle(near):.3f} rad, "
                     f"{time.process_time() - c5:.1f} s")
        diag.append(line)
    lines += ["### Baseline: settled torus against the invariant torus", "",
              "| krpm | method | f₁ Hz | modulation Hz (folded, min(ρ, 1 − ρ) f₁) | size µm (nose) | result | CPU s |",
              "|---|---|---|---|---|---|---|"] + rows + ["", "Section crossings of a long integration:", ""] + diag + [""]


def main():
    lines = [f"Code at {git_rev()} + working tree. CPU times (process_time), one core, machine shared.", ""]
    _synthetic(lines)
    _rotor(lines)
    if "--no-record" in sys.argv:
        print("\n".join(lines))
    else:
        record("Invariant torus computed directly vs settled torus (bench_torus)", lines)


if __name__ == "__main__":
    main()
