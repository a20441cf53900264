"""Figures of a bifurcation diagram (frbenv.bifurcation.continuation.Bifurcation): amplitude and film
eccentricity against speed, whirl frequency against speed (Hz, over Ω, over Ω_ring)."""
from __future__ import annotations

import math

import numpy as np

from frbenv.plots.linear import _plt


def _segments(x, y, stable):
    """Runs of equal stability: (x, y, stable) per run, joined at the boundaries."""
    out = []
    i = 0
    n = len(x)
    while i < n:
        j = i
        while j + 1 < n and stable[j + 1] == stable[i]:
            j += 1
        out.append((x[i:min(j + 2, n)], y[i:min(j + 2, n)], bool(stable[i])))
        i = j + 1
    return out


def diagram(b, *, station: str = "compressor_nose", envelope=None):
    """Orbit size (frbenv.signal.orbit) at ``station`` (top) and the largest film eccentricities (bottom) against speed:
    branches stable solid, unstable dashed; sweeps up ▲ / down ▼; Hopf points ×, folds ◇ on the
    branch, branch jumps red dotted, secondary bifurcations ○ NS (Neimark–Sacker) / □ PD (period
    doubling) / △ BP (branch point); a run-up's envelope
    (frbenv.signal.envelope.Envelope) overlaid when given."""
    plt = _plt()
    fig, (ax, ae) = plt.subplots(2, 1, figsize=(10.5, 7.5), sharex=True, height_ratios=(3, 2),
                                 constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, br in enumerate(b.branches):
        c = colours[i % len(colours)]
        x = br.speed_rpm / 1e3
        pp = np.array([cy.orbit_size_m(station) * 1e6 for cy in br.cycles])
        st = [bool(cy.stable) for cy in br.cycles]
        eo = np.array([max(v["outer"] for v in cy.max_eccentricity.values()) for cy in br.cycles])
        ei = np.array([max(v["inner"] for v in cy.max_eccentricity.values()) for cy in br.cycles])
        label = f"orbit from Hopf {br.hopf.speed_rpm / 1e3:.1f} krpm ({br.hopf.family}, {br.direction})"
        if getattr(br, "parent", None):
            label = f"doubled-period orbit from the period doubling at {br.parent['speed_rpm'] / 1e3:.2f} krpm"
        for xs, ys, s in _segments(x, pp, st):
            ax.plot(xs, ys, "-" if s else "--", color=c, lw=2, label=label if label else None)
            label = ""
        for xs, ys, s in _segments(x, eo, st):
            ae.plot(xs, ys, "-" if s else "--", color=c, lw=2)
        for xs, ys, s in _segments(x, ei, st):
            ae.plot(xs, ys, "-" if s else "--", color=c, lw=1, alpha=0.6)
    for sw, marker in zip(b.sweeps, ("^", "v")):
        ax.plot(sw.speed_rpm / 1e3, sw.orbit_size_m[station] * 1e6, marker, color="0.3", ms=5, ls="none",
                mfc="none" if sw.direction == "down" else "0.3", label=f"settled state, sweep {sw.direction}")
        ae.plot(sw.speed_rpm / 1e3, np.nanmax(sw.max_eccentricity[:, :, 1], axis=1), marker, color="0.3", ms=4,
                ls="none", mfc="none" if sw.direction == "down" else "0.3")
    for k, t in enumerate(getattr(b, "tori", ())):
        if t["size_um"] is not None and math.isfinite(t["size_um"]):
            ax.errorbar(t["speed_rpm"] / 1e3, t["size_um"], yerr=t["uncertainty_um"], fmt="P", color="tab:purple",
                        ms=8, mfc="w", zorder=6, label=None if k else "settled torus above a Neimark-Sacker point")
    if envelope is not None:
        ax.plot(envelope.speed_rpm / 1e3, envelope.peak_to_peak_um, color="tab:red", lw=1, alpha=0.7,
                label=f"run-up envelope {envelope.label}".strip())
    span_krpm = (b.stop_rpm - b.start_rpm) / 1e3 or 1.0
    level, last = 0, -math.inf
    for h in sorted(b.hopf, key=lambda h: h.speed_rpm):       # labels of close Hopf points stacked
        x = h.speed_rpm / 1e3
        level = level + 1 if x - last < 0.12 * span_krpm else 0
        last = x
        ax.plot(x, 0.0, "kx", ms=10, mew=2)
        ax.annotate(f"Hopf {h.family}\n{h.criticality}", (x, 0.0), textcoords="offset points",
                    xytext=(4, 8 + 22 * (level % 3)), fontsize=7)
    labelled = set()
    for f in b.folds:
        br = b.branches[f["branch"]] if f.get("branch") is not None and f["branch"] < len(b.branches) else None
        if br is not None and "after" in f and f["after"] < len(br.cycles):
            # a fold on the branch curve (the orbit before it): the branch turns back there
            y = br.cycles[f["after"]].orbit_size_m(station) * 1e6
            ax.plot(f["speed_rpm"] / 1e3, y, "kD", ms=5, mfc="w", zorder=5,
                    label=None if "fold" in labelled else "fold (the branch turns back)")
            labelled.add("fold")
        else:
            ax.axvline(f["speed_rpm"] / 1e3, color="k", ls=":", lw=1)
            ax.plot(f["speed_rpm"] / 1e3, 0.0, "kD", ms=6)
    for j in getattr(b, "jumps", ()):
        ax.axvline(j["speed_rpm"] / 1e3, color="tab:red", ls=":", lw=1,
                   label=None if "jump" in labelled else "branch jump (flagged, not a bifurcation)")
        labelled.add("jump")
    short = {"neimark-sacker": ("o", "NS"), "period-doubling": ("s", "PD")}
    for s in b.secondary:
        marker, text = short.get(s["kind"].split(" (")[0], ("^", "BP"))
        if not s.get("changes_stability", True):       # a further multiplier of an unstable orbit: small
            ax.plot(s["speed_rpm"] / 1e3, 0.0, marker, color="tab:purple", ms=4, mfc="none", mew=1, alpha=0.6)
            continue
        ax.axvline(s["speed_rpm"] / 1e3, color="tab:purple", ls=":", lw=1)
        ax.plot(s["speed_rpm"] / 1e3, 0.0, marker, color="tab:purple", ms=7, mfc="none", mew=2)
        ax.annotate(text, (s["speed_rpm"] / 1e3, 1.0), xycoords=("data", "axes fraction"),
                    textcoords="offset points", xytext=(3, -4), va="top", fontsize=7, color="tab:purple",
                    rotation=90)            # at the top: clear of the Hopf labels at the bottom
    if b.secondary:
        ax.plot([], [], "o", color="tab:purple", mfc="none", label="NS Neimark-Sacker, PD period doubling, "
                "BP branch point (small: on an unstable orbit)")
    ax.set_ylabel(f"orbit size (99 % p-p) at {station}, µm")
    ax.set_title(f"{b.design}: whirl branches (solid stable, dashed unstable)", loc="left")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)   # beside the plot
    ax.grid(alpha=0.3)
    ae.set_ylabel("max film eccentricity (thick outer, thin inner)")
    ae.set_xlabel("speed, krpm")
    ae.set_ylim(0, 1)
    ae.grid(alpha=0.3)
    return fig


def frequencies(b):
    """Whirl frequency of the branches and the sweeps against speed: Hz, over Ω, over Ω_ring."""
    plt = _plt()
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True, constrained_layout=True)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, br in enumerate(b.branches):
        c = colours[i % len(colours)]
        rpm = br.speed_rpm
        f = np.array([cy.frequency_hz for cy in br.cycles])
        om = rpm / 60.0
        ring = np.array([np.mean(cy.ring_speed_ratio) for cy in br.cycles])
        st = [bool(cy.stable) for cy in br.cycles]
        f_ring = np.divide(f, ring * om, out=np.full_like(f, np.nan), where=ring * om > 0)   # 0: semi-floating
        for ax, y in zip(axes, (f, f / om, f_ring)):
            for xs, ys, s in _segments(rpm / 1e3, y, st):
                ax.plot(xs, ys, "-" if s else "--", color=c, lw=2)
    for sw, marker in zip(b.sweeps, ("^", "v")):
        ok = sw.frequency_hz > 0
        rpm = sw.speed_rpm[ok]
        f = sw.frequency_hz[ok]
        axes[0].plot(rpm / 1e3, f, marker, color="0.3", ls="none", ms=4, label=f"sweep {sw.direction}")
        axes[1].plot(rpm / 1e3, f / (rpm / 60.0), marker, color="0.3", ls="none", ms=4)
        if sw.ring_speed_ratio is not None:
            r = np.nanmean(sw.ring_speed_ratio[ok], axis=1)
            ring_hz = r * rpm / 60.0           # 0 for a semi-floating ring: no ratio to draw
            ratio = np.divide(f, ring_hz, out=np.full_like(f, np.nan), where=ring_hz > 0)
            axes[2].plot(rpm / 1e3, ratio, marker, color="0.3", ls="none", ms=4)
    labelled = False
    for s in b.secondary:
        if s["kind"] == "neimark-sacker":
            big = s.get("changes_stability", True)
            axes[0].plot(s["speed_rpm"] / 1e3, s["frequency_hz"], "o", color="tab:purple", mfc="none",
                         mew=2 if big else 1, ms=6 if big else 3, alpha=1.0 if big else 0.6,
                         label=None if labelled else "|arg μ|/(2πT) at a Neimark–Sacker point (mod 1/T)")
            labelled = True
    for k, t in enumerate(getattr(b, "tori", ())):
        if t["quasi_periodic"]:
            axes[0].plot([t["speed_rpm"] / 1e3] * 2, [t["whirl_hz"], t["modulation_hz"]], "P", color="tab:purple",
                         mfc="w", ms=8, label=None if k else "settled torus: main line f1 and modulation f_m")
    axes[0].set_ylabel("whirl frequency, Hz")
    axes[1].set_ylabel("f / Ω")
    axes[2].set_ylabel("f / Ω_ring")
    axes[2].axhline(0.5, color="k", ls=":", lw=1)
    axes[2].set_xlabel("speed, krpm")
    axes[0].set_title(f"{b.design}: whirl frequency, branches (solid stable) and settled state", fontsize=10)
    axes[0].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def nonlinear_map(m):
    """A nonlinear map (frbenv.bifurcation.maps.NonlinearMap): the top-speed settled p-p as a 3D
    surface and a contour, and the first Hopf speed; the linear optimum (largest min log dec) and
    the nonlinear optimum (smallest p-p) marked."""
    plt = _plt()
    fig = plt.figure(figsize=(15, 4.8), constrained_layout=True)
    X, Y = np.meshgrid(m.x, m.y, indexing="ij")
    z = np.where(np.isfinite(m.top_pp_um), m.top_pp_um, np.nan)
    ax3 = fig.add_subplot(1, 3, 1, projection="3d")
    ax3.plot_surface(X, Y, z, cmap="viridis_r", edgecolor="k", linewidth=0.2)
    ax3.set_xlabel(m.x_name)
    ax3.set_ylabel(m.y_name)
    from matplotlib.ticker import MaxNLocator
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):       # few ticks: 3D tick labels crowd each other
        axis.set_major_locator(MaxNLocator(4))
    ax3.set_zlabel("orbit size, µm", labelpad=8)
    ax3.set_box_aspect(None, zoom=0.85)          # room for the z label inside the panel
    ax3.set_title(f"settled whirl at {m.station}, {m.speed_rpm / 1e3:g} krpm\n(followed up from lower speed; "
                  "holes: unsettled or contact)", fontsize=9)
    ax = fig.add_subplot(1, 3, 2)
    cs = ax.contourf(X, Y, z, levels=14, cmap="viridis_r")
    fig.colorbar(cs, ax=ax, label="orbit size (99 % p-p), µm")
    b = m.best()
    if b is not None:
        ax.plot(b[m.x_name], b[m.y_name], "w*", ms=18, mec="k", clip_on=False, zorder=5,
                label=f"nonlinear optimum {b['top_pp_um']:.0f} µm")
    s = m.summary()
    if "best_linear" in s:
        bl = s["best_linear"]
        ax.plot(bl[m.x_name], bl[m.y_name], "rX", ms=14, mec="k", clip_on=False, zorder=5,
                label=f"linear optimum (log dec {bl['min_logdec']:.2f}): {bl['top_pp_um']:.0f} µm")
        ax.set_title(f"Spearman(min log dec, p-p) = {s['spearman_logdec_vs_top_pp']:+.2f}", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.12), framealpha=0.85)   # below the map
    ax.set_xlabel(m.x_name)
    ax.set_ylabel(m.y_name)
    ax2 = fig.add_subplot(1, 3, 3)
    h = m.metrics["first_hopf_rpm"] / 1e3
    cs2 = ax2.contourf(X, Y, h, levels=14, cmap="magma")
    fig.colorbar(cs2, ax=ax2, label="first Hopf speed, krpm")
    ax2.set_xlabel(m.x_name)
    ax2.set_ylabel(m.y_name)
    ax2.set_title("where the equilibrium loses stability", fontsize=9)
    return fig
