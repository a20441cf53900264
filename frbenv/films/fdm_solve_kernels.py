"""Solvers of the finite-difference film (numba): the column coefficients of the 5-point scheme,
the separable direct solve (cyclic Thomas per axial mode, also interleaved), the supply nodes of
feed holes, and point / projected SOR with its automatic relaxation factor.

The model and the discretisation: `frbenv.films.fdm_kernels`. All kernels write into
caller-supplied arrays and allocate nothing.
"""
from __future__ import annotations

import math

from numba import njit

from frbenv.films.fdm_layout import (MODE_MIRROR, MODE_LAND, MODE_FULL, FEED_NONE, FEED_GROOVE, G_NTH, G_NZ,
                                     G_MODE, G_FEED, G_NHOLES, G_HOLE_R, G_HOLE_ANGLE, G_M, G_OFF_TRIG,
                                     G_OFF_V, G_OFF_G, G_OFF_MU, W_AP, W_AM, W_B, W_S, W_H, W_T1, W_T2, W_T3,
                                     N_COLS, _TWO_PI)


@njit(cache=True, nogil=True)
def _columns(X, Y, vx, vy, wbar, mu, radius, clearance, dz, grid, work):
    """Per-column coefficients divided by the diagonal: a₊, a₋, b, s; H_i = h_i/c in W_H.

    Also writes the undivided tridiagonal parts for the direct solver into T1 (a₋·D), T2 (a₊·D),
    T3 (H³/Δz²) and returns nothing. The source s carries the 1/c³ scaling of the equation
    written in H = h/c.
    """
    nth = int(grid[G_NTH])
    o = int(grid[G_OFF_TRIG])
    dth = _TWO_PI / nth
    ia = 1.0 / (radius * radius * dth * dth)
    ib = 1.0 / (dz * dz)
    ic = 1.0 / clearance
    vxc = vx * ic
    vyc = vy * ic
    src_w = 6.0 * mu * wbar / (dth * clearance * clearance)
    src_v = 12.0 * mu / (clearance * clearance)
    for i in range(nth):
        ci = grid[o + i]
        si = grid[o + nth + i]
        cp = grid[o + 2 * nth + i]          # cos θ_{i+½}
        sp = grid[o + 3 * nth + i]
        im = i - 1 if i > 0 else nth - 1
        cm = grid[o + 2 * nth + im]         # cos θ_{i−½}
        sm = grid[o + 3 * nth + im]
        h = 1.0 - X * ci - Y * si
        hp = 1.0 - X * cp - Y * sp
        hm = 1.0 - X * cm - Y * sm
        h3 = h * h * h
        ap = hp * hp * hp * ia
        am = hm * hm * hm * ia
        bz = h3 * ib
        d = ap + am + 2.0 * bz
        idg = 1.0 / d
        # 6μω̄ ∂h/∂θ + 12μ ∂h/∂t, divided by c³ (H = h/c)
        s = src_w * (hp - hm) + src_v * (-vxc * ci - vyc * si)
        work[W_AP, i] = ap * idg
        work[W_AM, i] = am * idg
        work[W_B, i] = bz * idg
        work[W_S, i] = s * idg
        work[W_H, i] = h
        work[W_T1, i] = am
        work[W_T2, i] = ap
        work[W_T3, i] = bz


@njit(cache=True, nogil=True)
def _cyclic_solve(work, nth, lam, rhs_row, out, tmp_c, tmp_z):
    """Solve the periodic tridiagonal system a_i q_{i−1} + b_i q_i + c_i q_{i+1} = r_i.

    a = work[T1], c = work[T2], b = −(a + c) − lam·work[T3], r = work[rhs_row]·(undivided):
    rhs is work[W_S]·D (recomputed), i.e. the source. Sherman–Morrison on the Thomas solve
    (Press et al., Numerical Recipes §2.7). ``out`` receives q; tmp_c/tmp_z are scratch (n_θ).
    """
    # corners: A[0, n−1] = a_0 (beta), A[n−1, 0] = c_{n−1} (alpha)
    beta = work[W_T1, 0]
    alpha = work[W_T2, nth - 1]
    b0 = -(work[W_T1, 0] + work[W_T2, 0]) - lam * work[W_T3, 0]
    gamma = -b0
    # forward elimination with the modified diagonal, two right-hand sides (r and u)
    # row 0
    bb = b0 - gamma
    r0 = rhs_row[0]
    inv = 1.0 / bb
    tmp_c[0] = work[W_T2, 0] * inv
    out[0] = r0 * inv
    tmp_z[0] = gamma * inv
    for i in range(1, nth):
        a = work[W_T1, i]
        b = -(work[W_T1, i] + work[W_T2, i]) - lam * work[W_T3, i]
        if i == nth - 1:
            b -= alpha * beta / gamma
            u = alpha
        else:
            u = 0.0
        den = b - a * tmp_c[i - 1]
        inv = 1.0 / den
        tmp_c[i] = work[W_T2, i] * inv
        out[i] = (rhs_row[i] - a * out[i - 1]) * inv
        tmp_z[i] = (u - a * tmp_z[i - 1]) * inv
    for i in range(nth - 2, -1, -1):
        out[i] -= tmp_c[i] * out[i + 1]
        tmp_z[i] -= tmp_c[i] * tmp_z[i + 1]
    fact = (out[0] + beta * out[nth - 1] / gamma) / (1.0 + tmp_z[0] + beta * tmp_z[nth - 1] / gamma)
    for i in range(nth):
        out[i] -= fact * tmp_z[i]


@njit(cache=True, nogil=True)
def _direct_batched(p, p_supply, grid, work):
    """`direct_solve` with the m cyclic solves interleaved (the same operations per mode).

    The Thomas recurrences of one mode are a chain of dependent divisions; running the m modes
    side by side row by row lets them overlap (and vectorise). Needs ``work`` with
    N_COLS + 4 + 4m rows (read as four (n_θ, m) tables: factors, Sherman–Morrison vectors,
    solutions of all modes, and V diag(g)) and n_θ ≥ m; gives bit for bit the field of the one-mode-at-a-time
    loop.
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    m = int(grid[G_M])
    ov = int(grid[G_OFF_V])
    og = int(grid[G_OFF_G])
    omu = int(grid[G_OFF_MU])
    j0 = 0 if mode == MODE_MIRROR else 1
    rhs = work[N_COLS]
    gam = work[N_COLS + 1]
    lamk = work[N_COLS + 2]
    tab = work[N_COLS + 4:N_COLS + 4 + 4 * m].reshape((4, nth, m))
    C = tab[0]
    Z = tab[1]
    Q = tab[2]
    W = tab[3]          # W[k, jj] = V[jj, k] g_k (rows 0..m−1)
    for k in range(m):
        gk = grid[og + k]
        for jj in range(m):
            W[k, jj] = grid[ov + jj * m + k] * gk
    for i in range(nth):
        d = work[W_T1, i] + work[W_T2, i] + 2.0 * work[W_T3, i]
        rhs[i] = work[W_S, i] * d
    for k in range(m):
        lamk[k] = grid[omu + k]
    beta = work[W_T1, 0]
    alpha = work[W_T2, nth - 1]
    a0 = work[W_T1, 0]
    c0 = work[W_T2, 0]
    t0 = work[W_T3, 0]
    r0 = rhs[0]
    for k in range(m):
        b0 = -(a0 + c0) - lamk[k] * t0
        gamma = -b0
        gam[k] = gamma
        inv = 1.0 / (b0 - gamma)
        C[0, k] = c0 * inv
        Q[0, k] = r0 * inv
        Z[0, k] = gamma * inv
    for i in range(1, nth - 1):
        a = work[W_T1, i]
        cc = work[W_T2, i]
        t3 = work[W_T3, i]
        ri = rhs[i]
        s0 = -(a + cc)
        for k in range(m):
            inv = 1.0 / ((s0 - lamk[k] * t3) - a * C[i - 1, k])
            C[i, k] = cc * inv
            Q[i, k] = (ri - a * Q[i - 1, k]) * inv
            Z[i, k] = (0.0 - a * Z[i - 1, k]) * inv
    i = nth - 1
    a = work[W_T1, i]
    cc = work[W_T2, i]
    t3 = work[W_T3, i]
    ri = rhs[i]
    s0 = -(a + cc)
    for k in range(m):
        b = (s0 - lamk[k] * t3) - alpha * beta / gam[k]
        inv = 1.0 / (b - a * C[i - 1, k])
        C[i, k] = cc * inv
        Q[i, k] = (ri - a * Q[i - 1, k]) * inv
        Z[i, k] = (alpha - a * Z[i - 1, k]) * inv
    for i in range(nth - 2, -1, -1):
        for k in range(m):
            tc = C[i, k]
            Q[i, k] -= tc * Q[i + 1, k]
            Z[i, k] -= tc * Z[i + 1, k]
    for k in range(m):
        gamma = gam[k]
        gam[k] = ((Q[0, k] + beta * Q[nth - 1, k] / gamma)
                  / (1.0 + Z[0, k] + beta * Z[nth - 1, k] / gamma))
    for i in range(nth):
        for k in range(m):
            Q[i, k] -= gam[k] * Z[i, k]
    for i in range(nth):
        for j in range(nz + 1):
            p[i, j] = 0.0
        pr = p[i, j0:j0 + m]
        for k in range(m):
            q = Q[i, k]
            wk = W[k]
            for jj in range(m):
                pr[jj] += wk[jj] * q
    if mode == MODE_LAND:
        for j in range(nz + 1):
            f = p_supply * (1.0 - j / nz)
            for i in range(nth):
                p[i, j] += f


@njit(cache=True, nogil=True)
def direct_solve(p, p_supply, dz, grid, work, rhs, q, tmp_c, tmp_z):
    """Exact discrete solution of the linear (uncavitated) problem without feed holes.

    ``_columns`` must have filled ``work``. ``rhs``, ``q``, ``tmp_c``, ``tmp_z`` are n_θ scratch.
    Levels: MIRROR j = 0..n−1 unknown; LAND j = 1..n−1 (j = 0 at p_supply); FULL j = 1..n−1.
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    m = int(grid[G_M])
    ov = int(grid[G_OFF_V])
    og = int(grid[G_OFF_G])
    omu = int(grid[G_OFF_MU])
    j0 = 0 if mode == MODE_MIRROR else 1
    if work.shape[0] >= N_COLS + 4 + 4 * m and nth >= m and nth >= 2:
        _direct_batched(p, p_supply, grid, work)
        return
    for i in range(nth):
        # undivided source: s·D
        d = work[W_T1, i] + work[W_T2, i] + 2.0 * work[W_T3, i]
        rhs[i] = work[W_S, i] * d
        for j in range(nz + 1):
            p[i, j] = 0.0
    for k in range(m):
        lam = grid[omu + k]        # T_z eigenvalue −μ_k (unit spacing); T3 carries H³/Δz²
        _cyclic_solve(work, nth, lam, rhs, q, tmp_c, tmp_z)
        gk = grid[og + k]
        for jj in range(m):
            v = grid[ov + jj * m + k] * gk
            if v != 0.0:
                j = j0 + jj
                for i in range(nth):
                    p[i, j] += v * q[i]
    if mode == MODE_LAND:
        for j in range(nz + 1):
            f = p_supply * (1.0 - j / nz)
            for i in range(nth):
                p[i, j] += f


@njit(cache=True, nogil=True)
def _mark_supply(mask, p_supply, feed_angle, radius, dz, grid, p):
    """Supply nodes of the feed into ``mask`` (1.0 = held at p_supply) and p there = p_supply.

    Returns the number of supply nodes.
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    feed = int(grid[G_FEED])
    for i in range(nth):
        for j in range(nz + 1):
            mask[i, j] = 0.0
    if feed == FEED_NONE:
        return 0
    jmid = nz // 2 if mode == MODE_FULL else 0
    if feed == FEED_GROOVE:
        if mode == MODE_LAND:
            for i in range(nth):
                p[i, 0] = p_supply     # the groove edge is a boundary row, not masked
            return 0
        for i in range(nth):
            mask[i, jmid] = 1.0
            p[i, jmid] = p_supply
        return nth
    nh = int(grid[G_NHOLES])
    rh = grid[G_HOLE_R]
    dth = _TWO_PI / nth
    count = 0
    reach_i = int(rh / (radius * dth)) + 1
    reach_j = int(rh / dz) + 1
    for k in range(nh):
        th = grid[G_HOLE_ANGLE] + feed_angle + _TWO_PI * k / nh
        th = th - _TWO_PI * math.floor(th / _TWO_PI)
        ic = int(math.floor(th / dth + 0.5))
        for di in range(-reach_i, reach_i + 1):
            i = (ic + di) % nth
            dt = (ic + di) * dth - th
            s = radius * dt
            for dj in range(-reach_j, reach_j + 1):
                j = jmid + dj
                if j < 0 or j > nz - 1 or (mode == MODE_FULL and j < 1):
                    continue
                zz = dj * dz
                if (di == 0 and dj == 0) or s * s + zz * zz <= rh * rh:
                    if mask[i, j] == 0.0:
                        count += 1
                    mask[i, j] = 1.0
                    p[i, j] = p_supply
    return count


@njit(cache=True, nogil=True)
def sor(p, mask, p_cav, project, omega, tol, max_iter, grid, work):
    """(Projected) point SOR on p in place. Returns (iterations, converged).

    ``project``: p ≥ p_cav after every update (Cryer's PSOR, Reynolds cavitation).
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    j0 = 0 if mode == MODE_MIRROR else 1
    for it in range(max_iter):
        dmax = 0.0
        pmax = 0.0
        for i in range(nth):
            ip = i + 1 if i < nth - 1 else 0
            im = i - 1 if i > 0 else nth - 1
            ap = work[W_AP, i]
            am = work[W_AM, i]
            b = work[W_B, i]
            s = work[W_S, i]
            for j in range(j0, nz):
                if mask[i, j] != 0.0:
                    continue
                if j == 0:
                    zn = 2.0 * p[i, 1]
                else:
                    zn = p[i, j + 1] + p[i, j - 1]
                old = p[i, j]
                gs = ap * p[ip, j] + am * p[im, j] + b * zn - s
                new = old + omega * (gs - old)
                if project and new < p_cav:
                    new = p_cav
                p[i, j] = new
                d = abs(new - old)
                if d > dmax:
                    dmax = d
                a = abs(new)
                if a > pmax:
                    pmax = a
        if dmax <= tol * pmax or pmax == 0.0:
            return it + 1, True
    return max_iter, False


@njit(cache=True, nogil=True)
def omega_sor_auto(radius, dz, grid):
    """Optimal SOR factor of the constant-coefficient problem: 2/(1 + √(1 − ρ_J²)).

    ρ_J = (2a + 2b cos(π/N))/(2a + 2b), a = 1/(RΔθ)², b = 1/Δz², N the axial intervals between
    the two Dirichlet ends of the (mirrored) domain; the θ direction is periodic (its lowest mode is
    constant).
    """
    nth = int(grid[G_NTH])
    nz = int(grid[G_NZ])
    mode = int(grid[G_MODE])
    dth = _TWO_PI / nth
    a = 1.0 / (radius * dth) ** 2
    b = 1.0 / (dz * dz)
    n = 2 * nz if mode == MODE_MIRROR else nz
    rho = (2.0 * a + 2.0 * b * math.cos(math.pi / n)) / (2.0 * a + 2.0 * b)
    return 2.0 / (1.0 + math.sqrt(1.0 - rho * rho))

