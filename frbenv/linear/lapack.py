"""The one first-order eigenproblem of the linear screen, as the compiled points solve it: the state
matrix from a Cholesky factor of M (LAPACK ``dpotrf``/``dpotrs``, upper, on a column-major copy) and
its eigen-solve (``dgeev``, the work size from a workspace query), both SciPy's LAPACK through the
compiled points' binding (`frbenv.linear.point_kernel`), called from Python without the GIL.

`frbenv.linear.modes.damped_modes` (the Python path) and the compiled points are thus one
computation, bit for bit, on any wheels (tests/frbenv/test_point_kernel.py). Through NumPy and SciPy's
own Python functions they are not on Python 3.13's: NumPy 2.5 bundles another OpenBLAS release than
SciPy 1.18, whose ``dgeev`` rounds differently (``numpy.linalg.eig``), and SciPy 1.18's
``cho_factor`` factors through a new batched backend in another order of operations.
"""
from __future__ import annotations

import numpy as np

from frbenv.linear.point_kernel import _geev, _state_matrix

__all__ = ["eig", "state_matrix"]


def state_matrix(M: np.ndarray, C: np.ndarray, K: np.ndarray) -> np.ndarray:
    """The first-order matrix A = [[0, I], [−M⁻¹K, −M⁻¹C]] of M q̈ + C q̇ + K q = 0 (1/s², 1/s blocks).
    ``ArithmeticError`` if it is not finite, ``numpy.linalg.LinAlgError`` if M is not positive definite."""
    M, C, K = (np.ascontiguousarray(x, dtype=np.float64) for x in (M, C, K))
    n = M.shape[0]
    a_t = np.empty((2 * n, 2 * n))
    if not _state_matrix(M, C, K, a_t):
        if all(np.all(np.isfinite(x)) for x in (M, C, K)) and not _positive_definite(M):
            raise np.linalg.LinAlgError("the mass matrix is not positive definite (LAPACK dpotrf)")
        raise ArithmeticError("non-finite eigenvalues: the system matrices are not finite")
    return a_t.T


def _positive_definite(M: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        return False
    return True


def eig(a: np.ndarray, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues (complex; 1/s for a state matrix in 1/s) and, with ``vectors``, the right eigenvectors
    (complex columns of unit 2-norm, a complex pair's as ``numpy.linalg.eig`` gives them) of the real
    square matrix ``a``. ``numpy.linalg.LinAlgError`` if ``dgeev`` does not converge."""
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"eig: a must be a square matrix, got shape {a.shape}")
    m = a.shape[0]
    a_t = np.ascontiguousarray(a.T)             # column-major, as LAPACK reads it (destroyed)
    wr, wi = np.empty(m), np.empty(m)
    vr_t = np.empty((m, m)) if vectors else np.empty((1, 1))
    info = _geev(a_t, m, bool(vectors), wr, wi, vr_t)
    if info != 0:
        raise np.linalg.LinAlgError(f"dgeev did not converge (info = {info})")
    lam = wr + 1j * wi
    if not vectors:
        return lam, None
    vr = vr_t.T                                 # vr[:, j] = column j
    V = vr.astype(complex)
    j = 0
    while j < m:                                # a complex pair: columns j, j + 1 hold Re and Im
        if wi[j] != 0.0 and j + 1 < m:
            V[:, j] = vr[:, j] + 1j * vr[:, j + 1]
            V[:, j + 1] = vr[:, j] - 1j * vr[:, j + 1]
            j += 2
        else:
            j += 1
    return lam, V
