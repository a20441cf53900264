"""Layout of the finite-difference film's packed arrays: codes, header indices of the packed grid
(`frbenv.films.fdm.make_grid`), rows of the work array, and the axial node spacing.

Shared by the kernels of `frbenv.films.fdm_kernels`, `frbenv.films.fdm_solve_kernels`
and `frbenv.films.fdm_integral_kernels` (see `frbenv.films.fdm_kernels` for the model).
"""
from __future__ import annotations

import math

from numba import njit

# axial layouts
MODE_MIRROR, MODE_LAND, MODE_FULL = 0, 1, 2
# cavitation models
CAV_NONE, CAV_GUMBEL, CAV_REYNOLDS = 0, 1, 2
# feeds
FEED_NONE, FEED_HOLES, FEED_GROOVE = 0, 1, 2
# status codes
OK, NOT_CONVERGED, BAD_INPUT = 0, 1, 2

# header of the packed grid array (float64); offsets of its tables follow the header
(G_NTH, G_NZ, G_MODE, G_CAV, G_PCAV, G_FEED, G_NHOLES, G_HOLE_R, G_GROOVE_W, G_HOLE_ANGLE,
 G_TOL, G_MAXIT, G_OMEGA, G_M, G_OFF_TRIG, G_OFF_V, G_OFF_G, G_OFF_MU, G_HEADER) = range(19)

# rows of the work array (N_COLS + 4, n_θ): column coefficients, then 4 rows of scratch
W_AP, W_AM, W_B, W_S, W_H, W_T1, W_T2, W_T3 = range(8)
N_COLS = 8

_TWO_PI = 2.0 * math.pi


@njit(cache=True, nogil=True)
def n_nodes_z(grid):
    """Number of axial node levels (boundaries included)."""
    return int(grid[G_NZ]) + 1


@njit(cache=True, nogil=True)
def _dz(grid, length):
    mode = int(grid[G_MODE])
    nz = grid[G_NZ]
    if mode == MODE_FULL:
        return length / nz
    if mode == MODE_LAND:
        return 0.5 * (length - grid[G_GROOVE_W]) / nz
    return 0.5 * length / nz
