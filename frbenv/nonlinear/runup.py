"""Nonlinear transient run-up of a rotor on floating ring bearings.

Model (paper Eq. 6; DESIGN.md §2 conventions)
---------------------------------------------
* Shaft: the free–free FE rotor of :func:`frbenv.rotor.assemble` (no bearing stiffness) in modal
  coordinates: the four rigid-body modes plus the free–free bending modes of each plane up to a
  cut-off (default 3× the design's top speed frequency; 18 modes on the baseline), mass-normalised,
  ``q = Φ η``. Equations ``η̈ + (C_m + Ω G_m) η̇ + (Λ + Ω̇ G_m) η = Φᵀ f`` with the gyroscopic
  matrix G of the rotor (the Ω̇ term from the disk angular momentum, VALIDATION.md §6).
* Each floating ring: translations x, y (mass ``ring_mass``) between the inner film (shaft in the
  ring bore) and the outer film (ring in the housing), both the nonlinear short-bearing π-film of
  :func:`frbenv.films.short.short_bearing_force` (``film_model="short"``) or the finite-difference
  Reynolds film of :func:`frbenv.films.fdm_kernels.fdm_film` (``film_model="fdm"``: per bearing
  from the design, or for all by ``simulate(..., film_model=...)``; feeds and supply pressures
  from the bearing's ``feed``); its spin Ω_r from ``I_r Ω̇_r`` = inner-film bearing torque +
  outer-film journal torque (Couette + pressure terms, VALIDATION.md §4; fdm: the FDM friction
  torques), or a fixed ratio Ω_r = λΩ (``ring_speed=λ``).
* Loads: gravity (−y) on shaft and rings; the design's unbalance planes with the run-up term
  F = U (φ̇² cos(φ+φ₀) + φ̈ sin(φ+φ₀), φ̇² sin(φ+φ₀) − φ̈ cos(φ+φ₀)) (VALIDATION.md §6), scaled by
  ``unbalance_scale``; linear bearings of the design as −K q − C q̇ at their node.
* Start: the static equilibrium of this model at the start speed (Newton on the modal coordinates,
  ring positions and ring speeds, from :func:`frbenv.films.ring.ring_equilibrium` as initial guess).

Integrator and why
------------------
The rings translating on their films are stiff: linearised about the baseline equilibrium their
eigenvalues are about −1e6 to −1e7 1/s, so an explicit Runge–Kutta method is held to steps below
about 1 µs by stability alone. The stepper is the additive (IMEX) Runge–Kutta method
ARK5(4)8L[2]SA of Kennedy & Carpenter (2003, Appl. Numer. Math. 44) — ERK for the non-stiff part,
L-stable stiffly accurate ESDIRK (γ = 41/200) for the stiff part — with:

* implicit: each ring's translation (4 unknowns: Newton on the 2 ring positions, velocity
  eliminated, with the analytic film Jacobians — fdm films: forward differences of the FDM force
  once per step, see ``fdm_jacobian``; two rings solved separately since each couples
  only to its journal through the explicit stage value of the shaft), and the diagonal modal
  terms η̇, −ω_k² η_k − c_k η̇_k (closed form per mode), which removes the step limit of the
  highest kept free–free mode at low speed and makes the unreduced model (``n_modes="all"``)
  usable;
* explicit: gyroscopics, Ω̇ term, film forces on the shaft, unbalance, gravity, ring spin.

Error control: embedded 4th-order solution, RMS norm with weights atol_i + rtol |y_i| (atol in
metres of physical displacement, scaled per mode; velocities by the top speed), PI step
controller. Output: quintic Hermite interpolation (value, velocity and acceleration at both ends
of a step) at a fixed sample rate.

Measured on the baseline 10→220 krpm over 2 s (benchmarks/bench_runup.py and RESULTS.md): see the
``settings`` of a result for the step counts; the figures behind the choice are in the module
notes of :mod:`frbenv.nonlinear.kernels` and in benchmarks/RESULTS.md.
"""
from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Callable

import numpy as np

from frbenv.nonlinear import kernels as rk
from frbenv.model.design import Design, LinearBearing, PlainJournalBearing
from frbenv.model.oil import film_viscosities_pa_s
from frbenv.rotor import DOF_PER_NODE, Rotor, assemble, static_deflection
from frbenv.model.units import GRAVITY_M_S2, RAD_S_TO_RPM, RPM_TO_RAD_S

__all__ = ["Contact", "RunUp", "SimulationError", "ModalBasis", "modal_basis", "simulate", "FdmOptions",
           "FDM_JACOBIANS",
           "solve_ivp_runup", "ARK548", "ARK436"]

FILMS = ("inner", "outer")


# ---------------------------------------------------------------------------------------------
# result
@dataclass(frozen=True)
class Contact:
    """Where a film touched: its eccentricity reached the contact limit."""

    t_s: float
    speed_rpm: float
    bearing: str
    film: str          # "inner" | "outer"
    eccentricity: float


class SimulationError(ArithmeticError):
    """The integration diverged (non-finite state, or the step size collapsed).

    Attributes ``t_s``, ``speed_rpm``, ``bearing``, ``film`` (the most eccentric film at the last
    good state) and ``eccentricity`` locate it.
    """

    def __init__(self, message: str, *, t_s: float, speed_rpm: float, bearing: str, film: str,
                 eccentricity: float):
        super().__init__(message)
        self.t_s, self.speed_rpm, self.bearing = t_s, speed_rpm, bearing
        self.film, self.eccentricity = film, eccentricity


@dataclass(frozen=True)
class RunUp:
    """Time history of a run-up at a fixed output rate (RUNUP_API.md).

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


# ---------------------------------------------------------------------------------------------
# ARK tableaux (Kennedy & Carpenter 2003, Appl. Numer. Math. 44, 139–181), exact rationals
@dataclass(frozen=True)
class Tableau:
    name: str
    ae: np.ndarray
    ai: np.ndarray
    b: np.ndarray
    bhat: np.ndarray
    c: np.ndarray
    gamma: float
    order: int            # order of the main method
    embedded_order: int


def _tab(name, s, erk, dirk, b, bhat, c, gamma, p, q) -> Tableau:
    ae = np.zeros((s, s))
    ai = np.zeros((s, s))
    for (i, j), v in erk.items():
        ae[i, j] = float(Fraction(v))
    for (i, j), v in dirk.items():
        ai[i, j] = float(Fraction(v))
    for i in range(1, s):
        ai[i, i] = float(Fraction(gamma))
    bb = np.zeros(s)
    bh = np.zeros(s)
    cc = np.zeros(s)
    for i, v in b.items():
        bb[i] = float(Fraction(v))
    for i, v in bhat.items():
        bh[i] = float(Fraction(v))
    for i, v in c.items():
        cc[i] = float(Fraction(v))
    return Tableau(name, ae, ai, bb, bh, cc, float(Fraction(gamma)), p, q)


ARK548 = _tab(
    "ARK5(4)8L[2]SA", 8,
    erk={(1, 0): "41/100",
         (2, 0): "367902744464/2072280473677", (2, 1): "677623207551/8224143866563",
         (3, 0): "1268023523408/10340822734521", (3, 2): "1029933939417/13636558850479",
         (4, 0): "14463281900351/6315353703477", (4, 2): "66114435211212/5879490589093",
         (4, 3): "-54053170152839/4284798021562",
         (5, 0): "14090043504691/34967701212078", (5, 2): "15191511035443/11219624916014",
         (5, 3): "-18461159152457/12425892160975", (5, 4): "-281667163811/9011619295870",
         (6, 0): "19230459214898/13134317526959", (6, 2): "21275331358303/2942455364971",
         (6, 3): "-38145345988419/4862620318723", (6, 4): "-1/8", (6, 5): "-1/8",
         (7, 0): "-19977161125411/11928030595625", (7, 2): "-40795976796054/6384907823539",
         (7, 3): "177454434618887/12078138498510", (7, 4): "782672205425/8267701900261",
         (7, 5): "-69563011059811/9646580694205", (7, 6): "7356628210526/4942186776405"},
    dirk={(1, 0): "41/200",
          (2, 0): "41/400", (2, 1): "-567603406766/11931857230679",
          (3, 0): "683785636431/9252920307686", (3, 2): "-110385047103/1367015193373",
          (4, 0): "3016520224154/10081342136671", (4, 2): "30586259806659/12414158314087",
          (4, 3): "-22760509404356/11113319521817",
          (5, 0): "218866479029/1489978393911", (5, 2): "638256894668/5436446318841",
          (5, 3): "-1179710474555/5321154724896", (5, 4): "-60928119172/8023461067671",
          (6, 0): "1020004230633/5715676835656", (6, 2): "25762820946817/25263940353407",
          (6, 3): "-2161375909145/9755907335909", (6, 4): "-211217309593/5846859502534",
          (6, 5): "-4269925059573/7827059040749",
          (7, 0): "-872700587467/9133579230613", (7, 3): "22348218063261/9555858737531",
          (7, 4): "-1143369518992/8141816002931", (7, 5): "-39379526789629/19018526304540",
          (7, 6): "32727382324388/42900044865799"},
    b={0: "-872700587467/9133579230613", 3: "22348218063261/9555858737531",
       4: "-1143369518992/8141816002931", 5: "-39379526789629/19018526304540",
       6: "32727382324388/42900044865799", 7: "41/200"},
    bhat={0: "-975461918565/9796059967033", 3: "78070527104295/32432590147079",
          4: "-548382580838/3424219808633", 5: "-33438840321285/15594753105479",
          6: "3629800801594/4656183773603", 7: "4035322873751/18575991585200"},
    c={1: "41/100", 2: "2935347310677/11292855782101", 3: "1426016391358/7196633302097",
       4: "92/100", 5: "24/100", 6: "3/5", 7: "1"},
    gamma="41/200", p=5, q=4)

ARK436 = _tab(
    "ARK4(3)6L[2]SA", 6,
    erk={(1, 0): "1/2",
         (2, 0): "13861/62500", (2, 1): "6889/62500",
         (3, 0): "-116923316275/2393684061468", (3, 1): "-2731218467317/15368042101831",
         (3, 2): "9408046702089/11113171139209",
         (4, 0): "-451086348788/2902428689909", (4, 1): "-2682348792572/7519795681897",
         (4, 2): "12662868775082/11960479115383", (4, 3): "3355817975965/11060851509271",
         (5, 0): "647845179188/3216320057751", (5, 1): "73281519250/8382639484533",
         (5, 2): "552539513391/3454668386233", (5, 3): "3354512671639/8306763924573",
         (5, 4): "4040/17871"},
    dirk={(1, 0): "1/4",
          (2, 0): "8611/62500", (2, 1): "-1743/31250",
          (3, 0): "5012029/34652500", (3, 1): "-654441/2922500", (3, 2): "174375/388108",
          (4, 0): "15267082809/155376265600", (4, 1): "-71443401/120774400",
          (4, 2): "730878875/902184768", (4, 3): "2285395/8070912",
          (5, 0): "82889/524892", (5, 2): "15625/83664", (5, 3): "69875/102672",
          (5, 4): "-2260/8211"},
    b={0: "82889/524892", 2: "15625/83664", 3: "69875/102672", 4: "-2260/8211", 5: "1/4"},
    bhat={0: "4586570599/29645900160", 2: "178811875/945068544", 3: "814220225/1159782912",
          4: "-3700637/11593932", 5: "61727/225920"},
    c={1: "1/2", 2: "83/250", 3: "31/50", 4: "17/20", 5: "1"},
    gamma="1/4", p=4, q=3)

METHODS = {"ark548": ARK548, "ark436": ARK436}


# ---------------------------------------------------------------------------------------------
# modal reduction
@dataclass(frozen=True)
class ModalBasis:
    """Mass-normalised free–free modes of the rotor: q = Φ η, Φᵀ M Φ = I, Φᵀ K Φ = diag(ω²)."""

    phi: np.ndarray            # (n_dof, n_modes)
    omega2: np.ndarray         # (n_modes,) ω², 1/s² (0 for the four rigid-body modes)
    plane: np.ndarray          # (n_modes,) "x" | "y"
    n_rigid: int

    @property
    def frequency_hz(self) -> np.ndarray:
        return np.sqrt(self.omega2) / (2.0 * math.pi)

    @property
    def n_modes(self) -> int:
        return self.phi.shape[1]


def modal_basis(rotor: Rotor, *, n_modes: int | str | None = None,
                cutoff_hz: float | None = None, correction_nodes=()) -> ModalBasis:
    """Rigid-body modes + free–free bending modes of each plane (x–z and y–z), interleaved,
    optionally with static correction (residual flexibility) vectors.

    Parameters
    ----------
    rotor : frbenv.rotor.Rotor
        Assembled free–free rotor.
    n_modes : int or "all", optional
        Total number of modes kept (even, ≥ 4: the four rigid-body modes and (n − 4)/2 bending
        modes per plane); "all" keeps every mode (the unreduced FE model).
    cutoff_hz : float, optional
        Keep the bending modes with a free–free natural frequency ≤ ``cutoff_hz``.
    correction_nodes : sequence of int
        Nodes where forces act (bearings, unbalance planes): for a force in x (y) at each, the
        static deflection carried by the modes left out, Σ_dropped φ_k φ_kᵀ f / ω_k², is added
        to the basis (Rayleigh–Ritz on these vectors, so the basis stays mass-normalised and
        K-diagonal). The reduced model then has the exact static flexibility between these nodes
        (as Craig–Bampton has at its boundary) at the cost of a few high-frequency Ritz modes.
    """
    n = rotor.n_dof
    nodes = rotor.n_nodes
    z = rotor.node_z_m
    zc = z - z.mean()
    planes = []
    for plane, (it, ir, rot_sign) in (("x", (0, 3, 1.0)), ("y", (1, 2, -1.0))):
        idx = np.empty(2 * nodes, dtype=int)
        idx[0::2] = np.arange(it, n, DOF_PER_NODE)
        idx[1::2] = np.arange(ir, n, DOF_PER_NODE)
        Mp = rotor.M[np.ix_(idx, idx)]
        Kp = rotor.K[np.ix_(idx, idx)]
        import scipy.linalg
        w2, V = scipy.linalg.eigh(Kp, Mp)
        # exact rigid-body modes (translation; rotation: θy = dx/dz, θx = −dy/dz), M-orthonormal
        R = np.zeros((2 * nodes, 2))
        R[0::2, 0] = 1.0
        R[0::2, 1] = zc
        R[1::2, 1] = rot_sign
        for j in range(2):
            for i in range(j):
                R[:, j] -= (R[:, i] @ Mp @ R[:, j]) * R[:, i]
            R[:, j] /= math.sqrt(R[:, j] @ Mp @ R[:, j])
        V = np.column_stack([R, V[:, 2:]])
        w2 = np.concatenate([[0.0, 0.0], np.maximum(w2[2:], 0.0)])
        full = np.zeros((n, V.shape[1]))
        full[idx, :] = V
        planes.append((full, w2))
    (Vx, wx), (Vy, wy) = planes
    n_per_plane = Vx.shape[1]
    if n_modes == "all":
        keep = n_per_plane
    elif n_modes is not None:
        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
            raise TypeError(f"n_modes must be an int or 'all', got {n_modes!r}")
        if n_modes < 4 or n_modes % 2 or n_modes > 2 * n_per_plane:
            raise ValueError(f"n_modes must be even, >= 4 and <= {2 * n_per_plane} "
                             f"(4 rigid-body modes + bending modes in pairs), got {n_modes}")
        keep = n_modes // 2
    else:
        if cutoff_hz is None or not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
            raise ValueError(f"cutoff_hz must be a finite number > 0, got {cutoff_hz!r}")
        f = np.sqrt(wx) / (2.0 * math.pi)
        keep = 2 + int(np.sum(f[2:] <= cutoff_hz))
    cols, w2, plane = [], [], []
    for j in range(keep):
        for V, w, p in ((Vx, wx, "x"), (Vy, wy, "y")):
            cols.append(V[:, j])
            w2.append(w[j])
            plane.append(p)
    nodes_c = sorted(set(int(k) for k in correction_nodes))
    if nodes_c and keep < n_per_plane:
        ritz = []
        for V, w, dof in ((Vx, wx, 0), (Vy, wy, 1)):
            drop = V[:, keep:]
            F = np.zeros((n, len(nodes_c)))
            for i, node in enumerate(nodes_c):
                F[DOF_PER_NODE * node + dof, i] = 1.0
            psi = drop @ ((drop.T @ F) / w[keep:, None])
            # Rayleigh–Ritz on the span of the residual vectors (dependent ones dropped)
            Mp = psi.T @ rotor.M @ psi
            ev, U = np.linalg.eigh(Mp)
            good = ev > 1e-10 * ev.max()
            B = psi @ (U[:, good] / np.sqrt(ev[good]))
            import scipy.linalg
            rw2, X = scipy.linalg.eigh(B.T @ rotor.K @ B, B.T @ rotor.M @ B)
            ritz.append((B @ X, rw2))
        (Rx, rwx), (Ry, rwy) = ritz
        for j in range(min(Rx.shape[1], Ry.shape[1])):
            for V, w, p in ((Rx, rwx, "x"), (Ry, rwy, "y")):
                cols.append(V[:, j])
                w2.append(w[j])
                plane.append(p)
    # order: 4 rigid-body modes first, then by frequency (pairs)
    return ModalBasis(phi=np.column_stack(cols), omega2=np.array(w2), plane=np.array(plane),
                      n_rigid=4)


# ---------------------------------------------------------------------------------------------
# packing
@dataclass(frozen=True)
class _Model:
    basis: ModalBasis
    ipar: np.ndarray
    fpar: np.ndarray
    lam: np.ndarray
    cdiag: np.ndarray
    coff: np.ndarray
    gm: np.ndarray
    fg: np.ndarray
    phib: np.ndarray
    bpar: np.ndarray
    phil: np.ndarray
    lpar: np.ndarray
    phiu: np.ndarray
    upar: np.ndarray
    frbs: tuple
    rotor: Rotor
    fdm: tuple = ()          # (fgrid, frpar, fp, fwork, fmask, fjac) of runup_kernels (see _pack)

    @property
    def nm(self) -> int:
        return int(self.ipar[0])

    @property
    def nr(self) -> int:
        return int(self.ipar[1])

    @property
    def n_state(self) -> int:
        return 2 * self.nm + 5 * self.nr

    def args(self, tp, wp, php, *, unbalance=True):
        phiu, upar = (self.phiu, self.upar) if unbalance else (self.phiu[:0], self.upar[:0])
        ipar = self.ipar.copy()
        ipar[2] = phiu.shape[0]
        return (ipar, self.fpar, self.lam, self.cdiag, self.coff, self.gm, self.fg, self.phib,
                self.bpar, self.phil, self.lpar, np.ascontiguousarray(phiu),
                np.ascontiguousarray(upar), tp, wp, php) + self.fdm


def _rows(phi: np.ndarray, node: int) -> np.ndarray:
    return np.ascontiguousarray(phi[[DOF_PER_NODE * node, DOF_PER_NODE * node + 1], :])


def _short_arrays(nr: int) -> tuple:
    """The fdm arguments of the kernels when every film is short (flags 0; buffers never read)."""
    n = max(nr, 1)
    return (np.zeros((1, 1)), np.zeros((n, rk.NF)), np.zeros((1, 1, 1)), np.zeros((1, 1)),
            np.zeros((1, 1)), np.zeros((n, 3, 10)))

#: Newton matrix of the ring solve with fdm films (see runup_kernels.ring_newton_fdm)
FDM_JACOBIANS = {"short": rk.JAC_SHORT, "fd-stage": rk.JAC_FD_STAGE, "fd-step": rk.JAC_FD_STEP,
                 "fd-reuse": rk.JAC_FD_REUSE}


@dataclass(frozen=True)
class FdmOptions:
    """Finite-difference film options of a run-up (bearings with film_model "fdm").

    ``grid`` (n_θ, n_z) and ``cavitation`` as in :func:`frbenv.films.fdm.make_grid`; ``jacobian``
    the Newton matrix of the implicit ring solve (:data:`FDM_JACOBIANS`); ``sor_tol`` the SOR stop
    of films with feed holes (the ring Newton needs forces to ~1e-10 relative); ``refresh_rate``
    the contraction above which "fd-reuse" recomputes its Jacobian; ``newton_tol_factor``
    multiplies the ring Newton tolerance (1e-3 atol; measured: ×10 saves 16 % of the film
    solves and doubles the deviation from a tight reference, so 1 is the default).
    """

    grid: tuple = (48, 12)
    cavitation: str = "gumbel"
    jacobian: str = "fd-step"
    sor_tol: float = 1e-10
    refresh_rate: float = 0.1
    newton_tol_factor: float = 1.0


def _fdm_arrays(design: Design, frbs, kinds, opts: FdmOptions) -> tuple:
    """Packed grids, parameters and buffers of the fdm films (runup_kernels NF layout)."""
    from frbenv.films import fdm as R
    from frbenv.films import fdm_kernels as rek
    if opts.jacobian not in FDM_JACOBIANS:
        raise ValueError(f"fdm_jacobian must be one of {sorted(FDM_JACOBIANS)}, got {opts.jacobian!r}")
    try:
        grid = R.FdmGrid(*opts.grid)
    except TypeError:
        raise ValueError(f"fdm_grid must be (n_theta, n_z), got {opts.grid!r}") from None
    nr = len(frbs)
    grids, fr = [], np.zeros((max(nr, 1), rk.NF))
    for k, (b, kind) in enumerate(zip(frbs, kinds)):
        feed = getattr(b, "feed", None)
        fi = feed.inner if feed is not None else None
        fo = feed.outer if feed is not None else None
        if kind == "fdm":
            R.check_bearing_feed(b, f"bearing {b.name!r} feed")
        for f in (fi, fo):
            grids.append(R.make_grid(grid, f, cavitation=opts.cavitation, tol=opts.sor_tol,
                                     max_iter=20000))
        fr[k] = (1.0 if kind == "fdm" else 0.0,
                 feed.supply_pa("inner", design.oil) if fi is not None else 0.0,
                 feed.supply_pa("outer", design.oil) if fo is not None else 0.0,
                 1.0 if (fi is not None and feed.ring_centrifugal) else 0.0,
                 feed.oil_density_kg_m3 if feed is not None else R.OIL_DENSITY_KG_M3,
                 b.ring_outer_radius_m ** 2 - b.journal_radius_m ** 2,
                 0.0, 0.0, 0.0, FDM_JACOBIANS[opts.jacobian], 0.0, opts.newton_tol_factor)
    # packed grids differ in length with the axial layout (a groove's land has one unknown level
    # less): zero-padded rows (the kernel reads its tables at the offsets of the header)
    fgrid = np.zeros((max(len(grids), 1), max([g.size for g in grids] or [1])))
    for i, g in enumerate(grids):
        fgrid[i, :g.size] = g
    p, work, mask = R.new_buffers(grids[0])
    # extra rows: the interleaved direct solve of reynolds_kernels._direct_batched (same numbers)
    m_max = max(int(g[rek.G_M]) for g in grids)
    work = np.zeros((rek.N_COLS + 4 + 4 * m_max, work.shape[1]))
    fp = np.zeros((max(2 * nr, 1),) + p.shape)
    fjac = np.zeros((max(nr, 1), 3, 10))
    fjac[:, 2, 0] = 1.0        # no contraction rate measured yet
    fjac[:, 2, 1] = 1.0        # the FD Jacobian must be computed first
    fjac[:, 2, 3] = opts.refresh_rate
    assert work.shape[0] >= rek.N_COLS + 4
    return (fgrid, fr, fp, work, mask, fjac)


def _pack(design: Design, basis: ModalBasis, rotor: Rotor, *, unbalance_scale: float,
          ring_ratio: float | None, implicit_modes: bool, gravity_m_s2: float,
          film_models: tuple | None = None, fdm_options: "FdmOptions | None" = None) -> _Model:
    phi = basis.phi
    nm = basis.n_modes
    frbs = design.floating_ring_bearings
    if any(isinstance(b, PlainJournalBearing) for b in design.bearings):
        raise ValueError(f"design {design.name!r}: the run-up supports floating ring and linear "
                         "bearings; plain_journal bearings are not in its model")
    lins = [b for b in design.bearings if isinstance(b, LinearBearing)]
    mu_i, mu_o = film_viscosities_pa_s(design.oil) if frbs else (0.0, 0.0)
    bpar = np.zeros((max(len(frbs), 1), rk.NB))
    phib = np.zeros((max(len(frbs), 1), 2, nm))
    for k, b in enumerate(frbs):
        bpar[k] = (mu_i, b.journal_radius_m, b.inner_length_m, b.inner_clearance_m,
                   mu_o, b.ring_outer_radius_m, b.outer_length_m, b.outer_clearance_m,
                   b.ring_mass, b.ring_polar_inertia, 0.0 if ring_ratio is None else ring_ratio[k])
        phib[k] = _rows(phi, b.node)
    phil = np.zeros((max(len(lins), 1), 2, nm))
    lpar = np.zeros((max(len(lins), 1), 8))
    for k, b in enumerate(lins):
        phil[k] = _rows(phi, b.node)
        lpar[k, :4] = np.asarray(b.stiffness_n_m).ravel()
        lpar[k, 4:] = np.asarray(b.damping_ns_m).ravel()
    unb = [u for u in design.unbalance if u.magnitude_kgm > 0]
    phiu = np.zeros((max(len(unb), 1), 2, nm))
    upar = np.zeros((max(len(unb), 1), 2))
    for k, u in enumerate(unb):
        phiu[k] = _rows(phi, u.node)
        upar[k] = (u.magnitude_kgm * unbalance_scale, math.radians(u.phase_deg))
    Cm = phi.T @ rotor.C @ phi
    cdiag = np.ascontiguousarray(np.diag(Cm).copy())
    coff = np.ascontiguousarray(Cm - np.diag(cdiag))
    gm = np.ascontiguousarray(phi.T @ rotor.G @ phi)
    fg = np.ascontiguousarray(phi.T @ rotor.gravity_force(gravity_m_s2))
    same_plane = basis.plane[:, None] == basis.plane[None, :]
    cross_only = bool(np.all(gm[same_plane] == 0.0)) and np.all(basis.plane[0::2] == "x")
    ipar = np.array([nm, len(frbs), len(unb), len(lins), int(implicit_modes),
                     int(ring_ratio is not None), int(cross_only), int(np.any(coff != 0.0))],
                    dtype=np.int64)
    fpar = np.array([gravity_m_s2])
    return _Model(basis=basis, ipar=ipar, fpar=fpar, lam=np.ascontiguousarray(basis.omega2),
                  cdiag=cdiag, coff=coff, gm=gm, fg=fg, phib=phib, bpar=bpar, phil=phil, lpar=lpar,
                  phiu=phiu, upar=upar, frbs=frbs, rotor=rotor,
                  fdm=(_fdm_arrays(design, frbs, film_models, fdm_options or FdmOptions())
                       if film_models and "fdm" in film_models else _short_arrays(len(frbs))))


# ---------------------------------------------------------------------------------------------
# speed profile
def _profile(start_rpm, stop_rpm, duration_s, profile) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """Piecewise-linear Ω(t) table (t, Ω rad/s, φ at the knots) and a label."""
    if profile is None:
        tp = np.array([0.0, duration_s])
        rpm = np.array([start_rpm, stop_rpm], dtype=float)
        kind = "constant" if start_rpm == stop_rpm else "linear"
    elif callable(profile):
        n = max(2001, int(math.ceil(duration_s / 5e-4)) + 1)
        tp = np.linspace(0.0, duration_s, n)
        rpm = np.array([float(profile(float(t))) for t in tp])
        kind = "callable (sampled every %.3g s, linear between)" % (duration_s / (n - 1))
    else:
        try:
            t_in, r_in = profile
        except (TypeError, ValueError):
            raise TypeError("profile must be None, a callable t_s -> speed_rpm, or a pair of "
                            "arrays (t_s, speed_rpm)") from None
        tp = np.asarray(t_in, dtype=float)
        rpm = np.asarray(r_in, dtype=float)
        if tp.ndim != 1 or rpm.shape != tp.shape or tp.size < 2:
            raise ValueError("profile (t_s, speed_rpm) must be two 1-D arrays of the same length >= 2")
        if not np.all(np.diff(tp) > 0):
            raise ValueError("profile t_s must be strictly increasing")
        if tp[0] > 0.0 or tp[-1] < duration_s:
            raise ValueError(f"profile t_s must cover [0, duration_s] = [0, {duration_s}], "
                             f"got [{tp[0]}, {tp[-1]}]")
        kind = "table"
    if not np.all(np.isfinite(rpm)) or np.any(rpm <= 0):
        raise ValueError("the speed profile must be finite and > 0 rpm everywhere (the films carry "
                         "no load at rest)")
    wp = rpm * RPM_TO_RAD_S
    php = np.concatenate([[0.0], np.cumsum(0.5 * (wp[1:] + wp[:-1]) * np.diff(tp))])
    if tp[0] < 0.0:   # shift so that φ(0) = 0
        _, _, phi0 = rk.speed_at(0.0, tp, wp, php)
        php = php - phi0
    return (np.ascontiguousarray(tp), np.ascontiguousarray(wp), np.ascontiguousarray(php), kind)


def _speed_angle(t: np.ndarray, tp, wp, php) -> tuple[np.ndarray, np.ndarray]:
    """Ω and φ of the piecewise-linear profile at the times t (vectorised rk.speed_at)."""
    i = np.clip(np.searchsorted(tp, t, side="right") - 1, 0, len(tp) - 2) if len(tp) > 1 else \
        np.zeros(len(t), dtype=int)
    if len(tp) == 1:
        return np.full(len(t), wp[0]), php[0] + wp[0] * (t - tp[0])
    slope = np.diff(wp) / np.diff(tp)
    dt = t - tp[i]
    inside = (t >= tp[0]) & (t <= tp[-1])
    a = np.where(inside, slope[i], 0.0)
    dt_h = np.where(t < tp[0], t - tp[0], np.where(t > tp[-1], t - tp[-1], dt))
    w0 = np.where(t < tp[0], wp[0], np.where(t > tp[-1], wp[-1], wp[i]))
    p0 = np.where(t < tp[0], php[0], np.where(t > tp[-1], php[-1], php[i]))
    return w0 + a * dt_h, p0 + w0 * dt_h + 0.5 * a * dt_h**2


# ---------------------------------------------------------------------------------------------
# static equilibrium of the model
def _equilibrium(model: _Model, design: Design, speed_rpm: float, ring_ratio: float | None,
                 film_models: tuple | None = None, fdm_opts: "FdmOptions | None" = None):
    """State y0 (velocities zero) in static equilibrium at ``speed_rpm`` (no unbalance).

    Initial guess of every ring from the ring equilibrium of its film model (fdm: the same grid
    and cavitation); the Newton on the whole model then uses the run-up's own films."""
    from frbenv.films.ring import ring_equilibrium
    nm, nr = model.nm, model.nr
    n = model.n_state
    rotor = model.rotor
    omega = speed_rpm * RPM_TO_RAD_S
    tp = np.array([0.0, 1.0])
    wp = np.array([omega, omega])
    php = np.array([0.0, omega])
    args = model.args(tp, wp, php, unbalance=False)
    # initial guess: FRB equilibria + static deflection (pinned at the bearings) + rigid motion
    static = static_deflection(design, rotor)
    q = static.displacement_m.copy()
    y0 = np.zeros(n)
    eqs = []
    if nr:
        mu = film_viscosities_pa_s(design.oil)
        for k, b in enumerate(model.frbs):
            extra = {}
            if film_models and film_models[k] == "fdm":
                from frbenv.films.fdm import FdmGrid
                extra = dict(film_model="fdm", grid=FdmGrid(*fdm_opts.grid),
                             cavitation=fdm_opts.cavitation, oil=design.oil)
            eq = ring_equilibrium(b, extra.pop("oil", None), speed_rpm,
                                  static.load_on_bearing_n(b.name),
                                  ring_speed_ratio=None if ring_ratio is None else ring_ratio[k],
                                  viscosities_pa_s=mu,
                                  gravity_m_s2=float(model.fpar[0]), **extra)
            eqs.append(eq)
            j = 2 * nm + 4 * k
            y0[j:j + 2] = eq.ring_position_m
            y0[2 * nm + 4 * nr + k] = eq.ring_speed_rad_s
        # rigid-body motion putting the journals at their equilibrium positions
        zc = rotor.node_z_m
        for c in range(2):
            A = np.array([[1.0, zc[b.node]] for b in model.frbs])
            target = np.array([eq.journal_position_m[c] for eq in eqs])
            coef, *_ = np.linalg.lstsq(A, target, rcond=None)
            q[c::DOF_PER_NODE] += coef[0] + coef[1] * zc
            # rotations: θy = dx/dz, θx = −dy/dz
            q[(3 if c == 0 else 2)::DOF_PER_NODE] += coef[1] if c == 0 else -coef[1]
    y0[:nm] = model.basis.phi.T @ (rotor.M @ q)
    # unknowns: η, ring positions, ring speeds (torque balance only)
    spin = nr and ring_ratio is None
    iu = list(range(nm)) + [2 * nm + 4 * k + c for k in range(nr) for c in (0, 1)]
    ir = list(range(nm, 2 * nm)) + [2 * nm + 4 * k + c for k in range(nr) for c in (2, 3)]
    if spin:
        iu += [2 * nm + 4 * nr + k for k in range(nr)]
        ir += [2 * nm + 4 * nr + k for k in range(nr)]
    iu = np.array(iu)
    ir = np.array(ir)
    phimax = np.abs(model.basis.phi[np.r_[0:rotor.n_dof:4, 1:rotor.n_dof:4]]).max(axis=0)
    cref = min([b.inner_clearance_m for b in model.frbs] or [1e-5])
    scale = np.concatenate([cref / np.maximum(phimax, 1e-300), np.full(2 * nr, cref),
                            np.full(nr if spin else 0, omega)])
    work = np.zeros(3 * n + nm)
    dy = np.zeros(n)

    def resid(u):
        y = y0.copy()
        y[iu] = u * scale
        rk.rhs(0.0, y, dy, *args, work)
        return dy[ir].copy()

    u = y0[iu] / scale
    r = resid(u)
    for it in range(60):
        J = np.empty((len(u), len(u)))
        for i in range(len(u)):
            du = 1e-7 * max(1.0, abs(u[i]))
            up = u.copy()
            up[i] += du
            um = u.copy()
            um[i] -= du
            J[:, i] = (resid(up) - resid(um)) / (2 * du)
        rowscale = np.maximum(np.abs(J).max(axis=1), 1e-300)
        step = np.linalg.solve(J, -r)
        lam_ = 1.0
        f0 = np.linalg.norm(r / rowscale)
        while True:
            un = u + lam_ * step
            rn = resid(un)
            if np.all(np.isfinite(rn)) and np.linalg.norm(rn / rowscale) <= (1 - 1e-4 * lam_) * f0 + 1e-300:
                break
            lam_ *= 0.5
            if lam_ < 1e-6:
                break
        u, r = un, rn
        if np.max(np.abs(lam_ * step)) < 1e-11:
            break
    else:
        from frbenv.model.errors import ConvergenceError
        raise ConvergenceError(f"static equilibrium of the run-up model at {speed_rpm:g} rpm did not "
                               "converge", last=u * scale)
    y = y0.copy()
    y[iu] = u * scale
    if ring_ratio is not None and nr:
        y[2 * nm + 4 * nr:] = np.asarray(ring_ratio) * omega
    return y, eqs


# ---------------------------------------------------------------------------------------------
# public entry point
def _num(name, v, *, positive=True, allow_zero=False):
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(v).__name__} {v!r}")
    v = float(v)
    if not math.isfinite(v) or (positive and (v < 0 if allow_zero else v <= 0)):
        rule = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {rule}, got {v!r}")
    return v


def simulate(design: Design, start_rpm: float, stop_rpm: float, duration_s: float, *,
             profile: None | Callable[[float], float] | tuple = None,
             unbalance_scale: float = 1.0, rtol: float = 1e-6, atol: float = 1e-10,
             samples_per_rev: float = 30.0, contact_limit: float = 0.98,
             ring_speed: str | float = "torque", n_modes: int | str | None = None,
             cutoff_hz: float | None = None, static_correction: bool = False,
             method: str = "ark548", implicit_modes: bool = True,
             fixed_step_s: float | None = None, max_step_s: float | None = None,
             perturbation: None | float | tuple = None, seed: int | None = None,
             gravity_m_s2: float = GRAVITY_M_S2, max_steps: int = 20_000_000,
             progress: bool = False, film_model: str | None = None,
             fdm_grid: tuple[int, int] = (48, 12), fdm_cavitation: str = "gumbel",
             fdm_jacobian: str = "fd-step") -> RunUp:
    """Nonlinear run-up of ``design`` from ``start_rpm`` to ``stop_rpm`` in ``duration_s``.

    Parameters
    ----------
    design : frbenv.model.design.Design
        Rotor on floating ring (and optionally linear) bearings.
    start_rpm, stop_rpm : float
        Speeds at t = 0 and t = ``duration_s``, rpm (> 0). Equal: constant speed.
    duration_s : float
        Simulated time, s.
    profile : callable or (t_s, speed_rpm) arrays, optional
        Speed profile instead of the linear ramp: a function of t (s) returning rpm (sampled every
        0.5 ms, at least 2001 points, linear between), or a table covering [0, duration_s]
        (linear between its points). ``start_rpm``/``stop_rpm`` are then only checked.
    unbalance_scale : float
        Multiplies every unbalance of the design (the paper screens with 1/4 of the limits).
    rtol, atol : float
        Relative tolerance and absolute tolerance in metres of physical displacement
        (velocities: atol × top speed in rad/s; ring speeds: atol × top speed / inner clearance).
    samples_per_rev : float
        Output samples per revolution at the top speed of the run (fixed output rate).
    contact_limit : float
        Eccentricity ratio at which a film is taken as touching; the run stops there and
        ``contact`` says where (≤ frbenv.films.short.EPS_MAX).
    ring_speed : "torque", float or sequence of floats
        "torque": ring spin from its torque balance (a state); a float (or one per floating ring
        bearing) fixes Ω_r/Ω.
    n_modes, cutoff_hz : optional
        Modal reduction (see :func:`modal_basis`); default cut-off 3× the top speed frequency of
        the design (``max_speed_rpm``) or of the run, whichever is higher. ``n_modes="all"``: the
        unreduced model.
    static_correction : bool
        Add the residual-flexibility vectors of the bearing and unbalance nodes to the modes
        (see :func:`modal_basis`). Measured on the baseline (25→30 krpm, unbalance, against
        ``n_modes="all"``): 18 modes without correction 1.3 % largest station error, with it
        (30 modes) 0.07 %, at 3× the steps (the correction vectors are stiff at the journals,
        where the film forces act explicitly); default False.
    method : "ark548" | "ark436"
        IMEX tableau: ARK5(4)8L[2]SA (default) or ARK4(3)6L[2]SA.
    implicit_modes : bool
        Treat the diagonal modal terms implicitly (default) or explicitly.
    fixed_step_s : float, optional
        Fixed step size (no error control), for convergence tests.
    max_step_s : float, optional
        Upper bound of the step size (default: 1/8 of the revolution at the start speed).
    perturbation : float or (dq, dv) arrays, optional
        Initial deviation from the equilibrium: a float gives random journal and ring displacements
        of that many inner/outer clearances (``seed``); a pair gives displacements and velocities
        in the DOF layout of :func:`frbenv.linear.stability` (shaft DOFs, then each ring's x, y),
        projected onto the modes.
    seed : int, optional
        Seed of the random perturbation.
    gravity_m_s2 : float
        Gravity along −y.
    max_steps : int
        Safety limit on accepted + rejected steps.
    progress : bool
        Show a progress bar (tqdm) over simulated time.
    film_model : None, "short" or "fdm"
        Film model of every floating ring bearing; None (default): each bearing's ``film_model``
        of the design. "fdm": both films of a ring from the finite-difference Reynolds solver of
        :mod:`frbenv.films.fdm_kernels` (forces, and the ring torque from its friction torques;
        feeds and supply pressures from the bearing's ``feed`` table, the inner supply lowered by
        the ring's centrifugal head; ring feed holes are taken at ring angle 0, i.e. the hole
        pattern does not turn with the ring).
    fdm_grid, fdm_cavitation : optional
        Grid (n_θ, n_z) and cavitation ("gumbel", "reynolds", "none") of the fdm films.
    fdm_jacobian : str
        Newton matrix of the implicit ring solve with fdm films: "fd-step" (default: forward
        differences of the FDM force at the first implicit stage of every step, reused by its
        later stages), "fd-stage" (at every stage), "fd-reuse" (kept over steps until the Newton
        contracts worse than 0.1 per iteration) or "short" (the short-bearing closed-form
        Jacobian at every iterate, a quasi-Newton). All converge; film solves and wall time of each in
        docs/film-models.md.

    Returns
    -------
    RunUp

    Raises
    ------
    SimulationError
        The state diverged (non-finite, or the step size collapsed), with time, speed, bearing.
    """
    t_wall = time.perf_counter()
    S = _setup(design, start_rpm, stop_rpm, duration_s, profile=profile,
               unbalance_scale=unbalance_scale, rtol=rtol, atol=atol,
               samples_per_rev=samples_per_rev, contact_limit=contact_limit, ring_speed=ring_speed,
               n_modes=n_modes, cutoff_hz=cutoff_hz, static_correction=static_correction,
               method=method, implicit_modes=implicit_modes, fixed_step_s=fixed_step_s,
               perturbation=perturbation, seed=seed, gravity_m_s2=gravity_m_s2,
               film_model=film_model, fdm_grid=fdm_grid, fdm_cavitation=fdm_cavitation,
               fdm_jacobian=fdm_jacobian)
    model, tab, tp, wp, php = S.model, S.tab, S.tp, S.wp, S.php
    nm, nr, n = model.nm, model.nr, model.n_state
    y, t_out, out, duration_s = S.y0.copy(), S.t_out, S.out, S.duration_s
    w_top, w_start, nrow, atol_v = S.w_top, S.w_start, S.out.shape[1], S.atol_v
    rtol, contact_limit, fixed_step_s = S.rtol, S.contact_limit, S.fixed_step_s
    out_pos = np.array([1], dtype=np.int64)
    args = model.args(tp, wp, php)
    f0 = np.zeros((2, n))
    fm = np.zeros(nm)
    have = np.zeros(max(nr, 1), dtype=np.int64)
    fcache = np.zeros((max(nr, 1), 5))
    rk.derivs(0.0, y, f0[0], f0[1], *args, fm, have, fcache)
    s = len(tab.b)
    h0 = fixed_step_s or min(1e-6, 2 * math.pi / w_top / 100)
    if max_step_s is None:
        max_step_s = 2 * math.pi / w_start / 8
    st = np.array([0.0, h0, 1e-4, 0, 0, 0, 0, 0], dtype=float)
    emax = np.zeros((max(nr, 1), 2))
    if nr:
        rk._track_ecc(out[0], nm, nr, model.phib, model.bpar, emax)    # the start state counts
    info = np.zeros(rk.NINFO)
    work = dict(KE=np.zeros((s, n)), KI=np.zeros((s, n)), z=np.zeros(n), acc=np.zeros(n),
                y1=np.zeros(n), f1E=np.zeros(n), f1I=np.zeros(n), err=np.zeros(n), fm=fm,
                have=have, fcache=fcache, row=np.zeros(nrow), res=np.zeros(3),
                pred=np.zeros(max(2 * nr, 1)))
    n_chunks = 100 if progress else max(1, min(20, int(duration_s / 0.01)))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=duration_s, unit="s", desc="run-up", bar_format=
                   "{l_bar}{bar}| {n:.3f}/{total:.3f} s simulated [{elapsed}<{remaining}]")
    status = rk.OK
    solves0 = float(model.fdm[1][:max(nr, 1), 10].sum())
    t_kernel = time.perf_counter()
    try:
        for ic in range(1, n_chunks + 1):
            t_end = duration_s * ic / n_chunks
            status = rk.advance(t_end, st, y, f0, tab.ae, tab.ai, tab.b, tab.bhat, tab.c,
                                tab.gamma, float(tab.embedded_order + 1), rtol, atol_v,
                                fixed_step_s or 0.0, float(max_step_s), *args, t_out, out,
                                out_pos, contact_limit, 1e-3, int(max_steps), emax, info,
                                work["KE"], work["KI"], work["z"], work["acc"], work["y1"],
                                work["f1E"], work["f1I"], work["err"], work["fm"], work["have"],
                                work["fcache"], work["row"], work["res"], work["pred"])
            if bar is not None:
                bar.update(st[0] - bar.n)
            if status != rk.OK:
                break
    finally:
        if bar is not None:
            bar.close()

    t_kernel = time.perf_counter() - t_kernel
    contact = None
    names = tuple(b.name for b in model.frbs)
    if status == rk.CONTACT:
        tc = float(info[0])
        contact = Contact(t_s=tc, speed_rpm=float(rk.speed_at(tc, tp, wp, php)[0] * RAD_S_TO_RPM),
                          bearing=names[int(info[1])], film=FILMS[int(info[2])],
                          eccentricity=float(info[3]))
    elif status != rk.OK:
        tc = float(st[0])
        j = int(np.argmax(emax.max(axis=1))) if nr else 0
        f = int(np.argmax(emax[j])) if nr else 0
        what = {rk.DIVERGED: "the state became non-finite or the step size collapsed",
                rk.NEWTON_FAILED: "the ring Newton solve failed at the smallest step",
                rk.MAX_STEPS: f"max_steps = {max_steps} reached"}[status]
        raise SimulationError(
            f"run-up of {design.name!r} diverged at t = {tc:.6g} s, {rk.speed_at(tc, tp, wp, php)[0] * RAD_S_TO_RPM:.6g} rpm: "
            f"{what} (step {info[5]:.3g} s; largest film eccentricity so far: bearing "
            f"{names[j] if nr else '-'!r} {FILMS[f]} film, ε = {emax[j, f] if nr else 0:.4f})",
            t_s=tc, speed_rpm=float(rk.speed_at(tc, tp, wp, php)[0] * RAD_S_TO_RPM),
            bearing=names[j] if nr else "", film=FILMS[f], eccentricity=float(emax[j, f]) if nr else 0.0)
    stats = {"steps": int(st[3]), "rejected": int(st[4]), "newton_iterations": int(st[5]),
             "newton_failures": int(st[6]), "integration_wall_s": t_kernel}
    if nr and np.any(model.fdm[1][:nr, 0] != 0.0):      # film solves of the integration
        stats["fdm_solves"] = int(model.fdm[1][:nr, 10].sum() - solves0)
    return _finish(S, out[:int(out_pos[0])], emax[:nr].copy(), contact, stats, t_wall)


@dataclass
class _Run:
    """Everything a solver needs for one run (built by _setup)."""

    design: Design
    model: _Model
    tab: Tableau
    tp: np.ndarray
    wp: np.ndarray
    php: np.ndarray
    kind: str
    y0: np.ndarray
    y_eq: np.ndarray
    atol_v: np.ndarray
    t_out: np.ndarray
    out: np.ndarray
    dt_out: float
    w_top: float
    w_start: float
    duration_s: float
    rtol: float
    contact_limit: float
    fixed_step_s: float | None
    settings: dict


def _setup(design, start_rpm, stop_rpm, duration_s, *, profile, unbalance_scale, rtol, atol,
           samples_per_rev, contact_limit, ring_speed, n_modes, cutoff_hz, static_correction,
           method, implicit_modes, fixed_step_s, perturbation, seed, gravity_m_s2,
           film_model=None, fdm_grid=(48, 12), fdm_cavitation="gumbel",
           fdm_jacobian="fd-step") -> _Run:
    """Validate the arguments, build the model, its equilibrium, tolerances and output grid."""
    if not isinstance(design, Design):
        raise TypeError(f"design must be a frbenv Design, got {type(design).__name__}")
    start_rpm = _num("start_rpm", start_rpm)
    stop_rpm = _num("stop_rpm", stop_rpm)
    duration_s = _num("duration_s", duration_s)
    unbalance_scale = _num("unbalance_scale", unbalance_scale, allow_zero=True)
    rtol = _num("rtol", rtol)
    atol = _num("atol", atol)
    samples_per_rev = _num("samples_per_rev", samples_per_rev)
    contact_limit = _num("contact_limit", contact_limit)
    from frbenv.films.short import EPS_MAX
    if not contact_limit <= EPS_MAX:
        raise ValueError(f"contact_limit must be in (0, {EPS_MAX}] (the film kernels clamp there), "
                         f"got {contact_limit!r}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}, got {method!r}")
    tab = METHODS[method]
    n_frb = len(design.floating_ring_bearings)
    if film_model not in (None, "short", "fdm"):
        raise ValueError(f"film_model must be None, 'short' or 'fdm', got {film_model!r}")
    film_models = tuple(film_model or getattr(b, "film_model", "short")
                        for b in design.floating_ring_bearings)
    for b, kind in zip(design.floating_ring_bearings, film_models):
        if kind not in ("short", "fdm"):
            raise ValueError(f"bearing {b.name!r}: film_model must be 'short' or 'fdm', got {kind!r}")
    fdm_opts = None
    if "fdm" in film_models:
        from frbenv.films.fdm import CAVITATION_MODELS
        if fdm_cavitation not in CAVITATION_MODELS:
            raise ValueError(f"fdm_cavitation must be one of {sorted(CAVITATION_MODELS)}, "
                             f"got {fdm_cavitation!r}")
        fdm_opts = FdmOptions(grid=tuple(int(v) for v in fdm_grid), cavitation=fdm_cavitation,
                              jacobian=fdm_jacobian)
    if isinstance(ring_speed, str):
        if ring_speed != "torque":
            raise ValueError(f"ring_speed must be 'torque', a ratio in (0, 1] or one ratio per "
                             f"floating ring bearing, got {ring_speed!r}")
        ring_ratio = None
    else:
        values = list(ring_speed) if np.ndim(ring_speed) else [ring_speed] * n_frb
        if len(values) != n_frb:
            raise ValueError(f"ring_speed: {len(values)} ratios given for {n_frb} floating ring bearings")
        ring_ratio = tuple(_num("ring_speed", v) for v in values)
        if not all(v <= 1.0 for v in ring_ratio):
            raise ValueError(f"ring_speed ratios must be in (0, 1], got {ring_speed!r}")
    if fixed_step_s is not None:
        fixed_step_s = _num("fixed_step_s", fixed_step_s)
    if not design.floating_ring_bearings and not any(isinstance(b, LinearBearing) for b in design.bearings):
        raise ValueError(f"design {design.name!r} has no bearings to carry the rotor")
    if design.floating_ring_bearings and design.oil is None:
        raise ValueError(f"design {design.name!r}: floating ring bearings need an [oil] table")

    tp, wp, php, kind = _profile(start_rpm, stop_rpm, duration_s, profile)
    w_top = float(wp.max())
    w_start = float(rk.speed_at(0.0, tp, wp, php)[0])

    rotor = assemble(design)
    if n_modes is None and cutoff_hz is None:
        cutoff_hz = 3.0 * max(design.max_speed_rpm * RPM_TO_RAD_S, w_top) / (2 * math.pi)
    corr = ()
    if static_correction:
        corr = [b.node for b in design.bearings] + [u.node for u in design.unbalance]
    basis = modal_basis(rotor, n_modes=n_modes, cutoff_hz=cutoff_hz, correction_nodes=corr)
    model = _pack(design, basis, rotor, unbalance_scale=unbalance_scale, ring_ratio=ring_ratio,
                  implicit_modes=implicit_modes, gravity_m_s2=_num("gravity_m_s2", gravity_m_s2,
                                                                    allow_zero=True),
                  film_models=film_models, fdm_options=fdm_opts)
    nm, nr, n = model.nm, model.nr, model.n_state
    y, eqs = _equilibrium(model, design, w_start * RAD_S_TO_RPM, ring_ratio, film_models, fdm_opts)
    y_eq = y.copy()
    if perturbation is not None:
        y = y + _perturbation(model, perturbation, seed)

    # tolerances per component
    trans = np.r_[0:rotor.n_dof:4, 1:rotor.n_dof:4]
    phimax = np.abs(basis.phi[trans]).max(axis=0)
    atol_v = np.empty(n)
    atol_v[:nm] = atol / phimax
    atol_v[nm:2 * nm] = atol * w_top / phimax
    ci_min = min([b.inner_clearance_m for b in model.frbs] or [1.0])
    for k in range(nr):
        j = 2 * nm + 4 * k
        atol_v[j:j + 2] = atol
        atol_v[j + 2:j + 4] = atol * w_top
        atol_v[2 * nm + 4 * nr + k] = atol * w_top / ci_min

    # output grid
    dt_out = 2 * math.pi / (samples_per_rev * w_top)
    n_out = int(math.floor(duration_s / dt_out + 1e-9)) + 1
    t_out = np.minimum(np.arange(n_out) * dt_out, duration_s)
    nrow = nm + 3 * nr
    out = np.zeros((n_out, nrow))
    out[0, :nm] = y[:nm]
    for k in range(nr):
        out[0, nm + 2 * k:nm + 2 * k + 2] = y[2 * nm + 4 * k:2 * nm + 4 * k + 2]
        out[0, nm + 2 * nr + k] = y[2 * nm + 4 * nr + k]
    out_pos = np.array([1], dtype=np.int64)

    settings = {"design": design.name, "design_hash": design.hash, "start_rpm": start_rpm,
                "stop_rpm": stop_rpm, "duration_s": duration_s, "profile": kind,
                "unbalance_scale": unbalance_scale, "rtol": rtol, "atol_m": atol,
                "samples_per_rev": samples_per_rev, "sample_rate_hz": 1.0 / dt_out,
                "contact_limit": contact_limit,
                "ring_speed": "torque" if ring_ratio is None else list(ring_ratio),
                "n_modes": nm, "cutoff_hz": cutoff_hz, "static_correction": bool(static_correction),
                "max_mode_hz": float(basis.frequency_hz.max()),
                "method": tab.name, "implicit_modes": bool(implicit_modes),
                "fixed_step_s": fixed_step_s,
                "perturbation": None if perturbation is None else
                ("random %g" % perturbation if np.isscalar(perturbation) else "given"),
                "seed": seed, "gravity_m_s2": gravity_m_s2,
                "start_ring_speed_ratio": [float(y_eq[2 * nm + 4 * nr + k] / w_start) for k in range(nr)],
                "film_models": list(film_models)}
    if fdm_opts is not None:
        settings.update(fdm_grid=list(fdm_opts.grid), fdm_cavitation=fdm_opts.cavitation,
                        fdm_jacobian=fdm_opts.jacobian)
    return _Run(design=design, model=model, tab=tab, tp=tp, wp=wp, php=php, kind=kind, y0=y,
                y_eq=y_eq, atol_v=atol_v, t_out=t_out, out=out, dt_out=dt_out, w_top=w_top,
                w_start=w_start, duration_s=duration_s, rtol=rtol, contact_limit=contact_limit,
                fixed_step_s=fixed_step_s, settings=settings)


def _finish(S: _Run, out: np.ndarray, peak: np.ndarray, contact: Contact | None, stats: dict,
            t_wall: float) -> RunUp:
    """RunUp from the interpolated rows [η, ring x, y, ring spin] at S.t_out[:len(out)]."""
    model, design, basis = S.model, S.design, S.model.basis
    nm, nr = model.nm, model.nr
    names = tuple(b.name for b in model.frbs)
    if contact is not None:
        i = names.index(contact.bearing)
        f = FILMS.index(contact.film)
        peak[i, f] = max(peak[i, f], contact.eccentricity)
    m = len(out)
    t_s = S.t_out[:m]
    out = np.ascontiguousarray(out)
    omega, angle = _speed_angle(t_s, S.tp, S.wp, S.php)
    stations = tuple(design.stations.items())
    st_rows = np.array([_rows(basis.phi, node) for _, node in stations]).reshape(-1, nm)
    station_xy = np.empty((m, 2 * len(stations)))
    rk.project(out, np.ascontiguousarray(st_rows), nm, station_xy)
    station_xy = station_xy.reshape(m, len(stations), 2)
    jr = np.array([_rows(basis.phi, b.node) for b in model.frbs]).reshape(-1, nm)
    journal = np.empty((m, 2 * nr))
    rk.project(out, np.ascontiguousarray(jr), nm, journal)
    journal = journal.reshape(m, nr, 2)
    ring = out[:, nm:nm + 2 * nr].reshape(m, nr, 2)
    ratio = out[:, nm + 2 * nr:] / omega[:, None]
    ci = np.array([b.inner_clearance_m for b in model.frbs])
    co = np.array([b.outer_clearance_m for b in model.frbs])
    ecc = np.stack([np.linalg.norm(journal - ring, axis=2) / ci,
                    np.linalg.norm(ring, axis=2) / co], axis=2) if nr else np.zeros((m, 0, 2))
    settings = dict(S.settings)
    settings.update(stats)
    return RunUp(t_s=t_s, speed_rpm=omega * RAD_S_TO_RPM,
                 station_names=tuple(k for k, _ in stations), station_nodes=tuple(v for _, v in stations),
                 station_xy_m=station_xy, bearing_names=names, journal_xy_m=journal, ring_xy_m=ring,
                 ring_speed_ratio=ratio, eccentricity=ecc, contact=contact, settings=settings,
                 wall_s=time.perf_counter() - t_wall, angle_rad=angle, peak_eccentricity=peak)


def solve_ivp_runup(design: Design, start_rpm: float, stop_rpm: float, duration_s: float, *,
                    method: str = "LSODA", rtol: float = 1e-6, atol: float = 1e-10,
                    samples_per_rev: float = 30.0, **options) -> RunUp:
    """The same run-up (same model, equilibrium, tolerances per component, output grid) integrated
    by :func:`scipy.integrate.solve_ivp` driving the numba right-hand side ``rhs``.

    A cross-check and the benchmark's reference route; no contact detection. ``options`` are
    the model options of :func:`simulate` (``unbalance_scale``, ``ring_speed``, ``n_modes``, ...).
    """
    import scipy.integrate
    t_wall = time.perf_counter()
    kw = dict(profile=None, unbalance_scale=1.0, contact_limit=0.98, ring_speed="torque",
              n_modes=None, cutoff_hz=None, static_correction=False, method="ark548",
              implicit_modes=True, fixed_step_s=None, perturbation=None, seed=None,
              gravity_m_s2=GRAVITY_M_S2, film_model=None, fdm_grid=(48, 12),
              fdm_cavitation="gumbel", fdm_jacobian="fd-step")
    unknown = set(options) - set(kw)
    if unknown:
        raise TypeError(f"solve_ivp_runup: unknown options {sorted(unknown)}")
    kw.update(options)
    S = _setup(design, start_rpm, stop_rpm, duration_s, rtol=rtol, atol=atol,
               samples_per_rev=samples_per_rev, **kw)
    model = S.model
    nm, nr, n = model.nm, model.nr, model.n_state
    args = model.args(S.tp, S.wp, S.php)
    work = np.zeros(3 * n + nm)
    calls = [0]

    def fun(t, y):
        dy = np.empty(n)
        rk.rhs(t, y, dy, *args, work)
        calls[0] += 1
        return dy

    t_k = time.perf_counter()
    sol = scipy.integrate.solve_ivp(fun, (0.0, S.duration_s), S.y0, method=method, rtol=rtol,
                                    atol=S.atol_v, t_eval=S.t_out)
    t_k = time.perf_counter() - t_k
    if sol.status != 0:
        raise SimulationError(f"solve_ivp ({method}) failed: {sol.message}", t_s=float(sol.t[-1]),
                              speed_rpm=float(rk.speed_at(sol.t[-1], S.tp, S.wp, S.php)[0] * RAD_S_TO_RPM),
                              bearing="", film="", eccentricity=math.nan)
    Y = sol.y
    rows = [Y[:nm]] + [Y[2 * nm + 4 * k + c][None] for k in range(nr) for c in (0, 1)] \
        + [Y[2 * nm + 4 * nr:2 * nm + 5 * nr]]
    out = np.concatenate(rows, axis=0).T
    if model.ipar[5]:
        om, _ = _speed_angle(S.t_out[:out.shape[0]], S.tp, S.wp, S.php)
        out[:, nm + 2 * nr:] = model.bpar[:nr, 10][None, :] * om[:, None]
    peak = np.zeros((nr, 2))
    stats = {"steps": int(sol.t.size), "rejected": 0, "rhs_evaluations": int(sol.nfev),
             "jacobian_evaluations": int(sol.njev), "integration_wall_s": t_k,
             "method": f"scipy {method}"}
    r = _finish(S, out, peak, None, stats, t_wall)
    if nr:
        r.peak_eccentricity[:] = r.eccentricity.max(axis=0)
    return r


def _perturbation(model: _Model, perturbation, seed) -> np.ndarray:
    nm, nr = model.nm, model.nr
    rotor = model.rotor
    dy = np.zeros(model.n_state)
    if np.isscalar(perturbation):
        size = _num("perturbation", perturbation)
        rng = np.random.default_rng(seed)
        # journal displacements: a rigid-body motion with random journal offsets
        q = np.zeros(rotor.n_dof)
        zc = rotor.node_z_m
        if nr >= 1:
            ci = model.bpar[:nr, 3]
            for c in range(2):
                target = rng.uniform(-1, 1, nr) * size * ci
                A = np.array([[1.0, zc[b.node]] for b in model.frbs])
                coef, *_ = np.linalg.lstsq(A, target, rcond=None)
                q[c::DOF_PER_NODE] += coef[0] + coef[1] * zc
                q[(3 if c == 0 else 2)::DOF_PER_NODE] += coef[1] if c == 0 else -coef[1]
            for k in range(nr):
                j = 2 * nm + 4 * k
                dy[j:j + 2] = rng.uniform(-1, 1, 2) * size * model.bpar[k, 7]
        dy[:nm] = model.basis.phi.T @ (rotor.M @ q)
        return dy
    try:
        dq, dv = (np.asarray(a, dtype=float) for a in perturbation)
    except (TypeError, ValueError):
        raise TypeError("perturbation must be a float or a pair (dq, dv) of arrays") from None
    n_lin = rotor.n_dof + 2 * nr
    if dq.shape != (n_lin,) or dv.shape != (n_lin,):
        raise ValueError(f"perturbation (dq, dv) must each have shape ({n_lin},) (shaft DOFs, then "
                         f"each ring's x, y), got {dq.shape}, {dv.shape}")
    if not (np.all(np.isfinite(dq)) and np.all(np.isfinite(dv))):
        raise ValueError("perturbation must be finite")
    PM = model.basis.phi.T @ rotor.M
    dy[:nm] = PM @ dq[:rotor.n_dof]
    dy[nm:2 * nm] = PM @ dv[:rotor.n_dof]
    for k in range(nr):
        j = 2 * nm + 4 * k
        dy[j:j + 2] = dq[rotor.n_dof + 2 * k:rotor.n_dof + 2 * k + 2]
        dy[j + 2:j + 4] = dv[rotor.n_dof + 2 * k:rotor.n_dof + 2 * k + 2]
    return dy
