"""The result of a run-up: `RunUp` (time history at a fixed output rate) and `Contact`.

Layout and units: docs/runup.md ("Result"); DOF and sign conventions: docs/architecture.md.
"""
from __future__ import annotations

import json
import math
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from frbenv.model.files import open_npz
from frbenv.model.errors import InputError, SimulationError

__all__ = ["Contact", "RunUp", "FILMS", "STOP_REASONS", "default_station"]

FILMS = ("inner", "outer")
#: why a run-up ended: reached duration_s, a film contact, the step limit, a non-finite state or a
#: collapsed step, a ring Newton solve that failed at the smallest step, Ctrl-C between chunks
STOP_REASONS = ("completed", "contact", "max_steps", "diverged", "newton_failed", "interrupted")
#: stop reasons a caller scoring a run treats as a failed integration (SimulationError)
FAILED = ("max_steps", "diverged", "newton_failed")
_CKPT = "checkpoint__"      # prefix of the checkpoint arrays in the NPZ file
#: the station waterfalls and reports look at when none is given (if the design has it)
PREFERRED_STATION = "compressor_nose"


def default_station(names, nodes=()) -> str | int:
    """The station to analyse when none is named: ``compressor_nose`` if the design has it, else
    its first named station, else its first station node (``names``: station names in design
    order, ``nodes``: their nodes). Used by ``frb runup`` and frbenv.signal.analysis.analyse."""
    names = list(names)
    if PREFERRED_STATION in names:
        return PREFERRED_STATION
    if names:
        return names[0]
    nodes = list(nodes)
    if nodes:
        return int(nodes[0])
    raise ValueError("the design has no stations to analyse: add a [stations] table naming the shaft nodes "
                     "to read, e.g. [stations] compressor_nose = 0 (docs/design-file.md)")


@dataclass(frozen=True)
class Contact:
    """Where a film touched: its eccentricity reached the contact limit.

    Attributes
    ----------
    t_s, speed_rpm : float
        Time (s) and speed (rpm) of the contact.
    bearing : str
    film : {"inner", "outer"}
    eccentricity : float
        ε = e / c at the contact.
    """

    t_s: float
    speed_rpm: float
    bearing: str
    film: str          # "inner" | "outer"
    eccentricity: float



@dataclass(frozen=True)
class RunUp:
    """Time history of a run-up at a fixed output rate (docs/runup.md).

    Inner-film whirl of bearing i = ``journal_xy_m[:, i] − ring_xy_m[:, i]``; outer-film whirl =
    ``ring_xy_m[:, i]``. Displacements are absolute (housing frame), m.

    Attributes
    ----------
    t_s, speed_rpm : ndarray (n,)
        Output times, s, and rotor speed, rpm.
    station_names, station_nodes : tuple
        The design's stations; ``displacement(station, "x")`` reads one.
    station_xy_m : ndarray (n, n_stations, 2)
    bearing_names : tuple of str
        The floating ring bearings, in design order.
    journal_xy_m, ring_xy_m : ndarray (n, n_frb, 2)
    ring_speed_ratio : ndarray (n, n_frb)
        Ω_ring / Ω.
    eccentricity : ndarray (n, n_frb, 2)
        Inner ``[..., 0]`` and outer ``[..., 1]`` film eccentricity ratios.
    contact : Contact or None
        Where a film touched.
    settings : dict
        Model options, solver settings used and step counts.
    wall_s : float
        Wall time, s.
    stop_reason : str
        "completed", "contact", "max_steps", "diverged", "newton_failed" or "interrupted".
    stop_info : dict or None
        Where an early stop happened.
    checkpoint : dict
        The integrator state at the stop (``simulate(..., resume=run)`` continues from it).

    Examples
    --------
    >>> from frbenv import load_design
    >>> from frbenv.runup import simulate
    >>> run = simulate(load_design(), 50_000, 50_000, 0.01)
    >>> run.station_names[:1], run.bearing_names, run.eccentricity.shape
    (('compressor_nose',), ('compressor_side', 'turbine_side'), (251, 2, 2))
    """

    t_s: np.ndarray                 # (n,) output times, s
    speed_rpm: np.ndarray           # (n,) rotor speed
    station_names: tuple[str, ...]
    station_nodes: tuple[int, ...]
    station_xy_m: np.ndarray        # (n, n_stations, 2)
    bearing_names: tuple[str, ...]  # floating ring bearings in design order
    journal_xy_m: np.ndarray        # (n, n_frb, 2)
    ring_xy_m: np.ndarray           # (n, n_frb, 2)
    ring_speed_ratio: np.ndarray    # (n, n_frb) Ω_ring / Ω
    eccentricity: np.ndarray        # (n, n_frb, 2) inner [..., 0], outer [..., 1]
    contact: Contact | None
    settings: dict
    wall_s: float
    angle_rad: np.ndarray = field(default_factory=lambda: np.zeros(0))   # (n,) rotation angle φ
    peak_eccentricity: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    # (n_frb, 2) largest ε seen at output samples and at every integrator step end
    stop_reason: str = "completed"  # one of STOP_REASONS
    stop_info: dict | None = None   # where an early stop happened: message, t_s, speed_rpm, bearing,
    #                                 film, eccentricity (None when completed)
    checkpoint: dict = field(default_factory=dict)
    # the integrator state at the stop (arrays: y, f0, st, emax, pos, n_chunks, fdm fields):
    # simulate(..., resume=this) continues the run from there (empty when completed)

    @property
    def default_station(self) -> str | int:
        """The station analysed when none is named (see `default_station`)."""
        return default_station(self.station_names, self.station_nodes)

    @property
    def completed(self) -> bool:
        """The run reached ``duration_s``."""
        return self.stop_reason == "completed"

    def failure(self) -> SimulationError | None:
        """The `SimulationError` of a run that stopped for a numerical
        reason ("max_steps", "diverged", "newton_failed"), with time, speed, bearing and film; None
        for a completed run or a contact (see ``contact``). A run stopped by Ctrl-C
        ("interrupted") raises KeyboardInterrupt here: a caller scoring runs must not score it."""
        if self.stop_reason == "interrupted":
            raise KeyboardInterrupt(self.stop_info.get("message", "interrupted") if self.stop_info else
                                    "interrupted")
        if self.stop_reason not in FAILED:
            return None
        i = self.stop_info or {}
        return SimulationError(i.get("message", self.stop_reason), t_s=float(i.get("t_s", math.nan)),
                               speed_rpm=float(i.get("speed_rpm", math.nan)), bearing=i.get("bearing", ""),
                               film=i.get("film", ""), eccentricity=float(i.get("eccentricity", 0.0)))

    def displacement(self, station: str | int, direction: str) -> np.ndarray:
        """Absolute shaft displacement at a station (name or node of a station), m."""
        if direction not in ("x", "y"):
            raise ValueError(f"direction must be 'x' or 'y', got {direction!r}")
        if isinstance(station, str):
            if station not in self.station_names:
                raise ValueError(f"unknown station {station!r}; the run-up has {list(self.station_names)}")
            i = self.station_names.index(station)
        else:
            if station not in self.station_nodes:
                raise ValueError(f"node {station!r} is not a station; stations are at nodes "
                                 f"{list(self.station_nodes)}")
            i = self.station_nodes.index(station)
        return self.station_xy_m[:, i, 0 if direction == "x" else 1]

    @property
    def max_eccentricity(self) -> dict[str, dict[str, float]]:
        """Largest eccentricity ratio of every film: {bearing: {"inner": ε, "outer": ε}}."""
        out = {}
        for i, name in enumerate(self.bearing_names):
            e = self.eccentricity[:, i, :].max(axis=0) if len(self.t_s) else np.zeros(2)
            if self.peak_eccentricity.shape[0] == len(self.bearing_names):
                e = np.maximum(e, self.peak_eccentricity[i])
            out[name] = {"inner": float(e[0]), "outer": float(e[1])}
        return out

    @property
    def sample_rate_hz(self) -> float:
        return float(1.0 / (self.t_s[1] - self.t_s[0])) if len(self.t_s) > 1 else math.nan

    def save(self, path: str | Path) -> Path:
        """Write the result as a compressed NPZ file (``load`` reads it back)."""
        path = Path(path)
        meta = {"station_names": list(self.station_names), "station_nodes": list(self.station_nodes),
                "bearing_names": list(self.bearing_names), "settings": self.settings,
                "wall_s": self.wall_s,
                "contact": None if self.contact is None else vars(self.contact),
                "stop_reason": self.stop_reason, "stop_info": self.stop_info}
        ckpt = {_CKPT + k: np.asarray(v) for k, v in self.checkpoint.items()}
        np.savez_compressed(path, **ckpt, t_s=self.t_s, speed_rpm=self.speed_rpm, station_xy_m=self.station_xy_m,
                            journal_xy_m=self.journal_xy_m, ring_xy_m=self.ring_xy_m,
                            ring_speed_ratio=self.ring_speed_ratio, eccentricity=self.eccentricity,
                            angle_rad=self.angle_rad, peak_eccentricity=self.peak_eccentricity,
                            meta=np.array(json.dumps(meta, default=_json_default)))
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> "RunUp":
        """Read a result written by `save` (files written before ``stop_reason`` existed
        load as "completed").

        Raises
        ------
        FileNotFoundError
            No such file.
        frbenv.model.errors.InputError
            Not a run-up NPZ file (garbage, truncated, missing arrays); the message names the file.
        """
        p = Path(path)
        if not p.is_file():
            raise FileNotFoundError(f"{p}: no such run-up file")
        with open_npz(p) as z:
            try:
                meta = json.loads(str(z["meta"]))
                c = meta["contact"]
                return cls(t_s=z["t_s"], speed_rpm=z["speed_rpm"],
                       station_names=tuple(meta["station_names"]),
                       station_nodes=tuple(int(v) for v in meta["station_nodes"]),
                       station_xy_m=z["station_xy_m"], bearing_names=tuple(meta["bearing_names"]),
                       journal_xy_m=z["journal_xy_m"], ring_xy_m=z["ring_xy_m"],
                       ring_speed_ratio=z["ring_speed_ratio"], eccentricity=z["eccentricity"],
                       contact=None if c is None else Contact(**c), settings=meta["settings"],
                       wall_s=float(meta["wall_s"]), angle_rad=z["angle_rad"],
                       peak_eccentricity=z["peak_eccentricity"],
                       stop_reason=str(meta.get("stop_reason", "completed")),
                       stop_info=meta.get("stop_info"),
                       checkpoint={k[len(_CKPT):]: z[k] for k in z.files if k.startswith(_CKPT)})
            except (KeyError, TypeError, ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
                why = "an array is not plain numbers" if "pickle" in str(exc) else f"{type(exc).__name__}: {exc}"
                raise InputError(f"{p}: not a run-up file written by RunUp.save ({why})") from None


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"cannot store {type(o).__name__} in the run-up settings")

