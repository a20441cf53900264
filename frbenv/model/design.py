"""Design files: the TOML schema of docs/design-file.md as frozen dataclasses.

A `Design` describes one machine: shaft elements, rigid disks, bearings (floating ring or
linear), oil, unbalance planes and named output stations. All values are SI; names carry units.

>>> design = load_design()                          # the embedded baseline turbocharger
>>> design = design.with_clearances(inner=1.2, outer=1.1)   # multipliers of the nominal clearances
>>> design.to_toml("my.toml")
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from frbenv.model.checks import real
from frbenv.model.errors import DesignError
from frbenv.model.toml_writer import design_to_dict, dumps_toml

BASELINE = "baseline"


# --------------------------------------------------------------------------------------------
# dataclasses
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Material:
    """Isotropic elastic material (``[material]``).

    Parameters
    ----------
    youngs_modulus_pa : float
        Pa (> 0).
    poisson_ratio : float
        In (−1, 0.5).
    density_kg_m3 : float
        kg/m³ (> 0).
    """

    youngs_modulus_pa: float
    poisson_ratio: float
    density_kg_m3: float

    @property
    def shear_modulus_pa(self) -> float:
        return self.youngs_modulus_pa / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class ShaftElement:
    """Hollow circular Timoshenko beam element; node i is its left end (z from the compressor nose).

    Parameters
    ----------
    length_m, outer_diameter_m : float
        m (> 0).
    inner_diameter_m : float
        Bore, m (0: solid; smaller than the outer diameter).
    material : Material, optional
        None: the design's ``[material]``.
    """

    length_m: float
    outer_diameter_m: float
    inner_diameter_m: float = 0.0
    material: Material | None = None   # None: the design's [material]


@dataclass(frozen=True)
class Disk:
    """Rigid disk lumped at a shaft node (impellers, nuts, collars).

    Parameters
    ----------
    node : int
    mass_kg : float
        kg (≥ 0).
    diametral_inertia_kgm2, polar_inertia_kgm2 : float
        kg m² (≥ 0).
    name : str
    """

    node: int
    mass_kg: float
    diametral_inertia_kgm2: float
    polar_inertia_kgm2: float
    name: str = ""


@dataclass(frozen=True)
class FloatingRingBearing:
    """Floating ring bearing: inner film (shaft in ring bore) and outer film (ring in housing).

    Inner film: radius ``journal_radius_m``, clearance ``inner_clearance_m``, length ``inner_length_m``.
    Outer film: radius ``ring_outer_radius_m``, clearance ``outer_clearance_m``, length ``outer_length_m``.
    Ring mass and polar inertia are taken from the file or, when absent, from the geometry: a ring of
    bore ``journal_radius_m``, outer radius ``ring_outer_radius_m`` and width ``outer_length_m``.
    Maps, environments and searches change the clearances by multipliers (`with_clearances`).

    Parameters
    ----------
    name : str
    node : int
        Shaft node of the journal.
    journal_radius_m, inner_clearance_m, outer_clearance_m, inner_length_m, outer_length_m : float
        m; a clearance is below 10 % of the journal radius.
    ring_outer_radius_m : float
        m.
    ring_mass_kg, ring_polar_inertia_kgm2 : float, optional
        kg, kg m² (default: from the geometry and ``ring_density_kg_m3``).
    ring_density_kg_m3 : float
        kg/m³ (bronze by default).
    film_model : {"short", "fdm"}
        Closed-form short-bearing films, or the finite-difference Reynolds solver.
    feed : BearingFeed, optional
        The ``[bearing.feed]`` table (`frbenv.model.feed`): holes or grooves, supply pressures.
    thermal : {"off", "lumped"}
        Fixed film rises of ``[oil]``, or the lumped thermal model (`frbenv.thermal`).
    heat_transfer : mapping, optional
        ``[bearing.heat_transfer]`` inputs of the thermal model.

    Examples
    --------
    >>> ring = load_design().floating_ring_bearings[0]
    >>> ring.name, round(ring.inner_clearance_m * 1e6, 1), round(ring.outer_clearance_m * 1e6, 1)   # µm
    ('compressor_side', 15.0, 45.0)
    """

    name: str
    node: int
    journal_radius_m: float
    inner_clearance_m: float
    outer_clearance_m: float
    inner_length_m: float
    outer_length_m: float
    ring_outer_radius_m: float
    ring_mass_kg: float | None = None
    ring_polar_inertia_kgm2: float | None = None
    ring_density_kg_m3: float = 8800.0   # bronze
    film_model: str = "short"            # "short" (closed form) | "fdm" (frbenv.films.fdm)
    feed: Any = None                     # frbenv.model.feed.BearingFeed (the optional [bearing.feed] table)
    thermal: str = "off"                 # "off" (fixed film rises of [oil]) | "lumped" (frbenv.thermal)
    heat_transfer: Mapping[str, float] | None = None   # [bearing.heat_transfer] inputs of frbenv.thermal
    type: str = field(default="floating_ring", init=False)

    @property
    def ring_mass(self) -> float:
        """Ring mass, kg."""
        if self.ring_mass_kg is not None:
            return self.ring_mass_kg
        ro, ri = self.ring_outer_radius_m, self.journal_radius_m
        return self.ring_density_kg_m3 * math.pi * (ro**2 - ri**2) * self.outer_length_m

    @property
    def ring_polar_inertia(self) -> float:
        """Ring polar moment of inertia, kg m²."""
        if self.ring_polar_inertia_kgm2 is not None:
            return self.ring_polar_inertia_kgm2
        ro, ri = self.ring_outer_radius_m, self.journal_radius_m
        return 0.5 * self.ring_mass * (ro**2 + ri**2)

    def with_clearances(self, inner: float = 1.0, outer: float = 1.0) -> "FloatingRingBearing":
        """This bearing with its clearances multiplied by ``inner`` and ``outer``."""
        return dataclasses.replace(self, inner_clearance_m=self.inner_clearance_m * inner,
                                   outer_clearance_m=self.outer_clearance_m * outer)


@dataclass(frozen=True)
class LinearBearing:
    """Linear bearing: film force on the shaft F = −K q − C q̇, q = (x, y) of the node.

    Parameters
    ----------
    name : str
    node : int
    stiffness_n_m : 2×2 tuple
        K, N/m (the full matrix: cross-coupling allowed).
    damping_ns_m : 2×2 tuple
        C, N s/m.
    """

    name: str
    node: int
    stiffness_n_m: tuple[tuple[float, float], tuple[float, float]]
    damping_ns_m: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    type: str = field(default="linear", init=False)


@dataclass(frozen=True)
class PlainJournalBearing:
    """Plain (fixed-bush) short journal bearing: one oil film, the bush at rest.

    Used for verification against the classical rigid-rotor stability thresholds (docs/validation.md §3)
    and for machines with plain bearings; film viscosity at inlet + the inner-film rise.

    Parameters
    ----------
    name : str
    node : int
    journal_radius_m, clearance_m, length_m : float
        m.
    """

    name: str
    node: int
    journal_radius_m: float
    clearance_m: float
    length_m: float
    type: str = field(default="plain_journal", init=False)


#: outer-film options of a semi-floating ring (frbenv.films.damper.FILMS)
DAMPER_FILMS = ("pi", "full")


@dataclass(frozen=True)
class SemiFloatingRingBearing(FloatingRingBearing):
    """Semi-floating ring bearing: a floating ring bearing whose ring is kept from spinning (an
    anti-rotation pin): inner film = the journal against the stationary ring, outer film = a
    squeeze-film damper (``damper_film`` "pi", cavitated, or "full" 2π; optional end seals of axial
    length ``damper_seal_length_m`` and leakage gap ``damper_seal_gap_m``, frbenv.films.damper).
    A subclass of `FloatingRingBearing`: the ring's translation DOFs, clearance multipliers
    and geometry are those of a floating ring; its spin is fixed at 0 (docs/semi_floating.md)."""

    damper_film: str = "pi"
    damper_seal_length_m: float | None = None
    damper_seal_gap_m: float | None = None
    type: str = field(default="semi_floating", init=False)

    @property
    def damper_seal(self) -> float:
        """Seal parameter β of the outer film (0: open ends), β = 6 ℓ_s c³ / (L g_s³)
        (`frbenv.films.damper.seal_parameter`)."""
        if self.damper_seal_length_m is None:
            return 0.0
        return 6.0 * self.damper_seal_length_m * self.outer_clearance_m ** 3 / (
            self.outer_length_m * self.damper_seal_gap_m ** 3)


def is_semi_floating(bearing) -> bool:
    """True for a semi-floating ring bearing (ring spin fixed at 0)."""
    return isinstance(bearing, SemiFloatingRingBearing)


Bearing = FloatingRingBearing | SemiFloatingRingBearing | LinearBearing | PlainJournalBearing
FluidFilmBearing = (FloatingRingBearing, PlainJournalBearing)


@dataclass(frozen=True)
class Oil:
    """Lubricant and its supply; exactly one of ``grade``, ``vogel``, ``walther`` is given.

    ``vogel`` = {a_pa_s, b_k, c_c}: μ = a·exp(b/(T_C + c)).
    ``walther`` = {a, b, density_kg_m3}: log10 log10(ν_cSt + 0.7) = a − b·log10(T_K).

    Parameters
    ----------
    inlet_temperature_c : float
        Oil supply temperature, °C.
    inlet_pressure_pa : float
        Supply gauge pressure, Pa.
    inner_film_temperature_rise_k, outer_film_temperature_rise_k : float
        Film temperature above the inlet, K (without the thermal model).
    grade : str, optional
        A named grade (`frbenv.model.oil.GRADES`).
    vogel, walther : mapping, optional
        The oil's own viscosity fit.
    """

    inlet_temperature_c: float
    inlet_pressure_pa: float = 0.0
    inner_film_temperature_rise_k: float = 0.0
    outer_film_temperature_rise_k: float = 0.0
    grade: str | None = None
    vogel: Mapping[str, float] | None = None
    walther: Mapping[str, float] | None = None

    @property
    def inner_film_temperature_c(self) -> float:
        return self.inlet_temperature_c + self.inner_film_temperature_rise_k

    @property
    def outer_film_temperature_c(self) -> float:
        return self.inlet_temperature_c + self.outer_film_temperature_rise_k


@dataclass(frozen=True)
class Unbalance:
    """Unbalance U = m·e at a node, phase from +x toward +y at rotation angle zero.

    Parameters
    ----------
    node : int
    magnitude_kgm : float
        U, kg m.
    phase_deg : float
        Degrees.
    """

    node: int
    magnitude_kgm: float
    phase_deg: float = 0.0


@dataclass(frozen=True)
class Design:
    """A whole machine: one design file (docs/design-file.md), frozen, SI inside.

    Build one with `load_design` (or `parse_design` from TOML data); change it with
    `with_clearances` and `replace_bearing`, which return new designs.

    Parameters
    ----------
    name : str
    max_speed_rpm : float
        Top speed of the machine, rpm.
    material : Material
        Shaft material (an element may give its own).
    shaft : tuple of ShaftElement
        From the compressor nose (node 0) on; element i joins nodes i and i + 1.
    disks, bearings, unbalance : tuples of Disk, bearings, Unbalance
    oil : Oil or None
        Required with fluid-film bearings.
    stations : mapping str -> int
        Named output nodes (``compressor_nose``, bearing names, ...).
    structural_damping : mapping or None
        ``{alpha_1_s, beta_s}``: C = α M + β K.
    tip_clearance_m : mapping str -> float
        Radial wheel tip clearance of named stations, m (`frbenv.model.tip`).
    """

    name: str
    max_speed_rpm: float
    material: Material
    shaft: tuple[ShaftElement, ...]
    disks: tuple[Disk, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    oil: Oil | None = None
    unbalance: tuple[Unbalance, ...] = ()
    stations: Mapping[str, int] = field(default_factory=dict)
    structural_damping: Mapping[str, float] | None = None   # {alpha_1_s, beta_s}: C = αM + βK
    #: optional radial wheel tip clearance of named stations, m ([tip_clearance_m], frbenv.model.tip)
    tip_clearance_m: Mapping[str, float] = field(default_factory=dict)

    @property
    def n_nodes(self) -> int:
        return len(self.shaft) + 1

    @property
    def floating_ring_bearings(self) -> tuple[FloatingRingBearing, ...]:
        return tuple(b for b in self.bearings if isinstance(b, FloatingRingBearing))

    @property
    def fluid_film_bearings(self) -> tuple[FloatingRingBearing | PlainJournalBearing, ...]:
        """Bearings whose static load comes from the FE reactions (pinned supports)."""
        return tuple(b for b in self.bearings if isinstance(b, FluidFilmBearing))

    def station_node(self, station: str | int) -> int:
        """Node index of a named station (or a node index given directly)."""
        if isinstance(station, int):
            if not 0 <= station < self.n_nodes:
                raise ValueError(f"node {station} outside the shaft (0..{self.n_nodes - 1})")
            return station
        if station not in self.stations:
            raise ValueError(f"unknown station {station!r}; the design has {sorted(self.stations)}")
        return self.stations[station]

    def with_clearances(self, inner: float = 1.0, outer: float = 1.0, *,
                        bearing: str | int | None = None) -> "Design":
        """The design with clearance multipliers applied to every FRB (or to one, by name or index).

        Multipliers refer to this design's clearances: ``with_clearances(1.2, 1.1)`` of the nominal
        design gives inner clearances 1.2× and outer 1.1× nominal. Semi-floating rings count as
        floating rings; linear and plain bearings are left as they are.

        Parameters
        ----------
        inner, outer : float
            Multipliers (> 0) of the inner and outer film clearances.
        bearing : str or int, optional
            Only this bearing (name or index in ``bearings``); default: every floating ring.

        Returns
        -------
        Design

        Raises
        ------
        InputError
            A multiplier is not a finite number > 0.
        ValueError
            No bearing ``bearing`` in the design.
        DesignError
            A new clearance is 10 % of the journal radius or more (not a film clearance).

        Examples
        --------
        >>> ring = load_design().with_clearances(1.2, 1.1).floating_ring_bearings[0]
        >>> round(ring.inner_clearance_m * 1e6, 3), round(ring.outer_clearance_m * 1e6, 3)   # µm
        (18.0, 49.5)
        """
        inner = real(inner, "clearance multiplier inner", low=0.0, low_open=True)
        outer = real(outer, "clearance multiplier outer", low=0.0, low_open=True)
        if bearing is not None and not any(
                (b.name == bearing if isinstance(bearing, str) else i == bearing)
                for i, b in enumerate(self.bearings)):
            raise ValueError(f"no bearing {bearing!r} in design {self.name!r}")
        new = []
        for i, b in enumerate(self.bearings):
            selected = bearing is None or (b.name == bearing if isinstance(bearing, str) else i == bearing)
            if selected and isinstance(b, FloatingRingBearing):
                b = b.with_clearances(inner, outer)
                for film, c in (("inner", b.inner_clearance_m), ("outer", b.outer_clearance_m)):
                    if c >= 0.1 * b.journal_radius_m:      # the design file's rule for a film clearance
                        raise DesignError(
                            f"with_clearances({inner:g}, {outer:g}): bearing {b.name!r} {film} clearance "
                            f"{c:.4g} m is not a film clearance (must be < 10 % of the journal radius "
                            f"{b.journal_radius_m:g} m)")
            new.append(b)
        return dataclasses.replace(self, bearings=tuple(new))

    def replace_bearing(self, name: str, **changes: Any) -> "Design":
        """The design with fields of one bearing changed (``dataclasses.replace`` semantics)."""
        names = [b.name for b in self.bearings]
        if name not in names:
            raise ValueError(f"no bearing {name!r}; the design has {names}")
        new = tuple(dataclasses.replace(b, **changes) if b.name == name else b for b in self.bearings)
        return validate(dataclasses.replace(self, bearings=new))

    def to_dict(self) -> dict:
        """Plain-data form, identical in layout to the TOML file."""
        out = design_to_dict(self)
        if self.tip_clearance_m:           # absent when empty: the hash of a design without one is unchanged
            out["tip_clearance_m"] = dict(self.tip_clearance_m)
        return out

    def to_toml(self, path: str | Path | None = None) -> str:
        """Write the design as TOML (to ``path`` if given); returns the text."""
        text = dumps_toml(self.to_dict())
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    @property
    def hash(self) -> str:
        """sha256 of the canonical JSON of the design (stable across processes)."""
        blob = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"), default=repr)
        return hashlib.sha256(blob.encode()).hexdigest()


# --------------------------------------------------------------------------------------------
# loading and validation
# --------------------------------------------------------------------------------------------
def parse_design(data: Mapping[str, Any], source: str = "<design>") -> Design:
    """Build and validate a `Design` from TOML data (the tables of a design file, as `tomllib`
    reads them); errors name ``source``, table and field (`DesignError`)."""
    from frbenv.model.design_parse import build_design
    return build_design(data, source)


def validate(design: Design) -> Design:
    """Re-validate a programmatically changed design through the file rules."""
    return parse_design(design.to_dict(), source=f"<design {design.name!r}>")


def load_design(path: str | Path | None = None) -> Design:
    """Load and validate a design file (TOML; its fields: docs/design-file.md).

    Parameters
    ----------
    path : str or Path, optional
        The file; ``None`` (or ``"baseline"``) gives the embedded baseline turbocharger.

    Returns
    -------
    Design

    Raises
    ------
    FileNotFoundError
        No such file.
    DesignError
        A folder, not UTF-8 text, not TOML, or a table or field the schema refuses (the message
        names file, table and field).
    TypeError
        ``path`` is neither a path nor None.

    Examples
    --------
    >>> load_design().name, load_design().max_speed_rpm
    ('baseline turbocharger', 220000.0)
    """
    if path is not None and not isinstance(path, (str, Path)):
        raise TypeError(f"load_design: path must be a file path (str or Path) or None, got "
                        f"{type(path).__name__} {path!r}")
    if path is None or str(path) == BASELINE:
        text = resources.files("frbenv").joinpath("data/baseline.toml").read_text(encoding="utf-8")
        source = "frbenv/data/baseline.toml"
    else:
        p = Path(path)
        if p.is_dir():
            raise DesignError(f"{p}: is a folder, not a design file")
        if not p.is_file():
            raise FileNotFoundError(f"design file not found: {p}")
        try:
            text, source = p.read_text(encoding="utf-8"), str(p)
        except UnicodeDecodeError as exc:
            raise DesignError(f"{p}: not a UTF-8 text file ({exc.reason} at byte {exc.start}); a design file "
                              "is TOML text") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{source}: not valid TOML: {exc}") from None
    return parse_design(data, source=source)
