"""Threads of one process: the one BLAS thread limit, batch threads, and the batches' pools.

* `blas_limit` — threadpoolctl's limits are process-wide, so two limiters that concurrent
  threads enter and leave undo each other out of order. This is the only limiter: the first holder
  enters it, the last one leaves it, and both happen under one lock (its count is never read
  without it). A holder that asks for another number while the limit is held shares the held one.
* `batch_thread` / `in_batch_thread` — a thread that runs part of a batch says so
  (a thread-local flag, not a thread name); a batch started inside one runs in that thread
  alone, so batches nested in batches never oversubscribe N × N threads nor wait on their own pool.
* `run_chunks` — ``[fn(part) for part in parts]`` on a persistent pool of ``n`` threads
  (`batch_pool`); when one part raises, the parts not started are cancelled and the running
  ones finish before the error leaves (so none runs on after its caller's BLAS limit is released).
  The pools are shut down at interpreter exit and made anew in a forked child.
"""
from __future__ import annotations

import atexit
import contextlib
import os
import threading
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Callable, Iterator, Sequence

__all__ = ["batch_pool", "batch_thread", "blas_limit", "blas_limit_active", "in_batch_thread", "run_chunks",
           "shutdown_pools"]

_BLAS_LOCK = threading.Lock()
_blas_count = 0
_blas_context = None
_controller = None


def _limit_context(n: int):
    global _controller
    if _controller is None:
        try:
            from threadpoolctl import ThreadpoolController
            _controller = ThreadpoolController()
        except ImportError:          # threadpoolctl absent: threads as they are
            _controller = False
    return _controller.limit(limits=n, user_api="blas") if _controller else contextlib.nullcontext()


@contextlib.contextmanager
def blas_limit(n: int | None = 1) -> Iterator[None]:
    """At most ``n`` BLAS threads in the process inside the block (None: leave them alone);
    re-entrant and shared across threads (module docstring)."""
    global _blas_count, _blas_context
    if n is None:
        yield
        return
    with _BLAS_LOCK:
        if _blas_count == 0:
            ctx = _limit_context(int(n))
            ctx.__enter__()
            _blas_context = ctx
        _blas_count += 1
    try:
        yield
    finally:
        with _BLAS_LOCK:
            _blas_count -= 1
            if _blas_count == 0:
                ctx, _blas_context = _blas_context, None
                ctx.__exit__(None, None, None)


def blas_limit_active() -> bool:
    """Whether some thread holds `blas_limit` now."""
    with _BLAS_LOCK:
        return _blas_count > 0


_LOCAL = threading.local()


@contextlib.contextmanager
def batch_thread() -> Iterator[None]:
    """Mark this thread as running part of a batch for the block."""
    before = getattr(_LOCAL, "in_batch", False)
    _LOCAL.in_batch = True
    try:
        yield
    finally:
        _LOCAL.in_batch = before


def in_batch_thread() -> bool:
    """Whether this thread runs part of a batch (a nested batch should then use this thread alone)."""
    return getattr(_LOCAL, "in_batch", False)


_POOLS: dict = {}
_POOLS_LOCK = threading.Lock()


def _after_fork_in_child() -> None:
    """A forked child has none of the pools' threads nor of the BLAS limit's holders (and maybe a
    held lock): it makes its own, its count of holders at 0."""
    global _POOLS_LOCK, _BLAS_LOCK, _blas_count, _blas_context
    _POOLS.clear()
    _POOLS_LOCK = threading.Lock()
    _BLAS_LOCK = threading.Lock()
    _blas_count, _blas_context = 0, None


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork_in_child)


def batch_pool(n_threads: int) -> ThreadPoolExecutor:
    """The process's pool of ``n_threads`` threads for batches (starting threads costs milliseconds
    a batch; the pool's threads idle between batches and end at exit)."""
    with _POOLS_LOCK:
        pool = _POOLS.get(n_threads)
        if pool is None:
            pool = _POOLS[n_threads] = ThreadPoolExecutor(max_workers=n_threads,
                                                          thread_name_prefix=f"frb-batch-{n_threads}")
        return pool


def shutdown_pools() -> None:
    """Shut the batch pools down (at interpreter exit; a later batch makes new ones)."""
    with _POOLS_LOCK:
        pools = list(_POOLS.values())
        _POOLS.clear()
    for pool in pools:
        pool.shutdown(wait=True, cancel_futures=True)


atexit.register(shutdown_pools)


def run_chunks(fn: Callable, parts: Sequence, n_threads: int, on_done: Callable | None = None) -> list:
    """``[fn(part) for part in parts]``, on the ``n_threads`` pool unless this is a batch thread or
    ``n_threads`` is 1; ``on_done(part)`` is called in this thread, in order, as results arrive.
    On a failure, parts not started are cancelled and running ones finish before it is raised."""
    def marked(part):
        with batch_thread():
            return fn(part)
    out = []
    if n_threads <= 1 or in_batch_thread() or len(parts) <= 1:
        for part in parts:
            out.append(marked(part))
            if on_done is not None:
                on_done(part)
        return out
    futures = [batch_pool(n_threads).submit(marked, part) for part in parts]
    try:
        for part, f in zip(parts, futures):
            if f.exception() is not None:
                raise f.exception()
            out.append(f.result())
            if on_done is not None:
                on_done(part)
    except BaseException:
        for f in futures:
            f.cancel()
        wait(futures)
        raise
    return out
