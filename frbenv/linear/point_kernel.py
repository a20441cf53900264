"""The linear screen of many design points in one compiled, GIL-free call.

One call does, for every point: both films' static equilibrium of every floating ring (the same
numba kernel as `frbenv.films.short_ring.ring_equilibrium_short`), the assembly of
`frbenv.linear.system.assemble_system`, the first-order state matrix of
`frbenv.linear.modes.damped_modes` (Cholesky of M with LAPACK ``dpotrf``/``dpotrs``) and its
eigenvalues (LAPACK ``dgeev``), all through SciPy's ``cython_lapack`` — the routines, the order of
operations and the work sizes of the Python path, so the eigenvalues, log decrements, frequencies
and film powers are the Python path's bit for bit (tests/frbenv/test_point_kernel.py).

Mode labels (`frbenv.linear.labels.label_modes`: the rings' energy share, rigid-line residual, phase
of the outermost journals) and the undamped-local test (`frbenv.linear.labels.undamped_local`:
|δ| and the first-order damping log dec δ_C = π Re(uᴴCu) / (ω uᴴMu) below ``_UNDAMPED_LOGDEC``; for
those modes the node that moves most, `frbenv.linear.labels.mode_station`) need eigenvectors
only for the modes inside the band. ``dgeev`` without
vectors costs half of it with them, so each in-band mode's vector is found by two steps of inverse
iteration on the quadratic pencil λ²M + λC + K at its computed eigenvalue (LAPACK ``zgetrf``). The labels are ratios and
signs, and δ_C a ratio of quadratic forms, all independent of the vector's complex scale. Where that vector is not clean (pencil residual
above ``_RESIDUAL_MAX`` or an eigenvalue closer than ``_GAP_MIN`` relative to another), the point is
solved again with ``dgeev``'s own eigenvectors (``vectors="all"``, the Python path's exact vectors).

"Bit for bit" rests on two things the tests check on the installed wheels (they would catch a
change): the Python path solving with these same routines (`frbenv.linear.lapack`, since NumPy's
and SciPy's OpenBLAS builds do not round ``dgeev`` alike on every release), and the labels' thresholds
(ring energy share 0.5, rigid-line residual 0.35, the phase sign, |δ_C| = 5e-3) not being met within
rounding by any mode, where two accurate vectors could fall on either side. The kernel is cached with numba's
``cache=True``, which watches this file only: after editing the ring kernel it calls
(`frbenv.films.short_ring`), delete ``frbenv/linear/__pycache__/*.nb*``.

Covered: floating ring bearings with short films, fixed film temperature rises, ring speed from the
torque balance or fixed, plus linear bearings in the rotor; systems of up to 37 DOFs (first-order
size ≤ ``_STATE_MAX``, the baseline's reduced model has 36). Up to that size ``dhseqr`` runs the
unblocked ``dlahqr``, whose eigenvalues are the same with or without vectors (tested); above it the multishift QR with aggressive early deflation is
not, so larger systems (e.g. ``LinearModel(reduce=False)``) stay on the Python path. Anything else (plain journals, fdm films,
thermal or semi-floating rings) stays on `frbenv.linear.modes.stability`
(`compiled_covers`).
"""
from __future__ import annotations

import math

import numpy as np
import llvmlite.binding as llvm
from numba import njit, types
from numba.extending import get_cython_function_address

from frbenv.films.short_ring import OK, _N_FILM, _ring_kernel
from frbenv.model.units import RAD_S_TO_HZ

__all__ = ["compiled_covers", "points_kernel", "N_IN", "SHAPE_CODES"]

#: per-bearing inputs of the kernel: ri, ci, li, ro, co, lo, mui, muo, wx, wy, wr_y, ring mass
N_IN = 12
#: mode-shape codes written by the kernel (index into frbenv.linear.modes.SHAPES); −1 = not labelled
SHAPE_CODES = ("cylindrical", "conical", "bending", "ring")
_RESIDUAL_MAX = 1e-9      # ‖P(λ)u‖ / (‖P(λ)‖_F ‖u‖) above which an inverse-iteration vector is not used
_GAP_MIN = 1e-6           # relative distance between eigenvalues below which dgeev's vectors are used
_STATE_MAX = 74           # largest first-order size where LAPACK's dhseqr works unblocked (dlahqr, n < 75)
_BENDING_RESIDUAL = 0.35  # = frbenv.linear.labels.BENDING_RESIDUAL (checked in the tests)
_RING_ENERGY_SHARE = 0.5  # = frbenv.linear.labels.RING_ENERGY_SHARE (all rings together)
_UNDAMPED_LOGDEC = 5e-3   # = frbenv.linear.labels.UNDAMPED_LOGDEC (|δ| and |δ_C| below: undamped local)


def _lapack(name: str, n_args: int):
    """SciPy's LAPACK routine ``name`` as an external symbol of the compiled code: linked by name, so
    the kernels are cached on disk (a ctypes pointer would pin them to this process)."""
    symbol = f"frbenv_cython_lapack_{name}"
    llvm.add_symbol(symbol, get_cython_function_address("scipy.linalg.cython_lapack", name))
    return types.ExternalFunction(symbol, types.void(*([types.voidptr] * n_args)))


_dpotrf = _lapack("dpotrf", 5)    # (uplo, n, a, lda, info)
_dpotrs = _lapack("dpotrs", 8)    # (uplo, n, nrhs, a, lda, b, ldb, info)
_dgeev = _lapack("dgeev", 14)     # (jobvl, jobvr, n, a, lda, wr, wi, vl, ldvl, vr, ldvr, work, lwork, info)
_zgetrf = _lapack("zgetrf", 6)    # (m, n, a, lda, ipiv, info)
_zgetrs = _lapack("zgetrs", 9)    # (trans, n, nrhs, a, lda, ipiv, b, ldb, info)


def compiled_covers(design, model, n_dof: int) -> bool:
    """True where `points_kernel` computes this design and linear model (``n_dof`` system
    DOFs) as the Python path does, bit for bit."""
    from frbenv.model.design import FloatingRingBearing, is_semi_floating
    if model.film_model not in (None, "short") or 2 * n_dof > _STATE_MAX:
        return False
    films = design.fluid_film_bearings
    return all(isinstance(b, FloatingRingBearing) and not is_semi_floating(b) and b.film_model == "short"
               and getattr(b, "thermal", "off") == "off" for b in films)


# --------------------------------------------------------------------------------------------
# LAPACK in nopython mode (column-major arrays are held as the C-order transpose)
@njit(cache=True, nogil=True)
def _cho_solve_neg(mf, rhs_t, n):
    """−M⁻¹ B with M's Cholesky factor ``mf`` (dpotrf 'U' done); ``rhs_t`` = Bᵀ (column-major B),
    overwritten with the column-major solution. Returns dpotrs' info."""
    uplo = np.array([ord("U")], dtype=np.uint8)
    nn = np.array([n], dtype=np.int32)
    info = np.zeros(1, dtype=np.int32)
    _dpotrs(uplo.ctypes, nn.ctypes, nn.ctypes, mf.ctypes, nn.ctypes, rhs_t.ctypes, nn.ctypes, info.ctypes)
    return info[0]


@njit(cache=True, nogil=True)
def _geev(a_t, m, want_vectors, wr, wi, vr_t):
    """dgeev on the column-major matrix held in ``a_t`` (destroyed): eigenvalues into wr, wi and, with
    ``want_vectors``, right eigenvectors into ``vr_t`` (vr_t[j] = column j). Work size as NumPy's:
    a workspace query first. Returns info."""
    jl = np.array([ord("N")], dtype=np.uint8)
    jr = np.array([ord("V") if want_vectors else ord("N")], dtype=np.uint8)
    nn = np.array([m], dtype=np.int32)
    one = np.array([1], dtype=np.int32)
    ldvr = np.array([m if want_vectors else 1], dtype=np.int32)
    vl = np.empty(1)
    query = np.empty(1)
    lwork = np.array([-1], dtype=np.int32)
    info = np.zeros(1, dtype=np.int32)
    _dgeev(jl.ctypes, jr.ctypes, nn.ctypes, a_t.ctypes, nn.ctypes, wr.ctypes, wi.ctypes, vl.ctypes, one.ctypes,
           vr_t.ctypes, ldvr.ctypes, query.ctypes, lwork.ctypes, info.ctypes)
    if info[0] != 0:
        return info[0]
    lwork[0] = np.int32(query[0])
    work = np.empty(max(1, lwork[0]))
    _dgeev(jl.ctypes, jr.ctypes, nn.ctypes, a_t.ctypes, nn.ctypes, wr.ctypes, wi.ctypes, vl.ctypes, one.ctypes,
           vr_t.ctypes, ldvr.ctypes, work.ctypes, lwork.ctypes, info.ctypes)
    return info[0]


# --------------------------------------------------------------------------------------------
# one point
@njit(cache=True, nogil=True)
def _assemble(film_in, eq, omega, Ms, Ks, Cs, Gs, jrows, M, C, K):
    """`frbenv.linear.system.assemble_system` into M, C, K (zeroed), same operations."""
    n_s = Ms.shape[0]
    M[:, :] = 0.0
    C[:, :] = 0.0
    K[:, :] = 0.0
    for i in range(n_s):
        for j in range(n_s):
            M[i, j] = Ms[i, j]
            C[i, j] = Cs[i, j] + omega * Gs[i, j]
            K[i, j] = Ks[i, j]
    for b in range(film_in.shape[0]):
        jr = jrows[b]
        r = n_s + 2 * b
        mass = film_in[b, 11]
        M[r, r] = mass * 1.0
        M[r, r + 1] = mass * 0.0
        M[r + 1, r] = mass * 0.0
        M[r + 1, r + 1] = mass * 1.0
        for which in range(2):          # K then C, as the Python loop
            T = K if which == 0 else C
            o = 3 + 4 + 4 * which
            for p in range(2):
                for q in range(2):
                    T[jr + p, jr + q] += eq[b, o + 2 * p + q]
            for p in range(2):
                for q in range(2):
                    T[jr + p, r + q] -= eq[b, o + 2 * p + q]
            for p in range(2):
                for q in range(2):
                    T[r + p, jr + q] -= eq[b, o + 2 * p + q]
            for p in range(2):
                for q in range(2):
                    T[r + p, r + q] += eq[b, o + 2 * p + q]
        for which in range(2):
            T = K if which == 0 else C
            o = 3 + _N_FILM + 4 + 4 * which
            for p in range(2):
                for q in range(2):
                    T[r + p, r + q] += eq[b, o + 2 * p + q]


@njit(cache=True, nogil=True)
def _state_matrix(M, C, K, a_t):
    """The first-order matrix of damped_modes, column-major in ``a_t``; False if not finite or M not
    positive definite."""
    n = M.shape[0]
    mf = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            mf[j, i] = M[i, j]
    uplo = np.array([ord("U")], dtype=np.uint8)
    nn = np.array([n], dtype=np.int32)
    info = np.zeros(1, dtype=np.int32)
    _dpotrf(uplo.ctypes, nn.ctypes, mf.ctypes, nn.ctypes, info.ctypes)
    if info[0] != 0:
        return False
    xk = np.empty((n, n))
    xc = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            xk[j, i] = K[i, j]
            xc[j, i] = C[i, j]
    if _cho_solve_neg(mf, xk, n) != 0 or _cho_solve_neg(mf, xc, n) != 0:
        return False
    a_t[:, :] = 0.0
    for i in range(n):
        a_t[n + i, i] = 1.0
    for i in range(n):
        for j in range(n):
            a_t[j, n + i] = -xk[j, i]
            a_t[n + j, n + i] = -xc[j, i]
    for i in range(2 * n):
        for j in range(2 * n):
            if not math.isfinite(a_t[i, j]):
                return False
    return True


@njit(cache=True, nogil=True)
def _pencil_vector(lam, M, C, K, u):
    """Two steps of inverse iteration on P(λ) = λ²M + λC + K (LAPACK ``zgetrf``/``zgetrs``) from a
    vector of ones; the result in u. Returns the residual ‖P u‖ / (‖P‖_F ‖u‖) (inf if P(λ) has an
    exactly zero pivot)."""
    n = M.shape[0]
    pt = np.empty((n, n), dtype=np.complex128)     # P column-major
    norm_p = 0.0
    for i in range(n):
        for j in range(n):
            v = lam * lam * M[i, j] + lam * C[i, j] + K[i, j]
            pt[j, i] = v
            norm_p += v.real * v.real + v.imag * v.imag
    norm_p = math.sqrt(norm_p)
    lu = pt.copy()
    nn = np.array([n], dtype=np.int32)
    one = np.array([1], dtype=np.int32)
    trans = np.array([ord("N")], dtype=np.uint8)
    ipiv = np.empty(n, dtype=np.int32)
    info = np.zeros(1, dtype=np.int32)
    _zgetrf(nn.ctypes, nn.ctypes, lu.ctypes, nn.ctypes, ipiv.ctypes, info.ctypes)
    if info[0] != 0:
        return math.inf
    for i in range(n):
        u[i] = 1.0
    for _ in range(2):
        _zgetrs(trans.ctypes, nn.ctypes, one.ctypes, lu.ctypes, nn.ctypes, ipiv.ctypes, u.ctypes, nn.ctypes,
                info.ctypes)
        scale = 0.0
        for i in range(n):
            scale = max(scale, abs(u[i].real) + abs(u[i].imag))
        if not (scale > 0.0 and math.isfinite(scale)):
            return math.inf
        for i in range(n):
            u[i] /= scale
    res = 0.0
    norm_u = 0.0
    for i in range(n):
        s = 0j
        for j in range(n):
            s += pt[j, i] * u[j]
        res += s.real * s.real + s.imag * s.imag
        norm_u += u[i].real * u[i].real + u[i].imag * u[i].imag
    return math.sqrt(res) / (norm_p * math.sqrt(norm_u))


@njit(cache=True, nogil=True)
def _label(u, M, T, Q, n1, n2, n_rings):
    """Shape code of the mode with system-coordinate displacement vector ``u``:
    `frbenv.linear.modes.label_modes`, the same tests on the same (scale-free) quantities."""
    n = M.shape[0]
    n_s = n - 2 * n_rings
    n_full = T.shape[0]
    n_nodes = n_full // 4
    full = np.zeros(n_full, dtype=np.complex128)
    for i in range(n_full):
        s = 0j
        for j in range(n_s):
            s += T[i, j] * u[j]
        full[i] = s
    sense = 0.0
    for k in range(n_nodes):
        x = full[4 * k]
        y = full[4 * k + 1]
        sense += (x * np.conj(y)).imag
    sign = 1.0 if sense >= 0.0 else -1.0
    amp = np.empty(n_nodes, dtype=np.complex128)
    for k in range(n_nodes):
        amp[k] = (full[4 * k] + 1j * sign * full[4 * k + 1]) / 2.0
    c0 = 0j
    c1 = 0j
    for k in range(n_nodes):
        c0 += Q[k, 0] * amp[k]
        c1 += Q[k, 1] * amp[k]
    res = 0.0
    tot = 0.0
    for k in range(n_nodes):
        d = amp[k] - (Q[k, 0] * c0 + Q[k, 1] * c1)
        res += d.real ** 2 + d.imag ** 2
        tot += amp[k].real ** 2 + amp[k].imag ** 2
    residual = math.sqrt(res) / max(math.sqrt(tot), 1e-300)
    conical = (amp[n1] * np.conj(amp[n2])).real < 0.0
    code = 2 if residual > _BENDING_RESIDUAL else (1 if conical else 0)
    if n_rings > 0:
        energy = 0.0
        for i in range(n):
            s = 0j
            for j in range(n):
                s += M[i, j] * u[j]
            energy += (np.conj(u[i]) * s).real
        energy = max(energy, 1e-300)
        total = 0.0                     # all rings' kinetic energy
        for b in range(n_rings):
            e = 0.0
            for i in range(n_s + 2 * b, n_s + 2 * b + 2):
                s = 0j
                for j in range(n):
                    s += M[i, j] * u[j]
                e += (np.conj(u[i]) * s).real
            total += e
        if total / energy > _RING_ENERGY_SHARE:
            code = 3
    return code


@njit(cache=True, nogil=True)
def _damping_logdec(u, M, C, w):
    """δ_C = π Re(uᴴCu) / (|ω| max(Re uᴴMu, 1e-300)) of the mode u at ω = ``w`` rad/s:
    `frbenv.linear.labels.damping_logdec` (scale-free)."""
    n = M.shape[0]
    kinetic = 0.0
    dissipation = 0.0
    for i in range(n):
        sm = 0j
        sc = 0j
        for j in range(n):
            sm += M[i, j] * u[j]
            sc += C[i, j] * u[j]
        kinetic += (np.conj(u[i]) * sm).real
        dissipation += (np.conj(u[i]) * sc).real
    return math.pi * dissipation / (abs(w) * max(kinetic, 1e-300))


@njit(cache=True, nogil=True)
def _moving_node(u, T):
    """The shaft node whose translation |(x, y)| is largest in the mode u (system coordinates):
    the node of `frbenv.linear.labels.mode_station`."""
    n_s = T.shape[1]
    best, node = -1.0, 0
    for k in range(T.shape[0] // 4):
        x = 0j
        y = 0j
        for j in range(n_s):
            x += T[4 * k, j] * u[j]
            y += T[4 * k + 1, j] * u[j]
        a = math.hypot(abs(x), abs(y))
        if a > best:
            best, node = a, k
    return node


@njit(cache=True, nogil=True)
def _modes(M, C, K, band_lo, band_hi, all_vectors, T, Q, n1, n2, n_rings, lam_re, lam_im, shape, damp_ld,
           node):
    """Eigenvalues with ω > 0, sorted by ω, into lam_re/lam_im; of the in-band ones the shape codes,
    of those with |δ| < _UNDAMPED_LOGDEC δ_C (``damp_ld``; NaN for the others, which no δ_C makes
    undamped local) and, for the undamped local modes, the node moving most (``node``; −1 otherwise).
    Returns the number of modes, −1 if the matrices fail, −2 if inverse iteration asks for vectors."""
    n = M.shape[0]
    m = 2 * n
    a_t = np.empty((m, m))
    if not _state_matrix(M, C, K, a_t):
        return -1
    wr = np.empty(m)
    wi = np.empty(m)
    vr_t = np.empty((m, m)) if all_vectors else np.empty((1, 1))
    if _geev(a_t, m, all_vectors, wr, wi, vr_t) != 0:
        return -1
    for i in range(m):
        if not (math.isfinite(wr[i]) and math.isfinite(wi[i])):
            return -1
    keep = np.empty(m, dtype=np.int64)
    nk = 0
    for i in range(m):
        if wi[i] > 1e-6 * max(1.0, math.hypot(wr[i], wi[i])):
            keep[nk] = i
            nk += 1
    keep = keep[:nk]
    order = keep[np.argsort(wi[keep])]
    u = np.empty(n, dtype=np.complex128)
    for k in range(nk):
        i = order[k]
        lam_re[k] = wr[i]
        lam_im[k] = wi[i]
        f = wi[i] * RAD_S_TO_HZ
        shape[k] = -1
        damp_ld[k] = math.nan
        node[k] = -1
        if not (f > band_lo and f <= band_hi):
            continue
        lam = complex(wr[i], wi[i])
        if all_vectors:                 # dgeev's vector of a complex pair: columns i, i+1
            for j in range(n):
                u[j] = complex(vr_t[i, j], vr_t[i + 1, j])
        else:
            gap = math.inf
            for j in range(m):
                if j != i:
                    gap = min(gap, abs(complex(wr[j], wi[j]) - lam))
            if gap < _GAP_MIN * abs(lam) or not (_pencil_vector(lam, M, C, K, u) <= _RESIDUAL_MAX):   # NaN too
                return -2
        shape[k] = _label(u, M, T, Q, n1, n2, n_rings)
        if abs(-2.0 * math.pi * wr[i] / wi[i]) < _UNDAMPED_LOGDEC:      # δ as frbenv.linear.modes.logdec
            dl = _damping_logdec(u, M, C, wi[i])
            damp_ld[k] = dl
            if abs(dl) < _UNDAMPED_LOGDEC:
                node[k] = _moving_node(u, T)
    return nk


@njit(cache=True, nogil=True)
def points_kernel(film_in, omega, band, pt, lam_fixed, Ms, Ks, Cs, Gs, jrows, T, Q, n1, n2, all_vectors,
                  eq, lam_re, lam_im, shape, damp_ld, node, n_modes, status):
    """The linear screen of N points (all arrays indexed by point first).

    Inputs: ``film_in`` (N, n_frb, N_IN) per-ring inputs, ``omega`` (N,) shaft speed rad/s, ``band``
    (N, 2) Hz, ``pt`` 1.0/0.0 pressure torque, ``lam_fixed`` fixed ring speed ratio (0: torque
    balance), the frozen shaft matrices (reduced coordinates), ``jrows`` each ring's journal x row,
    ``T`` the shaft reduction basis, ``Q`` the rigid-line basis of the labels, ``n1``, ``n2`` the
    outermost bearing nodes. Outputs: ``eq`` (N, n_frb, _N_OUT) ring equilibria, eigenvalues
    ``lam_re``, ``lam_im``, ``shape`` codes, the near-zero in-band modes' δ_C ``damp_ld`` (NaN
    elsewhere) and the undamped local modes' moving ``node`` (−1 elsewhere) (N, 2n), ``n_modes``
    (N,), ``status`` (N,): 0 done,
    1 a ring equilibrium failed, 2 the eigen-solution failed."""
    n_pts = film_in.shape[0]
    n_r = film_in.shape[1]
    n = Ms.shape[0] + 2 * n_r
    M = np.empty((n, n))
    C = np.empty((n, n))
    K = np.empty((n, n))
    for p in range(n_pts):
        status[p] = 0
        n_modes[p] = 0
        for b in range(n_r):
            f = film_in[p, b]
            s = _ring_kernel(omega[p], f[0], f[1], f[2], f[6], f[3], f[4], f[5], f[7], f[8], f[9], f[8],
                             f[9] + f[10], pt, lam_fixed, eq[p, b])
            if s != OK:
                status[p] = 1
        if status[p] != 0:
            continue
        _assemble(film_in[p], eq[p], omega[p], Ms, Ks, Cs, Gs, jrows, M, C, K)
        k = _modes(M, C, K, band[p, 0], band[p, 1], all_vectors, T, Q, n1, n2, n_r, lam_re[p], lam_im[p],
                   shape[p], damp_ld[p], node[p])
        if k == -2:                     # a vector inverse iteration cannot give cleanly: dgeev's own
            k = _modes(M, C, K, band[p, 0], band[p, 1], True, T, Q, n1, n2, n_r, lam_re[p], lam_im[p], shape[p],
                       damp_ld[p], node[p])
        if k < 0:
            status[p] = 2
            continue
        n_modes[p] = k

