"""The run-up model packed for the kernels: a design, its modal basis and its films as the arrays of
`frbenv.nonlinear.layout`; the speed profile; the initial perturbation (the static equilibrium
the run starts from: `frbenv.nonlinear.equilibrium`).

The model (paper Eq. 6) is described in `frbenv.nonlinear.runup` and docs/runup.md; DOF order
and sign conventions in docs/architecture.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from frbenv.model.checks import real
from frbenv.model.design import Design, LinearBearing, PlainJournalBearing, is_semi_floating
from frbenv.model.oil import film_viscosities_pa_s
from frbenv.model.units import RPM_TO_RAD_S
from frbenv.nonlinear import layout as lay
from frbenv.nonlinear.layout import FdmArrays, ModelArrays, Profile, ShortFilms
from frbenv.nonlinear.modal_basis import ModalBasis
from frbenv.nonlinear.rhs_kernels import speed_at
from frbenv.rotor import DOF_PER_NODE, Rotor

__all__ = ["FdmOptions", "FDM_JACOBIANS"]


@dataclass(frozen=True)
class _Model:
    """A design packed for the kernels (layout.ModelArrays fields, plus the basis, rotor, bearings)."""

    basis: ModalBasis
    ipar: np.ndarray
    fpar: np.ndarray
    lam: np.ndarray
    cdiag: np.ndarray
    coff: np.ndarray
    gm: np.ndarray
    fg: np.ndarray
    phib: np.ndarray
    bpar: np.ndarray
    phil: np.ndarray
    lpar: np.ndarray
    phiu: np.ndarray
    upar: np.ndarray
    frbs: tuple
    rotor: Rotor
    fdm: FdmArrays | ShortFilms | None = None     # the fdm films (see _fdm_arrays; all short: _short_arrays)

    @property
    def nm(self) -> int:
        return int(self.ipar[lay.P_NM])

    @property
    def nr(self) -> int:
        return int(self.ipar[lay.P_NR])

    @property
    def n_state(self) -> int:
        return 2 * self.nm + 5 * self.nr

    def args(self, tp, wp, php, *, unbalance=True) -> tuple[ModelArrays, Profile, FdmArrays]:
        """(model, profile, fdm films): the leading arguments of rhs_kernels.derivs and rhs."""
        phiu, upar = (self.phiu, self.upar) if unbalance else (self.phiu[:0], self.upar[:0])
        ipar = self.ipar.copy()
        ipar[lay.P_NU] = phiu.shape[0]
        arrays = ModelArrays(ipar, self.fpar, self.lam, self.cdiag, self.coff, self.gm, self.fg,
                             self.phib, self.bpar, self.phil, self.lpar, np.ascontiguousarray(phiu),
                             np.ascontiguousarray(upar))
        return arrays, Profile(tp, wp, php), self.fdm


def _rows(phi: np.ndarray, node: int) -> np.ndarray:
    return np.ascontiguousarray(phi[[DOF_PER_NODE * node, DOF_PER_NODE * node + 1], :])


def _short_arrays(nr: int) -> ShortFilms:
    """The fdm argument of the kernels when every film is short (flags 0; layout.ShortFilms: the
    kernels compiled for it contain no finite-difference film code)."""
    n = max(nr, 1)
    return ShortFilms(np.zeros((n, lay.NF)), np.zeros((1, 1, 1)), np.zeros((n, 3, lay.ND)))


#: Newton matrix of the ring solve with fdm films (see film_kernels.ring_newton_fdm)
FDM_JACOBIANS = {"short": lay.JAC_SHORT, "fd-stage": lay.JAC_FD_STAGE, "fd-step": lay.JAC_FD_STEP,
                 "fd-reuse": lay.JAC_FD_REUSE}


@dataclass(frozen=True)
class FdmOptions:
    """Finite-difference film options of a run-up (bearings with film_model "fdm").

    Parameters
    ----------
    grid : (int, int)
        (n_θ, n_z), as in `frbenv.films.fdm.make_grid`.
    cavitation : {"gumbel", "reynolds", "none"}
    jacobian : str
        The Newton matrix of the implicit ring solve (`FDM_JACOBIANS`).
    sor_tol : float
        SOR stop of films with feed holes (the ring Newton needs forces to ~1e-10 relative).
    refresh_rate : float
        The contraction above which "fd-reuse" recomputes its Jacobian.
    newton_tol_factor : float
        Multiplies the ring Newton tolerance (1e-3 atol; default 1: a larger factor saves few film
        solves and costs accuracy, benchmarks/RESULTS.md, section "Costs and accuracies that
        docstrings quoted").
    """

    grid: tuple = (48, 12)
    cavitation: str = "gumbel"
    jacobian: str = "fd-step"
    sor_tol: float = 1e-10
    refresh_rate: float = 0.1
    newton_tol_factor: float = 1.0


def _fdm_arrays(design: Design, frbs, kinds, opts: FdmOptions) -> FdmArrays:
    """Packed grids, parameters (layout F_*) and buffers of the fdm films."""
    from frbenv.films import fdm as R
    from frbenv.films import fdm_kernels as rek
    if opts.jacobian not in FDM_JACOBIANS:
        raise ValueError(f"fdm_jacobian must be one of {sorted(FDM_JACOBIANS)}, got {opts.jacobian!r}")
    try:
        grid = R.FdmGrid(*opts.grid)
    except TypeError:
        raise ValueError(f"fdm_grid must be (n_theta, n_z), got {opts.grid!r}") from None
    nr = len(frbs)
    grids, fr = [], np.zeros((max(nr, 1), lay.NF))
    for k, (b, kind) in enumerate(zip(frbs, kinds)):
        feed = getattr(b, "feed", None)
        fi = feed.inner if feed is not None else None
        fo = feed.outer if feed is not None else None
        if kind == "fdm":
            R.check_bearing_feed(b, f"bearing {b.name!r} feed")
        for f in (fi, fo):
            grids.append(R.make_grid(grid, f, cavitation=opts.cavitation, tol=opts.sor_tol,
                                     max_iter=20000))
        fr[k, lay.F_IS_FDM] = 1.0 if kind == "fdm" else 0.0
        fr[k, lay.F_PS_INNER] = feed.supply_pa("inner", design.oil) if fi is not None else 0.0
        fr[k, lay.F_PS_OUTER] = feed.supply_pa("outer", design.oil) if fo is not None else 0.0
        fr[k, lay.F_CENTRIFUGAL] = 1.0 if (fi is not None and feed.ring_centrifugal) else 0.0
        fr[k, lay.F_DENSITY] = feed.oil_density_kg_m3 if feed is not None else R.OIL_DENSITY_KG_M3
        fr[k, lay.F_DR2] = b.ring_outer_radius_m ** 2 - b.journal_radius_m ** 2
        fr[k, lay.F_JACOBIAN] = FDM_JACOBIANS[opts.jacobian]
        fr[k, lay.F_TOL_FACTOR] = opts.newton_tol_factor     # feed angles 0, fields cold, no solves
    # packed grids differ in length with the axial layout (a groove's land has one unknown level
    # less): zero-padded rows (the kernel reads its tables at the offsets of the header)
    fgrid = np.zeros((max(len(grids), 1), max([g.size for g in grids] or [1])))
    for i, g in enumerate(grids):
        fgrid[i, :g.size] = g
    p, work, mask = R.new_buffers(grids[0])
    # extra rows: the interleaved direct solve of fdm_kernels._direct_batched (same numbers)
    m_max = max(int(g[rek.G_M]) for g in grids)
    work = np.zeros((rek.N_COLS + 4 + 4 * m_max, work.shape[1]))
    fp = np.zeros((max(2 * nr, 1),) + p.shape)
    fjac = np.zeros((max(nr, 1), 3, lay.ND))
    fjac[:, lay.J_STATE, lay.JS_RATE] = 1.0        # no contraction rate measured yet
    fjac[:, lay.J_STATE, lay.JS_REFRESH] = 1.0     # the FD Jacobian must be computed first
    fjac[:, lay.J_STATE, lay.JS_REFRESH_RATE] = opts.refresh_rate
    assert work.shape[0] >= rek.N_COLS + 4
    return FdmArrays(fgrid, fr, fp, work, mask, fjac)


def _pack(design: Design, basis: ModalBasis, rotor: Rotor, *, unbalance_scale: float,
          ring_ratio: float | None, implicit_modes: bool, gravity_m_s2: float,
          film_models: tuple | None = None, fdm_options: "FdmOptions | None" = None,
          pressure_torque: bool = True) -> _Model:
    phi = basis.phi
    nm = basis.n_modes
    frbs = design.floating_ring_bearings
    if any(isinstance(b, PlainJournalBearing) for b in design.bearings):
        raise ValueError(f"design {design.name!r}: the run-up supports floating ring and linear "
                         "bearings; plain_journal bearings are not in its model")
    lins = [b for b in design.bearings if isinstance(b, LinearBearing)]
    mu_i, mu_o = film_viscosities_pa_s(design.oil) if frbs else (0.0, 0.0)
    bpar = np.zeros((max(len(frbs), 1), lay.NB))
    phib = np.zeros((max(len(frbs), 1), 2, nm))
    for k, b in enumerate(frbs):
        # in the B_* order of layout
        bpar[k] = (mu_i, b.journal_radius_m, b.inner_length_m, b.inner_clearance_m,
                   mu_o, b.ring_outer_radius_m, b.outer_length_m, b.outer_clearance_m,
                   b.ring_mass, math.inf if is_semi_floating(b) else b.ring_polar_inertia,   # inf: spin held at 0
                   0.0 if ring_ratio is None else ring_ratio[k],
                   1.0 if pressure_torque else 0.0)
        phib[k] = _rows(phi, b.node)
    phil = np.zeros((max(len(lins), 1), 2, nm))
    lpar = np.zeros((max(len(lins), 1), lay.NL))
    for k, b in enumerate(lins):
        phil[k] = _rows(phi, b.node)
        lpar[k, lay.L_K:lay.L_K + 4] = np.asarray(b.stiffness_n_m).ravel()
        lpar[k, lay.L_C:lay.L_C + 4] = np.asarray(b.damping_ns_m).ravel()
    unb = [u for u in design.unbalance if u.magnitude_kgm > 0]
    phiu = np.zeros((max(len(unb), 1), 2, nm))
    upar = np.zeros((max(len(unb), 1), lay.NU))
    for k, u in enumerate(unb):
        phiu[k] = _rows(phi, u.node)
        upar[k] = (u.magnitude_kgm * unbalance_scale, math.radians(u.phase_deg))
    Cm = phi.T @ rotor.C @ phi
    cdiag = np.ascontiguousarray(np.diag(Cm).copy())
    coff = np.ascontiguousarray(Cm - np.diag(cdiag))
    gm = np.ascontiguousarray(phi.T @ rotor.G @ phi)
    fg = np.ascontiguousarray(phi.T @ rotor.gravity_force(gravity_m_s2))
    same_plane = basis.plane[:, None] == basis.plane[None, :]
    cross_only = bool(np.all(gm[same_plane] == 0.0)) and np.all(basis.plane[0::2] == "x")
    # in the P_* order of layout
    ipar = np.array([nm, len(frbs), len(unb), len(lins), int(implicit_modes),
                     int(ring_ratio is not None), int(cross_only), int(np.any(coff != 0.0)), 0],
                    dtype=np.int64)
    fpar = np.array([gravity_m_s2])
    return _Model(basis=basis, ipar=ipar, fpar=fpar, lam=np.ascontiguousarray(basis.omega2),
                  cdiag=cdiag, coff=coff, gm=gm, fg=fg, phib=phib, bpar=bpar, phil=phil, lpar=lpar,
                  phiu=phiu, upar=upar, frbs=frbs, rotor=rotor,
                  fdm=(_fdm_arrays(design, frbs, film_models, fdm_options or FdmOptions())
                       if film_models and "fdm" in film_models else _short_arrays(len(frbs))))



# ---------------------------------------------------------------------------------------------
# speed profile
def _profile(start_rpm, stop_rpm, duration_s, profile) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """Piecewise-linear Ω(t) table (t, Ω rad/s, φ at the knots) and a label."""
    if profile is None:
        tp = np.array([0.0, duration_s])
        rpm = np.array([start_rpm, stop_rpm], dtype=float)
        kind = "constant" if start_rpm == stop_rpm else "linear"
    elif callable(profile):
        n = max(2001, int(math.ceil(duration_s / 5e-4)) + 1)
        tp = np.linspace(0.0, duration_s, n)
        rpm = np.array([float(profile(float(t))) for t in tp])
        kind = "callable (sampled every %.3g s, linear between)" % (duration_s / (n - 1))
    else:
        try:
            t_in, r_in = profile
        except (TypeError, ValueError):
            raise TypeError("profile must be None, a callable t_s -> speed_rpm, or a pair of "
                            "arrays (t_s, speed_rpm)") from None
        tp = np.asarray(t_in, dtype=float)
        rpm = np.asarray(r_in, dtype=float)
        if tp.ndim != 1 or rpm.shape != tp.shape or tp.size < 2:
            raise ValueError("profile (t_s, speed_rpm) must be two 1-D arrays of the same length >= 2")
        if not np.all(np.diff(tp) > 0):
            raise ValueError("profile t_s must be strictly increasing")
        if tp[0] > 0.0 or tp[-1] < duration_s:
            raise ValueError(f"profile t_s must cover [0, duration_s] = [0, {duration_s}], "
                             f"got [{tp[0]}, {tp[-1]}]")
        kind = "table"
    if not np.all(np.isfinite(rpm)) or np.any(rpm <= 0):
        raise ValueError("the speed profile must be finite and > 0 rpm everywhere (the films carry "
                         "no load at rest)")
    wp = rpm * RPM_TO_RAD_S
    php = np.concatenate([[0.0], np.cumsum(0.5 * (wp[1:] + wp[:-1]) * np.diff(tp))])
    if tp[0] < 0.0:   # shift so that φ(0) = 0
        _, _, phi0 = speed_at(0.0, tp, wp, php)
        php = php - phi0
    return (np.ascontiguousarray(tp), np.ascontiguousarray(wp), np.ascontiguousarray(php), kind)


def _speed_angle(t: np.ndarray, tp, wp, php) -> tuple[np.ndarray, np.ndarray]:
    """Ω and φ of the piecewise-linear profile at the times t (vectorised rhs_kernels.speed_at)."""
    i = np.clip(np.searchsorted(tp, t, side="right") - 1, 0, len(tp) - 2) if len(tp) > 1 else \
        np.zeros(len(t), dtype=int)
    if len(tp) == 1:
        return np.full(len(t), wp[0]), php[0] + wp[0] * (t - tp[0])
    slope = np.diff(wp) / np.diff(tp)
    dt = t - tp[i]
    inside = (t >= tp[0]) & (t <= tp[-1])
    a = np.where(inside, slope[i], 0.0)
    dt_h = np.where(t < tp[0], t - tp[0], np.where(t > tp[-1], t - tp[-1], dt))
    w0 = np.where(t < tp[0], wp[0], np.where(t > tp[-1], wp[-1], wp[i]))
    p0 = np.where(t < tp[0], php[0], np.where(t > tp[-1], php[-1], php[i]))
    return w0 + a * dt_h, p0 + w0 * dt_h + 0.5 * a * dt_h**2



def _perturbation(model: _Model, perturbation, seed) -> np.ndarray:
    nm, nr = model.nm, model.nr
    rotor = model.rotor
    dy = np.zeros(model.n_state)
    if np.isscalar(perturbation):
        size = real(perturbation, "perturbation", low=0.0, low_open=True)
        rng = np.random.default_rng(seed)
        # journal displacements: a rigid-body motion with random journal offsets
        q = np.zeros(rotor.n_dof)
        zc = rotor.node_z_m
        if nr >= 1:
            ci = model.bpar[:nr, lay.B_C_I]
            for c in range(2):
                target = rng.uniform(-1, 1, nr) * size * ci
                A = np.array([[1.0, zc[b.node]] for b in model.frbs])
                coef, *_ = np.linalg.lstsq(A, target, rcond=None)
                q[c::DOF_PER_NODE] += coef[0] + coef[1] * zc
                q[(3 if c == 0 else 2)::DOF_PER_NODE] += coef[1] if c == 0 else -coef[1]
            for k in range(nr):
                j = 2 * nm + 4 * k
                dy[j:j + 2] = rng.uniform(-1, 1, 2) * size * model.bpar[k, lay.B_C_O]
        dy[:nm] = model.basis.phi.T @ (rotor.M @ q)
        return dy
    try:
        dq, dv = (np.asarray(a, dtype=float) for a in perturbation)
    except (TypeError, ValueError):
        raise TypeError("perturbation must be a float or a pair (dq, dv) of arrays") from None
    n_lin = rotor.n_dof + 2 * nr
    if dq.shape != (n_lin,) or dv.shape != (n_lin,):
        raise ValueError(f"perturbation (dq, dv) must each have shape ({n_lin},) (shaft DOFs, then "
                         f"each ring's x, y), got {dq.shape}, {dv.shape}")
    if not (np.all(np.isfinite(dq)) and np.all(np.isfinite(dv))):
        raise ValueError("perturbation must be finite")
    PM = model.basis.phi.T @ rotor.M
    dy[:nm] = PM @ dq[:rotor.n_dof]
    dy[nm:2 * nm] = PM @ dv[:rotor.n_dof]
    for k in range(nr):
        j = 2 * nm + 4 * k
        dy[j:j + 2] = dq[rotor.n_dof + 2 * k:rotor.n_dof + 2 * k + 2]
        dy[j + 2:j + 4] = dv[rotor.n_dof + 2 * k:rotor.n_dof + 2 * k + 2]
    return dy
