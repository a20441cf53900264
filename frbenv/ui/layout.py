"""The page: a header with the store and the job list, and five tabs (Design, Linear, Run-ups,
Nonlinear, Campaigns). Every control has a plain HTML id (docs/ui.md lists them)."""
from __future__ import annotations

from dash import dcc, html

from frbenv.model.parameters import PARAMETERS

__all__ = ["build_layout", "TICK_MS"]

#: How often the page polls the background jobs, ms.
TICK_MS = 700

_ROW = {"display": "flex", "gap": "12px", "alignItems": "center", "flexWrap": "wrap", "margin": "6px 0"}
_ERR = {"color": "#b00020", "whiteSpace": "pre-wrap", "fontFamily": "monospace"}
_HALF = {"flex": "1 1 480px", "minWidth": "420px"}


def _num(id_: str, label: str, value, step="any", width="90px"):
    return html.Label([label, " ", dcc.Input(id=id_, type="number", value=value, step=step, debounce=False,
                                             style={"width": width})])


def _design_tab(toml_text: str, save_path: str):
    return dcc.Tab(label="Design", value="design", id="tab-design", children=[
        html.Div(style=_ROW, children=[
            html.Button("Load the baseline", id="load-baseline"),
            dcc.Upload(id="design-upload", children=html.Button("Upload a design TOML"), accept=".toml,text/plain"),
            html.Button("Apply the text", id="design-apply"),
            html.Label(["save as ", dcc.Input(id="design-save-path", value=save_path, style={"width": "320px"})]),
            html.Button("Save", id="design-save"),
            dcc.ConfirmDialog(id="design-overwrite", message=""),
        ]),
        html.Div(id="design-status"),
        html.Div(id="design-error", style=_ERR),
        html.Div(style={"display": "flex", "gap": "12px", "flexWrap": "wrap"}, children=[
            html.Div(style=_HALF, children=[dcc.Graph(id="rotor-figure"), html.Div(id="design-summary")]),
            html.Div(style=_HALF, children=[
                dcc.Textarea(id="design-text", value=toml_text, spellCheck=False,
                             style={"width": "100%", "height": "560px", "fontFamily": "monospace", "fontSize": "12px"})]),
        ]),
    ])


def _linear_tab(max_speed_rpm: float):
    axes = [{"label": f"{k} ({p.description})", "value": k} for k, p in PARAMETERS.items()]
    return dcc.Tab(label="Linear", value="linear", id="tab-linear", children=[
        html.H4("Campbell diagram and log dec vs speed"),
        html.Div(style=_ROW, children=[
            _num("campbell-low", "from (rpm)", 10_000, width="100px"), _num("campbell-high", "to (rpm)", max_speed_rpm, width="120px"),
            _num("campbell-n", "speeds", 23, step=1), html.Button("Compute the Campbell diagram", id="campbell-run"),
            html.Span(id="campbell-status")]),
        html.Div(style={"display": "flex", "flexWrap": "wrap"}, children=[
            html.Div(dcc.Graph(id="campbell-figure"), style=_HALF), html.Div(dcc.Graph(id="logdec-figure"), style=_HALF)]),
        html.H4("Min log-dec map over two parameters"),
        html.Div(style=_ROW, children=[
            html.Label(["x ", dcc.Dropdown(id="map-x", options=axes, value="inner", clearable=False,
                                           style={"width": "260px"})]),
            html.Label(["y ", dcc.Dropdown(id="map-y", options=axes, value="outer", clearable=False,
                                           style={"width": "260px"})]),
            _num("map-grid", "points per axis", 11, step=1),
            _num("map-speed", "speed (rpm)", max_speed_rpm, width="120px"),
            html.Button("Run the map", id="map-run"), html.Span(id="map-status"),
            html.Button("Download NPZ", id="map-download-npz"), html.Button("Download CSV", id="map-download-csv"),
            dcc.Download(id="map-download")]),
        html.Div(style={"display": "flex", "flexWrap": "wrap"}, children=[
            html.Div(dcc.Graph(id="map-heatmap"), style=_HALF), html.Div(dcc.Graph(id="map-surface"), style=_HALF)]),
        html.Div(id="picked-point", style={"fontWeight": "bold"}),
        html.Div(id="modes-error", style=_ERR),
        html.Div(style={"display": "flex", "flexWrap": "wrap"}, children=[
            html.Div(id="modes-table", style=_HALF), html.Div(dcc.Graph(id="modes-figure"), style=_HALF)]),
    ])


def _runups_tab():
    return dcc.Tab(label="Run-ups", value="runups", id="tab-runups", children=[
        html.Div(style=_ROW, children=[
            _num("runup-inner", "inner ×", 1.0), _num("runup-outer", "outer ×", 1.0),
            _num("runup-duration", "duration (s)", 0.5), _num("runup-unbalance", "unbalance ×", 0.25),
            html.Button("Start a run-up here", id="runup-start"),
            _num("runup-tolerance", "± tolerance", 0.1),
            html.Button("Run the tolerance corners MM MX XM XX", id="runup-corners"),
            html.Span(id="runup-status")]),
        html.Div("Clicking a cell of the linear map fills inner/outer.", style={"color": "#666"}),
        html.Div(style=_ROW, children=[
            html.Label(["show ", dcc.Dropdown(id="runup-select", options=[], style={"width": "420px"})])]),
        html.Div(id="runup-metrics"),
        html.Div(style={"display": "flex", "flexWrap": "wrap"}, children=[
            html.Div([html.Img(id="runup-waterfall", style={"width": "100%"})], style=_HALF),
            html.Div([dcc.Graph(id="runup-displacement")], style=_HALF),
            html.Div([html.Img(id="runup-orbits", style={"width": "100%"})], style=_HALF),
            html.Div([html.Img(id="runup-waterfall3d", style={"width": "100%"})], style=_HALF)]),
        html.H4("Regimes"), html.Div(id="regime-table"),
        html.H4("Side by side: two runs, or a measured probe record (CSV/NPZ) and a run"),
        html.Div(style=_ROW, children=[
            dcc.Upload(id="probe-upload", children=html.Button("Upload a probe record (CSV/NPZ)"), accept=".csv,.npz,.txt"),
            html.Span(id="probe-status")]),
        html.Div(id="probe-error", style=_ERR),
        html.Div(style=_ROW, children=[
            html.Label(["first ", dcc.Dropdown(id="compare-a", options=[], style={"width": "340px"})]),
            html.Label(["second ", dcc.Dropdown(id="compare-b", options=[], style={"width": "340px"})]),
            html.Button("Compare", id="compare-run"), html.Span(id="compare-status")]),
        html.Div(id="compare-score"),
        html.Img(id="compare-image", style={"width": "100%"}),
        dcc.Graph(id="compare-displacement"),
    ])


def _nonlinear_tab():
    return dcc.Tab(label="Nonlinear", value="nonlinear", id="tab-nonlinear", children=[
        html.Div(style=_ROW, children=[
            dcc.Upload(id="nl-upload", children=html.Button("Open bifurcation.json or nonlinear_map.npz"),
                       accept=".json,.npz"),
            html.Label(["or a file path ", dcc.Input(id="nl-path", style={"width": "360px"})]),
            html.Button("Open", id="nl-open")]),
        html.Div(style=_ROW, children=[
            html.Label(["or a nonlinear map from the store ",
                        dcc.Dropdown(id="nl-store-select", options=[], style={"width": "460px"})]),
            html.Button("Refresh", id="nl-store-refresh"), html.Button("Show", id="nl-store-open")]),
        html.Div(id="nl-error", style=_ERR),
        html.Div(style=_ROW, children=[
            _num("nl-grid", "nonlinear map points per axis", 3, step=1),
            html.Button("Start a nonlinear map (1-3 s per point)", id="nl-map-run"),
            _num("bif-low", "diagram from (rpm)", 10_000, width="100px"),
            _num("bif-high", "to (rpm)", None, width="100px"),
            dcc.Checklist(id="bif-branches", options=[{"label": " trace the whirl branch (minutes)", "value": "yes"}],
                          value=[]),
            html.Button("Start a bifurcation diagram at inner/outer of the Run-ups tab", id="bif-run"),
            html.Span(id="nl-status")]),
        html.Div(style={"display": "flex", "flexWrap": "wrap"}, children=[
            html.Div(dcc.Graph(id="nl-map-figure"), style=_HALF), html.Div(dcc.Graph(id="bif-figure"), style=_HALF)]),
        html.Div(id="nl-summary"),
    ])


def _campaigns_tab(store_path: str):
    return dcc.Tab(label="Campaigns", value="campaigns", id="tab-campaigns", children=[
        html.Div(style=_ROW, children=[
            html.Span(f"store {store_path}", id="camp-store"), html.Button("Refresh", id="camp-refresh"),
            html.Label(["design ", dcc.Dropdown(id="camp-design", options=[], style={"width": "300px"})])]),
        html.Div(id="camp-table"),
        html.Div(style=_ROW, children=[
            html.Label(["campaign ", dcc.Dropdown(id="camp-select", options=[], style={"width": "520px"})]),
            _num("camp-budget", "resume: total budget (optimisations)", 40, step=1),
            html.Button("Resume", id="camp-resume"),
            html.Button("Export CSV", id="camp-export-csv"), html.Button("Export NPZ", id="camp-export-npz"),
            dcc.Download(id="camp-download"), html.Span(id="camp-status")]),
        html.Div(id="camp-error", style=_ERR),
        dcc.Graph(id="camp-figure"),
        html.Pre(id="camp-log", style={"maxHeight": "200px", "overflow": "auto", "background": "#f6f6f6"}),
    ])


def build_layout(*, toml_text: str, save_path: str, store_path: str, max_speed_rpm: float):
    """The whole page (ids in docs/ui.md)."""
    return html.Div(style={"fontFamily": "sans-serif", "margin": "8px 16px"}, children=[
        html.Div(style=_ROW, children=[
            html.H2("frbenv", style={"margin": "0 12px 0 0"}), html.Span(id="design-name"),
            html.Span(f"store: {store_path}", style={"color": "#666"})]),
        html.Div(id="jobs-table", style={"fontSize": "12px"}),
        html.Div(style=_ROW, children=[
            html.Label(["job ", dcc.Dropdown(id="job-cancel-select", options=[], placeholder="a queued or running job",
                                             style={"width": "420px", "fontSize": "12px"})]),
            html.Button("Cancel the job", id="job-cancel"), html.Span(id="job-cancel-status")]),
        dcc.Interval(id="tick", interval=TICK_MS),
        dcc.Store(id="design-version", data=0),
        dcc.Tabs(id="tabs", value="design", children=[
            _design_tab(toml_text, save_path), _linear_tab(max_speed_rpm), _runups_tab(), _nonlinear_tab(),
            _campaigns_tab(store_path)]),
    ])
