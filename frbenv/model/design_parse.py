"""Reading a design file's tables into a `frbenv.model.design.Design`: the material, shaft,
disk, bearing, oil, unbalance and damping tables, each checked (types, signs, nodes on the shaft,
the plausibility rules) with messages naming the file, table and field.

Reached through `frbenv.model.design.parse_design` (and `load_design`, `validate`); this module
imports the design classes, so import it after `frbenv.model.design`, as those functions do.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

from frbenv.model.design import (DAMPER_FILMS, Bearing, Design, Disk, FloatingRingBearing, FluidFilmBearing,
                                 LinearBearing, Material, Oil, PlainJournalBearing, SemiFloatingRingBearing,
                                 ShaftElement, Unbalance)
from frbenv.model.design_tables import (_DAMPING, _DISK, _FRB, _HEAT, _LINEAR, _MATERIAL, _OIL, _PLAIN,
                                        _REQUIRED_TOP, _SEMI, _SHAFT, _TOP, _UNBALANCE, _VOGEL, _WALTHER, _Ctx,
                                        _check_table, _positive)


def _material(ctx: _Ctx, where: str, raw: Any) -> Material:
    t = _check_table(ctx, where, raw, _MATERIAL, tuple(_MATERIAL))
    _positive(ctx, where, t, "youngs_modulus_pa", "density_kg_m3")
    if not -1.0 < t["poisson_ratio"] < 0.5:
        raise ctx.fail(where, f"field 'poisson_ratio' must lie in (-1, 0.5), got {t['poisson_ratio']!r}")
    return Material(**t)


def _matrix2(ctx: _Ctx, where: str, key: str, raw: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    ok = (isinstance(raw, list) and len(raw) == 2
          and all(isinstance(r, list) and len(r) == 2 for r in raw)
          and all(isinstance(v, (int, float)) and not isinstance(v, bool) for r in raw for v in r))
    if not ok:
        raise ctx.fail(where, f"field {key!r} must be a 2x2 array [[xx, xy], [yx, yy]] of numbers, got {raw!r}")
    m = tuple(tuple(float(v) for v in r) for r in raw)
    if not all(math.isfinite(v) for r in m for v in r):
        raise ctx.fail(where, f"field {key!r} must be finite, got {raw!r}")
    return m  # type: ignore[return-value]


def _bearing(ctx: _Ctx, i: int, raw: Any) -> Bearing:
    where = f"[[bearing]] #{i}"
    if isinstance(raw, dict) and "name" in raw:
        where += f" {raw['name']!r}"
    if not isinstance(raw, dict):
        raise ctx.fail(where, f"must be a table, got {type(raw).__name__}")
    kind = raw.get("type", "floating_ring")
    if kind in ("floating_ring", "semi_floating"):
        required = ("node", "journal_radius_m", "inner_clearance_m", "outer_clearance_m",
                    "inner_length_m", "outer_length_m", "ring_outer_radius_m")
        if kind == "semi_floating":
            for key in ("film_model", "feed", "thermal", "heat_transfer"):
                if key in raw:
                    raise ctx.fail(where, f"field {key!r} is not supported with type 'semi_floating' (short "
                                   "films with the fixed rises of [oil] only; docs/semi_floating.md)")
        t = _check_table(ctx, where, raw, _SEMI if kind == "semi_floating" else _FRB, required)
        t.pop("type", None)
        t.setdefault("name", f"bearing{i}")
        _positive(ctx, where, t, "journal_radius_m", "inner_clearance_m", "outer_clearance_m",
                  "inner_length_m", "outer_length_m", "ring_outer_radius_m", "ring_mass_kg",
                  "ring_polar_inertia_kgm2", "ring_density_kg_m3")
        for key in ("inner_clearance_m", "outer_clearance_m"):     # before the ring radius: a µm typed as m
            if t[key] >= 0.1 * t["journal_radius_m"]:
                raise ctx.fail(where, f"field {key!r} = {t[key]!r} m is not a film clearance "
                               f"(must be < 10 % of the journal radius {t['journal_radius_m']!r} m)")
        if t["ring_outer_radius_m"] <= t["journal_radius_m"] + t["inner_clearance_m"]:
            raise ctx.fail(where, "field 'ring_outer_radius_m' must exceed journal_radius_m + "
                           f"inner_clearance_m, got {t['ring_outer_radius_m']!r}")
        if kind == "semi_floating":
            return _semi_floating(ctx, where, t)
        if t.get("film_model", "short") not in ("short", "fdm"):
            raise ctx.fail(where, f"field 'film_model' must be 'short' or 'fdm', got {t['film_model']!r}")
        if t.get("thermal", "off") not in ("off", "lumped"):
            raise ctx.fail(where, f"field 'thermal' must be 'off' or 'lumped', got {t['thermal']!r}")
        if "heat_transfer" in t:
            hw = where + " heat_transfer"
            t["heat_transfer"] = _check_table(ctx, hw, t["heat_transfer"], _HEAT, ())
            _positive(ctx, hw, t["heat_transfer"], "oil_specific_heat_j_kgk", "oil_density_kg_m3", "oil_conductivity_w_mk")
            _positive(ctx, hw, t["heat_transfer"], "film_nusselt", "ring_conductivity_w_mk", "shaft_htc_w_m2k",
                      "housing_htc_w_m2k", allow_zero=True)
        if "feed" in t:
            from frbenv.model.feed import bearing_feed_from_table, check_bearing_feed
            try:
                t["feed"] = bearing_feed_from_table(t["feed"], where="feed")
                b = FloatingRingBearing(**t)
                check_bearing_feed(b)
            except (TypeError, ValueError) as exc:
                raise ctx.fail(where, str(exc)) from None
            return b
        return FloatingRingBearing(**t)
    if kind == "linear":
        t = _check_table(ctx, where, raw, _LINEAR, ("node", "stiffness_n_m"))
        t.pop("type", None)
        t.setdefault("name", f"bearing{i}")
        t["stiffness_n_m"] = _matrix2(ctx, where, "stiffness_n_m", t["stiffness_n_m"])
        if "damping_ns_m" in t:
            t["damping_ns_m"] = _matrix2(ctx, where, "damping_ns_m", t["damping_ns_m"])
        return LinearBearing(**t)
    if kind == "plain_journal":
        t = _check_table(ctx, where, raw, _PLAIN, ("node", "journal_radius_m", "clearance_m", "length_m"))
        t.pop("type", None)
        t.setdefault("name", f"bearing{i}")
        _positive(ctx, where, t, "journal_radius_m", "clearance_m", "length_m")
        if t["clearance_m"] >= 0.1 * t["journal_radius_m"]:
            raise ctx.fail(where, f"field 'clearance_m' = {t['clearance_m']!r} m is not a film clearance "
                           f"(must be < 10 % of the journal radius {t['journal_radius_m']!r} m)")
        return PlainJournalBearing(**t)
    raise ctx.fail(where, "field 'type' must be 'floating_ring', 'plain_journal' or 'linear' (or 'semi_floating'), "
                   f"got {kind!r}")


def _semi_floating(ctx: _Ctx, where: str, t: dict) -> SemiFloatingRingBearing:
    if t.get("damper_film", "pi") not in DAMPER_FILMS:
        raise ctx.fail(where, f"field 'damper_film' must be 'pi' or 'full', got {t['damper_film']!r}")
    seal = [k for k in ("damper_seal_length_m", "damper_seal_gap_m") if k in t]
    if len(seal) == 1:
        other = ({"damper_seal_length_m", "damper_seal_gap_m"} - set(seal)).pop()
        raise ctx.fail(where, f"field {seal[0]!r} needs {other!r} too (an end seal has a length and a gap)")
    _positive(ctx, where, t, "damper_seal_length_m", "damper_seal_gap_m")
    return SemiFloatingRingBearing(**t)


def _oil(ctx: _Ctx, raw: Any) -> Oil:
    where = "[oil]"
    t = _check_table(ctx, where, raw, _OIL, ("inlet_temperature_c",))
    given = [k for k in ("grade", "vogel", "walther") if k in t]
    if len(given) != 1:
        raise ctx.fail(where, f"give exactly one of 'grade', 'vogel', 'walther' (got {given or 'none'})")
    if "grade" in t:
        from frbenv.model.oil import GRADES
        if t["grade"] not in GRADES:
            raise ctx.fail(where, f"field 'grade': unknown oil grade {t['grade']!r} "
                           f"(known: {', '.join(sorted(GRADES))})")
    if "vogel" in t:
        t["vogel"] = _check_table(ctx, "[oil.vogel]", t["vogel"], _VOGEL, tuple(_VOGEL))
        _positive(ctx, "[oil.vogel]", t["vogel"], "a_pa_s", "b_k")
    if "walther" in t:
        t["walther"] = _check_table(ctx, "[oil.walther]", t["walther"], _WALTHER, tuple(_WALTHER))
        _positive(ctx, "[oil.walther]", t["walther"], "b", "density_kg_m3")
    _positive(ctx, where, t, "inlet_pressure_pa", "inner_film_temperature_rise_k",
              "outer_film_temperature_rise_k", allow_zero=True)
    if t["inlet_temperature_c"] <= -273.15:
        raise ctx.fail(where, f"field 'inlet_temperature_c' below absolute zero: {t['inlet_temperature_c']!r}")
    return Oil(**t)


def build_design(data: Mapping[str, Any], source: str = "<design>") -> Design:
    """`frbenv.model.design.parse_design`: the design file's checks, table by table."""
    ctx = _Ctx(source)
    top = _check_table(ctx, "top level", dict(data), _TOP, _REQUIRED_TOP)
    if not top["name"].strip():
        raise ctx.fail("top level", "field 'name' must not be empty")
    _positive(ctx, "top level", top, "max_speed_rpm")
    material = _material(ctx, "[material]", top["material"])

    shaft = []
    if not top["shaft"]:
        raise ctx.fail("[[shaft]]", "at least one shaft element is required")
    for i, raw in enumerate(top["shaft"]):
        where = f"[[shaft]] #{i}"
        t = _check_table(ctx, where, raw, _SHAFT, ("length_m", "outer_diameter_m"))
        _positive(ctx, where, t, "length_m", "outer_diameter_m")
        _positive(ctx, where, t, "inner_diameter_m", allow_zero=True)
        if t.get("inner_diameter_m", 0.0) >= t["outer_diameter_m"]:
            raise ctx.fail(where, f"field 'inner_diameter_m' = {t['inner_diameter_m']!r} must be smaller "
                           f"than outer_diameter_m = {t['outer_diameter_m']!r}")
        if "material" in t:
            t["material"] = _material(ctx, where + " material", t["material"])
        shaft.append(ShaftElement(**t))
    n_nodes = len(shaft) + 1

    def node_ok(where: str, node: int) -> None:
        if not 0 <= node < n_nodes:
            raise ctx.fail(where, f"field 'node' = {node} outside the shaft (nodes 0..{n_nodes - 1})")

    disks = []
    for i, raw in enumerate(top.get("disk", [])):
        where = f"[[disk]] #{i}"
        if isinstance(raw, dict) and "name" in raw:
            where += f" {raw['name']!r}"
        t = _check_table(ctx, where, raw, _DISK,
                         ("node", "mass_kg", "diametral_inertia_kgm2", "polar_inertia_kgm2"))
        node_ok(where, t["node"])
        _positive(ctx, where, t, "mass_kg", "diametral_inertia_kgm2", "polar_inertia_kgm2", allow_zero=True)
        disks.append(Disk(**t))

    bearings = []
    for i, raw in enumerate(top.get("bearing", [])):
        b = _bearing(ctx, i, raw)
        where = f"[[bearing]] #{i} {b.name!r}"
        node_ok(where, b.node)
        for j, other in enumerate(bearings):
            if other.node == b.node:
                raise ctx.fail(where, f"field 'node' = {b.node}: bearing #{j} {other.name!r} already sits on this node")
            if other.name == b.name:
                raise ctx.fail(where, f"field 'name' = {b.name!r} repeats bearing #{j}")
        bearings.append(b)

    oil = _oil(ctx, top["oil"]) if "oil" in top else None
    if oil is None and any(isinstance(b, FluidFilmBearing) for b in bearings):
        raise ctx.fail("[oil]", "missing table: required when the design has a fluid-film bearing")

    unbalance = []
    for i, raw in enumerate(top.get("unbalance", [])):
        where = f"[[unbalance]] #{i}"
        t = _check_table(ctx, where, raw, _UNBALANCE, ("node", "magnitude_kgm"))
        node_ok(where, t["node"])
        _positive(ctx, where, t, "magnitude_kgm", allow_zero=True)
        unbalance.append(Unbalance(**t))

    stations = {}
    for key, node in top.get("stations", {}).items():
        where = f"[stations] {key!r}"
        if isinstance(node, bool) or not isinstance(node, int):
            raise ctx.fail(where, f"must be an integer node index, got {node!r}")
        node_ok(where, node)
        stations[key] = node

    damping = None
    if "structural_damping" in top:
        damping = _check_table(ctx, "[structural_damping]", top["structural_damping"], _DAMPING, ())
        _positive(ctx, "[structural_damping]", damping, "alpha_1_s", "beta_s", allow_zero=True)

    tip = {}
    if "tip_clearance_m" in top:
        where = "[tip_clearance_m]"
        raw_tip = top["tip_clearance_m"]
        for key in raw_tip:
            if key not in stations:
                raise ctx.fail(f"{where} {key!r}", f"{key!r} is not a station of [stations] "
                               f"(the design has {sorted(stations) or 'none'}): name the station first, e.g. "
                               f"[stations] {key} = <node>")
        tip = _check_table(ctx, where, top["tip_clearance_m"], dict.fromkeys(stations, float), ())
    from frbenv.model.plausibility import check_plausible, check_tip_clearances
    check_plausible(top, shaft, disks, bearings, oil, ctx.fail)
    check_tip_clearances(tip, shaft, ctx.fail)
    return Design(name=top["name"], max_speed_rpm=top["max_speed_rpm"], material=material,
                  shaft=tuple(shaft), disks=tuple(disks), bearings=tuple(bearings), oil=oil,
                  unbalance=tuple(unbalance), stations=stations, structural_damping=damping,
                  tip_clearance_m=tip)
