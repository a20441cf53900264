"""Mode labels: whirl sense, mode family (cylindrical, conical, bending, ring) and undamped local modes.

Families (`label_modes`), tested in this order:

* ``ring``: the rings together carry more than `RING_ENERGY_SHARE` (half) of the mode's
  kinetic energy, vᴴMv over the rings' DOFs against all DOFs (the ring named is the one with the
  largest share);
* ``bending``: the shaft line's circular whirl amplitudes deviate from their least-squares rigid
  line a + b·z by more than `BENDING_RESIDUAL` of their norm (an overhung wheel pivoting on a
  flexing stub is bending: its strain energy dominates);
* ``cylindrical`` / ``conical``: the journals of the two outermost bearings whirl in / out of phase.

These are the linear screen's labels (the point metrics, the compiled screen). The family the
reports print is read from the modal energy distribution (`energy_families`, docs/linear.md).

Undamped local modes (`undamped_local`): modes that no film (and no other damping of the
model) damps, e.g. a wheel-nose mode whose journals barely move. A mode is one where both

* its log decrement is within `UNDAMPED_LOGDEC` of zero, |δ| < 5e-3, and
* the log decrement that the model's damping alone gives it to first order,
  δ_C = π Re(uᴴCu) / (ω uᴴMu) (`damping_logdec`; the gyroscopic ΩG is skew and drops out),
  is below the same 5e-3: the films dissipate nothing in it, so it is insensitive to film damping.

A film whirl at its onset also has δ ≈ 0, but there the films dissipate a lot (δ_C ≫ 1e-2) and the
cross-coupling feeds it as much: the second condition keeps it a real onset. 5e-3 (ζ ≈ 0.08 %) is
below the material and joint damping of a built-up steel rotor (δ ≈ 0.01–0.05), which is the
remedy: ``[structural_damping]`` in the design file (docs/design-file.md).
"""
from __future__ import annotations

import warnings

import numpy as np

from frbenv.model.design import Design, FloatingRingBearing
from frbenv.rotor import DOF_PER_NODE

__all__ = ["BENDING_RESIDUAL", "FLEX_KINETIC_BENDING", "FLEX_KINETIC_RIGID", "RING_ENERGY_SHARE", "SHAFT_STRAIN_SHARE", "UNDAMPED_LOGDEC", "UndampedModeWarning",
           "damping_logdec", "energy_families", "label_geometry", "label_modes", "undamped_local", "warn_undamped",
           "whirl_direction"]

BENDING_RESIDUAL = 0.35   # rigid-line fit residual (fraction of shaft amplitude) above which a mode is 'bending'
RING_ENERGY_SHARE = 0.5   # kinetic-energy share of all rings above which a mode is a 'ring' mode
UNDAMPED_LOGDEC = 5e-3    # |δ| and δ_C below this: an undamped local mode
SHAFT_STRAIN_SHARE = 0.5  # shaft's share of the restoring energy above which the reported family is 'bending' ...
FLEX_KINETIC_RIGID = 0.1  # ... unless the shaft's flexible kinetic share is below this (a rigid shape)
FLEX_KINETIC_BENDING = 0.5  # flexible kinetic share above which it is 'bending' whatever the strain share


class UndampedModeWarning(UserWarning):
    """Modes that no film damps were left out of a minimum log dec, onset or Hopf report.

    Warned (not raised) by `warn_undamped`: by the linear point metrics' minimum log dec, ``frb``'s
    min log dec and onset reports and `frbenv.bifurcation.hopf_points`, when undamped local modes
    (`undamped_local`) were left out. The message lists them (frequency, station, |log dec|), names
    the remedy (``[structural_damping]`` in the design file) and the option that includes them;
    no attributes.
    """


def whirl_direction(vectors: np.ndarray, n_shaft_nodes: int) -> np.ndarray:
    """'forward' where the shaft orbits turn +x → +y, from Σ Im(x·conj(y)) over the nodes.

    Parameters
    ----------
    vectors : ndarray (n_dof, n_modes)
        Complex mode shapes, the shaft's ``DOF_PER_NODE`` DOFs per node first ([x, y, θx, θy]).
    n_shaft_nodes : int

    Returns
    -------
    ndarray (n_modes,) of str
        "forward" or "backward" ("forward" where the sum is 0).

    Examples
    --------
    One node whirling x = cos ωt, y = ±sin ωt (complex amplitudes x = 1, y = ∓i):

    >>> whirl_direction(np.array([[1, 1], [-1j, 1j], [0, 0], [0, 0]]), 1)
    array(['forward', 'backward'], dtype='<U8')
    """
    x = vectors[0:DOF_PER_NODE * n_shaft_nodes:DOF_PER_NODE]
    y = vectors[1:DOF_PER_NODE * n_shaft_nodes:DOF_PER_NODE]
    sense = np.sum(np.imag(x * np.conj(y)), axis=0)
    return np.where(sense >= 0.0, "forward", "backward")


def _whirl_component(vectors: np.ndarray, whirl: np.ndarray, rows_x: np.ndarray) -> np.ndarray:
    """Complex amplitude of the dominant circular component at the given x rows (y = x + 1)."""
    x, y = vectors[rows_x], vectors[rows_x + 1]
    sign = np.where(whirl.astype(str) == "forward", 1.0, -1.0)
    return (x + 1j * sign[None, :] * y) / 2.0


def label_geometry(design: Design, node_z_m: np.ndarray) -> tuple[np.ndarray, int, int]:
    """What the mode labels need of the rotor: Q, an orthonormal basis of span{1, z} over the nodes
    (the rigid-line fit a + b z of the shaft amplitudes), and the outermost bearing nodes n1, n2.

    Parameters
    ----------
    design : Design
    node_z_m : ndarray (n_nodes,)
        Axial positions of the shaft nodes, m.

    Returns
    -------
    (ndarray (n_nodes, 2), int, int)
        Q, n1 and n2 (nodes 0 and n_nodes − 1 with fewer than two bearings).
    """
    Z = np.column_stack([np.ones_like(node_z_m), node_z_m - node_z_m.mean()])
    Q, _ = np.linalg.qr(Z)
    bearing_nodes = sorted(b.node for b in design.bearings)
    n1, n2 = (bearing_nodes[0], bearing_nodes[-1]) if len(bearing_nodes) >= 2 else (0, len(node_z_m) - 1)
    return Q, n1, n2


def label_modes(vectors: np.ndarray, whirl: np.ndarray, design: Design, node_z_m: np.ndarray,
                system_vectors: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mode family of each mode (the module docstring's tests) and the ring's bearing name ("" if
    not a ring mode).

    Parameters
    ----------
    vectors : ndarray (n_dof, n_modes)
        Full-DOF complex shapes.
    whirl : ndarray (n_modes,) of str
        `whirl_direction` of them.
    design : Design
    node_z_m : ndarray (n_nodes,)
        Axial positions of the shaft nodes, m.
    system_vectors, M : ndarray
        The same modes and the mass matrix in the system's (possibly reduced) coordinates, whose
        last 2 rows per ring are the ring's [x, y].

    Returns
    -------
    (ndarray, ndarray) of str, (n_modes,)
        The family ("cylindrical", "conical", "bending" or "ring") and the ring's bearing name.
    """
    n_shaft = DOF_PER_NODE * len(node_z_m)
    frbs = [b for b in design.bearings if isinstance(b, FloatingRingBearing)]
    MV = M @ system_vectors
    energy = np.maximum(np.real(np.sum(np.conj(system_vectors) * MV, axis=0)), 1e-300)
    n_sys = M.shape[0] - 2 * len(frbs)
    rows_x = np.arange(0, n_shaft, DOF_PER_NODE)
    amp = _whirl_component(vectors, whirl, rows_x)      # (n_nodes, n_modes)
    Q, n1, n2 = label_geometry(design, node_z_m)
    residual = np.linalg.norm(amp - Q @ (Q.T @ amp), axis=0) / np.maximum(np.linalg.norm(amp, axis=0), 1e-300)
    conical = np.real(amp[n1] * np.conj(amp[n2])) < 0.0
    shapes = np.where(residual > BENDING_RESIDUAL, "bending", np.where(conical, "conical", "cylindrical")).astype(object)
    rings = np.full(vectors.shape[1], "", dtype=object)
    if frbs:
        ring_energy = np.stack([np.real(np.sum(np.conj(system_vectors[n_sys + 2 * i:n_sys + 2 * i + 2])
                                               * MV[n_sys + 2 * i:n_sys + 2 * i + 2], axis=0))
                                for i in range(len(frbs))])          # (n_frb, n_modes)
        top = np.argmax(ring_energy, axis=0)
        total = np.zeros(vectors.shape[1])
        for i in range(len(frbs)):          # in bearing order, as the compiled screen sums
            total = total + ring_energy[i]
        is_ring = total / energy > RING_ENERGY_SHARE
        shapes[is_ring] = "ring"
        names = np.array([b.name for b in frbs], dtype=object)
        rings[is_ring] = names[top[is_ring]]
    return shapes, rings


def _rigid_basis(node_z_m: np.ndarray, M_shaft: np.ndarray) -> np.ndarray:
    """Rigid-body motions of the shaft line about its centre of mass: x, y translations, then the
    tilts θy (x = (z − z_c) θy) and θx (y = −(z − z_c) θx); (n_shaft_dof, 4), M-orthogonal pairs."""
    n = len(node_z_m)
    R = np.zeros((DOF_PER_NODE * n, 4))
    R[0::DOF_PER_NODE, 0] = 1.0
    R[1::DOF_PER_NODE, 1] = 1.0
    mass = R[:, 0] @ M_shaft @ R[:, 0]
    z_c = float((R[:, 0] @ M_shaft)[0::DOF_PER_NODE] @ node_z_m) / mass
    R[0::DOF_PER_NODE, 2], R[3::DOF_PER_NODE, 2] = node_z_m - z_c, 1.0
    R[1::DOF_PER_NODE, 3], R[2::DOF_PER_NODE, 3] = -(node_z_m - z_c), 1.0
    return R


def energy_families(eigenvalues: np.ndarray, system_vectors: np.ndarray, E: np.ndarray, M: np.ndarray,
                    K: np.ndarray, rotor, node_z_m: np.ndarray, speed_rad_s: float, n_rings: int,
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The family an engineer reads, from the modal energy distribution.

    Tested in this order:

    * ``ring``: the rings carry more than `RING_ENERGY_SHARE` of the kinetic energy (as
      `label_modes`);
    * ``bending``: the shaft's strain energy U_s = Re(vᴴK_s v) (K_s the FE shaft's stiffness, v the
      full shaft shape) is more than `SHAFT_STRAIN_SHARE` of the mode's restoring energy
      U_s + |U_b| + max(W_g, 0), with U_b = Re(uᴴKu) − U_s the films' and other supports' and
      W_g = −ωΩ Im(vᴴGv) the wheels' gyroscopic stiffening (> 0 for forward whirl: from
      uᴴ(λ²M + λΩG + K)u = 0 at λ ≈ iω, ω²uᴴMu ≈ U_s + U_b + W_g; a forward conical mode at speed is
      held by its wheels' gyroscopics, not by the shaft, even where the soft films store little),
      and the shape is not rigid: the flexible part of the shaft's kinetic energy (what its
      M-orthogonal projection on the rigid-body motions leaves) is at least
      `FLEX_KINETIC_RIGID`. A heavily damped mode held by the films' damping rather than their
      stiffness can show a large strain share on a rigid shape. A flexible kinetic share above
      `FLEX_KINETIC_BENDING` is ``bending`` whatever the strain share;
    * ``conical`` / ``cylindrical``: otherwise a rigid-body mode, ``conical`` where the tilt about the
      shaft's centre of mass carries more than half the kinetic energy of the shaft's rigid-body part
      (the projection on translation and tilt), ``cylindrical`` where translation does.

    Only labels: the point metrics (frbenv.linear.points) use `label_modes`, as the compiled
    screen does.

    Parameters
    ----------
    eigenvalues : numpy.ndarray
        The modes' eigenvalues λ = σ + iω (1/s), shape (n_modes,).
    system_vectors : numpy.ndarray
        Their displacement eigenvectors u in the system's (possibly reduced) coordinates, the rings'
        [x, y] last, shape (n_sys, n_modes).
    E : numpy.ndarray
        Expansion from the system's coordinates to full DOFs, shape (n_full, n_sys).
    M, K : numpy.ndarray
        The system's mass and stiffness matrices, shape (n_sys, n_sys).
    rotor : frbenv.rotor.Rotor
        The FE rotor: its M, K, G over the full shaft DOFs.
    node_z_m : numpy.ndarray
        Axial positions of the shaft nodes, m.
    speed_rad_s : float
        Rotor speed Ω, rad/s.
    n_rings : int
        Number of floating rings.

    Returns
    -------
    family : numpy.ndarray of str
        ``ring``, ``bending``, ``conical`` or ``cylindrical`` per mode.
    shaft_strain_share : numpy.ndarray
        U_s / (U_s + |U_b| + max(W_g, 0)) per mode.
    flex_share : numpy.ndarray
        Flexible share of the shaft's kinetic energy per mode.
    tilt_share : numpy.ndarray
        Tilt's share of the kinetic energy of the shaft's rigid-body part per mode.
    """
    u = system_vectors
    if u.shape[1] == 0:
        return np.array([], dtype=object), np.array([]), np.array([]), np.array([])
    n_sh = rotor.K.shape[0]
    v = E[:n_sh] @ u                 # the full shaft shape of u (same scale: the shares are ratios)
    strain = np.real(np.sum(np.conj(v) * (rotor.K @ v), axis=0))
    support = np.real(np.sum(np.conj(u) * (K @ u), axis=0)) - strain
    gyro = -eigenvalues.imag * speed_rad_s * np.imag(np.sum(np.conj(v) * (rotor.G @ v), axis=0))
    restoring = np.maximum(strain + np.abs(support) + np.maximum(gyro, 0.0), 1e-300)
    share = strain / restoring
    R = _rigid_basis(node_z_m, rotor.M)
    RM = R.T @ rotor.M
    q = np.linalg.solve(RM @ R, RM @ v)                              # (4, n_modes)
    G4 = RM @ R
    trans = np.real(np.sum(np.conj(q[:2]) * (G4[:2, :2] @ q[:2]), axis=0))
    tilt = np.real(np.sum(np.conj(q[2:]) * (G4[2:, 2:] @ q[2:]), axis=0))
    tilt_share = tilt / np.maximum(trans + tilt, 1e-300)
    shaft_kinetic = np.maximum(np.real(np.sum(np.conj(v) * (rotor.M @ v), axis=0)), 1e-300)
    flex = np.clip(1.0 - (trans + tilt) / shaft_kinetic, 0.0, 1.0)
    bending = ((share > SHAFT_STRAIN_SHARE) & (flex >= FLEX_KINETIC_RIGID)) | (flex > FLEX_KINETIC_BENDING)
    family = np.where(bending, "bending", np.where(tilt_share > 0.5, "conical", "cylindrical")).astype(object)
    if n_rings:
        n_sys = M.shape[0] - 2 * n_rings
        MU = M @ u
        kinetic = np.maximum(np.real(np.sum(np.conj(u) * MU, axis=0)), 1e-300)
        ring = np.real(np.sum(np.conj(u[n_sys:]) * MU[n_sys:], axis=0))
        family[ring / kinetic > RING_ENERGY_SHARE] = "ring"
    return family, share, flex, tilt_share


def damping_logdec(eigenvalues: np.ndarray, system_vectors: np.ndarray, M: np.ndarray, C: np.ndarray) -> np.ndarray:
    """δ_C = π Re(uᴴCu) / (ω uᴴMu) of each mode: the log decrement the damping matrix C (films,
    structural damping; ΩG drops out) gives the mode shape u at ω = Im λ, to first order.

    Parameters
    ----------
    eigenvalues : ndarray (n_modes,)
        λ, 1/s.
    system_vectors : ndarray (n_sys, n_modes)
        The displacement eigenvectors u in the system's coordinates.
    M, C : ndarray (n_sys, n_sys)
        The system's mass and damping matrices.

    Returns
    -------
    ndarray (n_modes,)
    """
    u = system_vectors
    kinetic = np.maximum(np.real(np.sum(np.conj(u) * (M @ u), axis=0)), 1e-300)
    dissipation = np.real(np.sum(np.conj(u) * (C @ u), axis=0))
    return np.pi * dissipation / (np.abs(eigenvalues.imag) * kinetic)


def undamped_local(logdec: np.ndarray, damping_logdec: np.ndarray) -> np.ndarray:
    """True for the undamped local modes: |δ| and δ_C both below `UNDAMPED_LOGDEC`.

    Parameters
    ----------
    logdec, damping_logdec : ndarray (n_modes,)
        δ (`frbenv.linear.modes.logdec`) and δ_C (`damping_logdec`).

    Returns
    -------
    ndarray (n_modes,) of bool

    Examples
    --------
    >>> undamped_local(np.array([1e-4, 1e-4, -0.3]), np.array([1e-4, 0.8, 0.2]))
    array([ True, False, False])
    """
    return (np.abs(logdec) < UNDAMPED_LOGDEC) & (np.abs(damping_logdec) < UNDAMPED_LOGDEC)


def mode_station(design: Design, vector: np.ndarray, node_z_m: np.ndarray) -> str:
    """Where a full-DOF mode shape moves most: the station there, else its node and z (mm)."""
    n = len(node_z_m)
    trans = np.hypot(np.abs(vector[0:DOF_PER_NODE * n:DOF_PER_NODE]), np.abs(vector[1:DOF_PER_NODE * n:DOF_PER_NODE]))
    node = int(np.argmax(trans))
    names = [name for name, k in (design.stations or {}).items() if int(k) == node]
    where = f"node {node}, z = {1e3 * float(node_z_m[node]):.0f} mm"
    return f"{names[0]} ({where})" if names else where


def warn_undamped(modes: list[dict], what: str, option: str, stacklevel: int = 3) -> None:
    """An `UndampedModeWarning` naming ``modes`` ({frequency_hz, station, logdec}), what they
    were left out of, structural damping as the remedy and ``option`` to include them.

    Parameters
    ----------
    modes : list of dict
        ``frequency_hz`` (or a ``frequency_range_hz``), Hz, ``station`` and ``logdec`` of each
        (`Stability.undamped_modes`, `Campbell.undamped_modes`); empty: no warning.
    what : str
        What they were left out of, e.g. "the min log dec".
    option : str
        The option that includes them, e.g. "--include-undamped".
    stacklevel : int
        As `warnings.warn`'s.

    Warns
    -----
    UndampedModeWarning
    """
    if not modes:
        return
    def hz(m):
        r = m.get("frequency_range_hz")
        return f"{r[0]:.0f}-{r[1]:.0f} Hz" if r and round(r[0]) != round(r[1]) else f"{m['frequency_hz']:.0f} Hz"
    listed = "; ".join(f"{hz(m)} at {m['station']} (|log dec| {abs(m['logdec']):.1e})" for m in modes)
    warnings.warn(
        f"{len(modes)} undamped local mode(s), which no film damps (|log dec| and the films' damping of the "
        f"mode below {UNDAMPED_LOGDEC:g}): {listed}. Left out of {what}. Their real damping is the rotor's "
        f"structural damping: add [structural_damping] (alpha_1_s, beta_s) to the design file, or pass "
        f"{option} to include them.", UndampedModeWarning, stacklevel=stacklevel)
