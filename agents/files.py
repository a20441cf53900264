"""Files of a ``frb train`` run, read without unpickling anything from them.

* ``model.zip`` / ``best_model.zip``: stable-baselines3's archive. SB3 writes every attribute that is
  not JSON (the policy class, the spaces, the schedules, buffer classes, ...) as a cloudpickle in a
  ``:serialized:`` entry of its ``data`` JSON, and the network weights as ``.pth`` members.
  `load_model` reads ``data`` itself first, and passes SB3 a ``custom_objects`` replacement for
  every ``:serialized:`` entry, rebuilt from the run's ``config.json`` (section ``sb3``, written at
  training time by `sb3_config`: policy alias, policy_kwargs with classes by allow-listed
  name, spaces as numbers, constant schedules as numbers, buffer class and train_freq by name). SB3's
  ``json_to_data`` uses a custom object instead of the entry, so cloudpickle never sees the file; an
  entry frbenv cannot rebuild is refused (unless ``trust_file``). The ``.pth`` members are read by
  SB3 with ``torch.load(weights_only=True)`` (tensors and plain containers only), which
  `sb3_loads_weights_only` checks in the installed SB3 before each load.
* ``vecnormalize.npz`` / ``best_vecnormalize.npz``: VecNormalize statistics as plain arrays
  (`save_vecnormalize`, `read_vecnormalize`) instead of SB3's pickle.
* ``surrogate.npz``: `surrogate.GPSurrogate.save` (data only).

Pickle files of older runs (``vecnormalize.pkl``, ``surrogate.joblib``) are never read: they are
refused with `frbenv.model.errors.InputError`, which ``frb`` prints as an error (exit 2).
"""
from __future__ import annotations

import json
import math
import zipfile
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from frbenv.model.errors import InputError

__all__ = ["RUN_FORMAT", "RUN_FORMAT_VERSION", "VecNormalizeStats", "load_model", "read_run_config",
           "read_vecnormalize", "save_vecnormalize", "sb3_config", "sb3_loads_weights_only"]

RUN_FORMAT = "frbenv.agents.run"
#: 1: pickles next to the model (vecnormalize.pkl, surrogate.joblib), no ``sb3`` section (refused);
#: 2: data-only files and the ``sb3`` section of config.json
RUN_FORMAT_VERSION = 2
VECNORMALIZE_FORMAT = "frbenv.agents.vecnormalize"

#: Leading bytes of pickles (protocol >= 2) and of zlib-compressed joblib files.
_PICKLE_HEADS = (b"\x80", b"x\x01", b"x^", b"x\x9c", b"x\xda", b"ZF")
_RETRAIN = "re-create it with `frb train` (this version writes data-only files)"
#: attributes SB3 saves that only matter inside a running training loop: reset on load
_TRANSIENT = ("_last_obs", "_last_episode_starts", "_last_original_obs")
_BUFFERS = ("ep_info_buffer", "ep_success_buffer")


def _is_pickle(path: Path) -> bool:
    with path.open("rb") as f:
        return f.read(4).startswith(_PICKLE_HEADS)


# --------------------------------------------------------------------------------------------
# config.json: what a pickle-free load needs
# --------------------------------------------------------------------------------------------
def _class_modules():
    """Modules whose classes policy_kwargs may name, with the base class each name must subclass."""
    import torch
    from stable_baselines3.common import torch_layers
    return {"torch.nn": (torch.nn, torch.nn.Module), "torch.optim": (torch.optim, torch.optim.Optimizer),
            "stable_baselines3.common.torch_layers": (torch_layers, torch_layers.BaseFeaturesExtractor)}


def _encode(value, classes):
    """JSON form of a policy_kwargs value; classes as ``{"__class__": "torch.nn.Tanh"}``; None if impossible."""
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, (list, tuple)):
        out = [_encode(v, classes) for v in value]
        return None if any(o is None and v is not None for o, v in zip(out, value)) else out
    if isinstance(value, Mapping):
        out = {str(k): _encode(v, classes) for k, v in value.items()}
        return None if any(out[str(k)] is None and v is not None for k, v in value.items()) else out
    if isinstance(value, type):
        for prefix, (module, base) in classes.items():
            if getattr(module, value.__name__, None) is value and issubclass(value, base):
                return {"__class__": f"{prefix}.{value.__name__}"}
    return None


def _decode(value, classes, where: str):
    if isinstance(value, list):
        return [_decode(v, classes, where) for v in value]
    if isinstance(value, dict):
        if set(value) == {"__class__"}:
            prefix, _, name = str(value["__class__"]).rpartition(".")
            module, base = classes.get(prefix, (None, None))
            cls = getattr(module, name, None) if module is not None and name.isidentifier() else None
            if not (isinstance(cls, type) and issubclass(cls, base)):
                raise InputError(f"{where}: policy_kwargs names {value['__class__']!r}, which is not an allowed "
                                 f"class ({', '.join(classes)})")
            return cls
        return {k: _decode(v, classes, where) for k, v in value.items()}
    return value


def _constant(schedule) -> float | None:
    """The value of a constant SB3 schedule (a float, or a callable of the remaining progress)."""
    if isinstance(schedule, (int, float)) and not isinstance(schedule, bool):
        return float(schedule)
    if not callable(schedule):
        return None
    try:
        values = {float(schedule(p)) for p in (1.0, 0.5, 0.0)}
    except Exception:       # noqa: BLE001 - any schedule that cannot be sampled is not rebuildable
        return None
    v = values.pop() if len(values) == 1 else None
    return v if v is not None and math.isfinite(v) else None


def _space_json(space) -> dict | None:
    from gymnasium import spaces
    if type(space) is not spaces.Box:
        return None
    return {"type": "Box", "shape": list(space.shape), "dtype": str(space.dtype),
            "low": space.low.astype(float).ravel().tolist(), "high": space.high.astype(float).ravel().tolist()}


def _space(spec, where: str):
    from gymnasium import spaces
    try:
        if spec["type"] != "Box":
            raise ValueError(f"space type {spec['type']!r}")
        dtype = np.dtype(spec["dtype"])
        if dtype.kind not in "fiu":
            raise ValueError(f"space dtype {dtype}")
        shape = tuple(int(n) for n in spec["shape"])
        low = np.asarray(spec["low"], dtype=float).astype(dtype).reshape(shape)
        high = np.asarray(spec["high"], dtype=float).astype(dtype).reshape(shape)
        return spaces.Box(low=low, high=high, shape=shape, dtype=dtype)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{where}: bad space in config.json ({exc})") from None


def sb3_config(model, policy) -> dict:
    """The ``sb3`` section of config.json: what `load_model` rebuilds SB3's pickled entries from.

    Entries that cannot be written as plain data (a callable schedule, a custom class) are left
    out; loading a model that needs them is then refused (or needs ``trust_file``).

    Parameters
    ----------
    model : stable_baselines3 model
    policy : str
        The policy name (``"MlpPolicy"``).

    Returns
    -------
    dict
    """
    import stable_baselines3
    classes = _class_modules()
    cfg: dict[str, Any] = {"version": stable_baselines3.__version__}
    if isinstance(policy, str) and type(model).policy_aliases.get(policy) is model.policy_class:
        cfg["policy"] = policy
    kw = _encode(dict(model.policy_kwargs), classes)
    if kw is not None:
        cfg["policy_kwargs"] = kw
    for key in ("observation_space", "action_space"):
        if (s := _space_json(getattr(model, key))) is not None:
            cfg[key] = s
    cfg["schedules"] = {k: v for k in ("lr_schedule", "clip_range", "clip_range_vf")
                        if getattr(model, k, None) is not None and (v := _constant(getattr(model, k))) is not None}
    for key in ("replay_buffer_class", "rollout_buffer_class"):
        cls = getattr(model, key, None)
        if cls is not None:
            from stable_baselines3.common import buffers
            if getattr(buffers, cls.__name__, None) is cls:
                cfg[key] = cls.__name__
    tf = getattr(model, "train_freq", None)
    if tf is not None and hasattr(tf, "unit"):
        cfg["train_freq"] = [int(tf.frequency), str(tf.unit.value)]
    cfg["stats_window_size"] = int(getattr(model, "_stats_window_size", 100))
    return cfg


def _custom_objects(cls, cfg: Mapping, where: str) -> dict:
    """Replacements for SB3's pickled entries, built from the ``sb3`` section (what it has)."""
    from stable_baselines3.common import buffers
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    try:
        from stable_baselines3.common.utils import FloatSchedule as schedule      # SB3 >= 2.6
    except ImportError:                                                          # pragma: no cover
        from stable_baselines3.common.utils import get_schedule_fn as schedule
    objs: dict[str, Any] = {k: None for k in _TRANSIENT}
    window = int(cfg.get("stats_window_size", 100))
    objs.update({k: deque(maxlen=window) for k in _BUFFERS})
    if "policy" in cfg:
        if cfg["policy"] not in cls.policy_aliases:
            raise InputError(f"{where}: unknown {cls.__name__} policy {cfg['policy']!r}")
        objs["policy_class"] = cls.policy_aliases[cfg["policy"]]
    if "policy_kwargs" in cfg:
        objs["policy_kwargs"] = _decode(cfg["policy_kwargs"], _class_modules(), where)
    for key in ("observation_space", "action_space"):
        if key in cfg:
            objs[key] = _space(cfg[key], where)
    for key, value in dict(cfg.get("schedules") or {}).items():
        if key in ("lr_schedule", "clip_range", "clip_range_vf"):
            objs[key] = schedule(float(value))
    for key in ("replay_buffer_class", "rollout_buffer_class"):
        if key in cfg:
            buf = getattr(buffers, str(cfg[key]), None)
            if not (isinstance(buf, type) and issubclass(buf, buffers.BaseBuffer)):
                raise InputError(f"{where}: unknown buffer class {cfg[key]!r}")
            objs[key] = buf
    if "train_freq" in cfg:
        n, unit = cfg["train_freq"]
        objs["train_freq"] = TrainFreq(int(n), TrainFrequencyUnit(unit))
    return objs


# --------------------------------------------------------------------------------------------
# loading a model
# --------------------------------------------------------------------------------------------
def sb3_loads_weights_only() -> bool:
    """True when the installed SB3 reads every ``.pth`` of a model archive with
    ``torch.load(..., weights_only=True)`` (checked in its source: the flag was added, reverted and
    re-added across SB3 releases).

    Returns
    -------
    bool
    """
    import inspect

    from stable_baselines3.common import save_util
    try:
        src = inspect.getsource(save_util.load_from_zip_file)
    except (OSError, TypeError):
        return False
    n_loads = src.count("th.load(") + src.count("torch.load(")
    return n_loads >= 1 and src.count("weights_only=True") == n_loads and "weights_only=False" not in src


def read_run_config(model_path: Path) -> dict:
    """The config.json next to ``model_path`` (a ``frb train`` run directory).

    Parameters
    ----------
    model_path : Path
        A model file of the run.

    Returns
    -------
    dict

    Raises
    ------
    InputError
        No config.json there, not JSON, or not a frbenv agents run config.
    """
    cfg_path = model_path.parent / "config.json"
    if not cfg_path.is_file():
        raise InputError(f"{model_path}: no config.json next to the model (not a `frb train` run directory)")
    try:
        config = json.loads(cfg_path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{cfg_path}: not a JSON run config ({exc})") from None
    if not isinstance(config, dict) or config.get("format") != RUN_FORMAT:
        raise InputError(f"{cfg_path}: not a frbenv agents run config")
    return config


def _serialized_keys(path: Path) -> list[str]:
    """Top-level entries of the archive's ``data`` JSON that SB3 would unpickle (read as text only)."""
    if _is_pickle(path):
        raise InputError(f"{path}: is a pickle, not a stable-baselines3 model archive; frbenv does not "
                         f"unpickle files (a pickle can run code when it is read); {_RETRAIN}")
    try:
        with zipfile.ZipFile(path) as z:
            if "data" not in z.namelist():
                raise InputError(f"{path}: not a stable-baselines3 model archive (no 'data' entry)")
            data = json.loads(z.read("data").decode("utf-8"))
    except zipfile.BadZipFile:
        raise InputError(f"{path}: not a stable-baselines3 model archive (not a zip file)") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: bad 'data' entry in the model archive ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: bad 'data' entry in the model archive (not a JSON object)")
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def load_model(path, config: Mapping | None = None, *, env=None, trust_file: bool = False):
    """The SB3 model of a run, loaded without unpickling anything from the archive.

    ``config``: the run's config.json (read next to ``path`` when None). ``env``: the environment
    to continue training on (``--init-model``). ``trust_file``: let SB3 unpickle the entries frbenv
    cannot rebuild, and load with an SB3 whose ``.pth`` reading is not verifiably weights-only
    (this runs code from the file: only for files you made yourself).

    Parameters
    ----------
    path : str or Path
        ``model.zip`` or ``best_model.zip`` of a run.
    config : mapping, optional
        The run's config.json (read next to ``path`` when None).
    env : optional
        The environment to continue training on (``--init-model``).
    trust_file : bool

    Returns
    -------
    stable_baselines3 model
    """
    import pickle  # noqa: F401 - for pickle.UnpicklingError only: nothing here unpickles

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such model file")
    config = read_run_config(path) if config is None else config
    from .train import _algo_class
    algo = config.get("algo")
    if algo not in ("sac", "ppo"):
        raise InputError(f"{path}: config.json names algorithm {algo!r} (expected 'sac' or 'ppo')")
    cls = _algo_class(algo)
    if config.get("format_version") != RUN_FORMAT_VERSION or not isinstance(config.get("sb3"), Mapping):
        if not trust_file:
            raise InputError(f"{path}: the run was written by an older frbenv (config format_version "
                             f"{config.get('format_version')!r}); its model archive holds pickled entries that "
                             f"config.json does not describe, so it cannot be loaded without unpickling them. "
                             f"Pass --trust-file (trust_file=True) only if you made the file yourself, or {_RETRAIN}")
        objs = {}
    else:
        objs = _custom_objects(cls, config["sb3"], str(path))
    missing = [k for k in _serialized_keys(path) if k not in objs]
    if missing and not trust_file:
        raise InputError(f"{path}: the archive has pickled entries {missing} that frbenv cannot rebuild from "
                         "config.json; refusing to unpickle them (a pickle can run code when it is read). Pass "
                         f"--trust-file only if you made the file yourself, or {_RETRAIN}")
    if not trust_file and not sb3_loads_weights_only():
        import stable_baselines3
        raise InputError(f"{path}: stable-baselines3 {stable_baselines3.__version__} does not read the network "
                         "weights with torch.load(weights_only=True), so loading could run code from the file; "
                         "install stable-baselines3 >= 2.5 or pass --trust-file if you made the file yourself")
    try:
        model = cls.load(str(path), env=env, device="cpu", custom_objects=objs)
    except pickle.UnpicklingError as exc:
        lines = [ln.strip() for ln in str(exc).splitlines()]
        reason = next((ln.split(". Please")[0] for ln in lines if ln.startswith("WeightsUnpickler error")),
                      type(exc).__name__)
        raise InputError(f"{path}: a weights file in the archive is not plain tensors and was refused by "
                         f"torch.load(weights_only=True) ({reason}); frbenv does not unpickle it") from None
    except (AssertionError, KeyError, RuntimeError, ValueError, TypeError) as exc:
        raise InputError(f"{path}: cannot load the model ({type(exc).__name__}: {exc})") from None
    return model


# --------------------------------------------------------------------------------------------
# VecNormalize statistics
# --------------------------------------------------------------------------------------------
@dataclass
class VecNormalizeStats:
    """VecNormalize statistics and settings as `read_vecnormalize` returns them.

    Attributes
    ----------
    norm_obs, norm_reward : bool
    clip_obs, clip_reward, gamma, epsilon : float
        VecNormalize's settings.
    obs_rms : RunningMeanStd or None
        Of the observations (None without ``norm_obs``).
    ret_rms : RunningMeanStd
        Of the discounted return.
    """

    norm_obs: bool
    norm_reward: bool
    clip_obs: float
    clip_reward: float
    gamma: float
    epsilon: float
    obs_rms: Any            # RunningMeanStd, or None without norm_obs
    ret_rms: Any            # RunningMeanStd of the discounted return

    def wrap(self, venv, training: bool = False):
        """``venv`` wrapped in a VecNormalize carrying these statistics."""
        from stable_baselines3.common.vec_env import VecNormalize
        vn = VecNormalize(venv, training=training, norm_obs=self.norm_obs, norm_reward=self.norm_reward,
                          clip_obs=self.clip_obs, clip_reward=self.clip_reward, gamma=self.gamma,
                          epsilon=self.epsilon)
        if self.norm_obs:
            vn.obs_rms = self.obs_rms.copy()
        vn.ret_rms = self.ret_rms.copy()
        return vn


def save_vecnormalize(vn, path) -> Path:
    """Write the statistics and settings of VecNormalize ``vn`` to ``path`` (NPZ, no pickle).

    Parameters
    ----------
    vn : stable_baselines3 VecNormalize
    path : str or Path

    Returns
    -------
    Path

    Raises
    ------
    InputError
        Dict observations (not supported by the run files).
    """
    path = Path(path)
    if vn.norm_obs and isinstance(vn.obs_rms, dict):
        raise InputError("VecNormalize of Dict observations: not supported by the frbenv run files")
    meta = {"format": VECNORMALIZE_FORMAT, "format_version": 1, "norm_obs": bool(vn.norm_obs),
            "norm_reward": bool(vn.norm_reward), "clip_obs": float(vn.clip_obs), "clip_reward": float(vn.clip_reward),
            "gamma": float(vn.gamma), "epsilon": float(vn.epsilon), "training": bool(vn.training)}
    arrays = {"ret_mean": np.asarray(vn.ret_rms.mean, dtype=np.float64), "ret_var": np.asarray(vn.ret_rms.var, dtype=np.float64),
              "ret_count": np.asarray(vn.ret_rms.count, dtype=np.float64)}
    if vn.norm_obs:
        arrays.update(obs_mean=np.asarray(vn.obs_rms.mean, dtype=np.float64),
                      obs_var=np.asarray(vn.obs_rms.var, dtype=np.float64),
                      obs_count=np.asarray(vn.obs_rms.count, dtype=np.float64))
    with path.open("wb") as f:
        np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
    return path


def read_vecnormalize(path) -> VecNormalizeStats:
    """Read `save_vecnormalize`'s file (``numpy.load(allow_pickle=False)``).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    VecNormalizeStats

    Raises
    ------
    FileNotFoundError
        No such file.
    InputError
        A pickle (older frbenv versions) or not a valid statistics file.
    """
    from stable_baselines3.common.running_mean_std import RunningMeanStd
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such VecNormalize statistics file")
    if _is_pickle(path) or path.suffix == ".pkl":
        raise InputError(f"{path}: VecNormalize statistics as a pickle (the format of older frbenv versions); a "
                         f"pickle can run code when it is read, so frbenv does not read it; {_RETRAIN}")
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            if not isinstance(meta, dict) or meta.get("format") != VECNORMALIZE_FORMAT or meta.get("format_version") != 1:
                raise InputError(f"{path}: not a frbenv VecNormalize statistics file")
            arrays = {k: np.asarray(z[k], dtype=np.float64) for k in z.files if k != "meta"}

        def rms(prefix):
            r = RunningMeanStd(shape=arrays[f"{prefix}_mean"].shape)
            r.mean, r.var, r.count = arrays[f"{prefix}_mean"], arrays[f"{prefix}_var"], float(arrays[f"{prefix}_count"])
            if r.var.shape != r.mean.shape or not (np.all(np.isfinite(r.mean)) and np.all(r.var >= 0)):
                raise ValueError(f"bad {prefix} statistics")
            return r
        norm_obs = bool(meta["norm_obs"])
        return VecNormalizeStats(norm_obs=norm_obs, norm_reward=bool(meta["norm_reward"]),
                                 clip_obs=float(meta["clip_obs"]), clip_reward=float(meta["clip_reward"]),
                                 gamma=float(meta["gamma"]), epsilon=float(meta["epsilon"]),
                                 obs_rms=rms("obs") if norm_obs else None, ret_rms=rms("ret"))
    except InputError:
        raise
    except (zipfile.BadZipFile, EOFError, KeyError, TypeError, ValueError) as exc:   # incl. object arrays refused
        raise InputError(f"{path}: not a valid VecNormalize statistics file ({type(exc).__name__}: {exc}); "
                         "nothing in it is unpickled") from None
