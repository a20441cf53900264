"""Mode labels: whirl sense, mode family (cylindrical, conical, bending, ring) and undamped local modes.

Families (`label_modes`), tested in this order:

* ``ring``: the rings together carry more than `RING_ENERGY_SHARE` (half) of the mode's
  kinetic energy, vᴴMv over the rings' DOFs against all DOFs (the ring named is the one with the
  largest share);
* ``bending``: the shaft line's circular whirl amplitudes deviate from their least-squares rigid
  line a + b·z by more than `BENDING_RESIDUAL` of their norm (an overhung wheel pivoting on a
  flexing stub is bending: its strain energy dominates);
* ``cylindrical`` / ``conical``: the journals of the two outermost bearings whirl in / out of phase.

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

__all__ = ["BENDING_RESIDUAL", "RING_ENERGY_SHARE", "UNDAMPED_LOGDEC", "UndampedModeWarning", "damping_logdec",
           "label_geometry", "label_modes", "undamped_local", "warn_undamped", "whirl_direction"]

BENDING_RESIDUAL = 0.35   # rigid-line fit residual (fraction of shaft amplitude) above which a mode is 'bending'
RING_ENERGY_SHARE = 0.5   # kinetic-energy share of all rings above which a mode is a 'ring' mode
UNDAMPED_LOGDEC = 5e-3    # |δ| and δ_C below this: an undamped local mode


class UndampedModeWarning(UserWarning):
    """Modes that no film damps were left out of a minimum log dec, onset or Hopf report."""


def whirl_direction(vectors: np.ndarray, n_shaft_nodes: int) -> np.ndarray:
    """'forward' where the shaft orbits turn +x → +y, from Σ Im(x·conj(y)) over the nodes."""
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
    (the rigid-line fit a + b z of the shaft amplitudes), and the outermost bearing nodes n1, n2."""
    Z = np.column_stack([np.ones_like(node_z_m), node_z_m - node_z_m.mean()])
    Q, _ = np.linalg.qr(Z)
    bearing_nodes = sorted(b.node for b in design.bearings)
    n1, n2 = (bearing_nodes[0], bearing_nodes[-1]) if len(bearing_nodes) >= 2 else (0, len(node_z_m) - 1)
    return Q, n1, n2


def label_modes(vectors: np.ndarray, whirl: np.ndarray, design: Design, node_z_m: np.ndarray,
                system_vectors: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mode family of each mode (the module docstring's tests) and the ring's bearing name ("" if
    not a ring mode).

    ``vectors`` are full-DOF shapes; ``system_vectors`` and ``M`` the same modes in the system's
    (possibly reduced) coordinates, whose last 2 per ring rows are the ring DOFs.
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


def damping_logdec(eigenvalues: np.ndarray, system_vectors: np.ndarray, M: np.ndarray, C: np.ndarray) -> np.ndarray:
    """δ_C = π Re(uᴴCu) / (ω uᴴMu) of each mode: the log decrement the damping matrix C (films,
    structural damping; ΩG drops out) gives the mode shape u at ω = Im λ, to first order."""
    u = system_vectors
    kinetic = np.maximum(np.real(np.sum(np.conj(u) * (M @ u), axis=0)), 1e-300)
    dissipation = np.real(np.sum(np.conj(u) * (C @ u), axis=0))
    return np.pi * dissipation / (np.abs(eigenvalues.imag) * kinetic)


def undamped_local(logdec: np.ndarray, damping_logdec: np.ndarray) -> np.ndarray:
    """True for the undamped local modes: |δ| and δ_C both below `UNDAMPED_LOGDEC`."""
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
    were left out of, structural damping as the remedy and ``option`` to include them."""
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
