"""Run one function over many items: in-process, in a process pool, or on a Dask cluster.

`run_tasks` is generic over what is evaluated (linear stability points at ~3 ms,
nonlinear run-ups at seconds). Results come back in input order, and ``on_result`` is called
in the calling process as each one arrives, so a campaign can persist every result at once
(`frbenv.infra.campaign.run_campaign` does this with the evaluation store).

Usage
-----
>>> from frbenv.infra.parallel import run_tasks
>>> def square(x):                       # a module-level function, so workers can import it
...     return x * x
>>> run_tasks(square, range(5), progress=False)                       # in-process
[0, 1, 4, 9, 16]
>>> run_tasks(square, range(5), workers=2, progress=False)            # doctest: +SKIP
>>> run_tasks(square, range(5), workers=4, dask="local")              # doctest: +SKIP
>>> run_tasks(square, range(5), dask="tcp://10.0.0.5:8786")           # doctest: +SKIP

Backends
--------
``workers=None`` or ``1``
    In this process, no pool; ``initializer`` runs once here first.
``workers=N``
    A `concurrent.futures.ProcessPoolExecutor` of N processes. Each worker limits
    BLAS/OpenMP to one thread (``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``,
    ``MKL_NUM_THREADS``, ... = 1 for libraries loaded later, threadpoolctl for those already
    loaded), exits if the calling process dies, then runs ``initializer`` once (warm-up:
    compile or load numba kernels; with ``cache=True`` they load from the cache).
``dask="local"``
    A `distributed.LocalCluster` of ``workers or 2`` single-threaded worker
    processes on 127.0.0.1, no dashboard, closed afterwards.
``dask="tcp://host:port"`` or a `distributed.Client`
    An existing scheduler (e.g. from dask-jobqueue's ``SLURMCluster``); ``initializer``
    runs once per worker process before its first task, also on workers that join later.
    Needs the optional extra ``frbenv[dask]``.

Start method of the process pool
--------------------------------
The default is ``"forkserver"`` (``"spawn"`` where forkserver does not exist): workers start
from a clean single-threaded process, so threads of the caller (tqdm's monitor, torch,
OpenMP, Dask) cannot deadlock them; Python 3.14 makes it the Linux default. It costs about a
second per pool (each worker imports numpy + numba and loads cached kernels; measured:
benchmarks/RESULTS.md, section "Costs and accuracies that docstrings quoted"), and ``fn``, ``initializer`` and the items must be importable or picklable by
reference: module-level functions, with the usual ``if __name__ == "__main__":`` guard in
scripts. ``start_method="fork"`` starts workers an order of magnitude faster and inherits kernels already
compiled in the caller (numba + fork is fine); use it for short batches from a
single-threaded caller on Linux. When the caller is not a script file (notebook, REPL,
``python -c``, stdin), its functions can only reach workers by fork, so fork is chosen.

Errors
------
A task that raises stops the batch: results that arrived are delivered to ``on_result``
first (tasks already running finish and are delivered too; queued ones are cancelled), then
`TaskError` is raised, naming the task index and the item, chained to the original
exception (with the worker's traceback).
"""
from __future__ import annotations

import concurrent.futures as cf
import functools
import inspect
import multiprocessing
import os
import pickle
import reprlib
import sys
import threading
import time
import traceback
import uuid
from typing import Any, Callable, Iterable

__all__ = ["TaskError", "dask_client", "limit_threads", "run_tasks"]

THREAD_ENV_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                   "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMBA_NUM_THREADS")

_ITEM_REPR = reprlib.Repr()
_ITEM_REPR.maxstring = 120
_ITEM_REPR.maxother = 120
_ITEM_REPR.maxlevel = 3


class TaskError(RuntimeError):
    """A task of `run_tasks` failed.

    Attributes
    ----------
    index : int
        Position of the failing item in the input.
    item : object
        The failing item.
    """

    def __init__(self, message: str, index: int, item: Any):
        super().__init__(message)
        self.index = index
        self.item = item

    def __reduce__(self):
        return (type(self), (self.args[0], self.index, self.item))


class _RemoteTraceback(Exception):
    """Carries a worker's formatted traceback (shown as the cause of the original error)."""

    def __str__(self):
        return self.args[0]


# --------------------------------------------------------------------------- worker side

_THREAD_LIMITS = None            # keeps threadpoolctl's limiter alive in the worker
_INITIALIZED: set = set()        # lazy per-process initialisation (Dask workers)
_INIT_LOCK = threading.Lock()


def limit_threads() -> None:
    """One BLAS/OpenMP/numba thread in this process.

    Sets ``OMP_NUM_THREADS``, ``OPENBLAS_NUM_THREADS``, ``MKL_NUM_THREADS``,
    ``NUMEXPR_NUM_THREADS``, ``VECLIB_MAXIMUM_THREADS`` and ``NUMBA_NUM_THREADS`` to 1 (read
    by libraries loaded afterwards) and, when threadpoolctl is installed (it comes with
    scikit-learn), limits the BLAS/OpenMP pools already loaded.
    """
    global _THREAD_LIMITS
    for name in THREAD_ENV_VARS:
        os.environ[name] = "1"
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    _THREAD_LIMITS = threadpool_limits(limits=1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:                                   # Linux: a killed, unreaped parent is a zombie
        with open(f"/proc/{pid}/stat", "rb") as stat:
            return stat.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except (OSError, IndexError):
        return True


def _watch_caller(caller_pid: int, period_s: float = 0.5) -> None:
    # A pool worker blocked on its queue outlives a SIGKILLed caller (with forkserver it
    # even keeps the forkserver alive: each worker holds the caller's end of the
    # forkserver's liveness pipe). Exit once the caller is gone.
    def watch():
        while True:
            time.sleep(period_s)
            if not _alive(caller_pid):
                os._exit(1)
    threading.Thread(target=watch, name="frbenv-caller-watch", daemon=True).start()


def _pool_worker_init(initializer: Callable[[], Any] | None, caller_pid: int) -> None:
    limit_threads()
    _watch_caller(caller_pid)
    if initializer is not None:
        initializer()


def _init_token(initializer: Callable) -> str:
    target = _unwrap(initializer)
    name = getattr(target, "__qualname__", None)
    module = getattr(target, "__module__", None)
    return f"{module}.{name}" if name and module else repr(initializer)


def _lazy_init(initializer: Callable[[], Any] | None) -> None:
    token = "limits" if initializer is None else _init_token(initializer)
    if token in _INITIALIZED:
        return
    with _INIT_LOCK:
        if token in _INITIALIZED:
            return
        if "limits" not in _INITIALIZED:
            limit_threads()
            _INITIALIZED.add("limits")
        if initializer is not None:
            initializer()
        _INITIALIZED.add(token)


def _portable_exception(exc: BaseException) -> BaseException:
    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")


def _run_chunk(fn: Callable, chunk: list, initializer: Callable | None = None,
               lazy_init: bool = False) -> tuple[list, tuple | None]:
    """Run ``fn`` over ``chunk``; stop at the first failure and return what was done."""
    if lazy_init:
        _lazy_init(initializer)
    results = []
    for item in chunk:
        try:
            results.append(fn(item))
        except Exception as exc:
            return results, (len(results), _portable_exception(exc), traceback.format_exc())
    return results, None


# --------------------------------------------------------------------------- caller side

def _unwrap(obj: Any) -> Any:
    while True:
        if isinstance(obj, functools.partial):
            obj = obj.func
        elif hasattr(obj, "__wrapped__"):
            obj = inspect.unwrap(obj) if inspect.isfunction(obj) else obj.__wrapped__
        else:
            return obj


def _main_is_script() -> bool:
    """True when ``__main__`` is a file that spawn/forkserver children can re-import."""
    path = getattr(sys.modules.get("__main__"), "__file__", None)
    return bool(path) and os.path.isfile(path)


def _start_method(requested: str | None) -> str:
    available = multiprocessing.get_all_start_methods()
    if requested is not None:
        if requested not in available:
            raise ValueError(f"start_method must be one of {available}, got {requested!r}")
        return requested
    if "fork" in available and not _main_is_script():
        # Notebook, REPL, python -c or stdin: functions defined there reach workers only by
        # fork, and spawn/forkserver children fail to re-import a "<stdin>" main.
        return "fork"
    return "forkserver" if "forkserver" in available else "spawn"


def _describe(index: int, n: int, item: Any) -> str:
    return f"task {index} (of {n}) failed for item {_ITEM_REPR.repr(item)}"


def _task_error(index: int, n: int, item: Any, exc: BaseException,
                remote_tb: str | None) -> TaskError:
    if remote_tb:
        exc.__cause__ = _RemoteTraceback(remote_tb)
    error = TaskError(f"{_describe(index, n, item)}: {type(exc).__name__}: {exc}",
                      index, item)
    error.__cause__ = exc
    return error


def _chunk_error(start: int, chunk: list, n: int, exc: BaseException) -> TaskError:
    if len(chunk) == 1:
        where = _describe(start, n, chunk[0])
    else:
        where = (f"tasks {start}..{start + len(chunk) - 1} (of {n}) failed, first item "
                 f"{_ITEM_REPR.repr(chunk[0])}")
    if type(exc).__name__ == "KilledWorker":
        why = "its Dask worker died (killed, out of memory, or os._exit)"
    else:
        why = "the task could not be sent or its result returned"
    error = TaskError(f"{where}: {why}: {type(exc).__name__}: {exc}", start, chunk[0])
    error.__cause__ = exc
    return error


def progress_bar(total: int, desc: str, enabled: bool):
    """A tqdm bar on stderr (redrawn every 5 s on a non-terminal); disabled unless ``enabled``."""
    from tqdm.auto import tqdm
    interactive = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
    return tqdm(total=total, desc=desc or None, disable=not enabled, file=sys.stderr,
                mininterval=0.1 if interactive else 5.0, dynamic_ncols=True)


def run_tasks(fn: Callable[[Any], Any], items: Iterable, *, workers: int | None = None,
              dask: Any = None, progress: bool = True, desc: str = "",
              on_result: Callable[[int, Any, Any], Any] | None = None,
              initializer: Callable[[], Any] | None = None, chunksize: int = 1,
              start_method: str | None = None) -> list:
    """``[fn(item) for item in items]``, in-process, in worker processes or on Dask.

    Parameters
    ----------
    fn : callable
        ``fn(item) -> result``. For worker processes it must be picklable (a module-level
        function or an instance of a module-level class); Dask also accepts closures.
    items : iterable
        Inputs (materialised as a list).
    workers : int or None
        None or 1: in this process. N > 1: a pool of N processes (at most one per chunk).
        With ``dask="local"``: the number of Dask workers (default 2).
    dask : None, "local", str or distributed.Client
        None: no Dask. ``"local"``: a LocalCluster on 127.0.0.1. A scheduler address
        (``"tcp://host:8786"``) or a Client: run there.
    progress : bool
        Show a tqdm bar on stderr (on a non-terminal it redraws every 5 s).
    desc : str
        Label of the progress bar.
    on_result : callable or None
        ``on_result(index, item, result)``, called in this process as each result
        arrives (arrival order, not input order).
    initializer : callable or None
        ``initializer()`` run once per worker process before its first task (in this
        process for ``workers=None``): warm-up, e.g. compiling numba kernels.
    chunksize : int
        Items sent to a worker at a time. 1 (default) persists each result as it
        finishes; for millisecond tasks 16-64 amortises the per-task overhead (benchmarks/RESULTS.md,
        section "Costs and accuracies that docstrings quoted").
    start_method : {"forkserver", "spawn", "fork"} or None
        Process-pool start method; None: see the module notes.

    Returns
    -------
    list
        ``fn(item)`` for each item, in input order.

    Raises
    ------
    TaskError
        When a task raised (after delivering the results that arrived); names the item.
    """
    if not callable(fn):
        raise TypeError(f"fn must be callable, got {type(fn).__name__}")
    if isinstance(items, (str, bytes)):
        raise TypeError("items must be an iterable of items, not a string")
    items = list(items)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise ValueError(f"workers must be None or an int >= 1, got {workers!r}")
    if isinstance(chunksize, bool) or not isinstance(chunksize, int) or chunksize < 1:
        raise ValueError(f"chunksize must be an int >= 1, got {chunksize!r}")
    for name, value in (("on_result", on_result), ("initializer", initializer)):
        if value is not None and not callable(value):
            raise TypeError(f"{name} must be callable or None, got {type(value).__name__}")
    if dask is not None and not (isinstance(dask, str) or hasattr(dask, "submit")):
        raise TypeError(f"dask must be None, 'local', a scheduler address or a "
                        f"distributed.Client, got {type(dask).__name__}")

    n = len(items)
    results: list = [None] * n

    def deliver(index: int, result: Any) -> None:
        results[index] = result
        if on_result is not None:
            on_result(index, items[index], result)

    if n == 0:
        return results
    if dask is not None:
        _run_dask(fn, items, dask, workers, chunksize, initializer, deliver, progress, desc)
    elif workers is None or workers == 1:
        _run_here(fn, items, initializer, deliver, progress, desc)
    else:
        method = _start_method(start_method)
        for name, value in (("fn", fn), ("initializer", initializer)):
            try:
                pickle.dumps(value)
            except Exception as exc:
                raise TypeError(f"{name} must be picklable to run in worker processes (a "
                                f"module-level function or an instance of a module-level "
                                f"class), got {value!r:.80}: {exc}; use workers=None, or "
                                f"dask=..., which also sends closures") from exc
        _run_pool(fn, items, workers, method, chunksize, initializer, deliver, progress,
                  desc)
    return results


def _chunks(n: int, chunksize: int) -> list[tuple[int, int]]:
    return [(start, min(start + chunksize, n)) for start in range(0, n, chunksize)]


def _run_here(fn, items, initializer, deliver, progress, desc) -> None:
    if initializer is not None:
        initializer()
    n = len(items)
    with progress_bar(n, desc, progress) as bar:
        for index, item in enumerate(items):
            try:
                result = fn(item)
            except Exception as exc:
                raise TaskError(f"{_describe(index, n, item)}: {type(exc).__name__}: {exc}",
                                index, item) from exc
            deliver(index, result)
            bar.update(1)


def _take(out, start, stop, items, deliver, bar) -> TaskError | None:
    """Deliver a chunk's results; the TaskError of its failing item, if any."""
    done, failure = out
    for offset, result in enumerate(done):
        deliver(start + offset, result)
        bar.update(1)
    if failure is None:
        return None
    offset, exc, remote_tb = failure
    index = start + offset
    return _task_error(index, len(items), items[index], exc, remote_tb)


def _run_pool(fn, items, workers, method, chunksize, initializer, deliver, progress,
              desc) -> None:
    n = len(items)
    spans = _chunks(n, chunksize)
    executor = cf.ProcessPoolExecutor(min(workers, len(spans)),
                                      mp_context=multiprocessing.get_context(method),
                                      initializer=_pool_worker_init,
                                      initargs=(initializer, os.getpid()))
    interrupted = False
    try:
        futures = {executor.submit(_run_chunk, fn, items[a:b]): (a, b) for a, b in spans}
        # The bar (and tqdm's monitor thread) only after the workers exist: no fork with
        # a second thread alive.
        error: TaskError | None = None
        broken: list[int] = []
        broken_exc: BaseException | None = None
        with progress_bar(n, desc, progress) as bar:
            pending = set(futures)
            while pending:
                done, pending = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                for future in sorted(done, key=lambda f: futures[f][0]):
                    if future.cancelled():
                        continue
                    a, b = futures[future]
                    try:
                        out = future.result()
                    except cf.process.BrokenProcessPool as exc:
                        broken.append(a)              # every unfinished chunk fails so
                        broken_exc = exc
                        continue
                    except Exception as exc:          # pickling of the task or result
                        failure = _chunk_error(a, items[a:b], n, exc)
                    else:
                        failure = _take(out, a, b, items, deliver, bar)
                    if failure is not None and error is None:
                        error = failure
                        for other in pending:         # queued ones; running ones finish
                            other.cancel()
        if error is None and broken:
            unfinished = sorted(i for a in broken for i in range(a, min(a + chunksize, n)))
            first = unfinished[0]
            listed = ", ".join(map(str, unfinished[:8])) + (", ..." if len(unfinished) > 8
                                                             else "")
            error = TaskError(
                f"a worker process died (killed, out of memory, os._exit, or its "
                f"initializer failed) while tasks {listed} (of {n}) were unfinished; one "
                f"of them killed it or was running beside it. First unfinished: task "
                f"{first}, item {_ITEM_REPR.repr(items[first])}. "
                f"BrokenProcessPool: {broken_exc}", first, items[first])
            error.__cause__ = broken_exc
        if error is not None:
            raise error
    except BaseException as exc:
        interrupted = not isinstance(exc, Exception)   # KeyboardInterrupt, SystemExit
        raise
    finally:
        if interrupted:
            for process in list(getattr(executor, "_processes", {}).values()):
                process.terminate()
        executor.shutdown(wait=not interrupted, cancel_futures=True)


def dask_client(dask, workers: int | None = None) -> tuple[Any, list]:
    """A Dask client for ``dask`` ("local": a LocalCluster on 127.0.0.1 with ``workers`` processes; a
    scheduler address; or a ``distributed.Client``) and the objects the caller must close."""
    if isinstance(dask, str) and dask != "local" and "://" not in dask:    # refused with or without the extra
        raise ValueError(f"dask must be 'local', a scheduler address such as "
                         f"'tcp://host:8786' or a distributed.Client, got {dask!r}")
    try:
        import distributed
    except ImportError as exc:
        raise ImportError("dask=... needs Dask's distributed scheduler, the optional extra "
                          "'dask': pip install 'frbenv[dask]'") from exc
    if isinstance(dask, distributed.Client):
        return dask, []
    if dask == "local":
        cluster = distributed.LocalCluster(n_workers=workers or 2, threads_per_worker=1,
                                           processes=True, host="127.0.0.1",
                                           dashboard_address=None)
        client = distributed.Client(cluster)
        return client, [client, cluster]
    if isinstance(dask, str) and "://" in dask:
        client = distributed.Client(dask)
        return client, [client]
    raise ValueError(f"dask must be 'local', a scheduler address such as "
                     f"'tcp://host:8786' or a distributed.Client, got {dask!r}")


def _run_dask(fn, items, dask, workers, chunksize, initializer, deliver, progress,
              desc) -> None:
    client, owned = dask_client(dask, workers)
    import distributed
    n = len(items)
    run = uuid.uuid4().hex[:8]
    try:
        futures = {client.submit(_run_chunk, fn, items[a:b], initializer, True,
                                 key=f"frbenv-task-{run}-{a}", pure=False): (a, b)
                   for a, b in _chunks(n, chunksize)}
        error: TaskError | None = None
        remaining = set(futures)
        with progress_bar(n, desc, progress) as bar:
            for future in distributed.as_completed(list(futures)):
                remaining.discard(future)
                if future.cancelled():
                    continue
                a, b = futures[future]
                try:
                    out = future.result()
                except Exception as exc:              # KilledWorker, (de)serialisation
                    failure = _chunk_error(a, items[a:b], n, exc)
                else:
                    failure = _take(out, a, b, items, deliver, bar)
                if failure is not None and error is None:
                    error = failure
                    unfinished = [f for f in remaining if f.status != "finished"]
                    client.cancel(unfinished)
        if error is not None:
            raise error
    finally:
        for thing in owned:
            thing.close()
