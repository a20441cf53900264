"""Numba kernels of the finite-difference Reynolds film (frbenv.films.fdm builds their inputs).

Equation (both surfaces spinning, squeeze; the same conventions as :mod:`frbenv.films.short`):

    1/R² ∂/∂θ (h³ ∂p/∂θ) + ∂/∂z (h³ ∂p/∂z) = 6 μ ω̄ ∂h/∂θ + 12 μ ∂h/∂t,
    h = c − x cosθ − y sinθ,  ω̄ = Ω_j + Ω_b,  ∂h/∂t = −ẋ cosθ − ẏ sinθ,

on the unwrapped film θ ∈ [0, 2π) (periodic), z along the bearing (lands at z = ±L/2, mid-plane
z = 0). Dropping the θ term gives p = 3μ/h³ (L²/4 − z²) G of VALIDATION.md §1 (G the wedge +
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
  (:func:`_direct_batched`, bit for bit the same field, faster); :func:`fdm_film_force` is the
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
    """:func:`direct_solve` with the m cyclic solves interleaved (the same operations per mode).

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
    """:func:`_gumbel_force_sums` swept row by row (θ outer, contiguous in z): the same sums in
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


@njit(cache=True, nogil=True)
def _film_state(x, y, vx, vy, omega_journal, omega_bearing, clearance, p_supply, feed_angle):
    """(X, Y, ε², ω̄, finite): the position over the clearance, clamped at ε = EPS_MAX as in
    :mod:`frbenv.films.short`, the summed spin, and whether every input is finite."""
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
        As in :func:`frbenv.films.short.short_bearing_force` (SI; journal relative to bearing).
    p_supply : float
        Gauge supply pressure at the feed, Pa (holes or groove of ``grid``).
    feed_angle : float
        Extra rotation of the hole pattern, rad (fixed frame).
    warm : bool
        Start the (P)SOR iteration from ``p`` (previous solution) instead of the direct solve;
        ignored where no iteration is needed (Gümbel or full film without holes: direct solve).
    grid : float64 array
        Packed grid of :func:`frbenv.films.fdm.make_grid`.
    p : float64 array (n_θ, n_z + 1)
        Pressure field, Pa, gauge: input (warm) and output.
    work : float64 array (N_COLS + 4, n_θ); mask : float64 array (n_θ, n_z + 1)
        Scratch (mask: 1.0 at the supply nodes on return).

    Returns
    -------
    fx, fy, torque_journal, torque_bearing, side_leakage, feed_flow, iterations, status
        N, N m, m³/s; ``iterations`` of (P)SOR (0: direct solve only); status OK,
        NOT_CONVERGED or BAD_INPUT. The ε clamp is that of :mod:`frbenv.films.short` (EPS_MAX).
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
    """Force and torques of :func:`fdm_film` only: (fx, fy, torque_journal, torque_bearing, ok).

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
