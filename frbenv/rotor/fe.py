"""Finite-element rotor: Timoshenko beam elements, rigid disks, linear bearings.

DOF order (docs/architecture.md (conventions)): 4 per shaft node ``[x, y, θx, θy]``, global index ``4*node + k``, with
θx = −dy/dz and θy = dx/dz. The equations of motion of the free rotor are

    M q̈ + (C + Ω G) q̇ + K q = f,

with G skew-symmetric (gyroscopic, per rad/s of spin). The same G multiplies q for the Ω̇ term of a
run-up (docs/validation.md §6).

References
----------
Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines* (2010), ch. 5 (Timoshenko element,
rotary inertia, gyroscopics); Cowper (1966), J. Appl. Mech. 33 (shear factor of hollow circles).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from frbenv.model.design import Design, Disk, FluidFilmBearing, LinearBearing, Material, ShaftElement
from frbenv.model.errors import DesignError
from frbenv.model.units import GRAVITY_M_S2

DOF_PER_NODE = 4
# local element DOFs of the x–z plane (x1, θy1, x2, θy2) and the y–z plane (y1, θx1, y2, θx2)
_XZ = np.array([0, 3, 4, 7])
_YZ = np.array([1, 2, 5, 6])
# the y–z plane in the standard (w, dw/dz) form: dy/dz = −θx
_T_YZ = np.diag([1.0, -1.0, 1.0, -1.0])


def cowper_shear_factor(outer_diameter_m: float, inner_diameter_m: float, poisson_ratio: float) -> float:
    """Cowper (1966) shear factor κ of a hollow circular section.

    Parameters
    ----------
    outer_diameter_m, inner_diameter_m : float
        Diameters, m (inner 0: a solid section).
    poisson_ratio : float

    Returns
    -------
    float
    """
    m = inner_diameter_m / outer_diameter_m
    m2 = m * m
    nu = poisson_ratio
    return 6.0 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)


@dataclass(frozen=True)
class Section:
    """Section properties of one element, SI.

    Attributes
    ----------
    area_m2 : float
    second_moment_m4 : float
        Diametral I (polar: 2 I).
    shear_factor : float
        Cowper κ.
    phi : float
        Φ = 12 E I / (κ G A L²).
    """

    area_m2: float
    second_moment_m4: float    # diametral I; polar = 2 I
    shear_factor: float
    phi: float                 # Φ = 12 E I / (κ G A L²)


def section(element: ShaftElement, material: Material) -> Section:
    """Section properties of ``element`` in ``material``.

    Parameters
    ----------
    element : ShaftElement
    material : Material

    Returns
    -------
    Section
        Area, second moment, the Cowper shear factor κ and the Timoshenko shear parameter
        φ = 12 E I / (κ G A L²).
    """
    do, di, length = element.outer_diameter_m, element.inner_diameter_m, element.length_m
    area = np.pi / 4.0 * (do**2 - di**2)
    second = np.pi / 64.0 * (do**4 - di**4)
    kappa = cowper_shear_factor(do, di, material.poisson_ratio)
    phi = 12.0 * material.youngs_modulus_pa * second / (kappa * material.shear_modulus_pa * area * length**2)
    return Section(area, second, kappa, phi)


def _plane_matrices(length: float, e: float, rho: float, sec: Section) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Timoshenko element in one plane, DOFs (w1, w1', w2, w2') (Friswell et al. 2010, eqs 5.x).

    Returns stiffness, translational + rotary mass, and the rotary matrix per unit ρI (for G).
    """
    L, p = length, sec.phi
    k = e * sec.second_moment_m4 / ((1 + p) * L**3) * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, (4 + p) * L**2, -6 * L, (2 - p) * L**2],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, (2 - p) * L**2, -6 * L, (4 + p) * L**2]])
    m1 = 13 / 35 + 7 * p / 10 + p**2 / 3
    m2 = 11 / 210 + 11 * p / 120 + p**2 / 24
    m3 = 9 / 70 + 3 * p / 10 + p**2 / 6
    m4 = 13 / 420 + 3 * p / 40 + p**2 / 24
    m5 = 1 / 105 + p / 60 + p**2 / 120
    m6 = 1 / 140 + p / 60 + p**2 / 120
    mt = rho * sec.area_m2 * L / (1 + p) ** 2 * np.array([
        [m1, m2 * L, m3, -m4 * L],
        [m2 * L, m5 * L**2, m4 * L, -m6 * L**2],
        [m3, m4 * L, m1, -m2 * L],
        [-m4 * L, -m6 * L**2, -m2 * L, m5 * L**2]])
    m7 = 6 / 5
    m8 = 1 / 10 - p / 2
    m9 = 2 / 15 + p / 6 + p**2 / 3
    m10 = 1 / 30 + p / 6 - p**2 / 6
    rot = 1.0 / (L * (1 + p) ** 2) * np.array([
        [m7, m8 * L, -m7, m8 * L],
        [m8 * L, m9 * L**2, -m8 * L, -m10 * L**2],
        [-m7, -m8 * L, m7, -m8 * L],
        [m8 * L, -m10 * L**2, -m8 * L, m9 * L**2]])
    mr = rho * sec.second_moment_m4 * rot
    return k, mt + mr, rot


def element_matrices(element: ShaftElement, material: Material) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, stiffness and gyroscopic matrices (8×8) of a shaft element.

    Local DOF order ``[x1, y1, θx1, θy1, x2, y2, θx2, θy2]``. G is per rad/s of spin and
    skew-symmetric; for a disk it reduces to G[θx, θy] = Ip, G[θy, θx] = −Ip.

    Parameters
    ----------
    element : ShaftElement
    material : Material
        The element's (or the design's) material.

    Returns
    -------
    M, K, G : ndarray (8, 8)
        kg (kg m² for rotations), N/m, and G per rad/s of spin.
    """
    mat = element.material or material
    sec = section(element, mat)
    k, m, rot = _plane_matrices(element.length_m, mat.youngs_modulus_pa, mat.density_kg_m3, sec)
    K = np.zeros((8, 8))
    M = np.zeros((8, 8))
    G = np.zeros((8, 8))
    K[np.ix_(_XZ, _XZ)] = k
    M[np.ix_(_XZ, _XZ)] = m
    K[np.ix_(_YZ, _YZ)] = _T_YZ @ k @ _T_YZ
    M[np.ix_(_YZ, _YZ)] = _T_YZ @ m @ _T_YZ
    # polar moment 2I: rows y–z plane (θx), columns x–z plane (θy) and the skew counterpart
    r = 2.0 * mat.density_kg_m3 * sec.second_moment_m4 * rot
    G[np.ix_(_YZ, _XZ)] = -_T_YZ @ r
    G[np.ix_(_XZ, _YZ)] = r @ _T_YZ
    return M, K, G


def disk_matrices(disk: Disk) -> tuple[np.ndarray, np.ndarray]:
    """Mass and gyroscopic matrices (4×4) of a rigid disk, DOFs ``[x, y, θx, θy]``.

    Parameters
    ----------
    disk : Disk

    Returns
    -------
    M, G : ndarray (4, 4)
        kg and kg m² (G per rad/s of spin).
    """
    M = np.diag([disk.mass_kg, disk.mass_kg, disk.diametral_inertia_kgm2, disk.diametral_inertia_kgm2])
    G = np.zeros((4, 4))
    G[2, 3] = disk.polar_inertia_kgm2
    G[3, 2] = -disk.polar_inertia_kgm2
    return M, G


@dataclass(frozen=True)
class Rotor:
    """Assembled free–free rotor (shaft + disks), no bearings. SI, DOF order of docs/architecture.md (conventions).

    Attributes
    ----------
    node_z_m : ndarray (n_nodes,)
        Axial position of each node from the compressor nose, m.
    M, K, G, C : ndarray (n_dof, n_dof)
        Mass (kg, kg m²), shaft stiffness, gyroscopic (per rad/s of spin) and structural damping
        (zero unless the design asks for it).
    """

    node_z_m: np.ndarray     # (n_nodes,) axial position of each node from the compressor nose
    M: np.ndarray            # mass, kg / kg m²
    K: np.ndarray            # shaft stiffness
    G: np.ndarray            # gyroscopic, per rad/s of spin
    C: np.ndarray            # structural damping (zero unless the design asks for it)

    @property
    def n_nodes(self) -> int:
        return len(self.node_z_m)

    @property
    def n_dof(self) -> int:
        return DOF_PER_NODE * self.n_nodes

    @property
    def mass_kg(self) -> float:
        """Total mass, from the translational rigid-body mode of M."""
        r = self.translation("x")
        return float(r @ self.M @ r)

    def translation(self, direction: str) -> np.ndarray:
        """Rigid-body translation vector along ``direction`` ('x' or 'y'), unit amplitude."""
        r = np.zeros(self.n_dof)
        r[{"x": 0, "y": 1}[direction]::DOF_PER_NODE] = 1.0
        return r

    def gravity_force(self, g_m_s2: float = GRAVITY_M_S2) -> np.ndarray:
        """Consistent nodal loads of the rotor's weight, gravity along −y, N and N m."""
        return -g_m_s2 * (self.M @ self.translation("y"))


def assemble(design: Design) -> Rotor:
    """Assemble M, K, G (and structural C) of the shaft and disks of ``design``.

    Parameters
    ----------
    design : Design

    Returns
    -------
    Rotor
        Free–free matrices over the shaft DOFs (four per node, `DOF_PER_NODE`; order of
        docs/architecture.md), SI: M in kg (kg m² for rotations), K in N/m, G per rad/s of spin,
        C = α M + β K from ``structural_damping`` (zero without); no bearings.

    Examples
    --------
    >>> from frbenv import load_design
    >>> rotor = assemble(load_design())
    >>> rotor.M.shape, round(float(rotor.node_z_m[-1]), 3)        # 17 nodes, 117 mm long
    ((68, 68), 0.117)
    """
    n_nodes = design.n_nodes
    n = DOF_PER_NODE * n_nodes
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    G = np.zeros((n, n))
    z = np.zeros(n_nodes)
    for i, element in enumerate(design.shaft):
        me, ke, ge = element_matrices(element, design.material)
        s = slice(4 * i, 4 * i + 8)
        M[s, s] += me
        K[s, s] += ke
        G[s, s] += ge
        z[i + 1] = z[i] + element.length_m
    for disk in design.disks:
        md, gd = disk_matrices(disk)
        s = slice(4 * disk.node, 4 * disk.node + 4)
        M[s, s] += md
        G[s, s] += gd
    C = np.zeros((n, n))
    if design.structural_damping:
        C = design.structural_damping.get("alpha_1_s", 0.0) * M + design.structural_damping.get("beta_s", 0.0) * K
    return Rotor(node_z_m=z, M=M, K=K, G=G, C=C)


def linear_bearing_matrices(design: Design, n_dof: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness and damping of the design's ``linear`` bearings on the shaft DOFs.

    Parameters
    ----------
    design : Design
    n_dof : int, optional
        Size of the matrices (default: the shaft DOFs); larger for a system with ring DOFs.

    Returns
    -------
    K, C : ndarray (n_dof, n_dof)
        N/m and N s/m.
    """
    n = n_dof or DOF_PER_NODE * design.n_nodes
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    for b in design.bearings:
        if isinstance(b, LinearBearing):
            s = slice(4 * b.node, 4 * b.node + 2)
            K[s, s] += np.asarray(b.stiffness_n_m)
            C[s, s] += np.asarray(b.damping_ns_m)
    return K, C


@dataclass(frozen=True)
class StaticSolution:
    """Static deflection of the rotor under gravity and the bearing reactions.

    Attributes
    ----------
    displacement_m : ndarray (n_dof,)
        Shaft DOFs, m and rad.
    reactions_n : mapping
        Force of each support on the shaft, ``{name: (Fx, Fy)}``, N (`load_on_bearing_n`: the
        opposite).
    """

    displacement_m: np.ndarray                        # (n_dof,) shaft DOFs
    reactions_n: Mapping[str, tuple[float, float]]    # force of each support ON the shaft (Fx, Fy), N

    def load_on_bearing_n(self, name: str) -> tuple[float, float]:
        """Static load the shaft puts on the bearing (= −reaction), N; gravity gives (0, −W)."""
        fx, fy = self.reactions_n[name]
        return (-fx, -fy)


def static_deflection(design: Design, rotor: Rotor | None = None, *,
                      g_m_s2: float = GRAVITY_M_S2) -> StaticSolution:
    """Static deflection under gravity and the reaction at every bearing.

    Linear bearings act through their stiffness (symmetric part is not assumed: the full 2×2 is
    used); fluid-film (floating ring, plain journal) bearings are pinned supports (x = y = 0 at their node), so the weight is
    shared as by a statically (in)determinate beam. Any number of supports is handled by Lagrange
    multipliers.

    Parameters
    ----------
    design : Design
    rotor : Rotor, optional
        ``assemble(design)``, if already at hand.
    g_m_s2 : float
        Gravity along −y, m/s².

    Returns
    -------
    StaticSolution
        ``displacement_m`` over the shaft DOFs and ``reactions_n``: each bearing's force on the
        shaft, (x, y), N, by bearing name.

    Raises
    ------
    DesignError
        The rotor is not held by its bearings (fewer than two supports without stiffness).

    Examples
    --------
    >>> from frbenv import load_design
    >>> s = static_deflection(load_design())
    >>> {name: round(fy, 2) for name, (fx, fy) in s.reactions_n.items()}    # N, upward
    {'compressor_side': 0.97, 'turbine_side': 7.31}
    """
    rotor = rotor or assemble(design)
    n = rotor.n_dof
    Kb, _ = linear_bearing_matrices(design, n)
    K = rotor.K + Kb
    f = rotor.gravity_force(g_m_s2)
    pinned = list(design.fluid_film_bearings)
    rows = []
    for b in pinned:
        for k in (0, 1):
            row = np.zeros(n)
            row[4 * b.node + k] = 1.0
            rows.append(row)
    scale = float(np.abs(K).max()) or 1.0            # constraints on the scale of K: a sound rank test
    A = scale * np.array(rows).reshape(len(rows), n)
    system = np.block([[K, A.T], [A, np.zeros((len(rows), len(rows)))]])
    rhs = np.concatenate([f, np.zeros(len(rows))])
    if not design.bearings or np.linalg.matrix_rank(system) < system.shape[0]:
        raise DesignError(f"design {design.name!r}: the rotor is not held by its bearings "
                          "(static problem singular); it needs supports that prevent rigid-body motion")
    sol = np.linalg.solve(system, rhs)
    u, lam = sol[:n], sol[n:]
    reactions = {}
    i = 0
    for b in design.bearings:
        if isinstance(b, FluidFilmBearing):
            # constraint force on the shaft = −A^T λ
            reactions[b.name] = (float(-scale * lam[i]), float(-scale * lam[i + 1]))
            i += 2
        else:
            q = u[4 * b.node: 4 * b.node + 2]
            fx, fy = -np.asarray(b.stiffness_n_m) @ q
            reactions[b.name] = (float(fx), float(fy))
    return StaticSolution(displacement_m=u, reactions_n=reactions)
