"""Evaluation store and campaigns: keys, round trips, cache hits, concurrency, kill-resume.

Real SQLite files in tmp_path and real subprocesses; no mocks.
"""
import hashlib
import multiprocessing
import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from frbenv.infra.campaign import run_campaign
from frbenv.infra.parallel import TaskError
from frbenv.infra.errors import StoreError
from frbenv.infra.store import (EvaluationStore, Outcome, code_version, design_hash,
                                evaluation_key)

DATA = Path(__file__).parent / "data"
REPO = Path(__file__).resolve().parents[2]


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), str(DATA), env.get("PYTHONPATH", "")])
    return env


# --------------------------------------------------------------------------- keys

DESIGN = {"inner": 1.2, "outer": 0.95, "name": "baseline turbocharger", "n": 3,
          "flag": True, "none": None, "v": [1e-6, 2.5e5]}
CANONICAL = ('{"design":{"flag":true,"inner":1.2,"n":3,"name":"baseline turbocharger",'
             '"none":null,"outer":0.95,"v":[1e-06,250000.0]},"fidelity":"linear",'
             '"settings":{"speed_rpm":220000.0}}')


def test_key_is_sha256_of_documented_canonical_json():
    """Key = sha256(canonical JSON): sorted keys, no spaces, floats by repr. Pinned, because
    any change of the canonical form orphans every stored evaluation."""
    expected = hashlib.sha256(CANONICAL.encode()).hexdigest()
    assert evaluation_key(DESIGN, "linear", {"speed_rpm": 220000.0}) == expected
    assert expected == "12d9a7519c9b41cd8179bbb218d94a1975515ca0c3aa39c3c764b748523ce960"


def test_key_ignores_dict_order_and_numpy_types():
    reordered = dict(reversed(list(DESIGN.items())))
    reordered["v"] = np.array([1e-6, 2.5e5])
    reordered["inner"] = np.float64(1.2)
    reordered["n"] = np.int64(3)
    reordered["flag"] = np.bool_(True)
    assert (evaluation_key(reordered, "linear", {"speed_rpm": np.float64(220000.0)})
            == evaluation_key(DESIGN, "linear", {"speed_rpm": 220000.0}))
    assert (evaluation_key({"t": (1.0, 2.0)}, "x", None)
            == evaluation_key({"t": [1.0, 2.0]}, "x", {}))
    assert evaluation_key({"a": -0.0}, "x", {}) == evaluation_key({"a": 0.0}, "x", {})


def test_key_sensitive_to_12th_digit_fidelity_settings_and_int_float():
    base = evaluation_key({"inner": 1.23456789012}, "linear", {})
    assert evaluation_key({"inner": 1.23456789013}, "linear", {}) != base   # 12th digit
    assert evaluation_key({"inner": 1.23456789012 + 2e-16}, "linear", {}) != base  # 1 ulp
    assert evaluation_key({"inner": 1.23456789012}, "runup", {}) != base
    assert evaluation_key({"inner": 1.23456789012}, "linear", {"grid": 41}) != base
    assert evaluation_key({"n": 1}, "x", {}) != evaluation_key({"n": 1.0}, "x", {})
    assert evaluation_key({"a": {"b": 1}}, "x", {}) != evaluation_key({"a.b": 1}, "x", {})
    assert design_hash({"inner": 1.23456789012}) != design_hash({"inner": 1.23456789013})


def test_key_same_in_other_processes():
    """Different PYTHONHASHSEEDs and insertion orders give the same key."""
    code = textwrap.dedent("""
        import numpy as np
        from frbenv.infra.store import evaluation_key
        d = {"v": np.array([1e-6, 2.5e5]), "none": None, "outer": 0.95, "n": 3,
             "name": "baseline turbocharger", "inner": 1.2, "flag": True}
        print(evaluation_key(d, "linear", {"speed_rpm": 220000.0}))
    """)
    keys = set()
    for seed in ("0", "12345"):
        env = _env() | {"PYTHONHASHSEED": seed}
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True, timeout=60)
        keys.add(done.stdout.strip())
    assert keys == {evaluation_key(DESIGN, "linear", {"speed_rpm": 220000.0})}


@pytest.mark.parametrize("design, settings, error, match", [
    ({"inner": float("nan")}, {}, ValueError, r"design\['inner'\]: non-finite"),
    ({"a": 1.0}, {"tol": float("inf")}, ValueError, r"settings\['tol'\]: non-finite"),
    ({1: 1.0}, {}, TypeError, "dict keys must be str"),
    ({"c": 1 + 2j}, {}, TypeError, r"design\['c'\]: complex"),
    ({"a": np.array([1j])}, {}, TypeError, r"design\['a'\]\[0\]: complex"),
    ([1.0, 2.0], {}, TypeError, "design must be a dict"),
    ({"a": 1.0}, [("x", 1)], TypeError, "settings must be a dict"),
])
def test_key_rejects_bad_input(design, settings, error, match):
    with pytest.raises(error, match=match):
        evaluation_key(design, "linear", settings)


def test_key_rejects_bad_fidelity():
    with pytest.raises(TypeError, match="fidelity must be a non-empty str"):
        evaluation_key({"a": 1.0}, "", {})


# --------------------------------------------------------------------------- records

def test_round_trip_persists_across_reopen(tmp_path):
    path = tmp_path / "evals.sqlite"
    with EvaluationStore(path) as store:
        assert store.journal_mode == "wal"
        key = store.put({"inner": np.float64(1.1), "outer": 0.9}, "linear",
                        {"speed_rpm": 220000},
                        {"min_logdec": np.float64(-0.125), "logdec": np.array([0.5, -0.125]),
                         "unstable": True},
                        cost_s=0.003, timings={"eigen_s": 0.001},
                        artefacts={"campbell": tmp_path / "c.png"})
    with EvaluationStore(path) as store:
        record = store.get(key)
        assert store.count() == 1 and store.get("0" * 64) is None
    assert record.key == key == evaluation_key({"inner": 1.1, "outer": 0.9}, "linear",
                                               {"speed_rpm": 220000})
    assert record.design == {"inner": 1.1, "outer": 0.9}
    assert record.design_hash == design_hash({"outer": 0.9, "inner": 1.1})
    assert record.fidelity == "linear" and record.settings == {"speed_rpm": 220000}
    assert record.metrics == {"min_logdec": -0.125, "logdec": [0.5, -0.125], "unstable": True}
    assert record.timings == {"eigen_s": 0.001}
    assert record.artefacts == {"campbell": str(tmp_path / "c.png")}
    assert record.cost_s == 0.003
    assert record.pid == os.getpid() and record.host
    assert record.code_version == code_version()
    assert code_version().startswith(__import__("frbenv").__version__)
    assert record.created_at.endswith("Z") and record.created_at[:2] == "20"


def test_nan_metrics_are_stored_as_given(tmp_path):
    with EvaluationStore(tmp_path / "e.sqlite") as store:
        key = store.put({"a": 1.0}, "runup", None, {"peak_m": float("nan"), "x": float("inf")})
        metrics = store.get(key).metrics
    assert np.isnan(metrics["peak_m"]) and metrics["x"] == float("inf")


def test_evaluate_reads_back_without_calling_fn(tmp_path):
    calls = []

    def fn():
        calls.append(1)
        return Outcome({"min_logdec": np.float64(0.31), "modes": (1, 2)},
                       timings={"solve_s": 0.5}, artefacts=["run.npz"])

    with EvaluationStore(tmp_path / "e.sqlite") as store:
        first = store.evaluate({"inner": 1.2}, "linear", {"speed_rpm": 1e5}, fn)
        second = store.evaluate({"inner": 1.2}, "linear", {"speed_rpm": 1e5}, fn,
                                campaign="again")
        third = store.evaluate({"inner": 1.2}, "linear", {"speed_rpm": 1.0000000001e5}, fn)
        record = store.get(evaluation_key({"inner": 1.2}, "linear", {"speed_rpm": 1e5}))
        assert store.count() == 2 and store.count(campaign="again") == 1
    assert len(calls) == 2                                  # first and third only
    assert first == second == third == {"min_logdec": 0.31, "modes": [1, 2]}
    assert record.timings == {"solve_s": 0.5} and record.artefacts == ["run.npz"]
    assert 0.0 <= record.cost_s < 1.0


def test_campaigns_share_one_file_and_list_in_completion_order(tmp_path):
    with EvaluationStore(tmp_path / "e.sqlite") as store:
        store.start_campaign("map", method="grid", settings={"grid": 3})
        for index in (2, 0, 1):                                  # completion order
            store.put({"i": index}, "linear", {}, {"v": index}, campaign="map",
                      item_index=index)
        store.put({"i": 9}, "runup", {}, {"v": 9}, campaign="bo")
        store.evaluate({"i": 0}, "linear", {}, lambda: pytest.fail("cached"), campaign="bo")
        assert [r.item_index for r in store.records(campaign="map")] == [2, 0, 1]
        assert [r.seq for r in store.records(campaign="map")] == [1, 2, 3]
        assert [r.design["i"] for r in store.records(campaign="bo")] == [9, 0]
        assert [r.design["i"] for r in store.records(fidelity="linear", campaign="bo")] == [0]
        assert store.count(fidelity="runup") == 1 and store.count() == 4
        assert store.records(campaign="unknown") == []
        assert [c.name for c in store.campaigns()] == ["map", "bo"]
        info = store.start_campaign("map", method="grid", settings={"grid": 3})   # resume
        assert info.method == "grid" and info.settings == {"grid": 3}
        with pytest.raises(ValueError, match="campaign 'map'.*started with method 'grid'"):
            store.start_campaign("map", method="grid", settings={"grid": 5})
        with pytest.raises(KeyError, match="no evaluation"):
            store.add_to_campaign("map", "f" * 64)


def test_rejects_files_that_are_not_stores(tmp_path):
    (tmp_path / "text.sqlite").write_text("not a database at all, just text\n" * 100)
    with pytest.raises(StoreError, match="is not an SQLite file"):
        EvaluationStore(tmp_path / "text.sqlite")
    with sqlite3.connect(tmp_path / "other.sqlite") as db:
        db.execute("CREATE TABLE t (x)")
    with pytest.raises(StoreError, match="other tables"):
        EvaluationStore(tmp_path / "other.sqlite")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        EvaluationStore(tmp_path / "missing" / "e.sqlite")
    store = EvaluationStore(tmp_path / "e.sqlite")
    store.close()
    with pytest.raises(ValueError, match="closed"):
        store.count()


def _child_put(store, queue):
    try:
        store.put({"from": "child"}, "linear", {}, {"pid": os.getpid()})
        queue.put("ok")
    except BaseException as exc:                         # report, do not hang the test
        queue.put(repr(exc))


def test_store_object_usable_after_fork(tmp_path):
    """A forked child must not reuse the parent's SQLite connection; it opens its own."""
    with EvaluationStore(tmp_path / "e.sqlite") as store:
        store.put({"from": "parent"}, "linear", {}, {})
        ctx = multiprocessing.get_context("fork")
        queue = ctx.Queue()
        child = ctx.Process(target=_child_put, args=(store, queue))
        child.start()
        assert queue.get(timeout=30) == "ok"
        child.join(30)
        store.put({"from": "parent again"}, "linear", {}, {})
        assert store.count() == 3
        assert {r.pid for r in store.records()} == {os.getpid(), child.pid}


# --------------------------------------------------------------------------- concurrency

WRITER = textwrap.dedent("""
    import sys, time
    from frbenv.infra.store import EvaluationStore
    path, writer, n, start = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    time.sleep(max(0.0, start - time.time()))           # all open the new file at once
    store = EvaluationStore(path)
    for i in range(n):
        store.put({"writer": writer, "i": i}, "linear", {}, {"v": writer * 1000 + i},
                  campaign=f"writer-{writer % 2}", item_index=i)
    store.close()
    print("ok")
""")


def test_concurrent_writers_lose_nothing(tmp_path):
    """4 processes, 50 records each, into one new file at the same instant: 200 records."""
    path = tmp_path / "shared.sqlite"
    start = time.time() + 2.0
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(path), str(w), "50",
                               str(start)], env=_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for w in range(4)]
    outs = [p.communicate(timeout=60) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0 and out.strip() == "ok", err
        assert "locked" not in err
    with EvaluationStore(path) as store:
        assert store.count() == 200
        values = sorted(r.metrics["v"] for r in store.records())
        assert values == sorted(w * 1000 + i for w in range(4) for i in range(50))
        for campaign in ("writer-0", "writer-1"):
            listed = store.records(campaign=campaign)
            assert len(listed) == 100 and [r.seq for r in listed] == list(range(1, 101))


# --------------------------------------------------------------------------- campaigns

def _square_metrics(item):
    return {"square": item * item, "arr": np.arange(2) * item}


def _key(item):
    return {"value": item}, "test", {"model": "square"}


def test_run_campaign_reuses_store_and_failed_campaign_resumes(tmp_path):
    path = tmp_path / "c.sqlite"
    executed = []

    def failing(item):
        executed.append(item)
        if item == 4:
            raise ValueError("ring speed did not converge")
        return _square_metrics(item)

    with pytest.raises(TaskError, match=r"campaign 'sq', item 4 of 6.*item 4.*ring speed"):
        run_campaign("sq", range(6), failing, path, key_fn=_key, progress=False)
    assert executed == [0, 1, 2, 3, 4]
    with EvaluationStore(path) as store:
        assert [r.design["value"] for r in store.records(campaign="sq")] == [0, 1, 2, 3]

    executed.clear()
    results = run_campaign("sq", [5, 4, 3, 2, 1, 0, 5], lambda item: executed.append(item)
                           or _square_metrics(item), path, key_fn=_key, progress=False)
    assert executed == [5, 4]                              # nothing stored is recomputed
    assert results == [{"square": v * v, "arr": [0, v]} for v in (5, 4, 3, 2, 1, 0, 5)]
    with EvaluationStore(path) as store:
        listed = store.records(campaign="sq")
        assert store.count() == 6 and len(listed) == 6
        assert all(r.cost_s is not None and r.cost_s >= 0 for r in listed)
    with pytest.raises(TypeError, match=r"key_fn must return \(design"):
        run_campaign("sq", [1], _square_metrics, path, key_fn=lambda item: "k",
                     progress=False)


def _wait_for(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.02)
    pytest.fail(f"timed out after {timeout_s} s waiting for {what}")


def _state(pid):
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return "gone"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SIGKILL, /proc")
def test_killed_campaign_resumes_without_losing_or_recomputing(tmp_path):
    """SIGKILL a real campaign process (2 workers) mid-run, restart it: it completes, every
    result stored before the kill survives and none of them is computed again, and the
    orphaned workers exit by themselves."""
    path, log1, log2 = tmp_path / "c.sqlite", tmp_path / "run1.log", tmp_path / "run2.log"
    n = 24
    job = [sys.executable, str(DATA / "campaign_job.py"), str(path)]
    first = subprocess.Popen(job + [str(log1), str(n), "0.08", "2"], env=_env(),
                             start_new_session=True, stderr=subprocess.PIPE)
    try:
        _wait_for(path.exists, 30, "the store file")
        with EvaluationStore(path) as store:
            _wait_for(lambda: store.count(campaign="squares") >= 6, 30, "6 results")
            os.kill(first.pid, signal.SIGKILL)
            first.wait(10)
            before = {r.design["value"]: r.metrics for r in store.records(campaign="squares")}
            worker_pids = {r.pid for r in store.records()}
        assert 6 <= len(before) < n
        assert os.getpid() not in worker_pids and first.pid not in worker_pids
        _wait_for(lambda: all(_state(p) in ("gone", "Z") for p in worker_pids), 5,
                  "orphaned workers to exit")
    finally:
        try:
            os.killpg(first.pid, signal.SIGKILL)             # anything left of run 1
        except ProcessLookupError:
            pass
        first.stderr.close()

    second = subprocess.run(job + [str(log2), str(n), "0.08", "2"], env=_env(),
                            capture_output=True, text=True, timeout=60)
    assert second.returncode == 0, second.stderr
    assert second.stdout.strip() == f"done {n}"
    recomputed = [int(line) for line in log2.read_text().split()]
    assert not set(recomputed) & set(before)                 # nothing stored ran again
    assert sorted(recomputed) == sorted(set(range(n)) - set(before))
    with EvaluationStore(path) as store:
        after = {r.design["value"]: r.metrics for r in store.records(campaign="squares")}
        assert store.count() == n
    assert after == {v: {"square": v * v} for v in range(n)}
    assert all(after[v] == m for v, m in before.items())     # nothing lost or rewritten


def test_delete_removes_the_evaluation_and_its_campaign_links(tmp_path):
    from frbenv.infra.store import EvaluationStore, evaluation_key
    with EvaluationStore(tmp_path / "d.db") as st:
        st.put({"inner": 1.0}, "linear", {"speed_rpm": 1.0}, {"v": 1}, campaign="c")
        st.put({"inner": 2.0}, "linear", {"speed_rpm": 1.0}, {"v": 2}, campaign="c")
        key = evaluation_key({"inner": 1.0}, "linear", {"speed_rpm": 1.0})
        assert st.delete(key) is True and st.delete(key) is False
        assert st.get(key) is None and st.count() == 1
        assert [r.metrics for r in st.records(campaign="c")] == [{"v": 2}]
        with pytest.raises(TypeError):
            st.delete(1)
