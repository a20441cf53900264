"""Stores that never mix or lose data: damaged, foreign, newer and read-only files are refused and left
untouched; one live run per campaign (leases); surrogate fits and reference grids never mix designs.

Real SQLite files in tmp_path, real subprocesses and threads; no mocks.
"""
import json
import os
import random
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from frbenv.infra.campaign import run_campaign
from frbenv.infra.errors import CampaignLeaseError, FrbError, StoreError
from frbenv.infra.store import EvaluationStore

REPO = Path(__file__).resolve().parents[2]
PAGE = 4096


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    return env


def _store(path, n=300):
    """A real store of ``n`` evaluations (a few hundred kB: pages to damage in the middle)."""
    with EvaluationStore(path) as st:
        for i in range(n):
            st.put({"i": i, "pad": "d" * 200}, "linear", {"speed_rpm": 1.0}, {"v": i, "pad": "m" * 300},
                   campaign="c")
    assert not Path(f"{path}-wal").exists()            # checkpointed into the file on close
    return path


def _refused(path, match):
    """Opening ``path`` raises StoreError naming it and matching ``match``; the file is byte-identical."""
    before = Path(path).read_bytes()
    with pytest.raises(StoreError, match=match) as info:
        EvaluationStore(path)
    assert str(path) in str(info.value) and info.value.path == str(path)
    assert isinstance(info.value, FrbError) and isinstance(info.value, RuntimeError)
    assert Path(path).read_bytes() == before
    return str(info.value)


ADVICE = "restore it from a backup, or delete it"


# ----------------------------------------------------------------------------- damaged files

def test_truncated_store_is_refused_and_not_written(tmp_path):
    path = _store(tmp_path / "e.db")
    size = path.stat().st_size
    with open(path, "r+b") as f:
        f.truncate((size // PAGE // 2) * PAGE)
    message = _refused(path, "is damaged.*truncated")
    assert ADVICE in message


def test_random_bytes_in_the_middle_are_refused(tmp_path):
    path = _store(tmp_path / "e.db")
    middle = path.stat().st_size // PAGE // 2
    with open(path, "r+b") as f:
        f.seek(middle * PAGE)
        f.write(random.Random(7).randbytes(3 * PAGE))
    assert ADVICE in _refused(path, "is damaged")


def test_zeroed_pages_in_the_middle_are_refused(tmp_path):
    path = _store(tmp_path / "e.db")
    middle = path.stat().st_size // PAGE // 2
    with open(path, "r+b") as f:
        f.seek(middle * PAGE)
        f.write(bytes(2 * PAGE))
    assert ADVICE in _refused(path, "is damaged")


def test_a_damaged_page_anywhere_is_refused(tmp_path):
    """Each page of a store zeroed in turn (page 1 is the header): every one is caught."""
    path = _store(tmp_path / "e.db", n=60)
    good = path.read_bytes()
    for page in range(1, len(good) // PAGE):
        bad = tmp_path / f"p{page}.db"
        bad.write_bytes(good[:page * PAGE] + bytes(PAGE) + good[(page + 1) * PAGE:])
        _refused(bad, "is damaged")


# ----------------------------------------------------------------------------- not a store

def test_text_file_is_refused_untouched(tmp_path):
    path = tmp_path / "notes.db"
    path.write_text("evaluations, but as prose\n" * 200)
    _refused(path, "is not an SQLite file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.db"]


@pytest.mark.parametrize("journal", ["delete", "wal"])
def test_foreign_sqlite_file_is_left_byte_identical(tmp_path, journal):
    """Another application's database: refused before WAL mode or tables are touched (a rollback-journal
    file was switched to WAL, i.e. rewritten, before it was refused)."""
    path = tmp_path / "other.sqlite"
    db = sqlite3.connect(path)
    db.execute(f"PRAGMA journal_mode={journal}")
    db.execute("CREATE TABLE samples (x REAL)")
    db.executemany("INSERT INTO samples VALUES (?)", [(i,) for i in range(100)])
    db.commit()
    db.close()
    assert "samples" in _refused(path, "SQLite file with other tables")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.sqlite"]       # no -wal/-shm left


def test_store_of_a_newer_schema_is_refused_untouched(tmp_path):
    path = _store(tmp_path / "e.db", n=5)
    db = sqlite3.connect(path)
    db.execute("PRAGMA journal_mode=delete")             # as a newer frbenv might leave it
    db.execute("PRAGMA user_version = 2")
    db.commit()
    db.close()
    _refused(path, r"schema version 2, newer than this frbenv's \(1\).*upgrade frbenv")


def test_store_of_the_current_schema_without_leases_still_opens(tmp_path):
    """A version-1 store written before the lease table existed opens, keeps its records and gets the table."""
    path = _store(tmp_path / "e.db", n=5)
    with sqlite3.connect(path) as db:
        db.execute("DROP TABLE campaign_leases")
    with EvaluationStore(path) as st:
        assert st.count() == 5 and st.count(campaign="c") == 5
        st.start_campaign("c")
        assert st.lease_holder("c")["pid"] == os.getpid()


# ----------------------------------------------------------------------------- read-only

def _make_read_only(path):
    """Make ``path`` (file or directory) unwritable, also for root; returns the undo, or skips."""
    if os.geteuid() != 0:
        mode = path.stat().st_mode
        path.chmod(0o555 if path.is_dir() else 0o444)
        return lambda: path.chmod(mode)
    if shutil.which("chattr") is None:
        pytest.skip("running as root without chattr: no read-only condition holds for root here")
    done = subprocess.run(["chattr", "+i", str(path)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"running as root and chattr +i fails here ({done.stderr.strip()}): no read-only "
                    "condition holds for root")
    return lambda: subprocess.run(["chattr", "-i", str(path)], check=True)


def test_read_only_store_file_gives_a_clear_message(tmp_path):
    path = _store(tmp_path / "e.db", n=5)
    undo = _make_read_only(path)
    try:
        with pytest.raises(OSError):                      # the condition really holds (also for root)
            open(path, "r+b").close()
        assert "is read-only" in _refused(path, "is read-only")
    finally:
        undo()


def test_read_only_directory_gives_a_clear_message(tmp_path):
    folder = tmp_path / "archive"
    folder.mkdir()
    _store(folder / "e.db", n=5)
    undo = _make_read_only(folder)
    try:
        with pytest.raises(OSError):
            (folder / "probe").write_text("x")
        message = _refused(folder / "e.db", "directory that cannot be written to")
        assert "e.db-wal" in message
        with pytest.raises(StoreError, match="directory that cannot be written to"):
            EvaluationStore(folder / "new.db")
        assert sorted(p.name for p in folder.iterdir()) == ["e.db"]
    finally:
        undo()


# ----------------------------------------------------------------------------- campaign leases

HOLDER = textwrap.dedent("""
    import sys
    from frbenv.infra.store import EvaluationStore
    store = EvaluationStore(sys.argv[1])
    store.start_campaign("grid", method="grid")
    print("ready", flush=True)
    sys.stdin.read()                 # hold the lease until stdin closes
    store.close()
    print("released", flush=True)
""")


def _holder(path):
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(path)], env=_env(), stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    assert line.strip() == "ready", proc.stderr.read()
    return proc


def _square(item):
    return {"square": item * item}


def _key(item):
    return {"value": item}, "test", {"model": "square"}


def test_second_live_run_of_a_campaign_is_refused_naming_the_owner(tmp_path):
    path = tmp_path / "e.db"
    proc = _holder(path)
    try:
        called = []
        with pytest.raises(CampaignLeaseError) as info:
            run_campaign("grid", range(4), lambda i: called.append(i) or _square(i), path, key_fn=_key,
                         method="grid", progress=False)
        message = str(info.value)
        assert f"pid {proc.pid} on host {socket.gethostname()!r} since 20" in message
        assert info.value.owner["pid"] == proc.pid and info.value.campaign == "grid"
        assert called == []
        with EvaluationStore(path) as st:
            assert st.count() == 0 and st.lease_holder("grid")["pid"] == proc.pid
    finally:
        out, err = proc.communicate("", timeout=30)
    assert proc.returncode == 0 and out.strip() == "released", err
    assert run_campaign("grid", range(4), _square, path, key_fn=_key, method="grid",
                        progress=False) == [_square(i) for i in range(4)]
    with EvaluationStore(path) as st:
        assert st.lease_holder("grid") is None                          # released at the end


def test_concurrent_runs_in_threads_with_separate_connections(tmp_path):
    """Thread A runs the campaign (its evaluation blocks); B, with its own store object, is refused;
    once A is done B runs it and recomputes nothing."""
    path = tmp_path / "e.db"
    EvaluationStore(path).close()
    started, finish, results = threading.Event(), threading.Event(), {}

    def slow(item):
        started.set()
        assert finish.wait(30)
        return _square(item)

    a = threading.Thread(target=lambda: results.setdefault("a", run_campaign(
        "grid", [3], slow, EvaluationStore(path), key_fn=_key, progress=False)))
    a.start()
    assert started.wait(30)
    with EvaluationStore(path) as st:
        with pytest.raises(CampaignLeaseError, match=f"pid {os.getpid()} on host"):
            run_campaign("grid", [3], _square, st, key_fn=_key, progress=False)
        finish.set()
        a.join(30)
        assert results["a"] == [_square(3)]
        assert run_campaign("grid", [3], lambda i: pytest.fail("recomputed"), st, key_fn=_key,
                            progress=False) == [_square(3)]


def test_lease_of_a_killed_run_is_taken_over(tmp_path):
    path = tmp_path / "e.db"
    proc = _holder(path)
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    proc.stdin.close()
    proc.stdout.close()
    proc.stderr.close()
    with EvaluationStore(path) as st:
        assert st.lease_holder("grid")["pid"] == proc.pid                 # left behind by the kill
        assert run_campaign("grid", range(3), _square, st, key_fn=_key, method="grid",
                            progress=False) == [_square(i) for i in range(3)]
        st.start_campaign("grid", method="grid")
        assert st.lease_holder("grid")["pid"] == os.getpid()


def _foreign_lease(path, heartbeat_age_s):
    with sqlite3.connect(path) as db:
        db.execute("INSERT OR REPLACE INTO campaign_leases VALUES ('grid', 'other-token', 4242, "
                   "'elsewhere.invalid', '2026-01-01T00:00:00Z', ?)", (time.time() - heartbeat_age_s,))


def test_lease_of_another_host_is_live_until_its_heartbeat_times_out(tmp_path):
    path = tmp_path / "e.db"
    with EvaluationStore(path, lease_timeout_s=120) as st:
        _foreign_lease(path, 10.0)
        with pytest.raises(CampaignLeaseError, match="pid 4242 on host 'elsewhere.invalid' since 2026-01-01"):
            st.start_campaign("grid")
        _foreign_lease(path, 600.0)                        # silent for longer than the timeout
        st.start_campaign("grid")
        holder = st.lease_holder("grid")
        assert holder["pid"] == os.getpid() and holder["host"] == socket.gethostname()


def test_heartbeat_refreshed_as_results_are_written_and_lease_released(tmp_path):
    path = tmp_path / "e.db"
    with EvaluationStore(path) as st:
        st.start_campaign("grid")
        first = st.lease_holder("grid")["heartbeat"]
        time.sleep(0.05)
        st.put({"value": 1}, "test", {}, {"square": 1}, campaign="grid")
        assert st.lease_holder("grid")["heartbeat"] > first
        st.put({"value": 2}, "test", {}, {"square": 4}, campaign="other")     # listing needs no lease
        assert st.lease_holder("other") is None
        _foreign_lease(path, 0.0)                          # taken over behind our back: we stop
        with pytest.raises(CampaignLeaseError, match="lost its lease"):
            st.put({"value": 3}, "test", {}, {"square": 9}, campaign="grid")
        assert st.count() == 2


# ----------------------------------------------------------------------------- designs never mixed

def test_surrogate_fit_refuses_a_store_of_two_designs(tmp_path, capsys):
    pytest.importorskip("sklearn")
    from frbenv.cli import main

    path = tmp_path / "runs.db"
    hashes = {"baseline": "a1" * 32, "variant": "b2" * 32}
    with EvaluationStore(path) as st:
        for name, n in (("baseline", 9), ("variant", 6)):
            for k in range(n):
                inner, outer = 0.8 + 0.1 * (k % 3), 0.8 + 0.1 * (k // 3)
                st.put({"design_hash": hashes[name], "inner": inner, "outer": outer}, "linear",
                       {"speed_rpm": 6e4}, {"min_logdec": inner - outer, "power_loss_w": 1.0},
                       campaign=f"optimize-{name}")
    out = tmp_path / "gp.joblib"
    assert main(["surrogate", "fit", str(path), "--out", str(out), "--cv", "0"]) == 2
    err = capsys.readouterr().err
    assert "2 designs" in err and "--design-hash" in err
    assert "a1a1a1a1a1a1: 9 evaluation(s) (campaigns optimize-baseline)" in err
    assert "b2b2b2b2b2b2: 6 evaluation(s) (campaigns optimize-variant)" in err
    assert not out.exists()
    assert main(["surrogate", "fit", str(path), "--out", str(out), "--cv", "0", "--design-hash", "b2b2",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_samples"] == 6
    assert main(["surrogate", "fit", str(path), "--out", str(out), "--cv", "0", "--design-hash", "ff"]) == 2
    assert "matches no" in capsys.readouterr().err


def test_reference_grids_of_two_designs_are_two_campaigns(tmp_path):
    pytest.importorskip("sklearn")
    from frbenv.model.design import load_design
    from frbenv.model.parameters import apply_parameters
    from surrogate.design_loop import reference_grid
    from surrogate.problems import LinearProblem

    base = load_design()
    variant = apply_parameters(base, {"inner": 1.1})
    assert variant.hash != base.hash
    with EvaluationStore(tmp_path / "runs.db") as st:
        for design in (base, variant):
            reference_grid(LinearProblem.make(design, ("inner", "outer"), None, 6e4), 2, st)
        grids = [c for c in st.campaigns() if c.name.startswith("reference-grid-")]
        assert len(grids) == 2 and all(st.count(campaign=c.name) == 4 for c in grids)
        assert {c.settings["design_hash"] for c in grids} == {base.hash, variant.hash}
        assert all(c.settings["design_hash"][:12] in c.name for c in grids)
        assert all(st.lease_holder(c.name) is None for c in grids)
