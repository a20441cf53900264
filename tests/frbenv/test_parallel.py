"""Executors: in-process, process pool and Dask give the same ordered results.

Task functions live in tests/frbenv/data/parallel_tasks.py: worker processes import them by
name, which pytest's importlib-mode test modules do not allow.
"""
import os
import sys
from pathlib import Path

import pytest

from frbenv.infra.parallel import TaskError, run_tasks

DATA = Path(__file__).parent / "data"


@pytest.fixture
def tasks(monkeypatch):
    monkeypatch.syspath_prepend(str(DATA))      # spawned/forkserver workers inherit sys.path
    import parallel_tasks
    return parallel_tasks


def _collect():
    seen = []
    return seen, lambda index, item, result: seen.append((index, item, result, os.getpid()))


def test_in_process_order_callback_and_initializer(tasks):
    seen, on_result = _collect()
    warm = []
    results = run_tasks(tasks.square, [3, 1, 2], on_result=on_result, progress=False,
                        initializer=lambda: warm.append(1))
    assert results == [9, 1, 4]
    assert seen == [(0, 3, 9, os.getpid()), (1, 1, 1, os.getpid()), (2, 2, 4, os.getpid())]
    assert warm == [1]
    assert run_tasks(tasks.square, [], workers=2, progress=False) == []


@pytest.mark.parametrize("start_method", [None, "fork"])
def test_pool_matches_in_process_and_limits_threads(tasks, start_method):
    """workers=2: same ordered results as in-process; on_result sees every result in the
    calling process; each worker ran the initializer exactly once and uses one BLAS
    thread (OMP_NUM_THREADS=1, threadpoolctl reports 1)."""
    items = list(range(40))
    serial = run_tasks(tasks.square, items, progress=False)
    seen, on_result = _collect()
    states = run_tasks(tasks.worker_state, items, workers=2, on_result=on_result,
                       initializer=tasks.warm_up, progress=False, start_method=start_method)
    assert [s[0] for s in states] == serial == [i * i for i in items]
    assert sorted((i, it) for i, it, _, _ in seen) == list(zip(range(40), items))
    assert {pid for *_, pid in seen} == {os.getpid()}
    worker_pids = {s[1] for s in states}
    assert os.getpid() not in worker_pids and 1 <= len(worker_pids) <= 2
    assert {s[2] for s in states} == {1}                 # one warm-up per worker
    assert {s[3] for s in states} == {"1"}
    assert all(s[4] in ([1], []) for s in states)        # [] if numpy has no BLAS pool


def test_pool_chunks_keep_order(tasks):
    seen, on_result = _collect()
    results = run_tasks(tasks.square, range(101), workers=2, chunksize=16,
                        on_result=on_result, progress=False)
    assert results == [i * i for i in range(101)]
    assert sorted(i for i, *_ in seen) == list(range(101))


@pytest.mark.parametrize("workers", [None, 2])
def test_failing_task_names_item_after_delivering_completed(tasks, workers):
    seen, on_result = _collect()
    with pytest.raises(TaskError, match=r"task 7 \(of 12\) failed for item 7: "
                                        r"ValueError: inner clearance multiplier 7") as info:
        run_tasks(tasks.fail_on_7, range(12), workers=workers, on_result=on_result,
                  progress=False)
    assert info.value.index == 7 and info.value.item == 7
    assert isinstance(info.value.__cause__, ValueError)
    delivered = {i for i, *_ in seen}
    assert set(range(7)) <= delivered and 7 not in delivered
    if workers is None:
        assert delivered == set(range(7))
    else:                                # the worker's traceback travels with the error
        assert "fail_on_7" in str(info.value.__cause__.__cause__)


def test_dead_worker_is_reported_with_the_unfinished_items(tasks):
    """A worker that dies (os._exit on item 3) breaks the pool: the error lists the
    unfinished tasks, which include the culprit, and every delivered result is complete."""
    seen, on_result = _collect()
    with pytest.raises(TaskError, match=r"worker process died .* while tasks [\d, ]*\b3\b"
                                        r"[\d, ]* \(of 6\) were unfinished") as info:
        run_tasks(tasks.die_on_3, range(6), workers=2, on_result=on_result, progress=False)
    delivered = {i for i, *_ in seen}
    assert 3 not in delivered and info.value.index <= 3
    assert info.value.index not in delivered and info.value.item == info.value.index
    assert all(result == item for _, item, result, _ in seen)


def test_progress_bar_on_stderr(tasks, capsys):
    run_tasks(tasks.square, range(3), desc="squares")
    err = capsys.readouterr().err
    assert "squares" in err and "3/3" in err
    run_tasks(tasks.square, range(3), desc="quiet", progress=False)
    assert "quiet" not in capsys.readouterr().err


@pytest.mark.parametrize("kwargs, error, match", [
    ({"workers": 0}, ValueError, "workers must be None or an int >= 1"),
    ({"workers": 2.0}, ValueError, "workers must be None or an int >= 1"),
    ({"chunksize": 0}, ValueError, "chunksize must be an int >= 1"),
    ({"on_result": 3}, TypeError, "on_result must be callable"),
    ({"dask": 5}, TypeError, "dask must be None, 'local'"),
    ({"dask": "localhost"}, ValueError, "scheduler address such as 'tcp://host:8786'"),
    ({"workers": 2, "start_method": "thread"}, ValueError, "start_method must be one of"),
])
def test_bad_arguments(tasks, kwargs, error, match):
    with pytest.raises(error, match=match):
        run_tasks(tasks.square, [1, 2], progress=False, **kwargs)


def test_unpicklable_fn_for_pool_is_rejected_before_starting(tasks):
    offset = 1
    with pytest.raises(TypeError, match="fn must be picklable to run in worker processes"):
        run_tasks(lambda x: x + offset, [1, 2], workers=2, progress=False)


def test_missing_dask_gives_install_hint(tasks, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)        # import now fails
    with pytest.raises(ImportError, match=r"pip install 'frbenv\[dask\]'"):
        run_tasks(tasks.square, [1], dask="local", progress=False)


@pytest.mark.slow
def test_dask_local_cluster_and_scheduler_address(tasks):
    """A LocalCluster on 127.0.0.1: dask="local" runs a closure (cloudpickle) in order;
    through a scheduler address the initializer runs once per worker, BLAS is limited,
    and a failing task names its item. Kept under 20 s."""
    distributed = pytest.importorskip("distributed")
    offset = 10
    seen, on_result = _collect()
    results = run_tasks(lambda x: x + offset, range(12), dask="local", workers=2,
                        on_result=on_result, progress=False)
    assert results == [x + 10 for x in range(12)]
    assert sorted(i for i, *_ in seen) == list(range(12))

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        states = run_tasks(tasks.worker_state, range(20), dask=client.scheduler.address,
                           initializer=tasks.warm_up, chunksize=3, progress=False)
        assert [s[0] for s in states] == [x * x for x in range(20)]
        assert {s[2] for s in states} == {1} and {s[3] for s in states} == {"1"}
        assert os.getpid() not in {s[1] for s in states}
        seen, on_result = _collect()
        with pytest.raises(TaskError, match=r"task 7 \(of 12\) failed for item 7"):
            run_tasks(tasks.fail_on_7, range(12), dask=client, on_result=on_result,
                      progress=False)
        assert 7 not in {i for i, *_ in seen}
        assert client.status == "running"               # a caller's client is left open
