"""Measured probe records: `Probe` (RunUp-like), CSV/NPZ reading and writing, and
`load_source` (a probe file or a simulated run-up NPZ)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frbenv.model.errors import InputError
from frbenv.model.files import npz_member, open_npz
from frbenv.signal.series import UM_TO_M, _as_1d, sample_rate_hz

__all__ = ["Probe", "read_probe", "write_probe", "load_source"]


_CHANNELS = {"displacement": ("displacement_m", "displacement_um"),
             "x": ("displacement_x_m", "displacement_x_um"),
             "y": ("displacement_y_m", "displacement_y_um")}


@dataclass(frozen=True)
class Probe:
    """A measured (or exported) probe record; RunUp-like: ``t_s``, ``speed_rpm``, ``displacement()``.

    Attributes
    ----------
    t_s, speed_rpm : ndarray (n,)
        Uniformly sampled times, s, and shaft speed, rpm.
    channels : dict
        ``"displacement"`` or ``"x"`` and ``"y"``: (n,) arrays, m.
    path : str
        The file read.
    ring_speed_rpm : ndarray (n,) or None
    """

    t_s: np.ndarray
    speed_rpm: np.ndarray
    channels: dict              # "displacement" | "x" | "y" -> (n,) m
    path: str = ""
    ring_speed_rpm: np.ndarray | None = None

    @property
    def station_names(self) -> tuple[str, ...]:
        return ("probe",)

    def displacement(self, station=None, direction: str | None = None) -> np.ndarray:
        """Displacement, m: ``direction`` "x", "y", "xy" (complex x + iy) or None (the single channel,
        else x). ``station`` is accepted for RunUp compatibility and ignored (one probe)."""
        if direction is None:
            direction = "displacement" if "displacement" in self.channels else "x"
        if direction == "xy":
            if "x" not in self.channels or "y" not in self.channels:
                raise ValueError(f"{self.path or 'probe'}: direction 'xy' needs x and y channels, "
                                 f"have {sorted(self.channels)}")
            return self.channels["x"] + 1j * self.channels["y"]
        if direction not in self.channels:
            raise ValueError(f"{self.path or 'probe'}: no channel {direction!r}, have {sorted(self.channels)}")
        return self.channels[direction]


def _columns_from(path: Path, names: list[str], get) -> Probe:
    missing = [c for c in ("time_s", "speed_rpm") if c not in names]
    if missing:
        raise ValueError(f"{path}: missing column {missing[0]!r} (found: {', '.join(names)})")
    channels = {}
    for key, (m_name, um_name) in _CHANNELS.items():
        if m_name in names and um_name in names:
            raise ValueError(f"{path}: both {m_name!r} and {um_name!r} given; keep one")
        if m_name in names:
            channels[key] = _as_1d(f"{path}: column {m_name!r}", get(m_name))
        elif um_name in names:
            channels[key] = _as_1d(f"{path}: column {um_name!r}", get(um_name)) * UM_TO_M
    if not channels:
        raise ValueError(f"{path}: missing column 'displacement_m' (or displacement_um, or displacement_x_m and "
                         f"displacement_y_m, or their _um forms; found: {', '.join(names)})")
    if ("x" in channels) != ("y" in channels) and "displacement" not in channels:
        have = "x" if "x" in channels else "y"
        other = "y" if have == "x" else "x"
        raise ValueError(f"{path}: missing column 'displacement_{other}_m' (or _um) next to displacement_{have}")
    t = _as_1d(f"{path}: column 'time_s'", get("time_s"))
    speed = _as_1d(f"{path}: column 'speed_rpm'", get("speed_rpm"))
    ring = _as_1d(f"{path}: column 'ring_speed_rpm'", get("ring_speed_rpm")) if "ring_speed_rpm" in names else None
    for key, v in channels.items():
        if len(v) != len(t):
            raise ValueError(f"{path}: channel {key!r} has {len(v)} samples, time_s {len(t)}")
    if len(speed) != len(t) or (ring is not None and len(ring) != len(t)):
        raise ValueError(f"{path}: columns have different lengths")
    if np.any(speed < 0):
        raise ValueError(f"{path}: speed_rpm must be >= 0, got {speed.min():g}")
    try:
        sample_rate_hz(t)
    except ValueError as exc:
        raise ValueError(f"{path}: column 'time_s': {exc}") from None
    return Probe(t_s=t, speed_rpm=speed, channels=channels, path=str(path), ring_speed_rpm=ring)


def _existing_file(path) -> Path:
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{p}: is a folder, not a probe record or run-up file")
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such file")
    return p


def read_probe(path) -> Probe:
    """Read a probe record from CSV or NPZ.

    Columns (CSV header line, or NPZ keys): ``time_s``, ``speed_rpm`` and ``displacement_m`` or
    ``displacement_x_m`` and ``displacement_y_m`` (µm versions named ``*_um`` are converted to m);
    optional ``ring_speed_rpm``. CSV: comma-separated, one header line, lines starting with '#'
    ignored. Times must be uniformly sampled.

    Parameters
    ----------
    path : str or Path
        ``.csv`` or ``.npz``.

    Returns
    -------
    Probe

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Unknown suffix, a missing or malformed column (named, with the file), non-uniform times.
    """
    p = _existing_file(path)
    suffix = p.suffix.lower()
    if suffix == ".npz":
        with open_npz(p) as z:
            names = list(z.files)
            if "station_xy_m" in names:
                raise ValueError(f"{p}: this is a simulated run-up (frbenv.nonlinear.runup.RunUp.save); use load_source()")
            data = {k: npz_member(p, z, k) for k in names}
        return _columns_from(p, names, data.__getitem__)
    if suffix in (".csv", ".txt"):
        with open(p, encoding="utf-8") as fh:
            header = None
            n_skip = 0
            for line in fh:
                n_skip += 1
                if line.strip() and not line.lstrip().startswith("#"):
                    header = [h.strip() for h in line.split(",")]
                    break
        if header is None:
            raise ValueError(f"{p}: no header line")
        if len(set(header)) != len(header):
            dup = next(h for h in header if header.count(h) > 1)
            raise ValueError(f"{p}: duplicate column {dup!r}")
        try:
            data = np.loadtxt(p, delimiter=",", skiprows=n_skip, comments="#", ndmin=2)
        except ValueError as exc:
            raise ValueError(f"{p}: not numeric CSV below the header: {exc}") from None
        if data.shape[1] != len(header):
            raise ValueError(f"{p}: {data.shape[1]} values per row, header has {len(header)} columns")
        return _columns_from(p, header, lambda name: data[:, header.index(name)])
    raise ValueError(f"{p}: unknown probe file type {suffix!r} (use .csv or .npz)")


def write_probe(path, t_s, speed_rpm, *, displacement_m=None, x_m=None, y_m=None, ring_speed_rpm=None) -> Path:
    """Write a probe record as CSV or NPZ (by suffix) in the layout `read_probe` reads, in m.

    Parameters
    ----------
    path : str or Path
        ``.csv`` or ``.npz``.
    t_s, speed_rpm : array
        Uniformly sampled times, s, and shaft speed, rpm.
    displacement_m : array, optional
        One displacement channel, m; or
    x_m, y_m : array, optional
        Two channels, m.
    ring_speed_rpm : array, optional

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        Neither ``displacement_m`` nor both ``x_m`` and ``y_m``, arrays of other lengths than
        ``t_s``, or an unknown suffix.
    """
    p = Path(path)
    cols = {"time_s": _as_1d("t_s", t_s), "speed_rpm": _as_1d("speed_rpm", speed_rpm)}
    if displacement_m is not None:
        cols["displacement_m"] = _as_1d("displacement_m", displacement_m)
    if (x_m is None) != (y_m is None):
        raise ValueError("x_m and y_m go together")
    if x_m is not None:
        cols["displacement_x_m"], cols["displacement_y_m"] = _as_1d("x_m", x_m), _as_1d("y_m", y_m)
    if len(cols) == 2:
        raise ValueError("give displacement_m or x_m and y_m")
    if ring_speed_rpm is not None:
        cols["ring_speed_rpm"] = _as_1d("ring_speed_rpm", ring_speed_rpm)
    n = len(cols["time_s"])
    for k, v in cols.items():
        if len(v) != n:
            raise ValueError(f"{k} has {len(v)} samples, t_s {n}")
    suffix = p.suffix.lower()
    if suffix == ".npz":
        np.savez(p, **cols)
    elif suffix in (".csv", ".txt"):
        np.savetxt(p, np.column_stack(list(cols.values())), delimiter=",", header=",".join(cols), comments="",
                   fmt="%.17g")
    else:
        raise ValueError(f"{p}: unknown probe file type {suffix!r} (use .csv or .npz)")
    return p


def load_source(path):
    """Read a probe CSV/NPZ (`read_probe`) or a simulated run-up NPZ (``RunUp.load``).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Probe or RunUp
        A run-up when the NPZ holds ``station_xy_m``.

    Raises
    ------
    FileNotFoundError
        No such file.
    """
    p = _existing_file(path)
    if p.suffix.lower() == ".npz":
        with open_npz(p) as z:
            is_runup = "station_xy_m" in z.files
        if is_runup:
            from frbenv.nonlinear.runup import RunUp
            return RunUp.load(p)
    return read_probe(p)
