"""The Dash app of ``frb ui`` and its server: state, job manager, access checks, start and clean stop.

`serve` runs Werkzeug's threaded WSGI server in the main thread until SIGINT or SIGTERM,
then stops the workers and returns 0 (the port is released when the socket closes). Every request
passes `frbenv.ui.security.Guard` first (token, Host, Origin); the URL printed at launch
carries the token.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import webbrowser
from pathlib import Path

from frbenv.ui.security import WILDCARD_HOSTS, Guard, new_token
from frbenv.ui.state import UiState

__all__ = ["UiState", "create_app", "serve", "launch_url"]


def create_app(state: UiState):
    """The Dash app over ``state`` (layout and callbacks)."""
    import dash

    from frbenv.ui import cb_campaigns, cb_design, cb_jobs, cb_linear, cb_nonlinear, cb_runups
    from frbenv.ui.layout import build_layout
    app = dash.Dash("frbenv.ui", title="frbenv", update_title=None, suppress_callback_exceptions=True)
    save = state.design_path or str(state.work / "design.toml")
    app.layout = build_layout(toml_text=state.toml_text, save_path=save, store_path=state.store_path,
                              max_speed_rpm=state.design.max_speed_rpm)
    for module in (cb_design, cb_linear, cb_runups, cb_nonlinear, cb_campaigns, cb_jobs):
        module.register(app, state)
    return app


def launch_url(host: str, port: int, token: str) -> str:
    """The address to open: ``http://HOST:PORT/?token=TOKEN`` (127.0.0.1 for a server on every address)."""
    shown = "127.0.0.1" if host.strip("[]") in WILDCARD_HOSTS else host
    shown = f"[{shown.strip('[]')}]" if ":" in shown else shown
    return f"http://{shown}:{port}/?token={token}"


def _open_in_browser(url: str, work: Path) -> None:
    """Open ``url`` through a small redirect page only the user can read (as Jupyter does): the token
    stays off the browser's command line, where other users of the machine could read it."""
    page = work / "open-frb-ui.html"
    try:
        fd = os.open(page, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0), 0o600)
        os.fchmod(fd, 0o600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(f'<!DOCTYPE html><meta http-equiv="refresh" content="0;url={url}">'
                    f'<p><a href="{url}">open frb ui</a></p>\n')
        webbrowser.open(page.as_uri())
    except OSError:
        webbrowser.open(url)


def _warm_server_process() -> None:
    """Load the linear kernels in the server process (the modes of a clicked cell are computed here)."""
    try:
        from frbenv.linear import warm_up
        warm_up()
    except Exception:          # only a speed-up; the first click pays otherwise
        pass


def serve(*, design_path, store_path, port, host, workers, work_dir, browser, local) -> int:
    """Serve until SIGINT/SIGTERM; returns 0 after a clean stop."""
    stopping = threading.Event()
    holder: dict = {}

    def stop(signum, frame):
        stopping.set()
        if "server" in holder:
            threading.Thread(target=holder["server"].shutdown, daemon=True).start()
    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}
    state = None
    try:
        import logging

        from werkzeug.serving import make_server
        state = UiState.open(design_path, store_path, work_dir, workers)
        app = create_app(state)
        logging.getLogger("werkzeug").setLevel(logging.WARNING)
        server = holder["server"] = make_server(host, port, app.server, threaded=True)
        try:
            token = new_token()
            Guard(token, host, server.server_port).install(app.server)
            url = launch_url(host, server.server_port, token)
            print(f"frb ui: serving {url} (store {store_path}; Ctrl-C stops it)", flush=True)
            threading.Thread(target=_warm_server_process, daemon=True).start()
            state.jobs.submit("warmup", "load the numerical kernels", _noop)
            if browser:
                threading.Timer(0.5, _open_in_browser, args=(url, state.work)).start()
            if not stopping.is_set():
                server.serve_forever(poll_interval=0.2)
        finally:
            server.server_close()
    finally:
        if state is not None:
            state.jobs.shutdown()
        for s, h in previous.items():
            signal.signal(s, h)
    print("frb ui: stopped", file=sys.stderr, flush=True)
    return 0


def _noop() -> None:
    """A first job: starts a worker process (its initializer loads the kernels)."""
