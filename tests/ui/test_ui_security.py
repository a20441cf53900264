"""``frb ui`` against other web pages and slips: a real server subprocess and plain HTTP requests
(the Dash front end's own POSTs to /_dash-update-component), a real job manager whose worker is
killed. No mocks."""
from __future__ import annotations

import ast
import json
import os
import signal
import time
from pathlib import Path

import pytest

import frbenv

UI = Path(frbenv.__file__).resolve().parent / "ui"
OPTIMIZE = "optimize-bo-s0"


# -- helpers: the Dash front end's requests -------------------------------------------------------

def cookie(ui) -> dict:
    return {"Cookie": f"frb-ui-token-{ui.port}={ui.token}"}


def same_origin(ui) -> dict:
    return {**cookie(ui), "Origin": f"http://127.0.0.1:{ui.port}"}


def dependencies(ui, ui_tools) -> list[dict]:
    status, _, data = ui_tools.request(ui.port, "GET", "/_dash-dependencies", headers=cookie(ui))
    assert status == 200, data
    return json.loads(data)


def callback_body(deps, output: str, trigger: str, values: dict) -> dict:
    """The POST body the page sends when ``trigger`` ("id.prop") fires the callback whose outputs
    include ``output``; ``values`` maps "id.prop" to each input's and state's value."""
    (dep,) = [d for d in deps if (f"..{output}" in d["output"] or d["output"].split("@")[0] == output)
              and trigger in [f"{i['id']}.{i['property']}" for i in d["inputs"]]]
    outs = [{"id": o.split(".", 1)[0], "property": o.split(".", 1)[1].split("@")[0]}
            for o in dep["output"].strip(".").split("...")]
    outputs = outs if dep["output"].startswith("..") else outs[0]      # one output: an object, as the page sends

    def with_values(items):
        return [{**i, "value": values.get(f"{i['id']}.{i['property']}")} for i in items]
    return {"output": dep["output"], "outputs": outputs, "inputs": with_values(dep["inputs"]),
            "state": with_values(dep["state"]), "changedPropIds": [trigger]}


def post(ui, ui_tools, body, headers) -> tuple[int, dict]:
    status, _, data = ui_tools.request(ui.port, "POST", "/_dash-update-component", body=body, headers=headers)
    if status == 200:
        return status, json.loads(data)["response"]
    return status, {"text": data.decode("utf-8", "replace")}


def save_body(deps, path, text, trigger="design-save.n_clicks") -> dict:
    clicks = {"design-save.n_clicks": 1} if trigger == "design-save.n_clicks" else \
        {"design-save.n_clicks": 1, "design-overwrite.submit_n_clicks": 1}
    return callback_body(deps, "design-error.children", trigger,
                         {**clicks, "design-text.value": text, "design-save-path.value": str(path)})


def children_of(pid: int) -> list[str]:
    """Command lines of the live child processes of ``pid`` (from /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                out.append((entry / "cmdline").read_bytes().replace(b"\0", b" ").decode())
        except (OSError, ValueError, IndexError):
            continue
    return out


@pytest.fixture
def server(tmp_path, tmp_path_factory, ui_tools):
    """A real ``frb ui`` on the user's own design file (tmp/designs/own.toml) and a store (tmp/ui.db)
    holding an optimisation campaign the Campaigns tab could resume (``frb optimize`` child process);
    also a folder elsewhere (outside tmp) with a file in it."""
    from frbenv.infra.store import EvaluationStore
    designs = tmp_path / "designs"
    designs.mkdir()
    own = designs / "own.toml"
    own.write_text(frbenv.load_design().to_toml(), encoding="utf-8")
    (tmp_path / "outside").mkdir()
    with EvaluationStore(tmp_path / "ui.db") as st:
        st.start_campaign(OPTIMIZE, method="bo", lease=False, settings={
            "names": ["inner", "outer"], "bounds": [[0.78, 1.65], [0.84, 1.4]], "speed_rpm": 220000.0, "seed": 0})
    elsewhere = tmp_path_factory.mktemp("elsewhere")
    (elsewhere / "bifurcation.json").write_text(json.dumps({"hopf": [], "branches": []}))
    ui = ui_tools.start_ui(tmp_path, str(own))
    yield ui, tmp_path, own, elsewhere
    assert ui_tools.stop(ui) == 0


# -- the token, the Host allowlist, the Origin check ---------------------------------------------

def test_a_forged_host_a_missing_token_and_a_cross_origin_post_get_403(server, ui_tools):
    ui, tmp, own, _elsewhere = server
    work = tmp / "ui-files"
    req = ui_tools.request
    # the printed URL works and leaves the token in an HttpOnly, SameSite=Strict cookie
    status, headers, page = req(ui.port, "GET", f"/?token={ui.token}")
    assert status == 200 and b"dash" in page.lower()
    set_cookie = headers["set-cookie"]
    assert set_cookie.startswith(f"frb-ui-token-{ui.port}={ui.token};")
    assert "HttpOnly" in set_cookie and "SameSite=Strict" in set_cookie
    assert req(ui.port, "GET", "/_dash-layout", headers=cookie(ui))[0] == 200
    # no token, a wrong token, a forged Host (DNS rebinding) even with the token, another port
    for path, headers in (("/", {}), ("/_dash-layout", {}), ("/_dash-dependencies", {}),
                          ("/?token=" + "x" * len(ui.token), {}),
                          ("/", {"Cookie": f"frb-ui-token-{ui.port}=wrong"}),
                          (f"/?token={ui.token}", {"Host": f"rebound.example:{ui.port}"}),
                          ("/_dash-layout", {**cookie(ui), "Host": f"rebound.example:{ui.port}"}),
                          ("/_dash-layout", {**cookie(ui), "Host": f"127.0.0.1:{ui.port + 1}"})):
        status, _, text = req(ui.port, "GET", path, headers=headers)
        assert status == 403 and b"frb ui: refused" in text, (path, headers, status)

    deps = dependencies(ui, ui_tools)
    target = work / "forged.toml"
    save = save_body(deps, target, own.read_text())
    resume = callback_body(deps, "camp-status.children", "camp-resume.n_clicks",
                           {"camp-resume.n_clicks": 1, "camp-select.value": OPTIMIZE, "camp-budget.value": 3})
    before = children_of(ui.proc.pid)
    forged = {"forged Host": {**same_origin(ui), "Host": f"rebound.example:{ui.port}"},
              "no token": {"Origin": f"http://127.0.0.1:{ui.port}"},
              "cross-site POST": {**cookie(ui), "Origin": "http://evil.example"},
              "another local page": {**cookie(ui), "Origin": f"http://localhost:{ui.port + 1}"},
              "a null Origin": {**cookie(ui), "Origin": "null"}}
    for what, headers in forged.items():
        for body in (save, resume):
            status, got = post(ui, ui_tools, body, headers)
            assert status == 403 and "frb ui: refused" in got["text"], (what, status, got)
    time.sleep(1.0)
    assert not target.exists()                       # no file written
    assert not (work / "optimize").exists()           # no frb optimize started (its --out folder) ...
    after = children_of(ui.proc.pid)
    assert not [c for c in after if "optimize" in c], (before, after)
    # the same save from the page itself (same origin, or no Origin with the cookie) goes through
    status, got = post(ui, ui_tools, save, same_origin(ui))
    assert status == 200 and "saved" in got["design-status"]["children"], got
    assert target.read_text() == own.read_text()
    again = save_body(deps, work / "no-origin.toml", own.read_text())
    assert post(ui, ui_tools, again, cookie(ui))[0] == 200 and (work / "no-origin.toml").is_file()


def test_frb_ui_on_every_address_keeps_the_token_and_warns(tmp_path, ui_tools):
    ui = ui_tools.start_ui(tmp_path, "--host", "0.0.0.0")
    try:
        assert ui.url == f"http://127.0.0.1:{ui.port}/?token={ui.token}"
        time.sleep(0.3)
        assert any("WARNING" in line and "0.0.0.0" in line and "token" in line for line in ui.err), ui.err
        req = ui_tools.request
        assert req(ui.port, "GET", f"/?token={ui.token}")[0] == 200
        assert req(ui.port, "GET", "/")[0] == 403
        assert req(ui.port, "GET", f"/?token={ui.token}", headers={"Host": f"rebound.example:{ui.port}"})[0] == 403
        # an address typed as a literal IP cannot be a rebound DNS name: allowed on a server on every address
        assert req(ui.port, "GET", f"/?token={ui.token}", headers={"Host": f"10.1.2.3:{ui.port}"})[0] == 200
    finally:
        assert ui_tools.stop(ui) == 0


# -- files: writes only inside the allowed folders, no overwrite unasked, reads inside the folders -

def test_a_save_outside_the_allowed_folders_is_refused_with_a_message(server, ui_tools):
    ui, tmp, own, elsewhere = server
    work = tmp / "ui-files"
    deps = dependencies(ui, ui_tools)
    text = own.read_text()
    edited = text.replace('name = "', 'name = "edited ', 1)
    assert edited != text
    (work / "escape").symlink_to(tmp / "outside", target_is_directory=True)
    for path, why in ((tmp / "outside" / "evil.toml", "outside the folders"),
                      ("../outside/evil.toml", "'..'"),
                      (work / "escape" / "evil.toml", "outside the folders"),        # a symlink out
                      ("/etc/frb-evil.toml", "outside the folders"),
                      (work / "notes.txt", ".toml"), ("", "give a file path")):
        status, got = post(ui, ui_tools, save_body(deps, path, edited), same_origin(ui))
        assert status == 200, (path, got)
        assert why in got["design-error"]["children"] and got["design-status"]["children"] == "not saved", (path, got)
    assert list((tmp / "outside").iterdir()) == [] and not (work / "notes.txt").exists()

    # the default path is the user's own file: asked first, written only after the confirmation
    status, got = post(ui, ui_tools, save_body(deps, own, edited), same_origin(ui))
    assert got["design-overwrite"]["displayed"] is True and "exists" in got["design-overwrite"]["message"]
    assert own.read_text() == text
    status, got = post(ui, ui_tools, save_body(deps, own, edited, "design-overwrite.submit_n_clicks"),
                       same_origin(ui))
    assert status == 200 and "saved" in got["design-status"]["children"] and own.read_text() == edited
    # a confirmation for another file than the one asked about writes nothing
    other = tmp / "designs" / "other.toml"
    other.write_text("keep")
    status, got = post(ui, ui_tools, save_body(deps, other, edited, "design-overwrite.submit_n_clicks"),
                       same_origin(ui))
    assert "press Save again" in got["design-error"]["children"] and other.read_text() == "keep"
    # a new file in the design's folder needs no confirmation
    status, got = post(ui, ui_tools, save_body(deps, tmp / "designs" / "new.toml", edited), same_origin(ui))
    assert "saved" in got["design-status"]["children"] and (tmp / "designs" / "new.toml").read_text() == edited

    # the Nonlinear tab opens files inside the work folder and the store's folder (tmp) only
    (work / "peek.json").symlink_to(elsewhere / "bifurcation.json")
    for path in ("/etc/passwd", elsewhere / "bifurcation.json", work / "peek.json", "../outside/x.json"):
        body = callback_body(deps, "nl-error.children", "nl-open.n_clicks",
                             {"nl-open.n_clicks": 1, "nl-path.value": str(path)})
        status, got = post(ui, ui_tools, body, same_origin(ui))
        assert status == 200 and ("outside the folders" in got["nl-error"]["children"]
                                  or "'..'" in got["nl-error"]["children"]), (path, got)
    (tmp / "inside.json").write_text(json.dumps({"hopf": [], "branches": []}))      # the store's folder
    body = callback_body(deps, "nl-error.children", "nl-open.n_clicks",
                         {"nl-open.n_clicks": 1, "nl-path.value": str(tmp / "inside.json")})
    status, got = post(ui, ui_tools, body, same_origin(ui))
    assert got["nl-error"]["children"] == "" and "bifurcation diagram" in got["nl-summary"]["children"]


# -- the job manager: a killed worker, cancelling ------------------------------------------------

def test_a_worker_killed_during_a_job_is_followed_by_a_job_that_completes():
    from frbenv.ui.jobs import LOST, JobManager
    jm = JobManager(1)
    try:
        pid = jm.wait(jm.submit("pid", "worker pid", os.getpid), 120).result
        lost = jm.submit("sleep", "a long job", time.sleep, 120)
        later = jm.submit("pid", "a later job", os.getpid)
        deadline = time.monotonic() + 30
        while jm.get(lost).state != "running" and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)
        assert jm.get(lost).state == "running" and jm.get(later).state == "queued"
        os.kill(pid, signal.SIGKILL)
        job = jm.wait(lost, 60)
        assert job.state == "failed" and job.error == LOST and job.result is None
        done = jm.wait(later, 120)
        assert done.state == "done" and done.result != pid and jm.restarts == 1
        after = jm.wait(jm.submit("pid", "one more", os.getpid), 60)
        assert after.state == "done" and after.result == done.result
    finally:
        jm.shutdown()


def test_a_job_can_be_cancelled(tmp_path):
    import sys
    from frbenv.ui.jobs import JobManager
    jm = JobManager(1)
    try:
        busy = jm.submit("sleep", "busy", time.sleep, 2)
        queued = jm.submit("pid", "queued", os.getpid)
        assert "cancelled" in jm.cancel(queued) and jm.get(queued).state == "cancelled"
        assert jm.get(queued).error == "cancelled"
        deadline = time.monotonic() + 30
        while jm.get(busy).state != "running" and time.monotonic() < deadline:
            time.sleep(0.05)
        assert "cannot be stopped" in jm.cancel(busy)
        assert jm.wait(busy, 60).state == "done"
        cmd = jm.launch("optimize", "a child command", [sys.executable, "-c", "import time; time.sleep(120)"])
        assert "stopping" in jm.cancel(cmd)
        job = jm.wait(cmd, 20)
        assert job.state == "cancelled" and job.process.returncode != 0
        assert "already cancelled" in jm.cancel(cmd) and jm.cancel("nope-1") == "no job 'nope-1'"
        assert jm.wait(jm.submit("pid", "after", os.getpid), 60).state == "done"
    finally:
        jm.shutdown()


def test_the_cancel_button_reaches_the_job_manager(server, ui_tools):
    ui = server[0]
    deps = dependencies(ui, ui_tools)
    body = callback_body(deps, "job-cancel-status.children", "job-cancel.n_clicks",
                         {"job-cancel.n_clicks": 1, "job-cancel-select.value": "warmup-1"})
    status, got = post(ui, ui_tools, body, same_origin(ui))
    assert status == 200 and "load the numerical kernels" in got["job-cancel-status"]["children"], got
    body["inputs"][0]["value"], body["state"][0]["value"] = 2, None
    assert "choose" in post(ui, ui_tools, body, same_origin(ui))[1]["job-cancel-status"]["children"]


# -- pure parts: the checks themselves, UiState's fields -----------------------------------------

def test_the_host_and_origin_rules():
    from frbenv.ui.security import Guard
    g = Guard("t" * 43, "127.0.0.1", 8765)
    for ok in ("127.0.0.1:8765", "localhost:8765", "LOCALHOST:8765", "[::1]:8765"):
        assert g.host_allowed(ok), ok
    for bad in (None, "", "127.0.0.1", "127.0.0.1:8766", "evil.example:8765", "127.0.0.1.evil.example:8765",
                "user@127.0.0.1:8765", "127.0.0.1:8765/x", "10.0.0.1:8765", "[::1]:x"):
        assert not g.host_allowed(bad), bad
    assert g.origin_allowed("http://localhost:8765") and not g.origin_allowed("https://localhost:8765")
    assert not g.origin_allowed("null") and not g.origin_allowed("http://localhost:8765.evil.example")
    assert g.refusal("POST", "127.0.0.1:8765", None, None, "t" * 43) is None
    assert "another site" in g.refusal("POST", "127.0.0.1:8765", "http://evil.example", None, "t" * 43)
    assert "token" in g.refusal("GET", "127.0.0.1:8765", None, "t" * 42, None)
    wide = Guard("t" * 43, "0.0.0.0", 80)
    assert wide.host_allowed("192.168.1.5") and wide.host_allowed("192.168.1.5:80")
    assert not wide.host_allowed("rebound.example") and not wide.host_allowed("0.0.0.0:81")


def test_uistate_declares_every_field_the_callbacks_use(tmp_path):
    from frbenv.model.errors import InputError
    from frbenv.ui.state import UiState
    known = set(UiState.__slots__) | {n for n in dir(UiState) if not n.startswith("__")}
    used = set()
    for path in UI.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "state":
                used.add((path.name, node.attr))
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") in ("getattr", "setattr", "hasattr") \
                    and node.args and getattr(node.args[0], "id", "") == "state":
                pytest.fail(f"{path.name}: {ast.unparse(node)}: use a declared UiState field")
    assert {a for _, a in used} <= known, sorted(u for u in used if u[1] not in known)
    st = UiState.open(None, str(tmp_path / "s.db"), str(tmp_path / "w"), 1)
    try:
        with pytest.raises(AttributeError):
            st.map_jobs = "x"                       # a typo of map_job: refused, not a new attribute
        for bad in ("..", "a/b", ""):
            with pytest.raises(InputError):
                st.folder("maps", bad)
    finally:
        st.jobs.shutdown()
