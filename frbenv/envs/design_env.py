"""``frbenv/ClearanceDesign-v0``: one-shot contextual design of the floating ring bearings."""
from __future__ import annotations

import numpy as np
import gymnasium as gym

from frbenv.envs.base import ClearanceEnvBase


class ClearanceDesignEnv(ClearanceEnvBase):
    """One-shot contextual design of a turbocharger rotor's floating ring bearings.

    ## Description
    Each episode is one design decision. ``reset`` draws an operating context (oil inlet
    temperature, top speed, unbalance scale); the agent answers with one point of the design
    space (by default the inner and outer clearance multipliers of both bearings over the paper's
    domain); the reward is the objective of that design at that context, computed by the same
    analyses as the CLI (linear stability, a nonlinear run-up, or a surrogate: see
    `frbenv.evaluation.objective`). A contextual bandit: the observation never depends on the action.

    ## Action Space
    ``Box(-1, 1, (d,), float32)``, one entry per design parameter, mapped linearly onto its range
    (−1 → low, +1 → high). Out-of-range entries are clipped to [−1, 1] (``info["action_clipped"]``);
    NaN or ±inf, or any shape but (d,) (nothing is reshaped), raise ``ValueError``; bool, complex
    or non-numeric actions ``TypeError`` (frbenv.envs.checks.check_action). Default (d = 2):

    | index | meaning                     | unit | min (a = −1) | max (a = +1) |
    |-------|-----------------------------|------|--------------|--------------|
    | 0     | inner clearance multiplier  | –    | 0.78         | 1.65         |
    | 1     | outer clearance multiplier  | –    | 0.84         | 1.40         |

    Optional parameters (``design_space``): ``inner_length``, ``outer_length`` (multipliers,
    0.8–1.2), ``ring_radius_ratio`` (ring outer radius / journal radius, 1.5–2.1),
    ``inlet_temperature_c`` (°C, 80–130; it then leaves the context).

    ## Observation Space
    ``Box(-1, 1, (c,), float32)``: the context, each variable mapped linearly from its range onto
    [−1, 1] (0 for a fixed variable). Default (c = 3):

    | index | meaning                 | unit | range (→ −1 … +1)               |
    |-------|-------------------------|------|---------------------------------|
    | 0     | oil inlet temperature   | °C   | 90 … 120                        |
    | 1     | top speed               | rpm  | 0.8 … 1.0 × the design's max    |
    | 2     | unbalance scale         | –    | 0.25 … 1.0 (× design unbalance) |

    ## Rewards
    ``reward_scale · raw + reward_offset`` (identity by default; an affine normalisation
    option, never applied silently), ``raw`` by fidelity:

    * ``linear``: minimum log decrement at the top speed (or the worst over ``speeds``, or of one
      ``family``), capped at 10. The physics is harsh: on the baseline at 220 krpm every design is
      linearly unstable (≈ −2 to −3, a cylindrical forward whirl near 100–130 Hz), so rewards are
      negative; larger is better.
    * ``runup`` (deprecated name ``nonlinear``): −A / amplitude_ref − subsync_weight · S from a short
      run-up over the top 10 % of the speed (A the orbit size at the compressor nose, S the
      sub-synchronous energy share); a film contact (or a diverged run) gives ``contact_penalty`` =
      −10 and ``terminated``.
    * ``steady``: −A / amplitude_ref with A the settled whirl's orbit size at the top speed, a converged
      measurement (frbenv.evaluation.steady); a contact, a numerical stop or an unsettled whirl gives
      ``contact_penalty`` and ``terminated``.
    * ``surrogate``: ``mean − surrogate_kappa · std`` of ``surrogate.predict``.

    minus ``power_weight · (P/P_ref − 1)`` and ``power_budget_penalty · max(0, P/B − 1)`` for the
    bearings' friction power P against the nominal design's P_ref (budget B) at the same context;
    with ``tolerance``, the worst over the tolerance box's corners and centre.

    ## Starting State
    The context is drawn uniformly from its ranges with ``self.np_random`` (seeded by
    ``reset(seed=...)``); ``reset(options={"context": {"speed_rpm": 210_000}})`` fixes variables for
    that episode (inside the ranges).

    ## Episode End
    Terminated after the one step (``terminated=True``); never truncated. Stepping again before
    ``reset`` raises ``RuntimeError``.

    ``info`` of ``step``: ``design`` (bearing geometry in SI and oil temperature), ``parameters``,
    ``context``, ``fidelity``, ``reward_raw``, ``objective``, ``metrics`` (linear point metrics,
    run-up metrics, surrogate mean/std, power terms, tolerance points), ``cost_s`` (wall time of
    the evaluations behind the reward when they were computed, also for a cached result: the
    process's actual spending is ``env.unwrapped.objective.stats``), ``action_clipped``. The
    metrics keep one structure whatever the outcome (e.g. ``metrics["runup"]["contact"]`` always
    a dict with an ``occurred`` flag, NaN where there is no value: `frbenv.envs.info`), so
    Gymnasium's vector environments merge the infos of a batch.

    Made with arguments a step could not run, the environment refuses them at once
    (`frbenv.envs.checks`): top speeds above the design's bounded-work limit (min(3 ×
    max_speed_rpm, 500 krpm), as the ``frb`` commands) or too low for the model at the fidelity,
    a ``tolerance`` that leaves the parameters' domain; options the fidelity ignores give an
    `IgnoredOptionWarning`.

    ## Arguments
    | name | type | default | meaning |
    |------|------|---------|---------|
    | design | Design, path or None | None | machine; None: the embedded baseline turbocharger |
    | fidelity | str | "linear" | "linear", "runup", "steady" or "surrogate" ("nonlinear": deprecated name of "runup") |
    | design_space | names or {name: (lo, hi) or None} | inner, outer | design parameters (frbenv.model.parameters) |
    | context | None, "nominal" or {name: (lo, hi) or value} | None | context ranges; a value fixes it |
    | speeds | sequence of float | (1.0,) | linear: fractions of the top speed, worst counts |
    | family | str or None | None | linear: one mode family only |
    | band_hz | (lo, hi) or None | None | modes counted (None: 1 Hz to running speed) |
    | power_weight | float | 0.0 | weight of (P/P_ref − 1) |
    | power_budget | None, "nominal" or W | None | friction power budget B |
    | power_budget_penalty | float | 10.0 | penalty per unit of relative excess over B |
    | tolerance | None, float or {name: half-width} | None | worst case over the tolerance box |
    | surrogate | object with predict(X, return_std=True) | None | for fidelity="surrogate" |
    | surrogate_inputs | sequence of names or None | None | columns of X (default: input_names_ or the design parameters) |
    | surrogate_kappa | float | 0.0 | reward = mean − kappa · std |
    | runup | dict or RunupSettings | None | run-up settings (frbenv.evaluation.reward_runup.RunupSettings; ``nonlinear=``: deprecated name) |
    | reward_scale, reward_offset | float | 1.0, 0.0 | affine normalisation of the reward |
    | cache_size | int | 4096 | in-process LRU entries per kind of evaluation |
    | store | path, EvaluationStore or None | None | shared SQLite store of evaluations (linear points under the key shared with maps and frb optimize) |
    | blas_threads | int or None | 1 | BLAS threads during evaluations (None: leave alone) |
    | pressure_torque | bool | True | pressure torques in the ring torque balance, linear model and run-ups alike |
    | warm_up | bool | True | load the numba kernels when the env is made |
    | render_mode | "rgb_array" or None | None | draws the design space |
    | render_map_grid | int | 0 | ≥ 2: render() computes a linear log-dec map of this grid |

    ``gym.make("frbenv/ClearanceDesign-v0", fidelity="linear", context="nominal")``

    ## Vector version
    ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", ...)``:
    `frbenv.envs.vector.ClearanceDesignVectorEnv`, the N actions of a step evaluated in one
    ``Objective.evaluate_batch`` call (autoreset ``NEXT_STEP``; docs/rl.md).

    ## Version History
    * v0: initial release

    Examples
    --------
    >>> env = ClearanceDesignEnv(context="nominal")        # fidelity "linear", the context fixed
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step([0.0, 0.0])    # the middle of the domain
    >>> round(info["parameters"]["inner"], 3), round(float(reward), 1), terminated   # min log dec, 220 krpm
    (1.215, -2.6, True)
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.observation_space = gym.spaces.Box(-1.0, 1.0, shape=(self.context_space.dim,), dtype=np.float32)
        self.observation_names = tuple(f"context:{n}" for n in self.context_space.names)
        self._done = True
        self._last: dict | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._check_options(options, ("context",))
        self._context = self._sample_context(options)
        self._done = False
        self._last = None
        return self._obs(), {"context": dict(self._context)}

    def _obs(self) -> np.ndarray:
        return np.clip(self._context_obs(), -1.0, 1.0).astype(np.float32)

    def step(self, action):
        pending = self._begin_step(action)
        values, context, need_linear = self._request(pending)
        return self._finish_step(pending, self.objective.evaluate(values, context, need_linear=need_linear))

    # one step in three parts, so that frbenv.envs.vector evaluates N of them in one batch
    def _begin_step(self, action) -> tuple:
        """Check the action (no state changes): (values, clipped)."""
        if self._context is None or self._done:
            raise RuntimeError("the episode has ended (one step per episode): call reset() first")
        a, clipped = self._check_action(action)
        return self.design_space.from_unit(a), clipped

    def _request(self, pending) -> tuple:
        """(values, context, need_linear) of the evaluation behind this step."""
        return pending[0], self._context, False

    def _finish_step(self, pending, ev: dict):
        values, clipped = pending
        self._done = True
        self._last = values
        self._history.append((dict(values), ev["reward"]))
        info = self._step_info(values, ev, clipped)
        return self._obs(), float(ev["reward"]), True, False, info

    def _current_values(self):
        return self._last
