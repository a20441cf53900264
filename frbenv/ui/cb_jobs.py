"""The header's list of background jobs and its Cancel button (a queued job is cancelled, a child
command such as ``frb optimize`` is terminated; see `frbenv.ui.jobs.JobManager.cancel`)."""
from __future__ import annotations

from dash import Input, Output, State, html, no_update

from frbenv.ui.cb_linear import status_text

__all__ = ["register", "cancellable"]


def cancellable(jobs) -> list[dict]:
    """Dropdown options: the queued or running jobs (the kernel warm-up is not shown)."""
    return [{"label": f"{j.label} [{j.id}]", "value": j.id} for j in jobs
            if j.kind != "warmup" and j.state in ("queued", "running")]


def register(app, state) -> None:
    """The callbacks of the jobs panel (running and finished jobs, cancel) on the Dash ``app``, over the server ``state``."""
    @app.callback(Output("jobs-table", "children"), Output("job-cancel-select", "options"),
                  Input("tick", "n_intervals"), State("job-cancel-select", "options"))
    def jobs(_n, shown):
        items = state.jobs.jobs()
        rows = [html.Div(status_text(j), className=f"job job-{j.state}") for j in items[:8] if j.kind != "warmup"]
        options = cancellable(items)
        same = [o["value"] for o in options] == [o.get("value") for o in (shown or []) if isinstance(o, dict)]
        return rows, no_update if same else options

    @app.callback(Output("job-cancel-status", "children"), Input("job-cancel", "n_clicks"),
                  State("job-cancel-select", "value"), prevent_initial_call=True)
    def cancel(_n, job_id):
        if not isinstance(job_id, str) or not job_id:
            return "choose a queued or running job"
        return state.jobs.cancel(job_id)
