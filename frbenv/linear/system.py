"""Linear rotor–bearing system: FE rotor, linear bearings and floating rings on linearised films.

Model (defaults of the linear screen, each switchable through `LinearModel`):

* each floating ring bearing adds a 2-DOF ring mass ``[x, y]`` (appended after the shaft DOFs in
  bearing order), joined to its journal node by the inner film's K, C (relative coordinates
  journal − ring) and to the housing by the outer film's K, C;
* the films are linearised at the static equilibrium of that speed: the rotor weight shared by
  the FE static reactions (FRBs as pinned supports), the ring weight added on the outer film, the
  ring speed from the full torque balance (or a fixed ring speed ratio), the film viscosities at
  inlet + the design's temperature rises (a bearing with ``thermal = "lumped"``: its lumped thermal
  state at that speed, docs/thermal.md §7); a semi-floating ring (``type = "semi_floating"``) does not
  spin and its damper is linearised centred (K = 0, closed-form C; docs/semi_floating.md §2);
* the ring speed is frozen (no spin DOF); gyroscopics Ω·G of the shaft; no other damping unless
  the design asks for structural damping;
* the shaft is reduced by Craig–Bampton (``reduce=True``): the x, y DOFs of every bearing node are
  kept, the interior is represented by its fixed-interface modes up to ``cutoff_factor`` × the
  design's top speed (and at least ``min_modes``). tests/frbenv/test_linear.py checks that this
  moves no log dec below running speed by more than 1e-3 against the full model.

``include_undamped`` is no model switch but what the linear point metrics (min log dec of maps and
environments, `frbenv.linear.points`) count: undamped local modes are left out unless it is
True. It is a field here so that it travels with the model into the evaluation store's key.
"""
from __future__ import annotations

import collections
import dataclasses
import json
import threading
from dataclasses import dataclass

import numpy as np

from frbenv.model.design import Design, FloatingRingBearing, is_semi_floating
from frbenv.rotor import DOF_PER_NODE, Rotor, assemble, linear_bearing_matrices, static_deflection
from frbenv.model.units import RPM_TO_RAD_S


@dataclass(frozen=True)
class LinearModel:
    """Switches of the linear rotor–FRB model (defaults as in the module docstring)."""

    ring_speed_ratio: float | None = None   # None: from the torque balance
    pressure_torque: bool = True            # pressure term ½(r×F)_z in the torque balance
    load_scale: float = 1.0                 # multiplies the static loads (1 = gravity)
    reduce: bool = True                     # Craig–Bampton reduction of the shaft
    cutoff_factor: float = 8.0              # keep fixed-interface modes below this × top speed (Hz)
    min_modes: int = 8
    film_model: str | None = None           # "short" | "fdm"; None: each bearing's film_model
    fdm_grid: tuple[int, int] = (48, 12)    # (n_theta, n_z) of the finite-difference films
    fdm_cavitation: str = "gumbel"          # cavitation of the FDM films: gumbel | reynolds | none
    include_undamped: bool = False          # the point metrics (min log dec ...) count undamped local modes


@dataclass(frozen=True)
class FrozenRotor:
    """The speed-independent part of the system: rotor matrices, static loads, DOF map."""

    design: Design
    rotor: Rotor
    loads_n: tuple[tuple[float, float], ...]   # static load on each fluid-film journal, N
    T: np.ndarray          # (n_shaft_full, n_shaft) shaft reduction basis (identity if not reduced)
    M: np.ndarray          # shaft matrices in the (reduced) coordinates, linear bearings included in K, C
    K: np.ndarray
    C: np.ndarray
    G: np.ndarray
    journal_rows: dict     # bearing node -> index of its x DOF in the (reduced) coordinates (y = x + 1)

    @property
    def n_shaft(self) -> int:
        return self.T.shape[1]

    @property
    def n_dof(self) -> int:
        return self.n_shaft + 2 * len(self.design.floating_ring_bearings)

    def expansion(self) -> np.ndarray:
        """Map from system coordinates to full DOFs (shaft DOFs of docs/architecture.md (conventions), then rings)."""
        n_r = 2 * len(self.design.floating_ring_bearings)
        E = np.zeros((self.rotor.n_dof + n_r, self.n_dof))
        E[:self.rotor.n_dof, :self.n_shaft] = self.T
        E[self.rotor.n_dof:, self.n_shaft:] = np.eye(n_r)
        return E


def craig_bampton(M: np.ndarray, K: np.ndarray, boundary: list[int], n_modes_max: int,
                  cutoff_rad_s: float, min_modes: int) -> np.ndarray | None:
    """Craig–Bampton basis T (boundary DOFs first, then fixed-interface modes); None if the
    interior is not held by the boundary (singular K_ii)."""
    import scipy.linalg
    n = M.shape[0]
    interior = np.setdiff1d(np.arange(n), boundary)
    Kii = K[np.ix_(interior, interior)]
    try:
        cho = scipy.linalg.cho_factor(Kii)
    except np.linalg.LinAlgError:
        return None
    psi = -scipy.linalg.cho_solve(cho, K[np.ix_(interior, boundary)])
    w2, phi = scipy.linalg.eigh(Kii, M[np.ix_(interior, interior)])
    keep = max(min_modes, int(np.sum(w2 <= cutoff_rad_s**2)))
    keep = min(keep, n_modes_max, len(w2))
    T = np.zeros((n, len(boundary) + keep))
    T[boundary, :len(boundary)] = np.eye(len(boundary))
    T[np.ix_(interior, np.arange(len(boundary)))] = psi
    T[np.ix_(interior, np.arange(len(boundary), len(boundary) + keep))] = phi[:, :keep]
    return T


def _rotor_key(design: Design, model: LinearModel) -> str:
    """What the speed-independent part depends on: everything but the fluid films' parameters."""
    d = design.to_dict()
    d["bearing"] = [{k: v for k, v in b.items() if k in ("type", "name", "node", "stiffness_n_m", "damping_ns_m")}
                    for b in d.get("bearing", [])]
    d.pop("oil", None)
    d.pop("unbalance", None)
    d.pop("stations", None)
    d.pop("name", None)
    switches = dataclasses.asdict(model)
    switches.pop("include_undamped")    # what the point metrics count, not the rotor
    return json.dumps([d, switches], sort_keys=True, default=repr)


_CACHE: "collections.OrderedDict[str, FrozenRotor]" = collections.OrderedDict()
_CACHE_SIZE = 16
_CACHE_LOCK = threading.Lock()


def prepare(design: Design, model: LinearModel = LinearModel()) -> FrozenRotor:
    """Assemble what does not depend on speed or on the films (cached per rotor: the films'
    clearances, lengths and the oil change neither the FE matrices nor the static loads)."""
    key = _rotor_key(design, model)
    with _CACHE_LOCK:                  # batches call this from several threads (frbenv.linear.batch)
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            return dataclasses.replace(hit, design=design)
    frozen = _prepare(design, model)
    with _CACHE_LOCK:
        _CACHE[key] = frozen
        if len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return frozen


def _prepare(design: Design, model: LinearModel) -> FrozenRotor:
    rotor = assemble(design)
    films = design.fluid_film_bearings
    loads: tuple = ()
    if films:
        static = static_deflection(design, rotor)
        loads = tuple(tuple(model.load_scale * f for f in static.load_on_bearing_n(b.name)) for b in films)
    Kb, Cb = linear_bearing_matrices(design, rotor.n_dof)
    K, C = rotor.K + Kb, rotor.C + Cb
    nodes = sorted({b.node for b in design.bearings})
    T = None
    if model.reduce and len(nodes) >= 2:
        boundary = [DOF_PER_NODE * n + k for n in nodes for k in (0, 1)]
        cutoff = model.cutoff_factor * design.max_speed_rpm * RPM_TO_RAD_S
        T = craig_bampton(rotor.M, rotor.K, boundary, rotor.n_dof, cutoff, model.min_modes)
    if T is None:
        T = np.eye(rotor.n_dof)
        rows = {n: DOF_PER_NODE * n for n in nodes}
    else:
        rows = {n: 2 * i for i, n in enumerate(nodes)}
    return FrozenRotor(design=design, rotor=rotor, loads_n=loads, T=T, M=T.T @ rotor.M @ T,
                       K=T.T @ K @ T, C=T.T @ C @ T, G=T.T @ rotor.G @ T, journal_rows=rows)


def film_equilibria(frozen: FrozenRotor, speed_rpm: float, model: LinearModel = LinearModel()) -> tuple:
    """Static equilibrium of every fluid-film bearing at ``speed_rpm``: a
    `frbenv.films.ring.RingEquilibrium` per FRB (ring speed, both films' ε, K, C), a
    `frbenv.films.ring.FilmState` per plain journal bearing. Film model: ``model.film_model``, else
    the bearing's ``film_model``; "fdm" linearises the finite-difference films of
    `frbenv.films.fdm` by perturbation (grid ``model.fdm_grid``, feed from the bearing).

    A bearing with ``thermal = "lumped"`` takes its thermal state at this speed
    (`frbenv.thermal.bearing_thermal_state`, same load and pressure-torque switch): with short
    films and the torque balance its equilibrium (temperatures, viscosities and ring speed solved
    together); with a fixed ``ring_speed_ratio`` or fdm films, that state's viscosities. A
    semi-floating bearing (``type = "semi_floating"``, always short films) gives the centred-damper
    linearisation of `frbenv.films.damper.semi_floating_equilibrium` (ring spin 0)."""
    from frbenv.films.ring import film_equilibrium, ring_equilibrium
    from frbenv.model.oil import film_viscosities_pa_s
    design = frozen.design
    out = []
    if model.film_model not in (None, "short", "fdm"):
        raise ValueError(f"LinearModel.film_model must be 'short', 'fdm' or None, got {model.film_model!r}")
    for b, load in zip(design.fluid_film_bearings, frozen.loads_n):
        kind = model.film_model or getattr(b, "film_model", "short")
        if is_semi_floating(b):          # ring spin 0, the centred damper (films.damper.semi_floating_equilibrium)
            out.append(ring_equilibrium(b, design.oil, speed_rpm, load, pressure_torque=model.pressure_torque))
            continue
        mu = None
        if getattr(b, "thermal", "off") == "lumped":
            from frbenv.thermal import bearing_thermal_state
            st = bearing_thermal_state(b, design.oil, speed_rpm, load, pressure_torque=model.pressure_torque)
            if kind == "short" and model.ring_speed_ratio is None:
                out.append(st.equilibrium)      # temperatures, viscosities and ring speed solved together
                continue
            mu = (st.inner_viscosity_pa_s, st.outer_viscosity_pa_s)   # the thermal films, other ring model
        if kind == "fdm":
            from frbenv.films.fdm import FdmGrid
            grid = FdmGrid(*model.fdm_grid)
            if isinstance(b, FloatingRingBearing):
                out.append(ring_equilibrium(b, design.oil, speed_rpm, load, ring_speed_ratio=model.ring_speed_ratio,
                                            pressure_torque=model.pressure_torque, film_model="fdm", grid=grid,
                                            cavitation=model.fdm_cavitation, viscosities_pa_s=mu))
            else:
                mu = film_viscosities_pa_s(design.oil)[0]
                out.append(film_equilibrium(load, speed_rpm * RPM_TO_RAD_S, 0.0, mu, b.journal_radius_m,
                                            b.length_m, b.clearance_m, pressure_torque=model.pressure_torque,
                                            film_model="fdm", grid=grid, cavitation=model.fdm_cavitation))
            continue
        if isinstance(b, FloatingRingBearing):
            out.append(ring_equilibrium(b, design.oil, speed_rpm, load, ring_speed_ratio=model.ring_speed_ratio,
                                        pressure_torque=model.pressure_torque, viscosities_pa_s=mu))
        else:
            mu = film_viscosities_pa_s(design.oil)[0]
            out.append(film_equilibrium(load, speed_rpm * RPM_TO_RAD_S, 0.0, mu, b.journal_radius_m,
                                        b.length_m, b.clearance_m, pressure_torque=model.pressure_torque))
    return tuple(out)


def assemble_system(frozen: FrozenRotor, speed_rpm: float, equilibria: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, C (incl. Ω G) and K of the whole linear system at ``speed_rpm``."""
    design = frozen.design
    n_s, n = frozen.n_shaft, frozen.n_dof
    omega = speed_rpm * RPM_TO_RAD_S
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    K = np.zeros((n, n))
    M[:n_s, :n_s] = frozen.M
    C[:n_s, :n_s] = frozen.C + omega * frozen.G
    K[:n_s, :n_s] = frozen.K
    i = 0
    for b, eq in zip(design.fluid_film_bearings, equilibria):
        j = slice(frozen.journal_rows[b.node], frozen.journal_rows[b.node] + 2)
        if not isinstance(b, FloatingRingBearing):     # plain journal: film between shaft and ground
            K[j, j] += np.asarray(eq.stiffness_n_m)
            C[j, j] += np.asarray(eq.damping_ns_m)
            continue
        r = slice(n_s + 2 * i, n_s + 2 * i + 2)
        i += 1
        M[r, r] = b.ring_mass * np.eye(2)
        for target, coef in ((K, eq.inner.stiffness_n_m), (C, eq.inner.damping_ns_m)):
            a = np.asarray(coef)
            target[j, j] += a
            target[j, r] -= a
            target[r, j] -= a
            target[r, r] += a
        K[r, r] += np.asarray(eq.outer.stiffness_n_m)
        C[r, r] += np.asarray(eq.outer.damping_ns_m)
    return M, C, K


def system_matrices(design: Design, speed_rpm: float, model: LinearModel = LinearModel(),
                    frozen: FrozenRotor | None = None):
    """(M, C, K, E, node_z_m, equilibria) of the linear system in its (reduced) coordinates, with
    E the expansion to full DOFs; fluid-film designs need ``speed_rpm > 0``."""
    frozen = frozen or prepare(design, model)
    if design.fluid_film_bearings and not speed_rpm > 0:
        raise ValueError(f"speed_rpm must be > 0 for a design with fluid-film bearings "
                         f"(the films carry no load at rest), got {speed_rpm!r}")
    equilibria = film_equilibria(frozen, speed_rpm, model) if design.fluid_film_bearings else ()
    M, C, K = assemble_system(frozen, speed_rpm, equilibria)
    return M, C, K, frozen.expansion(), frozen.rotor.node_z_m, equilibria
