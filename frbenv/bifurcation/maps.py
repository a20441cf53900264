"""Nonlinear maps over two design parameters: the settled whirl followed up the speed range at every
grid point, beside the linear screen's map.

At each point (`steady_point`): the first Hopf point of the linear screen (root-finding,
criticality optional), and the settled state swept up a speed grid
(`frbenv.bifurcation.continuation.sweep`, unbalance-free by default): a state at the top speed reached by following the
branch up from lower speed, not a cold start at the top (which touches on the baseline's large
clearances). Metrics: p-p at the station at the top speed and at each sweep speed, the largest film
eccentricity over the sweep (contact risk), the whirl onset of the sweep (the synchronous-only range
is below it), the contact speed if a film touched. Cost: 1–3 s per point on one core (about 0.3 s
per sweep speed); the map's rows run in worker processes (``workers``) or on Dask and persist in
the evaluation store (``store``) as the linear map's do.
"""
from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from frbenv.infra.jsonout import dumps_strict
from frbenv.model.checks import real
from frbenv.model.design import Design

__all__ = ["NonlinearMap", "nonlinear_map", "steady_amplitude", "steady_point", "steady_point_key",
           "steady_values_um", "STEADY_METRICS_VERSION",
           "STEADY_POINT_VERSION"]

#: version of the steady point metric (`steady_point`, its key `steady_point_key`): bump it
#: whenever its numbers or layout change, and the store recomputes every point under the new key.
#: 2: the top-speed value is the converged orbit size (frbenv.bifurcation.settled), with its uncertainty;
#: 3: a large whirl shrinking toward a smaller orbit is no longer taken for a decay to rest (size 0);
#: 4: a drifting record keeps its second half and grows to twice its length (a slow modulation is seen
#:    whole, no longer unsettled for ever), and the drift of a modulated whirl is tested on its means
#:    over whole slow periods; the rest floor is 2 % of the inner clearance (was 1 %).
STEADY_POINT_VERSION = 4
STEADY_METRICS_VERSION = f"steady-sweep-{STEADY_POINT_VERSION}"
#: default sweep speeds, fractions of the top speed
SWEEP_FRACTIONS = (0.25, 0.4, 0.55, 0.7, 0.85, 1.0)
FIELDS = ("top_pp_um", "top_uncertainty_um", "max_eccentricity", "first_hopf_rpm", "whirl_onset_rpm", "contact_rpm")


def steady_point_key(design: Design, values: dict, top_rpm: float, *, station: str, fractions=SWEEP_FRACTIONS,
                     unbalance_scale: float = 0.0, criticality: bool = False, settled=None,
                     report: str = "last") -> tuple[dict, str, dict]:
    """The store key triple of `steady_point` with these arguments: every one of its numbers
    (the settled measurement's settings included) and `STEADY_POINT_VERSION`.

    Parameters
    ----------
    design, values, top_rpm, station, fractions, unbalance_scale, criticality, settled, report
        As `steady_point`'s.

    Returns
    -------
    (dict, str, dict)
        ``(design, fidelity, settings)`` of the store's key (frbenv.model.identity.steady_point_spec).

    Raises
    ------
    InputError
        A bad ``fractions`` or ``report``.
    """
    from frbenv.bifurcation.settled import SettledSettings
    from frbenv.model.identity import steady_point_spec
    settled = SettledSettings() if settled is None else settled
    measurement = {"settled": settled.as_dict(), "report": _report(report)}
    if report == "range":                     # the run-down's own version: the top-speed keys stay
        measurement["rundown"] = _rundown_key()
    return steady_point_spec(design, values, top_rpm, station=station, fractions=_fractions(fractions),
                             unbalance_scale=float(unbalance_scale), criticality=bool(criticality),
                             measurement=measurement, version=STEADY_POINT_VERSION)


def _rundown_key() -> dict:
    """The run-down's numbers in a ``report="range"`` key (frbenv.bifurcation.rundown.rundown_key)."""
    from frbenv.bifurcation.rundown import rundown_key
    return rundown_key()


def _report(report: str) -> str:
    from frbenv.model.errors import InputError
    if report not in ("last", "all", "range"):
        raise InputError(f"report must be 'last' (the top speed), 'range' (the largest over the run-down from it) "
                         f"or 'all' (every sweep speed on the way up), got {report!r}")
    return report


def steady_point(design: Design, values: dict, top_rpm: float, *, station: str, fractions=SWEEP_FRACTIONS,
                 unbalance_scale: float = 0.0, criticality: bool = False, settled=None,
                 report: str = "last") -> dict:
    """Steady metrics of ``design`` with parameter ``values`` (module docstring), a plain dict:

    * ``top_pp_um``: the orbit size (`frbenv.signal.orbit.orbit_size`) at ``station`` at the top
      speed, a converged measurement (`frbenv.bifurcation.settled`, ``settled`` its
      SettledSettings); NaN when unsettled, inf after a contact; ``top_uncertainty_um`` (twice the
      standard error over windows), ``top_settled``, ``top_converged``, ``top_record_s``, ``top_slow_hz``;
    * ``pp_um`` per sweep speed, ``pp_uncertainty_um`` and ``pp_converged``: converged measurements at
      every speed with ``report="all"``; with ``"last"`` (the default) or ``"range"`` below the top
      speed the state is carried on and one chunk read (indicative, uncertainty NaN); ``speeds_rpm``;
    * with ``report="range"`` also the run-down from the top speed (`frbenv.bifurcation.rundown`):
      ``range_pp_um``, ``range_uncertainty_um``, ``range_measured`` (False: dominated, a screened or drifting size)
      and ``range_converged`` per sweep speed (rising; the top's is the top value); a contact on the
      run-down is the point's contact; the max eccentricity covers both ways;
    * max_eccentricity, first_hopf_rpm (nan if none), criticality, whirl_onset_rpm (nan if none),
      contact_rpm (nan if none), wall_s;
    * only for a design with wheel tip clearances (``tip_clearance_m``; its store key then carries them,
      frbenv.model.identity.steady_point_spec): ``tip_margins``, station → the smallest tip margin
      over the sweep's records (and the run-down's with ``report="range"``): tip clearance − the
      largest radial excursion √(x² + y²) of the station, at the speed where it is largest
      (`frbenv.model.tip.TipMargin.to_dict`, m; ``rub`` when ≤ 0).

    A numerical stop of the sweep gives NaN values and ``failed`` (the reason).

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    values : dict
        Design parameters (`frbenv.model.parameters`; clearances as multipliers of the nominal).
    top_rpm : float
        The top speed, rpm.
    station : str
        Where the orbit is measured.
    fractions : sequence of float
        The sweep speeds, fractions of ``top_rpm``, rising strictly and ending at 1.0.
    unbalance_scale : float
        Multiplies the design's unbalances (default 0: the unbalance-free whirl).
    criticality : bool
        The first Hopf point's criticality (`frbenv.bifurcation.hopf_points`).
    settled : SettledSettings, optional
    report : {"last", "all", "range"}
        Above.

    Returns
    -------
    dict
        The metrics above (JSON-ready; lengths in µm, speeds in rpm, times in s).

    Raises
    ------
    InputError
        An unknown station or parameter, bad ``fractions`` or ``report``.
    """
    from frbenv.bifurcation.continuation import sweep
    from frbenv.bifurcation.hopf import hopf_points
    from frbenv.bifurcation.settled import SettledSettings
    from frbenv.model.errors import InputError
    from frbenv.model.parameters import apply_parameters
    t0 = time.perf_counter()
    settled = SettledSettings() if settled is None else settled
    d = apply_parameters(design, values)
    if station not in d.stations:        # checked before the work, not after the sweep
        raise InputError(f"station {station!r} is not a station of {d.name!r} ({', '.join(d.stations)})")
    fractions = _fractions(fractions)
    speeds = np.array([f * top_rpm for f in fractions])
    hp = [h for h in hopf_points(d, 0.1 * top_rpm, top_rpm, step_rpm=0.05 * top_rpm, criticality=criticality)
          if h.direction == "destabilising"]
    report = _report(report)
    run = sweep(d, speeds, settings=settled, report="last" if report == "range" else report, station=station,
                unbalance_scale=unbalance_scale)
    s = run.result
    pp = s.orbit_size_m[station] * 1e6
    floor = 1e-3 * d.floating_ring_bearings[0].inner_clearance_m * 1e6
    whirl = np.flatnonzero(np.nan_to_num(pp) > max(floor, 0.05))
    ecc = np.nanmax(s.max_eccentricity) if np.isfinite(s.max_eccentricity).any() else math.nan
    extra, down = {}, None
    if report == "range":
        extra, down = _range_metrics(d, speeds, run, station, settled, unbalance_scale)
        if down is not None:
            s = dataclasses.replace(s, contact=s.contact if s.contact is not None else down.contact,
                                    failed=s.failed if s.failed is not None else down.failed)
            if np.isfinite(down.max_eccentricity).any():
                ecc = float(np.nanmax([ecc, np.nanmax(down.max_eccentricity)]))
    if d.tip_clearance_m:
        extra = {**extra, "tip_margins": _tip_margins(d, speeds, run, down if report == "range" else None)}
    top = {"top_uncertainty_um": float(s.uncertainty_m[-1] * 1e6), "top_settled": bool(s.settled[-1]),
           "top_converged": bool(s.converged[-1]), "top_record_s": float(s.record_s[-1]),
           "top_slow_hz": float(s.slow_hz[-1])}
    common = {"pp_um": [float(v) for v in pp], "speeds_rpm": [float(v) for v in speeds],
              "pp_uncertainty_um": [float(v) * 1e6 for v in s.uncertainty_m],
              "pp_converged": [bool(v) for v in s.converged],
              "first_hopf_rpm": hp[0].speed_rpm if hp else math.nan, "criticality": hp[0].criticality if hp else ""}
    if s.failed is not None:           # a numerical stop: no number, and not a contact either
        return {"top_pp_um": math.nan, **top, **common, **extra, "max_eccentricity": math.nan, "whirl_onset_rpm": math.nan,
                "contact_rpm": math.nan, "failed": s.failed, "wall_s": time.perf_counter() - t0}
    return {"top_pp_um": float(pp[-1]) if s.contact is None else math.inf, **top, **common, **extra,
            "max_eccentricity": float(ecc) if s.contact is None else 1.0,
            "whirl_onset_rpm": float(speeds[whirl[0]]) if whirl.size else math.nan,
            "contact_rpm": math.nan if s.contact is None else float(s.contact),
            "wall_s": time.perf_counter() - t0}


def _tip_margins(d: Design, speeds: np.ndarray, run, down) -> dict:
    """``tip_margins`` of `steady_point`: over the sweep's speeds, then the run-down's (``down``)."""
    from frbenv.model.tip import largest_excursion_margins
    at = [float(v) for v in speeds]
    exc = {k: list(v) for k, v in run.excursion_m.items()}
    if down is not None:
        at += [float(v) for v in down.speed_rpm]
        exc = {k: v + list(down.excursion_m.get(k, [math.nan] * down.speed_rpm.size)) for k, v in exc.items()}
    return {k: m.to_dict() for k, m in largest_excursion_margins(d, exc, at).items()}


def _range_metrics(d: Design, speeds: np.ndarray, run, station: str, settled, unbalance_scale: float):
    """The run-down part of ``report="range"`` (frbenv.bifurcation.rundown): ``range_pp_um`` (µm, per
    sweep speed, rising; the top's is the top value), ``range_uncertainty_um`` (NaN where dominated),
    ``range_measured`` and ``range_converged``; and the Rundown (None when the top gave no value)."""
    from frbenv.bifurcation.rundown import rundown
    from frbenv.bifurcation.settled import rest_floor_m
    s = run.result
    n = speeds.size
    pp = [math.nan] * n
    unc = [math.nan] * n
    measured, converged = [False] * n, [False] * n
    top_m = float(s.orbit_size_m[station][-1])
    if run.state is None or not math.isfinite(top_m):
        return {"range_pp_um": pp, "range_uncertainty_um": unc, "range_measured": measured,
                "range_converged": converged}, None
    pp[-1], unc[-1] = top_m * 1e6, float(s.uncertainty_m[-1]) * 1e6
    measured[-1], converged[-1] = True, bool(s.converged[-1])
    down = rundown(d, speeds[-2::-1], run.state, run.t_s, float(speeds[-1]), largest_m=top_m,
                   largest_uncertainty_m=float(s.uncertainty_m[-1]), station=station, floor_m=rest_floor_m(d),
                   settings=settled, unbalance_scale=unbalance_scale)
    for k in range(n - 1):                   # the run-down's k-th speed is the sweep's (n - 2 - k)-th
        j = n - 2 - k
        pp[j], unc[j] = float(down.size_m[k]) * 1e6, float(down.uncertainty_m[k]) * 1e6
        measured[j], converged[j] = bool(down.measured[k]), bool(down.converged[k])
    return {"range_pp_um": pp, "range_uncertainty_um": unc, "range_measured": measured,
            "range_converged": converged}, down


def _fractions(fractions) -> tuple:
    """The sweep fractions, checked: rising strictly in (0, 1], ending at 1.0 (the top speed)."""
    from frbenv.model.errors import InputError
    try:
        fr = tuple(real(f, "fractions", low=0.0, low_open=True, high=1.0) for f in fractions)
    except TypeError:
        raise InputError(f"fractions must be a sequence of fractions of the top speed, got {fractions!r}") from None
    if not fr or fr[-1] != 1.0 or any(b <= a for a, b in zip(fr, fr[1:])):
        raise InputError(f"fractions must rise strictly and end at 1.0 (the top speed), got {fractions!r}")
    return fr


def _row(task):
    design, x_name, y_name, xv, ys, top, station, fractions, unb, crit, settled, report = task
    return [steady_point(design, {x_name: xv, y_name: float(yv)}, top, station=station, fractions=fractions,
                         settled=settled, report=report,
                         unbalance_scale=unb, criticality=crit) for yv in ys]


def steady_amplitude(metrics: Mapping, over: str) -> tuple[float, float] | None:
    """The steady whirl A and its uncertainty (µm) of stored steady point metrics, at the top speed
    (``over="top"``) or the largest over the sweep (``"range"``: over the run-down of a
    ``report="range"`` point, over the way up of a ``report="all"`` one); None when infeasible (a contact, a
    numerical stop, an unsettled whirl). The one definition of the steady value: the steady fidelity of
    the objective and the environments (frbenv.evaluation.steady), frb optimize --fidelity steady, the
    nonlinear maps' optimum and the web interface read it.

    Parameters
    ----------
    metrics : mapping
        A `steady_point`'s metrics (as stored).
    over : {"top", "range"}

    Returns
    -------
    (float, float) or None
        A and its uncertainty, µm (the uncertainty NaN where not measured).

    Examples
    --------
    >>> steady_amplitude({"top_pp_um": 41.5, "top_uncertainty_um": 0.4, "contact_rpm": float("nan")}, "top")
    (41.5, 0.4)
    >>> steady_amplitude({"top_pp_um": float("inf"), "contact_rpm": 180_000.0}, "top") is None   # a contact
    True
    """
    if metrics.get("failed") or math.isfinite(float(metrics.get("contact_rpm", math.nan))):
        return None
    if over == "top":
        a, u = float(metrics["top_pp_um"]), float(metrics.get("top_uncertainty_um", math.nan))
    else:               # the run-down's (report="range") where stored, else every speed on the way up ("all")
        run_down = "range_pp_um" in metrics
        pp = [float(v) for v in metrics["range_pp_um" if run_down else "pp_um"]]
        if not pp or not all(math.isfinite(v) for v in pp):       # an unsettled speed: no value
            return None
        k = max(range(len(pp)), key=pp.__getitem__)
        unc = metrics.get("range_uncertainty_um" if run_down else "pp_uncertainty_um") or [math.nan] * len(pp)
        a, u = pp[k], float(unc[k])
    if not math.isfinite(a):
        return None
    return a, u


def steady_values_um(metrics) -> np.ndarray:
    """The top-speed steady value (µm, `steady_amplitude`) of each cell of a map's FIELDS arrays
    ``metrics`` ({field: (nx, ny)}), NaN where infeasible.

    Parameters
    ----------
    metrics : mapping
        ``NonlinearMap.metrics``: ``{field: (nx, ny)}``.

    Returns
    -------
    ndarray (nx, ny)
        µm.
    """
    top = np.asarray(metrics["top_pp_um"], dtype=float)
    out = np.full(top.shape, np.nan)
    for idx in np.ndindex(top.shape):
        got = steady_amplitude({f: float(np.asarray(metrics[f])[idx]) for f in FIELDS if f in metrics}, "top")
        out[idx] = math.nan if got is None else got[0]
    return out


def best_cell(x_name: str, y_name: str, x, y, top_pp_um) -> dict | None:
    """``{x_name, y_name, "top_pp_um"}`` of the smallest finite ``top_pp_um`` (nx, ny; the map's
    `steady_values_um`), or None if none is."""
    z = np.asarray(top_pp_um, dtype=float)
    if not np.isfinite(z).any():
        return None
    i, j = np.unravel_index(int(np.nanargmin(np.where(np.isfinite(z), z, np.nan))), z.shape)
    return {x_name: float(x[i]), y_name: float(y[j]), "top_pp_um": float(z[i, j])}


@dataclass(frozen=True, eq=False)
class NonlinearMap:
    """Steady metrics over a grid (x along axis 0, y along axis 1); ``linear`` the linear screen's
    min log dec on the same grid when computed (``with_linear``).

    Attributes
    ----------
    x_name, y_name : str
        The parameters of the axes.
    x, y : ndarray
        The axes (clearances as multipliers of the nominal).
    speed_rpm : float
        The top speed, rpm.
    station : str
        Where the orbits are measured.
    metrics : dict
        ``{field: (nx, ny)}`` of `steady_point`'s ``top_pp_um``, ``top_uncertainty_um`` (µm),
        ``max_eccentricity``, ``first_hopf_rpm``, ``whirl_onset_rpm``, ``contact_rpm`` (rpm; NaN
        where none); ``top_pp_um`` also as a property.
    pp_um_at : dict
        ``{sweep speed (rpm): (nx, ny)}``, the orbit size at the station there, µm.
    linear_min_logdec : ndarray (nx, ny) or None
        The linear screen's min log dec at ``speed_rpm`` (``with_linear``).
    wall_s : float
        s.
    settings : dict
        The metric's version and settings.
    """

    x_name: str
    y_name: str
    x: np.ndarray
    y: np.ndarray
    speed_rpm: float
    station: str
    metrics: dict                      # FIELDS name -> (nx, ny)
    pp_um_at: dict                     # sweep speed (rpm) -> (nx, ny) p-p at the station
    linear_min_logdec: np.ndarray | None = None
    wall_s: float = 0.0
    settings: dict = field(default_factory=dict)

    @property
    def top_pp_um(self) -> np.ndarray:
        """``metrics["top_pp_um"]``, µm (NaN unsettled, inf after a contact)."""
        return self.metrics["top_pp_um"]

    def best(self) -> dict | None:
        """The grid point of smallest top-speed p-p without contact, or None when every point
        touched or failed."""
        return best_cell(self.x_name, self.y_name, self.x, self.y, steady_values_um(self.metrics))

    @property
    def first_sweep_rpm(self) -> float:
        """The sweep's lowest speed, rpm."""
        return float(min(self.pp_um_at)) if self.pp_um_at else math.nan

    def onset_text(self, onset_rpm: float) -> str:
        """A point's whirl onset in words: a speed only where whirl starts inside the sweep; whirl at
        the first sweep speed already started below it (the sweep does not see where)."""
        if not math.isfinite(onset_rpm):
            return "no whirl over the sweep"
        if onset_rpm <= self.first_sweep_rpm * (1 + 1e-9):
            return f"below the first sweep speed ({self.first_sweep_rpm:.0f} rpm)"
        return f"{onset_rpm:.0f} rpm"

    def onsets(self) -> dict:
        """Shares of the grid whose whirl starts inside the sweep, below its first speed, or not at all
        (contact and unsettled points counted where their sweeps got)."""
        w = np.asarray(self.metrics["whirl_onset_rpm"], dtype=float)
        below = np.isfinite(w) & (w <= self.first_sweep_rpm * (1 + 1e-9))
        inside = np.isfinite(w) & ~below
        return {"first_sweep_rpm": self.first_sweep_rpm, "inside_sweep_fraction": float(np.mean(inside)),
                "below_first_sweep_fraction": float(np.mean(below)), "none_fraction": float(np.mean(~np.isfinite(w)))}

    def summary(self) -> dict:
        out = {"speed_rpm": self.speed_rpm, "station": self.station, "grid": [len(self.x), len(self.y)],
               "x_name": self.x_name, "y_name": self.y_name, "best_nonlinear": self.best(),
               "contact_fraction": float(np.mean(np.isfinite(self.metrics["contact_rpm"]))),
               # no value: the whirl still drifted at the measurement's cap (or a numerical stop)
               "unsettled_fraction": float(np.mean(np.isnan(self.top_pp_um) & ~np.isfinite(self.metrics["contact_rpm"]))),
               "wall_s": self.wall_s, "settings": self.settings, "whirl_onset": self.onsets()}
        best = out["best_nonlinear"]
        if best is not None:
            i, j = int(np.argmin(np.abs(self.x - best[self.x_name]))), int(np.argmin(np.abs(self.y - best[self.y_name])))
            best["whirl_onset_rpm"] = float(self.metrics["whirl_onset_rpm"][i, j])
            best["whirl_onset"] = self.onset_text(best["whirl_onset_rpm"])
        if self.linear_min_logdec is not None:
            from scipy.stats import spearmanr
            z = self.linear_min_logdec
            i, j = np.unravel_index(int(np.argmax(z)), z.shape)
            out["best_linear"] = {self.x_name: float(self.x[i]), self.y_name: float(self.y[j]),
                                  "min_logdec": float(z[i, j]), "top_pp_um": float(self.top_pp_um[i, j])}
            ok = np.isfinite(self.top_pp_um)
            rho = spearmanr(z[ok], self.top_pp_um[ok]).correlation if ok.sum() > 2 else math.nan
            out["spearman_logdec_vs_top_pp"] = float(rho)
        return out

    def save(self, path) -> None:
        np.savez(path, x=self.x, y=self.y, x_name=self.x_name, y_name=self.y_name, speed_rpm=self.speed_rpm,
                 station=self.station, wall_s=self.wall_s, settings_json=dumps_strict(self.settings), **self.metrics,
                 **{f"pp_um_at_{int(round(k))}": v for k, v in self.pp_um_at.items()},
                 **({} if self.linear_min_logdec is None else {"linear_min_logdec": self.linear_min_logdec}))

    @classmethod
    def load(cls, path) -> "NonlinearMap":
        """A map written by `save` (plain arrays, no pickles)."""
        from frbenv.model.files import open_npz
        with open_npz(path) as z:
            shape = (len(z["x"]), len(z["y"]))
            metrics = {f: z[f] if f in z.files else np.full(shape, np.nan) for f in FIELDS}   # older files
            pp_at = {float(k[len("pp_um_at_"):]): z[k] for k in z.files if k.startswith("pp_um_at_")}
            lin = z["linear_min_logdec"] if "linear_min_logdec" in z.files else None
            settings = json.loads(str(z["settings_json"])) if "settings_json" in z.files else {}
            wall = float(z["wall_s"]) if "wall_s" in z.files else 0.0
            return cls(x_name=str(z["x_name"]), y_name=str(z["y_name"]), x=z["x"], y=z["y"],
                       speed_rpm=float(z["speed_rpm"]), station=str(z["station"]), metrics=metrics,
                       pp_um_at=pp_at, linear_min_logdec=lin, wall_s=wall, settings=settings)

    def to_csv(self, path) -> None:
        cols = [self.x_name, self.y_name, *FIELDS] + (["linear_min_logdec"] if self.linear_min_logdec is not None
                                                      else [])
        lines = [",".join(cols)]
        for i, xv in enumerate(self.x):
            for j, yv in enumerate(self.y):
                vals = [xv, yv] + [self.metrics[f][i, j] for f in FIELDS]
                if self.linear_min_logdec is not None:
                    vals.append(self.linear_min_logdec[i, j])
                lines.append(",".join(f"{v:.6g}" for v in vals))
        from pathlib import Path
        Path(path).write_text("\n".join(lines) + "\n")


def nonlinear_map(design: Design, x, y, *, x_name: str = "inner", y_name: str = "outer",
                  speed_rpm: float | None = None, station: str | None = None, fractions=SWEEP_FRACTIONS,
                  unbalance_scale: float = 0.0, criticality: bool = False, with_linear: bool = True,
                  workers: int | None = None, dask=None, progress: bool = False, store=None, settled=None,
                  report: str = "last") -> NonlinearMap:
    """Nonlinear map of ``design`` over ``x`` × ``y`` of the parameters ``x_name``, ``y_name``
    (module docstring); top speed ``speed_rpm`` (default the design's), ``fractions`` of it swept;
    ``settled`` (SettledSettings) and ``report`` as `steady_point`'s.
    ``store``: every point persists in the evaluation store as its row finishes, under the steady
    point metrics' one key (frbenv.model.identity.steady_point_spec, shared with the environments'
    "steady" fidelity and ``frb optimize --fidelity steady``), and stored points are read back.

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    x, y : array_like
        The axes' values (clearances as multipliers of the nominal).
    x_name, y_name : str
        Parameters of `frbenv.model.parameters` (default: inner and outer clearance).
    speed_rpm : float, optional
        The top speed, rpm.
    station : str, optional
        Default: the compressor nose, else the first station.
    fractions, unbalance_scale, criticality, settled, report
        As `steady_point`'s.
    with_linear : bool
        Also the linear screen's map (`frbenv.linear.logdec_map`) on the same grid.
    workers, dask, progress
        Rows in worker processes or on Dask (frbenv.infra.parallel), a progress bar.
    store : path or EvaluationStore, optional
        Above.

    Returns
    -------
    NonlinearMap

    Raises
    ------
    InputError
        An unknown or empty axis, no floating ring bearings, an unknown station, bad ``fractions``
        or ``report``.
    """
    from frbenv.infra.parallel import run_tasks
    from frbenv.model.errors import InputError
    from frbenv.model.parameters import PARAMETERS, apply_parameters
    from frbenv.nonlinear.result import default_station
    t0 = time.perf_counter()
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    for name, arr in ((x_name, x), (y_name, y)):
        if name not in PARAMETERS:
            raise InputError(f"unknown map axis {name!r} (known: {', '.join(PARAMETERS)})")
        if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)):
            raise InputError(f"map axis {name!r} must be a non-empty 1-D array of finite values")
        for v in (arr.min(), arr.max()):
            apply_parameters(design, {name: float(v)})
    if not design.floating_ring_bearings:
        raise InputError(f"design {design.name!r} has no floating ring bearings: no nonlinear map")
    top = float(design.max_speed_rpm if speed_rpm is None else real(speed_rpm, "speed_rpm", low=0.0,
                                                                     low_open=True))
    station = station or default_station(design.stations)
    if station not in design.stations:
        raise InputError(f"station {station!r} is not a station of {design.name!r}")
    fractions = _fractions(fractions)
    from frbenv.bifurcation.settled import SettledSettings
    settled = SettledSettings() if settled is None else settled
    report = _report(report)
    tasks = [(design, x_name, y_name, float(xv), [float(v) for v in y], top, station, fractions,
              float(unbalance_scale), bool(criticality), settled, report) for xv in x]
    desc = f"nonlinear map {len(x)}x{len(y)}"
    if store is None:
        rows = run_tasks(_row, tasks, workers=workers, dask=dask, progress=progress, desc=desc)
    else:
        from frbenv.infra.campaign import run_row_campaign
        from frbenv.infra.keys import design_hash as settings_hash
        settings = {"source": STEADY_METRICS_VERSION, "speed_rpm": top, "station": station,
                    "fractions": list(fractions), "unbalance_scale": float(unbalance_scale),
                    "criticality": bool(criticality), "settled": settled.as_dict(), "report": report}
        if report == "range":                 # the run-down's version names the campaign too
            settings["rundown"] = _rundown_key()

        def keys(task):    # one key per point: the steady point metrics' own (envs, frb optimize)
            return [steady_point_key(design, {x_name: task[3], y_name: yv}, top, station=station,
                                     fractions=fractions, unbalance_scale=float(unbalance_scale),
                                     criticality=bool(criticality), settled=settled, report=report)
                    for yv in task[4]]
        grid = {"settings": settings, x_name: x.tolist(), y_name: y.tolist()}
        rows = run_row_campaign(f"steady-map-{design.hash[:12]}-{settings_hash(grid)[:8]}", tasks, _row, store,
                                keys_fn=keys, workers=workers, dask=dask, method="grid", settings=settings,
                                progress=progress, desc=desc)
    metrics = {f: np.array([[p[f] for p in row] for row in rows], dtype=float) for f in FIELDS}
    speeds = rows[0][0]["speeds_rpm"]
    pp_at = {s: np.array([[p["pp_um"][k] for p in row] for row in rows]) for k, s in enumerate(speeds)}
    lin = None
    if with_linear:
        from frbenv.linear import logdec_map
        lin = logdec_map(design, speed_rpm=top, x_name=x_name, y_name=y_name, x=x, y=y).min_logdec
    return NonlinearMap(x_name=x_name, y_name=y_name, x=x, y=y, speed_rpm=top, station=station,
                        metrics=metrics, pp_um_at=pp_at, linear_min_logdec=lin, wall_s=time.perf_counter() - t0,
                        settings={"version": STEADY_METRICS_VERSION, "fractions": list(fractions),
                                  "unbalance_scale": float(unbalance_scale), "criticality": bool(criticality),
                                  "settled": settled.as_dict(), "report": report,
                                  **({"rundown": _rundown_key()} if report == "range" else {})})
