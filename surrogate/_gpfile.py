"""The GPSurrogate file: an NPZ archive of plain arrays plus JSON metadata, never a pickle.

Entries: ``meta`` (a 0-d unicode array holding JSON: format, format_version, constructor parameters,
input names, target standardisation, the kernel parameters as plain numbers with their bounds,
theta, metadata), ``X_train``, ``y_train`` (training data, original units), ``bounds`` (unit-cube
scaling), ``length_scale`` and ``theta`` (float64). Reading uses ``numpy.load(allow_pickle=False)``
and refits the GP with the saved hyperparameters held fixed (``optimizer=None``, the thread limit
of the fit), which reproduces the saved model's predictions bit for bit.
"""
from __future__ import annotations

import contextlib
import json
import math
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from threadpoolctl import threadpool_limits

from frbenv.model.errors import InputError

from ._common import check_bounds, check_names, library_versions, utc_now
from ._hyper import JITTER

__all__ = ["read", "write", "looks_like_pickle"]

#: Leading bytes of the files older frbenv versions wrote (joblib pickles, zlib-compressed with
#: ``compress=3``) and of plain pickles (protocol 2 and later).
PICKLE_HEADS = (b"\x80", b"x\x01", b"x^", b"x\x9c", b"x\xda", b"ZF")

_ARRAYS = ("X_train", "y_train", "bounds", "length_scale", "theta")


def looks_like_pickle(path) -> bool:
    """True when ``path`` starts like a pickle or a joblib file (it is not opened otherwise)."""
    with Path(path).open("rb") as f:
        return f.read(4).startswith(PICKLE_HEADS)


def _jsonable(value):
    """``value`` with tuples, numpy scalars and arrays as plain JSON types (anything else: ``str``)."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    return str(value)


def write(model, path) -> Path:
    """Write the fitted `GPSurrogate` ``model`` to ``path`` as given (see the module docstring)."""
    from .gp import FORMAT, FORMAT_VERSION

    path = Path(path)
    d = model.n_features_in_
    kernel = model.gp_.kernel_
    constant, matern, white = kernel.k1.k1, kernel.k1.k2, kernel.k2
    length_scale = np.broadcast_to(np.asarray(matern.length_scale, dtype=float), (d,)).copy()
    params = model.get_params(deep=False)
    rs = params["random_state"]
    params["random_state"] = int(rs) if isinstance(rs, (int, np.integer)) and not isinstance(rs, bool) else None
    if params["bounds"] is not None:
        params["bounds"] = np.asarray(params["bounds"], dtype=float).tolist()
    if params["input_names"] is not None:
        params["input_names"] = [str(n) for n in params["input_names"]]
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "params": _jsonable(params),
        "input_names": list(model.input_names_),
        "feature_names_in": ([str(c) for c in model.feature_names_in_] if hasattr(model, "feature_names_in_")
                             else None),
        "y_offset": float(model.y_offset_),
        "y_scale": float(model.y_scale_),
        "kernel": {
            "constant_value": float(constant.constant_value),
            "constant_value_bounds": _jsonable(constant.constant_value_bounds),
            "length_scale": length_scale.tolist(),
            "length_scale_bounds": _jsonable(matern.length_scale_bounds),
            "nu": float(matern.nu),
            "noise_level": float(white.noise_level),
            "noise_level_bounds": _jsonable(white.noise_level_bounds),
        },
        "theta": kernel.theta.tolist(),
        "metadata": _jsonable(dict(model.metadata_, saved_at=utc_now(), saved_versions=library_versions())),
    }
    with path.open("wb") as f:      # a file object: numpy appends no ".npz" to the name
        nv = getattr(model, "noise_var_", None)
        np.savez_compressed(f, meta=np.array(json.dumps(meta)), X_train=model.X_train_, y_train=model.y_train_,
                            bounds=model.bounds_, length_scale=length_scale, theta=kernel.theta,
                            **({} if nv is None else {"noise_var": nv}))
    return path


def _refuse(path, why: str) -> InputError:
    return InputError(f"{path}: {why}")


def read(path):
    """Read a `GPSurrogate` written by `write`; InputError for anything else (never unpickled)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such surrogate file")
    with path.open("rb") as f:
        head = f.read(4)
    if not head.startswith(b"PK"):
        if head.startswith(PICKLE_HEADS):
            raise _refuse(path, "is a pickle (the joblib format of older frbenv versions); a pickle can run code "
                                "when it is read, so frbenv does not read it. Re-create the model from its data: "
                                "`frb surrogate fit SOURCES --out MODEL.npz` (or GPSurrogate.save)")
        raise _refuse(path, "not a GPSurrogate file (expected the NPZ archive GPSurrogate.save writes)")
    try:
        with np.load(path, allow_pickle=False) as z:
            names = set(z.files)
            need = {"meta", *_ARRAYS}
            if not need <= names:
                raise _refuse(path, f"not a GPSurrogate file (NPZ entries {sorted(names)}, need {sorted(need)})")
            arrays = {k: z[k] for k in need | ({"noise_var"} & names)}
    except InputError:
        raise
    except (zipfile.BadZipFile, EOFError) as exc:
        raise _refuse(path, f"not a readable NPZ archive ({exc})") from None
    except ValueError as exc:       # e.g. "Object arrays cannot be loaded when allow_pickle=False"
        raise _refuse(path, f"refused: {exc} (a GPSurrogate file holds plain numbers and text only; "
                            "nothing in it is unpickled)") from None
    return _rebuild(path, arrays)


def _bounds(b):
    return "fixed" if b == "fixed" else tuple(float(v) for v in b)


def _rebuild(path, arrays):
    from .gp import FORMAT, FORMAT_VERSION, GPSurrogate

    meta_text = arrays.pop("meta")
    if meta_text.dtype.kind != "U" or meta_text.ndim != 0:
        raise _refuse(path, "not a GPSurrogate file (entry 'meta' is not a JSON text)")
    try:
        meta = json.loads(str(meta_text))
    except json.JSONDecodeError as exc:
        raise _refuse(path, f"not a GPSurrogate file (bad JSON in 'meta': {exc})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        fmt = meta.get("format") if isinstance(meta, dict) else None
        raise _refuse(path, f"not a GPSurrogate file (format {fmt!r})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise _refuse(path, f"format_version {meta.get('format_version')!r} is not supported (this version reads "
                            f"{FORMAT_VERSION}); re-create the model with `frb surrogate fit` or GPSurrogate.save")
    try:
        for key in _ARRAYS:
            if arrays[key].dtype.kind not in "fi":
                raise ValueError(f"entry {key!r} has dtype {arrays[key].dtype}, expected floats")
        X = np.asarray(arrays["X_train"], dtype=np.float64)
        y = np.asarray(arrays["y_train"], dtype=np.float64)
        nv = np.asarray(arrays["noise_var"], dtype=np.float64) if "noise_var" in arrays else None
        if nv is not None and (nv.shape != y.shape or not np.all(np.isfinite(nv)) or np.any(nv < 0)):
            raise ValueError(f"entry 'noise_var' must be {len(y)} finite variances >= 0")
        bounds = check_bounds(arrays["bounds"], "bounds")
        ls = np.asarray(arrays["length_scale"], dtype=np.float64)
        theta = np.asarray(arrays["theta"], dtype=np.float64)
        k = meta["kernel"]
        params = dict(meta["params"])
        if set(params) != set(GPSurrogate().get_params(deep=False)):
            raise ValueError(f"constructor parameters {sorted(params)} are not GPSurrogate's")
        for key in ("input_names", "length_scale_bounds", "noise_bounds"):      # JSON has no tuples
            if isinstance(params[key], list):
                params[key] = tuple(params[key])
        if X.ndim != 2 or y.shape != (X.shape[0],) or X.shape[0] < 1:
            raise ValueError(f"training data of shapes {X.shape} and {y.shape}")
        n, d = X.shape
        if bounds.shape[0] != d or ls.shape != (d,):
            raise ValueError(f"bounds {bounds.shape} / length scales {ls.shape} do not fit {d} inputs")
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y)) and np.all(ls > 0)):
            raise ValueError("non-finite training data or non-positive length scales")
        names = check_names(meta["input_names"], d, "input_names")
        offset, scale = float(meta["y_offset"]), float(meta["y_scale"])
        if not (math.isfinite(offset) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"target standardisation ({offset}, {scale})")
        model = GPSurrogate(**params)
        model._check_params()
        if float(k["nu"]) != float(model.nu):
            raise ValueError(f"kernel nu {k['nu']} differs from the parameter nu {model.nu}")
        kernel = model._kernel(d).set_params(
            k1__k1__constant_value=float(k["constant_value"]),
            k1__k1__constant_value_bounds=_bounds(k["constant_value_bounds"]),
            k1__k2__length_scale=ls.copy(),
            k1__k2__length_scale_bounds=_bounds(k["length_scale_bounds"]),
            k2__noise_level=float(k["noise_level"]),
            k2__noise_level_bounds=_bounds(k["noise_level_bounds"]),
        )
        if kernel.theta.shape != theta.shape or not np.allclose(kernel.theta, theta, rtol=0, atol=1e-12):
            raise ValueError("kernel parameters and theta disagree")
        metadata = dict(meta["metadata"])
        feature_names = meta.get("feature_names_in")
    except InputError:
        raise
    except (KeyError, TypeError, ValueError) as exc:
        raise _refuse(path, f"not a valid GPSurrogate file ({type(exc).__name__}: {exc})") from None

    U = (X - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])
    yn = (y - offset) / scale
    # the thread limit of `fit`: the same Cholesky factor, bit for bit
    limit = threadpool_limits(limits=1, user_api="blas") if n < 500 else contextlib.nullcontext()
    with limit:
        extra = {} if nv is None else {"alpha": JITTER + nv / scale**2}     # the told per-point noise of `fit`
        gp = GaussianProcessRegressor(kernel=kernel, optimizer=None, normalize_y=False, **extra).fit(U, yn)
    model.gp_ = gp
    model.bounds_ = bounds
    model.input_names_ = names
    model.X_train_ = X
    model.y_train_ = y
    model.noise_var_ = nv
    model.y_offset_ = offset
    model.y_scale_ = scale
    model.n_features_in_ = d
    if feature_names is not None:
        model.feature_names_in_ = np.asarray([str(c) for c in feature_names], dtype=object)
    model._set_fast()
    model.metadata_ = metadata
    return model
