"""Numba kernels of the variational equations of the run-up stepper: the Jacobian of the discrete
flow map y(t) → y(t + T), integrated beside the state.

Each step is taken by `frbenv.nonlinear.stepper_kernels.advance` itself (one fixed step per
call, so the state's arithmetic is the stepper's), then differentiated exactly: with the stage
values z_i = a_i + hγ K_I,i rebuilt from the step's stage derivatives,

    dA_i = V + h Σ_{j<i} (a_E,ij dK_E,j + a_I,ij dK_I,j),   (I − hγ J_I(z_i)) dZ_i = dA_i,
    dK_I,i = (dZ_i − dA_i)/(hγ),   dK_E,i = J_E(z_i) dZ_i,   V ← V + h Σ_i b_i (dK_E,i + dK_I,i),

(stage 1: dZ = V, dK = J(y) V), the derivative of the step with the implicit stages solved exactly
(the Newton tolerance of the shooting flow, 1e-7 × atol, is far below what a monodromy resolves).
The Jacobians are analytic: the short-bearing film Jacobians of
`frbenv.films.short.short_bearing_force_jacobian` (position, velocity and ∂F/∂(Ω_j + Ω_b)),
the ring torque of `frbenv.nonlinear.film_kernels.ring_torque` differentiated by hand (its ε
clamp through the radial projection's chain rule), and the linear modal rows. The implicit solve
follows the stepper's structure: diagonal modal rows in closed form, then each ring's 2 × 2
position system (the ring Newton matrix). Short-bearing films and explicit journal loads only
(``P_IMPLICIT_JOURNALS`` = 0); the callers check (`frbenv.nonlinear.flow.Flow.tangent`).

One column may carry the derivative in the shaft speed (``pc``, `speed_forcing`): the same
recursion with ∂f/∂Ω added to each stage derivative (the gyroscopic term and the films through
the journal speed; the film viscosities held, so not for thermal rings:
`frbenv.nonlinear.flow.Flow.speed_derivative_supported`), for continuation in speed without a
difference quotient.

Work arrays (`TangentWork`) are passed in; the kernels allocate nothing. Their layout in memory
(`new_tangent_work`: one buffer, 64-byte aligned, the directions kept in tw.V) measured faster
than separately allocated arrays, whose placement varied the time by up to ~15 %.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from frbenv.films.short import EPS_MAX, clamp_chain_rule, short_bearing_force_jacobian
from frbenv.nonlinear.film_kernels import journal_state
from frbenv.nonlinear.layout import (B_C_I, B_C_O, B_INERTIA, B_L_I, B_L_O, B_MASS, B_MU_I, B_MU_O,
                                     B_PTORQUE, B_R_I, B_R_O, B_RATIO, L_C, L_K, OK, P_CROSS_ONLY,
                                     P_DAMPED, P_FIXED_RATIO, P_IMPLICIT, P_NL, P_NM, P_NR, ST_T)
from frbenv.nonlinear.rhs_kernels import speed_at
from frbenv.nonlinear.stepper_kernels import advance

# vj[k, ·]: film Jacobians of ring k at a stage value: inner film (12 entries of
# short_bearing_force_jacobian, relative coordinates journal − ring, on the journal), outer film
# (12, on the ring), ring torque partials (TQ_*); Ω_r (not a state when fixed) in VJ_FIXED
VJ_INNER, VJ_OUTER, VJ_TORQUE = 0, 12, 24
# torque partials: ∂T/∂(x_j, y_j), ∂T/∂(x_r, y_r), ∂T/∂Ω_r, ∂T/∂(F_in,x, F_in,y, F_out,x, F_out,y),
# ∂T/∂Ω (the shaft speed, forces held)
(TQ_XJ, TQ_YJ, TQ_XR, TQ_YR, TQ_W, TQ_FIX, TQ_FIY, TQ_FOX, TQ_FOY, TQ_OM, NTQ) = range(11)
NVJ = VJ_TORQUE + NTQ
# positions of short_bearing_force_jacobian's tuple
_FX, _FY, _XX, _XY, _YX, _YY, _VXX, _VXY, _VYX, _VYY, _WX, _WY = range(12)


#: scratch rows of TangentWork.tmp: journal (x, y, ẋ, ẏ), ring speed, film changes (inner, outer)
(T_XJ, T_YJ, T_VXJ, T_VYJ, T_W, T_FIX, T_FIY, T_FOX, T_FOY, NT) = range(10)


class TangentWork(NamedTuple):
    """Work arrays of `advance_tangent` for ``nc`` directions (V is (n, nc), one a column;
    every inner loop runs over the directions, contiguous; dKE, dKI have rows beyond n, unused)."""

    y0: np.ndarray       # (n,) state at the start of the step
    zs: np.ndarray       # (s, n) stage values
    dKE: np.ndarray      # (s, n' ≥ n, nc) explicit stage derivatives of the directions
    dKI: np.ndarray      # (s, n', nc) implicit ones
    dA: np.ndarray       # (n, nc) explicit part of a stage's directions
    dZ: np.ndarray       # (n, nc) the stage's directions
    dI: np.ndarray       # (n, nc) scratch: J_I dZ
    vj: np.ndarray       # (n_r, NVJ) film Jacobians at the current stage value
    tmp: np.ndarray      # (NT, nc) scratch rows T_*
    tj: np.ndarray       # (n_r, 4, nc) each ring's journal rows T_XJ..T_VYJ of the stage's directions
    V: np.ndarray        # (n, nc) the directions while integrating (copied in and out)


def new_tangent_work(n_stages: int, n: int, nr: int, nc: int) -> TangentWork:
    """Zeroed work arrays for ``nc`` directions of a state of length n (n_r rings), carved from
    one buffer: 64-byte aligned, each stage's slab of dKE, dKI a multiple of 4 KiB, the arrays at
    distinct offsets mod 4 KiB (_OFFSETS; against 4K aliasing of loads and stores, a precaution:
    other offsets measured the same)."""
    q = 512 // math.gcd(nc, 512)
    npad = -(-n // q) * q                            # rows of a stage slab: a multiple of 4 KiB
    buf = np.zeros(2 * n_stages * npad * nc + 4 * n * nc + 4 * nc * max(nr, 1) + NT * nc + 10 * 512)
    a0 = (-buf.ctypes.data // 8) % 512              # float64 to the first 4 KiB boundary
    pos = [a0]

    def take(shape, off):
        p = -(-(pos[0] - a0 - off) // 512) * 512 + a0 + off   # next ≡ off (mod 512) from a 4 KiB boundary
        pos[0] = p + int(np.prod(shape))
        return buf[p:pos[0]].reshape(shape)

    V = take((n, nc), _OFFSETS[0])
    dKE = take((n_stages, npad, nc), _OFFSETS[1])
    dKI = take((n_stages, npad, nc), _OFFSETS[1])
    dA = take((n, nc), _OFFSETS[2])
    dZ = take((n, nc), _OFFSETS[3])
    dI = take((n, nc), _OFFSETS[4])
    tmp = take((NT, nc), _OFFSETS[5])
    tj = take((max(nr, 1), 4, nc), _OFFSETS[6])
    return TangentWork(y0=np.zeros(n), zs=np.zeros((n_stages, n)), dKE=dKE, dKI=dKI, dA=dA, dZ=dZ, dI=dI,
                       vj=np.zeros((max(nr, 1), NVJ)), tmp=tmp, tj=tj, V=V)


#: offsets (float64, mod 512 = 4 KiB) of V, dKE/dKI, dA, dZ, dI, tmp, tj in new_tangent_work's buffer
_OFFSETS = (0, 256, 32, 384, 448, 160, 224)


@njit(cache=True, inline="always")
def _clamp(X, Y):
    rho = X * X + Y * Y
    if rho > EPS_MAX * EPS_MAX:
        f = EPS_MAX / math.sqrt(rho)
        return X * f, Y * f, EPS_MAX * EPS_MAX, f
    return X, Y, rho, 1.0


@njit(cache=True, _nrt=False)
def torque_partials(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp, out, o):
    """Partials of `frbenv.nonlinear.film_kernels.ring_torque` (N m per m, per rad/s, per N)
    into out[o + TQ_*]."""
    pt = bp[B_PTORQUE]
    ci = bp[B_C_I]
    Xi, Yi, rhoi, fi = _clamp((xj - xr) / ci, (yj - yr) / ci)
    ki = 2.0 * math.pi * bp[B_MU_I] * bp[B_R_I] ** 3 * bp[B_L_I] / ci
    si = 1.0 / math.sqrt(1.0 - rhoi)
    ti = ki * (om - omr) * si * si * si            # ∂(k (Ω − Ω_r)/√(1 − ρ))/∂ρ × 2
    gx = ti * Xi - pt * 0.5 * ci * fiy
    gy = ti * Yi + pt * 0.5 * ci * fix
    gx, gy, _, _ = clamp_chain_rule(gx, gy, 0.0, 0.0, Xi, Yi, fi)
    co = bp[B_C_O]
    Xo, Yo, rhoo, fo = _clamp(xr / co, yr / co)
    ko = 2.0 * math.pi * bp[B_MU_O] * bp[B_R_O] ** 3 * bp[B_L_O] / co
    so = 1.0 / math.sqrt(1.0 - rhoo)
    to = -ko * omr * so * so * so
    hx = to * Xo - pt * 0.5 * co * foy
    hy = to * Yo + pt * 0.5 * co * fox
    hx, hy, _, _ = clamp_chain_rule(hx, hy, 0.0, 0.0, Xo, Yo, fo)
    out[o + TQ_XJ] = gx / ci
    out[o + TQ_YJ] = gy / ci
    out[o + TQ_XR] = -gx / ci + hx / co
    out[o + TQ_YR] = -gy / ci + hy / co
    out[o + TQ_W] = -ki * si - ko * so
    out[o + TQ_OM] = ki * si
    out[o + TQ_FIX] = pt * 0.5 * ci * Yi
    out[o + TQ_FIY] = -pt * 0.5 * ci * Xi
    out[o + TQ_FOX] = pt * 0.5 * co * Yo
    out[o + TQ_FOY] = -pt * 0.5 * co * Xo


@njit(cache=True, _nrt=False)
def film_jacobians(z, om, m, vj):
    """vj[k] (VJ_*) of every ring at state z and shaft speed om (rad/s)."""
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    fixed = m.ipar[P_FIXED_RATIO]
    o_s = 2 * nm + 4 * nr
    for k in range(nr):
        bp = m.bpar[k]
        xj, yj, vxj, vyj = journal_state(z, m.phib[k, 0], m.phib[k, 1], nm)
        j = 2 * nm + 4 * k
        xr, yr, vxr, vyr = z[j], z[j + 1], z[j + 2], z[j + 3]
        omr = bp[B_RATIO] * om if fixed else z[o_s + k]
        ri = short_bearing_force_jacobian(xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr,
                                          bp[B_MU_I], bp[B_R_I], bp[B_L_I], bp[B_C_I])
        ro = short_bearing_force_jacobian(xr, yr, vxr, vyr, omr, 0.0, bp[B_MU_O], bp[B_R_O],
                                          bp[B_L_O], bp[B_C_O])
        for c in range(12):
            vj[k, VJ_INNER + c] = ri[c]
            vj[k, VJ_OUTER + c] = ro[c]
        torque_partials(xj, yj, xr, yr, om, omr, ri[_FX], ri[_FY], ro[_FX], ro[_FY], bp, vj[k],
                        VJ_TORQUE)


@njit(cache=True, inline="always")
def _journal(V, px, py, nm, tmp):
    """tmp[T_XJ..T_VYJ] (rows 0-3) = Φ_x, Φ_y rows applied to the directions' η and η̇."""
    nc = V.shape[1]
    for r in range(4):
        for c in range(nc):
            tmp[r, c] = 0.0
    for i in range(nm):
        a = px[i]
        b = py[i]
        for c in range(nc):
            e = V[i, c]
            v = V[nm + i, c]
            tmp[T_XJ, c] += a * e
            tmp[T_YJ, c] += b * e
            tmp[T_VXJ, c] += a * v
            tmp[T_VYJ, c] += b * v


@njit(cache=True, inline="always")
def _nz(gi, mm, nm, stride):
    """The first mm' ≥ mm (in steps of stride) with gi[mm'] ≠ 0, else nm or more."""
    while mm < nm and gi[mm] == 0.0:
        mm += stride
    return mm


@njit(cache=True, inline="always")
def _gyro_row(V, dE, gi, r, m0, nm, stride, om):
    """dE[r] −= Ω g_mm V[n_m + mm] for the nonzero g_mm = gi[mm] (mm = m0, m0 + stride, ...) in
    order, four terms per pass over the columns (each element's subtractions unchanged)."""
    d = dE[r]
    j0 = _nz(gi, m0, nm, stride)
    while j0 < nm:
        j1 = _nz(gi, j0 + stride, nm, stride)
        j2 = _nz(gi, j1 + stride, nm, stride) if j1 < nm else nm
        j3 = _nz(gi, j2 + stride, nm, stride) if j2 < nm else nm
        v0 = V[nm + j0]
        a0 = om * gi[j0]
        if j3 < nm:
            v1, v2, v3 = V[nm + j1], V[nm + j2], V[nm + j3]
            a1, a2, a3 = om * gi[j1], om * gi[j2], om * gi[j3]
            for c in range(d.shape[0]):
                d[c] = (((d[c] - a0 * v0[c]) - a1 * v1[c]) - a2 * v2[c]) - a3 * v3[c]
            j0 = _nz(gi, j3 + stride, nm, stride)
        else:
            for c in range(d.shape[0]):
                d[c] -= a0 * v0[c]
            j0 = j1


@njit(cache=True, _nrt=False)
def jvp(V, dE, dI, om, dom, m, vj, tmp, tj, in_stage):
    """dE = J_E V and dI = J_I V ((n, nc) each) at the state whose film Jacobians are vj
    (`film_jacobians`); om, dom: Ω (rad/s), Ω̇ (rad/s²). ``in_stage`` (an implicit stage of
    `_tangent_step`): each ring's journal rows of V are in tj[k] already (`implicit_solve`'s) and
    dI is not wanted (left as it is); else the journal rows go through tmp."""
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    fixed = m.ipar[P_FIXED_RATIO]
    imp = m.ipar[P_IMPLICIT]
    o_s = 2 * nm + 4 * nr
    nc = V.shape[1]
    for i in range(nm, 2 * nm):
        for c in range(nc):
            dE[i, c] = 0.0                               # the modal load, accumulated below
    for k in range(nr):
        bp = m.bpar[k]
        px = m.phib[k, 0]
        py = m.phib[k, 1]
        if in_stage:
            jt = tj[k]
        else:
            _journal(V, px, py, nm, tmp)
            jt = tmp
        j = 2 * nm + 4 * k
        q = vj[k]
        ii = VJ_INNER
        oo = VJ_OUTER
        t = VJ_TORQUE
        imr = 1.0 / bp[B_MASS]
        iin = 1.0 / bp[B_INERTIA]
        # the coefficients as scalars (loaded once, not per column)
        ixx, ixy, ivxx, ivxy, iwx = q[ii + _XX], q[ii + _XY], q[ii + _VXX], q[ii + _VXY], q[ii + _WX]
        iyx, iyy, ivyx, ivyy, iwy = q[ii + _YX], q[ii + _YY], q[ii + _VYX], q[ii + _VYY], q[ii + _WY]
        oxx, oxy, ovxx, ovxy, owx = q[oo + _XX], q[oo + _XY], q[oo + _VXX], q[oo + _VXY], q[oo + _WX]
        oyx, oyy, ovyx, ovyy, owy = q[oo + _YX], q[oo + _YY], q[oo + _VYX], q[oo + _VYY], q[oo + _WY]
        txj, tyj, txr, tyr, tw_ = q[t + TQ_XJ], q[t + TQ_YJ], q[t + TQ_XR], q[t + TQ_YR], q[t + TQ_W]
        tfix, tfiy, tfox, tfoy = q[t + TQ_FIX], q[t + TQ_FIY], q[t + TQ_FOX], q[t + TQ_FOY]
        for c in range(nc):
            dxr = V[j, c]
            dyr = V[j + 1, c]
            dvxr = V[j + 2, c]
            dvyr = V[j + 3, c]
            dxj = jt[T_XJ, c]
            dyj = jt[T_YJ, c]
            dw = 0.0 if fixed else V[o_s + k, c]
            rx = dxj - dxr
            ry = dyj - dyr
            rvx = jt[T_VXJ, c] - dvxr
            rvy = jt[T_VYJ, c] - dvyr
            dfix = ixx * rx + ixy * ry + ivxx * rvx + ivxy * rvy + iwx * dw
            dfiy = iyx * rx + iyy * ry + ivyx * rvx + ivyy * rvy + iwy * dw
            dfox = oxx * dxr + oxy * dyr + ovxx * dvxr + ovxy * dvyr + owx * dw
            dfoy = oyx * dxr + oyy * dyr + ovyx * dvxr + ovyy * dvyr + owy * dw
            tmp[T_FIX, c] = dfix
            tmp[T_FIY, c] = dfiy
            dE[j, c] = 0.0
            dE[j + 1, c] = 0.0
            dE[j + 2, c] = 0.0
            dE[j + 3, c] = 0.0
            if not in_stage:
                dI[j, c] = dvxr
                dI[j + 1, c] = dvyr
                dI[j + 2, c] = (dfox - dfix) * imr
                dI[j + 3, c] = (dfoy - dfiy) * imr
                dI[o_s + k, c] = 0.0
            if fixed:
                dE[o_s + k, c] = 0.0
            else:
                dE[o_s + k, c] = (txj * dxj + tyj * dyj + txr * dxr + tyr * dyr + tw_ * dw + tfix * dfix
                                  + tfiy * dfiy + tfox * dfox + tfoy * dfoy) * iin
        for i in range(nm):
            a = px[i]
            b = py[i]
            for c in range(nc):
                dE[nm + i, c] += a * tmp[T_FIX, c] + b * tmp[T_FIY, c]
    for bb in range(m.ipar[P_NL]):
        px = m.phil[bb, 0]
        py = m.phil[bb, 1]
        _journal(V, px, py, nm, tmp)
        lp = m.lpar[bb]
        for c in range(nc):
            dx = tmp[T_XJ, c]
            dy = tmp[T_YJ, c]
            dvx = tmp[T_VXJ, c]
            dvy = tmp[T_VYJ, c]
            tmp[T_FIX, c] = -(lp[L_K] * dx + lp[L_K + 1] * dy + lp[L_C] * dvx + lp[L_C + 1] * dvy)
            tmp[T_FIY, c] = -(lp[L_K + 2] * dx + lp[L_K + 3] * dy + lp[L_C + 2] * dvx + lp[L_C + 3] * dvy)
        for i in range(nm):
            a = px[i]
            b = py[i]
            for c in range(nc):
                dE[nm + i, c] += a * tmp[T_FIX, c] + b * tmp[T_FIY, c]
    stride = 2 if m.ipar[P_CROSS_ONLY] else 1
    damped = m.ipar[P_DAMPED]
    for i in range(nm):
        m0 = (1 - i % 2) if stride == 2 else 0
        if dom == 0.0:                         # constant speed: the gyroscopic terms four at a time
            _gyro_row(V, dE, m.gm[i], nm + i, m0, nm, stride, om)
        for mm in range(m0 if dom != 0.0 else nm, nm, stride):
            g = m.gm[i, mm]
            if g != 0.0:
                og = om * g
                dg = dom * g
                if dg == 0.0:                  # constant speed: the term vanishes exactly
                    for c in range(nc):
                        dE[nm + i, c] -= og * V[nm + mm, c]
                else:
                    for c in range(nc):
                        dE[nm + i, c] -= og * V[nm + mm, c] + dg * V[mm, c]
        if damped:
            for mm in range(nm):
                co = m.coff[i, mm]
                if co != 0.0:
                    for c in range(nc):
                        dE[nm + i, c] -= co * V[nm + mm, c]
        lam = m.lam[i]
        cd = m.cdiag[i]
        if imp:
            for c in range(nc):
                dE[i, c] = 0.0
            if not in_stage:
                for c in range(nc):
                    dI[i, c] = V[nm + i, c]
                    dI[nm + i, c] = -lam * V[i, c] - cd * V[nm + i, c]
        else:
            for c in range(nc):
                dE[i, c] = V[nm + i, c]
                dE[nm + i, c] += -lam * V[i, c] - cd * V[nm + i, c]
            if not in_stage:
                for c in range(nc):
                    dI[i, c] = 0.0
                    dI[nm + i, c] = 0.0


@njit(cache=True, _nrt=False)
def speed_forcing(z, m, vj, dE, dI, pc, with_i):
    """Add ∂f_E/∂Ω (and with_i ∂f_I/∂Ω; per rad/s) at state z (film Jacobians vj) to column pc of
    dE (dI): the gyroscopic term and the films' dependence on the shaft speed (through Ω_r = ratio
    Ω when fixed). The model without unbalance (the callers check)."""
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    fixed = m.ipar[P_FIXED_RATIO]
    o_s = 2 * nm + 4 * nr
    stride = 2 if m.ipar[P_CROSS_ONLY] else 1
    for i in range(nm):
        m0 = (1 - i % 2) if stride == 2 else 0
        acc = 0.0
        for mm in range(m0, nm, stride):
            acc += m.gm[i, mm] * z[nm + mm]
        dE[nm + i, pc] -= acc
    for k in range(nr):
        bp = m.bpar[k]
        q = vj[k]
        wi = 1.0 + bp[B_RATIO] if fixed else 1.0          # ∂(Ω + Ω_r)/∂Ω
        wo = bp[B_RATIO] if fixed else 0.0                # ∂Ω_r/∂Ω
        fix = q[VJ_INNER + _WX] * wi
        fiy = q[VJ_INNER + _WY] * wi
        fox = q[VJ_OUTER + _WX] * wo
        foy = q[VJ_OUTER + _WY] * wo
        px = m.phib[k, 0]
        py = m.phib[k, 1]
        for i in range(nm):
            dE[nm + i, pc] += px[i] * fix + py[i] * fiy
        j = 2 * nm + 4 * k
        if with_i:
            dI[j + 2, pc] += (fox - fix) / bp[B_MASS]
            dI[j + 3, pc] += (foy - fiy) / bp[B_MASS]
        if not fixed:
            t = VJ_TORQUE
            dE[o_s + k, pc] += (q[t + TQ_OM] + q[t + TQ_FIX] * fix + q[t + TQ_FIY] * fiy + q[t + TQ_FOX] * fox
                                + q[t + TQ_FOY] * foy) / bp[B_INERTIA]


@njit(cache=True, _nrt=False)
def implicit_solve(dA, dZ, g, m, vj, tj, pc):
    """dZ solving dZ = dA + g J_I dZ ((n, nc); g = hγ, s) at the stage whose film Jacobians are
    vj: the modes in closed form, then each ring's position from its 2 × 2 Newton matrix; each
    ring's journal rows of dZ into tj[k] (for `jvp`). Column pc ≥ 0 (the speed's): dZ = dA +
    g (J_I dZ + ∂f_I/∂Ω) (`speed_forcing`; its rows of the modes are zero)."""
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    fixed = m.ipar[P_FIXED_RATIO]
    o_s = 2 * nm + 4 * nr
    n = o_s + nr
    nc = dA.shape[1]
    imp = m.ipar[P_IMPLICIT]
    for i in range(0 if not imp else o_s, n):     # rows not solved below (ring rows are, all four)
        if i < 2 * nm or i >= o_s:
            for c in range(nc):
                dZ[i, c] = dA[i, c]
    if imp:
        for i in range(nm):
            w2 = m.lam[i]
            cd = m.cdiag[i]
            iden = 1.0 / (1.0 + g * cd + g * g * w2)
            i1 = 1.0 / (1.0 + g * cd)
            for c in range(nc):
                e = ((1.0 + g * cd) * dA[i, c] + g * dA[nm + i, c]) * iden
                dZ[i, c] = e
                dZ[nm + i, c] = (dA[nm + i, c] - g * w2 * e) * i1
    ig = 1.0 / g
    for k in range(nr):
        mr = m.bpar[k, B_MASS]
        tmp = tj[k]
        _journal(dZ, m.phib[k, 0], m.phib[k, 1], nm, tmp)
        j = 2 * nm + 4 * k
        q = vj[k]
        bi = VJ_INNER
        bo = VJ_OUTER
        # ∂a/∂p, ∂a/∂v (× m_r)
        pxx = q[bo + _XX] + q[bi + _XX]
        pxy = q[bo + _XY] + q[bi + _XY]
        pyx = q[bo + _YX] + q[bi + _YX]
        pyy = q[bo + _YY] + q[bi + _YY]
        vxx = q[bo + _VXX] + q[bi + _VXX]
        vxy = q[bo + _VXY] + q[bi + _VXY]
        vyx = q[bo + _VYX] + q[bi + _VYX]
        vyy = q[bo + _VYY] + q[bi + _VYY]
        g2 = g * g / mr
        g1 = g / mr
        # (I − g² A_p − g A_v) dp = dA_p + g dA_v − g A_v dA_p + g² c
        axx = 1.0 - g2 * pxx - g1 * vxx
        axy = -g2 * pxy - g1 * vxy
        ayx = -g2 * pyx - g1 * vyx
        ayy = 1.0 - g2 * pyy - g1 * vyy
        idet = 1.0 / (axx * ayy - axy * ayx)
        wx = q[bo + _WX] - q[bi + _WX]
        wy = q[bo + _WY] - q[bi + _WY]
        ixx, ixy, ivxx, ivxy = q[bi + _XX], q[bi + _XY], q[bi + _VXX], q[bi + _VXY]
        iyx, iyy, ivyx, ivyy = q[bi + _YX], q[bi + _YY], q[bi + _VYX], q[bi + _VYY]
        for c in range(nc):
            dxj = tmp[T_XJ, c]
            dyj = tmp[T_YJ, c]
            dvxj = tmp[T_VXJ, c]
            dvyj = tmp[T_VYJ, c]
            dw = 0.0 if fixed else dZ[o_s + k, c]
            # known part of the ring acceleration (× m_r): journal motion and ring speed
            cx = -(ixx * dxj + ixy * dyj + ivxx * dvxj + ivxy * dvyj) + wx * dw
            cy = -(iyx * dxj + iyy * dyj + ivyx * dvxj + ivyy * dvyj) + wy * dw
            ap_x = dA[j, c]
            ap_y = dA[j + 1, c]
            rx = ap_x + g * dA[j + 2, c] - g1 * (vxx * ap_x + vxy * ap_y) + g2 * cx
            ry = ap_y + g * dA[j + 3, c] - g1 * (vyx * ap_x + vyy * ap_y) + g2 * cy
            dpx = (ayy * rx - axy * ry) * idet
            dpy = (axx * ry - ayx * rx) * idet
            dZ[j, c] = dpx
            dZ[j + 1, c] = dpy
            dZ[j + 2, c] = (dpx - ap_x) * ig
            dZ[j + 3, c] = (dpy - ap_y) * ig
        if pc >= 0:
            # the speed's forcing of the ring acceleration (× m_r), by superposition
            wi = 1.0 + m.bpar[k, B_RATIO] if fixed else 1.0
            wo = m.bpar[k, B_RATIO] if fixed else 0.0
            fx = q[bo + _WX] * wo - q[bi + _WX] * wi
            fy = q[bo + _WY] * wo - q[bi + _WY] * wi
            dpx = (ayy * fx - axy * fy) * idet * g2
            dpy = (axx * fy - ayx * fx) * idet * g2
            dZ[j, pc] += dpx
            dZ[j + 1, pc] += dpy
            dZ[j + 2, pc] += dpx * ig
            dZ[j + 3, pc] += dpy * ig


@njit(cache=True, inline="always")
def _run_end(r0, n, e0, i0, nm, o_s):
    """End of the run of rows from r0 of constant membership in the J_E rows [e0, 2 n_m) ∪ [o_s, n)
    and the J_I rows [i0, o_s): the next of those bounds (`_tangent_step`)."""
    r1 = n
    for bd in (e0, i0, 2 * nm, o_s):
        if r0 < bd < r1:
            r1 = bd
    return r1


@njit(cache=True, inline="always")
def _stage_sum(dA, V, dKE, dKI, lo, hi_, h, ae, ai, si, in_e, in_i):
    """dA[lo:hi_] = V + h Σ_{j<si} (ae_j dKE_j + ai_j dKI_j) over flat elements of one run of rows
    (in_e, in_i: its membership): dA = V, then += each nonzero term in the tableau's order."""
    d = dA[lo:hi_]
    v = V[lo:hi_]
    for k in range(d.shape[0]):
        d[k] = v[k]
    for sj in range(si):
        he = h * ae[sj] if in_e else 0.0
        hi = h * ai[sj] if in_i else 0.0
        ke = dKE[sj, lo:hi_]
        ki = dKI[sj, lo:hi_]
        if he != 0.0 and hi != 0.0:
            for k in range(d.shape[0]):
                d[k] += he * ke[k] + hi * ki[k]
        elif he != 0.0:
            for k in range(d.shape[0]):
                d[k] += he * ke[k]
        elif hi != 0.0:
            for k in range(d.shape[0]):
                d[k] += hi * ki[k]


@njit(cache=True, _nrt=False)
def _tangent_step(t, h, y0, V, tab, gamma, m, prof, tw, w, pc):
    """V ← (∂y1/∂y0) V ((n, nc)) for the step (t, h) from y0 whose stage derivatives are w.KE, w.KI;
    column pc ≥ 0: V[:, pc] ← (∂y1/∂y0) V[:, pc] + ∂y1/∂Ω (rad/s).

    Sums run only over the rows where a stage derivative can be nonzero (`jvp`: implicit modes
    give J_E rows of the modal velocities and ring spins, J_I the others but the spins; explicit
    modes J_E the modes and spins, J_I the rings) and the tableau's nonzero entries, each element's
    terms in the tableau's order: the arithmetic of the full sums, without their exact zeros. The
    sums over the stages (dA, the update of V) take each run of rows of the same membership
    (`_run_end`) as one flat loop over its elements, a term at a time."""
    n = y0.shape[0]
    nc = V.shape[1]
    s = tab.b.shape[0]
    nm = m.ipar[P_NM]
    o_s = 2 * nm + 4 * m.ipar[P_NR]
    imp = m.ipar[P_IMPLICIT]
    e0 = nm if imp else 0          # J_E rows [e0, 2 n_m) and [o_s, n)
    i0 = 0 if imp else 2 * nm      # J_I rows [i0, o_s)
    ae, ai, b = tab.ae, tab.ai, tab.b
    zs, dKE, dKI, dA, dZ, vj, tmp, tj = tw.zs, tw.dKE, tw.dKI, tw.dA, tw.dZ, tw.vj, tw.tmp, tw.tj
    Vf = V.reshape(n * nc)           # flat views: a run of rows is a contiguous run of elements
    dAf = dA.reshape(n * nc)
    dZf = dZ.reshape(n * nc)
    dKEf = dKE.reshape(s, dKE.shape[1] * nc)
    dKIf = dKI.reshape(s, dKE.shape[1] * nc)
    g = h * gamma
    ig = 1.0 / g
    for si in range(s):
        # the stage value (as stepper_kernels._stage builds it)
        for i in range(n):
            a = y0[i]
            for sj in range(si):
                a += h * (ae[si, sj] * w.KE[sj, i] + ai[si, sj] * w.KI[sj, i])
            zs[si, i] = a + (g * w.KI[si, i] if si > 0 else 0.0)
        om, dom, _ = speed_at(t + tab.c[si] * h, prof.tp, prof.wp, prof.php)
        film_jacobians(zs[si], om, m, vj)
        if si == 0:
            jvp(V, dKE[0], dKI[0], om, dom, m, vj, tmp, tj, False)
            if pc >= 0:
                speed_forcing(zs[0], m, vj, dKE[0], dKI[0], pc, True)
            continue
        r0 = 0
        while r0 < n:
            r1 = _run_end(r0, n, e0, i0, nm, o_s)
            _stage_sum(dAf, Vf, dKEf, dKIf, r0 * nc, r1 * nc, h, ae[si], ai[si], si,
                       (e0 <= r0 < 2 * nm) or r0 >= o_s, i0 <= r0 < o_s)
            r0 = r1
        implicit_solve(dA, dZ, g, m, vj, tj, pc)
        jvp(dZ, dKE[si], tw.dI, om, dom, m, vj, tmp, tj, True)
        if pc >= 0:
            speed_forcing(zs[si], m, vj, dKE[si], tw.dI, pc, False)
        ki = dKIf[si, i0 * nc:o_s * nc]
        za = dZf[i0 * nc:o_s * nc]
        aa = dAf[i0 * nc:o_s * nc]
        for k in range(ki.shape[0]):
            ki[k] = (za[k] - aa[k]) * ig
    r0 = 0
    while r0 < n:
        r1 = _run_end(r0, n, e0, i0, nm, o_s)
        in_e = (e0 <= r0 < 2 * nm) or r0 >= o_s
        in_i = i0 <= r0 < o_s
        for sj in range(s):
            hb = h * b[sj]
            if hb == 0.0:
                continue
            ke = dKEf[sj, r0 * nc:r1 * nc]
            ki = dKIf[sj, r0 * nc:r1 * nc]
            v = Vf[r0 * nc:r1 * nc]
            if in_e and in_i:
                for k in range(v.shape[0]):
                    v[k] += hb * (ke[k] + ki[k])
            elif in_e:
                for k in range(v.shape[0]):
                    v[k] += hb * ke[k]
            elif in_i:
                for k in range(v.shape[0]):
                    v[k] += hb * ki[k]
        r0 = r1


@njit(cache=True, _nrt=False)
def advance_tangent(t_end, h_fixed, st, y, f0, tab, ctl, m, prof, fdm, rec, w, V, tw, pc):
    """Integrate from st[ST_T] to t_end in fixed steps of h_fixed (s), one `advance` call per step,
    carrying the directions V (n, nc; one a column; in tw.V meanwhile) along: on return
    V = (∂y(t_end)/∂y(t0)) V; column pc ≥ 0 (zero at the start) then holds ∂y(t_end)/∂Ω (per rad/s
    of the constant shaft speed; no unbalance). Returns advance's status (V then holds the
    directions at the start of the failed step)."""
    n = y.shape[0]
    W = tw.V
    for i in range(n):
        for c in range(V.shape[1]):
            W[i, c] = V[i, c]
    status = OK
    while st[ST_T] < t_end:
        t = st[ST_T]
        t_step = t + h_fixed
        if t_step >= t_end * (1.0 - 1e-15):
            t_step = t_end
        for i in range(n):
            tw.y0[i] = y[i]
        status = advance(t_step, st, y, f0, tab, ctl, m, prof, fdm, rec, w)
        if status != OK:
            break
        _tangent_step(t, t_step - t, tw.y0, W, tab, ctl.gamma, m, prof, tw, w, pc)
    for i in range(n):
        for c in range(V.shape[1]):
            V[i, c] = W[i, c]
    return status


@njit(cache=True)
def jacobians(z, t, m, prof, JE, JI, vj, tmp):
    """Dense J_E = ∂f_E/∂y and J_I = ∂f_I/∂y (n, n) at state z and time t (for checks); tmp (NT, n)."""
    n = z.shape[0]
    om, dom, _ = speed_at(t, prof.tp, prof.wp, prof.php)
    film_jacobians(z, om, m, vj)
    V = np.eye(n)
    jvp(V, JE, JI, om, dom, m, vj, tmp, np.zeros((1, 4, n)), False)
