"""Numba kernels of the run-up's IMEX Runge–Kutta stepper: `advance` and its pieces.

One step of `advance` (the tableau of `frbenv.nonlinear.tableaux`, f = f_E + f_I of
`frbenv.nonlinear.rhs_kernels`):

1. `_stage` for stages 2..s: the explicit sum a = y + h Σ (a_E K_E + a_I K_I), then the
   implicit rows in closed form (`_modal_implicit`) and the ring Newton solves of
   `frbenv.nonlinear.film_kernels`; stage values of the implicit rows give
   f_I = (z − a)/(hγ) exactly (no amplification of the Newton residual by the stiff ring films);
2. `_solution_and_error`: the solution and the RMS norm of the embedded error estimate;
3. rejected steps (`_reject`); an accepted one: `_locate_contact` (the event: the
   dense output is checked inside the step, a crossing is bisected), `_write_outputs`
   (quintic Hermite rows at the output times) and the PI controller (`_next_step`).

Kernels allocate nothing; the caller passes all work arrays (layout.Work, layout.Record).

`advance` is compiled without numba's reference counting (``_nrt=False``, as
`frbenv.nonlinear.rhs_kernels.derivs`): it allocates nothing, and with NRT on, every named
tuple handed to a helper costs an incref/decref of each of its member arrays per call (measured:
+25 % wall time of a baseline run-up; without NRT the grouped arguments cost nothing).
"""
from __future__ import annotations

import math

from numba import njit

from frbenv.nonlinear.film_kernels import ring_newton, ring_newton_fdm_any
from frbenv.nonlinear.journal_kernels import journals_newton
from frbenv.nonlinear.layout import (B_C_I, B_C_O, B_RATIO, CONTACT, DIVERGED, F_IS_FDM,
                                     F_TOL_FACTOR, FP_GRAVITY, I_ECC, I_FILM, I_H, I_RING, I_STEPS,
                                     I_T, MAX_STEPS, NEWTON_FAILED, OK, P_FIXED_RATIO, P_IMPLICIT,
                                     P_IMPLICIT_JOURNALS, P_NM, P_NR, R_ECC, R_FILM, R_RING, ST_ACCEPTED, ST_ERR_PREV,
                                     ST_H, ST_NEWTON, ST_NEWTON_FAILED, ST_REJECTED, ST_T)
from frbenv.nonlinear.rhs_kernels import derivs, speed_at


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
def interpolate(y0, f0, y1, f1, h, th, nm, nr, out_row):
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


@njit(cache=True, inline="always")
def _dot(a, b, n):
    s = 0.0
    for i in range(n):
        s += a[i] * b[i]
    return s


@njit(cache=True, inline="always")
def _row_eccentricities(row, k, nm, phib, bpar):
    """(ε inner, ε outer) of ring k at an output row [η, ring (x, y), ring spin]."""
    xj = _dot(phib[k, 0], row, nm)
    yj = _dot(phib[k, 1], row, nm)
    xr = row[nm + 2 * k]
    yr = row[nm + 2 * k + 1]
    ei = math.sqrt((xj - xr) ** 2 + (yj - yr) ** 2) / bpar[k, B_C_I]
    eo = math.sqrt(xr * xr + yr * yr) / bpar[k, B_C_O]
    return ei, eo


@njit(cache=True)
def max_eccentricity(row, nm, nr, phib, bpar, res):
    """Largest eccentricity of the films at an interpolated row; res = (ε, ring, film)."""
    best = -1.0
    bk = -1
    bf = -1
    for k in range(nr):
        ei, eo = _row_eccentricities(row, k, nm, phib, bpar)
        if ei > best:
            best = ei
            bk = k
            bf = 0
        if eo > best:
            best = eo
            bk = k
            bf = 1
    res[R_ECC] = best
    res[R_RING] = bk
    res[R_FILM] = bf


@njit(cache=True)
def track_eccentricity(row, nm, nr, phib, bpar, emax):
    """emax[k, film] = max(emax[k, film], ε of the film at an output row)."""
    for k in range(nr):
        ei, eo = _row_eccentricities(row, k, nm, phib, bpar)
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


# ---------------------------------------------------------------------------------------------
# stages
@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
def _stage(si, t, h, y, tab, ctl, m, prof, fdm, w, st):
    """Stage si (≥ 1) of the step (t, h): stage value w.z, derivatives w.KE[si], w.KI[si].
    Returns False if a ring Newton solve failed."""
    n = y.shape[0]
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    imp = m.ipar[P_IMPLICIT]
    fixed = m.ipar[P_FIXED_RATIO]
    grav = m.fpar[FP_GRAVITY]
    o_s = 2 * nm + 4 * nr
    # arrays out of the named tuples once (not inside the loops)
    KE = w.KE
    KI = w.KI
    z = w.z
    acc = w.acc
    have = w.have
    fcache = w.fcache
    ae = tab.ae
    ai = tab.ai
    atol = ctl.atol
    bpar = m.bpar
    phib = m.phib
    frpar = fdm.frpar
    newton_tol = ctl.newton_tol
    ts = t + tab.c[si] * h
    g = h * ctl.gamma
    # explicit part of the stage value
    for i in range(n):
        a = y[i]
        for sj in range(si):
            a += h * (ae[si, sj] * KE[sj, i] + ai[si, sj] * KI[sj, i])
        acc[i] = a
        z[i] = a
    # implicit rows: modes in closed form, rings by Newton
    if imp:
        _modal_implicit(z, acc, g, nm, m.lam, m.cdiag)
    om, dom, phi = speed_at(ts, prof.tp, prof.wp, prof.php)
    for k in range(nr):
        j = 2 * nm + 4 * k
        # predictor: v = a_v + g·(previous stage's ring acceleration), p = a_p + g v
        z[j] = acc[j] + g * (acc[j + 2] + g * KI[si - 1, j + 2])
        z[j + 1] = acc[j + 1] + g * (acc[j + 3] + g * KI[si - 1, j + 3])
    if m.ipar[P_IMPLICIT_JOURNALS]:
        # journals and rings together (journal_kernels; short films, implicit modes)
        itn = journals_newton(z, acc, g, nm, nr, om, fixed, m, grav, newton_tol * atol[2 * nm],
                              12, w.jb, w.jm, w.jv, w.jf, fcache)
        if itn < 0:
            return False
        st[ST_NEWTON] += itn
        for k in range(nr):
            have[k] = 1
    for k in range(nr if not m.ipar[P_IMPLICIT_JOURNALS] else 0):
        j = 2 * nm + 4 * k
        omr = bpar[k, B_RATIO] * om if fixed else z[o_s + k]
        if frpar[k, F_IS_FDM] != 0.0:
            itn = ring_newton_fdm_any(z, acc, g, k, nm, om, omr, bpar[k], phib[k, 0], phib[k, 1], grav,
                                  newton_tol * frpar[k, F_TOL_FACTOR] * atol[j], 30, fcache,
                                  si == 1, fdm)
        else:
            itn = ring_newton(z, acc, g, k, nm, om, omr, bpar[k], phib[k, 0], phib[k, 1], grav,
                              newton_tol * atol[j], 12, fcache)
        if itn < 0:
            return False
        st[ST_NEWTON] += itn
        have[k] = 1
    derivs(ts, z, KE[si], KI[si], m, prof, fdm, w.fm, have, fcache)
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
    return True


@njit(cache=True, inline="always")
def _solution_and_error(y, h, tab, ctl, w):
    """Solution at t + h into w.y1; (RMS norm of the embedded error estimate with weights
    atol_i + rtol max(|y_i|, |y1_i|), all finite)."""
    n = y.shape[0]
    s = tab.b.shape[0]
    b = tab.b
    bhat = tab.bhat
    KE = w.KE
    KI = w.KI
    y1 = w.y1
    atol = ctl.atol
    rtol = ctl.rtol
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
        wt = atol[i] + rtol * max(abs(y[i]), abs(sol))
        en += (e / wt) ** 2
    en = math.sqrt(en / n)
    return en, finite


# ---------------------------------------------------------------------------------------------
# step control
@njit(cache=True, inline="always")
def _step_size(t, h, t_end, ctl):
    """(h, proposed h, last): the step to try, clipped to h_max and to the end of the chunk."""
    last = False
    if ctl.fixed_step > 0.0:
        h = ctl.fixed_step
    if h > ctl.h_max:
        h = ctl.h_max
    h_prop = h
    if t + h >= t_end * (1.0 - 1e-15):
        h = t_end - t
        last = True
    return h, h_prop, last


@njit(cache=True, inline="always")
def _reject(t, h, factor, status, ctl, st, info):
    """A rejected step: (OK, h × factor) to retry, or (``status``, h) to stop when the step is
    fixed or has collapsed (t and h recorded in info and st)."""
    st[ST_REJECTED] += 1
    if ctl.fixed_step > 0.0:
        info[I_T] = t
        info[I_H] = h
        st[ST_T] = t
        return status, h
    h *= factor
    if h < 1e-14 * max(1.0, abs(t)) or h < 1e-15:
        info[I_T] = t
        info[I_H] = h
        st[ST_T] = t
        st[ST_H] = h
        return status, h
    return OK, h


@njit(cache=True, inline="always")
def _next_step(h, h_prop, en, err_prev, last, rejected_last, beta1, beta2):
    """(h, err_prev) of the next step: PI controller (Gustafsson / Hairer–Wanner)."""
    ee = max(en, 1e-4)
    fac = 0.9 * ee ** (-beta1) * err_prev ** beta2
    fac = min(5.0 if not rejected_last else 1.0, max(0.2, fac))
    h_new = h * fac
    err_prev = ee
    h = max(h_new, h_prop) if last else h_new
    return h, err_prev


# ---------------------------------------------------------------------------------------------
# event and output of an accepted step
@njit(cache=True, inline="always")
def _locate_contact(t, h, y, dy, y1, dy1, m, ctl, rec, w):
    """θ of the first contact in the step (t, t + h) on its dense output, −1 if none (then the
    step end counts in rec.emax); at a contact w.res holds (ε, ring, film) there.

    The dense output is checked at θ = 1/4, 1/2, 3/4, 1 and at every output time in the step, in
    order (a film can cross the limit and come back within one step, and no output row may show a
    film beyond the limit); a crossing is bisected 40 times."""
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    row = w.row
    res = w.res
    phib = m.phib
    bpar = m.bpar
    emax = rec.emax
    contact_limit = ctl.contact_limit
    t_out = rec.t_out
    nout = t_out.shape[0]
    lo = 0.0
    hi = -1.0
    iq = 1
    io = rec.pos[0]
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
        interpolate(y, dy, y1, dy1, h, thc, nm, nr, row)
        max_eccentricity(row, nm, nr, phib, bpar, res)
        if res[R_ECC] >= contact_limit:
            hi = thc
            break
        lo = thc
    if hi < 0.0:
        interpolate(y, dy, y1, dy1, h, 1.0, nm, nr, row)
        track_eccentricity(row, nm, nr, phib, bpar, emax)
    if hi > 0.0:
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            interpolate(y, dy, y1, dy1, h, mid, nm, nr, row)
            max_eccentricity(row, nm, nr, phib, bpar, res)
            if res[R_ECC] >= contact_limit:
                hi = mid
            else:
                lo = mid
        interpolate(y, dy, y1, dy1, h, hi, nm, nr, row)
        max_eccentricity(row, nm, nr, phib, bpar, res)
        return hi
    return -1.0


@njit(cache=True, inline="always")
def _write_outputs(t, h, tlim, y, dy, y1, dy1, m, prof, rec):
    """Output rows at the times t_out in (t, tlim] of the step (t, t + h), interpolated."""
    nm = m.ipar[P_NM]
    nr = m.ipar[P_NR]
    fixed = m.ipar[P_FIXED_RATIO]
    phib = m.phib
    bpar = m.bpar
    rows = rec.rows
    emax = rec.emax
    t_out = rec.t_out
    nout = t_out.shape[0]
    pos = rec.pos
    while pos[0] < nout and t_out[pos[0]] <= tlim + 1e-12 * h:
        th = (t_out[pos[0]] - t) / h
        if th > 1.0:
            th = 1.0
        orow = rows[pos[0]]
        interpolate(y, dy, y1, dy1, h, th, nm, nr, orow)
        if fixed:
            om, dom, phi = speed_at(t_out[pos[0]], prof.tp, prof.wp, prof.php)
            for k in range(nr):
                orow[nm + 2 * nr + k] = bpar[k, B_RATIO] * om
        track_eccentricity(orow, nm, nr, phib, bpar, emax)
        pos[0] += 1


# ---------------------------------------------------------------------------------------------
# the integration loop
@njit(cache=True, _nrt=False, nogil=True)   # allocates nothing (no reference counting); releases the GIL
def advance(t_end, st, y, f0, tab, ctl, m, prof, fdm, rec, w):
    """Integrate from st[ST_T] to t_end with the ARK tableau ``tab`` (layout.Butcher, γ and the
    controller's order in ``ctl``, layout.Controls).

    ``y``/``f0`` hold the state and its derivative (rows 0, 1 of f0: f_E and f_I) at st[ST_T] and
    are updated in place; ``st`` (layout ST_*) keeps step size and counters between calls. Output
    rows at the times ``rec.t_out[rec.pos[0]:]`` that fall in each accepted step are interpolated
    into ``rec.rows``; ``rec.emax[k, film]`` collects the largest eccentricity seen at step ends
    and output points. Returns a status code (OK, CONTACT, DIVERGED, NEWTON_FAILED, MAX_STEPS);
    ``rec.info`` (layout I_*) says where it stopped.
    """
    n = y.shape[0]
    s = tab.b.shape[0]
    info = rec.info
    t = st[ST_T]
    h = st[ST_H]
    err_prev = st[ST_ERR_PREV]
    q = ctl.order
    beta1 = 0.7 / q
    beta2 = 0.4 / q
    KE = w.KE
    KI = w.KI
    y1 = w.y1
    f1E = w.f1E
    f1I = w.f1I
    dy1 = w.err           # full derivatives at y1 and y at an accepted step (scratch)
    dy = w.z
    res = w.res
    rejected_last = False
    while t < t_end:
        if st[ST_ACCEPTED] >= ctl.max_steps:      # accepted steps only: a stop here loses no work
            info[I_T] = t
            info[I_STEPS] = st[ST_ACCEPTED]
            info[I_H] = h
            st[ST_T] = t
            st[ST_H] = h
            return MAX_STEPS
        h, h_prop, last = _step_size(t, h, t_end, ctl)
        # stage 1 (explicit): z1 = y
        for i in range(n):
            KE[0, i] = f0[0, i]
            KI[0, i] = f0[1, i]
        newton_ok = True
        for si in range(1, s):
            if not _stage(si, t, h, y, tab, ctl, m, prof, fdm, w, st):
                newton_ok = False
                break
        if not newton_ok:
            st[ST_NEWTON_FAILED] += 1
            status, h = _reject(t, h, 0.25, NEWTON_FAILED, ctl, st, info)
            rejected_last = True
            if status != OK:
                return status
            continue
        en, finite = _solution_and_error(y, h, tab, ctl, w)
        if not finite or not math.isfinite(en):
            status, h = _reject(t, h, 0.1, DIVERGED, ctl, st, info)
            rejected_last = True
            if status != OK:
                return status
            continue
        if ctl.fixed_step <= 0.0 and en > 1.0:
            status, h = _reject(t, h, max(0.2, 0.9 * en ** (-1.0 / q)), DIVERGED, ctl, st, info)
            rejected_last = True
            if status != OK:
                return status
            continue
        # accepted: derivative at the new point (first stage of the next step)
        t1 = t + h
        if last:
            t1 = t_end
        derivs(t1, y1, f1E, f1I, m, prof, fdm, w.fm, w.have, w.fcache)
        for i in range(n):
            dy1[i] = f1E[i] + f1I[i]
        for i in range(n):
            dy[i] = f0[0, i] + f0[1, i]
        # contact check at the step end, then bisection on the dense output
        hi = _locate_contact(t, h, y, dy, y1, dy1, m, ctl, rec, w)
        tc = -1.0
        if hi > 0.0:
            tc = t + hi * h
        # outputs in (t, t1] (up to the contact time)
        tlim = t1 if tc < 0.0 else tc
        _write_outputs(t, h, tlim, y, dy, y1, dy1, m, prof, rec)
        if tc >= 0.0:
            # the state at contact
            info[I_T] = tc
            info[I_RING] = res[R_RING]
            info[I_FILM] = res[R_FILM]
            info[I_ECC] = res[R_ECC]
            info[I_STEPS] = st[ST_ACCEPTED]
            info[I_H] = h
            st[ST_T] = t
            st[ST_H] = h
            return CONTACT
        # the new state
        for i in range(n):
            y[i] = y1[i]
            f0[0, i] = f1E[i]
            f0[1, i] = f1I[i]
        t = t1
        st[ST_ACCEPTED] += 1
        # step size for the next step
        if ctl.fixed_step <= 0.0:
            h, err_prev = _next_step(h, h_prop, en, err_prev, last, rejected_last, beta1, beta2)
        rejected_last = False
        st[ST_T] = t
        st[ST_H] = h
        st[ST_ERR_PREV] = err_prev
    return OK
