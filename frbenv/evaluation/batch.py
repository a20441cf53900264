"""N evaluations of one `Objective` in one call: what the
vector environments (frbenv.envs.vector) and the SB3 VecEnv (agents.vecenv) call once per step.

`evaluate_batch` first resolves, for the whole batch, the unit evaluations it can gather:

* ``linear``: the distinct linear points (each design at each of ``speeds``, the top speed for
  the features and power terms, the nominal power reference) through `linear_points`: the
  in-process cache, then one ``get_many`` round trip to the store, then the misses computed by
  `compute_linear_points` (the batched linear screen on threads, frbenv.linear.batch);
* ``surrogate``: one ``surrogate.predict`` call for all distinct rows not cached;
* ``runup`` and ``steady``: the distinct run-ups or steady points (each design and its
  tolerance corners, the requests of the fidelity's strategy, frbenv.evaluation.metrics) through
  `nonlinear_points`: cache, store, then the misses computed on
  threads (the integrators' compiled loops release the GIL: one design per thread, each with its
  own step control), stored by this thread as they finish.

It then runs `Objective.evaluate` per design, which finds its unit evaluations cached, so
rewards, metrics and ``stats`` mean what they mean for single calls (``computed`` counts each
point once; the second look-up of a prefetched point counts as a ``cache_hit``). With
``cache_size=0`` nothing can be kept between the two phases and the batch is a plain loop.
Tolerance-box corners are evaluated in the loop.
"""
from __future__ import annotations

import math
import time
from typing import Any, Mapping, Sequence

import numpy as np

from frbenv.infra.threads import batch_thread, blas_limit, in_batch_thread
from frbenv.evaluation.spaces import CONTEXT_NAMES, nominal_values

__all__ = ["compute_linear_points", "evaluate_batch", "linear_points", "nonlinear_points"]


def _rows(objective, values) -> list[dict]:
    names = objective.space.names
    if isinstance(values, np.ndarray):
        arr = np.asarray(values, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != len(names):
            raise ValueError(f"values must be an (N, {len(names)}) array of {', '.join(names)}, got shape {arr.shape}")
        return [dict(zip(names, map(float, row))) for row in arr]
    rows = [dict(v) for v in values]
    for i, v in enumerate(rows):
        missing = [n for n in names if n not in v]
        if missing:
            raise ValueError(f"values[{i}] lacks design parameter(s) {missing}")
    return rows


def evaluate_batch(objective, values, contexts: Sequence[Mapping[str, float]], *,
                   need_linear: bool = False) -> list[dict]:
    """``[objective.evaluate(values[i], contexts[i], need_linear=...) for i in range(N)]``,
    computed in one batch (module docstring). Inputs are checked before anything is evaluated."""
    rows = _rows(objective, values)
    contexts = [dict(c) for c in contexts]
    if len(contexts) != len(rows):
        raise ValueError(f"got {len(rows)} designs but {len(contexts)} contexts")
    for i, c in enumerate(contexts):
        missing = [n for n in CONTEXT_NAMES if n not in objective.space.names and n not in c]
        if missing:
            raise ValueError(f"contexts[{i}] lacks {missing}")
    if rows and objective.cache("linear").size > 0:
        if objective.fidelity == "linear" or need_linear or objective.uses_power():
            linear_points(objective, _linear_requests(objective, rows, contexts, need_linear))
        if objective.fidelity == "surrogate":
            _predict_all(objective, rows, contexts)
        if objective.fidelity in ("runup", "steady"):
            nonlinear_points(objective, rows, contexts)
    return [objective.evaluate(v, c, need_linear=need_linear) for v, c in zip(rows, contexts)]


def _linear_requests(objective, rows, contexts, need_linear) -> list[tuple[dict, float]]:
    out = []
    for v, c in zip(rows, contexts):
        full = objective.full_values(v, c)
        top = float(c["speed_rpm"])
        if objective.fidelity == "linear":
            out += [(full, f * top) for f in objective.speeds]
        if need_linear or objective.uses_power():
            out.append((full, top))
        if objective.uses_power():
            out.append((objective.full_values(nominal_values(objective.design, objective.space), c), top))
    return out


def _linear_key(objective, full: Mapping[str, float], speed_rpm: float):
    """The in-process cache key of Objective.linear_point."""
    return (tuple(sorted(full.items())), float(speed_rpm), objective.band_hz)


def linear_points(objective, requests: Sequence[tuple[Mapping[str, float], float]]) -> None:
    """Put the linear point metrics of every (full parameter values, speed_rpm) into the
    objective's cache: cached ones are left, stored ones read in one round trip, the rest
    computed by `compute_linear_points` and stored."""
    todo: dict = {}
    for full, speed in requests:
        key = _linear_key(objective, full, speed)
        if key not in todo and objective.cache("linear").get(key) is None:
            todo[key] = (dict(full), float(speed))
    if not todo:
        return
    t0 = time.perf_counter()
    specs = {}
    if objective.store is not None:
        from frbenv.infra.keys import evaluation_key
        from frbenv.linear.system import LinearModel
        from frbenv.model.identity import linear_point_spec
        model = LinearModel(pressure_torque=objective.pressure_torque)     # as Objective.linear_point's key
        for key, (full, speed) in todo.items():
            spec = linear_point_spec(objective.design, full, speed, band_hz=objective.band_hz, model=model)
            specs[key] = (spec, evaluation_key(*spec))
        found = objective.store.get_many(k for _, k in specs.values())
        for key in list(todo):
            rec = found.get(specs[key][1])
            if rec is not None:
                objective.cache("linear").put(key, {**rec.metrics, "cost_s": float(rec.cost_s or 0.0)})
                objective.stats["store_hits"] += 1
                del todo[key]
    if todo:
        results = compute_linear_points(objective, list(todo.values()))
        for key, out in zip(todo, results):
            if objective.store is not None:
                out = objective.store_put(specs[key][0], out)
            objective.cache("linear").put(key, out)
        objective.stats["computed"] += len(todo)
    objective.stats["wall_s"] += time.perf_counter() - t0


def compute_linear_points(objective, points: Sequence[tuple[Mapping[str, float], float]]) -> list[dict]:
    """Linear point metrics (frbenv.linear.evaluate_point, as plain data with ``cost_s``, s) of
    each (full parameter values, speed_rpm), on the objective's rotor: one batched linear screen
    (frbenv.linear.batch.screen_batch, threads from ``NUMBA_NUM_THREADS`` or the cores).
    ``cost_s`` of a point: the batch's wall time over its size (amortised)."""
    from frbenv.evaluation.objective import _point_dict
    from frbenv.linear.batch import screen_batch
    from frbenv.linear.system import LinearModel
    model = None if objective.pressure_torque else LinearModel(pressure_torque=False)
    with blas_limit(objective.blas_threads):
        t0 = time.perf_counter()
        res = screen_batch(objective.design, [dict(p[0]) for p in points], [float(p[1]) for p in points],
                           band_hz=objective.band_hz, model=model)
        cost = (time.perf_counter() - t0) / max(len(points), 1)
    return [{**_point_dict(p), "cost_s": cost} for p in res]


def nonlinear_points(objective, rows, contexts, *, threads: int | None = None) -> None:
    """Put the run-up (fidelity ``runup``) or steady point (``steady``) metrics of every design
    of the batch and its tolerance corners into the objective's cache: cached ones are left, stored
    ones read, the rest computed on ``threads`` threads (default frbenv.linear.batch.default_threads)
    and stored here as each finishes."""
    from concurrent.futures import ThreadPoolExecutor, as_completed

    from frbenv.linear.batch import default_threads
    metric = objective.metric
    cache = objective.cache(metric.cache)
    todo: dict = {}
    for v, c in zip(rows, contexts):
        for p in [v, *objective.corners(v)]:
            key, fn, spec = metric.request(objective, objective.full_values(p, c), c)
            if key not in todo and cache.get(key) is None:
                todo[key] = (fn, spec)
    if not todo:
        return
    t0 = time.perf_counter()
    if objective.store is not None:
        from frbenv.infra.keys import evaluation_key
        found = objective.store.get_many(evaluation_key(*spec) for _, spec in todo.values())
        for key in list(todo):
            rec = found.get(evaluation_key(*todo[key][1]))
            if rec is not None:
                cache.put(key, {**rec.metrics, "cost_s": float(rec.cost_s or 0.0)})
                objective.stats["store_hits"] += 1
                del todo[key]

    def timed(fn):
        t1 = time.perf_counter()
        with batch_thread():            # a linear batch inside runs in this thread alone: no N x N threads
            out = fn()
        out["cost_s"] = time.perf_counter() - t1
        return out
    n = 1 if in_batch_thread() else min(threads or default_threads(), max(len(todo), 1))
    first_error = None
    try:
        with blas_limit(1), ThreadPoolExecutor(n) as ex:      # the one process-wide limit
            futures = {ex.submit(timed, fn): key for key, (fn, _) in todo.items()}
            for f in as_completed(futures):     # every success stored and cached, also when one fails
                key = futures[f]
                try:
                    out = f.result()
                except Exception as exc:        # noqa: BLE001 -- raised below, after the others
                    first_error = first_error or exc
                    continue
                spec = todo[key][1]
                if spec is not None:
                    out = objective.store_put(spec, out)
                cache.put(key, out)
                objective.stats["computed"] += 1
    finally:
        objective.stats["wall_s"] += time.perf_counter() - t0
    if first_error is not None:
        raise first_error


def _predict_all(objective, rows, contexts) -> None:
    """One surrogate.predict call for every distinct input row not in the cache."""
    todo: dict[tuple, None] = {}
    for v, c in zip(rows, contexts):
        full = objective.full_values(v, c)
        key = tuple(float(full[n]) if n in full else float(c[n]) for n in objective.surrogate_inputs)
        if objective.cache("predict").get(key) is None:
            todo[key] = None
    if not todo:
        return
    t0 = time.perf_counter()
    X = np.asarray(list(todo), dtype=float)
    out: Any = objective.surrogate.predict(X, return_std=True)
    try:
        mean, std = out
    except (TypeError, ValueError):
        raise TypeError("surrogate.predict(X, return_std=True) must return (mean, std)") from None
    mean, std = np.ravel(mean).astype(float), np.ravel(std).astype(float)
    if mean.shape != (len(X),) or std.shape != (len(X),):
        raise ValueError(f"surrogate.predict returned {mean.shape}/{std.shape} values for {len(X)} rows")
    cost = (time.perf_counter() - t0) / len(X)
    for key, m, s in zip(todo, mean, std):
        if not (math.isfinite(m) and math.isfinite(s)):
            raise ValueError(f"the surrogate returned a non-finite prediction at "
                             f"{dict(zip(objective.surrogate_inputs, key))}: mean {m!r}, std {s!r}")
        objective.cache("predict").put(key, {"mean": float(m), "std": float(s), "cost_s": cost})
    objective.stats["computed"] += len(todo)
    objective.stats["wall_s"] += time.perf_counter() - t0
