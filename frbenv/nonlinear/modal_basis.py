"""Modal reduction of the free–free FE rotor for the run-up: rigid-body modes, free–free bending
modes of each plane up to a cut-off, optional static correction vectors (q = Φ η, mass-normalised;
DOF order of docs/architecture.md)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frbenv.rotor import DOF_PER_NODE, Rotor

__all__ = ["ModalBasis", "modal_basis"]


@dataclass(frozen=True)
class ModalBasis:
    """Mass-normalised free–free modes of the rotor: q = Φ η, Φᵀ M Φ = I, Φᵀ K Φ = diag(ω²).

    Attributes
    ----------
    phi : ndarray (n_dof, n_modes)
        Φ.
    omega2 : ndarray (n_modes,)
        ω², 1/s² (0 for the four rigid-body modes).
    plane : ndarray (n_modes,)
        "x" or "y".
    n_rigid : int
        Rigid-body modes (four), first.
    """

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
