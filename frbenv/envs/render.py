"""RGB frames of the design space for ``render_mode="rgb_array"`` (matplotlib imported here only,
on the Agg canvas, no pyplot state)."""
from __future__ import annotations

import numpy as np

FRAME_PX = (480, 400)   # width, height of a frame
DPI = 80


def design_space_frame(space, *, history=(), trajectory=(), current=None, logdec_map=None,
                       title: str = "") -> np.ndarray:
    """A (height, width, 3) uint8 frame of the design space.

    Parameters
    ----------
    space : frbenv.evaluation.spaces.Box
        The design space; its first two parameters are the axes (one parameter: value vs reward).
    history : sequence of (values: dict, reward: float)
        Points evaluated so far (coloured by reward).
    trajectory : sequence of dict
        Designs of the current episode, in order (drawn as a line).
    current : dict or None
        The current design (a red star).
    logdec_map : frbenv.linear.LogDecMap or None
        Drawn underneath (min log dec, zero contour in black) when its axes are the first two
        parameters.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(FRAME_PX[0] / DPI, FRAME_PX[1] / DPI), dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    names = space.names
    if space.dim >= 2:
        xn, yn = names[0], names[1]
        if logdec_map is not None and (logdec_map.x_name, logdec_map.y_name) == (xn, yn):
            z = np.clip(logdec_map.min_logdec, -10.0, 10.0).T
            lim = max(float(np.abs(z).max()), 1e-6)
            mesh = ax.pcolormesh(logdec_map.x, logdec_map.y, z, cmap="RdYlGn", vmin=-lim, vmax=lim,
                                 shading="nearest")
            fig.colorbar(mesh, ax=ax, label="min log dec (linear)")
            if z.shape[0] > 1 and z.shape[1] > 1 and z.min() < 0 < z.max():
                ax.contour(logdec_map.x, logdec_map.y, z, levels=[0.0], colors="k", linewidths=1.0)
        if history:
            hx = [v[xn] for v, _ in history]
            hy = [v[yn] for v, _ in history]
            ax.scatter(hx, hy, c=[r for _, r in history], cmap="viridis", s=14, edgecolors="none",
                       label="evaluated", clip_on=False, zorder=3)
        if len(trajectory) > 1:
            ax.plot([v[xn] for v in trajectory], [v[yn] for v in trajectory], "-", color="0.3", lw=1.0)
        if current is not None:
            ax.plot([current[xn]], [current[yn]], marker="*", color="red", ms=14, ls="none", label="current",
                    clip_on=False, zorder=4)    # designs on the box's edge stay visible
        ax.set_xlim(space.low[0], space.high[0])
        ax.set_ylim(space.low[1], space.high[1])
        ax.set_xlabel(xn)
        ax.set_ylabel(yn)
    else:
        xn = names[0]
        if history:
            ax.scatter([v[xn] for v, _ in history], [r for _, r in history], s=14, label="evaluated")
        if current is not None:
            ax.axvline(current[xn], color="red", lw=1.5, label="current")
        ax.set_xlim(space.low[0], space.high[0])
        ax.set_xlabel(xn)
        ax.set_ylabel("reward")
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    canvas.draw()
    return np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])
