"""Bearing options as design settings: the same rotor with floating or semi-floating rings, with or
without the lumped thermal model, for the searches (`frb optimize --bearing-type/--thermal`, the
environments' ``bearing_type=``/``thermal=``).

``with_bearing_options(design, bearing_type="semi_floating")`` makes every floating ring bearing a
semi-floating one of the same geometry (ring spin fixed at 0, a π-film squeeze damper outside, no
seals; its ring mass and inertia kept); ``thermal="lumped"`` switches the lumped thermal model on
for every floating ring bearing ("off": off). ``None`` leaves a setting as the design has it. A
semi-floating ring has no thermal model (docs/semi_floating.md): asking for both is an error.
"""
from __future__ import annotations

import dataclasses

from frbenv.model.design import Design, FloatingRingBearing, SemiFloatingRingBearing
from frbenv.model.errors import InputError

__all__ = ["BEARING_TYPES", "THERMAL_MODES", "with_bearing_options"]

BEARING_TYPES = ("floating_ring", "semi_floating")
THERMAL_MODES = ("off", "lumped")


def _fields(b: FloatingRingBearing) -> dict:
    """Every field a floating ring bearing is built from (all of them: nothing dropped)."""
    return {f.name: getattr(b, f.name) for f in dataclasses.fields(FloatingRingBearing) if f.init}


def _semi_floating(b: FloatingRingBearing) -> SemiFloatingRingBearing:
    if b.film_model != "short":
        raise InputError(f"bearing {b.name!r}: film_model {b.film_model!r}: a semi-floating ring takes short films")
    if b.thermal != "off":
        raise InputError(f"bearing {b.name!r}: thermal {b.thermal!r}: a semi-floating ring has no thermal model "
                         "(set thermal='off' to convert it)")
    kw = _fields(b)
    for name in ("feed", "heat_transfer"):          # a semi-floating ring refuses them (docs/semi_floating.md)
        if kw[name] is not None:
            raise InputError(f"bearing {b.name!r}: its {name} has no meaning for a semi-floating ring")
    return SemiFloatingRingBearing(**kw)


def _floating(b: SemiFloatingRingBearing) -> FloatingRingBearing:
    return FloatingRingBearing(**_fields(b))


def with_bearing_options(design: Design, *, bearing_type: str | None = None, thermal: str | None = None) -> Design:
    """``design`` with every ring bearing of ``bearing_type`` and ``thermal`` (module docstring).

    Parameters
    ----------
    design : Design
    bearing_type : {"floating_ring", "semi_floating"}, optional
        Every ring bearing floating or semi-floating (same geometry); None: as the design has it.
    thermal : {"off", "lumped"}, optional
        The lumped thermal model of every floating ring bearing; None: as the design has it.

    Returns
    -------
    Design
        The design itself when both are None or already so.

    Raises
    ------
    InputError
        An unknown option, a design without ring bearings, or a semi-floating ring asked to be
        thermal (or one with an fdm film, a feed or heat-transfer table).
    """
    if bearing_type is not None and bearing_type not in BEARING_TYPES:
        raise InputError(f"bearing_type must be one of {', '.join(BEARING_TYPES)}, got {bearing_type!r}")
    if thermal is not None and thermal not in THERMAL_MODES:
        raise InputError(f"thermal must be one of {', '.join(THERMAL_MODES)}, got {thermal!r}")
    if bearing_type is None and thermal is None:
        return design
    if not design.floating_ring_bearings:
        raise InputError(f"design {design.name!r} has no ring bearings for bearing_type/thermal")
    bearings = []
    for b in design.bearings:
        if isinstance(b, FloatingRingBearing):
            semi = isinstance(b, SemiFloatingRingBearing)
            if bearing_type == "semi_floating" and not semi:
                if thermal == "off":
                    b = dataclasses.replace(b, thermal="off", heat_transfer=None)
                b = _semi_floating(b)
            elif bearing_type == "floating_ring" and semi:
                b = _floating(b)
            if thermal is not None:
                if isinstance(b, SemiFloatingRingBearing):
                    if thermal == "lumped":
                        raise InputError(f"bearing {b.name!r}: a semi-floating ring has no thermal model "
                                         "(thermal='lumped' takes floating rings)")
                else:
                    b = dataclasses.replace(b, thermal=thermal)
        bearings.append(b)
    out = dataclasses.replace(design, bearings=tuple(bearings))
    return design if out.hash == design.hash else out
