"""The result of a run-up: :class:`RunUp` (time history at a fixed output rate) and :class:`Contact`.

Layout and units: docs/runup.md ("Result"); DOF and sign conventions: docs/architecture.md.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Contact", "RunUp", "FILMS"]

FILMS = ("inner", "outer")


@dataclass(frozen=True)
class Contact:
    """Where a film touched: its eccentricity reached the contact limit."""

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
                "contact": None if self.contact is None else vars(self.contact)}
        np.savez_compressed(path, t_s=self.t_s, speed_rpm=self.speed_rpm, station_xy_m=self.station_xy_m,
                            journal_xy_m=self.journal_xy_m, ring_xy_m=self.ring_xy_m,
                            ring_speed_ratio=self.ring_speed_ratio, eccentricity=self.eccentricity,
                            angle_rad=self.angle_rad, peak_eccentricity=self.peak_eccentricity,
                            meta=np.array(json.dumps(meta, default=_json_default)))
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    @classmethod
    def load(cls, path: str | Path) -> "RunUp":
        """Read a result written by :meth:`save`."""
        with np.load(Path(path), allow_pickle=False) as z:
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
                       peak_eccentricity=z["peak_eccentricity"])


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"cannot store {type(o).__name__} in the run-up settings")

