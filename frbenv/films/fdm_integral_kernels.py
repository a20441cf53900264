"""Integrals of the finite-difference film's pressure field (numba): force, side leakage and feed
flow (Simpson in z), and the sub-cell force sums of the clipped (Gümbel) field that keep the force
C¹ in the state.

The model and the discretisation: `frbenv.films.fdm_kernels`.
"""
from __future__ import annotations

from numba import njit

from frbenv.films.fdm_layout import (MODE_MIRROR, MODE_LAND, MODE_FULL, FEED_NONE, G_NTH, G_NZ, G_MODE,
                                     G_FEED, G_OFF_TRIG, W_S, W_H, W_T1, W_T2, W_T3, _TWO_PI)


@njit(cache=True, nogil=True)
def simpson_weight(j, n):
    """Weight of node j of composite Simpson on n unit intervals (n odd: 3/8 rule on the last 3)."""
    if n % 2 == 0:
        m = n
    else:
        m = n - 3
    w = 0.0
    if j <= m and m > 0:
        if j == 0 or j == m:
            w = 1.0 / 3.0
        elif j % 2 == 1:
            w = 4.0 / 3.0
        else:
            w = 2.0 / 3.0
    if n % 2 == 1 and j >= m:
        k = j - m
        w += 0.375 if (k == 0 or k == 3) else 1.125
    return w


@njit(cache=True, nogil=True)
def _integrate(p, mask, p_supply, X, Y, mu, radius, length, clearance, dz, wbar, grid, work):
    """Force on the journal, side leakage and feed flow of a solved field.

    Force: trapezoid in θ (periodic), Simpson in z. Flows: one-sided second-order ∂p/∂z at the
    lands (and groove edges); the feed flow of holes from the discrete mass balance of their nodes.
    Returns (fx, fy, q_side, q_feed), N and m³/s.
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    o = int(grid[G_OFF_TRIG])
    dth = _TWO_PI / nth
    sx = 0.0
    sy = 0.0
    qs = 0.0
    qf = 0.0
    c3 = clearance * clearance * clearance
    for i in range(nth):
        ci = grid[o + i]
        si = grid[o + nth + i]
        # composite Simpson in z (exact for the parabolic short-bearing profile)
        acc = 0.0
        for j in range(nz + 1):
            acc += simpson_weight(j, nz) * p[i, j]
        sx += acc * ci
        sy += acc * si
        h = work[W_H, i]
        h3 = h * h * h * c3
        # outflow at the ambient end j = nz: −h³/(12μ) ∂p/∂z, one-sided second order
        dpdz = (3.0 * p[i, nz] - 4.0 * p[i, nz - 1] + p[i, nz - 2]) / (2.0 * dz)
        qs -= h3 * dpdz
        if mode == MODE_FULL:
            dpdz0 = (-3.0 * p[i, 0] + 4.0 * p[i, 1] - p[i, 2]) / (2.0 * dz)
            qs += h3 * dpdz0
        elif mode == MODE_LAND:
            dpdz0 = (-3.0 * p[i, 0] + 4.0 * p[i, 1] - p[i, 2]) / (2.0 * dz)
            qf -= h3 * dpdz0
    fac = 1.0 if mode == MODE_FULL else 2.0           # both halves / both lands
    fx = -radius * fac * sx * dth * dz
    fy = -radius * fac * sy * dth * dz
    qs *= fac * radius * dth / (12.0 * mu)
    if mode == MODE_LAND:
        qf *= 2.0 * radius * dth / (12.0 * mu)
    elif int(grid[G_FEED]) != FEED_NONE:
        # supply nodes: injected flow = −(L_h p − S)/(12μ) per unit area (discrete mass balance)
        for i in range(nth):
            ip = i + 1 if i < nth - 1 else 0
            im = i - 1 if i > 0 else nth - 1
            d = work[W_T1, i] + work[W_T2, i] + 2.0 * work[W_T3, i]
            for j in range(0, nz):
                if mask[i, j] == 0.0:
                    continue
                zn = 2.0 * p[i, 1] if j == 0 and mode == MODE_MIRROR else p[i, j + 1] + p[i, j - 1]
                res = (work[W_T2, i] * p[ip, j] + work[W_T1, i] * p[im, j] + work[W_T3, i] * zn
                       - d * p[i, j] - work[W_S, i] * d)
                w = 1.0 if (mode == MODE_FULL or j == 0) else 2.0
                qf -= w * res
        qf *= c3 * radius * dth * dz / (12.0 * mu)
    return fx, fy, qs, qf


@njit(cache=True, nogil=True)
def _gumbel_force_sums(p, p_cav, grid):
    """Σ_j w_j ∫ max(p − p_cav, 0)(cos θ, sin θ) dθ / Δθ of the unclipped field, sub-cell exact.

    On every θ interval the positive part of the linear interpolant of p − p_cav is integrated
    (trapezoid on the wetted part of a cell where p changes sign), so the force is continuously
    differentiable in the nodal pressures: a node crossing p_cav does not kink F(x, y) (the nodal
    trapezoid of the clipped field does, by O(Δθ), which shows in K, C by perturbation).
    The p_cav ∫(cos θ, sin θ) part vanishes on the periodic grid.
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    o = int(grid[G_OFF_TRIG])
    sx = 0.0
    sy = 0.0
    for j in range(nz + 1):
        w = simpson_weight(j, nz)
        if w == 0.0:
            continue
        ax = 0.0
        ay = 0.0
        for i in range(nth):
            ip = i + 1 if i < nth - 1 else 0
            a = p[i, j] - p_cav
            b = p[ip, j] - p_cav
            if a > 0.0 and b > 0.0:
                ax += 0.5 * (a * grid[o + i] + b * grid[o + ip])
                ay += 0.5 * (a * grid[o + nth + i] + b * grid[o + nth + ip])
            elif a > 0.0:
                f = 0.5 * a * a / (a - b)
                ax += f * grid[o + i]
                ay += f * grid[o + nth + i]
            elif b > 0.0:
                f = 0.5 * b * b / (b - a)
                ax += f * grid[o + ip]
                ay += f * grid[o + nth + ip]
        sx += w * ax
        sy += w * ay
    return sx, sy


@njit(cache=True, nogil=True)
def _gumbel_force_sums_rows(p, p_cav, grid, ax, ay):
    """`_gumbel_force_sums` swept row by row (θ outer, contiguous in z): the same sums in
    the same order, bit for bit; ``ax``, ``ay`` scratch of n_z + 1."""
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    o = int(grid[G_OFF_TRIG])
    for j in range(nz + 1):
        ax[j] = 0.0
        ay[j] = 0.0
    for i in range(nth):
        ip = i + 1 if i < nth - 1 else 0
        ci = grid[o + i]
        si = grid[o + nth + i]
        cp = grid[o + ip]
        sp = grid[o + nth + ip]
        pa = p[i]
        pb = p[ip]
        for j in range(nz + 1):
            a = pa[j] - p_cav
            b = pb[j] - p_cav
            if a > 0.0 and b > 0.0:
                ax[j] += 0.5 * (a * ci + b * cp)
                ay[j] += 0.5 * (a * si + b * sp)
            elif a > 0.0:
                f = 0.5 * a * a / (a - b)
                ax[j] += f * ci
                ay[j] += f * si
            elif b > 0.0:
                f = 0.5 * b * b / (b - a)
                ax[j] += f * cp
                ay[j] += f * sp
    sx = 0.0
    sy = 0.0
    for j in range(nz + 1):
        w = simpson_weight(j, nz)
        if w == 0.0:
            continue
        sx += w * ax[j]
        sy += w * ay[j]
    return sx, sy

