"""Nonlinear tab: a bifurcation diagram (``frb bifurcation``'s JSON) and a nonlinear map
(``frb map --fidelity steady``'s NPZ) opened from an upload or a file inside the work folder or the
store's folder, or started in the background."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from dash import Input, Output, State, ctx, no_update

from frbenv.bifurcation.maps import best_cell
from frbenv.model.errors import FrbError
from frbenv.ui import figures, tasks
from frbenv.ui.cb_linear import status_text
from frbenv.ui.paths import read_roots, resolve_inside
from frbenv.ui.validate import check_grid, check_positive, check_speed_rpm, decode_upload, safe_name

__all__ = ["register", "open_result", "nonlinear_map_from_records", "STEADY_METRIC"]

#: What marks a nonlinear map point in the store (``nonlinear_map(..., store=)``: the steady point
#: metric of ``frbenv.infra.keys.steady_point_spec``, one evaluation per point).
STEADY_METRIC = "steady_point"


def nonlinear_map_from_records(records) -> dict:
    """A stored nonlinear map (its points, settings ``metric`` = `STEADY_METRIC`) as the
    page's dict: the two parameters that vary are the axes, the points fill the grid (NaN if absent)."""
    from frbenv.bifurcation.maps import FIELDS, steady_values_um
    from frbenv.model.errors import InputError
    from frbenv.model.parameters import PARAMETERS
    pts = [r for r in records if isinstance(r.settings, dict) and r.settings.get("metric") == STEADY_METRIC]
    if not pts:
        raise InputError("no nonlinear map points in this campaign")
    values = {p: sorted({float(r.design[p]) for r in pts if r.design.get(p) is not None}) for p in PARAMETERS}
    axes = [p for p, v in values.items() if len(v) > 1]
    if len(axes) != 2:
        raise InputError(f"cannot tell the map axes from the stored points (varying: {axes or 'none'})")
    x_name, y_name = axes
    x, y = values[x_name], values[y_name]
    grid = {f: np.full((len(x), len(y)), np.nan) for f in FIELDS}
    for r in pts:
        i, j = x.index(float(r.design[x_name])), y.index(float(r.design[y_name]))
        for f in FIELDS:
            v = r.metrics.get(f) if isinstance(r.metrics, dict) else None
            grid[f][i, j] = v if isinstance(v, (int, float)) else np.nan
    s = pts[0].settings
    return {"x_name": x_name, "y_name": y_name, "x": x, "y": y, "speed_rpm": float(s.get("top_rpm", 0.0)),
            "station": str(s.get("station", "")), "metrics": {f: tasks.finite(v) for f, v in grid.items()},
            "linear_min_logdec": None, "best": best_cell(x_name, y_name, x, y, steady_values_um(grid))}


def open_result(path: Path) -> tuple[str, dict]:
    """("bifurcation", JSON) or ("nonlinear_map", dict) from a file; NPZ read without pickles."""
    from frbenv.model.errors import InputError
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InputError(f"{path.name}: not JSON ({exc})") from None
        if not isinstance(data, dict) or not {"hopf", "branches"} <= set(data):
            raise InputError(f"{path.name}: not a bifurcation.json of frb bifurcation (no 'hopf'/'branches')")
        return "bifurcation", data
    if suffix == ".npz":
        from frbenv.bifurcation.maps import NonlinearMap
        try:
            m = NonlinearMap.load(path)
        except KeyError as exc:
            raise InputError(f"{path.name}: not a nonlinear_map.npz of frb map --fidelity steady "
                             f"(missing {exc})") from None
        return "nonlinear_map", tasks.nonlinear_map_dict(m)
    raise InputError(f"{path.name}: open a .json (frb bifurcation) or .npz (frb map --fidelity steady)")


def register(app, state) -> None:
    """The callbacks of the nonlinear page (bifurcation diagrams and nonlinear maps) on the Dash ``app``, over the server ``state``."""
    def shown(kind, data):
        if kind == "bifurcation":
            state.bifurcation = data
            return no_update, figures.bifurcation_figure(data), f"bifurcation diagram: {len(data['hopf'])} Hopf points"
        state.nonlinear_map = data
        b = data["best"]
        return (figures.nonlinear_map_figure(data), no_update,
                "no grid point without contact" if b is None else
                f"nonlinear optimum {data['x_name']} {b[data['x_name']]:.3f}, {data['y_name']} "
                f"{b[data['y_name']]:.3f}: settled p-p {b['top_pp_um']:.1f} µm")

    @app.callback(Output("nl-map-figure", "figure", allow_duplicate=True),
                  Output("bif-figure", "figure", allow_duplicate=True), Output("nl-summary", "children"),
                  Output("nl-error", "children"), Input("nl-upload", "contents"), Input("nl-open", "n_clicks"),
                  State("nl-upload", "filename"), State("nl-path", "value"), prevent_initial_call=True)
    def open_file(contents, _n, filename, path_text):
        try:
            if ctx.triggered_id == "nl-upload":
                name = safe_name(filename, "result.json")
                path = state.folder("uploads") / name
                path.write_bytes(decode_upload(contents, name))
            else:
                path = resolve_inside(path_text, read_roots(state), what="open", base=state.work)
                if not path.is_file():
                    raise FileNotFoundError(f"no such file: {path_text!r}")
            kind, data = open_result(path)
        except (FrbError, ValueError, OSError) as exc:
            return no_update, no_update, no_update, str(exc)
        a, b, text = shown(kind, data)
        return a, b, text, ""

    @app.callback(Output("nl-store-select", "options"), Input("tabs", "value"), Input("nl-store-refresh", "n_clicks"))
    def stored(tab, _n):
        if tab != "nonlinear":
            return no_update
        st = state.reader()
        return [{"label": f"{c.name} ({st.count(campaign=c.name)} points)", "value": c.name} for c in st.campaigns()
                if c.name.startswith("steady-map-")]

    @app.callback(Output("nl-map-figure", "figure", allow_duplicate=True),
                  Output("nl-summary", "children", allow_duplicate=True),
                  Output("nl-error", "children", allow_duplicate=True), Input("nl-store-open", "n_clicks"),
                  State("nl-store-select", "value"), prevent_initial_call=True)
    def open_stored(_n, name):
        if not name:
            return no_update, no_update, "choose a stored nonlinear map"
        try:
            data = nonlinear_map_from_records(state.reader().records(campaign=name))
        except (FrbError, ValueError, KeyError) as exc:
            return no_update, no_update, str(exc)
        a, _b, text = shown("nonlinear_map", data)
        return a, text, ""

    @app.callback(Output("nl-status", "children", allow_duplicate=True), Input("nl-map-run", "n_clicks"),
                  Input("bif-run", "n_clicks"), State("nl-grid", "value"), State("bif-low", "value"),
                  State("bif-high", "value"), State("bif-branches", "value"), State("runup-inner", "value"),
                  State("runup-outer", "value"), prevent_initial_call=True)
    def start(_a, _b, grid, low, high, branches, inner, outer):
        from frbenv.model.parameters import PARAMETERS
        d = state.design
        try:
            if ctx.triggered_id == "nl-map-run":
                n = check_grid(grid, high=21)
                x = np.linspace(*PARAMETERS["inner"].default_range, n).tolist()
                y = np.linspace(*PARAMETERS["outer"].default_range, n).tolist()
                state.nl_job = state.jobs.submit("nonlinear-map", f"nonlinear map {n}x{n}", tasks.nonlinear_map_task,
                                                 d, x, y, None, state.store_path, str(state.folder("nonlinear")))
                return "nonlinear map started"
            lo = check_speed_rpm(low, d.max_speed_rpm, "diagram from (rpm)")
            hi = d.max_speed_rpm if high is None else check_speed_rpm(high, d.max_speed_rpm, "to (rpm)")
            if lo >= hi:
                raise ValueError(f"from {lo:g} rpm must be below to {hi:g} rpm")
            a, b = check_positive(inner, "inner ×"), check_positive(outer, "outer ×")
        except (FrbError, ValueError, TypeError) as exc:
            return f"error: {exc}"
        state.nl_job = state.jobs.submit("bifurcation", f"bifurcation at ({a:.3f}, {b:.3f})", tasks.bifurcation_task,
                                         d, a, b, lo, hi, "yes" in (branches or []),
                                         str(state.folder("bifurcation", f"i{a:.3f}_o{b:.3f}")))
        return "bifurcation diagram started"

    @app.callback(Output("nl-status", "children"), Output("nl-map-figure", "figure"), Output("bif-figure", "figure"),
                  Output("nl-summary", "children", allow_duplicate=True), Input("tick", "n_intervals"),
                  prevent_initial_call="initial_duplicate")
    def poll(_n):
        job_id = state.nl_job
        if job_id is None:
            blank = figures.empty("open a file or start a computation") if _n is None else no_update
            return no_update, blank, blank, no_update
        job = state.jobs.get(job_id)
        if state.take(job_id) is None or job.state != "done":
            return status_text(job), no_update, no_update, no_update
        if job.kind == "bifurcation":
            a, b, text = shown("bifurcation", job.result["json"])
        else:
            a, b, text = shown("nonlinear_map", job.result)
        return status_text(job), a, b, text
