"""Background jobs of the web interface: a pool of worker processes and child ``frb`` commands,
polled by the page (``dcc.Interval``); nothing is ever unpickled from a file.

`JobManager` owns a `concurrent.futures.ProcessPoolExecutor` (spawn start method:
the server's threads are never forked) and any subprocess it launches. A job has an id, a kind, a
label, a state (``queued``, ``running``, ``done``, ``failed``, ``cancelled``), its elapsed time (s),
an optional progress fraction (a function polled in the server process, e.g. results found in the
store) and, once done, its JSON-able result or its error message.

Jobs wait in the manager's own queue and go to the pool only when a worker is free, so a queued job
is really waiting (and can be cancelled) and a running one is really running. A worker process that
dies (killed, out of memory) breaks a ``ProcessPoolExecutor`` for good: the jobs it was running are
reported failed ("the worker process died"), a fresh pool replaces it and the queued jobs run there.
`JobManager.cancel` cancels a queued job or terminates a child command; a computation already
running in a worker runs to its end.
"""
from __future__ import annotations

import itertools
import multiprocessing
import subprocess
import threading
import time
from collections import deque
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["Job", "JobManager"]

STATES = ("queued", "running", "done", "failed", "cancelled")
#: States of a job that has ended.
ENDED = ("done", "failed", "cancelled")

#: What a job lost with its worker process reports.
LOST = ("the worker process died (killed or out of memory) and this job was lost; "
        "later jobs run in a fresh worker")


@dataclass
class Job:
    """One background job (see the module docstring); times are ``time.monotonic()`` s."""

    id: str
    kind: str
    label: str
    started: float
    future: Future | None = None
    process: subprocess.Popen | None = None
    progress_fn: Callable[[], float | None] | None = None
    log: deque = field(default_factory=lambda: deque(maxlen=40))
    finished: float | None = None
    meta: dict = field(default_factory=dict)
    cancel_requested: bool = False

    @property
    def state(self) -> str:
        if self.process is not None:
            code = self.process.poll()
            if code is None:
                return "running"
            if code == 0:
                return "done"
            return "cancelled" if self.cancel_requested else "failed"
        if self.future is None:
            return "cancelled" if self.cancel_requested else "queued"
        if not self.future.done():
            return "running" if self.future.running() else "queued"
        if self.future.cancelled():
            return "cancelled"
        return "failed" if self.future.exception() is not None else "done"

    @property
    def error(self) -> str | None:
        if self.process is not None:
            code = self.process.poll()
            if code in (None, 0):
                return None
            if self.cancel_requested:
                return "cancelled"
            return f"exit code {code}: " + " | ".join(list(self.log)[-3:])
        if self.future is None:
            return "cancelled" if self.cancel_requested else None
        if not self.future.done():
            return None
        if self.future.cancelled():
            return "cancelled"
        exc = self.future.exception()
        if isinstance(exc, BrokenProcessPool):
            return LOST
        return None if exc is None else f"{type(exc).__name__}: {exc}"

    @property
    def result(self) -> Any:
        if self.future is not None and self.future.done() and not self.future.cancelled() \
                and self.future.exception() is None:
            return self.future.result()
        return None

    def progress(self) -> float | None:
        """Fraction done in [0, 1], or None when the job cannot tell."""
        if self.state == "done":
            return 1.0
        if self.progress_fn is None:
            return None
        try:
            value = self.progress_fn()
        except Exception:        # a progress probe must never break the page
            return None
        return None if value is None else min(max(float(value), 0.0), 1.0)

    def elapsed_s(self) -> float:
        if self.state in ENDED:
            if self.finished is None:
                self.finished = time.monotonic()
            return self.finished - self.started
        return time.monotonic() - self.started

    def summary(self) -> dict:
        """JSON-able view: id, kind, label, state, progress, elapsed_s, error."""
        return {"id": self.id, "kind": self.kind, "label": self.label, "state": self.state,
                "progress": self.progress(), "elapsed_s": round(self.elapsed_s(), 1), "error": self.error}


class JobManager:
    """Worker processes for long computations and child commands; thread-safe."""

    def __init__(self, workers: int = 2, *, initializer: Callable[[], Any] | None = None):
        if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self._workers, self._initializer = workers, initializer
        self._pool = self._new_pool()
        self._jobs: dict[str, Job] = {}
        self._lock = threading.Lock()
        self._pool_lock = threading.Lock()
        self._queue_cv = threading.Condition()
        self._waiting: deque = deque()          # (job, fn, args, kwargs) not yet in the pool
        self._inflight = 0                      # jobs in the pool (at most ``workers``)
        self._ids = itertools.count(1)
        self._closed = False
        self.restarts = 0                       # pools replaced after a worker died
        threading.Thread(target=self._dispatch, name="frb-ui-jobs", daemon=True).start()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=self._workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=self._initializer)

    def _restart_pool(self, broken: ProcessPoolExecutor) -> None:
        """Replace ``broken`` (if it is still the pool) by a fresh one; its jobs already failed."""
        with self._pool_lock:
            if self._pool is not broken or self._closed:
                return
            self._pool = self._new_pool()
            self.restarts += 1
        broken.shutdown(wait=False, cancel_futures=True)

    def _new(self, kind: str, label: str, **kw) -> Job:
        if self._closed:
            raise RuntimeError("the job manager is shut down")
        job = Job(id=f"{kind}-{next(self._ids)}", kind=kind, label=label, started=time.monotonic(), **kw)
        with self._lock:
            self._jobs[job.id] = job
        return job

    def submit(self, kind: str, label: str, fn: Callable, *args, progress: Callable[[], float | None] | None = None,
               meta: dict | None = None, **kwargs) -> str:
        """Queue ``fn(*args, **kwargs)`` (a module-level function) for a worker process; returns the job id."""
        job = self._new(kind, label, progress_fn=progress, meta=dict(meta or {}))
        with self._queue_cv:
            self._waiting.append((job, fn, args, kwargs))
            self._queue_cv.notify_all()
        return job.id

    def _dispatch(self) -> None:
        """Move queued jobs into the pool while a worker is free (one thread)."""
        while True:
            with self._queue_cv:
                while not self._closed and (not self._waiting or self._inflight >= self._workers):
                    self._queue_cv.wait()
                if self._closed:
                    return
                job, fn, args, kwargs = self._waiting.popleft()
                self._inflight += 1
            self._start(job, fn, args, kwargs)

    def _start(self, job: Job, fn: Callable, args: tuple, kwargs: dict) -> None:
        for _attempt in range(3):
            pool = self._pool
            try:
                future = pool.submit(fn, *args, **kwargs)
            except BrokenProcessPool:            # a worker died: its jobs failed; a fresh pool for the rest
                self._restart_pool(pool)
                continue
            except RuntimeError:                 # the pool was shut down (replaced, or the manager stops)
                if self._closed:
                    break
                continue
            job.future = future
            future.add_done_callback(self._finished)
            return
        failed: Future = Future()
        failed.set_exception(RuntimeError("the job manager is shut down") if self._closed
                             else BrokenProcessPool("the worker processes keep dying"))
        job.future = failed
        self._finished(failed)

    def _finished(self, _future: Future) -> None:
        with self._queue_cv:
            self._inflight -= 1
            self._queue_cv.notify_all()

    def launch(self, kind: str, label: str, argv: list[str], *, cwd: str | None = None,
               meta: dict | None = None) -> str:
        """Run the command ``argv`` (no shell) as a child process; its output lines go to the job's log."""
        job = self._new(kind, label, meta=dict(meta or {}))
        try:
            job.process = subprocess.Popen(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                           text=True, stdin=subprocess.DEVNULL)
        except BaseException:
            with self._lock:
                self._jobs.pop(job.id, None)
            raise

        def pump():
            for line in job.process.stdout:
                job.log.append(line.rstrip())
        threading.Thread(target=pump, daemon=True).start()
        return job.id

    def get(self, job_id: str) -> Job | None:
        with self._lock:
            return self._jobs.get(job_id)

    def jobs(self) -> list[Job]:
        """All jobs, newest first."""
        with self._lock:
            return sorted(self._jobs.values(), key=lambda j: j.started, reverse=True)

    def wait(self, job_id: str, timeout_s: float) -> Job:
        """Block until the job ends or ``timeout_s`` passes (for tests and scripts; the page polls)."""
        job = self.get(job_id)
        if job is None:
            raise KeyError(job_id)
        deadline = time.monotonic() + timeout_s
        while job.state in ("queued", "running") and time.monotonic() < deadline:
            time.sleep(0.05)
        return job

    def cancel(self, job_id: str) -> str:
        """Cancel a queued job or terminate a child command; returns what happened (for the page).

        A computation already running in a worker process is not stopped (stopping the worker would
        lose the other jobs of the pool): it runs to its end and its result is kept."""
        job = self.get(job_id)
        if job is None:
            return f"no job {job_id!r}"
        with self._queue_cv:
            for item in self._waiting:
                if item[0] is job:
                    self._waiting.remove(item)
                    job.cancel_requested = True
                    return f"{job.label}: cancelled"
        state = job.state
        if state in ENDED:
            return f"{job.label}: already {state}"
        if job.process is not None:
            job.cancel_requested = True
            job.process.terminate()

            def reap():
                try:
                    job.process.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    job.process.kill()
            threading.Thread(target=reap, daemon=True).start()
            return f"{job.label}: stopping the command"
        if job.future is not None and job.future.cancel():
            return f"{job.label}: cancelled"
        return (f"{job.label}: already running in a worker process, it cannot be stopped there; it runs to its "
                "end (stopping frb ui stops it)")

    def shutdown(self) -> None:
        """Cancel queued jobs, stop the worker processes and child commands (idempotent)."""
        if self._closed:
            return
        with self._queue_cv:
            self._closed = True
            for item in self._waiting:
                item[0].cancel_requested = True
            self._waiting.clear()
            self._queue_cv.notify_all()
        for job in self.jobs():
            if job.process is not None and job.process.poll() is None:
                job.process.terminate()
        with self._pool_lock:
            pool = self._pool
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:                      # our own workers: a running map or run-up is stopped
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=5)
        for job in self.jobs():
            if job.process is not None:
                try:
                    job.process.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    job.process.kill()
