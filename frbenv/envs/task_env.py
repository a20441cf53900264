"""The benchmark tasks as Gymnasium environments: ``gym.make("frbenv/SteadyContextual-v0")``.

One environment class for every task (`frbenv.evaluation.tasks.TASKS`): a
`ClearanceDesignEnv` (one-shot design, a contextual bandit) made
with the task's rotor, design space and metric, whose ``reset`` draws one of the task's fixed
contexts (``split="train"``, the default, or ``"heldout"``) with ``self.np_random``, and whose
reward is the task's value at ``fidelity``:

* ``"tabular"`` (steady tasks' default): the shipped reference table interpolated (through the
  objective's surrogate fidelity, `TabularSurrogate`):
  microseconds a step, so 10⁵–10⁶ steps take minutes;
* ``"steady"`` or ``"linear"``: the metric computed live (seconds or milliseconds a step:
  benchmarks/RESULTS.md, section "Costs and accuracies that docstrings quoted"), ``"live"`` meaning the task's own metric.

The reward is the same on both (the live environment's raw reward: −A / amplitude_ref_m, or the
contact penalty −10 where infeasible; the min log dec on linear tasks). ``info["task"]`` adds the
task's view of the step: ``value``, ``uncertainty``, ``feasible``, ``nominal_cost_s``, the
regret against the context's reference and the normalised score (0 random, 1 optimum). The
bearing geometry of ClearanceDesign-v0's ``info["design"]`` is left out (it costs more than a
tabular step): ``env.unwrapped.objective.physical_design(info["parameters"], info["context"])``.
"""
from __future__ import annotations

import numpy as np

from frbenv.envs.design_env import ClearanceDesignEnv
from frbenv.envs.vector import ClearanceDesignVectorEnv

__all__ = ["TaskDesignEnv", "TaskDesignVectorEnv"]

class TaskDesignEnv(ClearanceDesignEnv):
    """One benchmark task (module docstring) as a one-shot design environment.

    Arguments: ``task`` (the id; the registered ids pass their own), ``fidelity`` (None: the task's
    default, "tabular" where it has one), ``split`` ("train" or "heldout": the contexts ``reset``
    draws from), ``store`` (live evaluations kept and shared), and the keyword arguments of
    `ClearanceDesignEnv` that do not redefine the task (``cache_size``,
    ``blas_threads``, ``warm_up``, ``render_mode``, ``reward_scale``, ``reward_offset``).
    Observation: the context on [−1, 1] (its ranges: 90-120 °C, 176-220 krpm, 0.25-1.0; all 0 for a
    one-context task). Action: the design on [−1, 1] per parameter (its bounds)."""

    _FIXED = ("design", "fidelity", "design_space", "context", "steady", "surrogate", "surrogate_inputs",
              "surrogate_kappa", "speeds", "family", "band_hz", "tolerance", "power_weight", "power_budget",
              "runup", "nonlinear", "bearing_type", "thermal", "pressure_torque")

    def __init__(self, task: str = "frbenv/Steady2D-v0", *, fidelity: str | None = None, split: str = "train",
                 store=None, **kwargs):
        from frbenv.evaluation.tasks.problem import TabularSurrogate, Task
        from frbenv.evaluation.tasks.specs import CONTEXT_RANGES, rotor
        clash = sorted(set(kwargs) & set(self._FIXED))
        if clash:
            raise ValueError(f"{task}: the task fixes {clash}; make frbenv/ClearanceDesign-v0 to choose them")
        self.task = Task(task, store=store)
        spec = self.task.spec
        self.split_name = split
        self.task.split(split)                                  # unknown split: refused here
        fid = self.task.resolve_fidelity(fidelity)
        self.task_fidelity = fid
        ctx = (dict(CONTEXT_RANGES) if spec.contextual else dict(spec.contexts[0]))
        kw = {"design": rotor(spec.rotor), "design_space": self.task.design_space, "context": ctx, "store": store}
        if fid == "tabular":
            sur = TabularSurrogate(self.task)
            kw.update(fidelity="surrogate", surrogate=sur, surrogate_inputs=sur.input_names_)
        elif fid == "steady":
            kw.update(fidelity="steady", steady=dict(spec.steady))
        else:
            kw.update(fidelity="linear")
        super().__init__(**kw, **kwargs)

    def _sample_context(self, options):
        if options and options.get("context") is not None:
            ctx = super()._sample_context(options)
            if self.task_fidelity == "tabular":
                self.task.table.context_index(ctx)             # a context off the table: refused at reset
            return ctx
        ctxs = self.task.split(self.split_name)
        return dict(ctxs[int(self.np_random.integers(len(ctxs)))])

    def _finish_step(self, pending, ev: dict):
        obs, reward, terminated, truncated, info = super()._finish_step(pending, ev)
        values = pending[0]
        x = [values[n] for n in self.task.names]
        if self.task_fidelity == "tabular":
            res = self.task.objective(x, "tabular", self._context)
        else:                                               # the step's own evaluation, not a second one
            res = {"value": float(ev["raw"]), "feasible": not ev["terminated"] or self.task.spec.metric == "linear"}
            steady = ev["metrics"].get("steady")
            if steady is not None:
                from frbenv.evaluation.steady import steady_amplitude
                got = steady_amplitude(steady, self.objective.steady.over)
                res["uncertainty"] = np.nan if got is None else got[1] * 1e-6 / self.objective.amplitude_ref_m
            else:
                res["uncertainty"] = 0.0
        info["task"] = {"id": self.task.id, "value": res["value"], "uncertainty": res["uncertainty"],
                        "feasible": res["feasible"], "nominal_cost_s": self.task.nominal_cost_s(self.task_fidelity),
                        **self._scores(res["value"])}
        return obs, reward, terminated, truncated, info

    def _step_info(self, values: dict, ev: dict, clipped: bool) -> dict:
        """ClearanceEnvBase's step info without ``design`` (module docstring)."""
        from frbenv.envs.info import uniform_metrics
        return {"parameters": dict(values), "context": dict(self._context), "fidelity": self.fidelity,
                "reward_raw": ev["raw"], "objective": ev["objective"],
                "metrics": uniform_metrics(ev["metrics"], self._ring_bearings()), "cost_s": ev["cost_s"],
                "action_clipped": clipped}

    def _scores(self, value: float) -> dict:
        try:
            return {"regret": self.task.regret(value, self._context),
                    "normalised_score": self.task.normalised_score(value, self._context)}
        except ValueError:                                  # a context of options= off the reference
            return {"regret": np.nan, "normalised_score": np.nan}

    def close(self):
        self.task.close()
        super().close()


class TaskDesignVectorEnv(ClearanceDesignVectorEnv):
    """N `TaskDesignEnv` in one batched evaluation per step (frbenv.envs.vector; the
    tabular fidelity looks the whole batch up at once)."""

    single_cls = TaskDesignEnv
