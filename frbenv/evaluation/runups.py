"""Batches of nonlinear run-ups over clearance points: local worker processes or Dask, persisted.

`run_runups` evaluates `frbenv.nonlinear.runup.simulate` at each ``(inner, outer)`` clearance
multiplier pair, writes each run's NPZ into ``out_dir`` and its summary metrics into the evaluation
store the moment it finishes (`frbenv.infra.campaign.run_campaign`), so a batch killed half-way
resumes without recomputing what finished. The same call runs in this process, on ``workers``
local processes or on a Dask cluster (``dask="local"`` or a scheduler address)::

    >>> from frbenv.evaluation.runups import RunUpSettings, run_runups
    >>> rows = run_runups(design, [(1.0, 1.0), (1.2, 0.9)], RunUpSettings(duration_s=2.0),
    ...                   out_dir="runs", store="runs/evaluations.db", workers=2)   # doctest: +SKIP
    >>> rows[0]["top_speed_pp_um"], rows[0]["npz"]                                # doctest: +SKIP

With Dask the NPZ files are written by the workers: ``out_dir`` must be a path they all see
(a shared file system on a cluster).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frbenv.model.design import Design

__all__ = ["RunUpSettings", "RunUpTask", "run_runups", "runup_metrics"]

#: Part of every stored run-up's key: bump it when `runup_metrics` changes.
METRICS_VERSION = 2


@dataclass(frozen=True)
class RunUpSettings:
    """Run-up settings of a batch (rpm, s; ``stop_rpm`` None = the design's max_speed_rpm)."""

    start_rpm: float = 10_000.0
    stop_rpm: float | None = None
    duration_s: float = 2.0
    unbalance_scale: float = 0.25
    rtol: float = 1e-6
    station: str = "compressor_nose"
    top_band: float = 0.9        # "top speed" = speeds ≥ top_band × stop_rpm

    def __post_init__(self):
        for name in ("start_rpm", "duration_s", "unbalance_scale", "rtol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not 0 < self.top_band < 1:
            raise ValueError(f"top_band must be in (0, 1), got {self.top_band!r}")


def runup_metrics(run, stop_rpm: float, *, station: str = "compressor_nose", top_band: float = 0.9) -> dict:
    """Summary of one run-up: peak-to-peak displacement at top speed and overall (µm, compressor
    nose, x), the first speed at which it reaches half its maximum (rpm: where the large whirl
    sets in), peak eccentricity of every film, contact (None or where), wall time (s).

    A run that touched (contact) has ``top_speed_pp_um = inf``: it never reached top speed intact.
    """
    from frbenv.signal.envelope import displacement_envelope
    env = displacement_envelope(run.t_s, run.speed_rpm, run.displacement(station, "x"), n_bins=60)
    top = env.speed_rpm >= top_band * stop_rpm
    amp = float(np.mean(env.peak_to_peak_um[top])) if run.contact is None and np.any(top) else math.inf
    pp = env.peak_to_peak_um
    onset = float(env.speed_rpm[np.argmax(pp >= 0.5 * pp.max())])
    return {"top_speed_pp_um": amp, "max_pp_um": float(pp.max()), "half_max_speed_rpm": onset,
            "contact": None if run.contact is None else dataclasses.asdict(run.contact),
            "max_eccentricity": run.max_eccentricity, "wall_s": float(run.wall_s)}


@dataclass(frozen=True)
class RunUpTask:
    """Picklable task: one run-up of ``design`` at an ``(name, inner, outer)`` item → Outcome."""

    design: Design
    settings: RunUpSettings
    out_dir: str

    def __call__(self, item):
        from frbenv.nonlinear.runup import SolverSettings, simulate
        from frbenv.infra.store import Outcome
        name, inner, outer = item
        s = self.settings
        stop = float(s.stop_rpm or self.design.max_speed_rpm)
        run = simulate(self.design.with_clearances(inner=inner, outer=outer), s.start_rpm, stop, s.duration_s,
                       unbalance_scale=s.unbalance_scale, solver=SolverSettings(rtol=s.rtol))
        failure = run.failure()          # a diverged run fails the task, as before (not stored as a result)
        if failure is not None:
            raise failure
        path = Path(self.out_dir) / f"{name}.npz"
        path.parent.mkdir(parents=True, exist_ok=True)
        run.save(path)
        metrics = {**runup_metrics(run, stop, station=s.station, top_band=s.top_band), "npz": str(path)}
        return Outcome(metrics, artefacts={"npz": str(path)})


def _warm_up() -> None:
    """Compile (or load from the numba cache) the run-up kernels once per worker process."""
    from frbenv.model.design import load_design
    from frbenv.nonlinear.runup import simulate
    d = load_design()
    simulate(d, 50_000, 50_000, 2e-4, unbalance_scale=0.0)


def run_runups(design: Design, points, settings: RunUpSettings = RunUpSettings(), *, out_dir, store,
               names=None, campaign: str | None = None, workers: int | None = None, dask=None,
               progress: bool = True) -> list[dict]:
    """Run-ups at clearance multiplier ``points`` [(inner, outer), ...], persisted and resumable.

    Parameters
    ----------
    design : Design
        Nominal design; each point applies ``design.with_clearances(inner, outer)``.
    points : sequence of (inner, outer)
        Clearance multipliers.
    settings : RunUpSettings
    out_dir : path
        Where each run's NPZ goes (``<name>.npz``); shared by all workers.
    store : path or EvaluationStore
        Evaluation store; a point with the same design, clearances and settings is read back.
    names : sequence of str, optional
        File stems (default ``P1, P2, ...``).
    campaign : str, optional
        Campaign name in the store (default ``runups-<design hash>-<settings hash>``: one campaign
        per design and run-up settings, never two designs under one name).
    workers, dask, progress
        As for `frbenv.infra.parallel.run_tasks`.

    Returns
    -------
    list of dict
        Per point, in order: `runup_metrics` plus ``npz`` (path of the run). When a stored
        run's NPZ has gone missing it is recomputed.
    """
    from frbenv.infra.campaign import run_campaign
    from frbenv.infra.keys import design_hash
    from frbenv.infra.store import EvaluationStore, evaluation_key

    pts = [(float(a), float(b)) for a, b in points]
    for a, b in pts:
        if not (math.isfinite(a) and math.isfinite(b) and a > 0 and b > 0):
            raise ValueError(f"clearance multipliers must be finite and > 0, got ({a!r}, {b!r})")
    names = [f"P{k + 1}" for k in range(len(pts))] if names is None else [str(n) for n in names]
    if len(names) != len(pts) or len(set(names)) != len(names):
        raise ValueError("names must be unique, one per point")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stop = float(settings.stop_rpm or design.max_speed_rpm)
    run_settings = {**dataclasses.asdict(settings), "stop_rpm": stop, "metrics_version": METRICS_VERSION}
    items = [(n, a, b) for n, (a, b) in zip(names, pts)]
    if campaign is None:
        campaign = f"runups-{design.hash[:12]}-{design_hash(run_settings)[:8]}"

    def key(item):
        n, a, b = item
        return {"design": design.hash, "inner": a, "outer": b, "file": n}, "runup", run_settings

    own = not isinstance(store, EvaluationStore)
    st = EvaluationStore(store) if own else store
    try:
        # a stored run whose NPZ is gone is evaluated again (its record is replaced)
        for item in items:
            rec = st.get(evaluation_key(*key(item)))
            if rec is not None and not Path(rec.metrics.get("npz", "")).exists():
                st.delete(rec.key)
        task = RunUpTask(design, settings, str(out_dir))
        return run_campaign(campaign, items, task, st, key_fn=key, workers=workers, dask=dask, method="runups",
                            progress=progress, desc="run-ups", initializer=_warm_up if (workers or dask) else None)
    finally:
        if own:
            st.close()
