"""Threads of one process (frbenv.infra.threads): one BLAS limit shared by concurrent holders, batch
threads that keep nested batches in one thread, pools that end, and a failing chunk that stops the
others before its error leaves."""
import threading
import time

import pytest
from threadpoolctl import threadpool_info

from frbenv.infra.threads import (batch_pool, batch_thread, blas_limit, blas_limit_active, in_batch_thread,
                                  run_chunks, shutdown_pools)


def _blas_threads() -> set[int]:
    return {m["num_threads"] for m in threadpool_info() if m["user_api"] == "blas"}


def test_blas_limit_left_out_of_order_by_two_threads_holds_until_the_last():
    before = _blas_threads()
    a_in, b_in, a_out = threading.Event(), threading.Event(), threading.Event()
    seen = {}

    def a():
        with blas_limit(1):
            a_in.set()
            b_in.wait(10)
        a_out.set()                  # A leaves first, while B still holds

    def b():
        a_in.wait(10)
        with blas_limit(1):
            b_in.set()
            a_out.wait(10)
            seen["after_a_left"] = _blas_threads()
            seen["active"] = blas_limit_active()
    ts = [threading.Thread(target=a), threading.Thread(target=b)]
    for t in ts:
        t.start()
    for t in ts:
        t.join(20)
    assert seen["after_a_left"] == {1} and seen["active"]
    assert not blas_limit_active() and _blas_threads() == before


def test_a_batch_inside_a_batch_thread_runs_in_that_thread():
    def inner(part):
        return threading.get_ident()

    def outer(part):
        assert in_batch_thread()
        return threading.get_ident(), run_chunks(inner, [1, 2, 3], 2)
    for me, inner_ids in run_chunks(outer, [0, 1], 2):
        assert set(inner_ids) == {me}
    assert not in_batch_thread()
    with batch_thread():
        assert in_batch_thread()
    assert not in_batch_thread()


def test_the_linear_batch_in_a_nonlinear_batch_thread_is_not_threaded_again():
    from frbenv.evaluation.nonlinear_batch import _on_threads
    assert _on_threads(lambda item: in_batch_thread(), [1, 2, 3], threads=2) == [True, True, True]


def test_a_failing_chunk_stops_the_others_before_its_error_leaves():
    done, started = [], []

    def chunk(part):
        started.append(part)
        if part == 0:
            raise RuntimeError("chunk 0 failed")
        time.sleep(0.2)
        assert blas_limit_active(), "a chunk ran on after the batch's BLAS limit was released"
        done.append(part)
        return part
    with pytest.raises(RuntimeError, match="chunk 0 failed"):
        with blas_limit(1):
            run_chunks(chunk, list(range(8)), 2)
    running = sorted(started)
    time.sleep(0.3)
    assert sorted(started) == running          # nothing started after the error left
    assert sorted(done) == [p for p in running if p != 0]     # every started chunk had finished
    assert len(running) < 8                    # and the parts not started were cancelled


def test_batch_pools_are_shut_down():
    assert run_chunks(lambda p: p * 2, [1, 2, 3], 2) == [2, 4, 6]
    pool = batch_pool(2)
    shutdown_pools()
    assert pool._shutdown
    assert not [t for t in threading.enumerate() if t.name.startswith("frb-batch-2") and t.is_alive()]
    assert run_chunks(lambda p: p + 1, [1, 2], 2) == [2, 3]       # a later batch makes a new pool
