"""RL-Zoo-style hyperparameters of the agents: the YAML files in ``agents/hyperparams/`` (one entry
per environment id), read without ``eval`` (literals and the listed torch activations only).

`hyperparams` is also importable from `agents.train`, as are the constants.
"""
from __future__ import annotations

import ast
from pathlib import Path
from typing import Mapping

__all__ = ["ALGOS", "ENVS", "HYPERPARAMS_DIR", "META_KEYS", "env_id", "hyperparams"]

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
ALGOS = ("sac", "ppo")
ENVS = {"design": "frbenv/ClearanceDesign-v0", "tuning": "frbenv/ClearanceTuning-v0"}

#: keys of a hyperparameter entry that are not constructor arguments of the algorithm
META_KEYS = ("n_timesteps", "policy", "normalize", "n_envs", "policy_kwargs", "env_kwargs", "eval_freq",
             "n_eval_episodes", "target_entropy_per_action")
_ACTIVATIONS = {"nn.ReLU": "ReLU", "nn.Tanh": "Tanh", "nn.ELU": "ELU", "nn.LeakyReLU": "LeakyReLU"}


# --------------------------------------------------------------------------------------------
# hyperparameters
# --------------------------------------------------------------------------------------------
def env_id(env: str) -> str:
    """``"design"``/``"tuning"`` (or a full id) → the Gymnasium id.

    Parameters
    ----------
    env : str
        ``"design"``, ``"tuning"`` or one of their ids.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Anything else.

    Examples
    --------
    >>> env_id("design"), env_id("tuning")
    ('frbenv/ClearanceDesign-v0', 'frbenv/ClearanceTuning-v0')
    """
    if env in ENVS:
        return ENVS[env]
    if env in ENVS.values():
        return env
    raise ValueError(f"env must be one of {tuple(ENVS)} (or {tuple(ENVS.values())}), got {env!r}")


def _check_algo(algo: str) -> str:
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    return algo


def _parse_dict_string(text: str, key: str) -> dict:
    """A Zoo-style ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"`` or ``"{'a': 1}"`` string,
    parsed without eval (literals and the listed torch activations only)."""
    try:
        node = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as exc:
        raise ValueError(f"{key}: cannot parse {text!r}: {exc.msg}") from None
    if isinstance(node, ast.Dict):
        return ast.literal_eval(node)
    if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args):
        raise ValueError(f"{key}: expected 'dict(name=value, ...)' or a mapping literal, got {text!r}")
    out = {}
    for kw in node.keywords:
        src = ast.unparse(kw.value)
        if src in _ACTIVATIONS:
            out[kw.arg] = src
        else:
            try:
                out[kw.arg] = ast.literal_eval(kw.value)
            except ValueError:
                raise ValueError(f"{key}: {kw.arg}={src} is not a literal (allowed names: "
                                 f"{', '.join(_ACTIVATIONS)})") from None
    return out


def _policy_kwargs(spec) -> dict:
    """Constructor-ready policy_kwargs (activation names → torch classes)."""
    if spec is None:
        return {}
    kw = _parse_dict_string(spec, "policy_kwargs") if isinstance(spec, str) else dict(spec)
    if isinstance(kw.get("activation_fn"), str):
        import torch.nn as nn
        name = _ACTIVATIONS.get(kw["activation_fn"], kw["activation_fn"])
        if not hasattr(nn, name):
            raise ValueError(f"policy_kwargs: unknown activation_fn {kw['activation_fn']!r}")
        kw["activation_fn"] = getattr(nn, name)
    return kw


def _normalize_kwargs(spec) -> dict | None:
    """None (no VecNormalize) or the VecNormalize keyword arguments of a Zoo ``normalize`` entry."""
    if spec is None or spec is False:
        return None
    if spec is True:
        return {}
    kw = _parse_dict_string(spec, "normalize") if isinstance(spec, str) else dict(spec)
    unknown = set(kw) - {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
    if unknown:
        raise ValueError(f"normalize: unknown VecNormalize argument(s) {sorted(unknown)}")
    return kw


def hyperparams(algo: str, env: str, path: str | Path | None = None) -> dict:
    """The YAML entry of ``env`` for ``algo`` (RL-Zoo style).

    Parameters
    ----------
    algo : {"sac", "ppo"}
    env : str
        ``"design"``, ``"tuning"`` or their ids (`env_id`).
    path : str or Path, optional
        The YAML file (default ``agents/hyperparams/<algo>.yml``).

    Returns
    -------
    dict
        The entry, with ``policy``, ``n_envs`` and ``env_kwargs`` filled in.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        An unknown algorithm or env, no entry for the env, or a malformed ``policy_kwargs`` or
        ``normalize``.
    """
    import yaml
    algo = _check_algo(algo)
    eid = env_id(env)
    path = Path(path) if path is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no hyperparameter file")
    data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    if not isinstance(data, Mapping) or eid not in data:
        raise ValueError(f"{path}: no entry for {eid!r} (entries: {', '.join(map(str, data)) or 'none'})")
    entry = dict(data[eid])
    entry.setdefault("policy", "MlpPolicy")
    entry.setdefault("n_envs", 1)
    entry.setdefault("env_kwargs", {})
    _policy_kwargs(entry.get("policy_kwargs"))        # validate now
    _normalize_kwargs(entry.get("normalize"))
    return entry
