"""What the interface checks before any work: design text and uploads (through the CLI's own
validators, ``frbenv.load_design`` and ``frbenv.signal.probe.read_probe``), file names, and the
numbers typed into the page (``frbenv.model.checks``). Pure functions, no Dash."""
from __future__ import annotations

import base64
import re
from dataclasses import dataclass
from pathlib import Path

__all__ = ["FieldError", "locate_field_error", "check_design_text", "decode_upload", "safe_name",
           "check_grid", "check_speed_rpm", "check_positive", "MAX_UI_GRID", "MAX_UPLOAD_BYTES"]

#: Largest map grid the page starts (points per axis); the CLI's --force limit is larger.
MAX_UI_GRID = 101
#: Largest upload accepted, bytes.
MAX_UPLOAD_BYTES = 50_000_000

_TABLE = re.compile(r"\[\[(\w+)\]\] #(\d+)|\[(\w+)\]")
_FIELD = re.compile(r"field '(\w+)'")
_LINE = re.compile(r"at line (\d+), column (\d+)")


@dataclass(frozen=True)
class FieldError:
    """A design error placed in the text: ``line`` (1-based, None if not found), ``table`` as the
    message names it (``[[bearing]] #1``, ``[oil]`` or ""), ``field`` ("" if none), the message."""

    message: str
    line: int | None
    table: str
    field: str

    def text(self) -> str:
        where = f"line {self.line}: " if self.line else ""
        what = f"{self.table} " if self.table else ""
        return f"{where}{what}{('field ' + repr(self.field) + ': ') if self.field else ''}{self.message}"


def _header(line: str) -> tuple[str, bool] | None:
    s = line.split("#", 1)[0].strip()
    if s.startswith("[[") and s.endswith("]]"):
        return s[2:-2].strip(), True
    if s.startswith("[") and s.endswith("]"):
        return s[1:-1].strip(), False
    return None


def locate_field_error(message: str, text: str) -> FieldError:
    """Find the line of ``text`` (TOML) that a `DesignError` message
    names: ``[[table]] #i ... field 'f'``, ``[table] ... field 'f'`` or TOML's ``at line N``."""
    m = _LINE.search(message)
    if m:
        return FieldError(message, int(m.group(1)), "", "")
    f = _FIELD.search(message)
    t = _TABLE.search(message.split(": ", 1)[1] if ": " in message else message)
    field = f.group(1) if f else ""
    if t is None:
        table, index, array = "", 0, False
    elif t.group(1):
        table, index, array = t.group(1), int(t.group(2)), True
    else:
        table, index, array = t.group(3), 0, False
    shown = (f"[[{table}]] #{index}" if array else f"[{table}]") if table else ""
    current, count, start = "", {}, None
    for n, line in enumerate(text.splitlines(), start=1):
        h = _header(line)
        if h is not None:
            current = h[0]
            count[current] = count.get(current, -1) + 1
            if current == table and (not array or count[current] == index):
                start = start or n
            continue
        inside = (current == table and (not array or count.get(current) == index)) if table else current == ""
        if inside and field and re.match(rf"\s*{re.escape(field)}\s*=", line):
            return FieldError(message, n, shown, field)
    return FieldError(message, start, shown, field)


def check_design_text(text: str, path: Path):
    """Write ``text`` to ``path`` and load it with ``frbenv.load_design`` (the CLI's validator):
    (Design, None) or (None, FieldError)."""
    from frbenv.model.design import load_design
    from frbenv.model.errors import DesignError
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    try:
        return load_design(path), None
    except (DesignError, ValueError, TypeError) as exc:
        return None, locate_field_error(str(exc), text)


def safe_name(filename: str, default: str = "upload") -> str:
    """A file name with no folders and only [A-Za-z0-9._-] (for uploads written to the work folder)."""
    stem = Path(str(filename or "")).name
    cleaned = re.sub(r"[^A-Za-z0-9._-]", "_", stem).lstrip(".")
    return cleaned[:120] or default


def decode_upload(contents: str, filename: str) -> bytes:
    """The bytes of a ``dcc.Upload`` data URL; InputError for a bad or oversized upload."""
    from frbenv.model.errors import InputError
    if not isinstance(contents, str) or "," not in contents:
        raise InputError(f"{filename}: not an uploaded file")
    head, data = contents.split(",", 1)
    if ";base64" not in head:
        raise InputError(f"{filename}: upload is not base64-encoded")
    if len(data) * 3 // 4 > MAX_UPLOAD_BYTES:
        raise InputError(f"{filename}: larger than {MAX_UPLOAD_BYTES // 1_000_000} MB")
    try:
        return base64.b64decode(data, validate=True)
    except ValueError:
        raise InputError(f"{filename}: upload is not valid base64") from None


def check_grid(value, name: str = "points per axis", high: int = MAX_UI_GRID) -> int:
    """A grid size: an integer in [2, high]."""
    from frbenv.model.checks import integer
    from frbenv.model.errors import InputError
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    if value is None:
        raise InputError(f"{name}: give a number")
    return integer(value, name, low=2, high=high)


def check_speed_rpm(value, max_speed_rpm: float, name: str = "speed (rpm)", allow_zero: bool = False) -> float:
    """A speed in rpm: finite, > 0 (>= 0 with ``allow_zero``), within the bounded-work limit of the
    ``frb`` commands and the environments (frbenv.model.limits: 3 × the design's max speed, at most
    500 krpm)."""
    from frbenv.model.checks import real
    from frbenv.model.errors import InputError
    from frbenv.model.limits import MAX_SPEED_RPM, SPEED_LIMIT_MULTIPLE
    if value is None:
        raise InputError(f"{name}: give a number")
    v = real(value, name, low=0.0, low_open=not allow_zero)
    limit = min(SPEED_LIMIT_MULTIPLE * max_speed_rpm, MAX_SPEED_RPM)
    if v > limit:
        raise InputError(f"{name} {v:g} is above the limit {limit:g} rpm ({SPEED_LIMIT_MULTIPLE:g} x the design's "
                         f"max_speed_rpm {max_speed_rpm:g}, at most {MAX_SPEED_RPM:g})")
    return v


def check_positive(value, name: str, high: float | None = None) -> float:
    """A finite number > 0 (and <= ``high``)."""
    from frbenv.model.checks import real
    from frbenv.model.errors import InputError
    if value is None:
        raise InputError(f"{name}: give a number")
    return real(value, name, low=0.0, low_open=True, high=high)
