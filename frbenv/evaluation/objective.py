"""Objective of the frbenv environments (no Gymnasium here); its spaces are in
`frbenv.evaluation.spaces`.

The environments in `frbenv.envs` are thin Gymnasium shells around `Objective`, which
maps a point of the design space and an operating context to a reward through the same analysis
functions as the CLI (`frbenv.linear.evaluate_point`, `frbenv.nonlinear.runup.simulate`,
`frbenv.signal.spectra`). Search loops that do not want Gymnasium can use it directly::

    >>> from frbenv.evaluation.objective import Objective, design_space
    >>> obj = Objective(load_design(), design_space(None))              # doctest: +SKIP
    >>> obj.evaluate({"inner": 1.2, "outer": 1.1},
    ...              {"inlet_temperature_c": 105.0, "speed_rpm": 220_000.0, "unbalance_scale": 1.0})

Objective (``raw``; the reward is ``reward_scale · raw + reward_offset``, default the identity)
---------------------------------------------------------------------------------------------------
``value`` of one design at one context, by fidelity (each metric's strategy, settings, value and store
key: `frbenv.evaluation.metrics`):

* ``linear``: the minimum log decrement (modes in the band, default 1 Hz to running speed) at the
  context's top speed; with ``speeds`` = fractions of the top speed, the worst over those speeds;
  with ``family`` ("cylindrical", "conical", "bending", "ring"), that family's minimum only (a
  family with no mode in the band counts as `LOGDEC_CAP`). Capped at `LOGDEC_CAP`.
  Negative = linearly unstable; on the baseline at 220 krpm every design is (about −2 to −3).
* ``runup`` (deprecated name ``nonlinear``): a short run-up
  (`RunupSettings`, ``runup=``; default 0.3 s from 0.9 × to 1 × the
  top speed, at the context's unbalance scale); after discarding the first third, with A the orbit
  size (`frbenv.signal.orbit.orbit_size`, the one definition: the largest over 36 directions of
  the 99 % range, about the drifting centre `frbenv.signal.envelope.quasi_static`) at the
  station and S the sub-synchronous share of the whirl energy (`frbenv.signal.spectra.waterfall`
  of x + iy, both whirl directions; S = energy with floor·f_rot < |f| ≤ 0.9 f_rot over energy with
  |f| > floor·f_rot, floor = 0.05)::

      value = −A / amplitude_ref_m − subsync_weight · S

  amplitude_ref_m defaults to 2 (c_i + c_o) of the design's first floating ring bearing at nominal
  clearances (120 µm on the baseline). A film contact (eccentricity ≥ the run-up's contact limit,
  0.98) or a diverged integration gives ``raw = contact_penalty`` (default −10) and ends the episode
  (``terminated``).
* ``steady``: −A / amplitude_ref_m with A the settled whirl's orbit size at the station at the top
  speed (or its largest over the sweep), from `frbenv.bifurcation.maps.steady_point`
  (`SteadySettings`, module frbenv.evaluation.steady); a contact,
  a numerical stop on the sweep or a whirl that has not settled is infeasible:
  ``raw = contact_penalty``, ``terminated``.
* ``surrogate``: ``mean − surrogate_kappa · std`` of ``surrogate.predict(X, return_std=True)``, X one
  row of the ``surrogate_inputs`` (design parameters and/or context names, in their units; default
  the surrogate's ``input_names_`` when they are all known names, else the design parameters).

Friction power P (all films, from the linear equilibrium at the top speed), against the nominal
design's P_ref at the same context (its design parameters at their nominal values: multipliers 1,
the design's ring radius ratio; the context's oil temperature)::

    raw = value − power_weight · (P / P_ref − 1) − power_budget_penalty · max(0, P / B − 1)

with B = ``power_budget`` (W, or "nominal" = P_ref; None: no constraint term). With ``tolerance``
(half-widths of a box around the design, in each parameter's units), raw is the worst over the
box's corners and centre; contact at any of them ends the episode.
"""
from __future__ import annotations

import copy
import itertools
import math
import os
import time
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from frbenv.evaluation.metrics import METRICS
from frbenv.evaluation.reward_runup import RUNUP_REWARD_VERSION, RunupSettings
from frbenv.evaluation.runtime import _LRU, warm_up
from frbenv.infra.threads import blas_limit
from frbenv.evaluation.spaces import (CONTEXT_NAMES, FAMILIES, FIDELITIES, LOGDEC_CAP, Box, _finite, _range,
                                      canonical_fidelity, context_space, design_space, nominal_values,
                                      resolve_design)
from frbenv.model.design import Design, FloatingRingBearing
from frbenv.model.parameters import apply_parameters

__all__ = ["CONTEXT_NAMES", "ENV_METRICS_VERSION", "FIDELITIES", "FAMILIES", "LOGDEC_CAP", "Box",
           "NonlinearSettings", "Objective", "RunupSettings", "context_space", "design_space", "nominal_values",
           "resolve_design", "warm_up"]

#: the run-up reward's store version under its old name (frbenv.evaluation.reward_runup)
ENV_METRICS_VERSION = RUNUP_REWARD_VERSION
#: the run-up settings under their old name
NonlinearSettings = RunupSettings


def _point_dict(p) -> dict:
    """PointMetrics as plain data (lists, not tuples)."""
    return {"min_logdec": float(p.min_logdec),
            "family_min_logdec": {k: float(v) for k, v in p.family_min_logdec.items()},
            "limiting_family": str(p.limiting_family),
            "limiting_frequency_hz": float(p.limiting_frequency_hz),
            "power_loss_w": float(p.power_loss_w),
            "least_stable": [[float(r), float(d), str(f)] for r, d, f in p.least_stable]}


# --------------------------------------------------------------------------------------------
# the objective
# --------------------------------------------------------------------------------------------
class Objective:
    """Reward of one design at one operating context, at one fidelity (module docstring).

    Identical evaluations are computed once: linear points, run-ups and surrogate predictions
    are kept in an in-process LRU cache of ``cache_size`` entries each and, with ``store`` (a path
    or `frbenv.infra.store.EvaluationStore`), in the shared SQLite store (linear points and
    run-ups). A result's ``cost_s`` is the wall time it took when it was computed, also when it
    comes from a cache; `stats` counts what this process actually computed and spent.

    Parameters
    ----------
    design : Design, path or None
        The machine (None: the embedded baseline); it needs a floating ring bearing.
    space : Box
        The design space (`design_space`): its parameters are the keys of ``values``.
    fidelity : {"linear", "runup", "steady", "surrogate"}
        The metric behind the reward (module docstring; "nonlinear": deprecated name of "runup").
    speeds, family, band_hz, power_weight, power_budget, power_budget_penalty, tolerance : optional
        As the environment's arguments of the same names (`frbenv.envs.ClearanceDesignEnv`, its
        Arguments table).
    surrogate, surrogate_inputs, surrogate_kappa, runup, steady, reward_scale, reward_offset : optional
        As the environment's.
    cache_size, store, blas_threads, pressure_torque, bearing_type, thermal : optional
        As the environment's.
    nonlinear : optional
        Deprecated name of ``runup``.

    Raises
    ------
    TypeError, ValueError
        An argument of the wrong type or value; the message names it.

    Examples
    --------
    >>> from frbenv import load_design
    >>> obj = Objective(load_design(), design_space(None))       # linear: min log dec at the top speed
    >>> out = obj.evaluate({"inner": 1.2, "outer": 1.1},
    ...                    {"inlet_temperature_c": 105.0, "speed_rpm": 220_000.0, "unbalance_scale": 1.0})
    >>> round(out["reward"], 1), out["terminated"]
    (-2.6, False)
    """

    def __init__(self, design, space: Box, *, fidelity: str = "linear", speeds: Sequence[float] = (1.0,),
                 family: str | None = None, band_hz: tuple[float, float] | None = None,
                 power_weight: float = 0.0, power_budget: float | str | None = None,
                 power_budget_penalty: float = 10.0, tolerance=None, surrogate=None,
                 surrogate_inputs: Sequence[str] | None = None, surrogate_kappa: float = 0.0,
                 runup=None, reward_scale: float = 1.0, reward_offset: float = 0.0,
                 cache_size: int = 4096, store=None, blas_threads: int | None = 1,
                 pressure_torque: bool = True, steady=None, bearing_type: str | None = None,
                 thermal: str | None = None, nonlinear=None):
        from frbenv.model.variants import with_bearing_options
        #: bearing options as settings (frbenv.model.variants): every ring bearing floating or
        #: semi-floating, the lumped thermal model on or off (None: as the design has it)
        self.bearing_options = {k: v for k, v in (("bearing_type", bearing_type), ("thermal", thermal))
                                if v is not None}
        self.design = with_bearing_options(resolve_design(design), bearing_type=bearing_type, thermal=thermal)
        if type(pressure_torque).__name__ not in ("bool", "bool_"):
            raise TypeError(f"pressure_torque must be a bool, got {type(pressure_torque).__name__} "
                            f"{pressure_torque!r}")
        #: the ring torque balance with (True) or without its pressure torques, in the linear model
        #: and the run-ups alike (LinearModel.pressure_torque, simulate(pressure_torque=))
        self.pressure_torque = bool(pressure_torque)
        if not isinstance(space, Box):
            raise TypeError(f"space must be a Box (frbenv.evaluation.spaces.design_space), got {type(space).__name__}")
        self.space = space
        fidelity = canonical_fidelity(fidelity)
        self.fidelity = fidelity
        #: the fidelity's metric strategy (frbenv.evaluation.metrics)
        self.metric = METRICS[fidelity]
        if not isinstance(speeds, (list, tuple, np.ndarray)):
            raise TypeError(f"speeds must be a sequence of fractions of the top speed, got {speeds!r}")
        speeds = tuple(_finite("speeds", s) for s in speeds)
        if not speeds or not all(0 < s <= 1.0 for s in speeds):
            raise ValueError(f"speeds must be fractions of the top speed in (0, 1], got {speeds!r}")
        self.speeds = tuple(sorted(set(speeds)))
        if family is not None and family not in FAMILIES:
            raise ValueError(f"family must be None or one of {FAMILIES}, got {family!r}")
        self.family = family
        if band_hz is not None:
            lo, hi = _range("band_hz", band_hz)
            if not 0 <= lo < hi:
                raise ValueError(f"band_hz must satisfy 0 <= low < high, got {band_hz!r}")
            band_hz = (lo, hi)
        self.band_hz = band_hz
        self.power_weight = _finite("power_weight", power_weight)
        if isinstance(power_budget, str):
            if power_budget != "nominal":
                raise ValueError(f"power_budget must be None, 'nominal' or a power in W, got {power_budget!r}")
        elif power_budget is not None and not _finite("power_budget", power_budget) > 0:
            raise ValueError(f"power_budget must be > 0 W, got {power_budget!r}")
        self.power_budget = power_budget
        self.power_budget_penalty = _finite("power_budget_penalty", power_budget_penalty)
        if self.power_budget_penalty < 0:       # a negative penalty would turn a violation into a bonus
            raise ValueError(f"power_budget_penalty must be >= 0, got {power_budget_penalty!r}")
        self.tolerance = self._tolerance(tolerance)
        if nonlinear is not None:
            if runup is not None:
                raise ValueError("give the run-up settings as runup= (nonlinear= is its deprecated name), not both")
            import warnings
            warnings.warn("Objective(nonlinear=) is deprecated: the run-up settings are runup=",
                          DeprecationWarning, stacklevel=2)
            runup = nonlinear
        #: the run-up reward's settings (frbenv.evaluation.reward_runup.RunupSettings)
        self.runup_settings = RunupSettings.from_any(runup)
        if "pressure_torque" in self.runup_settings.runup:
            raise ValueError("runup settings' runup must not set pressure_torque; give pressure_torque= to the "
                             "objective (or environment): it applies to the linear model and the run-ups alike")
        if self.runup_settings.amplitude_ref_m is None:
            b = self.design.floating_ring_bearings[0]
            self.amplitude_ref_m = 2.0 * (b.inner_clearance_m + b.outer_clearance_m)
        else:
            self.amplitude_ref_m = float(self.runup_settings.amplitude_ref_m)
        from frbenv.evaluation.steady import SteadySettings
        self.steady = SteadySettings.from_any(steady)
        if fidelity == "runup":
            self.design.station_node(self.runup_settings.station)       # unknown station: ValueError now
        if fidelity == "steady":
            if self.steady.station not in self.design.stations:
                raise ValueError(f"steady station {self.steady.station!r} is not a station of {self.design.name!r} "
                                 f"({', '.join(self.design.stations)})")
            if not self.pressure_torque:
                raise ValueError("the steady fidelity runs with the pressure torques on (the sweep's model); "
                                 "pressure_torque=False applies to the linear and run-up fidelities")
        self.surrogate = surrogate
        self.surrogate_kappa = _finite("surrogate_kappa", surrogate_kappa)
        self.surrogate_inputs = self._surrogate_inputs(surrogate, surrogate_inputs) if fidelity == "surrogate" else ()
        self.reward_scale = _finite("reward_scale", reward_scale)
        self.reward_offset = _finite("reward_offset", reward_offset)
        if self.reward_scale == 0:
            raise ValueError("reward_scale must not be 0")
        if isinstance(cache_size, bool) or not isinstance(cache_size, (int, np.integer)) or cache_size < 0:
            raise ValueError(f"cache_size must be an integer >= 0, got {cache_size!r}")
        if blas_threads is not None and (isinstance(blas_threads, bool) or not isinstance(blas_threads, int)
                                         or blas_threads < 1):
            raise ValueError(f"blas_threads must be None or an integer >= 1, got {blas_threads!r}")
        self.blas_threads = blas_threads
        self._linear_cache = _LRU(int(cache_size))
        self._runup_cache = _LRU(int(cache_size))
        self._steady_cache = _LRU(int(cache_size))
        self._predict_cache = _LRU(int(cache_size))
        self._frozen = None
        self._store, self._own_store = self._open_store(store)
        self.stats = {"computed": 0, "cache_hits": 0, "store_hits": 0, "wall_s": 0.0}

    # ------------------------------------------------------------------ configuration checks
    def _tolerance(self, tolerance) -> tuple[float, ...]:
        if tolerance is None:
            return ()
        if isinstance(tolerance, Mapping):
            unknown = set(tolerance) - set(self.space.names)
            if unknown:
                raise ValueError(f"tolerance: {sorted(unknown)} are not design parameters of this "
                                 f"environment ({', '.join(self.space.names)})")
            tol = tuple(_finite(f"tolerance[{n!r}]", tolerance.get(n, 0.0)) for n in self.space.names)
        else:
            tol = (_finite("tolerance", tolerance),) * self.space.dim
        if any(t < 0 for t in tol):
            raise ValueError(f"tolerance half-widths must be >= 0, got {tol!r}")
        return tol if any(t > 0 for t in tol) else ()

    def _surrogate_inputs(self, surrogate, inputs) -> tuple[str, ...]:
        if surrogate is None:
            raise ValueError("fidelity='surrogate' needs surrogate=<an object with predict(X, return_std=True)>")
        if not callable(getattr(surrogate, "predict", None)):
            raise TypeError(f"surrogate must have a predict(X, return_std=True) method, "
                            f"got {type(surrogate).__name__}")
        known = set(self.space.names) | set(CONTEXT_NAMES)
        if inputs is None:
            names = getattr(surrogate, "input_names_", None)
            inputs = tuple(names) if names is not None and set(names) <= known else self.space.names
        inputs = tuple(inputs)
        bad = [n for n in inputs if n not in known]
        if bad or not inputs:
            raise ValueError(f"surrogate_inputs must name design parameters or context variables "
                             f"({', '.join(sorted(known))}), got {inputs!r}")
        n_in = getattr(surrogate, "n_features_in_", None)
        if n_in is not None and int(n_in) != len(inputs):
            raise ValueError(f"the surrogate takes {n_in} inputs but surrogate_inputs has {len(inputs)}: {inputs!r}")
        return inputs

    @staticmethod
    def _open_store(store):
        if store is None:
            return None, False
        from frbenv.infra.store import EvaluationStore
        if isinstance(store, EvaluationStore):
            return store, False
        if isinstance(store, (str, os.PathLike)):
            return EvaluationStore(store), True
        raise TypeError(f"store must be None, a path or an EvaluationStore, got {type(store).__name__}")

    def close(self) -> None:
        if self._store is not None and self._own_store:
            self._store.close()
        self._store = None

    @property
    def settings(self) -> dict:
        """What defines the reward (JSON-able)."""
        return {"fidelity": self.fidelity, "design": self.design.name, "design_hash": self.design.hash,
                "design_space": self.space.as_dict(), "speeds": list(self.speeds), "family": self.family,
                "band_hz": None if self.band_hz is None else list(self.band_hz),
                "power_weight": self.power_weight, "power_budget": self.power_budget,
                "power_budget_penalty": self.power_budget_penalty,
                "tolerance": list(self.tolerance) or None,
                "runup": self.runup_settings.as_dict() if self.fidelity == "runup" else None,
                "amplitude_ref_m": self.amplitude_ref_m if self.fidelity in ("runup", "steady") else None,
                **({"steady": self.steady.as_dict()} if self.fidelity == "steady" else {}),
                **self.bearing_options,
                "surrogate_inputs": list(self.surrogate_inputs) or None,
                "surrogate_kappa": self.surrogate_kappa if self.fidelity == "surrogate" else None,
                "reward_scale": self.reward_scale, "reward_offset": self.reward_offset,
                **self._torque_key()}

    # ------------------------------------------------------------------ unit evaluations
    def full_values(self, values: Mapping[str, float], context: Mapping[str, float]) -> dict[str, float]:
        """The design parameters of an evaluation: ``values`` of the design space, and the oil inlet
        temperature from ``context`` unless the space sets it."""
        full = {n: float(values[n]) for n in self.space.names}
        if "inlet_temperature_c" not in full:
            full["inlet_temperature_c"] = float(context["inlet_temperature_c"])
        return full

    @property
    def nonlinear(self) -> RunupSettings:
        """Deprecated name of `runup_settings`."""
        import warnings
        warnings.warn("Objective.nonlinear is deprecated: the run-up settings are Objective.runup_settings",
                      DeprecationWarning, stacklevel=2)
        return self.runup_settings

    def cached(self, cache: str | _LRU, key, compute: Callable[[], dict], store_args=None) -> dict:
        """The metrics under ``key`` in the in-memory ``cache`` (a name of `cache`), else in the
        store under ``store_args``, else ``compute()``d (its wall time as ``cost_s``) and kept in both."""
        cache = self.cache(cache) if isinstance(cache, str) else cache
        hit = cache.get(key)
        if hit is not None:
            self.stats["cache_hits"] += 1
            return hit
        computed = []

        def timed():
            t0 = time.perf_counter()
            with blas_limit(self.blas_threads):
                out = compute()
            out["cost_s"] = time.perf_counter() - t0
            computed.append(out["cost_s"])
            return out

        t0 = time.perf_counter()
        out = self._stored(store_args) if self._store is not None and store_args is not None else None
        if out is None:
            out = timed()
            if self._store is not None and store_args is not None:
                out = self.store_put(store_args, out)
        if computed:
            self.stats["computed"] += 1
        else:
            self.stats["store_hits"] += 1
        self.stats["wall_s"] += time.perf_counter() - t0
        cache.put(key, out)
        return out

    def _stored(self, store_args) -> dict | None:
        """The stored metrics of ``store_args`` with the record's ``cost_s``, or None. The store
        keeps metrics without ``cost_s`` (a column of its own): records written by maps and
        ``frb optimize`` under the same key are read the same way."""
        from frbenv.infra.keys import evaluation_key
        rec = self._store.get(evaluation_key(*store_args))
        if rec is None:
            return None
        out = dict(rec.metrics)
        out["cost_s"] = float(rec.cost_s or 0.0)
        return out

    @property
    def store(self):
        """The evaluation store (frbenv.infra.store.EvaluationStore) or None."""
        return self._store

    def cache(self, metric: str):
        """The in-memory cache (an LRU with ``get``/``put``/``size``) of ``metric``: "linear",
        "runup", "steady" or "predict" (the surrogate)."""
        caches = {"linear": self._linear_cache, "runup": self._runup_cache, "steady": self._steady_cache,
                  "predict": self._predict_cache}
        if metric not in caches:
            raise ValueError(f"metric must be one of {sorted(caches)}, got {metric!r}")
        return caches[metric]

    def store_put(self, store_args, out: dict) -> dict:
        """Put the metrics ``out`` (their ``cost_s`` as the record's cost) under the key triple
        ``store_args``; returns them as the store gives them back (JSON round trip), ``cost_s`` kept."""
        from frbenv.infra.keys import roundtrip
        metrics = {k: v for k, v in out.items() if k != "cost_s"}
        self._store.put(*store_args, metrics, cost_s=out["cost_s"])
        return {**roundtrip(metrics), "cost_s": out["cost_s"]}

    def _frozen_rotor(self):
        """The speed- and film-independent part of the linear model (frbenv.linear.system.prepare),
        assembled once: no design parameter (frbenv.model.parameters: film clearances and lengths, ring
        radius, oil temperature) enters it, as logdec_map's rows also use."""
        if self._frozen is None:
            from frbenv.linear.system import prepare
            self._frozen = prepare(self.design)
        return self._frozen

    def linear_point(self, full: Mapping[str, float], speed_rpm: float) -> dict:
        """Linear metrics (frbenv.linear.evaluate_point) of the design with ``full`` parameter
        values at ``speed_rpm``, as a dict with ``cost_s``."""
        from frbenv.linear import evaluate_point
        full = dict(full)
        key = (tuple(sorted(full.items())), float(speed_rpm), self.band_hz)
        from frbenv.linear.system import LinearModel
        model = None if self.pressure_torque else LinearModel(pressure_torque=False)

        def compute():
            return _point_dict(evaluate_point(self.design, full, float(speed_rpm), band_hz=self.band_hz,
                                              frozen=self._frozen_rotor(), model=model))
        store_args = None
        if self._store is not None:       # the one key of the linear point metrics (frbenv.model.identity)
            from frbenv.model.identity import linear_point_spec
            store_args = linear_point_spec(self.design, full, float(speed_rpm), band_hz=self.band_hz,
                                           model=model or LinearModel())
        return self.cached(self._linear_cache, key, compute, store_args)

    def runup(self, full: Mapping[str, float], top_rpm: float, unbalance_scale: float) -> dict:
        """Run-up metrics (module docstring) of the design with ``full`` parameter values."""
        return self.cached(self._runup_cache, *self.runup_request(full, top_rpm, unbalance_scale))

    def runup_request(self, full: Mapping[str, float], top_rpm: float, unbalance_scale: float) -> tuple:
        """(cache key, compute function, store key or None) of `runup` (frbenv.evaluation.batch
        runs the compute functions of a batch on threads)."""
        full = dict(full)
        s = self.runup_settings
        start_rpm = (1.0 - s.band_fraction) * top_rpm
        key = (tuple(sorted(full.items())), float(top_rpm), float(unbalance_scale))

        def compute():
            return self._compute_runup(apply_parameters(self.design, full), start_rpm, float(top_rpm),
                                       float(unbalance_scale))
        store_args = None
        if self._store is not None:
            from frbenv.evaluation.reward_runup import runup_reward_key
            store_args = runup_reward_key(apply_parameters(self.design, full), s, start_rpm, float(top_rpm),
                                          float(unbalance_scale), amplitude_ref_m=self.amplitude_ref_m,
                                          pressure_torque=self.pressure_torque)
        return key, compute, store_args

    def steady_point(self, full: Mapping[str, float], top_rpm: float, unbalance_scale: float) -> dict:
        """Steady point metrics (frbenv.bifurcation.maps.steady_point) of the design with ``full``
        parameter values swept to ``top_rpm``, under their one store key."""
        return self.cached(self._steady_cache, *self.steady_request(full, top_rpm, unbalance_scale))

    def steady_request(self, full: Mapping[str, float], top_rpm: float, unbalance_scale: float) -> tuple:
        """(cache key, compute function, store key or None) of `steady_point`."""
        from frbenv.bifurcation.maps import steady_point, steady_point_key
        full = dict(full)
        s = self.steady
        key = (tuple(sorted(full.items())), float(top_rpm), float(unbalance_scale))
        kw = dict(station=s.station, fractions=s.fractions, unbalance_scale=float(unbalance_scale),
                  criticality=s.criticality, settled=s.settled, report=s.report)

        def compute():
            return steady_point(self.design, full, float(top_rpm), **kw)
        store_args = None if self._store is None else steady_point_key(self.design, full, float(top_rpm), **kw)
        return key, compute, store_args

    def _torque_key(self) -> dict:
        """The pressure-torque switch in a store key: only when off (the keys of the default stay)."""
        return {} if self.pressure_torque else {"pressure_torque": False}

    def _compute_runup(self, point: Design, start_rpm: float, stop_rpm: float, unbalance_scale: float) -> dict:
        from frbenv.evaluation.reward_runup import runup_reward
        return runup_reward(point, self.runup_settings, start_rpm, stop_rpm, unbalance_scale,
                            amplitude_ref_m=self.amplitude_ref_m, pressure_torque=self.pressure_torque)

    def predict(self, x: Sequence[float]) -> dict:
        """Surrogate mean and std at one input row ``x`` (in ``surrogate_inputs`` order)."""
        key = tuple(float(v) for v in x)

        def compute():
            out = self.surrogate.predict(np.asarray([key], dtype=float), return_std=True)
            try:
                mean, std = out
            except (TypeError, ValueError):
                raise TypeError("surrogate.predict(X, return_std=True) must return (mean, std)") from None
            mean, std = float(np.ravel(mean)[0]), float(np.ravel(std)[0])
            if not (math.isfinite(mean) and math.isfinite(std)):
                raise ValueError(f"the surrogate returned a non-finite prediction at "
                                 f"{dict(zip(self.surrogate_inputs, key))}: mean {mean!r}, std {std!r}")
            return {"mean": mean, "std": std}
        return self.cached(self._predict_cache, key, compute)

    # ------------------------------------------------------------------ objective
    def power_reference_w(self, context: Mapping[str, float]) -> tuple[float, float]:
        """(P_ref, cost_s): friction power of the nominal design at the context's top speed."""
        nominal = nominal_values(self.design, self.space)
        p = self.linear_point(self.full_values(nominal, context), float(context["speed_rpm"]))
        return p["power_loss_w"], p["cost_s"]

    def uses_power(self) -> bool:
        return self.power_weight != 0.0 or self.power_budget is not None

    def _single(self, values: Mapping[str, float], context: Mapping[str, float], need_linear: bool) -> dict:
        full = self.full_values(values, context)
        top = float(context["speed_rpm"])
        outcome = self.metric.evaluate(self, full, context)      # the fidelity's strategy
        cost = outcome.cost_s
        metrics: dict[str, Any] = dict(outcome.metrics)
        linear_top = outcome.linear_top
        contact = outcome.value is None
        value = self.metric.penalty(self) if contact else outcome.value
        if linear_top is None and (need_linear or self.uses_power()):
            linear_top = self.linear_point(full, top)
            cost += linear_top["cost_s"]
        raw = value
        if linear_top is not None:
            metrics["linear"] = {k: v for k, v in linear_top.items() if k != "cost_s"}
        if self.uses_power():
            p_ref, c_ref = self.power_reference_w(context)
            cost += c_ref
            p = linear_top["power_loss_w"]
            budget = p_ref if self.power_budget == "nominal" else self.power_budget
            weight_term = self.power_weight * (p / p_ref - 1.0)
            violation = max(0.0, p / budget - 1.0) if budget is not None else 0.0
            metrics["power"] = {"power_loss_w": p, "power_ref_w": p_ref, "power_ratio": p / p_ref,
                                "budget_w": budget, "budget_violation": violation,
                                "penalty": weight_term + self.power_budget_penalty * violation}
            if not contact:
                raw = value - weight_term - self.power_budget_penalty * violation
        return {"raw": float(raw), "objective": float(value), "contact": contact, "metrics": metrics,
                "cost_s": cost}

    def evaluate_batch(self, values, contexts, *, need_linear: bool = False) -> list[dict]:
        """`evaluate` of N designs at N contexts in one call (frbenv.evaluation.batch):
        ``values`` a sequence of {parameter: value} or an (N, d) array in the parameters' units."""
        from frbenv.evaluation.batch import evaluate_batch
        return evaluate_batch(self, values, contexts, need_linear=need_linear)

    def evaluate(self, values: Mapping[str, float], context: Mapping[str, float], *,
                 need_linear: bool = False) -> dict:
        """Reward of the design ``values`` at ``context``.

        Parameters
        ----------
        values : mapping
            ``{parameter: value}`` of every parameter of ``space``, in its units (clearances as
            multipliers of the nominal ones).
        context : mapping
            ``inlet_temperature_c`` (°C), ``speed_rpm`` (the top speed, rpm) and
            ``unbalance_scale`` (× the design's unbalance), those not in the design space.
        need_linear : bool
            Add the linear metrics at the top speed.

        Returns
        -------
        dict
            ``reward`` (float), ``raw`` (before the affine ``reward_scale``/``reward_offset``),
            ``objective`` (the fidelity's value before the power terms), ``terminated`` (contact),
            ``metrics`` (nested dicts, fresh objects), ``cost_s`` (wall time of the evaluations
            behind it when they were computed, s). ``need_linear`` adds the linear metrics at the
            top speed (the observation features of the tuning environment).

        Raises
        ------
        ValueError
            ``values`` or ``context`` lack a name.
        """
        missing = [n for n in self.space.names if n not in values]
        if missing:
            raise ValueError(f"values lack design parameter(s) {missing}")
        missing = [n for n in CONTEXT_NAMES if n not in self.space.names and n not in context]
        if missing:
            raise ValueError(f"context lacks {missing}")
        centre = self._single(values, context, need_linear)
        metrics = centre["metrics"]
        raw, terminated, cost = centre["raw"], centre["contact"], centre["cost_s"]
        if self.tolerance:
            points, raws = [dict(values)], [centre["raw"]]
            for p in self.corners(values):
                res = self._single(p, context, False)
                cost += res["cost_s"]
                terminated = terminated or res["contact"]
                points.append(p)
                raws.append(res["raw"])
            worst = int(np.argmin(raws))
            raw = raws[worst]
            metrics["tolerance"] = {"points": points, "raw": raws, "worst": worst,
                                    "half_widths": dict(zip(self.space.names, self.tolerance))}
        return {"reward": float(self.reward_scale * raw + self.reward_offset), "raw": float(raw),
                "objective": centre["objective"], "terminated": bool(terminated),
                "metrics": copy.deepcopy(metrics), "cost_s": float(cost)}

    def corners(self, values: Mapping[str, float]) -> list[dict]:
        """The tolerance box's corners around ``values`` (none without ``tolerance``)."""
        dims = [i for i, t in enumerate(self.tolerance) if t > 0]
        out = []
        for signs in itertools.product((-1.0, 1.0), repeat=len(dims)) if dims else ():
            p = {n: float(values[n]) for n in self.space.names}
            for i, sgn in zip(dims, signs):
                p[self.space.names[i]] += sgn * self.tolerance[i]
            out.append(p)
        return out

    def physical_design(self, values: Mapping[str, float], context: Mapping[str, float]) -> dict:
        """The design's bearing geometry (SI) and oil inlet temperature at these values."""
        point = apply_parameters(self.design, self.full_values(values, context))
        out: dict[str, Any] = {"name": point.name, "oil_inlet_temperature_c": float(point.oil.inlet_temperature_c),
                               "bearings": {}}
        for b in point.bearings:
            if isinstance(b, FloatingRingBearing):
                out["bearings"][b.name] = {
                    "journal_radius_m": b.journal_radius_m, "inner_clearance_m": b.inner_clearance_m,
                    "outer_clearance_m": b.outer_clearance_m, "inner_length_m": b.inner_length_m,
                    "outer_length_m": b.outer_length_m, "ring_outer_radius_m": b.ring_outer_radius_m,
                    "ring_mass_kg": float(b.ring_mass)}
        return out
