"""Build the benchmark tasks' reference tables (frbenv/data/tasks) from the evaluation store.

For each steady task (frbenv.evaluation.tasks): the task's metric, by the task's own Objective, at
every point of its reference grid (``table_grid`` per axis over the design space) at every context
(training, then held-out). Each point is looked up by its store key, the steady point's one key
(frbenv.model.identity.steady_point_spec, shared with nonlinear maps and ``frb optimize``), first in
the ``--read-store`` files (read only: e.g. benchmarks/premise.db, whose 41 x 41 maps of the three
rotors are exactly the 2-D tasks' grids), then in ``--store``; the missing ones are computed in a
campaign of ``--store`` (frbenv.infra.campaign.run_campaign): each result persisted as it arrives,
so a killed build resumes where it stopped. Then the table is written (data-only NPZ, its store
keys and provenance inside; frbenv.evaluation.tasks.table).

For each linear task: the per-context reference (grid of ``table_grid`` per axis, then L-BFGS-B from
the three best grid points) and the random anchor (the grid's mean), written as JSON.

    python benchmarks/build_task_tables.py [--tasks all|ID,ID] [--store benchmarks/tasks.db]
        [--read-store benchmarks/premise.db] [--workers 1] [--fill-only] [--out frbenv/data/tasks]
"""
from __future__ import annotations

import argparse
import itertools
import os
import subprocess
import sys
import time
from pathlib import Path


ROOT = Path(__file__).resolve().parent


class PointFn:
    """The task metric's unit evaluation of one grid item ``(context index, x_0, x_1, ...)``, computed
    by the task's live Objective (module level and picklable: worker processes run it)."""

    def __init__(self, task_id: str):
        self.task_id = task_id
        self._obj = None

    def __getstate__(self):
        return {"task_id": self.task_id, "_obj": None}

    def __call__(self, item):
        from frbenv.evaluation.tasks.live import live_objective
        from frbenv.evaluation.tasks.specs import task_spec
        spec = task_spec(self.task_id)
        if self._obj is None:
            self._obj = live_objective(spec, cache_size=0)
        ctx = spec.all_contexts()[item[0]]
        values = dict(zip([n for n, _, _ in spec.design_space], item[1:]))
        full = self._obj.full_values(values, ctx)
        _, compute, _ = self._obj.steady_request(full, float(ctx["speed_rpm"]), self._obj.steady.scale(ctx))
        return compute()


def _items(spec) -> list[tuple]:
    from frbenv.evaluation.tasks.live import grid_axes
    axes = grid_axes(spec)
    return [(k, *map(float, x)) for k in range(len(spec.all_contexts())) for x in itertools.product(*axes)]


def task_keys(spec) -> tuple[list, list, list]:
    """(grid items, their store key triples, their keys) of a steady task, in the table's order."""
    import tempfile

    from frbenv.evaluation.tasks.live import live_objective, point_key
    from frbenv.infra.keys import evaluation_key
    from frbenv.infra.store import EvaluationStore
    items = _items(spec)
    names = [n for n, _, _ in spec.design_space]
    ctxs = spec.all_contexts()
    with tempfile.TemporaryDirectory() as tmp, EvaluationStore(Path(tmp) / "keys.db") as store:
        obj = live_objective(spec, store=store)          # the keys are built against a store; none is written
        specs = [point_key(obj, dict(zip(names, it[1:])), ctxs[it[0]]) for it in items]
        obj.close()
    return items, specs, [evaluation_key(*s) for s in specs]


def fill_steady(spec, store_path, read_stores, workers) -> dict:
    """Every grid point's metrics record of a steady task, computing the missing ones in a campaign."""
    from frbenv.infra.campaign import run_campaign
    from frbenv.infra.store import EvaluationStore
    items, specs, keys = task_keys(spec)
    digest = _digest(keys)
    found, sources = {}, {}
    for path in read_stores:
        with EvaluationStore(path) as st:
            got = st.get_many([k for k in keys if k not in found])
        found.update(got)
        sources[os.path.basename(str(path))] = len(got)
    spec_of = dict(zip(items, specs))       # key_fn runs in this process
    todo = [it for it, k in zip(items, keys) if k not in found]
    campaign = f"task-table-{spec.file_stem}-{digest[:8]}"
    t0 = time.perf_counter()
    print(f"{spec.id}: {len(items)} points, {len(items) - len(todo)} in the read stores, {len(todo)} from "
          f"campaign {campaign!r} of {store_path}", flush=True)
    if todo:
        run_campaign(campaign, todo, PointFn(spec.id), store_path,
                     key_fn=spec_of.__getitem__,
                     workers=workers, method="grid",
                     settings={"task": spec.id, "points": len(items), "table_key": digest}, progress=True)
    with EvaluationStore(store_path) as st:
        got = st.get_many([k for k in keys if k not in found])
    sources[os.path.basename(str(store_path))] = len(got)
    found.update(got)
    missing = [k for k in keys if k not in found]
    if missing:
        raise RuntimeError(f"{spec.id}: {len(missing)} points still missing after the campaign")
    return {"keys": keys, "records": [found[k] for k in keys], "table_key": digest, "campaign": campaign,
            "sources": sources, "wall_s": time.perf_counter() - t0, "computed": len(todo)}


def _digest(keys) -> str:
    import hashlib
    return hashlib.sha256("\n".join(keys).encode()).hexdigest()


def git_rev() -> str:
    """The source tree's commit (with ``-dirty`` when it has uncommitted changes)."""
    try:
        rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True,
                             cwd=ROOT, timeout=5).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "frbenv"],
                               capture_output=True, text=True, cwd=ROOT, timeout=10).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "?"


def main() -> None:
    from frbenv.evaluation.tasks.specs import TASKS, task_spec
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", default="all", help="comma-separated task ids (default: every task)")
    ap.add_argument("--store", default=str(ROOT / "tasks.db"), help="the store the missing points are computed into")
    ap.add_argument("--read-store", action="append", default=None,
                    help="stores read first, never written (default benchmarks/premise.db if it exists)")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--fill-only", action="store_true", help="fill the store, write no table")
    ap.add_argument("--out", default=str(ROOT.parent / "frbenv" / "data" / "tasks"))
    a = ap.parse_args()
    if a.workers < 1:
        ap.error(f"--workers must be >= 1, got {a.workers}")
    ids = list(TASKS) if a.tasks == "all" else [task_spec(t).id for t in a.tasks.split(",")]
    reads = a.read_store if a.read_store is not None else (
        [str(ROOT / "premise.db")] if (ROOT / "premise.db").exists() else [])
    done_stems = set()
    for tid in ids:
        spec = task_spec(tid)
        if spec.file_stem in done_stems:
            continue
        done_stems.add(spec.file_stem)
        if spec.metric == "steady":
            filled = fill_steady(spec, a.store, reads, a.workers)
            if not a.fill_only:
                from frbenv.evaluation.tasks.table import write_steady_table
                path = write_steady_table(spec, filled, Path(a.out), code_version=git_rev())
                print(f"{spec.id}: wrote {path} ({path.stat().st_size / 1e3:.0f} kB)", flush=True)
        elif not a.fill_only:
            from frbenv.evaluation.tasks.linear_ref import write_linear_reference
            path = write_linear_reference(spec, Path(a.out), code_version=git_rev())
            print(f"{spec.id}: wrote {path}", flush=True)


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT.parent))
    main()
