"""What both clearance environments share: arguments, context sampling, actions, rendering."""
from __future__ import annotations

import collections
import math
from typing import Mapping

import gymnasium as gym
import numpy as np

from frbenv.envs.checks import check_action, check_context, check_fidelity_options, check_tolerance
from frbenv.envs.info import uniform_metrics
from frbenv.evaluation.objective import Objective
from frbenv.evaluation.runtime import warm_up as _warm_up
from frbenv.evaluation.spaces import (CONTEXT_NAMES, Box, canonical_fidelity, context_space, design_space,
                                      resolve_design)
from frbenv.model.limits import speed_limit_text

HISTORY_SIZE = 2000     # evaluated points kept for render()


class ClearanceEnvBase(gym.Env):
    """Shared machinery of `ClearanceDesignEnv` and `ClearanceTuningEnv`.

    Arguments are documented in the subclasses' ``## Arguments`` tables.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    #: the observation needs the linear screen at the top speed (checked at make: check_context)
    _needs_linear = False

    def __init__(self, *, design=None, fidelity: str = "linear", design_space=None, context=None,
                 speeds=(1.0,), family=None, band_hz=None, power_weight: float = 0.0, power_budget=None,
                 power_budget_penalty: float = 10.0, tolerance=None, surrogate=None, surrogate_inputs=None,
                 surrogate_kappa: float = 0.0, runup=None, reward_scale: float = 1.0,
                 reward_offset: float = 0.0, cache_size: int = 4096, store=None, blas_threads: int | None = 1,
                 warm_up: bool = True, render_mode: str | None = None, render_map_grid: int = 0,
                 pressure_torque: bool = True, steady=None, bearing_type: str | None = None,
                 thermal: str | None = None, nonlinear=None):
        if nonlinear is not None:            # the deprecated name of runup=
            if runup is not None:
                raise ValueError("give the run-up settings as runup= (nonlinear= is its deprecated name), not both")
            import warnings
            warnings.warn("nonlinear= is deprecated: the run-up settings are runup=", DeprecationWarning,
                          stacklevel=2)
            runup = nonlinear
        fidelity = canonical_fidelity(fidelity)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if isinstance(render_map_grid, bool) or not isinstance(render_map_grid, int) or render_map_grid < 0 \
                or render_map_grid == 1:
            raise ValueError(f"render_map_grid must be 0 (no map) or an integer >= 2, got {render_map_grid!r}")
        self.render_mode = render_mode
        self.render_map_grid = render_map_grid
        from frbenv.model.variants import with_bearing_options
        base = with_bearing_options(resolve_design(design), bearing_type=bearing_type, thermal=thermal)
        design_space_box = _design_space(design_space)
        self.design_space: Box = design_space_box
        self.context_space: Box = context_space(context, base, design_space_box)
        self.objective = Objective(base, design_space_box, fidelity=fidelity, speeds=speeds, family=family,
                                   band_hz=band_hz, power_weight=power_weight, power_budget=power_budget,
                                   power_budget_penalty=power_budget_penalty, tolerance=tolerance,
                                   surrogate=surrogate, surrogate_inputs=surrogate_inputs,
                                   surrogate_kappa=surrogate_kappa, runup=runup,
                                   reward_scale=reward_scale, reward_offset=reward_offset,
                                   cache_size=cache_size, store=store, blas_threads=blas_threads,
                                   pressure_torque=pressure_torque, steady=steady,
                                   bearing_type=bearing_type, thermal=thermal)
        try:                # frbenv.envs.checks: nothing a step could fail on is left to the step
            check_fidelity_options(fidelity, speeds=speeds, family=family, runup=runup, steady=steady,
                                   surrogate=surrogate, surrogate_inputs=surrogate_inputs,
                                   surrogate_kappa=surrogate_kappa)
            check_tolerance(self.objective)
            check_context(self.objective, self.context_space, needs_linear=self._needs_linear)
        except BaseException:
            self.objective.close()
            raise
        self.fidelity = fidelity
        d = design_space_box.dim
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(d,), dtype=np.float32)
        if warm_up:
            _warm_up(fidelity)
        self._context: dict[str, float] | None = None
        self._history: collections.deque = collections.deque(maxlen=HISTORY_SIZE)
        self._map = None          # (key, LogDecMap, context) of the last compute_map()

    # ------------------------------------------------------------------ context
    def _sample_context(self, options: Mapping | None) -> dict[str, float]:
        box = self.context_space
        fixed = {}
        if options:
            given = options.get("context")
            if given is not None:
                if not isinstance(given, Mapping):
                    raise TypeError(f"options['context'] must be a mapping, got {type(given).__name__}")
                for name, value in given.items():
                    if name not in box.names:
                        raise ValueError(f"options['context']: {name!r} is not a context variable of this "
                                         f"environment ({', '.join(box.names)})")
                    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) \
                            or not math.isfinite(float(value)):
                        raise ValueError(f"options['context'][{name!r}] must be a finite number, got {value!r}")
                    if not box.contains(name, float(value)):
                        i = box.names.index(name)
                        limit = (f" (top speeds up to {speed_limit_text(self.objective.design)})"
                                 if name == "speed_rpm" else "")
                        raise ValueError(f"options['context'][{name!r}] = {value!r} is outside this environment's "
                                         f"range [{box.low[i]:g}, {box.high[i]:g}]; widen it with "
                                         f"context=...{limit}")
                    fixed[name] = float(value)
        out = {}
        for name, lo, hi in zip(box.names, box.low, box.high):
            if name in fixed:
                out[name] = fixed[name]
            elif hi > lo:
                out[name] = float(self.np_random.uniform(lo, hi))
            else:
                out[name] = lo
        return out

    def _context_obs(self) -> np.ndarray:
        return self.context_space.to_unit(self._context)

    # ------------------------------------------------------------------ actions
    def _check_options(self, options: Mapping | None, allowed: tuple[str, ...]) -> None:
        """Refuse unknown ``reset(options=...)`` keys instead of ignoring them."""
        if options is None:
            return
        if not isinstance(options, Mapping):
            raise TypeError(f"options must be a mapping or None, got {type(options).__name__}")
        unknown = sorted(set(options) - set(allowed))
        if unknown:
            raise ValueError(f"reset(options=...): unknown key(s) {unknown}; this environment takes "
                             f"{', '.join(repr(k) for k in allowed)}")

    def _check_action(self, action) -> tuple[np.ndarray, bool]:
        a = check_action(action, self.action_space.shape)
        clipped = np.clip(a, -1.0, 1.0)
        return clipped, bool(np.any(clipped != a))

    def _step_info(self, values: dict, ev: dict, clipped: bool) -> dict:
        return {"design": self.objective.physical_design(values, self._context),
                "parameters": dict(values), "context": dict(self._context), "fidelity": self.fidelity,
                "reward_raw": ev["raw"], "objective": ev["objective"],
                "metrics": uniform_metrics(ev["metrics"], self._ring_bearings()),
                "cost_s": ev["cost_s"], "action_clipped": clipped}

    def _ring_bearings(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.objective.design.floating_ring_bearings)

    # ------------------------------------------------------------------ rendering
    def compute_map(self, grid: int = 21, *, values: Mapping[str, float] | None = None):
        """Linear log-dec map (frbenv.linear.logdec_map) over the first two design parameters at the
        current context (other parameters at ``values`` or at the current design); kept for render()."""
        from frbenv.linear import logdec_map
        from frbenv.linear.system import LinearModel
        from frbenv.model.parameters import apply_parameters
        if self.design_space.dim < 2:
            raise ValueError("compute_map needs a design space of at least two parameters")
        if isinstance(grid, bool) or not isinstance(grid, int) or grid < 2:
            raise ValueError(f"grid must be an integer >= 2, got {grid!r}")
        if self._context is None:
            raise RuntimeError("call reset() before compute_map()")
        space = self.design_space
        current = dict(values) if values is not None else (self._current_values() or {})
        xn, yn = space.names[0], space.names[1]
        others = {n: float(current[n]) for n in space.names[2:] if n in current}
        if "inlet_temperature_c" not in space.names:
            others["inlet_temperature_c"] = self._context["inlet_temperature_c"]
        key = (grid, tuple(sorted(others.items())), self._context["speed_rpm"])
        if self._map is None or self._map[0] != key:
            base = apply_parameters(self.objective.design, others)
            m = logdec_map(base, x_name=xn, y_name=yn, x=np.linspace(space.low[0], space.high[0], grid),
                           y=np.linspace(space.low[1], space.high[1], grid), speed_rpm=self._context["speed_rpm"],
                           band_hz=self.objective.band_hz,
                           model=None if self.objective.pressure_torque else LinearModel(pressure_torque=False))
            self._map = (key, m, dict(self._context))
        return self._map[1]

    def _current_values(self) -> dict | None:
        return None

    def _trajectory(self) -> list:
        return []

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; make the env with render_mode='rgb_array'")
            return None
        from frbenv.envs.render import design_space_frame
        current = self._current_values()
        lmap = None
        if self.render_map_grid and self._context is not None and self.design_space.dim >= 2:
            lmap = self.compute_map(self.render_map_grid)
        elif self._map is not None and self._map[2] == self._context:
            lmap = self._map[1]         # a map computed by compute_map() at this context
        ctx = self._context or {}
        title = f"{self.objective.design.name}, {self.fidelity}"
        if "speed_rpm" in ctx:
            title += f", {ctx['speed_rpm'] / 1000:.0f} krpm"
        if "inlet_temperature_c" in ctx:
            title += f", {ctx['inlet_temperature_c']:.0f} °C"
        return design_space_frame(self.design_space, history=list(self._history), trajectory=self._trajectory(),
                                  current=current, logdec_map=lmap, title=title)

    def close(self):
        self.objective.close()
        super().close()


def _design_space(spec) -> Box:
    return spec if isinstance(spec, Box) else design_space(spec)


__all__ = ["ClearanceEnvBase", "CONTEXT_NAMES"]
