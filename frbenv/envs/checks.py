"""What the environments check before a step changes anything.

* :func:`check_action`: exactly the action space's shape, real numbers (float or integer; not
  bool, not complex), finite.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ["check_action"]


# ------------------------------------------------------------------------ actions
def check_action(action, shape: tuple[int, ...], what: str = "action", *, finite: bool = True) -> np.ndarray:
    """``action`` as a float array of exactly ``shape`` (not clipped). TypeError for what is not
    real numbers (None, strings, mappings, bool, complex, objects), ValueError for a wrong shape or
    (``finite``) a non-finite entry; both name the expected shape."""
    expected = f"a float or integer array of shape {shape}"
    if action is None or isinstance(action, (str, bytes, Mapping)):
        raise TypeError(f"{what} must be {expected}, got {action!r}")
    try:
        a = np.asarray(action)
    except ValueError:
        raise ValueError(f"{what} must be {expected}, got a ragged sequence {action!r}") from None
    if a.dtype.kind not in "iuf":
        kind = {"b": "bool", "c": "complex"}.get(a.dtype.kind, a.dtype.name)
        raise TypeError(f"{what} must be real numbers, {expected}; got a {kind} array {a.tolist()!r}")
    if a.shape != tuple(shape):
        raise ValueError(f"{what} must have shape {tuple(shape)} exactly, got shape {a.shape} (nothing is reshaped)")
    a = a.astype(float)
    if finite and not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {a.tolist()}")
    return a
