"""Helpers of the web-interface tests: a free port, starting ``frb ui`` as a subprocess and reading
the tokenized URL it prints, plain HTTP requests to it."""
from __future__ import annotations

import http.client
import importlib.util
import json
import re
import socket
import subprocess
import sys
import threading
import time
from typing import NamedTuple

import pytest

URL = re.compile(r"serving (http://\S+?:(\d+)/\?token=([A-Za-z0-9_-]+))")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def port_open(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


class Ui(NamedTuple):
    """A running ``frb ui``: the process, its port, store, printed URL and token, and what it
    printed so far (lists of lines, filled by reader threads)."""

    proc: subprocess.Popen
    port: int
    store: object
    url: str
    token: str
    out: list
    err: list


def _drain(stream, lines: list) -> None:
    for line in stream:
        lines.append(line.rstrip("\n"))


def start_ui(tmp_path, *extra: str, timeout_s: float = 60.0) -> Ui:
    """``python -m frbenv.cli ui --no-browser`` on a free port with a temp store; waits for the URL
    line (``frb ui: serving http://...:PORT/?token=...``) and the open port. Skips the test without
    Dash (the [ui] extra)."""
    if importlib.util.find_spec("dash") is None:
        pytest.skip("the web interface is the [ui] extra (Dash is not installed)")
    port = free_port()
    store = tmp_path / "ui.db"
    proc = subprocess.Popen([sys.executable, "-m", "frbenv.cli", "ui", "--no-browser", "--port", str(port),
                             "--store", str(store), *extra], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    out: list[str] = []
    err: list[str] = []
    for stream, lines in ((proc.stdout, out), (proc.stderr, err)):
        threading.Thread(target=_drain, args=(stream, lines), daemon=True).start()
    deadline = time.monotonic() + timeout_s
    while True:
        found = [m for line in list(out) if (m := URL.search(line))]
        if found and port_open(port):
            m = found[0]
            assert int(m.group(2)) == port, m.group(0)
            return Ui(proc, port, store, m.group(1), m.group(3), out, err)
        if proc.poll() is not None:
            time.sleep(0.2)
            raise AssertionError(f"frb ui exited with {proc.returncode}: {' | '.join(err)[-2000:]}")
        if time.monotonic() > deadline:
            proc.kill()
            raise AssertionError(f"frb ui did not print its URL and open its port in time: {out} {err}")
        time.sleep(0.1)


def stop(ui: Ui, timeout_s: float = 30.0) -> int:
    """SIGTERM, then wait (kill if it hangs); the exit code."""
    if ui.proc.poll() is None:
        ui.proc.terminate()
        try:
            ui.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            ui.proc.kill()
            ui.proc.wait(10)
    return ui.proc.returncode


def request(port: int, method: str, path: str, *, body=None, headers: dict | None = None,
            timeout_s: float = 60.0) -> tuple[int, dict, bytes]:
    """One plain HTTP request to 127.0.0.1:port (``headers`` may set Host); (status, headers, body)."""
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout_s)
    try:
        data = None if body is None else (body if isinstance(body, bytes) else json.dumps(body).encode())
        hdrs = dict(headers or {})
        if data is not None:
            hdrs.setdefault("Content-Type", "application/json")
        conn.request(method, path, body=data, headers=hdrs)
        resp = conn.getresponse()
        return resp.status, {k.lower(): v for k, v in resp.getheaders()}, resp.read()
    finally:
        conn.close()


class _Tools:
    free_port = staticmethod(free_port)
    port_open = staticmethod(port_open)
    start_ui = staticmethod(start_ui)
    stop = staticmethod(stop)
    request = staticmethod(request)


@pytest.fixture(scope="session")
def ui_tools():
    """The helpers above (free_port, port_open, start_ui, stop, request) for the test modules."""
    return _Tools
