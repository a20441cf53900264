"""Training arrays of the surrogates: from log-dec maps (`map_training_data`) and from
evaluation-store records (`records_training_data`). Both are also importable from `surrogate.gp`.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ._common import check_names

__all__ = ["map_training_data", "records_training_data"]


def map_training_data(maps, *, nonfinite="raise"):
    """Flatten log-dec maps into training arrays.

    Returns
    -------
    X : ndarray (n, 2) or (n, 3)
        The two map axes (``inner, outer`` by default; a LogDecMap's ``x_name, y_name``) and, with
        several maps, ``speed_rpm`` per map cell.
    y : ndarray (n,)
        ``min_logdec`` of the cell.
    names : tuple of str
    meta : dict
        ``source`` and the speeds.
    """
    if nonfinite not in ("raise", "drop"):
        raise ValueError(f"nonfinite must be 'raise' or 'drop', got {nonfinite!r}")
    many = isinstance(maps, (list, tuple))
    seq = list(maps) if many else [maps]
    if not seq:
        raise ValueError("maps is empty")
    with_speed = len(seq) > 1
    blocks, speeds = [], []
    for i, m in enumerate(seq):
        label = f"maps[{i}]" if many else "map"
        if hasattr(m, "x_name") and hasattr(m, "y_name") and hasattr(m, "x") and hasattr(m, "y"):
            axes = (str(m.x_name), str(m.y_name))   # frbenv.linear.LogDecMap over any two parameters
            inner = np.asarray(m.x, dtype=float).reshape(-1)
            outer = np.asarray(m.y, dtype=float).reshape(-1)
        else:
            for attr in ("inner", "outer"):
                if not hasattr(m, attr):
                    raise TypeError(f"{label} has no attribute {attr!r} (need inner, outer, min_logdec, or "
                                    "x_name, y_name, x, y, min_logdec)")
            axes = ("inner", "outer")
            inner = np.asarray(m.inner, dtype=float).reshape(-1)
            outer = np.asarray(m.outer, dtype=float).reshape(-1)
        if not hasattr(m, "min_logdec"):
            raise TypeError(f"{label} has no attribute 'min_logdec'")
        if i == 0:
            names0 = axes
        elif axes != names0:
            raise ValueError(f"{label} is over {axes}, maps[0] over {names0}: maps must share their axes")
        z = np.asarray(m.min_logdec, dtype=float)
        if z.shape != (inner.size, outer.size):
            raise ValueError(f"{label}.min_logdec has shape {z.shape}, expected (len(inner), len(outer)) = "
                             f"({inner.size}, {outer.size})")
        speed = getattr(m, "speed_rpm", None)
        if with_speed and speed is None:
            raise ValueError(f"{label} has no speed_rpm; several maps need one each (speed is an input)")
        speeds.append(None if speed is None else float(speed))
        gi, go = np.meshgrid(inner, outer, indexing="ij")
        cols = [gi.ravel(), go.ravel()]
        if with_speed:
            cols.append(np.full(gi.size, float(speed)))
        blocks.append((np.column_stack(cols), z.ravel(), label))
    X = np.vstack([b[0] for b in blocks])
    y = np.concatenate([b[1] for b in blocks])
    bad = ~np.isfinite(y) | ~np.all(np.isfinite(X), axis=1)
    if bad.any():
        if nonfinite == "raise":
            raise ValueError(f"{int(bad.sum())} map cell(s) are not finite (failed points?); "
                             "pass nonfinite='drop' to leave them out")
        X, y = X[~bad], y[~bad]
    if with_speed and len(set(speeds)) < 2:
        raise ValueError(f"several maps need at least two distinct speed_rpm values, got {speeds}")
    names = names0 + ("speed_rpm",) if with_speed else names0
    meta = {"source": "logdec_map", "speed_rpm": speeds if with_speed else speeds[0],
            "n_dropped": int(bad.sum())}
    return X, y, names, meta


def records_training_data(records, *, input_names=None):
    """Training arrays from store records.

    Parameters
    ----------
    records : sequence of dict
        ``[{"x": [...] or {name: value}, "y": float}, ...]``.
    input_names : sequence of str, optional
        Column order of X for records with named ``x``.

    Returns
    -------
    X : ndarray (n, d)
    y : ndarray (n,)
    names : tuple of str
    """
    if isinstance(records, (str, bytes)) or not isinstance(records, Sequence) or len(records) == 0:
        raise ValueError("records must be a non-empty sequence of {'x': ..., 'y': ...} dicts")
    rows, ys = [], []
    names = None if input_names is None else tuple(input_names)
    for i, r in enumerate(records):
        if not isinstance(r, Mapping) or "x" not in r or "y" not in r:
            raise TypeError(f"records[{i}] must be a mapping with keys 'x' and 'y', got {r!r}")
        x = r["x"]
        if isinstance(x, Mapping):
            if names is None:
                names = tuple(x)
            try:
                x = [x[n] for n in names]
            except KeyError as exc:
                raise ValueError(f"records[{i}]['x'] lacks input {exc.args[0]!r}") from exc
        try:
            row = np.asarray(x, dtype=float).reshape(-1)
            yi = float(r["y"])
        except (TypeError, ValueError) as exc:
            raise TypeError(f"records[{i}] has non-numeric x or y: {r!r}") from exc
        if rows and row.size != rows[0].size:
            raise ValueError(f"records[{i}]['x'] has {row.size} entries, records[0] has {rows[0].size}")
        if not (np.all(np.isfinite(row)) and np.isfinite(yi)):
            raise ValueError(f"records[{i}] is not finite: x={row.tolist()}, y={yi}")
        rows.append(row)
        ys.append(yi)
    X = np.vstack(rows)
    return X, np.asarray(ys), check_names(names, X.shape[1], "input_names")
