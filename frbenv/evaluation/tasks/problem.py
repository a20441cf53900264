"""A benchmark task as a problem object (HPOBench's ``objective_function(config, fidelity)``,
EngiBench's ``Problem``): `Task`.

    >>> from frbenv.evaluation.tasks import Task
    >>> task = Task("frbenv/SteadyContextual-v0")
    >>> ctx = task.reset(seed=0)                                  # one of the nine training contexts
    >>> ctx
    {'inlet_temperature_c': 120.0, 'speed_rpm': 198000.0, 'unbalance_scale': 0.25}
    >>> r = task.objective([1.2, 1.0], fidelity="tabular", context=ctx)
    >>> round(r["value"], 3), round(r["amplitude_um"], 1), r["feasible"], r["nominal_cost_s"]
    (-0.806, 96.7, True, 2.0)
    >>> round(task.reference(ctx)["value"], 4), round(task.normalised_score(-0.75, ctx), 3)
    (-0.6063, 0.861)

``task.live([1.2, 1.0], context=ctx)`` computes the same design (about 2 s): A = 97.5 ± 0.2 µm,
within the table's 96.7 ± 1.8 µm.

``value`` is always larger-is-better, in the task metric's units: the steady tasks' value is the
environments' steady reward ``−A / amplitude_ref_m`` (A the settled whirl at the compressor nose,
amplitude_ref_m = 2 (c_i + c_o) = 120 µm on the baseline; ``amplitude_um`` gives A itself), the
linear tasks' the minimum log decrement, capped at 10 (frbenv.evaluation.objective). An infeasible
design (a film contact, a numerical stop, a whirl that has not settled) has ``feasible`` False and the
environments' ``contact_penalty`` (−10) as value. ``uncertainty`` is the value's uncertainty (twice
the measurement's standard error live; plus the interpolation's estimate in the tabular fidelity; 0
for the deterministic linear screen). ``cost_s`` is this call's wall time; ``nominal_cost_s`` the
deterministic cost a benchmark charges for the fidelity (for ``tabular``, the live evaluation it
replays: regret against cost reads the same on tabular and live runs).
"""
from __future__ import annotations

import json
import math
import time
from typing import Mapping

import numpy as np

from frbenv.evaluation.spaces import CONTEXT_NAMES
from frbenv.evaluation.tasks.live import live_objective, task_space
from frbenv.evaluation.tasks.specs import TaskSpec, task_spec
from frbenv.evaluation.tasks.table import DATA_DIR, ReferenceTable
from frbenv.model.errors import InputError

__all__ = ["SPLITS", "TabularSurrogate", "Task", "check_pinned"]

SPLITS = ("train", "heldout")


def check_pinned(spec: TaskSpec) -> None:
    """Refuse a task whose pinned metric versions are not the code's: its reference was built with
    another metric, so the task needs a new version and a rebuilt table (frbenv.evaluation.tasks.specs).

    Parameters
    ----------
    spec : TaskSpec

    Raises
    ------
    InputError
        A pinned version that is not the code's (the message names it and the task).
    """
    from frbenv.bifurcation.maps import STEADY_POINT_VERSION
    from frbenv.infra.keys import LINEAR_POINT_VERSION
    now = {"steady_point_version": STEADY_POINT_VERSION, "linear_point_version": LINEAR_POINT_VERSION}
    stale = {k: (v, now[k]) for k, v in spec.pinned.items() if k in now and now[k] != v}
    if stale:
        raise InputError(f"task {spec.id} was built with {', '.join(f'{k} {a}' for k, (a, _) in stale.items())}, the "
                         f"code has {', '.join(f'{b}' for _, b in stale.values())}: the task needs a new version and a "
                         f"rebuilt reference (benchmarks/build_task_tables.py)")


def _same_context(a: Mapping, b: Mapping) -> bool:
    return all(math.isclose(float(a[n]), float(b[n]), rel_tol=1e-12, abs_tol=1e-12) for n in CONTEXT_NAMES)


class Task:
    """A versioned benchmark task (module docstring).

    Parameters
    ----------
    task : str or TaskSpec
        A task id (``"frbenv/Steady2D-v0"``; the ``frbenv/`` prefix may be left out) or its spec.
    store : str, Path or EvaluationStore, optional
        Keeps the live evaluations, and reads the ones maps, ``frb optimize`` and the environments stored.

    Attributes
    ----------
    spec : TaskSpec
        The definition: rotor, metric, fidelities, design space, contexts, pins.
    design_space : Box
        Names, bounds and units of the design parameters (multipliers of nominal values).

    Raises
    ------
    InputError
        An unknown id, or a task whose pinned metric versions or table key are not the code's.

    Examples
    --------
    >>> task = Task("frbenv/Steady2D-v0")
    >>> task.names, task.default_fidelity
    (('inner', 'outer'), 'tabular')
    >>> r = task.objective([0.78, 0.84])                 # the table's optimum cell
    >>> r["feasible"], round(r["amplitude_um"], 1), round(task.normalised_score(r["value"], task.contexts[0]), 3)
    (True, 75.8, 1.0)
    """

    def __init__(self, task, *, store=None):
        spec = task if isinstance(task, TaskSpec) else task_spec(str(task))
        check_pinned(spec)
        self.spec = spec
        self.store = store
        #: the design space (a frbenv.evaluation.spaces.Box: names, low, high, units)
        self.design_space = task_space(spec)
        self._live: dict = {}
        self._table: ReferenceTable | None = None
        self._linear_ref: dict | None = None
        self._rng = np.random.default_rng()
        self._contact_penalty: float | None = None
        self._references: dict = {}

    # ------------------------------------------------------------------ what the task is
    @property
    def id(self) -> str:
        """``frbenv/<Name>-v<N>``."""
        return self.spec.id

    @property
    def names(self) -> tuple[str, ...]:
        """The design parameters, in the order of ``x``."""
        return self.design_space.names

    @property
    def bounds(self) -> np.ndarray:
        """(d, 2) array of each parameter's (low, high)."""
        return np.column_stack([self.design_space.low, self.design_space.high]).astype(float)

    @property
    def contexts(self) -> tuple[dict, ...]:
        """The training contexts ({inlet_temperature_c °C, speed_rpm rpm, unbalance_scale −})."""
        return tuple(dict(c) for c in self.spec.contexts)

    @property
    def heldout_contexts(self) -> tuple[dict, ...]:
        """The fixed held-out contexts (a one-context task's is its one context)."""
        return tuple(dict(c) for c in self.spec.heldout)

    @property
    def context_box(self):
        """The observation's box (frbenv.evaluation.spaces.Box): the contextual tasks' CONTEXT_RANGES, a
        one-context task's context fixed (its observation all 0)."""
        from frbenv.evaluation.spaces import Box
        from frbenv.evaluation.tasks.specs import CONTEXT_RANGES
        if self.spec.contextual:
            lo, hi = zip(*(CONTEXT_RANGES[n] for n in CONTEXT_NAMES))
        else:
            lo = hi = tuple(float(self.spec.contexts[0][n]) for n in CONTEXT_NAMES)
        return Box(CONTEXT_NAMES, tuple(lo), tuple(hi))

    def observation(self, context) -> np.ndarray:
        """The observation of ``context`` as the task's environment gives it: the context on [−1, 1]
        (float32, (3,))."""
        return np.clip(self.context_box.to_unit(self._context(context)), -1.0, 1.0).astype(np.float32)

    def split(self, name: str) -> tuple[dict, ...]:
        """The contexts of split ``name`` ("train" or "heldout")."""
        if name not in SPLITS:
            raise InputError(f"split must be one of {SPLITS}, got {name!r}")
        return self.contexts if name == "train" else self.heldout_contexts

    @property
    def fidelities(self) -> tuple[str, ...]:
        """The fidelities `objective` takes."""
        return tuple(self.spec.fidelities)

    @property
    def default_fidelity(self) -> str:
        """``tabular`` where the task has it, else its metric."""
        return "tabular" if "tabular" in self.spec.fidelities else self.spec.metric

    def nominal_cost_s(self, fidelity: str) -> float:
        """The deterministic cost (s) a benchmark charges for one evaluation at ``fidelity``
        (``tabular``: the steady evaluation it replays)."""
        fidelity = self.resolve_fidelity(fidelity)
        return float(self.spec.nominal_cost_s["steady" if fidelity == "tabular" else fidelity])

    def measured_cost_s(self, fidelity: str) -> float | None:
        """The median measured wall time (s) of one live evaluation at ``fidelity``, from the reference's
        build (the steady table's points when they were computed; the linear screen's single calls);
        None for ``tabular`` (each call reports its own ``cost_s``, microseconds)."""
        fidelity = self.resolve_fidelity(fidelity)
        if fidelity == "tabular":
            return None
        if fidelity == "steady":
            return float(self.table.meta["measured_cost_s"]["median"])
        if self.spec.metric == "linear":
            return float(self.linear_reference["measured_cost_s"]["median_single"])
        return None

    def info(self) -> dict:
        """The task as plain data (id, spaces, contexts, fidelities and costs, reference per context)."""
        out = {"id": self.id, "summary": self.spec.summary, "rotor": self.spec.rotor, "metric": self.spec.metric,
               "design_space": self.design_space.as_dict(), "contexts": list(self.contexts),
               "heldout_contexts": list(self.heldout_contexts),
               "fidelities": {f: {"nominal_cost_s": self.nominal_cost_s(f), "measured_cost_s": self.measured_cost_s(f)}
                              for f in self.fidelities},
               "reference": [self.reference(c) for c in self.spec.all_contexts()]}
        return out

    # ------------------------------------------------------------------ references
    @property
    def table(self) -> ReferenceTable:
        """The shipped reference table of a steady task (frbenv/data/tasks/<stem>.npz)."""
        if self.spec.metric != "steady":
            raise InputError(f"{self.id} is a linear task: its reference is linear_reference, not a table")
        if self._table is None:
            path = DATA_DIR / f"{self.spec.file_stem}.npz"
            if not path.exists():
                raise InputError(f"{self.id}: its reference table {path} is missing (benchmarks/build_task_tables.py)")
            t = ReferenceTable.shared(path)
            self._check_reference(t.meta, path)
            self._table = t
        return self._table

    @property
    def linear_reference(self) -> dict:
        """The shipped reference of a linear task (frbenv/data/tasks/<stem>.json)."""
        if self._linear_ref is None:
            path = DATA_DIR / f"{self.spec.file_stem}.json"
            if self.spec.metric != "linear" or not path.exists():
                raise InputError(f"{self.id}: no linear reference ({path})")
            ref = json.loads(path.read_text())
            self._check_reference(ref, path)
            self._linear_ref = ref
        return self._linear_ref

    def _check_reference(self, meta: Mapping, path) -> None:
        pinned = self.spec.pinned.get("table_key")
        if meta.get("task") not in (self.id, f"frbenv/{self.spec.file_stem}"):
            raise InputError(f"{path}: a reference of {meta.get('task')!r}, not of {self.id}")
        if pinned is not None and meta.get("table_key") != pinned:
            raise InputError(f"{path}: table key {str(meta.get('table_key'))[:12]} is not the one {self.id} pins "
                             f"({pinned[:12]}): the reference changed, the task needs a new version")
        for k in ("steady_point_version", "linear_point_version"):
            if k in meta and k in self.spec.pinned and meta[k] != self.spec.pinned[k]:
                raise InputError(f"{path}: built with {k} {meta[k]}, {self.id} pins {self.spec.pinned[k]}")

    def _context(self, context) -> dict:
        if context is None:
            if len(self.spec.all_contexts()) == 1:
                return dict(self.spec.contexts[0])
            raise InputError(f"{self.id} has {len(self.spec.contexts)} training contexts: give context= (one of "
                             f"task.contexts or task.heldout_contexts, or task.reset(seed)'s)")
        if not isinstance(context, Mapping):
            raise InputError(f"context must be a mapping of {', '.join(CONTEXT_NAMES)}, got {type(context).__name__}")
        missing = [n for n in CONTEXT_NAMES if n not in context]
        if missing:
            raise InputError(f"context lacks {missing}")
        return {n: float(context[n]) for n in CONTEXT_NAMES}

    def _linear_row(self, context: Mapping) -> dict:
        for row in self.linear_reference["contexts"]:
            if _same_context(row["context"], context):
                return row
        raise InputError(f"{self.id}: context {dict(context)} has no reference (the task's contexts and held-out "
                         f"contexts do)")

    def reference(self, context=None) -> dict:
        """The reference optimum at ``context`` (a training or held-out context): ``x`` {name: value},
        ``value`` ± ``uncertainty`` (steady: the grid's best cell, its measurement uncertainty and
        ``ties``, the cells it does not beat beyond both uncertainties; linear: grid + L-BFGS-B,
        uncertainty 0, ``polish_gain``), ``random_value`` (a uniform random design's expected value)."""
        ctx = self._context(context)
        sig = tuple(ctx[n] for n in CONTEXT_NAMES)
        if sig not in self._references:
            self._references[sig] = self._reference(ctx)
        return dict(self._references[sig])

    def _reference(self, ctx: dict) -> dict:
        if self.spec.metric == "linear":
            row = self._linear_row(ctx)
            opt = dict(row["optimum"])
            value = opt.pop("value")
            return {"context": ctx, "x": opt, "value": value, "uncertainty": 0.0, "polish_gain": row["polish_gain"],
                    "random_value": row["random_mean"], "split": row["split"]}
        t = self.table
        k = t.context_index(ctx)
        b = t.best(k)
        ref = t.amplitude_ref_m
        return {"context": ctx, "x": {n: b[n] for n in t.axis_names}, "value": -b["amplitude_um"] * 1e-6 / ref,
                "uncertainty": b["uncertainty_um"] * 1e-6 / ref, "amplitude_um": b["amplitude_um"],
                "amplitude_uncertainty_um": b["uncertainty_um"], "ties": b["ties"],
                "feasible_fraction": b["feasible_fraction"], "random_value": self._random_steady(k),
                "split": t.split[k]}

    def _random_steady(self, k: int) -> float:
        t = self.table
        v = np.where(t.status[k] == 0, -t.amplitude_um[k] * 1e-6 / t.amplitude_ref_m, self._penalty())
        return float(v.mean())

    def _penalty(self) -> float:
        """The value of an infeasible design: the steady settings' contact_penalty."""
        if self._contact_penalty is None:
            from frbenv.evaluation.steady import SteadySettings
            self._contact_penalty = float(SteadySettings.from_any(dict(self.spec.steady)).contact_penalty)
        return self._contact_penalty

    def regret(self, value: float, context=None) -> float:
        """``reference(context)["value"] − value`` (≥ 0 up to the reference's uncertainty)."""
        return float(self.reference(context)["value"] - float(value))

    def normalised_score(self, value: float, context=None) -> float:
        """``(value − random) / (optimum − random)`` at ``context`` (Minari's convention: 0 a uniform
        random design on average, 1 the reference optimum)."""
        r = self.reference(context)
        return float((float(value) - r["random_value"]) / (r["value"] - r["random_value"]))

    # ------------------------------------------------------------------ seeded contexts
    def reset(self, seed: int | None = None, *, split: str = "train") -> dict:
        """One context of ``split``, drawn uniformly with a generator seeded by ``seed`` (None: go on with
        the last one): the same seed, the same context."""
        ctxs = self.split(split)
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
                raise InputError(f"seed must be None or an integer, got {seed!r}")
            self._rng = np.random.default_rng(int(seed))
        return dict(ctxs[int(self._rng.integers(len(ctxs)))])

    # ------------------------------------------------------------------ the objective
    def resolve_fidelity(self, fidelity: str | None) -> str:
        """The fidelity ``fidelity`` names: None the default, "live" the task's metric; anything not of
        the task refused with its fidelities named."""
        if fidelity is None:
            return self.default_fidelity
        if fidelity == "live":
            return self.spec.metric
        if fidelity not in self.spec.fidelities:
            raise InputError(f"fidelity must be one of {', '.join(self.spec.fidelities)} (or 'live': "
                             f"{self.spec.metric}) for {self.id}, got {fidelity!r}")
        return fidelity

    def _objective(self, fidelity: str):
        if fidelity not in self._live:
            self._live[fidelity] = live_objective(self.spec, fidelity, store=self.store)
        return self._live[fidelity]

    def check_x(self, x) -> np.ndarray:
        """``x`` (a sequence in `names` order or a mapping of them, the parameters' units) as a
        (d,) array, refused outside the design space."""
        if isinstance(x, Mapping):
            missing = [n for n in self.names if n not in x]
            if missing:
                raise InputError(f"x lacks design parameter(s) {missing} of {self.id}")
            x = [x[n] for n in self.names]
        try:
            arr = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"x must be {len(self.names)} numbers ({', '.join(self.names)}), got {x!r:.80}") from None
        if arr.shape != (len(self.names),):
            raise InputError(f"x must have shape ({len(self.names)},) ({', '.join(self.names)}), got {arr.shape}")
        for n, v, lo, hi in zip(self.names, arr, self.design_space.low, self.design_space.high):
            if not math.isfinite(v) or not lo - 1e-12 <= v <= hi + 1e-12:
                raise InputError(f"x[{n!r}] = {v!r} is outside {self.id}'s design space [{lo:g}, {hi:g}]")
        return np.clip(arr, self.design_space.low, self.design_space.high)

    def objective(self, x, fidelity: str | None = None, context=None) -> dict:
        """The value of design ``x`` at ``context`` and ``fidelity`` (module docstring).

        Parameters
        ----------
        x : sequence of float
            The design, in `names` order and the design space's units, inside its bounds.
        fidelity : str, optional
            One of `fidelities`, or ``"live"`` (the task's metric computed); default `default_fidelity`.
        context : dict, optional
            ``inlet_temperature_c``, ``speed_rpm``, ``unbalance_scale``; default the first training context.

        Returns
        -------
        dict
            ``value`` (larger is better), ``uncertainty``, ``feasible``, ``cost_s`` (this call's wall
            time), ``nominal_cost_s``, ``fidelity``, ``context``; steady tasks also ``amplitude_um`` and
            ``amplitude_uncertainty_um``.

        Raises
        ------
        InputError
            A design outside the bounds or of the wrong length, an unknown fidelity or context.
        """
        t0 = time.perf_counter()
        fid = self.resolve_fidelity(fidelity)
        xs = self.check_x(x)
        ctx = self._context(context)
        if fid == "tabular":
            a, u, ok = self.table.lookup_one(ctx, float(xs[0]), float(xs[1]))
            ref = self.table.amplitude_ref_m
            out = {"value": -a * 1e-6 / ref if ok else self._penalty(), "uncertainty": u * 1e-6 / ref,
                   "feasible": ok, "amplitude_um": a, "amplitude_uncertainty_um": u}
        else:
            out = self._live_one(xs, ctx, fid)
        out.update(cost_s=time.perf_counter() - t0, nominal_cost_s=self.nominal_cost_s(fid), fidelity=fid,
                   context=ctx)
        return out

    def live(self, x, context=None) -> dict:
        """`objective` at the task's metric computed live: re-scoring a final design is one call."""
        return self.objective(x, self.spec.metric, context)

    def tabular_batch(self, X, context) -> dict:
        """The tabular fidelity at the rows of ``X`` ((N, d)) at one table ``context``, vectorised:
        {value, uncertainty, feasible, amplitude_um, amplitude_uncertainty_um} arrays of N."""
        self.resolve_fidelity("tabular")
        X = np.atleast_2d(np.asarray(X, dtype=float))
        ctx = self._context(context)
        amp, unc, ok = self.table.lookup(ctx, X)
        ref = self.table.amplitude_ref_m
        return {"value": np.where(ok, -amp * 1e-6 / ref, self._penalty()),
                "uncertainty": np.where(ok, unc * 1e-6 / ref, np.nan), "feasible": ok, "amplitude_um": amp,
                "amplitude_uncertainty_um": unc}

    def _live_one(self, x: np.ndarray, ctx: dict, fidelity: str) -> dict:
        obj = self._objective(fidelity)
        ev = obj.evaluate(dict(zip(self.names, map(float, x))), ctx)
        if fidelity == "linear":
            return {"value": ev["raw"], "uncertainty": 0.0, "feasible": True}
        from frbenv.evaluation.steady import steady_amplitude
        got = steady_amplitude(ev["metrics"]["steady"], obj.steady.over)
        if got is None:
            return {"value": ev["raw"], "uncertainty": math.nan, "feasible": False, "amplitude_um": math.nan,
                    "amplitude_uncertainty_um": math.nan}
        a, u = got
        return {"value": ev["raw"], "uncertainty": u * 1e-6 / obj.amplitude_ref_m, "feasible": True,
                "amplitude_um": a, "amplitude_uncertainty_um": u}

    def close(self) -> None:
        """Close the live objectives (and the store they opened)."""
        for obj in self._live.values():
            obj.close()
        self._live.clear()

    def __repr__(self) -> str:
        return f"Task({self.id!r})"


class TabularSurrogate:
    """A steady task's tabular fidelity in the surrogate interface of the objective
    (``predict(X, return_std=True)``; frbenv.evaluation.objective's ``surrogate`` fidelity), so the
    environments run on the table: X rows of ``input_names_`` (the design parameters, then the three
    context variables, each row's context one of the table's); the mean is the task's value (the
    contact penalty where infeasible), the std its uncertainty (0 where infeasible).

    Parameters
    ----------
    task : Task
        A steady task with a table.
    """

    def __init__(self, task: Task):
        if "tabular" not in task.fidelities:
            raise InputError(f"{task.id} has no tabular fidelity")
        self.task = task
        self.input_names_ = tuple(task.names) + CONTEXT_NAMES
        self.n_features_in_ = len(self.input_names_)

    def predict(self, X, return_std: bool = False):
        """Means (and with ``return_std`` stds) of the rows of ``X`` (N, d + 3)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        d = len(self.task.names)
        mean, std = np.empty(len(X)), np.empty(len(X))
        ctx_rows: dict = {}
        for i, row in enumerate(X):
            ctx_rows.setdefault(tuple(row[d:]), []).append(i)
        for sig, rows in ctx_rows.items():
            b = self.task.tabular_batch(X[rows, :d], dict(zip(CONTEXT_NAMES, sig)))
            mean[rows] = b["value"]
            std[rows] = np.where(b["feasible"], b["uncertainty"], 0.0)
        return (mean, std) if return_std else mean
