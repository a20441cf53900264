"""frbenv rotors in and out of ROSS (``ross-rotordynamics``, the ``[ross]`` extra; docs/ross.md).

`to_ross` builds a ``ross.Rotor`` of a design: the same Timoshenko shaft elements (material,
diameters, lengths, Cowper shear, rotary inertia, gyroscopics), the disks, every linear bearing as a
constant ``BearingElement``, every floating ring as a ROSS ``PointMass`` (mass ``ring_mass`` in x, y
and z) on a node of its own after the shaft nodes, its inner film as a speed-dependent
``BearingElement`` from the journal node to the ring node (``n_link``) and its outer film as one from
the ring node to the ground. The film coefficients are frbenv's own linearisation
(`frbenv.linear.system.film_equilibria`) at each of ``speeds_rpm``, each with the ring speed of
its torque balance at that speed; ROSS evaluates them at the rotor speed, exactly at the tabulated
speeds and by PCHIP in between. ROSS's damped modes of the result are frbenv's
(``stability(design, speed_rpm, model=LinearModel(reduce=False))``; tests/interop/test_ross.py).

`from_ross` turns a ROSS rotor back into a `Design`: shaft and
disks from the ROSS elements, constant bearings as ``linear`` bearings, the floating ring bearings
from its arguments (or, for a rotor of `to_ross`, from its film elements); ``design.to_toml``
writes it. ``frb import-ross`` does the same from a Python function that builds the ROSS rotor.

ROSS is imported inside these functions only (`frbenv.interop.ross_compat`).
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import numpy as np

from frbenv.interop.ross_compat import exact_interpolants, import_ross, lateral_dofs, speed_table_kwargs
from frbenv.model.checks import real
from frbenv.model.design import (Design, FloatingRingBearing, LinearBearing, Material, Oil, PlainJournalBearing,
                                 parse_design)
from frbenv.model.errors import DesignError, InputError, InputTypeError
from frbenv.model.toml_writer import design_to_dict
from frbenv.model.units import RAD_S_TO_RPM, RPM_TO_RAD_S

__all__ = ["to_ross", "from_ross", "film_tables", "ross_unbalance", "ross_dof_index", "ring_node"]

_K = ("kxx", "kxy", "kyx", "kyy")
_C = ("cxx", "cxy", "cyx", "cyy")


# --------------------------------------------------------------------------------------------
# frbenv -> ROSS
# --------------------------------------------------------------------------------------------
def _speeds(speeds_rpm) -> np.ndarray:
    try:
        arr = np.atleast_1d(np.asarray(speeds_rpm, dtype=float))
    except (TypeError, ValueError):
        raise InputTypeError(f"speeds_rpm must be a list of speeds in rpm, got {speeds_rpm!r}") from None
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"speeds_rpm must be a non-empty 1-D list of speeds in rpm, got {speeds_rpm!r}")
    if not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise InputError(f"speeds_rpm must be finite and > 0 (fluid films carry no load at rest), got {arr.tolist()}")
    if arr.size > 1 and not np.all(np.diff(arr) > 0):
        raise InputError(f"speeds_rpm must be strictly increasing, got {arr.tolist()}")
    return arr


def ring_node(design: Design, bearing: str) -> int:
    """The ROSS node of a floating ring bearing's ring in `to_ross`'s rotor.

    Parameters
    ----------
    design : Design
    bearing : str
        A floating ring bearing's name.

    Returns
    -------
    int
        ``n_nodes + i`` for the i-th floating ring bearing (ring nodes follow the shaft nodes, in
        bearing order).

    Raises
    ------
    InputError
        ``bearing`` is not a floating ring bearing of the design.

    Examples
    --------
    >>> from frbenv import load_design
    >>> ring_node(load_design(), "compressor_side"), ring_node(load_design(), "turbine_side")
    (17, 18)
    """
    names = [b.name for b in design.floating_ring_bearings]
    if bearing not in names:
        raise InputError(f"bearing {bearing!r} is not a floating ring bearing of {design.name!r} ({names})")
    return design.n_nodes + names.index(bearing)


def film_tables(design: Design, speeds_rpm, model=None) -> dict:
    """frbenv's film coefficients of every fluid-film bearing at ``speeds_rpm`` (rpm), the tables that
    `to_ross` hands to ROSS.

    The tables: ``{bearing name: {"inner": {kxx..cyy: array}, "outer": {...}, "ring_speed_ratio": array}}``
    for floating rings (semi-floating: ratio 0) and ``{name: {"film": {...}}}`` for plain journals;
    N/m and N s/m, force on the journal ΔF = −K Δq − C Δq̇ (inner film: q = journal − ring).
    Needs no ROSS.

    Parameters
    ----------
    design : Design
    speeds_rpm : sequence of float
        Shaft speeds, rpm.
    model : LinearModel, optional
        Film model, pressure torque, load scale, fixed ring speed ratio
        (`frbenv.linear.system.LinearModel`); default ``LinearModel(reduce=False)``.

    Returns
    -------
    dict
        As above, arrays over ``speeds_rpm``.

    Examples
    --------
    >>> from frbenv import load_design
    >>> t = film_tables(load_design(), [100_000, 200_000])
    >>> list(t["compressor_side"]), list(t["compressor_side"]["inner"])[:4]
    (['inner', 'outer', 'ring_speed_ratio'], ['kxx', 'kxy', 'kyx', 'kyy'])
    >>> [round(float(r), 2) for r in t["compressor_side"]["ring_speed_ratio"]]    # ring / shaft speed
    [0.27, 0.27]
    """
    from frbenv.linear.system import LinearModel, film_equilibria, prepare
    if not isinstance(design, Design):
        raise InputTypeError(f"design must be a frbenv Design, got {type(design).__name__}")
    model = LinearModel(reduce=False) if model is None else model
    if not isinstance(model, LinearModel):
        raise InputTypeError(f"model must be a frbenv.linear.system.LinearModel, got {type(model).__name__}")
    speeds = _speeds(speeds_rpm)
    frozen = prepare(design, model)
    per_speed = [film_equilibria(frozen, float(s), model) for s in speeds]
    out: dict[str, dict] = {}
    for i, b in enumerate(design.fluid_film_bearings):
        eqs = [row[i] for row in per_speed]
        if isinstance(b, FloatingRingBearing):
            out[b.name] = {"inner": _table([e.inner for e in eqs]), "outer": _table([e.outer for e in eqs]),
                           "ring_speed_ratio": np.array([float(e.ring_speed_ratio) for e in eqs])}
        else:
            out[b.name] = {"film": _table(eqs)}
    return out


def _table(states) -> dict:
    t = {}
    for names, attr in ((_K, "stiffness_n_m"), (_C, "damping_ns_m")):
        mats = np.array([np.asarray(getattr(s, attr), dtype=float) for s in states])
        for name, (r, c) in zip(names, ((0, 0), (0, 1), (1, 0), (1, 1))):
            t[name] = mats[:, r, c].copy()
    return t


def _refuse_inexpressible(design: Design) -> None:
    damping = design.structural_damping or {}
    if damping.get("alpha_1_s", 0.0) and any(d.mass_kg or d.diametral_inertia_kgm2 for d in design.disks):
        raise DesignError(
            f"design {design.name!r}: [structural_damping] alpha_1_s = {damping['alpha_1_s']!r} cannot be expressed "
            "in ROSS: its proportional damping C = alpha M + beta K belongs to the shaft elements, and frbenv's "
            "alpha M includes the disks' mass and inertia, which no ROSS element damps (beta_s alone maps exactly)")


def _material(rs, material: Material, name: str):
    return rs.Material(name=name, rho=material.density_kg_m3, E=material.youngs_modulus_pa,
                       Poisson=material.poisson_ratio)


def _bearing_element(rs, n, table, speeds_rad_s, *, n_link=None, tag, **meta):
    kwargs = {name: (table[name] if speeds_rad_s is not None else float(table[name])) for name in _K + _C}
    el = rs.BearingElement(n=n, n_link=n_link, tag=tag, **kwargs, **speed_table_kwargs(rs, speeds_rad_s))
    exact_interpolants(rs, el, speeds_rad_s, table)
    for key, value in meta.items():
        setattr(el, key, value)
    return el


def to_ross(design: Design, speeds_rpm=None, *, model=None):
    """The ROSS rotor of ``design``, its fluid films tabulated at ``speeds_rpm`` (rpm, > 0, rising).

    ROSS node numbers: shaft nodes ``0 .. n_nodes - 1`` as frbenv's; the ring of the i-th floating
    ring bearing on node ``n_nodes + i`` (`ring_node`). Element tags: the bearing's name for a
    linear or plain journal bearing; ``"<name> ring"``, ``"<name> inner film"``, ``"<name> outer film"``
    for a floating ring. The film elements carry ``frbenv_bearing`` (the frbenv bearing),
    ``frbenv_film`` ("inner", "outer", "film"), ``frbenv_ring_speed_ratio`` (per speed) and
    ``frbenv_oil``, which `from_ross` reads back. ``rotor.max_w`` is the design's top speed.

    ``speeds_rpm`` is required when the design has fluid-film bearings (ROSS evaluates the tables
    at the rotor speed; outside them it extrapolates linearly and warns). ``model``: the film
    switches of `frbenv.linear.system.LinearModel` (see `film_tables`).

    Parameters
    ----------
    design : Design
    speeds_rpm : sequence of float, optional
        Speeds of the film tables, rpm (> 0, rising); required with fluid-film bearings.
    model : LinearModel, optional
        Film switches (see `film_tables`).

    Returns
    -------
    ross.Rotor

    Raises
    ------
    DesignError
        What ROSS cannot express (structural damping ``alpha_1_s`` on a design with disks).
    InputError
        Bad speeds.
    RossMissingError
        ROSS is not installed (the ``[ross]`` extra).
    """
    if not isinstance(design, Design):
        raise InputTypeError(f"to_ross: design must be a frbenv Design, got {type(design).__name__}")
    _refuse_inexpressible(design)
    rs = import_ross()
    films = design.fluid_film_bearings
    if films and speeds_rpm is None:
        raise InputError(f"to_ross: design {design.name!r} has fluid-film bearings "
                         f"({', '.join(b.name for b in films)}): give speeds_rpm, the speeds (rpm) at which "
                         "frbenv linearises their films for ROSS")
    tables = film_tables(design, speeds_rpm, model) if films else {}
    speeds_rad_s = _speeds(speeds_rpm) * RPM_TO_RAD_S if films else None

    damping = design.structural_damping or {}
    alpha, beta = float(damping.get("alpha_1_s", 0.0)), float(damping.get("beta_s", 0.0))
    materials: dict[Material, Any] = {}

    def material(m: Material):
        if m not in materials:
            materials[m] = _material(rs, m, f"frbenv_material_{len(materials)}")
        return materials[m]

    shaft = [rs.ShaftElement(L=e.length_m, idl=e.inner_diameter_m, odl=e.outer_diameter_m,
                             material=material(e.material or design.material), n=i, shear_effects=True,
                             rotary_inertia=True, gyroscopic=True, shear_method_calc="cowper", alpha=alpha, beta=beta,
                             tag=f"shaft {i}")
             for i, e in enumerate(design.shaft)]
    tags: set[str] = set()
    disks = []
    for i, d in enumerate(design.disks):
        tag = d.name if d.name and d.name not in tags else f"disk {i}"
        tags.add(tag)
        disks.append(rs.DiskElement(n=d.node, m=d.mass_kg, Id=d.diametral_inertia_kgm2, Ip=d.polar_inertia_kgm2,
                                    tag=tag))
    bearings, masses = [], []
    for b in design.bearings:
        if isinstance(b, LinearBearing):
            table = {n: v for names, m in ((_K, b.stiffness_n_m), (_C, b.damping_ns_m))
                     for n, v in zip(names, (m[0][0], m[0][1], m[1][0], m[1][1]))}
            bearings.append(_bearing_element(rs, b.node, table, None, tag=b.name, frbenv_bearing=b))
        elif isinstance(b, PlainJournalBearing):
            bearings.append(_bearing_element(rs, b.node, tables[b.name]["film"], speeds_rad_s, tag=b.name,
                                             frbenv_bearing=b, frbenv_film="film", frbenv_oil=design.oil))
        else:
            node = ring_node(design, b.name)
            t = tables[b.name]
            meta = dict(frbenv_bearing=b, frbenv_oil=design.oil, frbenv_ring_speed_ratio=t["ring_speed_ratio"])
            masses.append(rs.PointMass(n=node, m=b.ring_mass, tag=f"{b.name} ring"))
            bearings.append(_bearing_element(rs, b.node, t["inner"], speeds_rad_s, n_link=node,
                                             tag=f"{b.name} inner film", frbenv_film="inner", **meta))
            bearings.append(_bearing_element(rs, node, t["outer"], speeds_rad_s, tag=f"{b.name} outer film",
                                             frbenv_film="outer", **meta))
    rotor = rs.Rotor(shaft_elements=shaft, disk_elements=disks, bearing_elements=bearings,
                     point_mass_elements=masses, max_w=design.max_speed_rpm * RPM_TO_RAD_S, tag=design.name)
    rotor.frbenv_speeds_rpm = None if speeds_rad_s is None else speeds_rad_s * RAD_S_TO_RPM
    return rotor


def ross_unbalance(design: Design) -> tuple[list[int], list[float], list[float]]:
    """The design's ``[[unbalance]]`` as ROSS's ``run_unbalance_response`` takes it: (nodes,
    magnitudes kg m, phases rad). Both put the force U Ω² (cos(Ωt + φ), sin(Ωt + φ)) on the node.

    Parameters
    ----------
    design : Design

    Returns
    -------
    (list of int, list of float, list of float)
        Nodes, magnitudes (kg m), phases (rad).

    Raises
    ------
    InputTypeError
        ``design`` is not a Design.

    Examples
    --------
    >>> import math
    >>> from frbenv import load_design
    >>> nodes, magnitudes, phases = ross_unbalance(load_design())
    >>> nodes, [round(math.degrees(p)) for p in phases]
    ([0, 3, 13, 16], [0, 90, 180, 270])
    """
    if not isinstance(design, Design):
        raise InputTypeError(f"ross_unbalance: design must be a frbenv Design, got {type(design).__name__}")
    return ([u.node for u in design.unbalance], [u.magnitude_kgm for u in design.unbalance],
            [math.radians(u.phase_deg) for u in design.unbalance])


def ross_dof_index(rotor) -> np.ndarray:
    """Indices into ROSS's matrices (``rotor.M()``, ``rotor.K(speed)``, ...) and response vectors of
    frbenv's full DOFs in frbenv's order: ``[x, y, θx, θy]`` = ROSS ``[x, y, alpha, beta]`` of each
    shaft node, then ``[x, y]`` of each ring (point mass) in bearing order. ``rotor.M()[np.ix_(i, i)]``
    is frbenv's M of ``system_matrices(design, speed, LinearModel(reduce=False))``.

    Parameters
    ----------
    rotor : ross.Rotor
        A rotor of `to_ross`.

    Returns
    -------
    ndarray of int
    """
    return lateral_dofs(rotor)


# --------------------------------------------------------------------------------------------
# ROSS -> frbenv
# --------------------------------------------------------------------------------------------
def _element_name(el) -> str:
    return f"{type(el).__name__} {getattr(el, 'tag', None)!r} at node {getattr(el, 'n', '?')}"


def _values(el, name) -> np.ndarray:
    return np.asarray(getattr(el, name, [0.0]), dtype=float).ravel()


def _constant(el) -> bool:
    return all(np.ptp(_values(el, n)) == 0.0 for n in _K + _C)


def _shaft(shaft_elements) -> tuple[list[dict], Material, float, float]:
    els = sorted(shaft_elements, key=lambda e: e.n)
    if not els:
        raise DesignError("from_ross: the ROSS rotor has no shaft elements")
    rows, mats, alphas, betas = [], [], set(), set()
    for i, e in enumerate(els):
        who = f"from_ross: shaft element {getattr(e, 'tag', i)!r} (n={e.n})"
        if type(e).__name__ != "ShaftElement":
            raise DesignError(f"{who}: a ROSS {type(e).__name__} has no frbenv equivalent (shaft elements only)")
        if e.n != i:
            raise DesignError(f"{who}: frbenv needs one shaft element per span, numbered 0, 1, 2, ... from the "
                              f"first node (element {i} is on node {e.n}: a layered or gapped ROSS shaft)")
        if e.idl != e.idr or e.odl != e.odr:
            raise DesignError(f"{who}: tapered (idl {e.idl:g}, idr {e.idr:g}, odl {e.odl:g}, odr {e.odr:g} m); "
                              "frbenv's elements are uniform: split it into uniform elements in ROSS first")
        for flag in ("shear_effects", "rotary_inertia", "gyroscopic"):
            if not getattr(e, flag, True):
                raise DesignError(f"{who}: {flag}=False; frbenv's element is the full Timoshenko beam (shear, "
                                  "rotary inertia and gyroscopics)")
        if getattr(e, "shear_method_calc", "cowper") != "cowper":
            raise DesignError(f"{who}: shear_method_calc={e.shear_method_calc!r}; frbenv uses Cowper's shear factor")
        for load in ("axial_force", "torque"):
            if getattr(e, load, 0.0):
                raise DesignError(f"{who}: {load}={getattr(e, load)!r}; frbenv's shaft carries no axial load or torque")
        m = e.material
        mats.append(Material(youngs_modulus_pa=float(m.E), poisson_ratio=float(m.Poisson),
                             density_kg_m3=float(m.rho)))
        alphas.add(float(getattr(e, "alpha", 0.0)))
        betas.add(float(getattr(e, "beta", 0.0)))
        rows.append({"length_m": float(e.L), "outer_diameter_m": float(e.odl), "inner_diameter_m": float(e.idl)})
    if len(alphas) > 1 or len(betas) > 1:
        raise DesignError(f"from_ross: the shaft elements' proportional damping differs between elements (alpha "
                          f"{sorted(alphas)}, beta {sorted(betas)}); frbenv's [structural_damping] is one alpha, beta")
    base = max(mats, key=mats.count)          # the commonest material, the first of equals
    for row, m in zip(rows, mats):
        if not row["inner_diameter_m"]:
            del row["inner_diameter_m"]
        if m != base:
            row["material"] = {"youngs_modulus_pa": m.youngs_modulus_pa, "poisson_ratio": m.poisson_ratio,
                               "density_kg_m3": m.density_kg_m3}
    return rows, base, alphas.pop(), betas.pop()


def _rotor_damping(rotor, alpha: float, beta: float) -> tuple[float, float]:
    """ROSS 3's rotor-level damping: modal damping is refused; global C = alpha M0 + beta K0 (shaft,
    disks and point masses) is frbenv's [structural_damping] when no point mass is in M0."""
    if getattr(rotor, "modal_damping_ratio", None) is not None:
        raise DesignError("from_ross: the ROSS rotor has modal damping (modal_damping_ratio); frbenv's structural "
                          "damping is proportional, C = alpha M + beta K: give alpha, beta instead")
    g_alpha, g_beta = float(getattr(rotor, "alpha", 0.0) or 0.0), float(getattr(rotor, "beta", 0.0) or 0.0)
    if not (g_alpha or g_beta):
        return alpha, beta
    if getattr(rotor, "point_mass_elements", []):
        raise DesignError("from_ross: the ROSS rotor's global proportional damping (alpha, beta) also damps its point "
                          "masses; frbenv's structural damping is the shaft's and the disks' only")
    return g_alpha, g_beta


def _bearing_rows(bearings) -> list[dict]:
    rows = []
    for b in bearings:
        if isinstance(b, Mapping):
            rows.append(dict(b))
        elif isinstance(b, (FloatingRingBearing, LinearBearing, PlainJournalBearing)):
            probe = Design(name="x", max_speed_rpm=1.0, material=Material(1.0, 0.3, 1.0),
                           shaft=(), bearings=(b,))
            rows.append(design_to_dict(probe)["bearing"][0])
        else:
            raise InputTypeError(f"from_ross: bearings must hold frbenv bearings or [[bearing]] tables (dicts), got "
                                 f"{type(b).__name__}")
    return rows


def _oil_row(oil) -> dict | None:
    if oil is None or isinstance(oil, Mapping):
        return None if oil is None else dict(oil)
    if isinstance(oil, Oil):
        probe = Design(name="x", max_speed_rpm=1.0, material=Material(1.0, 0.3, 1.0), shaft=(), oil=oil)
        return design_to_dict(probe)["oil"]
    raise InputTypeError(f"from_ross: oil must be a frbenv Oil or an [oil] table (dict), got {type(oil).__name__}")


def from_ross(rotor, *, bearings: Iterable = (), oil=None, name: str | None = None,
              max_speed_rpm: float | None = None, unbalance: Iterable = (), stations: Mapping | None = None) -> Design:
    """A frbenv `Design` of a ROSS rotor (``design.to_toml(path)`` writes it).

    Parameters
    ----------
    rotor : ross.Rotor
        6-DOF ROSS rotor: uniform Timoshenko ``ShaftElement`` s numbered 0, 1, ... (Cowper shear, no
        axial load), ``DiskElement`` s, bearings.
    bearings : iterable of frbenv bearings or ``[[bearing]]`` tables (dicts, docs/design-file.md)
        The floating ring (or plain journal, linear) bearings, each naming its shaft ``node``. A ROSS
        bearing on that node is replaced, and with it whatever it links to (a ring point mass and its
        bearing to the ground). Other ROSS bearings with constant coefficients become ``linear``
        bearings named by their tag; speed-dependent or linked ones must be replaced here (refused,
        naming them, otherwise). The film elements of a rotor of `to_ross` are read back as
        the frbenv bearings they came from.
    oil : frbenv Oil or ``[oil]`` table, optional
        Required with fluid-film bearings (default: the oil `to_ross` attached, if any).
    name, max_speed_rpm : optional
        Design name (default the rotor's tag) and top speed, rpm (default ``rotor.max_w``, rad/s).
    unbalance : iterable of ``[[unbalance]]`` tables, optional
    stations : mapping name -> node, optional
        Default: ``nose`` (node 0), ``tail`` (last node) and each bearing's name at its node.

    Returns
    -------
    Design

    Raises
    ------
    DesignError
        Naming the ROSS element or the field that frbenv cannot take.
    InputTypeError
        ``rotor`` is not a ``ross.Rotor``.
    """
    for attr in ("shaft_elements", "disk_elements", "bearing_elements"):
        if not hasattr(rotor, attr):
            raise InputTypeError(f"from_ross: rotor must be a ross.Rotor, got {type(rotor).__name__}")
    shaft, material, alpha, beta = _shaft(rotor.shaft_elements)
    alpha, beta = _rotor_damping(rotor, alpha, beta)
    n_nodes = len(shaft) + 1
    given = _bearing_rows(bearings)
    for i, row in enumerate(given):
        if not isinstance(row.get("node"), int) or isinstance(row.get("node"), bool):
            raise DesignError(f"from_ross: bearings[{i}] {row.get('name', '')!r}: field 'node' must name the shaft "
                              f"node (an integer 0..{n_nodes - 1}), got {row.get('node')!r}")
    given_nodes = {row["node"] for row in given}
    rows, oil_row, seen = [], _oil_row(oil), set()
    removed_links: set[int] = set()
    for el in sorted(rotor.bearing_elements, key=lambda e: e.n):
        b = getattr(el, "frbenv_bearing", None)
        if el.n in given_nodes:
            if el.n_link is not None:
                removed_links.add(int(el.n_link))
            continue
        if b is not None and getattr(el, "frbenv_film", None) is not None:
            if b.name not in seen and b.node not in given_nodes:
                seen.add(b.name)
                rows.extend(_bearing_rows([b]))
                if oil_row is None and getattr(el, "frbenv_oil", None) is not None:
                    oil_row = _oil_row(el.frbenv_oil)
            continue
        if el.n >= n_nodes:            # on a node off the shaft: only as part of a replaced ring
            if el.n in removed_links and el.n_link is None:
                continue
            raise DesignError(f"from_ross: {_element_name(el)} sits on a node off the shaft (a support or ring "
                              "mass): frbenv has no such node; give the floating ring bearing of the shaft node it "
                              "links to in bearings=")
        if el.n_link is not None:
            raise DesignError(f"from_ross: {_element_name(el)} links to node {el.n_link}: frbenv takes a linked "
                              "bearing only as a floating ring; give a floating ring bearing for node "
                              f"{el.n} in bearings=")
        if not _constant(el):
            raise DesignError(f"from_ross: {_element_name(el)} has speed-dependent coefficients: frbenv computes "
                              "its fluid films itself; give a floating ring or plain journal bearing for node "
                              f"{el.n} in bearings= (or a linear bearing at one speed)")
        if any(np.any(_values(el, m)) for m in ("mxx", "mxy", "myx", "myy")):
            raise DesignError(f"from_ross: {_element_name(el)} has added mass coefficients; frbenv's linear "
                              "bearing has stiffness and damping only")
        k = [[float(_values(el, n)[0]) for n in pair] for pair in (_K[:2], _K[2:])]
        c = [[float(_values(el, n)[0]) for n in pair] for pair in (_C[:2], _C[2:])]
        rows.append({"type": "linear", "name": str(el.tag if el.tag is not None else f"bearing{len(rows)}"),
                     "node": int(el.n), "stiffness_n_m": k, "damping_ns_m": c})
    rows.extend(given)
    rows.sort(key=lambda r: r["node"])
    for p in getattr(rotor, "point_mass_elements", []):
        ours = any(getattr(el, "frbenv_film", None) == "outer" and el.n == p.n for el in rotor.bearing_elements)
        if p.n in removed_links or ours:
            continue
        raise DesignError(f"from_ross: point mass {p.tag!r} at node {p.n} is not the ring of a floating ring bearing "
                          "given in bearings=; frbenv has no free point mass")
    disks = []
    for i, d in enumerate(rotor.disk_elements):
        if type(d).__name__ != "DiskElement":
            raise DesignError(f"from_ross: {_element_name(d)} has no frbenv equivalent (rigid DiskElement only)")
        disks.append({"name": str(d.tag) if d.tag is not None else f"disk {i}", "node": int(d.n),
                      "mass_kg": float(d.m), "diametral_inertia_kgm2": float(d.Id), "polar_inertia_kgm2": float(d.Ip)})
    if max_speed_rpm is None:
        top = getattr(rotor, "max_w", None) or getattr(rotor, "rated_w", None)
        if top is None:
            raise InputError("from_ross: give max_speed_rpm (the ROSS rotor has no max_w or rated_w)")
        max_speed_rpm = float(top) * RAD_S_TO_RPM
    max_speed_rpm = real(max_speed_rpm, "max_speed_rpm", low=0.0, low_open=True)
    if name is None:
        name = str(getattr(rotor, "tag", None) or "ROSS rotor")
    if stations is None:
        stations = {"nose": 0, "tail": n_nodes - 1}
        stations.update({str(r.get("name", f"bearing{i}")): r["node"] for i, r in enumerate(rows)
                         if str(r.get("name")) not in stations})
    data: dict[str, Any] = {"name": name, "max_speed_rpm": max_speed_rpm,
                            "material": {"youngs_modulus_pa": material.youngs_modulus_pa,
                                         "poisson_ratio": material.poisson_ratio,
                                         "density_kg_m3": material.density_kg_m3},
                            "shaft": shaft}
    if disks:
        data["disk"] = disks
    if rows:
        data["bearing"] = rows
    if oil_row is not None:
        data["oil"] = oil_row
    if unbalance:
        data["unbalance"] = [dict(u) for u in unbalance]
    data["stations"] = dict(stations)
    if alpha or beta:
        data["structural_damping"] = {"alpha_1_s": alpha, "beta_s": beta}
    return parse_design(data, source=f"from_ross({name!r})")
