"""Figures. Each function takes a result (and an optional ``ax``) and returns the figure.

matplotlib is imported here only, with the non-interactive Agg backend unless one is already chosen.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from frbenv.linear import Campbell, LogDecMap


def _plt():
    import matplotlib
    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "cairo") and not _interactive():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _interactive() -> bool:
    import sys
    return hasattr(sys, "ps1") or "ipykernel" in sys.modules


def _fig_ax(ax, figsize=(7.5, 5.0), projection=None):
    plt = _plt()
    if ax is not None:
        return ax.figure, ax
    fig = plt.figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot(projection=projection)


_SHAPE_COLOURS = {"cylindrical": "tab:blue", "conical": "tab:orange", "bending": "tab:green",
                  "ring": "tab:purple", "": "grey"}


def campbell(result: Campbell, *, ax: Axes | None = None, orders: tuple[float, ...] = (1.0,),
             title: str | None = None) -> Figure:
    """Campbell diagram: damped frequencies vs speed, forward (filled) / backward (open), 1X line.

    Marker colour is the mode family; unstable points (log dec < 0) are outlined in red.

    Parameters
    ----------
    result : Campbell
        From `frbenv.linear.campbell`.
    ax : matplotlib Axes, optional
        Draw into it (default: a new figure).
    orders : tuple of float
        Excitation orders drawn as lines (frequency = order × speed).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from frbenv import load_design
    >>> from frbenv.linear import campbell as campbell_data
    >>> fig = campbell(campbell_data(load_design(), [50_000, 100_000, 150_000]))   # speeds, rpm
    >>> len(fig.axes)
    1
    >>> plt.close(fig)
    """
    fig, ax = _fig_ax(ax)
    s = result.speed_rpm / 1000.0
    for j in range(result.frequency_hz.shape[1]):
        f = result.frequency_hz[:, j]
        ax.plot(s, f, color="0.8", lw=0.8, zorder=1)
    for whirl, marker in (("forward", "o"), ("backward", "o")):
        for shape, colour in _SHAPE_COLOURS.items():
            sel = (result.whirl == whirl) & (result.shape == shape) & np.isfinite(result.frequency_hz)
            if not sel.any():
                continue
            ii, jj = np.nonzero(sel)
            face = colour if whirl == "forward" else "none"
            ax.scatter(s[ii], result.frequency_hz[ii, jj], s=14, marker=marker, facecolors=face,
                       edgecolors=colour, label=f"{shape} {whirl}", zorder=2)
    bad = (result.logdec < 0) & np.isfinite(result.frequency_hz)
    if bad.any():
        ii, jj = np.nonzero(bad)
        ax.scatter(s[ii], result.frequency_hz[ii, jj], s=40, facecolors="none", edgecolors="red",
                   lw=0.8, label="unstable (δ < 0)", zorder=3)
    for order in orders:
        ax.plot(s, order * result.speed_rpm / 60.0, "k--", lw=1.0, label=f"{order:g}X")
    for c in result.critical_speeds():
        ax.axvline(c["speed_rpm"] / 1000.0, color="0.6", lw=0.6, ls=":")
    top = np.nanmax(result.frequency_hz)
    ax.set_ylim(0, min(top * 1.05, max(result.speed_rpm.max() / 60.0 * 1.2, 1.0)) if np.isfinite(top) else None)
    ax.set_xlabel("rotor speed (krpm)")
    ax.set_ylabel("damped natural frequency (Hz)")
    ax.set_title(title or "Campbell diagram (filled: forward, open: backward)")
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)
    return fig


#: log-dec plots show δ in [LOGDEC_PLOT_RANGE]; modes outside are drawn on the edge (triangles) and counted
LOGDEC_PLOT_RANGE = (-1.0, 3.0)


def logdec_vs_speed(result: Campbell, *, ax: Axes | None = None, title: str | None = None,
                    ylim: tuple[float, float] | None = LOGDEC_PLOT_RANGE) -> Figure:
    """Log decrement of each mode vs speed, coloured by family; undamped local modes as crosses.

    The axis is clipped to ``ylim`` (default `LOGDEC_PLOT_RANGE`, widened to the least log dec
    if that is lower, so no instability is hidden): an overdamped ring mode (δ in the hundreds) would
    flatten the region around zero. Points beyond are drawn on the edge as triangles and the title
    says how many and their largest δ.

    Parameters
    ----------
    result : Campbell
        From `frbenv.linear.campbell`.
    ax : matplotlib Axes, optional
        Draw into it (default: a new figure).
    title : str, optional
    ylim : (float, float) or None
        Log dec axis range; None: no clipping.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _fig_ax(ax)
    s = result.speed_rpm / 1000.0
    finite = np.isfinite(result.logdec)
    lo, hi = (None, None) if ylim is None else (min(ylim[0], float(np.min(result.logdec[finite], initial=0.0))), ylim[1])
    shown = result.logdec if hi is None else np.minimum(result.logdec, hi)
    over = finite & (result.logdec > hi) if hi is not None else np.zeros_like(finite)
    und = result.undamped if result.undamped is not None else np.zeros_like(finite)
    for shape, colour in _SHAPE_COLOURS.items():
        for sel, marker, label in ((finite & ~over & ~und, "o", shape), (finite & over, "^", None),
                                   (finite & und & ~over, "x", f"{shape} (undamped local)")):
            sel = sel & (result.shape == shape)
            if sel.any():
                ii, jj = np.nonzero(sel)
                ax.scatter(s[ii], shown[ii, jj], s=10 if marker != "^" else 18, color=colour, marker=marker,
                           label=label, clip_on=False)
    ax.axhline(0.0, color="k", lw=0.8)
    if hi is not None:
        pad = 0.02 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_xlabel("rotor speed (krpm)")
    ax.set_ylabel("log decrement δ" + ("" if hi is None else f" (axis clipped to {lo:g}…{hi:g})"))
    clipped = (f"; {int(over.sum())} points with δ > {hi:g} (up to {float(np.max(result.logdec[over])):.3g}) "
               f"drawn at {hi:g} (▲)") if over.any() else ""
    ax.set_title((title or "log decrement vs speed") + clipped, fontsize=9 if clipped else None)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


_AXIS_LABELS = {"inner": "inner clearance multiplier", "outer": "outer clearance multiplier",
                "inner_length": "inner length multiplier", "outer_length": "outer length multiplier",
                "ring_radius_ratio": "ring radius ratio R_o/R_i", "inlet_temperature_c": "oil inlet temperature (°C)"}


def logdec_map(result: LogDecMap, *, points: np.ndarray | None = None, title: str | None = None) -> Figure:
    """Paper Fig. 3 style: 3D surface (left) and filled contour (right) of min log dec.

    The best grid point is starred.

    Parameters
    ----------
    result : LogDecMap
        From `frbenv.linear.logdec_map`: x is ``result.x_name`` (the inner clearance multiplier by
        default), y ``result.y_name``.
    points : (n, 2) array, optional
        Evaluated designs to overlay (e.g. from a search), in the map's axes.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    A 2 × 2 map of the clearance multipliers at the top speed, then its figure:

    >>> import matplotlib.pyplot as plt
    >>> from frbenv import load_design
    >>> from frbenv.linear import logdec_map as screen
    >>> m = screen(load_design(), inner=[0.9, 1.2], outer=[0.9, 1.2], speed_rpm=220_000)
    >>> m.min_logdec.shape, m.best["inner"], m.best["outer"], round(m.best["value"], 1)
    ((2, 2), 1.2, 1.2, -2.5)
    >>> fig = logdec_map(m)
    >>> plt.close(fig)
    """
    plt = _plt()
    fig = plt.figure(figsize=(12.5, 5.0), layout="constrained")
    X, Y = np.meshgrid(result.x, result.y, indexing="ij")
    Z = result.min_logdec
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot_surface(X, Y, Z, cmap="viridis", linewidth=0, antialiased=True)
    ax3.set_xlabel(_AXIS_LABELS.get(result.x_name, result.x_name))
    ax3.set_ylabel(_AXIS_LABELS.get(result.y_name, result.y_name))
    ax3.set_zlabel("min log dec")
    ax = fig.add_subplot(1, 2, 2)
    cs = ax.contourf(X, Y, Z, levels=20, cmap="viridis")
    if Z.min() < 0 < Z.max():
        ax.contour(X, Y, Z, levels=[0.0], colors="w", linewidths=1.5)
    fig.colorbar(cs, ax=ax, label="min log dec")
    best = result.best
    ax.plot(best[result.x_name], best[result.y_name], "r*", ms=14, label=f"best {best['value']:.3f}")
    if points is not None and len(points):
        p = np.asarray(points)
        ax.plot(p[:, 0], p[:, 1], "wo", ms=4, mec="k", label="evaluated")
    ax.set_xlabel(_AXIS_LABELS.get(result.x_name, result.x_name))
    ax.set_ylabel(_AXIS_LABELS.get(result.y_name, result.y_name))
    ax.legend(fontsize=8, loc="upper right")
    fig.suptitle(title or f"{result.design_name}: minimum log decrement at {result.speed_rpm / 1000:g} krpm")
    return fig


def family_maps(result: LogDecMap, *, title: str | None = None) -> Figure:
    """Min log dec of each mode family (one panel each) and the limiting family.

    Parameters
    ----------
    result : LogDecMap
        From `frbenv.linear.logdec_map`.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fams = sorted(result.family_min_logdec)
    n = len(fams) + 1
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.8 * rows), layout="constrained", squeeze=False)
    X, Y = np.meshgrid(result.x, result.y, indexing="ij")
    for ax, fam in zip(axes.flat, fams):
        Z = np.where(np.isfinite(result.family_min_logdec[fam]), result.family_min_logdec[fam], np.nan)
        if np.all(np.isnan(Z)):
            ax.set_visible(False)
            continue
        cs = ax.contourf(X, Y, Z, levels=15, cmap="viridis")
        fig.colorbar(cs, ax=ax)
        ax.set_title(f"{fam}")
    ax = axes.flat[len(fams)]
    names = sorted(set(result.limiting_family.astype(str).ravel()))
    codes = np.vectorize(lambda s: names.index(s))(result.limiting_family.astype(str))
    cmap = plt.get_cmap("tab10", max(len(names), 1))
    im = ax.pcolormesh(X, Y, codes, cmap=cmap, vmin=-0.5, vmax=len(names) - 0.5, shading="nearest")
    cb = fig.colorbar(im, ax=ax, ticks=range(len(names)))
    cb.ax.set_yticklabels(names)
    ax.set_title("limiting family")
    for ax in axes.flat[len(fams) + 1:]:
        ax.set_visible(False)
    for ax in axes.flat:
        ax.set_xlabel(_AXIS_LABELS.get(result.x_name, result.x_name), fontsize=8)
        ax.set_ylabel(_AXIS_LABELS.get(result.y_name, result.y_name), fontsize=8)
    fig.suptitle(title or f"min log dec per mode family at {result.speed_rpm / 1000:g} krpm")
    return fig
