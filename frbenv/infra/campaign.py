"""Resumable campaigns: a batch of evaluations persisted in the store as they finish.

`run_campaign` looks every item up in the `EvaluationStore`
first (by `evaluation_key` of what ``key_fn`` returns), runs only the
missing ones through `run_tasks`, writes each result the moment it
arrives, and returns all results in input order. Killed at any point and started again with
the same arguments, it recomputes nothing that was stored. ``frb map --store``,
``frb optimize --store --resume`` and run-up batches use it.

Usage
-----
>>> from frbenv.infra.campaign import run_campaign
>>> def point(item):                                   # module level: workers import it
...     inner, outer = item
...     return {"min_logdec": min_logdec(design.with_clearances(inner=inner, outer=outer))}
>>> def key(item):                                     # what identifies an evaluation
...     return {"inner": item[0], "outer": item[1]}, "linear", {"speed_rpm": 220_000}
>>> grid = [(i, o) for i in (0.8, 1.0, 1.2) for o in (0.9, 1.1)]
>>> rows = run_campaign("map-220k", grid, point, "evals.sqlite", key_fn=key,
...                     workers=2, method="grid")      # doctest: +SKIP

A sequential optimiser resumes by replaying ``store.records(campaign=name)`` (completion
order) and evaluates new points one by one with ``store.evaluate(..., campaign=name)``.
"""
from __future__ import annotations

import contextlib
import os
import socket
import time
from typing import Any, Callable, Iterable

from frbenv.infra.parallel import TaskError, run_tasks
from frbenv.infra.keys import evaluation_key, roundtrip
from frbenv.infra.records import Outcome
from frbenv.infra.store import EvaluationStore

__all__ = ["run_campaign", "run_row_campaign"]


class _Timed:
    """``fn(item)`` with its wall time, host and pid (picklable if ``fn`` is)."""

    def __init__(self, fn: Callable[[Any], Any]):
        self.__wrapped__ = fn

    def __call__(self, item: Any) -> tuple[Any, float, str, int]:
        start = time.perf_counter()
        out = self.__wrapped__(item)
        return out, time.perf_counter() - start, socket.gethostname(), os.getpid()


def _spec(key_fn: Callable, index: int, item: Any) -> tuple[dict, str, dict]:
    spec = key_fn(item)
    if not (isinstance(spec, tuple) and len(spec) == 3):
        raise TypeError(f"key_fn must return (design: dict, fidelity: str, settings: dict) "
                        f"so the store can record what was evaluated; for item {index} "
                        f"({item!r:.80}) it returned {type(spec).__name__} {spec!r:.80}")
    return spec


@contextlib.contextmanager
def _campaign(name: str, store_path, method: str, settings: dict | None):
    """The store of campaign ``name``, opened here unless given open, with the campaign's lease held
    for the block (released at its end unless the caller already held it)."""
    own = not isinstance(store_path, EvaluationStore)
    store = EvaluationStore(store_path) if own else store_path
    held = store.holds_lease(name)          # a caller running the campaign already holds it
    try:
        store.start_campaign(name, method=method, settings=settings)
        yield store
    finally:
        if not held:
            store.release_campaign(name)
        if own:
            store.close()


def _run_todo(fn, inputs: list, todo: list[int], name: str, what: str, **run_kw) -> None:
    """run_tasks over ``inputs[todo]``; a TaskError names the campaign and the input's index."""
    try:
        run_tasks(_Timed(fn), [inputs[index] for index in todo], **run_kw)
    except TaskError as exc:
        index = todo[exc.index]
        raise TaskError(f"campaign {name!r}, {what} {index} of {len(inputs)}: {exc}", index,
                        exc.item) from exc.__cause__


def run_campaign(name: str, items: Iterable, fn: Callable[[Any], Any],
                 store_path: str | os.PathLike | EvaluationStore, *,
                 key_fn: Callable[[Any], tuple[dict, str, dict]],
                 workers: int | None = None, dask: Any = None, method: str = "",
                 settings: dict | None = None, progress: bool = True, desc: str | None = None,
                 initializer: Callable[[], Any] | None = None, chunksize: int = 1,
                 start_method: str | None = None) -> list:
    """Evaluate ``fn`` over ``items``, skipping what the store holds; resumable.

    Parameters
    ----------
    name : str
        Campaign name; one store file holds many campaigns.
    items : iterable
        Inputs of ``fn``.
    fn : callable
        ``fn(item) -> metrics`` (JSON-able) or an `Outcome`; runs in
        worker processes when ``workers > 1`` or ``dask`` is given (see
        `run_tasks`).
    store_path : str, os.PathLike or EvaluationStore
        The store file (opened and closed here) or an open store.
    key_fn : callable
        ``key_fn(item) -> (design, fidelity, settings)``: what identifies the evaluation.
        The key is `evaluation_key` of that triple, so an item already
        evaluated by any campaign in the file is reused.
    workers, dask, progress, initializer, chunksize, start_method
        As for `run_tasks` (one result is persisted per arrival;
        chunksize > 1 persists a chunk at a time).
    method : str
        How the items were chosen (``"grid"``, ``"bo"``, ...), recorded with the campaign.
    settings : dict or None
        Campaign settings, recorded; resuming with other ``method``/``settings`` under the
        same name raises ValueError. Put into ``name`` or ``settings`` whatever makes two
        campaigns different (the design hash, the grid), so that one name never lists two.
    desc : str or None
        Progress-bar label (default: the campaign name).

    Returns
    -------
    list
        The metrics of each item, in input order, as stored (JSON round trip), whether
        computed now or read back.

    Raises
    ------
    frbenv.infra.parallel.TaskError
        When an evaluation raised; everything that finished before is in the store.
    frbenv.infra.errors.CampaignLeaseError
        When another live run of campaign ``name`` holds its lease (the run holds it from
        start to end: `start_campaign`).
    frbenv.infra.errors.StoreError
        When ``store_path`` is not a usable store.
    """
    items = list(items)
    if not callable(fn) or not callable(key_fn):
        raise TypeError("fn and key_fn must be callable")
    specs = [_spec(key_fn, index, item) for index, item in enumerate(items)]
    keys = [evaluation_key(*spec) for spec in specs]
    with _campaign(name, store_path, method, settings) as store:
        results: list = [None] * len(items)
        positions: dict[str, list[int]] = {}
        for index, key in enumerate(keys):
            positions.setdefault(key, []).append(index)
        stored = store.get_many(keys)
        for key, record in stored.items():
            store.add_to_campaign(name, key, item_index=positions[key][0])
            for index in positions[key]:
                results[index] = record.metrics
        todo = [indices[0] for key, indices in positions.items() if key not in stored]

        def persist(task_index: int, item: Any, timed: tuple) -> None:
            out, cost_s, host, pid = timed
            index = todo[task_index]
            outcome = out if isinstance(out, Outcome) else Outcome(out)
            design, fidelity, eval_settings = specs[index]
            store.put(design, fidelity, eval_settings, outcome.metrics, cost_s=cost_s,
                      timings=outcome.timings, artefacts=outcome.artefacts, campaign=name,
                      item_index=index, host=host, pid=pid)
            metrics = roundtrip(outcome.metrics)
            for position in positions[keys[index]]:
                results[position] = metrics

        label = desc if desc is not None else (
            f"{name} ({len(items) - len(todo)} stored)" if len(todo) < len(items) else name)
        _run_todo(fn, items, todo, name, "item", workers=workers, dask=dask, progress=progress,
                  desc=label, on_result=persist, initializer=initializer, chunksize=chunksize,
                  start_method=start_method)
        return results



def run_row_campaign(name: str, rows: Iterable, fn: Callable[[Any], list],
                     store_path: str | os.PathLike | EvaluationStore, *,
                     keys_fn: Callable[[Any], list], workers: int | None = None, dask: Any = None,
                     method: str = "", settings: dict | None = None, progress: bool = True,
                     desc: str | None = None, initializer: Callable[[], Any] | None = None) -> list[list]:
    """`run_campaign` for tasks that compute several evaluations at once (a map row), each
    stored under its *own* key: ``keys_fn(row)`` gives one ``(design, fidelity, settings)`` per
    point and ``fn(row)`` one metrics object per point, in the same order.

    A row whose points are all stored (by any campaign or entry point) is read back; a row with a
    missing point is computed whole and its missing points stored (stored points keep their
    record: first writer wins, and the stored metrics are returned). Each point's ``cost_s`` is
    the row's wall time over its points. Returns the metrics, one list per row, in input order.
    """
    rows = list(rows)
    if not callable(fn) or not callable(keys_fn):
        raise TypeError("fn and keys_fn must be callable")
    specs = [[_spec(lambda s: s, index, s) for s in keys_fn(row)] for index, row in enumerate(rows)]
    keys = [[evaluation_key(*spec) for spec in row] for row in specs]
    with _campaign(name, store_path, method, settings) as store:
        stored = store.get_many([k for row in keys for k in row])
        results: list = [None] * len(rows)
        todo = []
        for index, row_keys in enumerate(keys):
            if all(k in stored for k in row_keys):
                for k in row_keys:
                    store.add_to_campaign(name, k, item_index=index)
                results[index] = [stored[k].metrics for k in row_keys]
            else:
                todo.append(index)

        def persist(task_index: int, item: Any, timed: tuple) -> None:
            out, cost_s, host, pid = timed
            index = todo[task_index]
            if len(out) != len(keys[index]):
                raise ValueError(f"campaign {name!r}, row {index}: fn gave {len(out)} results for "
                                 f"{len(keys[index])} keys")
            row = []
            for spec, key, metrics in zip(specs[index], keys[index], out):
                if key in stored:
                    store.add_to_campaign(name, key, item_index=index)
                    row.append(stored[key].metrics)
                    continue
                store.put(*spec, metrics, cost_s=cost_s / max(len(out), 1), campaign=name,
                          item_index=index, host=host, pid=pid)
                row.append(roundtrip(metrics))
            results[index] = row

        label = desc if desc is not None else name
        _run_todo(fn, rows, todo, name, "row", workers=workers, dask=dask, progress=progress,
                  desc=label, on_result=persist, initializer=initializer)
        return results
