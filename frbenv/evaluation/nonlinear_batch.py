"""N nonlinear evaluations of one rotor in one call, one design per thread.

``simulate_batch``, ``limit_cycle_batch`` and ``steady_batch`` take a design and N parameter
points ({parameter: value} or an (N, d) array with ``names``) and return what N calls of
`frbenv.nonlinear.runup.simulate`, `frbenv.bifurcation.limit_cycle` and
`frbenv.bifurcation.maps.steady_point` return, bit for bit (tests/frbenv/test_linear_batch.py),
in input order (under one BLAS thread, as the batch runs: a threaded BLAS sums in another order).
Each design keeps its own step control; the integrator's compiled loop
(`frbenv.nonlinear.stepper_kernels.advance`) releases the GIL, so the threads integrate at the
same time while their Python (set-up, settle tests, Newton updates) takes turns. One BLAS thread per
analysis for the whole batch. Threads: ``threads``, else ``NUMBA_NUM_THREADS``, else the cores.
A failure of one design raises after the others finished (nothing is half-done silently).
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from typing import Callable, Mapping, Sequence

import numpy as np

from frbenv.model.design import Design

__all__ = ["limit_cycle_batch", "map_designs", "simulate_batch", "steady_batch"]


def _on_threads(fn: Callable, items: list, threads: int | None) -> list:
    """``[fn(item) for item in items]`` on threads, in order; the first failure raised after all finished."""
    from frbenv.infra.threads import batch_thread, blas_limit, in_batch_thread
    from frbenv.linear.batch import default_threads
    from frbenv.model.checks import integer
    n = default_threads() if threads is None else integer(threads, "threads", low=1)
    n = 1 if in_batch_thread() else max(1, min(n, len(items)))

    def marked(item):                   # a batch started inside (screen_batch) runs in this thread alone
        with batch_thread():
            return fn(item)
    with blas_limit(1):
        if n == 1:
            return [marked(item) for item in items]
        with ThreadPoolExecutor(max_workers=n, thread_name_prefix="frb-nonlinear") as ex:
            futures = [ex.submit(marked, item) for item in items]
            errors = [f.exception() for f in futures]
    first = next((e for e in errors if e is not None), None)
    if first is not None:
        raise first
    return [f.result() for f in futures]


def map_designs(fn: Callable[[Design], object], design: Design, values, *, names: Sequence[str] | None = None,
                threads: int | None = None) -> list:
    """``[fn(apply_parameters(design, v)) for v in values]`` on ``threads`` threads, in input order;
    every point is checked before any work."""
    from frbenv.linear.batch import _rows
    from frbenv.model.parameters import apply_parameters
    return _on_threads(fn, [apply_parameters(design, r) for r in _rows(values, names)], threads)


def simulate_batch(design: Design, values: Sequence[Mapping[str, float]] | np.ndarray, start_rpm: float,
                   stop_rpm: float, duration_s: float, *, names=None, threads: int | None = None, **kw) -> list:
    """`frbenv.nonlinear.runup.simulate` of each point (rpm, s; ``kw`` its keyword arguments)."""
    from frbenv.nonlinear.runup import simulate
    return map_designs(lambda d: simulate(d, start_rpm, stop_rpm, duration_s, **kw), design, values, names=names,
                       threads=threads)


def limit_cycle_batch(design: Design, values, speed_rpm: float, *, names=None, threads: int | None = None,
                      **kw) -> list:
    """`frbenv.bifurcation.limit_cycle` of each point at ``speed_rpm`` (rpm)."""
    from frbenv.bifurcation import limit_cycle
    return map_designs(lambda d: limit_cycle(d, speed_rpm, **kw), design, values, names=names, threads=threads)


def steady_batch(design: Design, values, top_rpm: float, *, station: str, names=None, threads: int | None = None,
                 **kw) -> list[dict]:
    """`frbenv.bifurcation.maps.steady_point` of each point, swept to ``top_rpm`` (rpm)."""
    from frbenv.bifurcation.maps import steady_point
    from frbenv.linear.batch import _rows
    from frbenv.model.parameters import apply_parameters
    rows = _rows(values, names)
    for r in rows:
        apply_parameters(design, r)
    return _on_threads(lambda r: steady_point(design, r, top_rpm, station=station, **kw), rows, threads)
