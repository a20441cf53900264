"""Run-up figures: 3D waterfall, speed–frequency map, displacement vs speed, orbits, measured vs simulated.

Each function takes results of `frbenv.signal.spectra` (or a RunUp-like object) and an optional
``ax``/``axes``, and returns the figure. matplotlib is imported here only, with the non-interactive
Agg backend unless a session is interactive or a backend was chosen.
"""
from __future__ import annotations

import numpy as np

from frbenv.plots.linear import _fig_ax, _plt
from frbenv.signal.envelope import Envelope
from frbenv.signal.regimes import SYNC, RegimeSummary
from frbenv.signal.similarity import similarity
from frbenv.signal.waterfall import Waterfall

_LABEL_COLOURS = {"Sub 1": "tab:orange", "Sub 2": "tab:blue", "Sub 3": "tab:green", "Sub 1/2": "tab:purple"}


def _check_wf(wf, name="wf"):
    if not isinstance(wf, Waterfall):
        raise TypeError(f"{name} must be a frbenv.signal.spectra.Waterfall, got {type(wf).__name__}")


#: default top of the figures' frequency axes, multiple of the top speed's 1X frequency
DEFAULT_PLOT_ORDER = 1.5
#: dynamic range of the default logarithmic colour scale of the maps, dB below the maximum
LOG_RANGE_DB = 60.0


def _freq_sel(wf: Waterfall, max_frequency_hz):
    """Bins to draw: |f| ≤ max_frequency_hz, by default DEFAULT_PLOT_ORDER (1.5) × the top rotation frequency."""
    if max_frequency_hz is None:
        top = (min(wf.max_frequency_hz, DEFAULT_PLOT_ORDER * float(wf.speed_hz.max())) if wf.speed_hz.max() > 0
               else wf.max_frequency_hz)
    else:
        top = float(max_frequency_hz)
    return np.abs(wf.frequency_hz) <= top, top


def waterfall_3d(wf: Waterfall, *, ax=None, max_frequency_hz: float | None = None, max_lines: int = 60,
                 normalise: bool = False, title: str | None = None):
    """3D waterfall: one amplitude line per segment over frequency, stacked along speed.

    Frequencies up to ``max_frequency_hz`` (default 1.5 × the top speed's 1X frequency).
    At most ``max_lines`` segments are drawn (evenly picked); ``normalise`` divides by the maximum.
    """
    _check_wf(wf)
    fig, ax = _fig_ax(ax, figsize=(8.0, 6.0), projection="3d")
    sel, _ = _freq_sel(wf, max_frequency_hz)
    f = wf.frequency_hz[sel]
    amp = wf.amplitude_um[:, sel]
    scale = amp.max() if normalise and amp.max() > 0 else 1.0
    rows = np.unique(np.linspace(0, wf.n_segments - 1, min(max_lines, wf.n_segments)).round().astype(int))
    colours = _plt().cm.viridis(np.linspace(0, 1, len(rows)))
    for c, j in zip(colours, rows):
        ax.plot(f, np.full_like(f, wf.speed_rpm[j] / 1000.0), amp[j] / scale, color=c, lw=0.7)
    ax.set_xlabel("frequency (Hz)" + (" (< 0: backward)" if wf.two_sided else ""))
    ax.set_ylabel("rotor speed (krpm)")
    ax.set_zlabel("amplitude (normalised)" if normalise else "amplitude (µm)")
    ax.view_init(elev=30, azim=-60)
    ax.set_title(title or f"waterfall{' – ' + wf.label if wf.label else ''}")
    return fig


def waterfall_map(wf: Waterfall, *, ax=None, regimes: RegimeSummary | None = None,
                  orders=(0.5, 1.0, 2.0), normalise: bool = False, max_frequency_hz: float | None = None,
                  log: bool = True, colorbar: bool = True, title: str | None = None):
    """Colour map of amplitude against speed (x) and frequency (y), with order lines and tracks.

    ``orders``: nX lines (dashed; 1X solid); for two-sided spectra drawn at ± frequency.
    ``max_frequency_hz``: top of the frequency axis, default 1.5 × the top speed's 1X frequency
    (``DEFAULT_PLOT_ORDER``).
    ``log``: logarithmic colour scale over 60 dB below the maximum (default: a 1 µm 1X stays
    visible next to a 70 µm whirl, which a linear scale paints black); False: linear.
    ``regimes``: the tracked sub-synchronous peaks are overlaid, coloured by label (Sub 1/2/3) and
    CLC segments marked along the top.
    """
    _check_wf(wf)
    fig, ax = _fig_ax(ax)
    sel, top = _freq_sel(wf, max_frequency_hz)
    f = wf.frequency_hz[sel]
    amp = wf.amplitude_um[:, sel]
    if normalise and amp.max() > 0:
        amp = amp / amp.max()
    order = np.argsort(wf.speed_rpm, kind="stable")
    s = wf.speed_rpm[order] / 1000.0
    norm = None
    if log and amp.max() > 0:
        from matplotlib.colors import LogNorm
        floor = amp.max() * 10.0 ** (-LOG_RANGE_DB / 20.0)
        norm = LogNorm(vmin=floor, vmax=amp.max())
        amp = np.maximum(amp, floor)
    mesh = ax.pcolormesh(s, f, amp[order].T, shading="nearest", cmap="magma", norm=norm)
    if colorbar:
        fig.colorbar(mesh, ax=ax, label="amplitude (normalised)" if normalise else "amplitude (µm)")
    for o in orders:
        for sign in ((1.0, -1.0) if wf.two_sided else (1.0,)):
            ax.plot(s, sign * o * s * 1000.0 / 60.0, color="w", lw=1.0 if o == 1.0 else 0.7,
                    ls="-" if o == 1.0 else "--", alpha=0.8)
            if sign > 0:
                x_end = min(s[0] + 0.97 * (s[-1] - s[0]), 0.97 * top * 60.0 / 1000.0 / o)
                ax.text(x_end, o * x_end * 1000.0 / 60.0, f"{o:g}X ", color="w", fontsize=7, ha="right",
                        va="bottom")
    if regimes is not None:
        if not isinstance(regimes, RegimeSummary):
            raise TypeError(f"regimes must be a RegimeSummary, got {type(regimes).__name__}")
        pk = regimes.peaks
        for lab, colour in _LABEL_COLOURS.items():
            ii, kk = np.nonzero(regimes.peak_labels == lab)
            if len(ii):
                ax.scatter(pk.speed_rpm[ii] / 1000.0, pk.frequency_hz[ii, kk], s=9, facecolors="none",
                           edgecolors=colour, linewidths=0.8, label=lab, zorder=3)
        if regimes.clc.any():
            ax.scatter(regimes.speed_rpm[regimes.clc] / 1000.0, np.full(int(regimes.clc.sum()), 0.97 * top),
                       marker="v", color="red", s=14, label="CLC", zorder=3)
        for r in regimes.regimes:
            if r.label != SYNC:
                mid = 0.5 * (r.start_rpm + r.stop_rpm) / 1000.0
                ax.text(mid, 0.9 * top, r.label, color=_LABEL_COLOURS.get(r.label, "w"), ha="center",
                        fontsize=8, weight="bold")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="upper left")
    ax.set_ylim(-top if wf.two_sided else 0.0, top)
    ax.set_xlim(s[0], s[-1])
    ax.set_xlabel("rotor speed (krpm)")
    ax.set_ylabel("frequency (Hz)" + (" (< 0: backward whirl)" if wf.two_sided else ""))
    ax.set_title(title or f"waterfall map{' – ' + wf.label if wf.label else ''}")
    return fig


def displacement_vs_speed(envelopes, *, ax=None, normalise: bool = True, labels=None, title: str | None = None):
    """Peak-to-peak displacement vs speed of one or several run-ups (the paper's Fig. 4).

    ``envelopes``: an `Envelope` or a sequence of them; ``labels`` override
    their own labels; ``normalise`` divides each by its own maximum.
    """
    env = [envelopes] if isinstance(envelopes, Envelope) else list(envelopes)
    if not env:
        raise ValueError("envelopes is empty")
    for e in env:
        if not isinstance(e, Envelope):
            raise TypeError(f"envelopes must hold frbenv.signal.spectra.Envelope, got {type(e).__name__}")
    if labels is not None and len(labels) != len(env):
        raise ValueError(f"labels has {len(labels)} entries for {len(env)} envelopes")
    fig, ax = _fig_ax(ax)
    for i, e in enumerate(env):
        lab = labels[i] if labels is not None else (e.label or f"run {i + 1}")
        ax.plot(e.speed_rpm / 1000.0, e.normalised if normalise else e.peak_to_peak_um, lw=1.2, label=lab)
    ax.set_xlabel("rotor speed (krpm)")
    ax.set_ylabel("peak-to-peak displacement (normalised)" if normalise else "peak-to-peak displacement (µm)")
    ax.set_title(title or "displacement vs speed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def orbits(source, speeds_rpm, *, station="compressor_nose", n_revolutions: float = 8.0, axes=None,
           title: str | None = None):
    """Orbits (y vs x, µm, mean removed) over ``n_revolutions`` around each of ``speeds_rpm``.

    ``source``: a RunUp-like object (``t_s``, ``speed_rpm``, ``displacement(station, 'x'|'y')``) or a
    two-channel `Probe`.
    """
    speeds = np.atleast_1d(np.asarray(speeds_rpm, dtype=float))
    if speeds.ndim != 1 or speeds.size == 0:
        raise ValueError("speeds_rpm must be a speed or a 1-D sequence of speeds")
    t = np.asarray(source.t_s, dtype=float)
    speed = np.asarray(source.speed_rpm, dtype=float)
    x = np.asarray(source.displacement(station, "x"), dtype=float)
    y = np.asarray(source.displacement(station, "y"), dtype=float)
    plt = _plt()
    if axes is None:
        n = speeds.size
        cols = min(n, 4)
        rows = -(-n // cols)
        fig, axs = plt.subplots(rows, cols, figsize=(3.0 * cols, 3.0 * rows), layout="constrained", squeeze=False)
        axs = axs.ravel()
        for a in axs[n:]:
            a.set_visible(False)
    else:
        axs = np.atleast_1d(np.asarray(axes, dtype=object)).ravel()
        if len(axs) < speeds.size:
            raise ValueError(f"axes has {len(axs)} axes for {speeds.size} speeds")
        fig = axs[0].figure
    for a, target in zip(axs, speeds):
        if not speed.min() <= target <= speed.max():
            raise ValueError(f"speeds_rpm: {target:g} rpm is outside the record ({speed.min():g}–{speed.max():g} rpm)")
        i = int(np.argmin(np.abs(speed - target)))
        half = 0.5 * n_revolutions * 60.0 / max(target, 1e-9)
        sel = (t >= t[i] - half) & (t <= t[i] + half)
        xs, ys = (x[sel] - x[sel].mean()) * 1e6, (y[sel] - y[sel].mean()) * 1e6
        a.plot(xs, ys, lw=0.6)
        a.set_aspect("equal", adjustable="datalim")
        a.set_title(f"{speed[i] / 1000:.0f} krpm", fontsize=9)
        a.set_xlabel("x (µm)")
        a.set_ylabel("y (µm)")
        a.grid(alpha=0.3)
    if title or axes is None:
        fig.suptitle(title or f"orbits at {station}")
    return fig


def compare(measured: Waterfall, simulated: Waterfall, *, score: float | None = None, axes=None,
            max_frequency_hz: float | None = None, orders=(0.5, 1.0), log: bool = True, title: str | None = None):
    """Measured and simulated waterfall maps side by side, each normalised to its own maximum
    (the paper's Figs. 5 and 6), with `frbenv.signal.spectra.similarity` in the title."""
    _check_wf(measured, "measured")
    _check_wf(simulated, "simulated")
    if score is None:
        score = similarity(measured, simulated)
    plt = _plt()
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(13.0, 5.0), layout="constrained", sharey=True)
    else:
        if len(axes) != 2:
            raise ValueError(f"axes must be two axes, got {len(axes)}")
        fig = axes[0].figure
    top = max_frequency_hz
    if top is None:
        top = min(_freq_sel(measured, None)[1], _freq_sel(simulated, None)[1])
    for a, wf, name in ((axes[0], measured, measured.label or "measured"),
                        (axes[1], simulated, simulated.label or "simulated")):
        waterfall_map(wf, ax=a, orders=orders, normalise=True, max_frequency_hz=top, log=log,
                      colorbar=a is axes[1], title=name)
    fig.suptitle(title or f"measured vs simulated, each normalised to its maximum – similarity {score:.2f}")
    return fig


def write_report(source, out_dir, *, station="compressor_nose", direction: str | None = "x", simulated=None,
                 orbit_speeds_rpm=None, log: bool = True, max_frequency_hz: float | None = None,
                 label: str | None = None, dpi: int = 130, clearance_m: float | None = None,
                 thresholds=None) -> dict:
    """Analyse a run-up or probe record and write its figures and regime JSON into ``out_dir``.

    Writes ``waterfall_3d.png``, ``waterfall_map.png``, ``displacement_vs_speed.png``,
    ``orbits.png`` (when the source has x and y), ``regimes.json`` and, with ``simulated`` (a
    simulated run-up, RunUp-like or NPZ path, analysed at the same station and direction),
    ``compare.png`` (each map normalised to its own maximum, similarity in the title) and
    ``displacement_compare.png``. Returns the JSON dictionary.

    Parameters
    ----------
    source : RunUp-like, Probe or path
        What to analyse (`frbenv.signal.spectra.analyse`; paths via `frbenv.signal.spectra.load_source`).
    out_dir : path
        Created if missing.
    station, direction : str
        Station of a simulated run-up (ignored for a probe) and "x", "y" or "xy" (complex).
    orbit_speeds_rpm : sequence, optional
        Default: 4 speeds evenly inside the record's range.
    log : bool
        Logarithmic (60 dB, default) or linear colour scale of the maps.
    max_frequency_hz : float, optional
        Top of the figures' frequency axes; default 1.5 × the top speed's 1X frequency.
    clearance_m : float, optional
        Reference clearance of the regime identification (``frb runup``: the smallest inner
        clearance): a sub-synchronous line of ≥ 10 % of it is never "synchronous only"
        (`frbenv.signal.peaks.RegimeThresholds`).
    thresholds : RegimeThresholds, optional
        All thresholds of the regime identification (``clearance_m`` overrides its clearance).
    """
    import json
    from pathlib import Path

    from frbenv.signal.analysis import analyse
    from frbenv.signal.probe import Probe, load_source

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = label
    if isinstance(source, (str, Path)):
        name = name or Path(source).stem
        source = load_source(source)
    import dataclasses

    from frbenv.signal.peaks import RegimeThresholds
    th = thresholds or RegimeThresholds()
    if clearance_m is not None:
        th = dataclasses.replace(th, clearance_m=float(clearance_m))
    kw = {} if max_frequency_hz is None else {"max_frequency_hz": max_frequency_hz}
    res = analyse(source, station=station, direction=direction, label=name or "", thresholds=th, **kw)
    plt = _plt()
    written = []

    def save(fig, fname):
        fig.savefig(out / fname, dpi=dpi)
        plt.close(fig)
        written.append(fname)

    save(waterfall_3d(res.waterfall, max_frequency_hz=max_frequency_hz), "waterfall_3d.png")
    save(waterfall_map(res.waterfall, regimes=res.regimes, log=log, max_frequency_hz=max_frequency_hz),
         "waterfall_map.png")
    save(displacement_vs_speed(res.envelope, normalise=False, labels=[name or res.station]),
         "displacement_vs_speed.png")
    has_xy = not isinstance(source, Probe) or {"x", "y"} <= set(source.channels)
    if has_xy:
        speeds = orbit_speeds_rpm
        if speeds is None:
            lo, hi = float(np.min(source.speed_rpm)), float(np.max(source.speed_rpm))
            speeds = np.linspace(lo, hi, 6)[1:-1] if hi > lo else [lo]
        save(orbits(source, speeds, station=station), "orbits.png")
    summary = {"source": name or "", "station": res.station, "direction": res.direction,
               **res.regimes.to_json_dict()}
    if simulated is not None:
        sim_name = Path(simulated).stem if isinstance(simulated, (str, Path)) else "simulated"
        sim_src = load_source(simulated) if isinstance(simulated, (str, Path)) else simulated
        sim = analyse(sim_src, station=station, direction=direction, label=sim_name, thresholds=th, **kw)
        score = similarity(res.waterfall, sim.waterfall)
        save(compare(res.waterfall, sim.waterfall, score=score, log=log, max_frequency_hz=max_frequency_hz),
             "compare.png")
        save(displacement_vs_speed([res.envelope, sim.envelope], labels=[name or "measured", sim_name]),
             "displacement_compare.png")
        summary["compare"] = {"source": sim_name, "similarity": score, "station": sim.station,
                              "regimes": sim.regimes.to_json_dict()["regimes"]}
    summary["files"] = written + ["regimes.json"]
    (out / "regimes.json").write_text(json.dumps(summary, indent=2))
    return summary
