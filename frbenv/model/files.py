"""Reading the NPZ files users hand the tools: plain arrays only, never a pickle, and an error that
names the file for anything else (garbage, a truncated archive, a bare .npy)."""
from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from frbenv.model.errors import InputError

__all__ = ["open_npz", "npz_member"]

_READ_ERRORS = (ValueError, OSError, EOFError, zipfile.BadZipFile)


def open_npz(path) -> np.lib.npyio.NpzFile:
    """``np.load(path, allow_pickle=False)`` of an NPZ archive, as a context manager."""
    p = Path(path)
    try:
        z = np.load(p, allow_pickle=False)
    except _READ_ERRORS as exc:
        why = "it is not a zip archive of .npy arrays" if "pickle" in str(exc) else str(exc)
        raise InputError(f"{p}: not a readable NPZ file ({why})") from None
    if not isinstance(z, np.lib.npyio.NpzFile):
        raise InputError(f"{p}: a single .npy array, not an NPZ archive of named arrays")
    return z


def npz_member(path, z: np.lib.npyio.NpzFile, name: str) -> np.ndarray:
    """Array ``name`` of an open archive; object arrays and broken members are refused by name."""
    try:
        return z[name]
    except _READ_ERRORS as exc:
        raise InputError(f"{Path(path)}: array {name!r} cannot be read as plain numbers ({exc})") from None
