"""What identifies an evaluation: JSON conversion, canonical JSON, keys, code version.

The `EvaluationStore` keys every evaluation by `evaluation_key`
of (design, fidelity, settings). The conversion is generic: it never looks inside designs or
metrics beyond converting them to JSON (dicts with string keys, lists/tuples, str, int, float,
bool, None, NumPy scalars and arrays, dataclasses, paths).
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import functools
import hashlib
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["LINEAR_POINT_METRIC", "LINEAR_POINT_VERSION", "STEADY_POINT_METRIC",
           "code_version", "design_hash", "evaluation_key", "linear_point_spec", "steady_point_spec", "to_jsonable"]

#: The linear point metrics (min log dec, per-family minima, limiting mode, friction power, least
#: stable modes) of one parameterised design at one speed: one definition, one key
#: (`linear_point_spec`) for maps, environments and ``frb optimize``. Bump the version when
#: the definition or the stored layout changes: the old entries then no longer match any key (they
#: stay in the file, readable with ``records()``, and are never returned for the new definition).
LINEAR_POINT_METRIC = "linear_point"
LINEAR_POINT_VERSION = 2   # 2: undamped local modes left out of the metrics (LinearModel.include_undamped),
#                            which changes min log dec where one limited it; undamped_modes stored
#: The steady point metrics (frbenv.bifurcation.maps.steady_point: the settled whirl swept up the
#: speed range, its top-speed orbit size, the first Hopf speed, the largest film eccentricity,
#: contact) of one parameterised design: one key (`steady_point_spec`) for nonlinear maps, the
#: environments' "steady" fidelity and ``frb optimize --fidelity steady``; its version is kept
#: beside its definition (frbenv.bifurcation.maps.STEADY_POINT_VERSION) and passed in.
STEADY_POINT_METRIC = "steady_point"


def to_jsonable(obj: Any, *, name: str = "value", finite: bool = False) -> Any:
    """Convert ``obj`` to plain JSON types, recursively.

    dict (string keys only) → dict; list/tuple → list; NumPy arrays → nested lists;
    NumPy scalars → Python scalars; dataclass instances → dict of their fields;
    ``os.PathLike`` → str; str, int, float, bool, None unchanged.

    Parameters
    ----------
    obj : object
        Value to convert.
    name : str
        How the value is named in error messages (``design``, ``metrics`` ...).
    finite : bool
        If true, NaN and ±inf raise ValueError and −0.0 becomes 0.0 (used for keys).

    Raises
    ------
    TypeError
        For a non-string dict key or a type with no JSON form; the message gives the path.
    ValueError
        For a non-finite float when ``finite`` is true.
    """
    return _convert(obj, name, finite)


def _convert(obj: Any, path: str, finite: bool) -> Any:
    if obj is None or isinstance(obj, (str, bool)):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        value = float(obj)
        if finite:
            if not math.isfinite(value):
                raise ValueError(f"{path}: non-finite float {value!r} cannot identify an "
                                 "evaluation; use None or a string")
            if value == 0.0:
                value = 0.0            # −0.0 and 0.0 are one design
        return value
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise TypeError(f"{path}: dict keys must be str, got {type(k).__name__} "
                                f"{k!r}")
            out[k] = _convert(v, f"{path}[{k!r}]", finite)
        return out
    if isinstance(obj, (list, tuple)):
        return [_convert(v, f"{path}[{i}]", finite) for i, v in enumerate(obj)]
    np = sys.modules.get("numpy")
    if np is not None:
        if isinstance(obj, np.ndarray):
            return _convert(obj.tolist(), path, finite)
        if isinstance(obj, np.generic):
            return _convert(obj.item(), path, finite)
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _convert(getattr(obj, f.name), f"{path}.{f.name}", finite)
                for f in dataclasses.fields(obj)}
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    raise TypeError(f"{path}: {type(obj).__name__} {obj!r:.80} has no JSON form "
                    "(use dict, list, str, int, float, bool, None or NumPy values)")


def canonical_json(obj: Any) -> str:
    """Sorted keys, no whitespace, floats by ``repr``; NaN/inf refused."""
    # json writes floats with float.__repr__ (shortest round-trip form): 17 significant
    # digits where needed, so a change in the 12th digit changes the text.
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=False,
                      allow_nan=False)


def sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def check_fidelity(fidelity: Any) -> str:
    if not isinstance(fidelity, str) or not fidelity:
        raise TypeError(f"fidelity must be a non-empty str, got {fidelity!r}")
    return fidelity


def check_design(design: Any) -> dict:
    if not (isinstance(design, dict)
            or (dataclasses.is_dataclass(design) and not isinstance(design, type))):
        raise TypeError(f"design must be a dict (or a dataclass instance), got "
                        f"{type(design).__name__}")
    return to_jsonable(design, name="design", finite=True)


def check_settings(settings: Any) -> dict:
    if settings is None:
        return {}
    if not isinstance(settings, dict):
        raise TypeError(f"settings must be a dict or None, got {type(settings).__name__}")
    return to_jsonable(settings, name="settings", finite=True)


def design_hash(design: dict) -> str:
    """sha256 (hex) of the canonical JSON of ``design`` alone.

    Parameters
    ----------
    design : dict
        A design's plain-data form (``Design.to_dict()``).

    Returns
    -------
    str
        64 hex digits.
    """
    return sha256(canonical_json(check_design(design)))


def evaluation_key(design: dict, fidelity: str, settings: dict | None) -> str:
    """Key of one evaluation: sha256 (hex) of the canonical JSON of design, fidelity, settings.

    Canonical JSON: sorted keys, no whitespace, floats written by ``repr`` (shortest
    round-trip digits), NumPy scalars/arrays converted to Python values, tuples as lists,
    −0.0 as 0.0. The key is the same in every process and on every platform, does not
    depend on dict order, and differs when any float differs in any digit. ``1`` and
    ``1.0`` are different keys (a cache miss, never a wrong hit).

    Parameters
    ----------
    design : dict
        What is evaluated (for frbenv: the design's fields or the clearance multipliers
        plus the design's name/hash). A dataclass instance is converted field by field.
    fidelity : str
        Which analysis, e.g. ``"linear"`` or ``"runup"``.
    settings : dict or None
        Everything else that changes the result (speed, grid, film model, tolerances).

    Returns
    -------
    str
        64 hexadecimal characters.

    Raises
    ------
    TypeError, ValueError
        For values with no JSON form and for NaN/inf, naming where they are.
    """
    return identify(design, fidelity, settings)[0]


def identify(design: Any, fidelity: Any, settings: Any) -> tuple[str, str, str, str]:
    """(key, design hash, canonical design JSON, canonical settings JSON)."""
    design, fidelity = check_design(design), check_fidelity(fidelity)
    settings = check_settings(settings)
    key = sha256(canonical_json({"design": design, "fidelity": fidelity,
                                 "settings": settings}))
    design_json = canonical_json(design)
    return key, sha256(design_json), design_json, canonical_json(settings)


def json_dump(obj: Any, name: str) -> str:
    """``obj`` as stored (NaN/inf kept)."""
    return json.dumps(to_jsonable(obj, name=name), separators=(",", ":"), allow_nan=True,
                      ensure_ascii=False)


def roundtrip(obj: Any) -> Any:
    """``obj`` as the store gives it back (JSON round trip)."""
    return json.loads(json_dump(obj, "metrics"))


def utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="microseconds").replace(
        "+00:00", "Z")


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """frbenv's version, plus ``git describe`` of the source tree when it is a checkout.

    ``frbenv.__version__`` if defined, else the installed distribution's version, else
    ``"unknown"``; e.g. ``"0.1.0+git:c1ecb97-dirty"``. Cached per process (one ``git``
    call, about 10 ms).
    """
    version = getattr(sys.modules.get("frbenv"), "__version__", None)
    if not version:
        try:
            from importlib.metadata import PackageNotFoundError, version as _version
            version = _version("frbenv")
        except PackageNotFoundError:
            version = "unknown"
    source = Path(__file__).resolve().parents[2]        # frbenv/infra/keys.py -> the checkout
    if (source / ".git").exists():
        try:
            done = subprocess.run(
                ["git", "-C", str(source), "describe", "--always", "--dirty", "--tags"],
                capture_output=True, text=True, timeout=5, check=False)
        except (OSError, subprocess.SubprocessError):
            done = None
        if done is not None and done.returncode == 0 and done.stdout.strip():
            version = f"{version}+git:{done.stdout.strip()}"
    return str(version)


def linear_point_spec(*, design_hash: str, point_hash: str, parameters: dict, speed_rpm: float,
                      band_hz, model: dict) -> tuple[dict, str, dict]:
    """``(design, fidelity, settings)`` of the linear point metrics (`LINEAR_POINT_METRIC`).

    Plain data only (this module knows no physics): ``design_hash`` of the base design,
    ``point_hash`` of the design with the parameters applied, ``parameters`` the *full* set of
    named parameter values at the point (every parameter, defaults filled in, so that any caller
    naming the same point gets the same key; ``frbenv.model.identity.point_identity``),
    ``speed_rpm`` in rpm, ``band_hz`` (low, high) in Hz or None, ``model`` the linear model's
    switches as a dict (never None: pass the defaults explicitly).
    """
    if not isinstance(model, dict):
        raise TypeError(f"model must be the linear model's settings as a dict, got {type(model).__name__}")
    design = {**parameters, "design_hash": str(design_hash), "point_hash": str(point_hash)}
    settings = {"metric": LINEAR_POINT_METRIC, "metric_version": LINEAR_POINT_VERSION,
                "speed_rpm": float(speed_rpm), "band_hz": None if band_hz is None else [float(v) for v in band_hz],
                "model": model}
    return design, "linear", settings


def steady_point_spec(*, design_hash: str, point_hash: str, parameters: dict, top_rpm: float,
                      settings: dict, metric_version: int) -> tuple[dict, str, dict]:
    """``(design, fidelity, settings)`` of the steady point metrics (`STEADY_POINT_METRIC`).

    Plain data as `linear_point_spec`: ``top_rpm`` the top speed (rpm), ``settings`` the
    metric's switches as a dict (station, sweep fractions, unbalance scale, criticality), never None."""
    if not isinstance(settings, dict):
        raise TypeError(f"settings must be the steady metric's switches as a dict, got {type(settings).__name__}")
    design = {**parameters, "design_hash": str(design_hash), "point_hash": str(point_hash)}
    return design, "nonlinear", {"metric": STEADY_POINT_METRIC, "metric_version": int(metric_version),
                                 "top_rpm": float(top_rpm), **settings}
