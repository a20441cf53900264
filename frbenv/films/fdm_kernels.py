"""Numba kernels of the finite-difference Reynolds film (frbenv.films.fdm builds their inputs): the
film calls `fdm_film` and `fdm_film_force`; the solvers are in
`frbenv.films.fdm_solve_kernels`, the integrals in `frbenv.films.fdm_integral_kernels`, the
layout of the packed arrays in `frbenv.films.fdm_layout` (re-exported here).

Equation (both surfaces spinning, squeeze; the same conventions as `frbenv.films.short`):

    1/R² ∂/∂θ (h³ ∂p/∂θ) + ∂/∂z (h³ ∂p/∂z) = 6 μ ω̄ ∂h/∂θ + 12 μ ∂h/∂t,
    h = c − x cosθ − y sinθ,  ω̄ = Ω_j + Ω_b,  ∂h/∂t = −ẋ cosθ − ẏ sinθ,

on the unwrapped film θ ∈ [0, 2π) (periodic), z along the bearing (lands at z = ±L/2, mid-plane
z = 0). Dropping the θ term gives p = 3μ/h³ (L²/4 − z²) G of docs/validation.md §1 (G the wedge +
squeeze term), the short-bearing limit.

Discretisation: nodes θ_i = iΔθ (Δθ = 2π/n_θ), z_j uniform; the conservative 5-point scheme

    [h³_{i+½}(p_{i+1,j} − p_ij) − h³_{i−½}(p_ij − p_{i−1,j})]/(R²Δθ²)
        + h_i³ (p_{i,j+1} − 2p_ij + p_{i,j−1})/Δz² = 6μω̄ (h_{i+½} − h_{i−½})/Δθ + 12μ ∂h_i/∂t,

h at the half nodes from the exact film shape (second order in Δθ and Δz). Axial layouts
(``MODE_*``): one half of the film with the mirror condition at the mid-plane (default: the film,
its feed and its loading are symmetric in z), one land between a circumferential groove at the
mid-plane (groove edge at p_supply) and the ambient end, or the full length. Feed holes: nodes
inside each hole's footprint (and always the node nearest its centre) are held at p_supply.

Solvers:

* separable direct solve (no holes): h depends on θ only, so the z part of the operator is
  h_i³ T_z with one small matrix T_z = V diag(−μ_k) V⁻¹ (computed once, in Python); in its
  eigenvectors the 2-D system splits into one periodic tridiagonal system in θ per axial mode
  (Sherman–Morrison cyclic Thomas): the exact discrete solution in O(n_θ n_z²) operations.
  Given a work array with 4m more rows, the m solves run interleaved row by row
  (``fdm_solve_kernels._direct_batched``, bit for bit the same field, faster); `fdm_film_force` is the
  run-up's call (force and torques only).
* point SOR (linear) and projected SOR (Cryer 1971: p ← max(p_cav, p + ω(p_GS − p)), the
  Reynolds / Swift–Stieber condition p ≥ p_cav with ∂p/∂n = 0 at the film rupture emerging in the
  limit), swept in θ-major order, stopped when the largest update ≤ tol × the largest |p|.

Cavitation (``CAV_*``): none (full Sommerfeld, negative pressures kept), Gümbel (the linear
solution, then p = max(p, p_cav): half-Sommerfeld, the π-film of the short-bearing kernel; its
force integrates the positive part of the piecewise-linear field sub-cell, so that F is C¹ in the
state and K, C by perturbation carry no grid kinks) and
Reynolds (PSOR; cold start from the clipped direct solution, warm start from the caller's field).

All kernels write into caller-supplied arrays and allocate nothing.
"""
from __future__ import annotations

import math

from numba import njit

from frbenv.films.short import EPS_MAX
from frbenv.films.fdm_integral_kernels import _gumbel_force_sums, _gumbel_force_sums_rows, _integrate
# the layout of the packed arrays, re-exported (callers read rk.G_NTH, rk.N_COLS, ... from here)
from frbenv.films.fdm_layout import (  # noqa: F401
    _TWO_PI, BAD_INPUT, CAV_GUMBEL, CAV_NONE, CAV_REYNOLDS, FEED_GROOVE, FEED_HOLES, FEED_NONE, G_CAV, G_FEED,
    G_GROOVE_W, G_HEADER, G_HOLE_ANGLE, G_HOLE_R, G_M, G_MAXIT, G_MODE, G_NHOLES, G_NTH, G_NZ, G_OFF_G, G_OFF_MU,
    G_OFF_TRIG, G_OFF_V, G_OMEGA, G_PCAV, G_TOL, MODE_FULL, MODE_LAND, MODE_MIRROR, N_COLS, NOT_CONVERGED, OK,
    W_AM, W_AP, W_B, W_H, W_S, W_T1, W_T2, W_T3, _dz, n_nodes_z)
from frbenv.films.fdm_solve_kernels import _columns, _mark_supply, direct_solve, omega_sor_auto, sor


@njit(cache=True, nogil=True)
def _film_state(x, y, vx, vy, omega_journal, omega_bearing, clearance, p_supply, feed_angle):
    """(X, Y, ε², ω̄, finite): the position over the clearance, clamped at ε = EPS_MAX as in
    `frbenv.films.short`, the summed spin, and whether every input is finite."""
    ic = 1.0 / clearance
    X = x * ic
    Y = y * ic
    rho = X * X + Y * Y
    if rho > EPS_MAX * EPS_MAX:
        f = EPS_MAX / math.sqrt(rho)
        X *= f
        Y *= f
        rho = EPS_MAX * EPS_MAX
    wbar = omega_journal + omega_bearing
    ok = (math.isfinite(X) and math.isfinite(Y) and math.isfinite(vx) and math.isfinite(vy)
          and math.isfinite(wbar) and math.isfinite(p_supply) and math.isfinite(feed_angle))
    return X, Y, rho, wbar, ok


@njit(cache=True, nogil=True)
def fdm_film(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance,
             p_supply, feed_angle, warm, grid, p, work, mask):
    """Finite-difference Reynolds film: force, torques, flows (see module docstring).

    Parameters
    ----------
    x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance : float
        As in `frbenv.films.short.short_bearing_force` (SI; journal relative to bearing).
    p_supply : float
        Gauge supply pressure at the feed, Pa (holes or groove of ``grid``).
    feed_angle : float
        Extra rotation of the hole pattern, rad (fixed frame).
    warm : bool
        Start the (P)SOR iteration from ``p`` (previous solution) instead of the direct solve;
        ignored where no iteration is needed (Gümbel or full film without holes: direct solve).
    grid : float64 array
        Packed grid of `frbenv.films.fdm.make_grid`.
    p : float64 array (n_θ, n_z + 1)
        Pressure field, Pa, gauge: input (warm) and output.
    work : float64 array (N_COLS + 4, n_θ); mask : float64 array (n_θ, n_z + 1)
        Scratch (mask: 1.0 at the supply nodes on return).

    Returns
    -------
    fx, fy, torque_journal, torque_bearing, side_leakage, feed_flow, iterations, status
        N, N m, m³/s; ``iterations`` of (P)SOR (0: direct solve only); status OK,
        NOT_CONVERGED or BAD_INPUT. The ε clamp is that of `frbenv.films.short` (EPS_MAX).
    """
    X, Y, rho, wbar, ok = _film_state(x, y, vx, vy, omega_journal, omega_bearing, clearance, p_supply, feed_angle)
    if not ok:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, BAD_INPUT
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    cav = int(grid[G_CAV])
    p_cav = grid[G_PCAV]
    feed = int(grid[G_FEED])
    dz = _dz(grid, length)
    _columns(X, Y, vx, vy, wbar, mu, radius, clearance, dz, grid, work)
    holes = feed == FEED_HOLES
    full_groove = feed == FEED_GROOVE and mode == MODE_FULL
    iters = 0
    status = OK
    iterative = holes or full_groove or cav == CAV_REYNOLDS
    if not (warm and iterative):
        # exact solution without holes (with the groove in MODE_LAND): the answer of the linear
        # models without holes (a warm start is not needed there), the cold start of the
        # iterations otherwise
        direct_solve(p, p_supply, dz, grid, work, work[N_COLS], work[N_COLS + 1],
                     work[N_COLS + 2], work[N_COLS + 3])
    # boundary values: ambient ends, supply nodes
    for i in range(nth):
        p[i, nz] = 0.0
        if mode == MODE_FULL:
            p[i, 0] = 0.0
    _mark_supply(mask, p_supply, feed_angle, radius, dz, grid, p)
    if iterative:
        omega = grid[G_OMEGA]
        if omega <= 0.0:
            omega = omega_sor_auto(radius, dz, grid)
        project = cav == CAV_REYNOLDS
        if project:
            for i in range(nth):
                for j in range(nz + 1):
                    if p[i, j] < p_cav:
                        p[i, j] = p_cav
        iters, conv = sor(p, mask, p_cav, project, omega, grid[G_TOL], int(grid[G_MAXIT]),
                          grid, work)
        if not conv:
            status = NOT_CONVERGED
    if cav == CAV_GUMBEL:
        gsx, gsy = _gumbel_force_sums(p, p_cav, grid)
        for i in range(nth):
            for j in range(nz + 1):
                if p[i, j] < p_cav:
                    p[i, j] = p_cav
    fx, fy, qs, qf = _integrate(p, mask, p_supply, X, Y, mu, radius, length, clearance, dz, wbar,
                                grid, work)
    if cav == CAV_GUMBEL:
        # the force of the clipped field, integrated sub-cell (see _gumbel_force_sums)
        fac = 1.0 if mode == MODE_FULL else 2.0
        fx = -radius * fac * gsx * (_TWO_PI / nth) * dz
        fy = -radius * fac * gsy * (_TWO_PI / nth) * dz
    # torques (films.film_torques): Couette of the full film over the wetted length, and the
    # pressure term −½ (r × F)_z on each surface (∫∫ h ∂p/∂θ = (r × F)_z / R)
    lw = length - grid[G_GROOVE_W] if feed == FEED_GROOVE and mode == MODE_LAND else length
    tc = (2.0 * math.pi * mu * radius ** 3 * lw * (omega_journal - omega_bearing)
          / (clearance * math.sqrt(1.0 - rho)))
    half_rxf = 0.5 * clearance * (X * fy - Y * fx)
    return fx, fy, -tc - half_rxf, tc - half_rxf, qs, qf, iters, status


@njit(cache=True, nogil=True)
def fdm_film_force(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance,
                   p_supply, feed_angle, warm, grid, p, work, mask):
    """Force and torques of `fdm_film` only: (fx, fy, torque_journal, torque_bearing, ok).

    The same numbers as fdm_film's; with Gümbel cavitation and no iteration (no holes, no groove
    of a full-length film) the flows are not integrated and ``p`` keeps the unclipped direct
    solution (``mask`` is not written): what a run-up needs per film call. Other cases call
    fdm_film.
    """
    feed = int(grid[G_FEED])
    mode = int(grid[G_MODE])
    if (int(grid[G_CAV]) != CAV_GUMBEL or feed == FEED_HOLES
            or (feed == FEED_GROOVE and mode == MODE_FULL)):
        out = fdm_film(x, y, vx, vy, omega_journal, omega_bearing, mu, radius, length, clearance,
                       p_supply, feed_angle, warm, grid, p, work, mask)
        return out[0], out[1], out[2], out[3], out[7] == OK
    X, Y, rho, wbar, ok = _film_state(x, y, vx, vy, omega_journal, omega_bearing, clearance, p_supply, feed_angle)
    if not ok:
        return 0.0, 0.0, 0.0, 0.0, False
    nth = int(grid[G_NTH])
    dz = _dz(grid, length)
    _columns(X, Y, vx, vy, wbar, mu, radius, clearance, dz, grid, work)
    # the boundary rows of fdm_film are already those of direct_solve here (ambient ends 0, the
    # groove edge of MODE_LAND at p_supply), and feed NONE / groove marks no node
    direct_solve(p, p_supply, dz, grid, work, work[N_COLS], work[N_COLS + 1],
                 work[N_COLS + 2], work[N_COLS + 3])
    if nth >= int(grid[G_NZ]) + 1:
        gsx, gsy = _gumbel_force_sums_rows(p, grid[G_PCAV], grid, work[N_COLS + 1],
                                           work[N_COLS + 2])
    else:
        gsx, gsy = _gumbel_force_sums(p, grid[G_PCAV], grid)
    fac = 1.0 if mode == MODE_FULL else 2.0
    fx = -radius * fac * gsx * (_TWO_PI / nth) * dz
    fy = -radius * fac * gsy * (_TWO_PI / nth) * dz
    lw = length - grid[G_GROOVE_W] if feed == FEED_GROOVE and mode == MODE_LAND else length
    tc = (2.0 * math.pi * mu * radius ** 3 * lw * (omega_journal - omega_bearing)
          / (clearance * math.sqrt(1.0 - rho)))
    half_rxf = 0.5 * clearance * (X * fy - Y * fx)
    return fx, fy, -tc - half_rxf, tc - half_rxf, True
