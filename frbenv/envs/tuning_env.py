"""``frbenv/ClearanceTuning-v0``: iterative tuning of the floating ring bearings."""
from __future__ import annotations

import copy
import math
from typing import Mapping

import gymnasium as gym
import numpy as np

from frbenv.envs.base import ClearanceEnvBase
from frbenv.envs.info import uniform_linear
from frbenv.evaluation.spaces import FAMILIES, nominal_values

LOGDEC_OBS_SCALE = 2.0    # observation of a log dec δ: tanh(δ / 2)
N_MODES = 3               # least stable modes in the observation


def feature_names() -> tuple[str, ...]:
    names = ["min_logdec"]
    for k in range(1, N_MODES + 1):
        names += [f"mode{k}_frequency_ratio", f"mode{k}_logdec"]
    names += [f"limiting_{f}" for f in FAMILIES]
    names.append("power_log_ratio")
    return tuple(names)


def linear_features(linear: Mapping, power_ref_w: float) -> np.ndarray:
    """Observation features in [−1, 1] from linear point metrics (see ClearanceTuningEnv)."""
    out = [math.tanh(linear["min_logdec"] / LOGDEC_OBS_SCALE)]
    modes = list(linear["least_stable"])
    for k in range(N_MODES):
        if k < len(modes):
            ratio, logdec, _ = modes[k]
            out += [2.0 * min(max(ratio, 0.0), 1.0) - 1.0, math.tanh(logdec / LOGDEC_OBS_SCALE)]
        else:
            out += [-1.0, 1.0]          # no such mode: zero frequency ratio, fully damped
    out += [1.0 if linear["limiting_family"] == f else 0.0 for f in FAMILIES]
    p = linear["power_loss_w"]
    out.append(math.tanh(math.log(p / power_ref_w)) if p > 0 and power_ref_w > 0 else 0.0)
    return np.asarray(out)


class ClearanceTuningEnv(ClearanceEnvBase):
    """Iterative tuning of a turbocharger rotor's floating ring bearings.

    ## Description
    The agent starts from a design and moves it step by step through the design space (by
    default the inner and outer clearance multipliers of both bearings over the paper's domain),
    seeing the current design, the linear modal features of the last evaluation and the operating
    context. The reward of each step is the objective at the new design (same analyses as the
    CLI; fidelities and terms as in `ClearanceDesignEnv` and `frbenv.evaluation.objective`).

    ## Action Space
    ``Box(-1, 1, (d,), float32)``: a bounded move. The design's [−1, 1] coordinates u (its range
    mapped linearly) become ``clip(u + max_step · a, −1, 1)``; with the default max_step = 0.25 one
    step moves a parameter by at most 1/8 of its range. Out-of-range actions are clipped to
    [−1, 1] (``info["action_clipped"]``); NaN or ±inf raise ``ValueError`` (shape and dtype checked
    as in `ClearanceDesignEnv`).

    | index | meaning                            | unit | min | max |
    |-------|------------------------------------|------|-----|-----|
    | 0     | move of the inner clearance mult.  | –    | −1  | 1   |
    | 1     | move of the outer clearance mult.  | –    | −1  | 1   |

    ## Observation Space
    ``Box(-1, 1, (d + 12 + c,), float32)``; names in ``env.unwrapped.observation_names``:

    | index      | meaning                                                       | unit | mapping to [−1, 1]          |
    |------------|---------------------------------------------------------------|------|-----------------------------|
    | 0 … d−1    | current design parameters                                     | –/°C | linear over their ranges    |
    | d          | min log dec (linear, top speed)                               | –    | tanh(δ / 2)                 |
    | d+1, d+2   | least stable mode: frequency / running speed, log dec         | –    | 2·clip(r, 0, 1) − 1, tanh(δ/2) |
    | d+3 … d+6  | 2nd and 3rd least stable modes, the same (absent: −1, +1)     | –    | as above                    |
    | d+7 … d+10 | limiting family one-hot: cylindrical, conical, bending, ring  | –    | 0 or 1                      |
    | d+11       | friction power vs the nominal design at this context          | –    | tanh(ln(P / P_ref))         |
    | d+12 …     | context: oil inlet temperature, top speed, unbalance scale    | °C, rpm, – | linear over their ranges |

    The features always come from the linear screen at the top speed (also for the nonlinear and
    surrogate fidelities, whose ``cost_s`` then includes it), so policies transfer between
    fidelities.

    ## Rewards
    The objective at the new design, exactly as in `ClearanceDesignEnv` (negative on the
    baseline at 220 krpm: every design is linearly unstable there; larger is better).

    ## Starting State
    Context as in `ClearanceDesignEnv`. Design: ``start="random"`` (uniform over the design
    space, ``self.np_random``), ``"nominal"`` (the design's own values, clipped into the space),
    ``"centre"``, or a mapping {name: value}; ``reset(options={"design": ...})`` overrides it for one
    episode. ``reset`` evaluates the linear features of the start design (its ``info`` has them and
    their ``cost_s``), not the reward.

    ## Episode End
    Terminated when a nonlinear run-up touches a film (contact penalty) or diverges; truncated by
    ``TimeLimit`` after ``max_episode_steps`` (20 by default; ``gym.make(..., max_episode_steps=50)``).

    ## Arguments
    Those of `ClearanceDesignEnv`, and:

    | name | type | default | meaning |
    |------|------|---------|---------|
    | max_step | float | 0.25 | largest move per step in [−1, 1] coordinates |
    | start | "random", "nominal", "centre" or {name: value} | "random" | start design |

    ``gym.make("frbenv/ClearanceTuning-v0", fidelity="linear", max_episode_steps=20)``

    ## Vector version
    ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", ...)``:
    `frbenv.envs.vector.ClearanceTuningVectorEnv`, the N actions of a step evaluated in one
    ``Objective.evaluate_batch`` call (autoreset ``NEXT_STEP``; docs/rl.md).

    ## Version History
    * v0: initial release

    Examples
    --------
    >>> env = ClearanceTuningEnv(context="nominal")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, env.action_space.shape
    ((17,), (2,))
    >>> obs, reward, terminated, truncated, info = env.step([0.5, -0.5])   # one bounded move
    >>> sorted(info["parameters"]), terminated, truncated
    (['inner', 'outer'], False, False)
    """

    _needs_linear = True          # the observation's features: the linear screen at the top speed

    def __init__(self, *, max_step: float = 0.25, start="random", **kwargs):
        if isinstance(max_step, bool) or not isinstance(max_step, (int, float)) or not math.isfinite(max_step) \
                or not 0 < max_step <= 2:
            raise ValueError(f"max_step must be a number in (0, 2], got {max_step!r}")
        super().__init__(**kwargs)
        self.max_step = float(max_step)
        self.start = start
        self._check_start(start, "start")
        self.observation_names = (tuple(f"design:{n}" for n in self.design_space.names) + feature_names()
                                  + tuple(f"context:{n}" for n in self.context_space.names))
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(len(self.observation_names),), dtype=np.float32)
        self._u: np.ndarray | None = None
        self._features: np.ndarray | None = None
        self._terminated = False
        self._trajectory_values: list = []

    def _check_start(self, start, where: str) -> None:
        if isinstance(start, str):
            if start not in ("random", "nominal", "centre"):
                raise ValueError(f"{where} must be 'random', 'nominal', 'centre' or a mapping, got {start!r}")
            return
        if not isinstance(start, Mapping):
            raise TypeError(f"{where} must be 'random', 'nominal', 'centre' or a mapping, got {type(start).__name__}")
        for name, value in start.items():
            if name not in self.design_space.names:
                raise ValueError(f"{where}: {name!r} is not a design parameter ({', '.join(self.design_space.names)})")
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(float(value)) or not self.design_space.contains(name, float(value)):
                i = self.design_space.names.index(name)
                raise ValueError(f"{where}[{name!r}] must be a number in [{self.design_space.low[i]:g}, "
                                 f"{self.design_space.high[i]:g}], got {value!r}")
        missing = set(self.design_space.names) - set(start)
        if missing:
            raise ValueError(f"{where} lacks design parameter(s) {sorted(missing)}")

    def _start_unit(self, start) -> np.ndarray:
        space = self.design_space
        if isinstance(start, Mapping):
            return space.to_unit(start)
        if start == "random":
            return self.np_random.uniform(-1.0, 1.0, size=space.dim)
        if start == "nominal":
            return space.to_unit(nominal_values(self.objective.design, space))
        return np.zeros(space.dim)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        start = self.start
        self._check_options(options, ("context", "design"))
        if options and options.get("design") is not None:
            start = options["design"]
            self._check_start(start, "options['design']")
        self._context = self._sample_context(options)
        self._u = np.asarray(self._start_unit(start), dtype=float)
        values = self.design_space.from_unit(self._u)
        lin, cost = self._linear_state(values)
        self._terminated = False
        self._trajectory_values = [values]
        info = {"design": self.objective.physical_design(values, self._context), "parameters": dict(values),
                "context": dict(self._context), "fidelity": self.fidelity, "metrics": {"linear": uniform_linear(lin)},
                "cost_s": cost}
        return self._obs(), info

    def _linear_state(self, values) -> tuple[dict, float]:
        obj = self.objective
        full = obj.full_values(values, self._context)
        p = obj.linear_point(full, self._context["speed_rpm"])
        p_ref, c_ref = obj.power_reference_w(self._context)
        self._features = linear_features(p, p_ref)
        return copy.deepcopy({k: v for k, v in p.items() if k != "cost_s"}), p["cost_s"] + c_ref

    def _obs(self) -> np.ndarray:
        obs = np.concatenate([self._u, self._features, self._context_obs()])
        return np.clip(obs, -1.0, 1.0).astype(np.float32)

    def step(self, action):
        pending = self._begin_step(action)
        values, context, need_linear = self._request(pending)
        return self._finish_step(pending, self.objective.evaluate(values, context, need_linear=need_linear))

    # one step in three parts, so that frbenv.envs.vector evaluates N of them in one batch
    def _begin_step(self, action) -> tuple:
        """Check the action (no state changes): (new unit coordinates, values, clipped)."""
        if self._u is None or self._terminated:
            raise RuntimeError("the episode has ended: call reset() first")
        a, clipped = self._check_action(action)
        u = np.clip(self._u + self.max_step * a, -1.0, 1.0)
        return u, self.design_space.from_unit(u), clipped

    def _request(self, pending) -> tuple:
        """(values, context, need_linear) of the evaluation behind this step."""
        return pending[1], self._context, True

    def _finish_step(self, pending, ev: dict):
        self._u, values, clipped = pending
        p_ref, _ = self.objective.power_reference_w(self._context)
        lin = ev["metrics"]["linear"]
        self._features = linear_features(lin, p_ref)
        self._terminated = ev["terminated"]
        self._history.append((dict(values), ev["reward"]))
        self._trajectory_values.append(values)
        info = self._step_info(values, ev, clipped)
        return self._obs(), float(ev["reward"]), bool(ev["terminated"]), False, info

    def _current_values(self):
        return None if self._u is None else self.design_space.from_unit(self._u)

    def _trajectory(self) -> list:
        return list(self._trajectory_values)
