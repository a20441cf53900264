"""Numba kernel of the implicit journals: one Newton solve on every journal and ring together.

With light journals (the peer's Jeffcott rotor: 5 g journals, linearised film eigenvalue about
−3e6 1/s) the inner-film forces on the shaft are stiff, and the explicit part of the IMEX split
holds the step to a few µs. ``SolverSettings(implicit_journals=True)`` moves them into the implicit
part: the inner-film load Φ_Jᵀ F on the modes joins the diagonal modal terms, so a stage solves

    η = a_η + g η̇,   η̇ = a_v + g (−Λ η − c η̇ + Φ_Jᵀ F_in(q, q̇, p, ṗ)),   q = Φ_J η,

with each ring's translation as before. The modal rows have the closed form
η = e + g² D Φ_Jᵀ F, η̇ = v₀ + g D Φ_Jᵀ F (D = diag 1/(1 + g c + g² ω²); e, v₀ the rows without
film load), hence q = q₀ + g B F and q̇ = q̇₀ + (q − q₀)/g with the mobility B = g Φ_J D Φ_Jᵀ
(2n_r × 2n_r, it couples the journals of all bearings through the modes). The unknowns are the
journal and ring positions u = (q, p) (4 n_r): residuals

    R_q = q − q₀ − g B F_in,    R_p = ṗ − a_v − g ((F_out − F_in)/m_r − g ŷ)     (each ring)

and Newton with the analytic short-bearing Jacobians (J = ∂F/∂x + ∂F/∂ẋ / g), the 4n_r system
solved by Gaussian elimination with partial pivoting. Convergence as the ring solve of
`film_kernels` (update below tol, the quadratic test after one update, the
contraction-rate test). Short-bearing films only.
"""
from __future__ import annotations

import math

from numba import njit

from frbenv.films.short import short_bearing_force_jacobian
from frbenv.nonlinear.film_kernels import _contact_distance
from frbenv.nonlinear.layout import (B_C_I, B_C_O, B_L_I, B_L_O, B_MASS, B_MU_I, B_MU_O, B_R_I,
                                     B_R_O, B_RATIO, D_FX, D_FY, D_VXX, D_VXY, D_VYX, D_VYY, D_XX,
                                     D_XY, D_YX, D_YY, FC_IX, FC_IY, FC_OX, FC_OY, JV_BASE, JV_CUR,
                                     JV_OMR, JV_RES, JV_VBASE, ND)


@njit(cache=True, inline="always")
def _solve(a, b, n):
    """Solve a x = b in place (x into b) by Gaussian elimination with partial pivoting; False if
    singular."""
    for c in range(n):
        piv = c
        best = abs(a[c, c])
        for r in range(c + 1, n):
            if abs(a[r, c]) > best:
                best = abs(a[r, c])
                piv = r
        if best == 0.0 or not math.isfinite(best):
            return False
        if piv != c:
            for k in range(n):
                tmp = a[c, k]
                a[c, k] = a[piv, k]
                a[piv, k] = tmp
            tmp = b[c]
            b[c] = b[piv]
            b[piv] = tmp
        inv = 1.0 / a[c, c]
        for r in range(c + 1, n):
            f = a[r, c] * inv
            if f != 0.0:
                for k in range(c + 1, n):
                    a[r, k] -= f * a[c, k]
                b[r] -= f * b[c]
    for c in range(n - 1, -1, -1):
        s = b[c]
        for k in range(c + 1, n):
            s -= a[c, k] * b[k]
        b[c] = s / a[c, c]
    return True


@njit(cache=True, inline="always")
def _films(jv, jf, ig, nr, om, omr_of, bpar):
    """Both films of every ring at the iterate jv[:, JV_CUR] (journals q, then rings p) into
    jf[k, 0:ND] (inner, force on the journal) and jf[k, ND:2ND] (outer, force on the ring)."""
    for k in range(nr):
        bp = bpar[k]
        qx = jv[2 * k, JV_CUR]
        qy = jv[2 * k + 1, JV_CUR]
        px = jv[2 * nr + 2 * k, JV_CUR]
        py = jv[2 * nr + 2 * k + 1, JV_CUR]
        vqx = jv[2 * k, JV_VBASE] + (qx - jv[2 * k, JV_BASE]) * ig
        vqy = jv[2 * k + 1, JV_VBASE] + (qy - jv[2 * k + 1, JV_BASE]) * ig
        vpx = (px - jv[2 * nr + 2 * k, JV_BASE]) * ig
        vpy = (py - jv[2 * nr + 2 * k + 1, JV_BASE]) * ig
        omr = omr_of[k]
        ri = short_bearing_force_jacobian(qx - px, qy - py, vqx - vpx, vqy - vpy, om, omr,
                                          bp[B_MU_I], bp[B_R_I], bp[B_L_I], bp[B_C_I])
        ro = short_bearing_force_jacobian(px, py, vpx, vpy, omr, 0.0, bp[B_MU_O], bp[B_R_O],
                                          bp[B_L_O], bp[B_C_O])
        for m in range(ND):
            jf[k, m] = ri[m]
            jf[k, ND + m] = ro[m]


@njit(cache=True)
def journals_newton(z, a, g, nm, nr, om, fixed, m, grav, tol, maxit, jb, jm, jv, jf, fcache):
    """The implicit stage of all journals and rings (module docstring).

    On entry z holds the modal rows without film load (closed form of the stage) and each ring's
    predictor; ``a`` the explicit part of the stage value. On success z holds the stage value of
    the modes and rings, fcache[k] the film forces of ring k (to first order at the solution);
    returns the iteration count, −1 if not converged within ``maxit``. Work arrays: jb (2n_r,
    2n_r) mobility, jm (4n_r, 4n_r) Newton matrix, jv (4n_r, NJV) vectors, jf (n_r, NJF) films.
    """
    lam = m.lam
    cdiag = m.cdiag
    phib = m.phib
    bpar = m.bpar
    o_r = 2 * nm
    o_s = 2 * nm + 4 * nr
    nj = 2 * nr
    nu = 4 * nr
    ig = 1.0 / g
    # mobility B = g Φ_J D Φ_Jᵀ and the journal states of the film-free modal rows
    for r in range(nj):
        pr = phib[r // 2, r % 2]
        for c in range(r, nj):
            pc = phib[c // 2, c % 2]
            s = 0.0
            for i in range(nm):
                s += pr[i] * pc[i] / (1.0 + g * cdiag[i] + g * g * lam[i])
            jb[r, c] = g * s
            jb[c, r] = g * s
        q0 = 0.0
        qd0 = 0.0
        for i in range(nm):
            q0 += pr[i] * z[i]
            qd0 += pr[i] * z[nm + i]
        jv[r, JV_BASE] = q0
        jv[r, JV_VBASE] = qd0
    # predictor of the journals: q₀ + g B F with the inner-film forces of the last solve
    for r in range(nj):
        s = 0.0
        for c in range(nj):
            s += jb[r, c] * fcache[c // 2, FC_IX + c % 2]
        jv[r, JV_CUR] = jv[r, JV_BASE] + g * s
    omr_of = jv[:nr, JV_OMR]          # scratch: ring speeds (the explicit stage value)
    for k in range(nr):
        j = o_r + 4 * k
        jv[nj + 2 * k, JV_BASE] = a[j]
        jv[nj + 2 * k + 1, JV_BASE] = a[j + 1]
        jv[nj + 2 * k, JV_VBASE] = a[j + 2]
        jv[nj + 2 * k + 1, JV_VBASE] = a[j + 3]
        jv[nj + 2 * k, JV_CUR] = z[j]
        jv[nj + 2 * k + 1, JV_CUR] = z[j + 1]
        omr_of[k] = bpar[k, B_RATIO] * om if fixed else z[o_s + k]
    dprev = 0.0
    for it in range(maxit):
        _films(jv, jf, ig, nr, om, omr_of, bpar)
        # residuals and Newton matrix
        for r in range(nu):
            for c in range(nu):
                jm[r, c] = 0.0
        for r in range(nj):
            s = 0.0
            for c in range(nj):
                s += jb[r, c] * jf[c // 2, D_FX + c % 2]
            jv[r, JV_RES] = -(jv[r, JV_CUR] - jv[r, JV_BASE] - g * s)
            jm[r, r] = 1.0
        for k in range(nr):
            ri = jf[k, 0:ND]
            ro = jf[k, ND:2 * ND]
            mr = bpar[k, B_MASS]
            # J = ∂F/∂x + ∂F/∂ẋ / g of the inner (relative coordinates) and outer film
            i00 = ri[D_XX] + ri[D_VXX] * ig
            i01 = ri[D_XY] + ri[D_VXY] * ig
            i10 = ri[D_YX] + ri[D_VYX] * ig
            i11 = ri[D_YY] + ri[D_VYY] * ig
            o00 = ro[D_XX] + ro[D_VXX] * ig
            o01 = ro[D_XY] + ro[D_VXY] * ig
            o10 = ro[D_YX] + ro[D_VYX] * ig
            o11 = ro[D_YY] + ro[D_VYY] * ig
            cq = 2 * k
            cp = nj + 2 * k
            for r in range(nj):
                b0 = jb[r, cq]
                b1 = jb[r, cq + 1]
                d0 = g * (b0 * i00 + b1 * i10)
                d1 = g * (b0 * i01 + b1 * i11)
                jm[r, cq] -= d0
                jm[r, cq + 1] -= d1
                jm[r, cp] += d0
                jm[r, cp + 1] += d1
            # ring rows: R_p = ṗ − a_v − g ((F_out − F_in)/m − g ŷ)
            px = jv[cp, JV_CUR]
            py = jv[cp + 1, JV_CUR]
            vx = (px - jv[cp, JV_BASE]) * ig
            vy = (py - jv[cp + 1, JV_BASE]) * ig
            ax = (ro[D_FX] - ri[D_FX]) / mr
            ay = (ro[D_FY] - ri[D_FY]) / mr - grav
            jv[cp, JV_RES] = -(vx - jv[cp, JV_VBASE] - g * ax)
            jv[cp + 1, JV_RES] = -(vy - jv[cp + 1, JV_VBASE] - g * ay)
            gm = g / mr
            jm[cp, cq] = gm * i00
            jm[cp, cq + 1] = gm * i01
            jm[cp + 1, cq] = gm * i10
            jm[cp + 1, cq + 1] = gm * i11
            jm[cp, cp] = ig - gm * (o00 + i00)
            jm[cp, cp + 1] = -gm * (o01 + i01)
            jm[cp + 1, cp] = -gm * (o10 + i10)
            jm[cp + 1, cp + 1] = ig - gm * (o11 + i11)
        # solve (the right-hand side in column JV_RES becomes the update)
        rhs = jv[:, JV_RES]
        if not _solve(jm, rhs, nu):
            return -1
        dn = 0.0
        for r in range(nu):
            jv[r, JV_CUR] += rhs[r]
            if not math.isfinite(jv[r, JV_CUR]):
                return -1
            dn = max(dn, abs(rhs[r]))
        conv = dn <= tol
        if not conv and it == 0:
            delta = math.inf
            for k in range(nr):
                delta = min(delta, _contact_distance(jv[2 * k, JV_CUR], jv[2 * k + 1, JV_CUR],
                                                     jv[nj + 2 * k, JV_CUR],
                                                     jv[nj + 2 * k + 1, JV_CUR], bpar[k]))
            conv = dn * dn <= tol * delta
        if not conv and it > 0:
            rate = dn / dprev
            conv = rate < 1.0 and rate / (1.0 - rate) * dn <= tol
        dprev = dn
        if conv:
            _accept(z, jv, jf, g, ig, nm, nr, lam, cdiag, phib, fcache)
            return it + 1
    return -1


@njit(cache=True, inline="always")
def _accept(z, jv, jf, g, ig, nm, nr, lam, cdiag, phib, fcache):
    """Converged: film forces to first order at the updated iterate (the last update is in
    jv[:, JV_RES]) into fcache, the stage values of the rings and modes into z."""
    nj = 2 * nr
    o_r = 2 * nm
    for k in range(nr):
        ri = jf[k, 0:ND]
        ro = jf[k, ND:2 * ND]
        dqx = jv[2 * k, JV_RES]
        dqy = jv[2 * k + 1, JV_RES]
        dpx = jv[nj + 2 * k, JV_RES]
        dpy = jv[nj + 2 * k + 1, JV_RES]
        rx = dqx - dpx
        ry = dqy - dpy
        fcache[k, FC_IX] = (ri[D_FX] + ri[D_XX] * rx + ri[D_XY] * ry
                            + (ri[D_VXX] * rx + ri[D_VXY] * ry) * ig)
        fcache[k, FC_IY] = (ri[D_FY] + ri[D_YX] * rx + ri[D_YY] * ry
                            + (ri[D_VYX] * rx + ri[D_VYY] * ry) * ig)
        fcache[k, FC_OX] = (ro[D_FX] + ro[D_XX] * dpx + ro[D_XY] * dpy
                            + (ro[D_VXX] * dpx + ro[D_VXY] * dpy) * ig)
        fcache[k, FC_OY] = (ro[D_FY] + ro[D_YX] * dpx + ro[D_YY] * dpy
                            + (ro[D_VYX] * dpx + ro[D_VYY] * dpy) * ig)
        j = o_r + 4 * k
        px = jv[nj + 2 * k, JV_CUR]
        py = jv[nj + 2 * k + 1, JV_CUR]
        z[j] = px
        z[j + 1] = py
        z[j + 2] = (px - jv[nj + 2 * k, JV_BASE]) * ig
        z[j + 3] = (py - jv[nj + 2 * k + 1, JV_BASE]) * ig
    # modes: η = e + g² D Φ_Jᵀ F, η̇ = v₀ + g D Φ_Jᵀ F (z holds e, v₀)
    for i in range(nm):
        s = 0.0
        for k in range(nr):
            s += phib[k, 0, i] * fcache[k, FC_IX] + phib[k, 1, i] * fcache[k, FC_IY]
        gd = g * s / (1.0 + g * cdiag[i] + g * g * lam[i])
        z[i] += g * gd
        z[nm + i] += gd
