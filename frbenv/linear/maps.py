"""Minimum-log-dec maps over two design parameters (`logdec_map`, `LogDecMap`): the linear screen's
point metrics (frbenv.linear.points) on a grid, in this process on threads, in worker processes or on
Dask, persisted point by point in an evaluation store. Speeds in rpm, axes in the design parameters'
units (clearances as multipliers of nominal)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from frbenv.linear.modes import warm_up
from frbenv.model.checks import real
from frbenv.model.design import Design

if TYPE_CHECKING:
    from frbenv.linear.points import PointMetrics
    from frbenv.linear.system import LinearModel

__all__ = ["LogDecMap", "logdec_map"]


@dataclass(frozen=True)
class LogDecMap:
    """Minimum log decrement over a grid of two design parameters at one speed.

    Arrays are indexed ``[i, j]`` = (``x[i]``, ``y[j]``); for the default axes x = ``inner`` and
    y = ``outer`` clearance multipliers (so ``min_logdec[len(inner), len(outer)]``).

    Attributes
    ----------
    x_name, y_name, design_name, design_hash : str
    x, y : ndarray
        The axes; ``inner`` and ``outer`` by name.
    speed_rpm, wall_s : float
    min_logdec, limiting_family, limiting_frequency_hz, power_loss_w : ndarray (nx, ny)
        Least log dec, its mode's family and frequency (Hz), friction power of all films (W).
    family_min_logdec : dict
        ``{family: (nx, ny)}``, +inf where the family has no mode in the band.
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    speed_rpm: float
    min_logdec: np.ndarray                  # (nx, ny)
    family_min_logdec: dict                 # family -> (nx, ny), +inf where the family has no mode in band
    limiting_family: np.ndarray             # (nx, ny) str
    limiting_frequency_hz: np.ndarray       # (nx, ny)
    power_loss_w: np.ndarray                # (nx, ny) friction power of all films at speed_rpm
    design_name: str = ""
    design_hash: str = ""
    wall_s: float = 0.0

    @property
    def inner(self) -> np.ndarray:
        return self._axis("inner")

    @property
    def outer(self) -> np.ndarray:
        return self._axis("outer")

    def _axis(self, name: str) -> np.ndarray:
        if self.x_name == name:
            return self.x
        if self.y_name == name:
            return self.y
        raise AttributeError(f"this map's axes are {self.x_name!r} and {self.y_name!r}")

    @property
    def best(self) -> dict:
        """The grid point of largest min log dec: {x_name, y_name, value, family, frequency_hz}."""
        i, j = np.unravel_index(int(np.argmax(self.min_logdec)), self.min_logdec.shape)
        return {self.x_name: float(self.x[i]), self.y_name: float(self.y[j]),
                "value": float(self.min_logdec[i, j]), "family": str(self.limiting_family[i, j]),
                "frequency_hz": float(self.limiting_frequency_hz[i, j]),
                "power_loss_w": float(self.power_loss_w[i, j])}

    def summary(self) -> dict:
        fams, counts = np.unique(self.limiting_family.astype(str), return_counts=True)
        return {"design": self.design_name, "design_hash": self.design_hash, "speed_rpm": self.speed_rpm,
                "axes": {self.x_name: [float(self.x[0]), float(self.x[-1]), len(self.x)],
                         self.y_name: [float(self.y[0]), float(self.y[-1]), len(self.y)]},
                "best": self.best, "worst": float(self.min_logdec.min()),
                "stable_fraction": float(np.mean(self.min_logdec > 0)),
                "limiting_family_share": {str(f): float(c) / self.min_logdec.size for f, c in zip(fams, counts)},
                "wall_s": self.wall_s}

    def save(self, path) -> None:
        """NPZ with every array (family maps as ``family_<name>``)."""
        np.savez(path, x_name=self.x_name, y_name=self.y_name, x=self.x, y=self.y, speed_rpm=self.speed_rpm,
                 min_logdec=self.min_logdec, limiting_family=self.limiting_family.astype(str),
                 limiting_frequency_hz=self.limiting_frequency_hz, power_loss_w=self.power_loss_w,
                 design_name=self.design_name, design_hash=self.design_hash, wall_s=self.wall_s,
                 **{f"family_{k}": v for k, v in self.family_min_logdec.items()},
                 **({"inner": self.inner, "outer": self.outer}
                    if {self.x_name, self.y_name} == {"inner", "outer"} else {}))

    @classmethod
    def load(cls, path) -> "LogDecMap":
        with np.load(path, allow_pickle=False) as z:
            fam = {k[len("family_"):]: z[k] for k in z.files if k.startswith("family_")}
            return cls(x_name=str(z["x_name"]), y_name=str(z["y_name"]), x=z["x"], y=z["y"],
                       speed_rpm=float(z["speed_rpm"]), min_logdec=z["min_logdec"], family_min_logdec=fam,
                       limiting_family=z["limiting_family"].astype(object),
                       limiting_frequency_hz=z["limiting_frequency_hz"], power_loss_w=z["power_loss_w"],
                       design_name=str(z["design_name"]), design_hash=str(z["design_hash"]),
                       wall_s=float(z["wall_s"]))

    def to_csv(self, path) -> None:
        families = sorted(self.family_min_logdec)
        with open(path, "w", encoding="utf-8") as f:
            f.write(",".join([self.x_name, self.y_name, "min_logdec", "limiting_family", "limiting_frequency_hz",
                              "power_loss_w"] + [f"min_logdec_{k}" for k in families]) + "\n")
            for i, xv in enumerate(self.x):
                for j, yv in enumerate(self.y):
                    row = [f"{xv:.6g}", f"{yv:.6g}", f"{self.min_logdec[i, j]:.8g}", str(self.limiting_family[i, j]),
                           f"{self.limiting_frequency_hz[i, j]:.6g}", f"{self.power_loss_w[i, j]:.6g}"]
                    row += [f"{self.family_min_logdec[k][i, j]:.8g}" for k in families]
                    f.write(",".join(row) + "\n")


def _map_row(task) -> list[PointMetrics]:
    """A map row, its points on threads (frbenv.linear.batch; one thread inside worker processes)."""
    design, x_name, y_name, xv, ys, speed_rpm, band_hz, model, threads = task
    from frbenv.linear.batch import screen_batch
    return screen_batch(design, [{x_name: xv, y_name: float(yv)} for yv in ys], speed_rpm, band_hz=band_hz,
                        model=model, threads=threads)


def _map_in_process(design, x_name, y_name, x, ys, speed_rpm, band_hz, model, threads, progress, desc):
    """The map's rows from one `frbenv.linear.batch.screen_batch` of all its points (no
    barrier at the end of each row)."""
    from frbenv.linear.batch import screen_batch
    values = [{x_name: float(xv), y_name: float(yv)} for xv in x for yv in ys]
    from frbenv.infra.parallel import progress_bar
    with progress_bar(len(values), desc, bool(progress)) as bar:
        flat = screen_batch(design, values, speed_rpm, band_hz=band_hz, model=model, threads=threads,
                            progress=bar.update)
    return [flat[i * len(ys):(i + 1) * len(ys)] for i in range(len(x))]


def _map_row_records(task) -> list[dict]:
    """`_map_row` as JSON-able records (for the evaluation store)."""
    import dataclasses as _dc
    return [_dc.asdict(p) for p in _map_row(task)]


def logdec_map(design: Design, inner: ArrayLike | None = None, outer: ArrayLike | None = None,
               speed_rpm: float | None = None, *, x_name: str = "inner", y_name: str = "outer",
               x: ArrayLike | None = None, y: ArrayLike | None = None, band_hz: tuple[float, float] | None = None,
               model: LinearModel | None = None, workers: int | None = None, dask: Any = None,
               progress: bool = False, store: Any = None, campaign: str | None = None,
               threads: int | None = None) -> LogDecMap:
    """Minimum log dec over a grid of two design parameters (default: inner × outer clearance
    multipliers) at ``speed_rpm`` (default: the design's top speed).

    ``workers`` > 1 runs rows in worker processes (one BLAS thread each); ``dask`` = "local" or a
    scheduler address runs them on Dask (frbenv.infra.parallel). ``store`` (a path or an
    `frbenv.infra.store.EvaluationStore`) persists every point as its row finishes, under the
    linear point metrics' one key (frbenv.model.identity.linear_point_spec, fidelity ``"linear"``, shared
    with the environments and ``frb optimize``), and reads back points already there: an interrupted map
    resumes, and a map over points evaluated elsewhere computes nothing. ``threads``: the points of
    a row on that many threads in this process (frbenv.linear.batch; default ``NUMBA_NUM_THREADS``
    or the cores; worker processes use one each).

    Parameters
    ----------
    design : Design
    inner, outer : array_like, optional
        The grid of the default axes (clearance multipliers); ``x``, ``y`` name the grid of other axes.
    speed_rpm : float, optional
        Shaft speed (rpm) of the screen; the design's top speed by default.
    x_name, y_name : str
        Design parameters of the two axes (`frbenv.model.parameters.PARAMETERS`).
    band_hz : (float, float), optional
        Frequency band (Hz) of the modes that count.
    model : LinearModel, optional
    workers, dask, threads, progress, store, campaign
        Where and how the points are computed and kept (above).

    Returns
    -------
    LogDecMap

    Raises
    ------
    ValueError
        An unknown or repeated axis, or an axis that is not a finite 1-D array.
    """
    import time

    from frbenv.infra.parallel import run_tasks
    from frbenv.model.parameters import PARAMETERS
    x = np.asarray(inner if x is None else x, dtype=float)
    y = np.asarray(outer if y is None else y, dtype=float)
    for name, arr in ((x_name, x), (y_name, y)):
        if name not in PARAMETERS:
            raise ValueError(f"unknown map axis {name!r} (known: {', '.join(PARAMETERS)})")
        if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)):
            raise ValueError(f"map axis {name!r} must be a non-empty 1-D array of finite values")
    if x_name == y_name:
        raise ValueError("the two map axes must differ")
    from frbenv.model.parameters import apply_parameters
    for name, arr in ((x_name, x), (y_name, y)):     # bad values fail here, not inside a worker
        for v in (arr.min(), arr.max()):
            apply_parameters(design, {name: float(v)})
    speed = design.max_speed_rpm if speed_rpm is None else real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
    speed = float(speed)
    t0 = time.perf_counter()
    ys = y.copy()
    ys.setflags(write=False)           # one y axis shared by every row's task: no per-task copies
    if threads is not None:
        from frbenv.model.checks import integer
        threads = integer(threads, "threads", low=1)
    threads = 1 if (workers or dask) else threads    # in this process: the batch's threads
    tasks = [(design, x_name, y_name, float(xv), ys, speed, band_hz, model, threads) for xv in x]
    desc = f"log-dec map {len(x)}x{len(y)}"
    init = warm_up if (workers or dask) else None
    if store is None and not (workers or dask):     # in this process: the whole grid as one batch on threads
        try:
            rows = _map_in_process(design, x_name, y_name, x, ys, speed, band_hz, model, threads, progress, desc)
        except Exception as exc:       # row by row again, for run_tasks' TaskError naming the failing row
            run_tasks(_map_row, tasks, progress=False, desc=desc)
            raise exc
    elif store is None:
        rows = run_tasks(_map_row, tasks, workers=workers, dask=dask, progress=progress, desc=desc, initializer=init)
    else:
        import dataclasses as _dc

        from frbenv.infra.campaign import run_row_campaign
        from frbenv.linear.system import LinearModel
        from frbenv.model.identity import linear_point_spec
        settings = {"speed_rpm": speed, "band_hz": None if band_hz is None else list(band_hz),
                    "model": None if model is None else _dc.asdict(model)}
        point_model = LinearModel() if model is None else model

        def keys(task):    # one key per point: the linear point metrics' own, shared with envs and frb optimize
            return [linear_point_spec(design, {x_name: task[3], y_name: float(yv)}, speed, band_hz=band_hz,
                                      model=point_model) for yv in task[4]]
        from frbenv.infra.keys import design_hash as _settings_hash
        grid = {"settings": settings, x_name: [float(v) for v in x], y_name: [float(v) for v in y]}
        default = f"map-{design.hash[:12]}-{speed:g}rpm-{_settings_hash(grid)[:8]}"   # one campaign per design+grid
        stored = run_row_campaign(campaign or default, tasks, _map_row_records, store, keys_fn=keys,
                                  workers=workers, dask=dask, method="grid", settings=grid, progress=progress,
                                  desc=desc, initializer=init)       # the grid recorded: resumable exactly
        from frbenv.linear.points import PointMetrics
        rows = [[PointMetrics(**{**p, "least_stable": tuple(tuple(m) for m in p["least_stable"])}) for p in row]
                for row in stored]
    families = sorted({f for row in rows for p in row for f in p.family_min_logdec})
    fam = {f: np.array([[p.family_min_logdec.get(f, np.inf) for p in row] for row in rows]) for f in families}
    return LogDecMap(
        x_name=x_name, y_name=y_name, x=x, y=y, speed_rpm=speed,
        min_logdec=np.array([[p.min_logdec for p in row] for row in rows]), family_min_logdec=fam,
        limiting_family=np.array([[p.limiting_family for p in row] for row in rows], dtype=object),
        limiting_frequency_hz=np.array([[p.limiting_frequency_hz for p in row] for row in rows]),
        power_loss_w=np.array([[p.power_loss_w for p in row] for row in rows]),
        design_name=design.name, design_hash=design.hash, wall_s=time.perf_counter() - t0)
