"""Sensitivity of the linear log-dec map (220 krpm, paper domain) to the assumptions of the baseline.

Tests candidate explanations of why our map of ``frbenv.load_design()`` differs from Tian et al.'s
Fig. 3 (a stable-ish ridge from about inner 0.8 / outer 0.9 to inner 1.6 / outer 1.4, best value
near 0, steep fall toward high inner / low outer clearance).  Every variant changes one assumption
of the reconstructed baseline (a copied Design, a named parameter or a LinearModel switch); no model
default is changed.  Prints a table and writes docs/img/paper_map_sensitivity.png.

Run:  python docs/studies/paper_map_sensitivity.py      (≈ 15 s on one core)

Measures per 11 × 11 map (inner 0.78–1.65 × outer 0.84–1.40):
  best / worst      largest / smallest min log dec and where (inner, outer)
  ridge o@0.8→1.6   argmax over outer of min log dec in the rows inner = 0.78 and 1.65
                    (the paper's ridge: ≈ 0.9 → ≈ 1.4)
  ridge slope       least-squares slope d(argmax outer)/d(inner) over all rows (paper ≈ 0.6)
  fall              best − value at the high-inner / low-outer corner (1.65, 0.84); paper: large > 0
  descent°          direction of steepest descent of a plane fitted to the map, in axes scaled to
                    [0, 1]: 0° = toward +inner, 90° = toward +outer; paper ≈ −45° (toward +inner, −outer)
  families (A)      limiting family at the corners LL, LH, HL, HH (inner, outer: L = low, H = high)
                    and the centre (c = cylindrical, k = conical, r = ring, b = bending)
Table A is the min log dec as logdec_map reports it; table B (and the figure) the same measures on
the min over the rigid-body and ring families only: the ≈ 1256 Hz bending mode has δ ≈ +0.0003
and caps the min log dec of every point that is otherwise stable, hiding the shape there.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import sys
import time

import numpy as np

import frbenv
from frbenv.linear import logdec_map, stability, warm_up
from frbenv.linear.system import LinearModel
from frbenv.model.parameters import apply_parameters

SPEED_RPM = 220_000.0
INNER = np.linspace(0.78, 1.65, 11)
OUTER = np.linspace(0.84, 1.40, 11)
OUT_PNG = pathlib.Path(__file__).resolve().parents[1] / "img" / "paper_map_sensitivity.png"
ABBR = {"cylindrical": "c", "conical": "k", "ring": "r", "bending": "b", "": "-"}


def heavier_wheels(design, factor: float):
    """Every disk's mass and both inertias × factor (wheels, nut, collar)."""
    return dataclasses.replace(design, disks=tuple(dataclasses.replace(
        d, mass_kg=d.mass_kg * factor, diametral_inertia_kgm2=d.diametral_inertia_kgm2 * factor,
        polar_inertia_kgm2=d.polar_inertia_kgm2 * factor) for d in design.disks))


def shifted_wheels(design, factor: float):
    """Compressor wheel + nut (nodes 0–3) × factor, turbine wheel (nodes ≥ 13) scaled so that the rotor
    mass stays the same (the paper's 845 g): moves static load onto the compressor-side bearing."""
    comp = sum(d.mass_kg for d in design.disks if d.node <= 3)
    turb = sum(d.mass_kg for d in design.disks if d.node >= 13)
    other = (turb + comp - factor * comp) / turb
    f = {True: factor, False: other}
    return dataclasses.replace(design, disks=tuple(
        d if 3 < d.node < 13 else dataclasses.replace(
            d, mass_kg=d.mass_kg * f[d.node <= 3], diametral_inertia_kgm2=d.diametral_inertia_kgm2 * f[d.node <= 3],
            polar_inertia_kgm2=d.polar_inertia_kgm2 * f[d.node <= 3]) for d in design.disks))


def oil(design, **changes):
    return dataclasses.replace(design, oil=dataclasses.replace(design.oil, **changes))


def variants(base):
    """(group, label, design, model) for every case of the study."""
    V = []
    add = lambda g, lab, d=base, m=None: V.append((g, lab, d, m))
    add("ref", "baseline")
    for s in (2.0, 3.0, 10.0, 30.0):
        add("load", f"load x{s:g}", m=LinearModel(load_scale=s))
    for f in (1.5, 2.0):
        add("wheels", f"wheels x{f:g} (m, I)", d=heavier_wheels(base, f))
    for f in (1.5, 2.0):
        add("wheels", f"compr. x{f:g}, same mass", d=shifted_wheels(base, f))
    for t in (80.0, 130.0):
        add("oil", f"inlet {t:g} C", d=apply_parameters(base, {"inlet_temperature_c": t}))
    for g in ("SAE10", "SAE40"):
        add("oil", f"oil {g}", d=oil(base, grade=g))
    for r in (0.15, 0.25, 0.35):
        add("ring speed", f"ring ratio {r:g} fixed", m=LinearModel(ring_speed_ratio=r))
    add("ring speed", "no pressure torque", m=LinearModel(pressure_torque=False))
    add("film model", "FDM films (finite length)", m=LinearModel(film_model="fdm"))
    for dt in (0.0, 40.0):
        add("film dT", f"inner dT {dt:g} K", d=oil(base, inner_film_temperature_rise_k=dt))
    for dt in (0.0, 30.0):
        add("film dT", f"outer dT {dt:g} K", d=oil(base, outer_film_temperature_rise_k=dt))
    for rr in (1.5, 2.1):
        add("geometry", f"ring radius {rr:g}", d=apply_parameters(base, {"ring_radius_ratio": rr}))
    for name in ("inner_length", "outer_length"):
        for v in (0.8, 1.2):
            add("geometry", f"{name.split('_')[0]} L x{v:g}", d=apply_parameters(base, {name: v}))
    # combinations of the factors that matter most (see docs/paper-comparison.md)
    add("combo", "load x10, outer dT 0", d=oil(base, outer_film_temperature_rise_k=0.0), m=LinearModel(load_scale=10.0))
    add("combo", "load x10, inlet 80 C", d=apply_parameters(base, {"inlet_temperature_c": 80.0}),
        m=LinearModel(load_scale=10.0))
    add("combo", "load x10, ring 0.25 fixed", m=LinearModel(load_scale=10.0, ring_speed_ratio=0.25))
    add("combo", "load x20, ring 0.2 fixed", m=LinearModel(load_scale=20.0, ring_speed_ratio=0.2))
    add("combo", "wheels x2, load x5", d=heavier_wheels(base, 2.0), m=LinearModel(load_scale=5.0))
    return V


def shape(z: np.ndarray) -> dict:
    """Best, worst, ridge and fall measures of one (inner, outer) map."""
    ib, jb = np.unravel_index(np.argmax(z), z.shape)
    iw, jw = np.unravel_index(np.argmin(z), z.shape)
    arg = OUTER[np.argmax(z, axis=1)]
    u = (INNER - INNER[0]) / (INNER[-1] - INNER[0])
    w = (OUTER - OUTER[0]) / (OUTER[-1] - OUTER[0])
    U, W = np.meshgrid(u, w, indexing="ij")
    A = np.column_stack([np.ones(U.size), U.ravel(), W.ravel()])
    _, gu, gw = np.linalg.lstsq(A, z.ravel(), rcond=None)[0]
    return {"best": float(z[ib, jb]), "best_at": (INNER[ib], OUTER[jb]), "worst": float(z[iw, jw]),
            "worst_at": (INNER[iw], OUTER[jw]), "ridge_lo": float(arg[0]), "ridge_hi": float(arg[-1]),
            "slope": float(np.polyfit(INNER, arg, 1)[0]), "fall": float(z[ib, jb] - z[-1, 0]),
            "descent_deg": math.degrees(math.atan2(-gw, -gu)), "arg": arg}


def measures(m) -> dict:
    """Measures of the min log dec map and of its rigid-body + ring part (bending left out)."""
    rigid = np.min(np.stack([v for k, v in m.family_min_logdec.items() if k != "bending"]), axis=0)
    fam = m.limiting_family
    c = len(INNER) // 2
    corners = "".join(ABBR.get(str(fam[i, j]), "?") for i, j in ((0, 0), (0, -1), (-1, 0), (-1, -1), (c, c)))
    return {"all": shape(m.min_logdec), "rigid": shape(rigid), "rigid_z": rigid, "families": corners}


def main() -> int:
    base = frbenv.load_design()
    warm_up()
    t0 = time.perf_counter()
    rows = []
    for group, label, design, model in variants(base):
        m = logdec_map(design, INNER, OUTER, SPEED_RPM, model=model)
        rows.append((group, label, m, measures(m)))
    wall = time.perf_counter() - t0

    print(f"linear log-dec maps at {SPEED_RPM:g} rpm, {len(INNER)}x{len(OUTER)} over the paper domain; "
          f"{len(rows)} cases in {wall:.1f} s")
    print("A: min log dec over all modes in band (as logdec_map reports it)")
    head = (f"{'case':<26}{'best':>6} {'at (i,o)':<12}{'worst':>6} {'at (i,o)':<12}  {'LL LH HL HH c':<13}")
    print(head + "\n" + "-" * len(head))
    for group, label, m, r in rows:
        a = r["all"]
        print(f"{label:<26}{a['best']:>6.2f} ({a['best_at'][0]:.2f},{a['best_at'][1]:.2f}) "
              f"{a['worst']:>6.2f} ({a['worst_at'][0]:.2f},{a['worst_at'][1]:.2f})  "
              f"{' '.join(r['families'][:4]) + ' ' + r['families'][4]:<13}")
    print("\nB: shape of the rigid-body + ring map (bending mode, δ ≈ +0.0003, left out; paper: ridge 0.9 → 1.4, "
          "slope ≈ +0.6, large fall, descent ≈ -45°)")
    head = (f"{'case':<26}{'best':>6} {'at (i,o)':<12}{'worst':>6} {'at (i,o)':<12}{'ridge o@.78→1.65':>17}"
            f"{'slope':>7}{'fall':>6}{'desc°':>7}")
    print(head + "\n" + "-" * len(head))
    for group, label, m, r in rows:
        b = r["rigid"]
        print(f"{label:<26}{b['best']:>6.2f} ({b['best_at'][0]:.2f},{b['best_at'][1]:.2f}) "
              f"{b['worst']:>6.2f} ({b['worst_at'][0]:.2f},{b['worst_at'][1]:.2f}) "
              f"{b['ridge_lo']:>8.2f} → {b['ridge_hi']:<5.2f} {b['slope']:>6.2f}{b['fall']:>6.2f}"
              f"{b['descent_deg']:>7.0f}")

    print("\nstatic bearing reactions (compressor, turbine side) [N] at nominal clearances:")
    for group, label, design, model in variants(base):
        if group in ("ref", "wheels"):
            eq = stability(design, SPEED_RPM).equilibria
            print(f"  {label:<26}" + ", ".join(f"{abs(e.load_n[1]):.2f}" for e in eq)
                  + f"   (disks {sum(d.mass_kg for d in design.disks) * 1e3:.0f} g)")
    print("\nring speed ratio from the torque balance (compressor, turbine side) at the corners of the domain:")
    for io in ((INNER[0], OUTER[0]), (INNER[0], OUTER[-1]), (INNER[-1], OUTER[0]), (INNER[-1], OUTER[-1])):
        eq = stability(apply_parameters(base, {"inner": io[0], "outer": io[1]}), SPEED_RPM).equilibria
        print(f"  inner {io[0]:.2f} outer {io[1]:.2f}: " + ", ".join(f"{e.ring_speed_ratio:.3f}" for e in eq))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(rows)
    ncol = 6
    nrow = math.ceil(n / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(2.6 * ncol, 2.35 * nrow), sharex=True, sharey=True,
                             constrained_layout=True)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, (group, label, m, r) in zip(axes.ravel(), rows):
        z = r["rigid_z"].T
        b = r["rigid"]
        lo, hi = float(z.min()), float(z.max())
        levels = np.linspace(lo, hi if hi > lo else lo + 1e-6, 12)
        cs = ax.contourf(INNER, OUTER, z, levels=levels, cmap="viridis")
        ax.contour(INNER, OUTER, z, levels=[0.0], colors="w", linewidths=1.2)
        ax.plot(INNER, b["arg"], "o-", color="tab:red", ms=2.5, lw=0.9)
        ax.plot(*b["best_at"], "*", color="w", mec="k", ms=9)
        ax.set_title(f"{label}\n{lo:.2f} … {hi:.2f}", fontsize=8.5)
        cb = fig.colorbar(cs, ax=ax, shrink=0.85, pad=0.01)
        cb.ax.tick_params(labelsize=6)
        ticks = np.linspace(lo, hi, 3)
        cb.set_ticks(ticks, labels=[f"{t:.2f}" for t in ticks])
        ax.tick_params(labelsize=7)
    for ax in axes[:, 0]:
        ax.set_ylabel("outer mult.", fontsize=8)
    for k in range(ncol):   # the lowest used panel of each column carries the x axis
        ax = axes.ravel()[max(i for i in range(k, n, ncol))]
        ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_xlabel("inner mult.", fontsize=8)
    fig.suptitle(f"Min log dec (rigid-body + ring modes) at {SPEED_RPM / 1000:g} krpm over the paper domain, one assumption changed per panel "
                 "(red: argmax over outer per inner = ridge; star: best; white line: δ = 0; colour scale per panel)",
                 fontsize=10)
    OUT_PNG.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT_PNG, dpi=72)
    print(f"wrote {OUT_PNG} ({OUT_PNG.stat().st_size / 1024:.0f} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
