"""Training of stable-baselines3 agents (SAC, PPO) on the frbenv environments.

Hyperparameters live in RL-Zoo-style YAML files (``agents/hyperparams/{sac,ppo}.yml``, one entry
per environment id); `train` builds the environment at the requested fidelity, trains with an
``EvalCallback`` (best model saved), wraps the environment in ``VecNormalize`` when the YAML asks
for it (statistics saved next to the model) and seeds everything from one ``seed``::

    >>> from agents.train import train, load_agent
    >>> result = train("sac", "design", "linear", timesteps=3000, seed=0, out="runs/sac")   # doctest: +SKIP
    >>> agent = load_agent(result.model_path)                                             # doctest: +SKIP
    >>> agent.act(obs)                                                                    # doctest: +SKIP

A run directory holds ``model.zip`` (final), ``best_model.zip`` (best EvalCallback mean reward),
``vecnormalize.npz`` / ``best_vecnormalize.npz`` (when normalised), ``surrogate.npz`` (surrogate
fidelity), ``evaluations.npz`` (EvalCallback log) and ``config.json`` (everything needed to rebuild
the environment: algorithm, env id, fidelity, env_kwargs, seed, timesteps, counts and wall time; and
in its ``sb3`` section what a pickle-free load of the model needs). No file of a run is unpickled
when it is read: see `agents.files`.

Surrogate fidelity without a given model: `fit_default_surrogate` evaluates the *linear*
reward of the same environment on a coarse map and fits a `surrogate.GPSurrogate` on it
(inputs: the design parameters and the context variables that vary; see its docstring). Those
linear evaluations are the price of the surrogate and are counted in ``linear_evaluations``.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from frbenv.model.errors import InputError

from .callbacks import _BestNormalizeSaver, _Progress
from .files import RUN_FORMAT, RUN_FORMAT_VERSION, sb3_config
# the hyperparameters (agents.zoo), also importable from here as before (agents.benchmark_rl does)
from .zoo import (ALGOS, ENVS, HYPERPARAMS_DIR, META_KEYS, _check_algo, _normalize_kwargs,
                  _policy_kwargs, env_id, hyperparams)

__all__ = ["ALGOS", "ENVS", "FIDELITIES", "HYPERPARAMS_DIR", "Agent", "TrainResult", "env_id",
           "fit_default_surrogate", "hyperparams", "load_agent", "make_env_fn", "train"]

FIDELITIES = ("linear", "surrogate", "steady")
#: the environments' fidelity behind each training fidelity ("steady": the settled whirl of the
#: nonlinear model, frbenv.evaluation.steady, on the batched vector environment; "nonlinear" its
#: deprecated name, also in the config.json of runs trained before the rename)
ENV_FIDELITY = {"linear": "linear", "surrogate": "surrogate", "steady": "steady", "nonlinear": "steady"}


def training_fidelity(fidelity: str) -> str:
    """The training fidelity's one name: "nonlinear" (deprecated) is "steady", with a DeprecationWarning."""
    if fidelity == "nonlinear":
        import warnings
        warnings.warn("fidelity 'nonlinear' is deprecated: the settled whirl is 'steady'", DeprecationWarning,
                      stacklevel=3)
        return "steady"
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {FIDELITIES}, got {fidelity!r}")
    return fidelity


# --------------------------------------------------------------------------------------------
# environments
# --------------------------------------------------------------------------------------------
def _json_env_kwargs(kwargs: Mapping) -> dict:
    out = {}
    for k, v in kwargs.items():
        if k == "surrogate":
            continue
        json.dumps(v)          # TypeError for a non-JSON argument: say which
        out[k] = v
    return out


def make_env_fn(eid: str, fidelity: str, env_kwargs: Mapping | None = None, surrogate=None):
    """A zero-argument env factory (Monitor-wrapped) for SB3's vector environments.

    Parameters
    ----------
    eid : str
        Gymnasium id (`env_id`).
    fidelity : {"linear", "surrogate", "steady"}
        The training fidelity.
    env_kwargs : mapping, optional
        The environment's arguments.
    surrogate : optional
        Required for ``fidelity="surrogate"``.

    Returns
    -------
    callable
        ``make() -> Monitor(env)``.

    Raises
    ------
    ValueError
        ``fidelity="surrogate"`` without a surrogate.
    """
    from stable_baselines3.common.monitor import Monitor
    import frbenv.envs as fe
    kw = dict(env_kwargs or {})
    kw["fidelity"] = ENV_FIDELITY[fidelity]
    if fidelity == "surrogate":
        if surrogate is None:
            raise ValueError("fidelity 'surrogate' needs a surrogate model")
        kw["surrogate"] = surrogate

    def make():
        return Monitor(fe.make_env(eid, **kw))
    return make


class _LinearCounter:
    """Counts the linear analyses an environment's objective actually computed (cache hits excluded)."""

    def __init__(self):
        self.count = 0
        self.objective = None       # nonlinear fidelity: the vector environment's one Objective

    def attach(self, objective) -> None:
        original = objective.linear_point

        def linear_point(full, speed_rpm):
            before = objective.stats["computed"]
            out = original(full, speed_rpm)
            self.count += objective.stats["computed"] - before
            return out
        objective.linear_point = linear_point


def _vec_env(eid, fidelity, env_kwargs, surrogate, n_envs, seed, counter=None):
    if fidelity == "steady":       # the N designs of a step evaluated on threads in one batch
        from stable_baselines3.common.vec_env import VecMonitor

        from .vecenv import FrbVecEnv
        venv = VecMonitor(FrbVecEnv(eid, int(n_envs), **dict(env_kwargs or {}), fidelity="steady"))
        venv.seed(int(seed))
        venv.action_space.seed(int(seed))
        if counter is not None:
            counter.attach(venv.venv.venv.objective)        # one Objective behind all N environments
            counter.objective = venv.venv.venv.objective
        return venv
    from stable_baselines3.common.vec_env import DummyVecEnv
    venv = DummyVecEnv([make_env_fn(eid, fidelity, env_kwargs, surrogate) for _ in range(int(n_envs))])
    venv.seed(int(seed))
    for k in range(int(n_envs)):
        venv.envs[k].action_space.seed(int(seed) + k)
        if counter is not None:
            counter.attach(venv.envs[k].unwrapped.objective)
    return venv


def _context_box(env_kwargs: Mapping):
    from frbenv.evaluation.spaces import context_space, design_space, resolve_design
    space = design_space(env_kwargs.get("design_space"))
    return space, context_space(env_kwargs.get("context"), resolve_design(env_kwargs.get("design")), space)


def fit_default_surrogate(env_kwargs: Mapping | None = None, *, grid: int | None = None, n_points: int | None = None,
                          seed: int = 0, counter: "_LinearCounter | None" = None):
    """A `surrogate.GPSurrogate` of the environment's *linear* reward, for the surrogate fidelity.

    Inputs: the design parameters, then the context variables that vary and act on the linear
    screen (oil inlet temperature, top speed; the unbalance scale does not). Training data:

    * 2-D design space: a ``grid`` × ``grid`` map (default 6 × 6) of the design space at each of
      3 levels (low, middle, high) of every varying context variable (3 × 3 = 9 maps by default:
      324 linear evaluations);
    * more design parameters: a scrambled Sobol sample of ``n_points`` (default 48 per input)
      over design space × context box.

    The GP is seeded with ``seed``; its metadata records the sample and the fit.

    Parameters
    ----------
    env_kwargs : mapping, optional
        The environment's arguments (design, design space, context, ...).
    grid : int, optional
        Map points per axis (2-D design space).
    n_points : int, optional
        Sobol points (more design parameters).
    seed : int

    Returns
    -------
    (GPSurrogate, int)
        The model and the number of linear evaluations it cost.
    """
    from scipy.stats import qmc
    from surrogate import GPSurrogate
    from frbenv.evaluation.objective import Objective, resolve_design, warm_up
    kw = dict(env_kwargs or {})
    space, ctx = _context_box(kw)
    varying = [n for n, lo, hi in zip(ctx.names, ctx.low, ctx.high) if hi > lo and n != "unbalance_scale"]
    fixed = {n: lo for n, lo, hi in zip(ctx.names, ctx.low, ctx.high)}
    keep = ("speeds", "family", "band_hz", "power_weight", "power_budget", "power_budget_penalty", "tolerance",
            "reward_scale", "reward_offset", "blas_threads", "pressure_torque")
    objective = Objective(resolve_design(kw.get("design")), space, fidelity="linear",
                          **{k: kw[k] for k in keep if k in kw})
    warm_up("linear")
    if counter is not None:
        counter.attach(objective)
    names = list(space.names) + varying
    lo = np.array(list(space.low) + [ctx.low[ctx.names.index(n)] for n in varying])
    hi = np.array(list(space.high) + [ctx.high[ctx.names.index(n)] for n in varying])
    if space.dim <= 2 and n_points is None:
        g = 6 if grid is None else int(grid)
        if g < 2:
            raise ValueError(f"grid must be >= 2, got {g}")
        axes = [np.linspace(a, b, g) for a, b in zip(space.low, space.high)]
        axes += [np.linspace(lo[k], hi[k], 3) for k in range(space.dim, len(names))]
        X = np.array(np.meshgrid(*axes, indexing="ij")).reshape(len(names), -1).T
        how = f"{g}x{g} map at 3 levels of {', '.join(varying) or 'no context'}"
    else:
        n = 48 * len(names) if n_points is None else int(n_points)
        if n < 4:
            raise ValueError(f"n_points must be >= 4, got {n}")
        import warnings
        with warnings.catch_warnings():     # n need not be a power of 2 here: a coarse cover, not an integral
            warnings.simplefilter("ignore", UserWarning)
            U = qmc.Sobol(len(names), scramble=True, seed=int(seed)).random(n)
        X = lo + U * (hi - lo)
        how = f"Sobol sample of {n} points"
    y = np.empty(len(X))
    for i, row in enumerate(X):
        values = dict(zip(names, row))
        context = dict(fixed, **{k: values.pop(k) for k in varying})
        y[i] = objective.evaluate(values, context)["reward"]
    bounds = np.column_stack([lo, np.where(hi > lo, hi, lo + 1.0)])
    import warnings
    from sklearn.exceptions import ConvergenceWarning
    with warnings.catch_warnings():     # a length or signal scale at its bound: expected on a smooth map
        warnings.simplefilter("ignore", ConvergenceWarning)
        model = GPSurrogate(bounds=bounds, input_names=tuple(names), random_state=int(seed)).fit(X, y)
    model.metadata_["source"] = f"frbenv agents default surrogate: linear reward, {how}"
    return model, len(X)


# --------------------------------------------------------------------------------------------
# training
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TrainResult:
    """What `train` wrote and spent.

    Attributes
    ----------
    out_dir, model_path : str
        The run directory and its final ``model.zip``.
    best_model_path, vecnormalize_path : str or None
        ``best_model.zip`` (the EvalCallback's best) and ``vecnormalize.npz``, when written.
    algo, env_id, fidelity : str
        "sac" or "ppo", the Gymnasium id and the training fidelity.
    timesteps, seed : int
    wall_s : float
        Training, evaluations included, s.
    surrogate_fit_s : float
        Fit of the default surrogate, s (0 unless one was fitted).
    linear_evaluations : int
        Linear analyses computed for the training environment and the surrogate fit.
    eval_linear_evaluations : int
        Those of the EvalCallback's environment.
    best_mean_reward : float
        The EvalCallback's best mean reward.
    config : dict
        The run's ``config.json``.
    """

    out_dir: str
    model_path: str
    best_model_path: str | None
    vecnormalize_path: str | None
    algo: str
    env_id: str
    fidelity: str
    timesteps: int
    seed: int
    wall_s: float                       # training (including evaluations), s
    surrogate_fit_s: float              # 0 unless a default surrogate was fitted
    linear_evaluations: int             # linear analyses computed: training env + surrogate fit (not eval env)
    eval_linear_evaluations: int        # computed by the EvalCallback's environment
    best_mean_reward: float
    config: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """The fields as a dict."""
        return asdict(self)


def _set_threads():
    import torch
    if torch.get_num_threads() > 1:
        torch.set_num_threads(1)        # tiny MLPs: extra threads only cost on a shared machine


def _algo_class(algo: str):
    from stable_baselines3 import PPO, SAC
    return {"sac": SAC, "ppo": PPO}[algo]


def train(algo: str = "sac", env: str = "design", fidelity: str = "linear", *, timesteps: int | None = None,
          seed: int = 0, out: str | Path = "frb-out/agent", surrogate=None, env_kwargs: Mapping | None = None,
          overrides: Mapping | None = None, hyperparams_path: str | Path | None = None,
          eval_freq: int | None = None, n_eval_episodes: int | None = None, init_model: str | Path | None = None,
          surrogate_grid: int | None = None, progress: bool = False, callback=None,
          verbose: int = 0, trust_file: bool = False) -> TrainResult:
    """Train ``algo`` ("sac" or "ppo") on ``env`` ("design" or "tuning") at ``fidelity``.

    Needs the ``[rl]`` extra (stable-baselines3, torch). The hyperparameters are the
    RL-Zoo-style YAML entry of the environment (`hyperparams`); the run directory ``out`` gets
    ``model.zip``, ``best_model.zip`` (EvalCallback), the VecNormalize statistics and
    ``config.json`` (read back by `load_agent`).

    Parameters
    ----------
    algo : {"sac", "ppo"}
    env : {"design", "tuning"} or a full Gymnasium id
    fidelity : {"linear", "surrogate", "steady"}
        The reward the policy trains on ("nonlinear": deprecated name of "steady").
    timesteps : int, optional
        Environment steps (default: the YAML's ``n_timesteps``).
    seed : int
        Seeds the algorithm (torch, numpy, Python), the training env (``seed``, ``seed + 1``, ...
        per sub-env) and the evaluation env (``seed + 10_000``).
    surrogate : object with predict(X, return_std=True), str path, or None
        For ``fidelity="surrogate"``; a path is read with `surrogate.load` (data only). None:
        fit `fit_default_surrogate` (its linear evaluations are counted). A GPSurrogate is
        saved to the run directory (``surrogate.npz``); other objects are not saved.
    env_kwargs : mapping, optional
        Environment arguments on top of the YAML's ``env_kwargs`` (JSON-able: they go into config.json).
    overrides : mapping, optional
        Hyperparameters on top of the YAML entry (same keys).
    init_model : path, optional
        Continue training this saved model (fine-tuning; e.g. a surrogate-trained policy on the
        linear fidelity), the ``model.zip``/``best_model.zip`` of a run directory (read with
        `agents.files.load_model`: nothing unpickled); its algorithm must be ``algo``.
        Off-policy models start with an empty replay buffer and collect ``learning_starts`` new
        steps before updating.
    trust_file : bool
        For ``init_model``: see `agents.files.load_model` (runs code from the file).
    out : str or Path
        Run directory.
    hyperparams_path : path, optional
        Another YAML file of hyperparameters (default ``agents/hyperparams/<algo>.yml``).
    eval_freq, n_eval_episodes : int, optional
        EvalCallback schedule (default: the YAML's).
    surrogate_grid : int, optional
        ``grid`` of `fit_default_surrogate`.
    progress : bool
        SB3's progress bar.
    callback : SB3 callback, optional
        Extra callback (after the EvalCallback).
    verbose : int
        SB3's verbosity.

    Returns
    -------
    TrainResult
        Paths written, timesteps, wall time (s), linear evaluations spent and the best mean
        evaluation reward.

    Raises
    ------
    ValueError
        An unknown algorithm, env or fidelity, a seed < 0, timesteps < 1, ``env_kwargs`` setting
        ``fidelity`` or ``surrogate``, or a surrogate without ``fidelity="surrogate"``.
    FileNotFoundError
        No ``init_model`` or hyperparameter file there.
    InputError
        ``init_model`` was trained with another algorithm.
    """
    from stable_baselines3.common.callbacks import CallbackList, EvalCallback
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    algo = _check_algo(algo)
    eid = env_id(env)
    fidelity = training_fidelity(fidelity)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    seed = int(seed)
    hp = hyperparams(algo, eid, hyperparams_path)
    hp.update(dict(overrides or {}))
    n_timesteps = int(hp["n_timesteps"] if timesteps is None else timesteps)
    if n_timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {n_timesteps}")
    kw = dict(hp.get("env_kwargs") or {})
    kw.update(dict(env_kwargs or {}))
    if "fidelity" in kw or "surrogate" in kw:
        raise ValueError("env_kwargs must not set 'fidelity' or 'surrogate' (use the arguments)")
    json_kw = _json_env_kwargs(kw)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    _set_threads()
    set_random_seed(seed)

    counter = _LinearCounter()
    fit_s = 0.0
    surrogate_path = None
    surrogate_note = None
    if fidelity == "surrogate":
        if surrogate is None:
            t0 = time.perf_counter()
            surrogate, _ = fit_default_surrogate(kw, grid=surrogate_grid, seed=seed, counter=counter)
            fit_s = time.perf_counter() - t0
            surrogate_note = surrogate.metadata_.get("source")
        elif isinstance(surrogate, (str, Path)):
            from surrogate import load as load_surrogate
            surrogate = load_surrogate(surrogate)
        from surrogate import GPSurrogate
        if isinstance(surrogate, GPSurrogate):
            surrogate_path = surrogate.save(out / "surrogate.npz")
        else:       # no data-only file format for an arbitrary object: not saved
            surrogate_note = surrogate_note or f"a {type(surrogate).__name__} (not saved with the run)"
    elif surrogate is not None:
        raise ValueError("surrogate is only used with fidelity='surrogate'")

    n_envs = int(hp.get("n_envs", 1))
    if fidelity == "steady":        # one design per thread and step (frbenv.evaluation.batch)
        from frbenv.linear.batch import default_threads
        n_envs = max(n_envs, default_threads())
    venv = _vec_env(eid, fidelity, kw, surrogate, n_envs, seed, counter)
    eval_counter = _LinearCounter()
    eval_env = _vec_env(eid, fidelity, kw, surrogate, 1, seed + 10_000, eval_counter)
    norm_kw = _normalize_kwargs(hp.get("normalize"))
    if norm_kw is not None:
        norm_kw = dict(norm_kw)
        norm_kw.setdefault("gamma", float(hp.get("gamma", 0.99)))
        venv = VecNormalize(venv, **norm_kw)
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False,
                                **{k: v for k, v in norm_kw.items() if k != "norm_reward"})

    cls = _algo_class(algo)
    ctor = {k: v for k, v in hp.items() if k not in META_KEYS}
    if hp.get("target_entropy_per_action") is not None and "target_entropy" not in hp:
        # SAC: target entropy scaled by the action dimension (an explicit target_entropy wins)
        if algo != "sac":
            raise ValueError("target_entropy_per_action is a SAC hyperparameter")
        ctor["target_entropy"] = float(hp["target_entropy_per_action"]) * int(np.prod(venv.action_space.shape))
    if init_model is not None:
        # a fresh replay buffer and step counter: updates wait for ``learning_starts`` new steps
        from .files import load_model, read_run_config
        if not Path(init_model).is_file():
            raise FileNotFoundError(f"{init_model}: no such model file")
        init_cfg = read_run_config(Path(init_model))
        if init_cfg.get("algo") != algo:
            raise InputError(f"init_model {init_model} is a {str(init_cfg.get('algo')).upper()} model, not "
                             f"{algo.upper()}")
        model = load_model(init_model, init_cfg, env=venv, trust_file=trust_file)
        if model.__class__ is not cls:
            raise InputError(f"init_model {init_model} is not a {algo.upper()} model")
        model.set_random_seed(seed)
        policy_name = (init_cfg.get("sb3") or {}).get("policy", hp["policy"])
        reset_steps = True
    else:
        model = cls(hp["policy"], venv, seed=seed, device="cpu", verbose=verbose,
                    policy_kwargs=_policy_kwargs(hp.get("policy_kwargs")), **ctor)
        policy_name = hp["policy"]
        reset_steps = True

    freq = int(eval_freq if eval_freq is not None else hp.get("eval_freq", max(1, n_timesteps // 5)))
    n_eval = int(n_eval_episodes if n_eval_episodes is not None else hp.get("n_eval_episodes", 5))
    best_norm = out / "best_vecnormalize.npz" if norm_kw is not None else None
    eval_cb = EvalCallback(eval_env, n_eval_episodes=n_eval, eval_freq=max(1, freq // n_envs),
                           best_model_save_path=str(out), log_path=str(out), deterministic=True,
                           verbose=0, warn=False,
                           callback_on_new_best=_BestNormalizeSaver(best_norm) if best_norm else None)
    callbacks = [eval_cb]
    if progress:
        callbacks.append(_Progress(n_timesteps, f"{algo} {env} {fidelity}"))
    if callback is not None:
        callbacks.append(callback)
    t0 = time.perf_counter()
    model.learn(total_timesteps=n_timesteps, callback=CallbackList(callbacks), reset_num_timesteps=reset_steps)
    wall = time.perf_counter() - t0

    model_path = out / "model.zip"
    model.save(str(model_path))
    norm_path = None
    if norm_kw is not None:
        from .files import save_vecnormalize
        norm_path = save_vecnormalize(venv, out / "vecnormalize.npz")
    best_path = out / "best_model.zip"
    best_mean = float(eval_cb.best_mean_reward)
    config = {
        "format": RUN_FORMAT, "format_version": RUN_FORMAT_VERSION, "algo": algo, "env_id": eid,
        "env": next(k for k, v in ENVS.items() if v == eid), "fidelity": fidelity, "env_kwargs": json_kw,
        "seed": seed, "timesteps": n_timesteps, "hyperparams": {k: (v if _jsonable(v) else repr(v)) for k, v in hp.items()},
        "normalize": norm_kw, "surrogate_path": surrogate_path.name if surrogate_path else None,
        "surrogate_source": surrogate_note, "init_model": str(init_model) if init_model else None,
        "wall_s": wall, "surrogate_fit_s": fit_s, "linear_evaluations": counter.count,
        "eval_linear_evaluations": eval_counter.count,
        "objective_stats": None if counter.objective is None else {
            k: v for k, v in counter.objective.stats.items()},
        "best_mean_reward": best_mean if math.isfinite(best_mean) else None,
        "vecnormalize_path": norm_path.name if norm_path else None,
        "sb3": sb3_config(model, policy_name),
    }
    (out / "config.json").write_text(json.dumps(config, indent=2), encoding="utf-8")
    venv.close()
    eval_env.close()
    return TrainResult(out_dir=str(out), model_path=str(model_path),
                       best_model_path=str(best_path) if best_path.is_file() else None,
                       vecnormalize_path=str(norm_path) if norm_path else None, algo=algo, env_id=eid,
                       fidelity=fidelity, timesteps=n_timesteps, seed=seed, wall_s=wall, surrogate_fit_s=fit_s,
                       linear_evaluations=counter.count, eval_linear_evaluations=eval_counter.count,
                       best_mean_reward=best_mean, config=config)


def _jsonable(v) -> bool:
    try:
        json.dumps(v)
        return True
    except TypeError:
        return False


# --------------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------------
@dataclass
class Agent:
    """A loaded policy with what it needs to act: the model, its VecNormalize statistics (or None)
    and the run's config.json. Made by `load_agent`.

    Attributes
    ----------
    model : SAC or PPO
        The stable-baselines3 model.
    config : dict
        The run's ``config.json``.
    obs_rms : RunningMeanStd or None
        Observation statistics when the run normalised them.
    clip_obs, epsilon : float
        VecNormalize's clip and epsilon.
    path : str
        The model file.
    env_id : str
        The training environment's Gymnasium id.
    """

    model: Any
    config: dict
    obs_rms: Any = None            # RunningMeanStd of observations when they were normalised
    clip_obs: float = 10.0
    epsilon: float = 1e-8
    path: str = ""

    def normalize_obs(self, obs) -> np.ndarray:
        """``obs`` as the policy saw it in training (float32; normalised and clipped if it was)."""
        obs = np.asarray(obs, dtype=np.float32)
        if self.obs_rms is None:
            return obs
        return np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
                       -self.clip_obs, self.clip_obs).astype(np.float32)

    def act(self, obs, deterministic: bool = True) -> np.ndarray:
        """Action for one observation (environment units: [−1, 1] per design parameter)."""
        action, _ = self.model.predict(self.normalize_obs(obs), deterministic=deterministic)
        return np.asarray(action)

    @property
    def env_id(self) -> str:
        """The training environment's Gymnasium id."""
        return self.config["env_id"]

    def env_kwargs(self, fidelity: str | None = None) -> dict:
        """The training environment's arguments; ``fidelity`` overrides the fidelity (the
        surrogate is loaded from the run directory for "surrogate": data only, nothing unpickled)."""
        fid = fidelity or self.config["fidelity"]
        kw = dict(self.config.get("env_kwargs") or {}, fidelity=ENV_FIDELITY.get(fid, fid))
        if fid == "surrogate":
            name = self.config.get("surrogate_path")
            if not name:
                why = (f"trained at {self.config['fidelity']!r}" if self.config["fidelity"] != "surrogate"
                       else "its surrogate was not saved")
                raise InputError(f"{self.path}: the run has no surrogate file ({why})")
            from surrogate import load as load_surrogate
            kw["surrogate"] = load_surrogate(Path(self.path).parent / name)
        return kw


def load_agent(path: str | Path, *, trust_file: bool = False) -> Agent:
    """Load ``model.zip`` or ``best_model.zip`` of a run directory (or the directory: its final
    model, ``model.zip``) with its config and VecNormalize statistics. The final model is the
    default because the EvalCallback's "best" is chosen on contexts drawn afresh each round: their
    spread (σ ≈ 0.19 in log dec on the design task) dwarfs the differences between policies (≈ 0.01),
    so "best" is chosen on noise; name ``best_model.zip`` to load it.

    Nothing from the run's files is unpickled (`agents.files.load_model`; the statistics are
    ``vecnormalize.npz``); ``trust_file`` lets SB3 unpickle what frbenv cannot rebuild from
    config.json (runs code from the file: only for files you made yourself).

    Parameters
    ----------
    path : str or Path
        A run directory or a ``.zip`` model in one.
    trust_file : bool
        See `agents.files.load_model`.

    Returns
    -------
    Agent

    Raises
    ------
    FileNotFoundError
        No such model file.
    InputError
        A refusal: files frbenv cannot rebuild without unpickling, missing statistics, ...
    """
    from .files import load_model, read_run_config, read_vecnormalize
    path = Path(path)
    if path.is_dir():
        path = path / "model.zip" if (path / "model.zip").is_file() else path / "best_model.zip"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file")
    config = read_run_config(path)
    _set_threads()
    model = load_model(path, config, trust_file=trust_file)
    obs_rms, clip, eps = None, 10.0, 1e-8
    norm = config.get("normalize")
    if norm is not None:
        run = path.parent
        names = (["best_vecnormalize.npz"] if path.name.startswith("best") else []) + ["vecnormalize.npz"]
        stats = next((run / n for n in names if (run / n).is_file()), None)
        if stats is None:
            old = [n for n in ("best_vecnormalize.pkl", "vecnormalize.pkl") if (run / n).is_file()]
            if old:
                read_vecnormalize(run / old[0])         # refuses the pickle with the reason
            if dict(norm).get("norm_obs", True):
                raise InputError(f"{path}: the run normalised its observations but {run / 'vecnormalize.npz'} is "
                                 "missing")
        else:
            vn = read_vecnormalize(stats)
            if vn.norm_obs:
                obs_rms, clip, eps = vn.obs_rms, vn.clip_obs, vn.epsilon
    return Agent(model=model, config=config, obs_rms=obs_rms, clip_obs=clip, epsilon=eps, path=str(path))
