"""Numba kernels of the run-up's right-hand side: speed profile, f_E and f_I, the full rhs.

State y (`frbenv.nonlinear.layout`, docs/architecture.md for the DOF order). Equations
(docs/validation.md §6, `frbenv.rotor`):

    η̈ + (C_m + Ω G_m) η̇ + (Λ + Ω̇ G_m) η = Φᵀ (f_grav + f_unb + f_lin + Σ F_inner)
    m_r r̈ = F_outer(r, ṙ; Ω_r) − F_inner(j − r, j̇ − ṙ; Ω, Ω_r) − m_r g ŷ      (each ring)
    I_r Ω̇_r = T_bearing,inner + T_journal,outer                                (each ring)

Additive split f = f_E + f_I (Kennedy & Carpenter 2003): f_I holds the ring translations (solved
by `frbenv.nonlinear.film_kernels`) and, optionally, the diagonal modal part (η̇ and
−Λη − c η̇); everything else is explicit.

`derivs` is compiled without numba's reference counting (``_nrt=False``; it allocates
nothing): its named-tuple arguments would otherwise cost an incref/decref of every member array
per call (see `frbenv.nonlinear.stepper_kernels`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from frbenv.nonlinear.film_kernels import fdm_pair_any, film_pair, journal_state, ring_torque
from frbenv.nonlinear.layout import (B_INERTIA, B_MASS, B_RATIO, F_IS_FDM, FC_IX, FC_IY, FC_OX,
                                     FC_OY, FC_TORQUE, FP_GRAVITY, L_C, L_K, NFC, P_CROSS_ONLY,
                                     P_DAMPED, P_FIXED_RATIO, P_IMPLICIT, P_IMPLICIT_JOURNALS, P_NL,
                                     P_NM, P_NR, P_NU, U_MAG, U_PHASE)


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


# ---------------------------------------------------------------------------------------------
# loads
@njit(cache=True, inline="always")
def _film_forces(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, is_fdm, have, fcache, fdm):
    """(F_inner on the journal, F_outer on the ring, torque on the ring of fdm films) of ring k:
    from ``fcache[k]`` when ``have[k]``, else from its films (a failed FDM solve gives NaN forces:
    the step is rejected)."""
    if have[k]:
        return (fcache[k, FC_IX], fcache[k, FC_IY], fcache[k, FC_OX], fcache[k, FC_OY],
                fcache[k, FC_TORQUE])
    if is_fdm:
        fix, fiy, fox, foy, tq, ok = fdm_pair_any(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp, fdm)
        if not ok:
            return math.nan, fiy, math.nan, foy, tq
        return fix, fiy, fox, foy, tq
    fix, fiy, fox, foy = film_pair(xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp)
    return fix, fiy, fox, foy, 0.0


@njit(cache=True, inline="always")
def _rings(z, fE, fI, om, m, fdm, fm, have, fcache):
    """Rows of every floating ring (translation in f_I, spin in f_E); their inner films' load on
    the shaft added to the modal load fm (to fm[n_m:], the implicit part, with P_IMPLICIT_JOURNALS)."""
    nm = m.ipar[P_NM]
    o_f = nm if m.ipar[P_IMPLICIT_JOURNALS] else 0
    nr = m.ipar[P_NR]
    fixed = m.ipar[P_FIXED_RATIO]
    grav = m.fpar[FP_GRAVITY]
    bpar = m.bpar
    phib = m.phib
    frpar = fdm.frpar
    o_r = 2 * nm
    o_s = 2 * nm + 4 * nr
    for k in range(nr):
        bp = bpar[k]
        px = phib[k, 0]
        py = phib[k, 1]
        xj, yj, vxj, vyj = journal_state(z, px, py, nm)
        j = o_r + 4 * k
        xr = z[j]
        yr = z[j + 1]
        vxr = z[j + 2]
        vyr = z[j + 3]
        omr = bp[B_RATIO] * om if fixed else z[o_s + k]
        is_fdm = frpar[k, F_IS_FDM] != 0.0
        fix, fiy, fox, foy, tq = _film_forces(k, xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp,
                                              is_fdm, have, fcache, fdm)
        for i in range(nm):
            fm[o_f + i] += px[i] * fix + py[i] * fiy
        mr = bp[B_MASS]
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
        elif is_fdm:
            fE[o_s + k] = tq / bp[B_INERTIA]
        else:
            fE[o_s + k] = ring_torque(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp) / bp[B_INERTIA]


@njit(cache=True, inline="always")
def _linear_bearings(z, m, fm):
    """−K q − C q̇ of every linear bearing at its node, added to the modal load fm."""
    nm = m.ipar[P_NM]
    phil = m.phil
    lpar = m.lpar
    for k in range(m.ipar[P_NL]):
        px = phil[k, 0]
        py = phil[k, 1]
        xj, yj, vxj, vyj = journal_state(z, px, py, nm)
        lp = lpar[k]
        fx = -(lp[L_K] * xj + lp[L_K + 1] * yj + lp[L_C] * vxj + lp[L_C + 1] * vyj)
        fy = -(lp[L_K + 2] * xj + lp[L_K + 3] * yj + lp[L_C + 2] * vxj + lp[L_C + 3] * vyj)
        for i in range(nm):
            fm[i] += px[i] * fx + py[i] * fy


@njit(cache=True, inline="always")
def _unbalance(om, dom, phi, m, fm):
    """Unbalance, docs/validation.md §6: F = U (φ̇² cos + φ̈ sin, φ̇² sin − φ̈ cos)(φ + φ0)."""
    nm = m.ipar[P_NM]
    upar = m.upar
    phiu = m.phiu
    w2 = om * om
    for k in range(m.ipar[P_NU]):
        a = phi + upar[k, U_PHASE]
        ca = math.cos(a)
        sa = math.sin(a)
        u = upar[k, U_MAG]
        fx = u * (w2 * ca + dom * sa)
        fy = u * (w2 * sa - dom * ca)
        px = phiu[k, 0]
        py = phiu[k, 1]
        for i in range(nm):
            fm[i] += px[i] * fx + py[i] * fy


@njit(cache=True, inline="always")
def _modal_rows(z, fE, fI, om, dom, m, fm):
    """η̈ = fm − Ω G η̇ − Ω̇ G η − C_off η̇ (− Λ η − c η̇, in f_I when P_IMPLICIT; with
    P_IMPLICIT_JOURNALS also the inner films' load fm[n_m:]). Modes alternate between the x–z and
    y–z planes and G couples only across planes (P_CROSS_ONLY): half the products."""
    nm = m.ipar[P_NM]
    imp = m.ipar[P_IMPLICIT]
    jimp = m.ipar[P_IMPLICIT_JOURNALS]
    stride = 2 if m.ipar[P_CROSS_ONLY] else 1
    damped = m.ipar[P_DAMPED]
    gm = m.gm
    coff = m.coff
    lam = m.lam
    cdiag = m.cdiag
    for i in range(nm):
        s = fm[i]
        m0 = (1 - i % 2) if stride == 2 else 0
        for mm in range(m0, nm, stride):
            g = gm[i, mm]
            s -= om * g * z[nm + mm] + dom * g * z[mm]
        if damped:
            for mm in range(nm):
                s -= coff[i, mm] * z[nm + mm]
        diag = -lam[i] * z[i] - cdiag[i] * z[nm + i]
        if jimp:
            diag += fm[nm + i]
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


@njit(cache=True, _nrt=False)     # allocates nothing: no reference counting of the tuples' arrays
def derivs(t, z, fE, fI, m, prof, fdm, fm, have, fcache):
    """f_E and f_I at state z (time t). Writes fE, fI (length n); fm is a work array (2 n_m).

    ``m`` (layout.ModelArrays), ``prof`` (layout.Profile), ``fdm`` (layout.FdmArrays). ``have[k]``
    = 1 uses the film forces ``fcache[k]`` of ring k instead of evaluating them (the Newton solve of
    the stage has them; fdm rings: and the ring torque). Rings with ``frpar[k, F_IS_FDM]`` set take
    their films from the FDM solver.
    """
    om, dom, phi = speed_at(t, prof.tp, prof.wp, prof.php)
    fg = m.fg
    for i in range(m.ipar[P_NM]):
        fm[i] = fg[i]
    if m.ipar[P_IMPLICIT_JOURNALS]:
        for i in range(m.ipar[P_NM], 2 * m.ipar[P_NM]):
            fm[i] = 0.0
    _rings(z, fE, fI, om, m, fdm, fm, have, fcache)
    _linear_bearings(z, m, fm)
    _unbalance(om, dom, phi, m, fm)
    _modal_rows(z, fE, fI, om, dom, m, fm)


@njit(cache=True)
def rhs(t, y, dy, m, prof, fdm, work):
    """Full right-hand side dy = f_E + f_I (for SciPy's solvers and for checks); ``work`` (3n + 2n_m)."""
    n = y.shape[0]
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    fE = work[0:n]
    fI = work[n:2 * n]
    fm = work[2 * n:2 * n + 2 * nm]
    have = np.zeros(max(nr, 1), dtype=np.int64)
    fcache = np.zeros((max(nr, 1), NFC))
    derivs(t, y, fE, fI, m, prof, fdm, fm, have, fcache)
    for i in range(n):
        dy[i] = fE[i] + fI[i]


@njit(cache=True)
def rhs_fd_jacobian(u, y0, iu, ir, scale, m, prof, fdm, work, J):
    """J[:, i] = (g(u + δ_i e_i) − g(u − δ_i e_i)) / (2 δ_i), δ_i = 1e-7 max(1, |u_i|), for
    g(u) = rhs(0, y)[ir] with y = y0 but y[iu] = u · scale: the central-difference Jacobian of the
    static equilibrium's Newton (`frbenv.nonlinear.equilibrium`), the same arithmetic as one
    residual at a time; ``work`` as `rhs`'s."""
    n = y0.shape[0]
    k = u.shape[0]
    nr_ = ir.shape[0]
    y = np.empty(n)
    dy = np.empty(n)
    gp = np.empty(nr_)
    for i in range(k):
        du = 1e-7 * max(1.0, abs(u[i]))
        for side in range(2):
            for j in range(n):
                y[j] = y0[j]
            for j in range(k):
                uj = u[j]
                if j == i:
                    uj = uj + du if side == 0 else uj - du
                y[iu[j]] = uj * scale[j]
            rhs(0.0, y, dy, m, prof, fdm, work)
            if side == 0:
                for r in range(nr_):
                    gp[r] = dy[ir[r]]
            else:
                for r in range(nr_):
                    J[r, i] = (gp[r] - dy[ir[r]]) / (2 * du)
