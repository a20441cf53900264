"""Oil feed of the films: feed holes or grooves at a film's mid-plane, a floating ring bearing's
``[bearing.feed]`` table, supply pressures and the ring's centrifugal head (data model; the
finite-difference film `frbenv.films.fdm` solves with them)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from frbenv.model.checks import integer, real
from frbenv.model.errors import InputError, InputTypeError

__all__ = ["OIL_DENSITY_KG_M3", "Feed", "BearingFeed", "feed_from_table", "bearing_feed_from_table",
           "check_bearing_feed", "check_feed_geometry", "supply_pressure_pa", "inner_supply_pressure_pa"]

#: Default oil density for the centrifugal head, kg/m³ (mineral oil near 100 °C).
OIL_DENSITY_KG_M3 = 850.0


# ---------------------------------------------------------------------------------------------
# inputs
@dataclass(frozen=True)
class Feed:
    """Oil feed of a film at its mid-plane (the ``feed`` table of a bearing).

    ``type`` "holes": ``n_holes`` round holes of ``hole_diameter_m``, the first at ``angle_deg``
    (from +x toward +y, in the bearing surface's frame), the others equally spaced. ``type``
    "groove": a circumferential groove of axial width ``groove_width_m`` (0: a line source).
    ``pressure_pa``: gauge supply pressure; None takes the oil's ``inlet_pressure_pa``.
    """

    type: str
    n_holes: int = 0
    hole_diameter_m: float = 0.0
    angle_deg: float = 0.0
    pressure_pa: float | None = None
    groove_width_m: float = 0.0

    def __post_init__(self):
        _check_feed(self, "feed")


def _check_feed(feed: Feed, where: str) -> None:
    if feed.type not in ("holes", "groove"):
        raise InputError(f"{where}: type must be 'holes' or 'groove', got {feed.type!r}")
    if feed.type == "holes":
        integer(feed.n_holes, f"{where}: n_holes", low=1)
        real(feed.hole_diameter_m, f"{where}: hole_diameter_m", low=0.0, low_open=True)
    else:
        real(feed.groove_width_m, f"{where}: groove_width_m", low=0.0)
    real(feed.angle_deg, f"{where}: angle_deg")
    if feed.pressure_pa is not None:
        real(feed.pressure_pa, f"{where}: pressure_pa", low=0.0)


_FEED_KEYS = {"type", "n_holes", "hole_diameter_m", "angle_deg", "pressure_pa", "groove_width_m"}


def feed_from_table(table: Mapping[str, Any], where: str = "[bearing.feed]") -> Feed:
    """A `Feed` from a TOML table; unknown keys and bad values raise naming ``where``."""
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: must be a table, got {type(table).__name__}")
    unknown = set(table) - _FEED_KEYS
    if unknown:
        raise InputError(f"{where}: unknown field(s) {sorted(unknown)} "
                         f"(allowed: {', '.join(sorted(_FEED_KEYS))})")
    if "type" not in table:
        raise InputError(f"{where}: missing field 'type' ('holes' or 'groove')")
    kind = table["type"]
    if kind == "holes":
        for key in ("n_holes", "hole_diameter_m"):
            if key not in table:
                raise InputError(f"{where}: missing field {key!r} for type 'holes'")
    kw = {k: table[k] for k in _FEED_KEYS if k in table}
    try:
        return Feed(**kw)
    except (TypeError, ValueError) as exc:
        msg = str(exc).removeprefix("feed: ")
        raise type(exc)(f"{where}: {msg}") from None


def supply_pressure_pa(feed: Feed | None, oil=None) -> float:
    """Supply pressure of a feed: its ``pressure_pa``, else the oil's ``inlet_pressure_pa``, Pa."""
    if feed is None:
        return 0.0
    if feed.pressure_pa is not None:
        return float(feed.pressure_pa)
    if oil is None:
        return 0.0
    return float(getattr(oil, "inlet_pressure_pa", 0.0) or 0.0)


def inner_supply_pressure_pa(supply_pa: float, ring_speed_rad_s: float, ring_outer_radius_m: float,
                             ring_bore_radius_m: float, density_kg_m3: float = OIL_DENSITY_KG_M3
                             ) -> float:
    """Supply pressure at the ring bore after the radial holes of a spinning ring, Pa.

    p_i = max(0, p_supply − ½ ρ Ω_r² (R_o² − R_i²)): the oil column in the holes turns with the
    ring, so its pressure rises outward by the centrifugal head; the inner film sees less (and is
    starved when the head exceeds the supply: floored at ambient).
    """
    where = "inner_supply_pressure_pa"
    p = real(supply_pa, f"{where}: supply_pa", low=0.0)
    w = real(ring_speed_rad_s, f"{where}: ring_speed_rad_s")
    ro = real(ring_outer_radius_m, f"{where}: ring_outer_radius_m", low=0.0, low_open=True)
    ri = real(ring_bore_radius_m, f"{where}: ring_bore_radius_m", low=0.0, low_open=True)
    rho = real(density_kg_m3, f"{where}: density_kg_m3", low=0.0, low_open=True)
    if ro <= ri:
        raise InputError(f"inner_supply_pressure_pa: ring_outer_radius_m ({ro}) must exceed "
                         f"ring_bore_radius_m ({ri})")
    return max(0.0, p - 0.5 * rho * w * w * (ro * ro - ri * ri))


def check_feed_geometry(feed, length, radius) -> None:
    """Raise ValueError if a feed does not fit its film (hole or groove wider than the film)."""
    if feed is None:
        return
    if feed.type == "holes":
        if feed.hole_diameter_m >= length:
            raise InputError(f"feed: hole_diameter_m ({feed.hole_diameter_m}) must be smaller than "
                             f"the film length ({length})")
        if feed.n_holes * feed.hole_diameter_m >= 2.0 * math.pi * radius:
            raise InputError(f"feed: {feed.n_holes} holes of {feed.hole_diameter_m} m do not fit "
                             f"on the circumference 2πR = {2 * math.pi * radius} m")
    elif feed.groove_width_m >= length:
        raise InputError(f"feed: groove_width_m ({feed.groove_width_m}) must be smaller than the "
                         f"film length ({length})")


# ---------------------------------------------------------------------------------------------
# floating ring bearings: the [bearing.feed] table and the ring equilibrium
@dataclass(frozen=True)
class BearingFeed:
    """Oil feed of a floating ring bearing (the optional ``feed`` table of ``[[bearing]]``).

    ``outer``: feed of the outer film from the housing (holes fixed in the housing, or a groove);
    ``inner``: feed of the inner film through the ring (holes fixed in the ring, or a groove in
    its bore). ``pressure_pa``: gauge supply pressure of both (a film's own ``pressure_pa``
    overrides it); None takes the oil's ``inlet_pressure_pa``. ``ring_centrifugal``: the inner
    supply is lowered by the centrifugal head of the spinning ring's radial holes
    (`inner_supply_pressure_pa`, density ``oil_density_kg_m3``).
    """

    inner: Feed | None = None
    outer: Feed | None = None
    pressure_pa: float | None = None
    ring_centrifugal: bool = True
    oil_density_kg_m3: float = OIL_DENSITY_KG_M3

    def __post_init__(self):
        for key in ("inner", "outer"):
            v = getattr(self, key)
            if v is not None and not isinstance(v, Feed):
                raise InputTypeError(f"feed: {key} must be a Feed or None, got {type(v).__name__}")
        if self.pressure_pa is not None:
            real(self.pressure_pa, "feed: pressure_pa", low=0.0)
        if not isinstance(self.ring_centrifugal, bool):
            raise InputError(f"feed: ring_centrifugal must be true or false, got {self.ring_centrifugal!r}")
        real(self.oil_density_kg_m3, "feed: oil_density_kg_m3", low=0.0, low_open=True)

    def supply_pa(self, film: str, oil=None) -> float:
        """Supply pressure at the feed of ``film`` ("inner"/"outer") before any centrifugal head, Pa."""
        f = getattr(self, film)
        if f is not None and f.pressure_pa is not None:
            return float(f.pressure_pa)
        if self.pressure_pa is not None:
            return float(self.pressure_pa)
        return float(getattr(oil, "inlet_pressure_pa", 0.0) or 0.0) if oil is not None else 0.0

    def to_dict(self) -> dict:
        """Plain data in the layout of the TOML table (defaults and None left out)."""
        out: dict[str, Any] = {}
        if self.pressure_pa is not None:
            out["pressure_pa"] = float(self.pressure_pa)
        if not self.ring_centrifugal:
            out["ring_centrifugal"] = False
        if self.oil_density_kg_m3 != OIL_DENSITY_KG_M3:
            out["oil_density_kg_m3"] = float(self.oil_density_kg_m3)
        for key in ("inner", "outer"):
            f = getattr(self, key)
            if f is None:
                continue
            d: dict[str, Any] = {"type": f.type}
            if f.type == "holes":
                d["n_holes"] = int(f.n_holes)
                d["hole_diameter_m"] = float(f.hole_diameter_m)
            elif f.groove_width_m:
                d["groove_width_m"] = float(f.groove_width_m)
            if f.angle_deg:
                d["angle_deg"] = float(f.angle_deg)
            if f.pressure_pa is not None:
                d["pressure_pa"] = float(f.pressure_pa)
            out[key] = d
        return out


_BEARING_FEED_KEYS = {"inner", "outer", "pressure_pa", "ring_centrifugal", "oil_density_kg_m3"}


def bearing_feed_from_table(table: Mapping[str, Any], where: str = "[bearing.feed]") -> BearingFeed:
    """A `BearingFeed` from the ``feed`` table of a floating ring bearing.

    Raises ValueError/TypeError naming ``where`` and the field for unknown keys or bad values.
    """
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: must be a table, got {type(table).__name__}")
    unknown = set(table) - _BEARING_FEED_KEYS
    if unknown:
        raise InputError(f"{where}: unknown field(s) {sorted(unknown)} "
                         f"(allowed: {', '.join(sorted(_BEARING_FEED_KEYS))})")
    kw: dict[str, Any] = {}
    for key in ("inner", "outer"):
        if key in table:
            kw[key] = feed_from_table(table[key], f"{where}.{key}")
    for key in ("pressure_pa", "ring_centrifugal", "oil_density_kg_m3"):
        if key in table:
            kw[key] = table[key]
    try:
        return BearingFeed(**kw)
    except (TypeError, ValueError) as exc:
        msg = str(exc).removeprefix("feed: ")
        raise type(exc)(f"{where}: {msg}") from None


def check_bearing_feed(bearing, where: str = "feed") -> None:
    """Raise ValueError if a feed does not fit its film (hole or groove wider than the film)."""
    feed = getattr(bearing, "feed", None)
    if feed is None:
        return
    for key, length, radius in (("inner", bearing.inner_length_m, bearing.journal_radius_m),
                                ("outer", bearing.outer_length_m, bearing.ring_outer_radius_m)):
        f = getattr(feed, key)
        try:
            check_feed_geometry(f, length, radius)
        except ValueError as exc:
            raise InputError(f"{where}.{key}: {str(exc).removeprefix('feed: ')}") from None
