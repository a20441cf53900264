"""The linear tasks' reference: per context, the optimum of the linear screen's min log dec (a grid of
``table_grid`` points per axis, then bounded L-BFGS-B from its three best points) and the random
anchor (the grid's mean value: a uniform random design's expected value), as JSON in
``frbenv/data/tasks`` with the digest of the grid's store keys (the linear point key, which carries
`frbenv.infra.keys.LINEAR_POINT_VERSION`).

The linear metric is deterministic (no measurement uncertainty); the optimum is a local polish, not a
certificate: ``polish_gain`` says how much it improved on the grid's best.
"""
from __future__ import annotations

import itertools
import json
import statistics
import time
from pathlib import Path

import numpy as np

from frbenv.evaluation.tasks.live import grid_axes, live_objective, point_key
from frbenv.evaluation.tasks.specs import TaskSpec
from frbenv.infra.keys import LINEAR_POINT_VERSION

__all__ = ["LINEAR_FORMAT", "linear_reference", "write_linear_reference"]

LINEAR_FORMAT = 1
POLISH_STARTS = 3


def _context_reference(obj, X: np.ndarray, ctx: dict) -> dict:
    from scipy.optimize import minimize
    names = obj.space.names
    res = obj.evaluate_batch(X, [ctx] * len(X))
    v = np.array([r["raw"] for r in res])
    order = np.argsort(-v)
    bounds = list(zip(obj.space.low, obj.space.high))
    best_x, best_v = X[order[0]], float(v[order[0]])
    for start in order[:POLISH_STARTS]:
        r = minimize(lambda x: -obj.evaluate(dict(zip(names, map(float, x))), ctx)["raw"], X[start],
                     method="L-BFGS-B", bounds=bounds)
        if -float(r.fun) > best_v:
            best_x, best_v = np.asarray(r.x, dtype=float), -float(r.fun)
    grid_best = {**dict(zip(names, map(float, X[order[0]]))), "value": float(v[order[0]])}
    return {"context": dict(ctx), "optimum": {**dict(zip(names, map(float, best_x))), "value": best_v},
            "grid_best": grid_best, "polish_gain": best_v - grid_best["value"], "random_mean": float(v.mean()),
            "value_min": float(v.min()), "value_max": float(v.max())}


def linear_reference(spec: TaskSpec) -> dict:
    """The reference of linear task ``spec`` (module docstring), as plain data."""
    import hashlib

    from frbenv.infra.keys import evaluation_key
    from frbenv.infra.store import EvaluationStore
    axes = grid_axes(spec)
    X = np.array(list(itertools.product(*axes)), dtype=float)
    names = [n for n, _, _ in spec.design_space]
    ctxs = spec.all_contexts()
    t0 = time.perf_counter()
    obj = live_objective(spec, "linear")
    rows = [_context_reference(obj, X, c) for c in ctxs]
    wall = time.perf_counter() - t0
    single = live_objective(spec, "linear", cache_size=0)
    times = []
    for x in X[:: max(1, len(X) // 20)][:20]:
        s0 = time.perf_counter()
        single.evaluate(dict(zip(names, map(float, x))), ctxs[0])
        times.append(time.perf_counter() - s0)
    single.close()
    obj.close()
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:      # the keys are built against a store; none is written
        with EvaluationStore(Path(tmp) / "keys.db") as st:
            keyed = live_objective(spec, "linear", store=st)
            keys = [evaluation_key(*point_key(keyed, dict(zip(names, map(float, x))), c)) for c in ctxs for x in X]
            keyed.close()
    for r, split in zip(rows, ["train"] * len(spec.contexts) + ["heldout"] * (len(ctxs) - len(spec.contexts))):
        r["split"] = split
    return {"format": LINEAR_FORMAT, "task": spec.id, "metric": "linear", "linear_point_version": LINEAR_POINT_VERSION,
            "table_key": hashlib.sha256("\n".join(keys).encode()).hexdigest(), "grid": [len(a) for a in axes],
            "design_space": {n: [lo, hi] for n, lo, hi in spec.design_space}, "contexts": rows,
            "measured_cost_s": {"median_single": statistics.median(times), "batch_per_point": wall / len(rows) / len(X)},
            "build_wall_s": round(wall, 1)}


def write_linear_reference(spec: TaskSpec, out_dir: Path, *, code_version: str = "?") -> Path:
    """Compute and write ``<stem>.json`` of linear task ``spec`` into ``out_dir``."""
    ref = linear_reference(spec)
    ref["provenance"] = {"code_version": code_version, "built_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    path = Path(out_dir) / f"{spec.file_stem}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(ref, indent=1, sort_keys=True) + "\n")
    return path
