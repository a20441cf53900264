"""Which files a request to ``frb ui`` may name: the page writes only inside the work folder or the
folder of the design opened on the command line, and reads only inside the work folder (uploads
land there) or the store's folder. A path is resolved (symlinks followed) before it is checked, a
``..`` part is refused outright, and an existing file is overwritten only when the caller says the
user confirmed it. Pure functions, no Dash."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["write_roots", "read_roots", "resolve_inside", "write_new_or_confirmed"]


def write_roots(state) -> list[Path]:
    """Folders the page may write a file into: the work folder and the opened design's folder."""
    roots = [Path(state.work).resolve()]
    if state.design_dir is not None:
        roots.append(Path(state.design_dir).resolve())
    return roots


def read_roots(state) -> list[Path]:
    """Folders the page may read a file from: the work folder (uploads) and the store's folder."""
    return [Path(state.work).resolve(), Path(state.store_path).resolve().parent]


def resolve_inside(text, roots: list[Path], *, what: str, base: Path) -> Path:
    """The resolved path ``text`` names (relative to ``base``), if it lies inside one of ``roots``;
    InputError otherwise (empty, '..', NUL, or outside every root, also through a symlink)."""
    from frbenv.model.errors import InputError
    raw = "" if text is None else str(text).strip()
    if not raw:
        raise InputError(f"{what}: give a file path")
    if "\x00" in raw:
        raise InputError(f"{what}: {raw!r} is not a file path")
    path = Path(raw).expanduser()
    if ".." in path.parts:
        raise InputError(f"{what}: {raw}: '..' is not allowed in a path here")
    if not path.is_absolute():
        path = Path(base) / path
    try:
        real = path.resolve()
    except (OSError, RuntimeError) as exc:          # a symlink loop
        raise InputError(f"{what}: {raw}: {exc}") from None
    for root in roots:
        r = Path(root).resolve()
        if real == r or real.is_relative_to(r):
            return real
    shown = ", ".join(str(r) for r in roots)
    raise InputError(f"{what}: refused: {raw} is outside the folders this page may use ({shown})")


def write_new_or_confirmed(path: Path, text: str, *, overwrite: bool) -> None:
    """Write ``text`` to ``path`` (UTF-8). Without ``overwrite`` an existing file is left alone
    (FileExistsError, checked atomically); the last part is never followed as a symlink."""
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | (os.O_TRUNC if overwrite else os.O_EXCL)
    fd = os.open(path, flags, 0o644)
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(text)
