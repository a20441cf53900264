"""Numba kernels of the nonlinear run-up: right-hand side, IMEX Runge–Kutta stepper, loop.

State vector (n = 2 n_m + 5 n_r), modal coordinates of the free–free rotor:

    y = [η (n_m), η̇ (n_m), ring 0 (x, y, ẋ, ẏ), ring 1 (...), ..., Ω_r,0, Ω_r,1, ...]

Equations (VALIDATION.md §6, frbenv.rotor):

    η̈ + (C_m + Ω G_m) η̇ + (Λ + Ω̇ G_m) η = Φᵀ (f_grav + f_unb + f_lin + Σ F_inner)
    m_r r̈ = F_outer(r, ṙ; Ω_r) − F_inner(j − r, j̇ − ṙ; Ω, Ω_r) − m_r g ŷ      (each ring)
    I_r Ω̇_r = T_bearing,inner + T_journal,outer                                (each ring)

Additive split f = f_E + f_I (Kennedy & Carpenter 2003): f_I holds the ring translations (both
films, 4 unknowns per ring: solved by Newton on the 2 ring positions with the analytic film
Jacobians of :func:`frbenv.films.short.short_bearing_force_jacobian`; rings with fdm films: the FDM
force of :func:`frbenv.films.fdm_kernels.fdm_film_force` (fdm_film's force and torques, computed
without the flows) and its Jacobian by forward differences,
:func:`ring_newton_fdm`) and, optionally, the diagonal modal
part (η̇ and −Λη − c η̇: a closed-form 2×2 per mode); everything else is explicit. Stage values of
the implicit rows give f_I = (z − a)/(hγ) exactly (no amplification of the Newton residual by the
stiff ring films).

Kernels allocate nothing but a few small locals; the caller passes all work arrays.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from frbenv.films.short import EPS_MAX, short_bearing_force, short_bearing_force_jacobian
from frbenv.films.fdm_kernels import fdm_film_force

# status codes of advance()
OK, CONTACT, DIVERGED, NEWTON_FAILED, MAX_STEPS = 0, 1, 2, 3, 4

# layout of the integer/float "model" parameter arrays
# ipar: [n_m, n_r, n_u, n_l, implicit_modes, fixed_ratio_flag, G_cross_plane_only, damped]
# fpar: [gravity]
# bpar[k]: [mu_i, R_i, L_i, c_i, mu_o, R_o, L_o, c_o, m_r, I_r, fixed ring speed ratio]
NB = 11
# lpar[k]: [kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy]
# upar[k]: [U (kg m, scaled), phase (rad)]
# integrator state st: [t, h, err_prev, n_acc, n_rej, n_newton, n_fail, max_facmax_flag]
NST = 8
# info on stop: [t, bearing, film, eccentricity, speed]
NINFO = 6
# finite-difference films (film_model "fdm", frbenv.films.fdm_kernels.fdm_film), per ring k:
# frpar[k]: [is_fdm, p_supply inner (before the centrifugal head), p_supply outer, centrifugal flag,
#            oil density, R_o² − R_i², feed angle inner, feed angle outer, field valid flag,
#            Newton matrix mode (JAC_*), film solves so far, Newton tolerance factor]
NF = 12
# fgrid[2k + film]: packed grid of the film (inner 0, outer 1); fp[2k + film]: its pressure field
# (warm start of SOR); fwork (N_COLS + 4 + 4m rows: the interleaved direct solve), fmask: scratch
# of fdm_film; fjac[k]: [inner (10), outer (10),
# [contraction-rate estimate, ...]] (force + Jacobian in the layout of short_bearing_force_jacobian)
# Newton matrix of the fdm ring solve: short-bearing Jacobian at every iterate (quasi-Newton), finite
# differences of the FDM force at the predictor of every stage, once per step (first stage), or kept
# over steps until the Newton contraction slows (see ring_newton_fdm)
JAC_SHORT, JAC_FD_STAGE, JAC_FD_STEP, JAC_FD_REUSE = 0, 1, 2, 3


# ---------------------------------------------------------------------------------------------
# speed profile: piecewise linear Ω(t), exact angle φ(t) = ∫Ω dt
@njit(cache=True)
def speed_at(t, tp, wp, php):
    """Ω (rad/s), Ω̇ (rad/s²) and φ (rad) at time t of a piecewise-linear profile.

    ``php`` holds φ at the knots ``tp``; outside [tp[0], tp[-1]] the end speeds are held.
    """
    n = tp.shape[0]
    if n == 1 or t < tp[0]:
        return wp[0], 0.0, php[0] + wp[0] * (t - tp[0])
    if t > tp[n - 1]:
        return wp[n - 1], 0.0, php[n - 1] + wp[n - 1] * (t - tp[n - 1])
    lo = 0
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if tp[mid] <= t:
            lo = mid
        else:
            hi = mid
    dt = t - tp[lo]
    slope = (wp[lo + 1] - wp[lo]) / (tp[lo + 1] - tp[lo])
    return wp[lo] + slope * dt, slope, php[lo] + wp[lo] * dt + 0.5 * slope * dt * dt


@njit(cache=True)
def _dot(a, b, n):
    s = 0.0
    for i in range(n):
        s += a[i] * b[i]
    return s


@njit(cache=True)
def film_pair(xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp):
    """Inner-film force on the journal and outer-film force on the ring, N; and their ε."""
    fix, fiy = short_bearing_force(xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr,
                                   bp[0], bp[1], bp[2], bp[3])
    fox, foy = short_bearing_force(xr, yr, vxr, vyr, omr, 0.0, bp[4], bp[5], bp[6], bp[7])
    return fix, fiy, fox, foy


@njit(cache=True)
def fdm_one(k, film, x, y, vx, vy, om, omr, bp, fgrid, frpar, fp, fwork, fmask):
    """One FDM film of ring k: (fx, fy, torque on the ring, ok).

    film 0 (inner): (x, y) = journal − ring, surfaces Ω (journal) and Ω_r (ring), supply lowered by
    the centrifugal head ½ρΩ_r²(R_o² − R_i²) when frpar[k, 3] is set; returns the torque on its
    bearing surface (the ring). film 1 (outer): (x, y) = ring, surfaces Ω_r and 0 (housing);
    returns the torque on its journal surface (the ring).
    """
    warm = frpar[k, 8] != 0.0
    i = 2 * k + film
    frpar[k, 10] += 1.0
    if film == 0:
        ps = frpar[k, 1]
        if frpar[k, 3] != 0.0:
            ps = max(0.0, ps - 0.5 * frpar[k, 4] * omr * omr * frpar[k, 5])
        out = fdm_film_force(x, y, vx, vy, om, omr, bp[0], bp[1], bp[2], bp[3], ps, frpar[k, 6],
                             warm, fgrid[i], fp[i], fwork, fmask)
        return out[0], out[1], out[3], out[4]
    out = fdm_film_force(x, y, vx, vy, omr, 0.0, bp[4], bp[5], bp[6], bp[7], frpar[k, 2],
                         frpar[k, 7], warm, fgrid[i], fp[i], fwork, fmask)
    return out[0], out[1], out[2], out[4]


@njit(cache=True)
def fdm_pair(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fgrid, frpar, fp, fwork, fmask):
    """Both FDM films of ring k: F_inner on the journal, F_outer on the ring, torque on the ring, ok."""
    fix, fiy, ti, oki = fdm_one(k, 0, xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr, bp, fgrid,
                                frpar, fp, fwork, fmask)
    fox, foy, to, oko = fdm_one(k, 1, xr, yr, vxr, vyr, om, omr, bp, fgrid, frpar, fp, fwork,
                                fmask)
    frpar[k, 8] = 1.0          # the fields now hold a solution: warm starts from here on
    return fix, fiy, fox, foy, ti + to, oki and oko


@njit(cache=True)
def fdm_jacobian(k, film, x, y, vx, vy, f0x, f0y, om, omr, bp, fgrid, frpar, fp, fwork, fmask,
                 out):
    """∂F/∂(x, y, ẋ, ẏ) of one FDM film by forward differences about (x, y, ẋ, ẏ) whose force is
    (f0x, f0y); ``out`` (10) in the layout of short_bearing_force_jacobian. Returns ok.

    Steps 1e-6 c and 1e-6 c max(ω̄, 1 rad/s) (forward-difference error ~1e-6 relative; the
    force of the Gümbel films is C¹ in the state).
    """
    c = bp[3] if film == 0 else bp[7]
    wbar = om + omr if film == 0 else omr
    hp = 1e-6 * c
    hv = hp * max(abs(wbar), 1.0)
    out[0] = f0x
    out[1] = f0y
    ok = True
    for j in range(4):
        dx = hp if j == 0 else 0.0
        dy = hp if j == 1 else 0.0
        dvx = hv if j == 2 else 0.0
        dvy = hv if j == 3 else 0.0
        fx, fy, _, okj = fdm_one(k, film, x + dx, y + dy, vx + dvx, vy + dvy, om, omr, bp, fgrid,
                                 frpar, fp, fwork, fmask)
        ok = ok and okj
        step = hp if j < 2 else hv
        col = j if j < 2 else j - 2
        base = 2 if j < 2 else 6
        out[base + col] = (fx - f0x) / step
        out[base + 2 + col] = (fy - f0y) / step
    return ok


@njit(cache=True)
def ring_torque(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp):
    """Film torque on the ring, N m: inner film's bearing torque + outer film's journal torque.

    The same formula as :func:`frbenv.films.short.film_torques` (Couette of the full film and the
    pressure term −½ (r × F)_z, ε clamped at EPS_MAX), evaluated with forces already known.
    """
    # inner film: journal = shaft, bearing = ring: T_b = +T_c − ½ (r × F)_z
    ci = bp[3]
    X = (xj - xr) / ci
    Y = (yj - yr) / ci
    rho = X * X + Y * Y
    if rho > EPS_MAX * EPS_MAX:
        f = EPS_MAX / math.sqrt(rho)
        X *= f
        Y *= f
        rho = EPS_MAX * EPS_MAX
    tci = 2.0 * math.pi * bp[0] * bp[1] ** 3 * bp[2] * (om - omr) / (ci * math.sqrt(1.0 - rho))
    t = tci - 0.5 * ci * (X * fiy - Y * fix)
    # outer film: journal = ring, bearing = housing: T_j = −T_c − ½ (r × F)_z
    co = bp[7]
    X = xr / co
    Y = yr / co
    rho = X * X + Y * Y
    if rho > EPS_MAX * EPS_MAX:
        f = EPS_MAX / math.sqrt(rho)
        X *= f
        Y *= f
        rho = EPS_MAX * EPS_MAX
    tco = 2.0 * math.pi * bp[4] * bp[5] ** 3 * bp[6] * omr / (co * math.sqrt(1.0 - rho))
    t += -tco - 0.5 * co * (X * foy - Y * fox)
    return t


@njit(cache=True)
def derivs(t, z, fE, fI, ipar, fpar, lam, cdiag, coff, gm, fg, phib, bpar, phil, lpar,
           phiu, upar, tp, wp, php, fgrid, frpar, fp, fwork, fmask, fjac, fm, have, fcache):
    """f_E and f_I at state z (time t). Writes fE, fI (length n); fm is a work array (n_m).

    ``have[k]`` = 1 uses the film forces ``fcache[k] = (F_inner, F_outer)`` of ring k instead of
    evaluating them (the Newton solve of the stage has them; fdm rings: and the ring torque in
    ``fcache[k, 4]``). Rings with ``frpar[k, 0]`` set take their films from the FDM solver (a
    failed solve gives NaN forces: the step is rejected).
    """
    nm = ipar[0]
    nr = ipar[1]
    nu = ipar[2]
    nl = ipar[3]
    imp = ipar[4]
    fixed = ipar[5]
    grav = fpar[0]
    om, dom, phi = speed_at(t, tp, wp, php)
    o_r = 2 * nm
    o_s = 2 * nm + 4 * nr
    for i in range(nm):
        fm[i] = fg[i]
    for k in range(nr):
        bp = bpar[k]
        px = phib[k, 0]
        py = phib[k, 1]
        xj = 0.0
        yj = 0.0
        vxj = 0.0
        vyj = 0.0
        for i in range(nm):
            xj += px[i] * z[i]
            yj += py[i] * z[i]
            vxj += px[i] * z[nm + i]
            vyj += py[i] * z[nm + i]
        j = o_r + 4 * k
        xr = z[j]
        yr = z[j + 1]
        vxr = z[j + 2]
        vyr = z[j + 3]
        omr = bp[10] * om if fixed else z[o_s + k]
        fdm = frpar[k, 0] != 0.0
        tq = 0.0
        if have[k]:
            fix = fcache[k, 0]
            fiy = fcache[k, 1]
            fox = fcache[k, 2]
            foy = fcache[k, 3]
            tq = fcache[k, 4]
        elif fdm:
            fix, fiy, fox, foy, tq, ok = fdm_pair(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr,
                                                  bp, fgrid, frpar, fp, fwork, fmask)
            if not ok:
                fix = math.nan
                fox = math.nan
        else:
            fix, fiy, fox, foy = film_pair(xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp)
        for i in range(nm):
            fm[i] += px[i] * fix + py[i] * fiy
        mr = bp[8]
        fE[j] = 0.0
        fE[j + 1] = 0.0
        fE[j + 2] = 0.0
        fE[j + 3] = 0.0
        fI[j] = vxr
        fI[j + 1] = vyr
        fI[j + 2] = (fox - fix) / mr
        fI[j + 3] = (foy - fiy) / mr - grav
        fI[o_s + k] = 0.0
        if fixed:
            fE[o_s + k] = 0.0
        elif fdm:
            fE[o_s + k] = tq / bp[9]
        else:
            fE[o_s + k] = ring_torque(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp) / bp[9]
    for k in range(nl):
        px = phil[k, 0]
        py = phil[k, 1]
        xj = _dot(px, z, nm)
        yj = _dot(py, z, nm)
        vxj = 0.0
        vyj = 0.0
        for i in range(nm):
            vxj += px[i] * z[nm + i]
            vyj += py[i] * z[nm + i]
        lp = lpar[k]
        fx = -(lp[0] * xj + lp[1] * yj + lp[4] * vxj + lp[5] * vyj)
        fy = -(lp[2] * xj + lp[3] * yj + lp[6] * vxj + lp[7] * vyj)
        for i in range(nm):
            fm[i] += px[i] * fx + py[i] * fy
    # unbalance, VALIDATION.md §6: F = U (φ̇² cos + φ̈ sin, φ̇² sin − φ̈ cos)(φ + φ0)
    w2 = om * om
    for k in range(nu):
        a = phi + upar[k, 1]
        ca = math.cos(a)
        sa = math.sin(a)
        u = upar[k, 0]
        fx = u * (w2 * ca + dom * sa)
        fy = u * (w2 * sa - dom * ca)
        px = phiu[k, 0]
        py = phiu[k, 1]
        for i in range(nm):
            fm[i] += px[i] * fx + py[i] * fy
    # modal rows: η̈ = fm − Ω G η̇ − Ω̇ G η − C_off η̇ (− Λ η − c η̇). Modes alternate between the
    # x–z and y–z planes and G couples only across planes (ipar[6] = 1): half the products.
    stride = 2 if ipar[6] else 1
    damped = ipar[7]
    for i in range(nm):
        s = fm[i]
        m0 = (1 - i % 2) if stride == 2 else 0
        for m in range(m0, nm, stride):
            g = gm[i, m]
            s -= om * g * z[nm + m] + dom * g * z[m]
        if damped:
            for m in range(nm):
                s -= coff[i, m] * z[nm + m]
        diag = -lam[i] * z[i] - cdiag[i] * z[nm + i]
        if imp:
            fE[i] = 0.0
            fI[i] = z[nm + i]
            fE[nm + i] = s
            fI[nm + i] = diag
        else:
            fE[i] = z[nm + i]
            fI[i] = 0.0
            fE[nm + i] = s + diag
            fI[nm + i] = 0.0


@njit(cache=True)
def rhs(t, y, dy, ipar, fpar, lam, cdiag, coff, gm, fg, phib, bpar, phil, lpar, phiu, upar,
        tp, wp, php, fgrid, frpar, fp, fwork, fmask, fjac, work):
    """Full right-hand side dy = f_E + f_I (for SciPy's solvers and for checks)."""
    n = y.shape[0]
    nm = ipar[0]
    nr = ipar[1]
    fE = work[0:n]
    fI = work[n:2 * n]
    fm = work[2 * n:2 * n + nm]
    have = np.zeros(max(nr, 1), dtype=np.int64)
    fcache = np.zeros((max(nr, 1), 5))
    derivs(t, y, fE, fI, ipar, fpar, lam, cdiag, coff, gm, fg, phib, bpar, phil, lpar,
           phiu, upar, tp, wp, php, fgrid, frpar, fp, fwork, fmask, fjac, fm, have, fcache)
    for i in range(n):
        dy[i] = fE[i] + fI[i]


# ---------------------------------------------------------------------------------------------
# implicit stage solves
@njit(cache=True)
def _modal_implicit(z, a, g, nm, lam, cdiag):
    """Diagonal modal rows: η = a_η + g η̇, η̇ = a_v + g(−ω²η − c η̇) (closed form per mode)."""
    for i in range(nm):
        w2 = lam[i]
        c = cdiag[i]
        ae = a[i]
        av = a[nm + i]
        den = 1.0 + g * c + g * g * w2
        e = ((1.0 + g * c) * ae + g * av) / den
        z[i] = e
        z[nm + i] = (av - g * w2 * e) / (1.0 + g * c)


@njit(cache=True)
def ring_newton(z, a, g, k, nm, nr, om, omr, bp, phx, phy, grav, tol, maxit, fcache):
    """Ring k's implicit stage (see module docstring); Newton on the ring position.

    Unknown p (2); v = (p − a_p)/g; residual R = v − a_v − g a(p, v);
    ∂R/∂p = I/g − g ∂a/∂p − ∂a/∂v with ∂a/∂p = (∂F_o/∂x + ∂F_i/∂x)/m_r,
    ∂a/∂v = (∂F_o/∂ẋ + ∂F_i/∂ẋ)/m_r (the inner film acts on the journal − ring coordinates).
    Returns the iteration count, or −1 if not converged within ``maxit``.
    """
    xj = 0.0
    yj = 0.0
    vxj = 0.0
    vyj = 0.0
    for i in range(nm):
        xj += phx[i] * z[i]
        yj += phy[i] * z[i]
        vxj += phx[i] * z[nm + i]
        vyj += phy[i] * z[nm + i]
    j = 2 * nm + 4 * k
    apx = a[j]
    apy = a[j + 1]
    avx = a[j + 2]
    avy = a[j + 3]
    px_ = z[j]       # predictor (set by the caller)
    py_ = z[j + 1]
    mr = bp[8]
    ig = 1.0 / g
    dprev = 0.0
    for it in range(maxit):
        vx = (px_ - apx) * ig
        vy = (py_ - apy) * ig
        ri = short_bearing_force_jacobian(xj - px_, yj - py_, vxj - vx, vyj - vy, om, omr,
                                          bp[0], bp[1], bp[2], bp[3])
        ro = short_bearing_force_jacobian(px_, py_, vx, vy, omr, 0.0, bp[4], bp[5], bp[6], bp[7])
        ax = (ro[0] - ri[0]) / mr
        ay = (ro[1] - ri[1]) / mr - grav
        rx = vx - avx - g * ax
        ry = vy - avy - g * ay
        # ∂a/∂p and ∂a/∂v
        apxx = (ro[2] + ri[2]) / mr
        apxy = (ro[3] + ri[3]) / mr
        apyx = (ro[4] + ri[4]) / mr
        apyy = (ro[5] + ri[5]) / mr
        avxx = (ro[6] + ri[6]) / mr
        avxy = (ro[7] + ri[7]) / mr
        avyx = (ro[8] + ri[8]) / mr
        avyy = (ro[9] + ri[9]) / mr
        jxx = ig - g * apxx - avxx
        jxy = -g * apxy - avxy
        jyx = -g * apyx - avyx
        jyy = ig - g * apyy - avyy
        det = jxx * jyy - jxy * jyx
        if det == 0.0 or not math.isfinite(det):
            return -1
        dx = -(jyy * rx - jxy * ry) / det
        dy = -(-jyx * rx + jxx * ry) / det
        px_ += dx
        py_ += dy
        if not (math.isfinite(px_) and math.isfinite(py_)):
            return -1
        dn = max(abs(dx), abs(dy))
        # converged: the update is below tol, or (Hairer & Wanner IV.8) the contraction rate
        # ρ = |Δ_k|/|Δ_{k−1}| predicts the remaining error ρ/(1 − ρ)|Δ_k| below tol
        conv = dn <= tol
        if not conv and it == 0:
            # quadratic convergence: the error left after the first update is about
            # |Δ|² / δ, δ ≈ 0.1 c (1 − ε) the smaller film's distance to contact
            ei = math.sqrt((xj - px_) ** 2 + (yj - py_) ** 2) / bp[3]
            eo = math.sqrt(px_ * px_ + py_ * py_) / bp[7]
            delta = 0.1 * min(bp[3] * max(1.0 - ei, 0.01), bp[7] * max(1.0 - eo, 0.01))
            conv = dn * dn <= tol * delta
        if not conv and it > 0:
            rate = dn / dprev
            conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        dprev = dn
        if conv:
            dvx = dx * ig
            dvy = dy * ig
            # forces at the new iterate, to first order (the update is below tol)
            fcache[k, 0] = ri[0] - ri[2] * dx - ri[3] * dy - ri[6] * dvx - ri[7] * dvy
            fcache[k, 1] = ri[1] - ri[4] * dx - ri[5] * dy - ri[8] * dvx - ri[9] * dvy
            fcache[k, 2] = ro[0] + ro[2] * dx + ro[3] * dy + ro[6] * dvx + ro[7] * dvy
            fcache[k, 3] = ro[1] + ro[4] * dx + ro[5] * dy + ro[8] * dvx + ro[9] * dvy
            z[j] = px_
            z[j + 1] = py_
            z[j + 2] = (px_ - apx) * ig
            z[j + 3] = (py_ - apy) * ig
            return it + 1
    return -1


@njit(cache=True)
def ring_newton_fdm(z, a, g, k, nm, nr, om, omr, bp, phx, phy, grav, tol, maxit, fcache,
                    first_stage, fgrid, frpar, fp, fwork, fmask, fjac):
    """Ring k's implicit stage with FDM films: :func:`ring_newton` with FDM forces.

    The residual R = v − a_v − g a(p, v) takes the FDM forces (2 film solves per iteration). The
    Newton matrix I/g − g ∂a/∂p − ∂a/∂v takes its film Jacobians by mode ``frpar[k, 9]``:
    JAC_SHORT the short-bearing closed form at every iterate (a quasi-Newton), JAC_FD_STAGE
    forward differences of the FDM force at the predictor of every stage (8 extra solves),
    JAC_FD_STEP the same once per step (first implicit stage) and reused by the later stages, or
    JAC_FD_REUSE kept over steps until an iteration contracts worse than 0.1 (then refreshed at
    the next stage). Convergence: the update below ``tol``, or the contraction-rate test of
    ring_newton (a rate measured in this or an earlier solve: the matrix is not the exact Jacobian
    of the iterate); the quadratic test after one update only right after an exact FD Jacobian.
    ``fjac[k, 2]`` = [last contraction rate, refresh flag]. Returns the iterations or −1.
    """
    xj = 0.0
    yj = 0.0
    vxj = 0.0
    vyj = 0.0
    for i in range(nm):
        xj += phx[i] * z[i]
        yj += phy[i] * z[i]
        vxj += phx[i] * z[nm + i]
        vyj += phy[i] * z[nm + i]
    j = 2 * nm + 4 * k
    apx = a[j]
    apy = a[j + 1]
    avx = a[j + 2]
    avy = a[j + 3]
    px_ = z[j]
    py_ = z[j + 1]
    mr = bp[8]
    ig = 1.0 / g
    mode = int(frpar[k, 9])
    ri = fjac[k, 0]
    ro = fjac[k, 1]
    dprev = 0.0
    for it in range(maxit):
        vx = (px_ - apx) * ig
        vy = (py_ - apy) * ig
        fix, fiy, fox, foy, tq, ok = fdm_pair(k, xj, yj, vxj, vyj, px_, py_, vx, vy, om, omr, bp,
                                              fgrid, frpar, fp, fwork, fmask)
        if not ok:
            fjac[k, 2, 1] = 1.0
            return -1
        exact = False
        if mode == JAC_SHORT:
            si_ = short_bearing_force_jacobian(xj - px_, yj - py_, vxj - vx, vyj - vy, om, omr,
                                               bp[0], bp[1], bp[2], bp[3])
            so_ = short_bearing_force_jacobian(px_, py_, vx, vy, omr, 0.0, bp[4], bp[5], bp[6],
                                               bp[7])
            for m in range(2, 10):
                ri[m] = si_[m]
                ro[m] = so_[m]
        elif it == 0 and (mode == JAC_FD_STAGE or (mode == JAC_FD_STEP and first_stage)
                          or (mode == JAC_FD_REUSE and fjac[k, 2, 1] != 0.0)):
            oki = fdm_jacobian(k, 0, xj - px_, yj - py_, vxj - vx, vyj - vy, fix, fiy, om, omr,
                               bp, fgrid, frpar, fp, fwork, fmask, ri)
            oko = fdm_jacobian(k, 1, px_, py_, vx, vy, fox, foy, om, omr, bp, fgrid, frpar, fp,
                               fwork, fmask, ro)
            if not (oki and oko):
                fjac[k, 2, 1] = 1.0
                return -1
            fjac[k, 2, 1] = 0.0
            exact = True
        ri[0] = fix
        ri[1] = fiy
        ro[0] = fox
        ro[1] = foy
        ax = (fox - fix) / mr
        ay = (foy - fiy) / mr - grav
        rx = vx - avx - g * ax
        ry = vy - avy - g * ay
        apxx = (ro[2] + ri[2]) / mr
        apxy = (ro[3] + ri[3]) / mr
        apyx = (ro[4] + ri[4]) / mr
        apyy = (ro[5] + ri[5]) / mr
        avxx = (ro[6] + ri[6]) / mr
        avxy = (ro[7] + ri[7]) / mr
        avyx = (ro[8] + ri[8]) / mr
        avyy = (ro[9] + ri[9]) / mr
        jxx = ig - g * apxx - avxx
        jxy = -g * apxy - avxy
        jyx = -g * apyx - avyx
        jyy = ig - g * apyy - avyy
        det = jxx * jyy - jxy * jyx
        if det == 0.0 or not math.isfinite(det):
            fjac[k, 2, 1] = 1.0
            return -1
        dx = -(jyy * rx - jxy * ry) / det
        dy = -(-jyx * rx + jxx * ry) / det
        px_ += dx
        py_ += dy
        if not (math.isfinite(px_) and math.isfinite(py_)):
            fjac[k, 2, 1] = 1.0
            return -1
        dn = max(abs(dx), abs(dy))
        conv = dn <= tol
        if not conv and it == 0:
            if exact:
                ei = math.sqrt((xj - px_) ** 2 + (yj - py_) ** 2) / bp[3]
                eo = math.sqrt(px_ * px_ + py_ * py_) / bp[7]
                delta = 0.1 * min(bp[3] * max(1.0 - ei, 0.01), bp[7] * max(1.0 - eo, 0.01))
                conv = dn * dn <= tol * delta and 1e-4 * dn <= tol
            else:
                rate = fjac[k, 2, 0]
                conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        if not conv and it > 0:
            rate = dn / dprev
            fjac[k, 2, 0] = rate
            if rate > fjac[k, 2, 3]:
                fjac[k, 2, 1] = 1.0
            conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        dprev = dn
        if conv:
            dvx = dx * ig
            dvy = dy * ig
            fcache[k, 0] = ri[0] - ri[2] * dx - ri[3] * dy - ri[6] * dvx - ri[7] * dvy
            fcache[k, 1] = ri[1] - ri[4] * dx - ri[5] * dy - ri[8] * dvx - ri[9] * dvy
            fcache[k, 2] = ro[0] + ro[2] * dx + ro[3] * dy + ro[6] * dvx + ro[7] * dvy
            fcache[k, 3] = ro[1] + ro[4] * dx + ro[5] * dy + ro[8] * dvx + ro[9] * dvy
            fcache[k, 4] = tq
            z[j] = px_
            z[j + 1] = py_
            z[j + 2] = (px_ - apx) * ig
            z[j + 3] = (py_ - apy) * ig
            return it + 1
    fjac[k, 2, 1] = 1.0
    return -1


# ---------------------------------------------------------------------------------------------
# dense output: quintic Hermite for positions (value, velocity, acceleration at both ends)
@njit(cache=True)
def hermite5(p0, d0, s0, p1, d1, s1, h, th):
    t2 = th * th
    t3 = t2 * th
    t4 = t3 * th
    t5 = t4 * th
    h0 = 1.0 - 10.0 * t3 + 15.0 * t4 - 6.0 * t5
    h1 = th - 6.0 * t3 + 8.0 * t4 - 3.0 * t5
    h2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5
    h3 = 10.0 * t3 - 15.0 * t4 + 6.0 * t5
    h4 = -4.0 * t3 + 7.0 * t4 - 3.0 * t5
    h5 = 0.5 * t3 - t4 + 0.5 * t5
    return h0 * p0 + h * h1 * d0 + h * h * h2 * s0 + h3 * p1 + h * h4 * d1 + h * h * h5 * s1


@njit(cache=True)
def hermite3(p0, d0, p1, d1, h, th):
    t2 = th * th
    t3 = t2 * th
    return ((2.0 * t3 - 3.0 * t2 + 1.0) * p0 + (t3 - 2.0 * t2 + th) * h * d0
            + (-2.0 * t3 + 3.0 * t2) * p1 + (t3 - t2) * h * d1)


@njit(cache=True)
def _interp(y0, f0, y1, f1, h, th, nm, nr, out_row):
    """Dense output of the position-like state: η, ring (x, y), ring spin → out_row."""
    for i in range(nm):
        out_row[i] = hermite5(y0[i], y0[nm + i], f0[nm + i], y1[i], y1[nm + i], f1[nm + i], h, th)
    for k in range(nr):
        j = 2 * nm + 4 * k
        for c in range(2):
            out_row[nm + 2 * k + c] = hermite5(y0[j + c], y0[j + 2 + c], f0[j + 2 + c],
                                               y1[j + c], y1[j + 2 + c], f1[j + 2 + c], h, th)
        s = 2 * nm + 4 * nr + k
        out_row[nm + 2 * nr + k] = hermite3(y0[s], f0[s], y1[s], f1[s], h, th)


@njit(cache=True)
def _max_ecc(row, nm, nr, phib, bpar, res):
    """Largest eccentricity of the films at an interpolated row; res = (ε, ring, film)."""
    best = -1.0
    bk = -1
    bf = -1
    for k in range(nr):
        bp = bpar[k]
        xj = _dot(phib[k, 0], row, nm)
        yj = _dot(phib[k, 1], row, nm)
        xr = row[nm + 2 * k]
        yr = row[nm + 2 * k + 1]
        ei = math.sqrt((xj - xr) ** 2 + (yj - yr) ** 2) / bp[3]
        eo = math.sqrt(xr * xr + yr * yr) / bp[7]
        if ei > best:
            best = ei
            bk = k
            bf = 0
        if eo > best:
            best = eo
            bk = k
            bf = 1
    res[0] = best
    res[1] = bk
    res[2] = bf


# ---------------------------------------------------------------------------------------------
# the integration loop
@njit(cache=True)
def advance(t_end, st, y, f0, ae, ai, b, bhat, c, gamma, order, rtol, atol, fixed_step, h_max,
            ipar, fpar, lam, cdiag, coff, gm, fg, phib, bpar, phil, lpar, phiu, upar,
            tp, wp, php, fgrid, frpar, fp, fwork, fmask, fjac,
            t_out, out, out_pos, contact_limit, newton_tol, max_steps, emax,
            info, KE, KI, z, acc, y1, f1E, f1I, err, fm, have, fcache, row, res, pred):
    """Integrate from st[0] to t_end with the ARK tableau (ae, ai, b, bhat, c, γ).

    ``y``/``f0`` hold the state and its derivative f_E + f_I (rows 0, 1 of f0: f_E and f_I) at
    st[0] and are updated in place. Output rows at the times ``t_out[out_pos[0]:]`` that fall in
    each accepted step are interpolated into ``out``. ``emax[k, film]`` collects the largest
    eccentricity seen at step ends and output points. Returns a status code (OK, CONTACT,
    DIVERGED, NEWTON_FAILED, MAX_STEPS); ``info`` = (t, ring, film, ε, n_steps, h) on stop.
    """
    n = y.shape[0]
    s = b.shape[0]
    nm = ipar[0]
    nr = ipar[1]
    imp = ipar[4]
    fixed = ipar[5]
    grav = fpar[0]
    t = st[0]
    h = st[1]
    err_prev = st[2]
    q = order
    beta1 = 0.7 / q
    beta2 = 0.4 / q
    nout = t_out.shape[0]
    o_s = 2 * nm + 4 * nr
    rejected_last = False
    while t < t_end:
        if st[3] + st[4] >= max_steps:
            info[0] = t
            info[4] = st[3]
            info[5] = h
            st[0] = t
            st[1] = h
            return MAX_STEPS
        last = False
        if fixed_step > 0.0:
            h = fixed_step
        if h > h_max:
            h = h_max
        h_prop = h
        if t + h >= t_end * (1.0 - 1e-15):
            h = t_end - t
            last = True
        # stage 1 (explicit): z1 = y
        for i in range(n):
            KE[0, i] = f0[0, i]
            KI[0, i] = f0[1, i]
        newton_ok = True
        for si in range(1, s):
            ts = t + c[si] * h
            g = h * gamma
            # Newton predictor: the previous stage's ring position advanced with its velocity
            for k in range(nr):
                j = 2 * nm + 4 * k
                if si == 1:
                    pred[2 * k] = y[j] + c[1] * h * y[j + 2]
                    pred[2 * k + 1] = y[j + 1] + c[1] * h * y[j + 3]
                else:
                    dt_ = (c[si] - c[si - 1]) * h
                    pred[2 * k] = z[j] + dt_ * z[j + 2]
                    pred[2 * k + 1] = z[j + 1] + dt_ * z[j + 3]
            for i in range(n):
                a = y[i]
                for sj in range(si):
                    a += h * (ae[si, sj] * KE[sj, i] + ai[si, sj] * KI[sj, i])
                acc[i] = a
                z[i] = a
            if imp:
                _modal_implicit(z, acc, g, nm, lam, cdiag)
            om, dom, phi = speed_at(ts, tp, wp, php)
            for k in range(nr):
                j = 2 * nm + 4 * k
                # predictor: v = a_v + g·(previous stage's ring acceleration), p = a_p + g v
                z[j] = acc[j] + g * (acc[j + 2] + g * KI[si - 1, j + 2])
                z[j + 1] = acc[j + 1] + g * (acc[j + 3] + g * KI[si - 1, j + 3])
                omr = bpar[k, 10] * om if fixed else z[o_s + k]
                if frpar[k, 0] != 0.0:
                    itn = ring_newton_fdm(z, acc, g, k, nm, nr, om, omr, bpar[k], phib[k, 0],
                                          phib[k, 1], grav, newton_tol * frpar[k, 11] * atol[j],
                                          30, fcache,
                                          si == 1, fgrid, frpar, fp, fwork, fmask, fjac)
                else:
                    itn = ring_newton(z, acc, g, k, nm, nr, om, omr, bpar[k], phib[k, 0],
                                      phib[k, 1], grav, newton_tol * atol[j], 12, fcache)
                if itn < 0:
                    newton_ok = False
                    break
                st[5] += itn
                have[k] = 1
            if not newton_ok:
                break
            derivs(ts, z, KE[si], KI[si], ipar, fpar, lam, cdiag, coff, gm, fg, phib, bpar, phil,
                   lpar, phiu, upar, tp, wp, php, fgrid, frpar, fp, fwork, fmask, fjac, fm, have,
                   fcache)
            for k in range(nr):
                have[k] = 0
            # implicit rows: f_I = (z − a)/g exactly
            ig = 1.0 / g
            for k in range(nr):
                j = 2 * nm + 4 * k
                for cc in range(4):
                    KI[si, j + cc] = (z[j + cc] - acc[j + cc]) * ig
            if imp:
                for i in range(2 * nm):
                    KI[si, i] = (z[i] - acc[i]) * ig
        if not newton_ok:
            st[6] += 1
            st[4] += 1
            if fixed_step > 0.0:
                info[0] = t
                info[5] = h
                st[0] = t
                return NEWTON_FAILED
            h *= 0.25
            rejected_last = True
            if h < 1e-14 * max(1.0, abs(t)) or h < 1e-15:
                info[0] = t
                info[5] = h
                st[0] = t
                st[1] = h
                return NEWTON_FAILED
            continue
        # solution and error estimate
        en = 0.0
        finite = True
        for i in range(n):
            sol = y[i]
            e = 0.0
            for sj in range(s):
                kk = KE[sj, i] + KI[sj, i]
                sol += h * b[sj] * kk
                e += h * (b[sj] - bhat[sj]) * kk
            y1[i] = sol
            if not math.isfinite(sol):
                finite = False
            w = atol[i] + rtol * max(abs(y[i]), abs(sol))
            en += (e / w) ** 2
        en = math.sqrt(en / n)
        if not finite or not math.isfinite(en):
            st[4] += 1
            if fixed_step > 0.0:
                info[0] = t
                info[5] = h
                st[0] = t
                return DIVERGED
            h *= 0.1
            rejected_last = True
            if h < 1e-14 * max(1.0, abs(t)) or h < 1e-15:
                info[0] = t
                info[5] = h
                st[0] = t
                st[1] = h
                return DIVERGED
            continue
        if fixed_step <= 0.0 and en > 1.0:
            st[4] += 1
            h *= max(0.2, 0.9 * en ** (-1.0 / q))
            rejected_last = True
            if h < 1e-14 * max(1.0, abs(t)) or h < 1e-15:
                info[0] = t
                info[5] = h
                st[0] = t
                st[1] = h
                return DIVERGED
            continue
        # accepted: derivative at the new point (first stage of the next step)
        t1 = t + h
        if last:
            t1 = t_end
        derivs(t1, y1, f1E, f1I, ipar, fpar, lam, cdiag, coff, gm, fg, phib, bpar, phil, lpar,
               phiu, upar, tp, wp, php, fgrid, frpar, fp, fwork, fmask, fjac, fm, have, fcache)
        for i in range(n):
            err[i] = f1E[i] + f1I[i]   # full derivative at y1 (reuse err as scratch)
        # contact check at the step end, then bisection on the dense output
        for i in range(n):
            z[i] = f0[0, i] + f0[1, i]   # full derivative at y (scratch)
        # (at θ = 1/4, 1/2, 3/4, 1 of the dense output and at every output time in the step, in
        # order: a film can cross the limit and come back within one step, and no output row may
        # show a film beyond the limit)
        lo = 0.0
        hi = -1.0
        iq = 1
        io = out_pos[0]
        while iq <= 4:
            thq = 0.25 * iq
            tho = 2.0
            if io < nout:
                tho = (t_out[io] - t) / h
            if tho < thq:
                thc = tho
                io += 1
            else:
                thc = thq
                iq += 1
            _interp(y, z, y1, err, h, thc, nm, nr, row)
            _max_ecc(row, nm, nr, phib, bpar, res)
            if res[0] >= contact_limit:
                hi = thc
                break
            lo = thc
        if hi < 0.0:
            _interp(y, z, y1, err, h, 1.0, nm, nr, row)
        if hi < 0.0:
            _track_ecc(row, nm, nr, phib, bpar, emax)
        tc = -1.0
        if hi > 0.0:
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                _interp(y, z, y1, err, h, mid, nm, nr, row)
                _max_ecc(row, nm, nr, phib, bpar, res)
                if res[0] >= contact_limit:
                    hi = mid
                else:
                    lo = mid
            _interp(y, z, y1, err, h, hi, nm, nr, row)
            _max_ecc(row, nm, nr, phib, bpar, res)
            tc = t + hi * h
        # outputs in (t, t1] (up to the contact time)
        tlim = t1 if tc < 0.0 else tc
        while out_pos[0] < nout and t_out[out_pos[0]] <= tlim + 1e-12 * h:
            th = (t_out[out_pos[0]] - t) / h
            if th > 1.0:
                th = 1.0
            orow = out[out_pos[0]]
            _interp(y, z, y1, err, h, th, nm, nr, orow)
            if fixed:
                om, dom, phi = speed_at(t_out[out_pos[0]], tp, wp, php)
                for k in range(nr):
                    orow[nm + 2 * nr + k] = bpar[k, 10] * om
            _track_ecc(orow, nm, nr, phib, bpar, emax)
            out_pos[0] += 1
        if tc >= 0.0:
            # the state at contact
            info[0] = tc
            info[1] = res[1]
            info[2] = res[2]
            info[3] = res[0]
            info[4] = st[3]
            info[5] = h
            st[0] = t
            st[1] = h
            return CONTACT
        # the new state
        for i in range(n):
            y[i] = y1[i]
            f0[0, i] = f1E[i]
            f0[1, i] = f1I[i]
        t = t1
        st[3] += 1
        # step size for the next step (PI controller, Gustafsson / Hairer–Wanner)
        if fixed_step <= 0.0:
            ee = max(en, 1e-4)
            fac = 0.9 * ee ** (-beta1) * err_prev ** beta2
            fac = min(5.0 if not rejected_last else 1.0, max(0.2, fac))
            h_new = h * fac
            err_prev = ee
            h = max(h_new, h_prop) if last else h_new
        rejected_last = False
        st[0] = t
        st[1] = h
        st[2] = err_prev
    return OK


@njit(cache=True)
def _track_ecc(row, nm, nr, phib, bpar, emax):
    for k in range(nr):
        bp = bpar[k]
        xj = _dot(phib[k, 0], row, nm)
        yj = _dot(phib[k, 1], row, nm)
        xr = row[nm + 2 * k]
        yr = row[nm + 2 * k + 1]
        ei = math.sqrt((xj - xr) ** 2 + (yj - yr) ** 2) / bp[3]
        eo = math.sqrt(xr * xr + yr * yr) / bp[7]
        if ei > emax[k, 0]:
            emax[k, 0] = ei
        if eo > emax[k, 1]:
            emax[k, 1] = eo


@njit(cache=True)
def project(out, rows, nm, res):
    """res[i, r] = Σ_m rows[r, m] out[i, m]: physical displacements from the modal output."""
    for i in range(out.shape[0]):
        for r in range(rows.shape[0]):
            acc = 0.0
            for m in range(nm):
                acc += rows[r, m] * out[i, m]
            res[i, r] = acc
