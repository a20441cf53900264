"""Strict JSON for tools: no ``NaN``/``Infinity`` tokens, and stdout carrying the document alone.

``--json`` output must parse with any strict parser (``jq``, ``json.loads(..., parse_constant=...)``
raising, JavaScript's ``JSON.parse``). Non-finite numbers become ``null``; NumPy scalars and arrays
become plain numbers and lists. While a command runs under `json_stdout`, whatever else it
prints (progress, notes) goes to stderr, and `emit` writes the document to the real stdout.
"""
from __future__ import annotations

import contextlib
import json
import math
import sys
from typing import Any, Iterator

_stream: list = []          # the real stdout while json_stdout() is active (a stack: nesting keeps it)


def finite_or_null(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by ``None`` and NumPy values made plain
    (dict keys become strings; tuples and arrays become lists)."""
    if isinstance(obj, bool) or obj is None or isinstance(obj, str):
        return obj
    if isinstance(obj, int):
        return obj
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple, set, frozenset)):
        return [finite_or_null(v) for v in obj]
    tolist = getattr(obj, "tolist", None)          # NumPy scalars and arrays, without importing NumPy
    if callable(tolist):
        return finite_or_null(tolist())
    if hasattr(obj, "__float__"):
        return finite_or_null(float(obj))
    return str(obj)


def dumps_strict(obj: Any, **kwargs) -> str:
    """``json.dumps`` of `finite_or_null` (``obj``), refusing any non-finite number left."""
    return json.dumps(finite_or_null(obj), allow_nan=False, **kwargs)


@contextlib.contextmanager
def json_stdout() -> Iterator[None]:
    """Reserve stdout for `emit`: everything else printed inside goes to stderr."""
    _stream.append(_stream[-1] if _stream else sys.stdout)     # nested: the same real stdout
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        _stream.pop()


def emit(obj: Any, indent: int | None = 2) -> None:
    """Print ``obj`` as strict JSON on stdout (the real one, inside `json_stdout`)."""
    out = _stream[-1] if _stream else sys.stdout
    out.write(dumps_strict(obj, indent=indent) + "\n")
    out.flush()
