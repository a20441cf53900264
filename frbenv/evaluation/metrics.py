"""The objective's metrics, one strategy per fidelity (`METRICS`), each defined once.

Every metric has a frozen settings object with every number that changes its value, a compute
function, a value function (what an optimiser or an environment is told, None when infeasible) and a
store key built from all the settings' fields with the version kept beside the definition:

=========== ======================================== ===================================== ===========================
fidelity    settings / compute                       value                                 store key (version)
=========== ======================================== ===================================== ===========================
linear      Objective's speeds, family, band;        `linear_value` (capped min log dec)   frbenv.model.identity.
            frbenv.linear.evaluate_point                                                   linear_point_spec
runup       `reward_runup.RunupSettings`;            `reward_runup.runup_value`            `reward_runup.runup_reward_key`
            `reward_runup.runup_reward`
steady      `steady.SteadySettings`;                 `steady.steady_value`                 frbenv.bifurcation.maps.
            frbenv.bifurcation.maps.steady_point                                           steady_point_key
surrogate   the surrogate and ``surrogate_kappa``;   mean − κ · std                        (not stored)
            ``surrogate.predict``
=========== ======================================== ===================================== ===========================

`Objective` dispatches to its fidelity's strategy, and
frbenv.evaluation.batch gathers a batch's unit evaluations through the same strategies' requests.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

from frbenv.evaluation.spaces import LOGDEC_CAP

__all__ = ["METRICS", "LinearMetric", "Outcome", "RunupMetric", "SteadyMetric", "SurrogateMetric",
           "linear_value"]


@dataclass(frozen=True)
class Outcome:
    """One design's metric at one context: ``value`` None when infeasible (the objective then gives
    the fidelity's ``penalty`` and ends the episode); ``metrics`` to merge into the result's metrics;
    ``cost_s`` the wall time of the unit evaluations behind it; ``linear_top`` the linear point at
    the top speed when the metric computed it."""

    value: float | None
    metrics: dict
    cost_s: float
    linear_top: dict | None = None


def linear_value(point: Mapping, family: str | None) -> float:
    """What the linear fidelity is told of one linear point: its min log dec (or ``family``'s; a
    family without a mode in the band counts as the cap), capped at LOGDEC_CAP."""
    v = point["min_logdec"] if family is None else point["family_min_logdec"].get(family, math.inf)
    return min(float(v), LOGDEC_CAP)


class LinearMetric:
    """The linear screen's min log dec, the worst over the objective's ``speeds`` (fractions of the
    top speed)."""

    name = "linear"

    def evaluate(self, obj, full: Mapping[str, float], context: Mapping[str, float]) -> Outcome:
        top = float(context["speed_rpm"])
        by_speed, cost, linear_top = [], 0.0, None
        for f in obj.speeds:
            p = obj.linear_point(full, f * top)
            cost += p["cost_s"]
            by_speed.append([f * top, linear_value(p, obj.family)])
            if f == 1.0:
                linear_top = p
        metrics = {"objective_by_speed_rpm": by_speed} if len(by_speed) > 1 else {}
        return Outcome(min(v for _, v in by_speed), metrics, cost, linear_top)

    def penalty(self, obj) -> float:
        return -LOGDEC_CAP          # never used: a linear point is always feasible


class RunupMetric:
    """A short run-up's reward (frbenv.evaluation.reward_runup)."""

    name = "runup"
    cache = "runup"

    def request(self, obj, full: Mapping[str, float], context: Mapping[str, float]) -> tuple:
        """(cache key, compute function, store key or None) of the design's run-up at ``context``."""
        return obj.runup_request(full, float(context["speed_rpm"]), float(context["unbalance_scale"]))

    def evaluate(self, obj, full, context) -> Outcome:
        from frbenv.evaluation.reward_runup import runup_value
        r = obj.cached(self.cache, *self.request(obj, full, context))
        return Outcome(runup_value(r), {"runup": r}, r["cost_s"])

    def penalty(self, obj) -> float:
        return obj.runup_settings.contact_penalty


class SteadyMetric:
    """The settled whirl of the nonlinear model (frbenv.evaluation.steady)."""

    name = "steady"
    cache = "steady"

    def request(self, obj, full, context) -> tuple:
        return obj.steady_request(full, float(context["speed_rpm"]), obj.steady.scale(context))

    def evaluate(self, obj, full, context) -> Outcome:
        from frbenv.evaluation.steady import steady_value
        r = obj.cached(self.cache, *self.request(obj, full, context))
        return Outcome(steady_value(r, obj.steady, obj.amplitude_ref_m), {"steady": r}, r["cost_s"])

    def penalty(self, obj) -> float:
        return obj.steady.contact_penalty


class SurrogateMetric:
    """A surrogate's prediction: mean − ``surrogate_kappa`` · std."""

    name = "surrogate"

    def evaluate(self, obj, full, context) -> Outcome:
        row = [full[n] if n in full else float(context[n]) for n in obj.surrogate_inputs]
        pr = obj.predict(row)
        metrics = {"surrogate": {"mean": pr["mean"], "std": pr["std"], "inputs": list(obj.surrogate_inputs)}}
        return Outcome(pr["mean"] - obj.surrogate_kappa * pr["std"], metrics, pr["cost_s"])

    def penalty(self, obj) -> float:
        return -LOGDEC_CAP          # never used: a prediction is always feasible


#: the strategy of each fidelity (frbenv.evaluation.spaces.FIDELITIES)
METRICS: dict[str, Callable] = {"linear": LinearMetric(), "runup": RunupMetric(), "steady": SteadyMetric(),
                                "surrogate": SurrogateMetric()}
