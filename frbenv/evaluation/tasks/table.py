"""The steady tasks' reference tables: data-only NPZ files in ``frbenv/data/tasks`` (no pickles: read
with ``allow_pickle=False``), and their bilinear interpolation, the ``tabular`` fidelity.

A table holds, at every point of the task's reference grid and every context (training, then
held-out), the steady metric's outcome as the store has it (frbenv.bifurcation.maps.steady_point,
read through `frbenv.bifurcation.maps.steady_amplitude`, the one definition of the value):

=================== ============== ===================================================================
array               shape          meaning
=================== ============== ===================================================================
``axis_0``, ...     (n,)           the grid's axes, in the design space's units (``axis_names``)
``contexts``        (K, 3)         the contexts (``context_names``), ``split`` "train"/"heldout"
``amplitude_um``    (K, n, n)      the settled whirl's orbit size A at the station, µm (NaN: infeasible)
``uncertainty_um``  (K, n, n)      its uncertainty (twice the standard error of the measurement), µm
``status``          (K, n, n)      0 feasible, 1 film contact, 2 numerical stop, 3 not settled
``cost_s``          (K, n, n)      wall time of the point when it was computed (the store's record)
``max_eccentricity``, ``first_hopf_rpm`` (K, n, n)  as steady_point reports them
``keys``            (K, n, n)      each point's store key (frbenv.infra.keys.evaluation_key)
``meta_json``       ()             task id, table key (sha256 of the keys in order), metric versions,
                                   settings, amplitude reference, provenance (stores, campaign, code)
=================== ============== ===================================================================

Interpolation (`ReferenceTable.lookup`): a point is feasible when its nearest grid node is; its A
is the bilinear interpolation of the feasible corners of its cell (weights renormalised), and its
uncertainty the corners' measurement uncertainty (the same weights) plus an estimate of the
interpolation error, `INTERPOLATION_FACTOR` × ``(fx (1 − fx) |Δ²x| + fy (1 − fy) |Δ²y|) / 2``
with Δ² the largest second difference along each axis at the cell's corners (``/ 2``: the bilinear
error of a quadratic; zero at the nodes, where the table is the measurement).
"""
from __future__ import annotations

import json
import math
import os
import tempfile
import time
from pathlib import Path
from typing import Mapping

import numpy as np

from frbenv.bifurcation.maps import STEADY_POINT_VERSION, steady_amplitude
from frbenv.evaluation.spaces import CONTEXT_NAMES
from frbenv.evaluation.tasks.live import grid_axes, live_objective
from frbenv.evaluation.tasks.specs import TaskSpec
from frbenv.model.errors import InputError

__all__ = ["DATA_DIR", "INTERPOLATION_FACTOR", "TABLE_FORMAT", "ReferenceTable", "status_of", "write_steady_table"]

#: where the tables ship (package data)
DATA_DIR = Path(__file__).resolve().parent.parent.parent / "data" / "tasks"
#: layout version of the table files
TABLE_FORMAT = 1
#: the bilinear error of a quadratic times this: the whirl's landscape is rougher than its second
#: differences at the nodes say (a branch can change between two nodes). Calibrated on the three 41 x 41
#: tables, each node not on the 21 x 21 sub-grid predicted from it (1240 nodes each): with 1, 88-91 % of
#: them agree within the tabular uncertainty plus their own; with 3, 96.6-96.9 % (benchmarks/bench_tabular.py)
INTERPOLATION_FACTOR = 3.0
_SHARED: dict = {}
STATUS = ("feasible", "contact", "numerical stop", "not settled")


def status_of(metrics, over: str = "top") -> int:
    """The table status code of one steady point's metrics (`STATUS`)."""
    if steady_amplitude(metrics, over) is not None:
        return 0
    if math.isfinite(float(metrics.get("contact_rpm", math.nan))):
        return 1
    return 2 if metrics.get("failed") else 3


def _atomic_savez(path: Path, arrays: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.part")
    os.close(fd)
    try:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)
        os.chmod(tmp, 0o644)             # package data: readable by all, as a checkout's files
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


def write_steady_table(spec: TaskSpec, filled: dict, out_dir: Path, *, code_version: str = "?") -> Path:
    """Write the table of steady task ``spec`` from ``filled`` (benchmarks/build_task_tables.py: the
    grid's store ``keys`` and ``records`` in the grid's order, ``table_key``, provenance)."""
    axes = grid_axes(spec)
    ctxs = spec.all_contexts()
    shape = (len(ctxs), *(len(a) for a in axes))
    obj = live_objective(spec)
    s = obj.steady
    amp, unc, cost, ecc, hopf = (np.full(shape, np.nan) for _ in range(5))
    status = np.zeros(shape, dtype=np.int8)
    recs = filled["records"]
    if len(recs) != int(np.prod(shape)):
        raise ValueError(f"{spec.id}: {len(recs)} records for a table of {int(np.prod(shape))} points")
    for flat, rec in enumerate(recs):
        idx = np.unravel_index(flat, shape)
        m = rec.metrics
        got = steady_amplitude(m, s.over)
        status[idx] = status_of(m, s.over)
        if got is not None:
            amp[idx], unc[idx] = got
        cost[idx] = float(rec.cost_s) if rec.cost_s is not None else np.nan
        ecc[idx] = float(m.get("max_eccentricity", np.nan))
        hopf[idx] = float(m.get("first_hopf_rpm", np.nan))
    meta = {"format": TABLE_FORMAT, "task": spec.id, "table_key": filled["table_key"],
            "steady_point_version": STEADY_POINT_VERSION, "metric": "steady", "steady_settings": s.as_dict(),
            "amplitude_ref_m": obj.amplitude_ref_m, "design": obj.design.name, "design_hash": obj.design.hash,
            "station": s.station, "grid": [len(a) for a in axes],
            "provenance": {"sources": filled["sources"], "campaign": filled["campaign"],
                           "computed_in_build": filled["computed"], "build_wall_s": round(filled["wall_s"], 1),
                           "code_version": code_version,
                           "built_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
            "measured_cost_s": {"median": float(np.nanmedian(cost)), "mean": float(np.nanmean(cost))}}
    obj.close()
    arrays = {f"axis_{i}": a for i, a in enumerate(axes)}
    arrays.update(axis_names=np.array([n for n, _, _ in spec.design_space]),
                  contexts=np.array([[c[n] for n in CONTEXT_NAMES] for c in ctxs], dtype=float),
                  context_names=np.array(CONTEXT_NAMES),
                  split=np.array(["train"] * len(spec.contexts) + ["heldout"] * (len(ctxs) - len(spec.contexts))),
                  amplitude_um=amp, uncertainty_um=unc, status=status, cost_s=cost, max_eccentricity=ecc,
                  first_hopf_rpm=hopf, keys=np.array(filled["keys"], dtype="S64").reshape(shape),
                  meta_json=np.array(json.dumps(meta, sort_keys=True)))
    path = Path(out_dir) / f"{spec.file_stem}.npz"
    _atomic_savez(path, arrays)
    return path


class ReferenceTable:
    """A steady task's reference table (module docstring), loaded without pickles.

    Parameters
    ----------
    arrays : dict
        The NPZ file's arrays (read with ``allow_pickle=False``).
    path : str
        Where they came from, for messages.

    Attributes
    ----------
    axes : tuple of ndarray
        The grid's two design axes (the design space's units).
    amplitude_um, uncertainty_um : ndarray (contexts, n, n)
        The settled whirl A (µm, peak to peak) at each node and its uncertainty.
    status : ndarray (contexts, n, n)
        0 where feasible.
    amplitude_ref_m : float
        The value's reference amplitude 2 (c_i + c_o) (m).
    keys : ndarray
        Every node's store key; ``table_key`` their sha256.
    meta : dict
        Settings, metric versions and provenance.

    Raises
    ------
    InputError
        Another table format, or arrays that do not fit together.
    """

    def __init__(self, arrays: dict, path: str = ""):
        self.path = str(path)
        self.meta = json.loads(str(arrays["meta_json"]))
        if self.meta.get("format") != TABLE_FORMAT:
            raise InputError(f"{self.path}: table format {self.meta.get('format')!r}, this code reads {TABLE_FORMAT}")
        names = [str(n) for n in arrays["axis_names"]]
        self.axis_names = tuple(names)
        self.axes = tuple(np.asarray(arrays[f"axis_{i}"], dtype=float) for i in range(len(names)))
        if len(self.axes) != 2:
            raise InputError(f"{self.path}: the tabular fidelity interpolates 2-D tables, got {len(self.axes)} axes")
        cn = [str(n) for n in arrays["context_names"]]
        self.contexts = tuple({n: float(v) for n, v in zip(cn, row)} for row in np.asarray(arrays["contexts"]))
        self.split = tuple(str(s) for s in arrays["split"])
        self.amplitude_um = np.asarray(arrays["amplitude_um"], dtype=float)
        self.uncertainty_um = np.asarray(arrays["uncertainty_um"], dtype=float)
        self.status = np.asarray(arrays["status"], dtype=np.int8)
        self.cost_s = np.asarray(arrays["cost_s"], dtype=float)
        self.max_eccentricity = np.asarray(arrays["max_eccentricity"], dtype=float)
        self.first_hopf_rpm = np.asarray(arrays["first_hopf_rpm"], dtype=float)
        self.keys = np.asarray(arrays["keys"])
        self.amplitude_ref_m = float(self.meta["amplitude_ref_m"])
        self._prepare()

    @classmethod
    def load(cls, path) -> "ReferenceTable":
        """Read a table file (``np.load(..., allow_pickle=False)``)."""
        from frbenv.model.files import open_npz
        with open_npz(path) as z:
            return cls({k: z[k] for k in z.files}, path)

    @classmethod
    def shared(cls, path) -> "ReferenceTable":
        """`load`, once per process and file version (the environments of a vector env share it;
        treat it as read-only)."""
        p = Path(path)
        st = p.stat()
        sig = (str(p.resolve()), st.st_mtime_ns, st.st_size)
        if sig not in _SHARED:
            _SHARED[sig] = cls.load(p)
        return _SHARED[sig]

    @property
    def table_key(self) -> str:
        """The sha256 of the table's store keys in order (what the task pins)."""
        return str(self.meta["table_key"])

    def context_index(self, context) -> int:
        """The index of ``context`` (a mapping equal to one of `contexts`, or an index)."""
        if isinstance(context, Mapping):
            sig = tuple(context.get(n) for n in CONTEXT_NAMES)
            hit = self._index_of.get(sig)
            if hit is None:
                hit = self._index_of[sig] = self._find_context(context)
            return hit
        if isinstance(context, (int, np.integer)) and not isinstance(context, bool):
            if not 0 <= int(context) < len(self.contexts):
                raise InputError(f"context index must be in 0..{len(self.contexts) - 1}, got {context!r}")
            return int(context)
        raise InputError(f"context must be a mapping of {', '.join(CONTEXT_NAMES)} or an index, got {context!r:.80}")

    def _find_context(self, context: Mapping) -> int:
        want = {n: float(context[n]) for n in CONTEXT_NAMES if n in context}
        for k, c in enumerate(self.contexts):
            if all(math.isclose(c[n], want.get(n, math.nan), rel_tol=1e-12, abs_tol=1e-12) for n in c):
                return k
        raise InputError(f"context {dict(context)} is not one of the table's contexts; the tabular fidelity "
                         f"answers at those only (the live fidelity at any context)")

    # ------------------------------------------------------------------ interpolation
    def _prepare(self) -> None:
        a = self.amplitude_um
        self._lo0, self._lo1 = float(self.axes[0][0]), float(self.axes[1][0])
        self._h0, self._h1 = float(self.axes[0][1] - self.axes[0][0]), float(self.axes[1][1] - self.axes[1][0])
        self._n0, self._n1 = len(self.axes[0]), len(self.axes[1])
        self._lo = np.array([ax[0] for ax in self.axes])
        self._h = np.array([ax[1] - ax[0] for ax in self.axes])
        self._n = np.array([len(ax) for ax in self.axes])
        # the largest |second difference| at each node along each axis (edge nodes: their neighbour's)
        self._d2 = []
        for axis in (1, 2):
            d2 = np.abs(np.diff(a, n=2, axis=axis))           # at the interior nodes
            pad = [(0, 0)] * 3
            pad[axis] = (1, 1)
            d2 = np.pad(d2, pad, mode="edge")
            self._d2.append(np.where(np.isfinite(d2), d2, 0.0))
        # plain lists for the one-point path (no NumPy call per lookup)
        ok = self.status == 0
        self._lists = (np.where(ok, a, math.nan).tolist(),
                       np.where(ok & np.isfinite(self.uncertainty_um), self.uncertainty_um, 0.0).tolist(),
                       ok.tolist(), self._d2[0].tolist(), self._d2[1].tolist())
        self._index_of: dict = {}

    def lookup(self, context, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A µm, its uncertainty µm, feasible) at the points ``x`` ((N, 2) or (2,), design-space units,
        inside the axes' range) of table context ``context`` (module docstring)."""
        k = self.context_index(context)
        X = np.atleast_2d(np.asarray(x, dtype=float))
        if X.ndim != 2 or X.shape[1] != 2:
            raise InputError(f"x must be (N, 2) or (2,) of {', '.join(self.axis_names)}, got shape {np.shape(x)}")
        t = (X - self._lo) / self._h
        if not np.all(np.isfinite(t)) or np.any(t < -1e-9) or np.any(t > self._n - 1 + 1e-9):
            raise InputError(f"x is outside the table's range ({self._range_text()}): {X.tolist()!r:.200}")
        t = np.clip(t, 0.0, self._n - 1)
        i = np.minimum(np.floor(t).astype(int), self._n - 2)
        f = t - i
        i0, i1 = i[:, 0], i[:, 1]
        fx, fy = f[:, 0], f[:, 1]
        A, U = self.amplitude_um[k], self.uncertainty_um[k]
        corners = ((i0, i1, (1 - fx) * (1 - fy)), (i0 + 1, i1, fx * (1 - fy)), (i0, i1 + 1, (1 - fx) * fy),
                   (i0 + 1, i1 + 1, fx * fy))
        num = np.zeros(len(X))
        unum = np.zeros(len(X))
        wsum = np.zeros(len(X))
        dx = np.zeros(len(X))
        dy = np.zeros(len(X))
        for a, b, w in corners:
            ok = self.status[k, a, b] == 0
            w = np.where(ok, w, 0.0)
            num += w * np.where(ok, A[a, b], 0.0)
            unum += w * np.where(ok & np.isfinite(U[a, b]), U[a, b], 0.0)
            wsum += w
            dx = np.maximum(dx, np.where(ok, self._d2[0][k, a, b], 0.0))
            dy = np.maximum(dy, np.where(ok, self._d2[1][k, a, b], 0.0))
        near = np.rint(t).astype(int)
        feasible = (self.status[k, near[:, 0], near[:, 1]] == 0) & (wsum > 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            amp = np.where(feasible, num / wsum, np.nan)
            interp = 0.5 * INTERPOLATION_FACTOR * (fx * (1 - fx) * dx + fy * (1 - fy) * dy)
            unc = np.where(feasible, unum / wsum + interp, np.nan)
        return amp, unc, feasible

    def lookup_one(self, context, x0: float, x1: float) -> tuple[float, float, bool]:
        """`lookup` of one point (A µm, uncertainty µm, feasible), in plain Python: a few
        microseconds."""
        k = self.context_index(context)
        t0, t1 = (x0 - self._lo0) / self._h0, (x1 - self._lo1) / self._h1
        n0, n1 = self._n0, self._n1
        if not (-1e-9 <= t0 <= n0 - 1 + 1e-9 and -1e-9 <= t1 <= n1 - 1 + 1e-9):
            raise InputError(f"x is outside the table's range ({self._range_text()}): {[x0, x1]!r}")
        t0, t1 = min(max(t0, 0.0), n0 - 1.0), min(max(t1, 0.0), n1 - 1.0)
        i, j = min(int(t0), n0 - 2), min(int(t1), n1 - 2)
        fx, fy = t0 - i, t1 - j
        A, U, OK, DX, DY = (m[k] for m in self._lists)
        if not OK[int(round(t0))][int(round(t1))]:
            return math.nan, math.nan, False
        num = unum = wsum = dx = dy = 0.0
        for a, b, w in ((i, j, (1 - fx) * (1 - fy)), (i + 1, j, fx * (1 - fy)), (i, j + 1, (1 - fx) * fy),
                        (i + 1, j + 1, fx * fy)):
            if OK[a][b]:
                num += w * A[a][b]
                unum += w * U[a][b]
                wsum += w
                dx = max(dx, DX[a][b])
                dy = max(dy, DY[a][b])
        if wsum <= 0:
            return math.nan, math.nan, False
        interp = 0.5 * INTERPOLATION_FACTOR * (fx * (1 - fx) * dx + fy * (1 - fy) * dy)
        return num / wsum, unum / wsum + interp, True

    def _range_text(self) -> str:
        return ", ".join(f"{n} {ax[0]:g}..{ax[-1]:g}" for n, ax in zip(self.axis_names, self.axes))

    # ------------------------------------------------------------------ reference values
    def best(self, context) -> dict:
        """The grid's best feasible point at ``context``: {names..., amplitude_um, uncertainty_um,
        ties (cells the best does not beat beyond both uncertainties), feasible_fraction}."""
        k = self.context_index(context)
        A = np.where(self.status[k] == 0, self.amplitude_um[k], np.inf)
        if not np.isfinite(A).any():
            raise InputError(f"{self.path}: no feasible point at context {self.contexts[k]}")
        i, j = np.unravel_index(int(np.argmin(A)), A.shape)
        U = np.where(np.isfinite(self.uncertainty_um[k]), self.uncertainty_um[k], 0.0)
        ties = int(np.sum(np.isfinite(A) & (A <= A[i, j] + U[i, j] + U))) - 1
        return {self.axis_names[0]: float(self.axes[0][i]), self.axis_names[1]: float(self.axes[1][j]),
                "amplitude_um": float(A[i, j]), "uncertainty_um": float(U[i, j]), "ties": ties,
                "feasible_fraction": float(np.mean(self.status[k] == 0))}
