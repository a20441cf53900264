"""The one scalar validator of frbenv: every public function checks its numbers with it.

A number is a Python or NumPy integer or float; ``bool`` is refused (``True`` is not a speed).
"""
from __future__ import annotations

import math
import numbers

from frbenv.model.errors import InputError, InputTypeError

__all__ = ["real", "integer"]


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and not _is_numpy_bool(value)


def _is_numpy_bool(value) -> bool:
    return type(value).__name__ == "bool_"


def real(value, name: str, *, low: float | None = None, high: float | None = None, low_open: bool = False,
         high_open: bool = False, finite: bool = True) -> float:
    """``value`` as a float, checked: a real number (not bool), finite unless ``finite=False``, and
    inside [``low``, ``high``] (``low_open``/``high_open`` exclude the bound).

    Raises `InputTypeError` or
    `InputError` with a message that starts with ``name``.

    >>> real(np.int64(3), "speed_rpm", low=0.0, low_open=True)      # doctest: +SKIP
    3.0
    """
    if not _is_number(value):
        raise InputTypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    v = float(value)
    if math.isnan(v) or (finite and not math.isfinite(v)):
        raise InputError(f"{name} must be finite, got {v!r}")
    if low is not None and (v <= low if low_open else v < low):
        raise InputError(f"{name} must be {'>' if low_open else '>='} {low:g}, got {v!r}")
    if high is not None and (v >= high if high_open else v > high):
        raise InputError(f"{name} must be {'<' if high_open else '<='} {high:g}, got {v!r}")
    return v


def integer(value, name: str, *, low: int | None = None, high: int | None = None) -> int:
    """``value`` as an int, checked: a Python or NumPy integer (not bool, not a float), in
    [``low``, ``high``]."""
    if not isinstance(value, numbers.Integral) or isinstance(value, bool) or _is_numpy_bool(value):
        raise InputTypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    v = int(value)
    if low is not None and v < low:
        raise InputError(f"{name} must be >= {low}, got {v}")
    if high is not None and v > high:
        raise InputError(f"{name} must be <= {high}, got {v}")
    return v
