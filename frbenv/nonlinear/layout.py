"""Layouts of the arrays the run-up kernels read and write: named indices and argument groups.

The kernels (`film_kernels`, `rhs_kernels`,
`stepper_kernels`) take their inputs in a few named tuples (numba types
them as records: ``m.bpar`` costs nothing) and read the packed parameter rows by the module-level
index constants below (numba folds them to literals), as `frbenv.films.fdm_kernels` does with
``G_NTH`` etc. `model` fills them from a design.

State vector (n = 2 n_m + 5 n_r), modal coordinates of the free–free rotor (docs/architecture.md):

    y = [η (n_m), η̇ (n_m), ring 0 (x, y, ẋ, ẏ), ring 1 (...), ..., Ω_r,0, Ω_r,1, ...]
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

# status codes of stepper_kernels.advance
OK, CONTACT, DIVERGED, NEWTON_FAILED, MAX_STEPS = range(5)
#: RunUp.stop_reason of each status code
STOP_REASON = {OK: "completed", CONTACT: "contact", DIVERGED: "diverged", NEWTON_FAILED: "newton_failed",
               MAX_STEPS: "max_steps"}

# ipar: integer model parameters
(P_NM,            # number of modes n_m
 P_NR,            # number of floating ring bearings n_r
 P_NU,            # number of unbalance planes
 P_NL,            # number of linear bearings
 P_IMPLICIT,      # 1: the diagonal modal terms are implicit
 P_FIXED_RATIO,   # 1: ring speeds fixed at B_RATIO × Ω (no spin state equation)
 P_CROSS_ONLY,    # 1: modes alternate x–z / y–z and G couples only across planes
 P_DAMPED,        # 1: the modal damping has off-diagonal terms
 P_IMPLICIT_JOURNALS,  # 1: the inner-film loads on the journals are implicit (journal_kernels)
 NP) = range(10)
# fpar: float model parameters
FP_GRAVITY, NFP = range(2)
# bpar[k]: floating ring bearing k (inner film: shaft in the ring bore, outer: ring in the housing)
(B_MU_I, B_R_I, B_L_I, B_C_I,    # inner film: viscosity, journal radius, length, clearance
 B_MU_O, B_R_O, B_L_O, B_C_O,    # outer film: viscosity, ring outer radius, length, clearance
 B_MASS, B_INERTIA,              # ring mass, kg; polar moment of inertia, kg m²
 B_RATIO,                        # fixed ring speed ratio Ω_r/Ω (P_FIXED_RATIO)
 B_PTORQUE,                      # 1.0: the pressure torques −½ (r × F)_z in the ring torque, 0.0: not
 NB) = range(13)
# lpar[k]: linear bearing k, stiffness (L_K + 0..3: kxx, kxy, kyx, kyy), damping (L_C + 0..3)
L_K, L_C, NL = 0, 4, 8
# upar[k]: unbalance plane k
U_MAG, U_PHASE, NU = range(3)      # U (kg m, scaled), phase (rad)

# frpar[k]: finite-difference films (film_model "fdm", frbenv.films.fdm_kernels) of ring k
(F_IS_FDM,        # 1: both films of the ring from the FDM solver
 F_PS_INNER,      # inner supply pressure, Pa (before the centrifugal head)
 F_PS_OUTER,      # outer supply pressure, Pa
 F_CENTRIFUGAL,   # 1: the inner supply is lowered by ½ ρ Ω_r² (R_o² − R_i²)
 F_DENSITY,       # oil density, kg/m³
 F_DR2,           # R_o² − R_i², m²
 F_ANGLE_INNER,   # feed angles of the films, rad
 F_ANGLE_OUTER,
 F_WARM,          # 1: the pressure fields hold a solution (warm start of SOR)
 F_JACOBIAN,      # Newton matrix of the ring solve (JAC_*)
 F_SOLVES,        # film solves so far (a counter)
 F_TOL_FACTOR,    # factor on the ring Newton tolerance
 NF) = range(13)
# Newton matrix of the fdm ring solve: short-bearing Jacobian at every iterate (quasi-Newton), finite
# differences of the FDM force at the predictor of every stage, once per step (first stage), or kept
# over steps until the Newton contraction slows (see film_kernels.ring_newton_fdm)
JAC_SHORT, JAC_FD_STAGE, JAC_FD_STEP, JAC_FD_REUSE = range(4)

# film force and Jacobian, the layout of frbenv.films.short.short_bearing_force_jacobian:
# (Fx, Fy, ∂Fx/∂x, ∂Fx/∂y, ∂Fy/∂x, ∂Fy/∂y, ∂Fx/∂ẋ, ∂Fx/∂ẏ, ∂Fy/∂ẋ, ∂Fy/∂ẏ)
D_FX, D_FY, D_XX, D_XY, D_YX, D_YY, D_VXX, D_VXY, D_VYX, D_VYY, ND = range(11)
# fjac[k, film] (film J_INNER, J_OUTER): force and Jacobian in the D_* layout; fjac[k, J_STATE]:
# the state of the fdm Newton matrix (JS_*), zero-padded to ND
J_INNER, J_OUTER, J_STATE = range(3)
JS_RATE, JS_REFRESH, JS_REFRESH_RATE = 0, 1, 3   # last contraction rate; 1: recompute; threshold
# fcache[k]: film forces of ring k known from its Newton solve (have[k] = 1)
FC_IX, FC_IY, FC_OX, FC_OY, FC_TORQUE, NFC = range(6)   # F_inner on the journal, F_outer, torque

# jv[:, ·]: vectors of the implicit journal solve (journal_kernels), rows journals q then rings p:
# iterate, residual → update, base (q₀ / ring a_p), velocity base (q̇₀ / ring a_v), ring speeds
JV_CUR, JV_RES, JV_BASE, JV_VBASE, JV_OMR, NJV = range(6)

# st: integrator state of advance, kept between its calls
(ST_T, ST_H, ST_ERR_PREV, ST_ACCEPTED, ST_REJECTED, ST_NEWTON, ST_NEWTON_FAILED, ST_SPARE,
 NST) = range(9)
# info: where advance stopped (CONTACT: the contact; otherwise t and h)
I_T, I_RING, I_FILM, I_ECC, I_STEPS, I_H, NINFO = range(7)
# res: the most eccentric film at an interpolated row
R_ECC, R_RING, R_FILM = range(3)


class ModelArrays(NamedTuple):
    """The packed model (see `frbenv.nonlinear.model._pack`)."""

    ipar: np.ndarray     # (NP,) int64
    fpar: np.ndarray     # (NFP,)
    lam: np.ndarray      # (n_m,) ω² of the modes
    cdiag: np.ndarray    # (n_m,) diagonal of the modal damping
    coff: np.ndarray     # (n_m, n_m) its off-diagonal part
    gm: np.ndarray       # (n_m, n_m) modal gyroscopic matrix
    fg: np.ndarray       # (n_m,) modal gravity load
    phib: np.ndarray     # (n_r, 2, n_m) rows of Φ at the floating ring bearings (x, y)
    bpar: np.ndarray     # (n_r, NB)
    phil: np.ndarray     # (n_l, 2, n_m) rows of Φ at the linear bearings
    lpar: np.ndarray     # (n_l, NL)
    phiu: np.ndarray     # (n_u, 2, n_m) rows of Φ at the unbalance planes
    upar: np.ndarray     # (n_u, NU)


class Profile(NamedTuple):
    """Piecewise-linear speed profile: knots t (s), Ω (rad/s) and φ (rad) at the knots."""

    tp: np.ndarray
    wp: np.ndarray
    php: np.ndarray


class FdmArrays(NamedTuple):
    """Finite-difference films: packed grids, parameters, fields and buffers (model._fdm_arrays)."""

    fgrid: np.ndarray    # (2 n_r, ·) packed grid of film 2k + film (inner 0, outer 1)
    frpar: np.ndarray    # (n_r, NF)
    fp: np.ndarray       # (2 n_r, n_θ, n_z) pressure fields (warm start of SOR)
    fwork: np.ndarray    # work rows of fdm_film (N_COLS + 4 + 4m: the interleaved direct solve)
    fmask: np.ndarray    # scratch of fdm_film
    fjac: np.ndarray     # (n_r, 3, ND) film forces and Jacobians, Newton state


class ShortFilms(NamedTuple):
    """The ``fdm`` argument of the kernels when every film is short: FdmArrays' flags, fields and
    Newton state without the FDM buffers. Its type selects, at compile time, kernels without the
    finite-difference film code (film_kernels.fdm_pair_any, ring_newton_fdm_any): a run on short
    films compiles none of it."""

    frpar: np.ndarray    # (n_r, NF), F_IS_FDM = 0
    fp: np.ndarray       # (1, 1, 1) unused
    fjac: np.ndarray     # (n_r, 3, ND) unused


class Butcher(NamedTuple):
    """Coefficients of an additive Runge–Kutta tableau (explicit ae, implicit ai)."""

    ae: np.ndarray
    ai: np.ndarray
    b: np.ndarray
    bhat: np.ndarray
    c: np.ndarray


class Controls(NamedTuple):
    """Step control of advance."""

    gamma: float          # diagonal of the ESDIRK part
    order: float          # embedded order + 1 (exponent of the controller)
    rtol: float
    atol: np.ndarray      # (n,) absolute tolerance per state component
    fixed_step: float     # > 0: fixed step, s (no error control)
    h_max: float          # largest step, s
    contact_limit: float  # eccentricity ratio of a contact
    newton_tol: float     # ring Newton tolerance as a fraction of the position atol
    max_steps: int        # accepted steps (st[ST_ACCEPTED], counted over resumed runs too)


class Work(NamedTuple):
    """Work arrays of advance (nothing is allocated inside the kernels)."""

    KE: np.ndarray       # (s, n) explicit stage derivatives
    KI: np.ndarray       # (s, n) implicit stage derivatives
    z: np.ndarray        # (n,) stage value
    acc: np.ndarray      # (n,) explicit part of the stage value
    y1: np.ndarray       # (n,) solution at the step end
    f1E: np.ndarray      # (n,) f_E, f_I at the step end
    f1I: np.ndarray
    err: np.ndarray      # (n,) scratch
    fm: np.ndarray       # (2 n_m,) modal load: explicit, then the inner films' (implicit journals)
    have: np.ndarray     # (n_r,) int64: 1 = fcache[k] holds ring k's film forces
    fcache: np.ndarray   # (n_r, NFC)
    row: np.ndarray      # (n_m + 3 n_r,) an interpolated output row
    res: np.ndarray      # (3,) R_ECC, R_RING, R_FILM
    jb: np.ndarray       # (2 n_r, 2 n_r) implicit journals: mobility B = g Φ_J D Φ_Jᵀ
    jm: np.ndarray       # (4 n_r, 4 n_r) its Newton matrix
    jv: np.ndarray       # (4 n_r, NJV) its vectors (JV_*)
    jf: np.ndarray       # (n_r, 2 ND) its film forces and Jacobians (inner, outer)


def new_work(n_stages: int, n: int, nm: int, nr: int) -> Work:
    """Zeroed work arrays of advance for a state of length n (n_m modes, n_r floating rings)."""
    nr1 = max(nr, 1)
    return Work(KE=np.zeros((n_stages, n)), KI=np.zeros((n_stages, n)), z=np.zeros(n),
                acc=np.zeros(n), y1=np.zeros(n), f1E=np.zeros(n), f1I=np.zeros(n), err=np.zeros(n),
                fm=np.zeros(2 * nm), have=np.zeros(nr1, dtype=np.int64), fcache=np.zeros((nr1, NFC)),
                row=np.zeros(nm + 3 * nr), res=np.zeros(3), jb=np.zeros((2 * nr1, 2 * nr1)),
                jm=np.zeros((4 * nr1, 4 * nr1)), jv=np.zeros((4 * nr1, NJV)),
                jf=np.zeros((nr1, 2 * ND)))


class Record(NamedTuple):
    """What advance records: output rows, peak eccentricities, stop information."""

    t_out: np.ndarray    # (n_out,) output times
    rows: np.ndarray     # (n_out, n_m + 3 n_r): η, ring (x, y), ring spin
    pos: np.ndarray      # (1,) int64: rows written so far
    emax: np.ndarray     # (n_r, 2) largest ε of every film at step ends and output times
    info: np.ndarray     # (NINFO,)
