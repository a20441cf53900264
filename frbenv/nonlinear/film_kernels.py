"""Numba kernels of the films of a floating ring: forces, ring torque and the ring's Newton solve.

Each floating ring translates between its inner film (shaft in the ring bore, the journal − ring
coordinates) and its outer film (ring in the housing). Forces come from the short-bearing π-film
(`frbenv.films.short.short_bearing_force`, with its analytic Jacobian) or from the
finite-difference Reynolds film (`frbenv.films.fdm_kernels.fdm_film_force`, Jacobian by
forward differences, `fdm_jacobian`) when ``frpar[k, F_IS_FDM]`` is set.

The implicit stage of a ring (`ring_newton`, `ring_newton_fdm`) is a Newton solve on
its position p (2 unknowns; the velocity v = (p − a_p)/g is eliminated):

    R(p) = v − a_v − g a(p, v),   ∂R/∂p = I/g − g ∂a/∂p − ∂a/∂v,

a = (F_outer − F_inner)/m_r − g ŷ. Both share the update `_newton_update`, the contact
distance of the quadratic convergence test and `_accept` (see docs/runup.md). Parameter rows
are read by the named indices of `frbenv.nonlinear.layout`. The kernels taking the fdm
arrays as a named tuple are compiled without reference counting (``_nrt=False``; they allocate
nothing), see `frbenv.nonlinear.stepper_kernels`.
"""
from __future__ import annotations

import math

from numba import njit
from numba.extending import overload

from frbenv.films.fdm_kernels import fdm_film_force
from frbenv.films.short import EPS_MAX, short_bearing_force, short_bearing_force_jacobian
from frbenv.nonlinear.layout import (B_C_I, B_C_O, B_INERTIA, B_L_I, B_L_O, B_MASS, B_MU_I, B_MU_O,  # noqa: F401
                                     B_PTORQUE, B_R_I, B_R_O, D_FX, D_FY, D_VXX, D_VXY, D_VYX, D_VYY, D_XX,
                                     D_XY, D_YX, D_YY, F_ANGLE_INNER, F_ANGLE_OUTER, F_CENTRIFUGAL,
                                     F_DENSITY, F_DR2, F_JACOBIAN, F_PS_INNER, F_PS_OUTER, F_SOLVES,
                                     F_WARM, FC_IX, FC_IY, FC_OX, FC_OY, FC_TORQUE, J_INNER,
                                     J_OUTER, J_STATE, JAC_FD_REUSE, JAC_FD_STAGE, JAC_FD_STEP,
                                     JAC_SHORT, JS_RATE, JS_REFRESH, JS_REFRESH_RATE, ShortFilms)


@njit(cache=True, inline="always")
def journal_state(z, phx, phy, nm):
    """Journal position and velocity (x, y, ẋ, ẏ) from the modal state z and the rows Φ_x, Φ_y."""
    xj = 0.0
    yj = 0.0
    vxj = 0.0
    vyj = 0.0
    for i in range(nm):
        xj += phx[i] * z[i]
        yj += phy[i] * z[i]
        vxj += phx[i] * z[nm + i]
        vyj += phy[i] * z[nm + i]
    return xj, yj, vxj, vyj


# ---------------------------------------------------------------------------------------------
# short-bearing films
@njit(cache=True)
def film_pair(xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp):
    """Inner-film force on the journal and outer-film force on the ring, N."""
    fix, fiy = short_bearing_force(xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr,
                                   bp[B_MU_I], bp[B_R_I], bp[B_L_I], bp[B_C_I])
    fox, foy = short_bearing_force(xr, yr, vxr, vyr, omr, 0.0, bp[B_MU_O], bp[B_R_O], bp[B_L_O],
                                   bp[B_C_O])
    return fix, fiy, fox, foy


@njit(cache=True)
def ring_torque(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp):
    """Film torque on the ring, N m: inner film's bearing torque + outer film's journal torque.

    The same formula as `frbenv.films.short.film_torques` (Couette of the full film and the
    pressure term −½ (r × F)_z, ε clamped at EPS_MAX; docs/validation.md §4), evaluated with
    forces already known.
    """
    # inner film: journal = shaft, bearing = ring: T_b = +T_c − ½ (r × F)_z
    ci = bp[B_C_I]
    X = (xj - xr) / ci
    Y = (yj - yr) / ci
    rho = X * X + Y * Y
    if rho > EPS_MAX * EPS_MAX:
        f = EPS_MAX / math.sqrt(rho)
        X *= f
        Y *= f
        rho = EPS_MAX * EPS_MAX
    tci = 2.0 * math.pi * bp[B_MU_I] * bp[B_R_I] ** 3 * bp[B_L_I] * (om - omr) / (ci * math.sqrt(1.0 - rho))
    pt = bp[B_PTORQUE]          # 1.0 or 0.0: × 1.0 is exact, the default torque is unchanged
    t = tci - pt * 0.5 * ci * (X * fiy - Y * fix)
    # outer film: journal = ring, bearing = housing: T_j = −T_c − ½ (r × F)_z
    co = bp[B_C_O]
    X = xr / co
    Y = yr / co
    rho = X * X + Y * Y
    if rho > EPS_MAX * EPS_MAX:
        f = EPS_MAX / math.sqrt(rho)
        X *= f
        Y *= f
        rho = EPS_MAX * EPS_MAX
    tco = 2.0 * math.pi * bp[B_MU_O] * bp[B_R_O] ** 3 * bp[B_L_O] * omr / (co * math.sqrt(1.0 - rho))
    t += -tco - pt * 0.5 * co * (X * foy - Y * fox)
    return t


# ---------------------------------------------------------------------------------------------
# finite-difference films
@njit(cache=True, _nrt=False)
def fdm_one(k, film, x, y, vx, vy, om, omr, bp, fdm):
    """One FDM film of ring k: (fx, fy, torque on the ring, ok).

    film 0 (inner): (x, y) = journal − ring, surfaces Ω (journal) and Ω_r (ring), supply lowered by
    the centrifugal head ½ρΩ_r²(R_o² − R_i²) when ``frpar[k, F_CENTRIFUGAL]`` is set; returns the
    torque on its bearing surface (the ring). film 1 (outer): (x, y) = ring, surfaces Ω_r and 0
    (housing); returns the torque on its journal surface (the ring).
    """
    frpar = fdm.frpar
    warm = frpar[k, F_WARM] != 0.0
    i = 2 * k + film
    frpar[k, F_SOLVES] += 1.0
    if film == 0:
        ps = frpar[k, F_PS_INNER]
        if frpar[k, F_CENTRIFUGAL] != 0.0:
            ps = max(0.0, ps - 0.5 * frpar[k, F_DENSITY] * omr * omr * frpar[k, F_DR2])
        out = fdm_film_force(x, y, vx, vy, om, omr, bp[B_MU_I], bp[B_R_I], bp[B_L_I], bp[B_C_I], ps,
                             frpar[k, F_ANGLE_INNER], warm, fdm.fgrid[i], fdm.fp[i], fdm.fwork,
                             fdm.fmask)
        return out[0], out[1], out[3], out[4]
    out = fdm_film_force(x, y, vx, vy, omr, 0.0, bp[B_MU_O], bp[B_R_O], bp[B_L_O], bp[B_C_O],
                         frpar[k, F_PS_OUTER], frpar[k, F_ANGLE_OUTER], warm, fdm.fgrid[i],
                         fdm.fp[i], fdm.fwork, fdm.fmask)
    return out[0], out[1], out[2], out[4]


@njit(cache=True, _nrt=False)
def fdm_pair(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm):
    """Both FDM films of ring k: F_inner on the journal, F_outer on the ring, torque on the ring, ok."""
    fix, fiy, ti, oki = fdm_one(k, 0, xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr, bp, fdm)
    fox, foy, to, oko = fdm_one(k, 1, xr, yr, vxr, vyr, om, omr, bp, fdm)
    fdm.frpar[k, F_WARM] = 1.0          # the fields now hold a solution: warm starts from here on
    return fix, fiy, fox, foy, ti + to, oki and oko


@njit(cache=True, _nrt=False)
def fdm_jacobian(k, film, x, y, vx, vy, f0x, f0y, om, omr, bp, fdm, out):
    """∂F/∂(x, y, ẋ, ẏ) of one FDM film by forward differences about (x, y, ẋ, ẏ) whose force is
    (f0x, f0y); ``out`` (ND) in the D_* layout of short_bearing_force_jacobian. Returns ok.

    Steps 1e-6 c and 1e-6 c max(ω̄, 1 rad/s) (forward-difference error ~1e-6 relative; the
    force of the Gümbel films is C¹ in the state).
    """
    c = bp[B_C_I] if film == 0 else bp[B_C_O]
    wbar = om + omr if film == 0 else omr
    hp = 1e-6 * c
    hv = hp * max(abs(wbar), 1.0)
    out[D_FX] = f0x
    out[D_FY] = f0y
    ok = True
    for j in range(4):
        dx = hp if j == 0 else 0.0
        dy = hp if j == 1 else 0.0
        dvx = hv if j == 2 else 0.0
        dvy = hv if j == 3 else 0.0
        fx, fy, _, okj = fdm_one(k, film, x + dx, y + dy, vx + dvx, vy + dvy, om, omr, bp, fdm)
        ok = ok and okj
        step = hp if j < 2 else hv
        col = j if j < 2 else j - 2
        base = D_XX if j < 2 else D_VXX
        out[base + col] = (fx - f0x) / step          # ∂Fx/∂(x or y), ∂Fx/∂(ẋ or ẏ)
        out[base + 2 + col] = (fy - f0y) / step      # ∂Fy/...
    return ok


# ---------------------------------------------------------------------------------------------
# the ring Newton solve: pieces shared by the short and fdm films
@njit(cache=True, inline="always")
def _newton_update(ri, ro, vx, vy, avx, avy, g, ig, mr, grav):
    """Newton update (dx, dy, ok) of the ring position from the inner (``ri``) and outer (``ro``)
    film forces and Jacobians (D_* layout) at the iterate; ok False if the matrix is singular."""
    ax = (ro[D_FX] - ri[D_FX]) / mr
    ay = (ro[D_FY] - ri[D_FY]) / mr - grav
    rx = vx - avx - g * ax
    ry = vy - avy - g * ay
    # ∂a/∂p and ∂a/∂v (the inner film acts on the journal − ring coordinates)
    apxx = (ro[D_XX] + ri[D_XX]) / mr
    apxy = (ro[D_XY] + ri[D_XY]) / mr
    apyx = (ro[D_YX] + ri[D_YX]) / mr
    apyy = (ro[D_YY] + ri[D_YY]) / mr
    avxx = (ro[D_VXX] + ri[D_VXX]) / mr
    avxy = (ro[D_VXY] + ri[D_VXY]) / mr
    avyx = (ro[D_VYX] + ri[D_VYX]) / mr
    avyy = (ro[D_VYY] + ri[D_VYY]) / mr
    jxx = ig - g * apxx - avxx
    jxy = -g * apxy - avxy
    jyx = -g * apyx - avyx
    jyy = ig - g * apyy - avyy
    det = jxx * jyy - jxy * jyx
    if det == 0.0 or not math.isfinite(det):
        return 0.0, 0.0, False
    dx = -(jyy * rx - jxy * ry) / det
    dy = -(-jyx * rx + jxx * ry) / det
    return dx, dy, True


@njit(cache=True, inline="always")
def _contact_distance(xj, yj, px, py, bp):
    """δ ≈ 0.1 c (1 − ε) of the film nearer to contact (the scale of the quadratic test)."""
    ei = math.sqrt((xj - px) ** 2 + (yj - py) ** 2) / bp[B_C_I]
    eo = math.sqrt(px * px + py * py) / bp[B_C_O]
    return 0.1 * min(bp[B_C_I] * max(1.0 - ei, 0.01), bp[B_C_O] * max(1.0 - eo, 0.01))


@njit(cache=True, inline="always")
def _accept(z, j, k, ri, ro, dx, dy, ig, px, py, apx, apy, fcache):
    """Converged: the ring's stage value into z, its film forces at the new iterate (to first order,
    the update is below tol) into fcache[k]."""
    dvx = dx * ig
    dvy = dy * ig
    fcache[k, FC_IX] = ri[D_FX] - ri[D_XX] * dx - ri[D_XY] * dy - ri[D_VXX] * dvx - ri[D_VXY] * dvy
    fcache[k, FC_IY] = ri[D_FY] - ri[D_YX] * dx - ri[D_YY] * dy - ri[D_VYX] * dvx - ri[D_VYY] * dvy
    fcache[k, FC_OX] = ro[D_FX] + ro[D_XX] * dx + ro[D_XY] * dy + ro[D_VXX] * dvx + ro[D_VXY] * dvy
    fcache[k, FC_OY] = ro[D_FY] + ro[D_YX] * dx + ro[D_YY] * dy + ro[D_VYX] * dvx + ro[D_VYY] * dvy
    z[j] = px
    z[j + 1] = py
    z[j + 2] = (px - apx) * ig
    z[j + 3] = (py - apy) * ig


@njit(cache=True)
def ring_newton(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache):
    """Ring k's implicit stage with short-bearing films (module docstring); Newton on the ring
    position from the predictor in z, with the analytic film Jacobians.

    Returns the iteration count, or −1 if not converged within ``maxit``.
    """
    xj, yj, vxj, vyj = journal_state(z, phx, phy, nm)
    j = 2 * nm + 4 * k
    apx = a[j]
    apy = a[j + 1]
    avx = a[j + 2]
    avy = a[j + 3]
    px_ = z[j]       # predictor (set by the caller)
    py_ = z[j + 1]
    mr = bp[B_MASS]
    ig = 1.0 / g
    dprev = 0.0
    for it in range(maxit):
        vx = (px_ - apx) * ig
        vy = (py_ - apy) * ig
        ri = short_bearing_force_jacobian(xj - px_, yj - py_, vxj - vx, vyj - vy, om, omr,
                                          bp[B_MU_I], bp[B_R_I], bp[B_L_I], bp[B_C_I])
        ro = short_bearing_force_jacobian(px_, py_, vx, vy, omr, 0.0, bp[B_MU_O], bp[B_R_O],
                                          bp[B_L_O], bp[B_C_O])
        dx, dy, ok = _newton_update(ri, ro, vx, vy, avx, avy, g, ig, mr, grav)
        if not ok:
            return -1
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
            delta = _contact_distance(xj, yj, px_, py_, bp)
            conv = dn * dn <= tol * delta
        if not conv and it > 0:
            rate = dn / dprev
            conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        dprev = dn
        if conv:
            _accept(z, j, k, ri, ro, dx, dy, ig, px_, py_, apx, apy, fcache)
            return it + 1
    return -1


@njit(cache=True, _nrt=False)
def ring_newton_fdm(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache,
                    first_stage, fdm):
    """Ring k's implicit stage with FDM films: `ring_newton` with FDM forces.

    The residual takes the FDM forces (2 film solves per iteration). The Newton matrix takes its
    film Jacobians by mode ``frpar[k, F_JACOBIAN]``: JAC_SHORT the short-bearing closed form at
    every iterate (a quasi-Newton), JAC_FD_STAGE forward differences of the FDM force at the
    predictor of every stage (8 extra solves), JAC_FD_STEP the same once per step (first implicit
    stage) and reused by the later stages, or JAC_FD_REUSE kept over steps until an iteration
    contracts worse than ``fjac[k, J_STATE, JS_REFRESH_RATE]`` (then refreshed at the next stage).
    Convergence: the update below ``tol``, or the contraction-rate test of ring_newton (a rate
    measured in this or an earlier solve: the matrix is not the exact Jacobian of the iterate); the
    quadratic test after one update only right after an exact FD Jacobian. Returns the iterations
    or −1.
    """
    xj, yj, vxj, vyj = journal_state(z, phx, phy, nm)
    j = 2 * nm + 4 * k
    apx = a[j]
    apy = a[j + 1]
    avx = a[j + 2]
    avy = a[j + 3]
    px_ = z[j]
    py_ = z[j + 1]
    mr = bp[B_MASS]
    ig = 1.0 / g
    mode = int(fdm.frpar[k, F_JACOBIAN])
    js = fdm.fjac[k, J_STATE]
    ri = fdm.fjac[k, J_INNER]
    ro = fdm.fjac[k, J_OUTER]
    dprev = 0.0
    for it in range(maxit):
        vx = (px_ - apx) * ig
        vy = (py_ - apy) * ig
        fix, fiy, fox, foy, tq, ok = fdm_pair(k, xj, yj, vxj, vyj, px_, py_, vx, vy, om, omr, bp,
                                              fdm)
        if not ok:
            js[JS_REFRESH] = 1.0
            return -1
        exact = False
        if mode == JAC_SHORT:
            si_ = short_bearing_force_jacobian(xj - px_, yj - py_, vxj - vx, vyj - vy, om, omr,
                                               bp[B_MU_I], bp[B_R_I], bp[B_L_I], bp[B_C_I])
            so_ = short_bearing_force_jacobian(px_, py_, vx, vy, omr, 0.0, bp[B_MU_O], bp[B_R_O],
                                               bp[B_L_O], bp[B_C_O])
            for m in range(D_XX, D_VYY + 1):
                ri[m] = si_[m]
                ro[m] = so_[m]
        elif it == 0 and (mode == JAC_FD_STAGE or (mode == JAC_FD_STEP and first_stage)
                          or (mode == JAC_FD_REUSE and js[JS_REFRESH] != 0.0)):
            oki = fdm_jacobian(k, 0, xj - px_, yj - py_, vxj - vx, vyj - vy, fix, fiy, om, omr,
                               bp, fdm, ri)
            oko = fdm_jacobian(k, 1, px_, py_, vx, vy, fox, foy, om, omr, bp, fdm, ro)
            if not (oki and oko):
                js[JS_REFRESH] = 1.0
                return -1
            js[JS_REFRESH] = 0.0
            exact = True
        ri[D_FX] = fix
        ri[D_FY] = fiy
        ro[D_FX] = fox
        ro[D_FY] = foy
        dx, dy, ok = _newton_update(ri, ro, vx, vy, avx, avy, g, ig, mr, grav)
        if not ok:
            js[JS_REFRESH] = 1.0
            return -1
        px_ += dx
        py_ += dy
        if not (math.isfinite(px_) and math.isfinite(py_)):
            js[JS_REFRESH] = 1.0
            return -1
        dn = max(abs(dx), abs(dy))
        conv = dn <= tol
        if not conv and it == 0:
            if exact:
                delta = _contact_distance(xj, yj, px_, py_, bp)
                conv = dn * dn <= tol * delta and 1e-4 * dn <= tol
            else:
                rate = js[JS_RATE]
                conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        if not conv and it > 0:
            rate = dn / dprev
            js[JS_RATE] = rate
            if rate > js[JS_REFRESH_RATE]:
                js[JS_REFRESH] = 1.0
            conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        dprev = dn
        if conv:
            _accept(z, j, k, ri, ro, dx, dy, ig, px_, py_, apx, apy, fcache)
            fcache[k, FC_TORQUE] = tq
            return it + 1
    js[JS_REFRESH] = 1.0
    return -1


# ---------------------------------------------------------------------------------------------
# compile only what a run needs: the fdm calls of derivs and of the stage, by the type of ``fdm``
def fdm_pair_any(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm):
    """`fdm_pair` in kernels; with ``fdm`` a layout.ShortFilms (every film short: never
    called) a stub that returns NaN forces, so the FDM code is not compiled."""
    raise NotImplementedError("a numba overload: call it from a kernel")


@overload(fdm_pair_any, jit_options={"cache": True})
def _fdm_pair_any(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm):
    if getattr(fdm, "instance_class", None) is ShortFilms:
        def stub(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm):
            return math.nan, math.nan, math.nan, math.nan, 0.0, False
        return stub

    def impl(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm):
        return fdm_pair(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm)
    return impl


def ring_newton_fdm_any(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache,
                        first_stage, fdm):
    """`ring_newton_fdm` in kernels; a stub returning −1 for layout.ShortFilms (as
    `fdm_pair_any`)."""
    raise NotImplementedError("a numba overload: call it from a kernel")


@overload(ring_newton_fdm_any, jit_options={"cache": True})
def _ring_newton_fdm_any(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache,
                         first_stage, fdm):
    if getattr(fdm, "instance_class", None) is ShortFilms:
        def stub(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache, first_stage, fdm):
            return -1
        return stub

    def impl(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache, first_stage, fdm):
        return ring_newton_fdm(z, a, g, k, nm, om, omr, bp, phx, phy, grav, tol, maxit, fcache,
                               first_stage, fdm)
    return impl
