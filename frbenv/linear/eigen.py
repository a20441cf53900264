"""The damped eigen-solution of M q̈ + C q̇ + K q = 0 shared by every linear analysis: eigenvalues with
ω > 0 sorted by frequency, displacement eigenvectors, log decrements, and the one-BLAS-thread
wrapper the analyses run under. Eigenvalues in rad/s (σ + iω), frequencies in Hz."""
from __future__ import annotations

import functools
import math

import numpy as np

from frbenv.infra.threads import blas_limit
from frbenv.model.units import RAD_S_TO_HZ

__all__ = ["damped_modes", "logdec"]


def _single_blas_thread(fn):
    """Run ``fn`` with one BLAS/LAPACK thread (`frbenv.infra.threads.blas_limit`).

    Threaded BLAS gains nothing on matrices this small (≤ a few hundred rows) and loses badly
    when the cores are busy (measured per baseline FRB point under a load of 7 on 2 cores:
    155 ms with two OpenBLAS threads, 14 ms with one); the limit costs about 50 µs per call, and
    nothing inside a batch, which holds it for the whole batch.
    """
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with blas_limit(1):
            return fn(*args, **kwargs)
    return wrapper


def damped_modes(M: np.ndarray, C: np.ndarray, K: np.ndarray, *, vectors: bool = True,
                 max_frequency_hz: float = math.inf) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues with ω > 0 (sorted by ω) and displacement eigenvectors of M q̈ + C q̇ + K q = 0.

    Parameters
    ----------
    M, C, K : ndarray (n, n)
        Mass, damping (with the gyroscopic ΩG) and stiffness matrices (SI).
    vectors : bool
        Compute the eigenvectors.
    max_frequency_hz : float
        Eigenvalues with ω / 2π above this (Hz) are dropped.

    Returns
    -------
    eigenvalues : ndarray (k,), complex
        σ + iω (1/s, rad/s), ω > 0, ascending.
    vectors : ndarray (n, k) or None
        The displacement part of the state eigenvectors.

    Raises
    ------
    ArithmeticError
        Non-finite eigenvalues (non-finite matrices).
    """
    # The state matrix and its eigen-solve as the compiled points do them (frbenv.linear.lapack: SciPy's
    # LAPACK through their own binding): one computation with them, bit for bit, on any wheels, and
    # without the GIL, so linear points run in parallel on threads (frbenv.linear.batch).
    from frbenv.linear.lapack import eig, state_matrix
    n = M.shape[0]
    lam, V = eig(state_matrix(M, C, K), vectors=vectors)
    lam = lam.astype(complex, copy=False)
    if V is not None:
        V = V.astype(complex, copy=False)
    if not np.all(np.isfinite(lam)):
        raise ArithmeticError("non-finite eigenvalues: the system matrices are not finite")
    keep = (lam.imag > 1e-6 * np.maximum(1.0, np.abs(lam))) & (lam.imag * RAD_S_TO_HZ <= max_frequency_hz)
    order = np.argsort(lam.imag[keep])
    lam = lam[keep][order]
    if V is not None:
        V = V[:n, keep][:, order]
    return lam, V


def logdec(eigenvalues: np.ndarray) -> np.ndarray:
    """δ = −2πσ/ω of eigenvalues σ + iω (ω > 0); negative δ is unstable.

    Parameters
    ----------
    eigenvalues : ndarray, complex

    Returns
    -------
    ndarray

    Examples
    --------
    >>> import numpy as np
    >>> float(logdec(np.array([-10.0 + 1000.0j]))[0]) == 2 * np.pi * 10 / 1000
    True
    """
    return -2.0 * np.pi * eigenvalues.real / eigenvalues.imag


def _normalise(vectors: np.ndarray, n_shaft: int) -> np.ndarray:
    trans = np.concatenate([np.arange(0, n_shaft, 4), np.arange(1, n_shaft, 4)])
    scale = vectors[trans][np.argmax(np.abs(vectors[trans]), axis=0), np.arange(vectors.shape[1])]
    return vectors / np.where(np.abs(scale) > 0, scale, 1.0)
