"""The static equilibrium the run-up starts from: state y (velocities zero, no unbalance) of the
packed model (`frbenv.nonlinear.model`) at one speed, found by a Newton on the modal
coordinates, the ring positions and (torque balance) the ring speeds with the run-up's own films.

The Newton starts from the linear screen's static solution: the FE static deflection with every
fluid-film bearing pinned (`frbenv.rotor.static_deflection`, the loads of
``frbenv.linear.system.prepare``) and each ring at its `frbenv.films.ring.ring_equilibrium`
under that reaction (as ``frbenv.linear.system.film_equilibria``), the journals moved there by a
rigid-body motion (`_guess`).

* One or two floating ring bearings (plus any linear bearings): one Newton at the full weight
  from that guess (`_equilibrium`; two film bearings share the weight as a statically
  determinate beam, so the guess is close).
* Three or more: the pinned reactions are those of infinitely stiff supports; on its films the
  rotor shares its weight otherwise (the shaft is stiffer than the films) and no rigid line puts
  three journals at their rings' equilibria, so a Newton at the full weight from there fails
  (singular once a film clamps). `_equilibrium_continued` takes the same guess at a small
  fraction ``S0`` of the weight (films nearly centred and nearly linear, the guess close), then
  follows the equilibrium in the load fraction s → 1 (gravity of the shaft and of the rings
  scaled together; secant predictor, the same Newton as corrector, the step halved when it
  fails). The last Newton is at the full weight with the model as packed.

An equilibrium that cannot be found raises `ConvergenceError` (a
message, never a traceback, at the CLI; a singular Newton matrix too); prepare._start_state then
tries other start speeds.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from frbenv.model.design import Design, is_semi_floating
from frbenv.model.errors import ConvergenceError
from frbenv.model.units import RPM_TO_RAD_S
from frbenv.nonlinear import layout as lay
from frbenv.nonlinear.model import FdmOptions, _Model
from frbenv.nonlinear.rhs_kernels import rhs, rhs_fd_jacobian
from frbenv.rotor import DOF_PER_NODE, static_deflection


#: first load fraction of the continuation (three or more floating ring bearings), and the
#: smallest one tried (÷1000 each time its Newton fails: a heavy rotor, a strong gravity_m_s2)
S0, S_MIN = 1e-3, 1e-9
#: smallest continuation step, as a factor on the load fraction
MIN_STEP_FACTOR = 1.01


def static_equilibrium(model: _Model, design: Design, speed_rpm: float, ring_ratio: tuple | None,
                       film_models: tuple | None = None, fdm_opts: FdmOptions | None = None,
                       pressure_torque: bool = True, static=None) -> np.ndarray:
    """State y in static equilibrium at ``speed_rpm``: one Newton for up to two floating ring
    bearings, the load continuation for three or more (module docstring). ``static``:
    ``static_deflection(design, model.rotor)``, the guess's start (it does not depend on the speed:
    a caller solving at many speeds passes it once; the result is the same)."""
    if model.nr <= 2:
        return _equilibrium(model, design, speed_rpm, ring_ratio, film_models, fdm_opts, pressure_torque,
                            static)[0]
    return _equilibrium_continued(model, design, speed_rpm, ring_ratio, film_models, fdm_opts, pressure_torque)


def _equilibrium(model: _Model, design: Design, speed_rpm: float, ring_ratio: tuple | None,
                 film_models: tuple | None = None, fdm_opts: FdmOptions | None = None,
                 pressure_torque: bool = True, static=None):
    """(y, ring equilibria of the guess): one Newton at the full weight from `_guess`.

    Initial guess of every ring from the ring equilibrium of its film model (fdm: the same grid
    and cavitation); the Newton on the whole model then uses the run-up's own films."""
    omega = speed_rpm * RPM_TO_RAD_S
    y0, eqs = _guess(model, design, speed_rpm, ring_ratio, film_models, fdm_opts, pressure_torque, static=static)
    iu, ir, scale = _unknowns(model, ring_ratio, omega)
    y = _newton(model, y0, iu, ir, scale, speed_rpm)
    return _fixed_ratio(model, y, ring_ratio, omega), eqs


def _equilibrium_continued(model: _Model, design: Design, speed_rpm: float, ring_ratio: tuple | None,
                           film_models: tuple | None = None, fdm_opts: FdmOptions | None = None,
                           pressure_torque: bool = True) -> np.ndarray:
    """y at the full weight by continuation in the load fraction s from ``S0`` (module docstring)."""
    omega = speed_rpm * RPM_TO_RAD_S
    g = float(model.fpar[lay.FP_GRAVITY])
    iu, ir, scale = _unknowns(model, ring_ratio, omega)
    s = S0
    while True:                                  # the first fraction: smaller until the Newton converges
        first = _loaded(model, s)
        y0, _ = _guess(first, design, speed_rpm, ring_ratio, film_models, fdm_opts, pressure_torque,
                       g_static=s * g)
        try:
            y = _newton(first, y0, iu, ir, scale, speed_rpm)
            break
        except ConvergenceError as exc:
            if s <= S_MIN:
                raise ConvergenceError(
                    f"static equilibrium of the run-up model at {speed_rpm:g} rpm: no equilibrium on its "
                    f"{model.nr} floating ring bearings even at {s:g} of the rotor weight (the start of "
                    f"the load continuation)", last=exc.last) from None
            s /= 1000.0
    prev = None
    max_log_step = -math.log10(s) / 3            # three steps to the full weight if all goes well
    log_step = max_log_step
    while s < 1.0:
        s_new = min(1.0, s * 10.0 ** log_step)
        guess = y if prev is None else y + (y - prev[1]) * ((s_new - s) / (s - prev[0]))
        try:
            y_new = _newton(model if s_new == 1.0 else _loaded(model, s_new), guess, iu, ir, scale,
                            speed_rpm, max_iter=30)
        except ConvergenceError:
            log_step /= 2
            if 10.0 ** log_step < MIN_STEP_FACTOR:
                raise ConvergenceError(
                    f"static equilibrium of the run-up model at {speed_rpm:g} rpm: the load "
                    f"continuation on its {model.nr} floating ring bearings stopped at {s:.4g} of "
                    f"the rotor weight (a load {MIN_STEP_FACTOR - 1:.0%} higher gives no converged "
                    f"Newton: a film near contact, or no equilibrium at this speed)",
                    last=y[iu]) from None
            continue
        prev, s, y = (s, y), s_new, y_new
        log_step = min(1.5 * log_step, max_log_step)
    return _fixed_ratio(model, y, ring_ratio, omega)


def _loaded(model: _Model, s: float) -> _Model:
    """The model under the fraction s of its weight (shaft and rings)."""
    fpar = model.fpar.copy()
    fpar[lay.FP_GRAVITY] *= s
    return dataclasses.replace(model, fg=np.ascontiguousarray(model.fg * s), fpar=fpar)


def _guess(model: _Model, design: Design, speed_rpm: float, ring_ratio: tuple | None,
           film_models: tuple | None, fdm_opts: FdmOptions | None, pressure_torque: bool,
           g_static: float | None = None, static=None):
    """(y0, ring equilibria): FRB equilibria under the pinned static reactions + static deflection
    (pinned at the bearings; at gravity ``g_static``, default the standard one) + the rigid-body
    motion putting the journals at their equilibrium positions (least squares). ``static``: that
    deflection at the standard gravity when the caller has it (``g_static`` None)."""
    from frbenv.films.ring import ring_equilibrium
    nm, nr = model.nm, model.nr
    n = model.n_state
    rotor = model.rotor
    if static is None or g_static is not None:
        static = (static_deflection(design, rotor) if g_static is None else
                  static_deflection(design, rotor, g_m_s2=g_static))
    q = static.displacement_m.copy()
    y0 = np.zeros(n)
    eqs = []
    if nr:
        for k, b in enumerate(model.frbs):
            mu = (float(model.bpar[k, lay.B_MU_I]), float(model.bpar[k, lay.B_MU_O]))   # thermal: as packed
            extra = {}
            if film_models and film_models[k] == "fdm":
                from frbenv.films.fdm import FdmGrid
                extra = dict(film_model="fdm", grid=FdmGrid(*fdm_opts.grid),
                             cavitation=fdm_opts.cavitation, oil=design.oil)
            eq = ring_equilibrium(b, extra.pop("oil", None), speed_rpm,
                                  static.load_on_bearing_n(b.name),
                                  ring_speed_ratio=None if ring_ratio is None else ring_ratio[k],
                                  pressure_torque=pressure_torque, viscosities_pa_s=mu,
                                  gravity_m_s2=float(model.fpar[lay.FP_GRAVITY]), **extra)
            eqs.append(eq)
            j = 2 * nm + 4 * k
            y0[j:j + 2] = eq.ring_position_m
            y0[2 * nm + 4 * nr + k] = eq.ring_speed_rad_s
        # rigid-body motion putting the journals at their equilibrium positions
        zc = rotor.node_z_m
        for c in range(2):
            A = np.array([[1.0, zc[b.node]] for b in model.frbs])
            target = np.array([eq.journal_position_m[c] for eq in eqs])
            coef, *_ = np.linalg.lstsq(A, target, rcond=None)
            q[c::DOF_PER_NODE] += coef[0] + coef[1] * zc
            # rotations: θy = dx/dz, θx = −dy/dz
            q[(3 if c == 0 else 2)::DOF_PER_NODE] += coef[1] if c == 0 else -coef[1]
    y0[:nm] = model.basis.phi.T @ (rotor.M @ q)
    return y0, eqs


def _unknowns(model: _Model, ring_ratio: tuple | None, omega: float):
    """(iu, ir, scale): the unknowns' indices in y (η, ring positions, ring speeds with the torque
    balance), their residual rows (the matching accelerations) and their scales."""
    nm, nr = model.nm, model.nr
    rotor = model.rotor
    spin = nr and ring_ratio is None
    # semi-floating rings: centred at rest, spin 0 (no static equilibrium of a squeeze film)
    free = [k for k, b in enumerate(model.frbs) if not is_semi_floating(b)]
    iu = list(range(nm)) + [2 * nm + 4 * k + c for k in free for c in (0, 1)]
    ir = list(range(nm, 2 * nm)) + [2 * nm + 4 * k + c for k in free for c in (2, 3)]
    if spin:
        iu += [2 * nm + 4 * nr + k for k in free]
        ir += [2 * nm + 4 * nr + k for k in free]
    iu = np.array(iu)
    ir = np.array(ir)
    phimax = np.abs(model.basis.phi[np.r_[0:rotor.n_dof:4, 1:rotor.n_dof:4]]).max(axis=0)
    cref = min([b.inner_clearance_m for b in model.frbs] or [1e-5])
    scale = np.concatenate([cref / np.maximum(phimax, 1e-300), np.full(2 * len(free), cref),
                            np.full(len(free) if spin else 0, omega)])
    return iu, ir, scale


def _newton(model: _Model, y0: np.ndarray, iu: np.ndarray, ir: np.ndarray, scale: np.ndarray,
            speed_rpm: float, max_iter: int = 60) -> np.ndarray:
    """y0 with its unknowns y[iu] solved for rhs(y)[ir] = 0 (central-difference Jacobian,
    `frbenv.nonlinear.rhs_kernels.rhs_fd_jacobian`; backtracking on the row-scaled residual);
    ConvergenceError after ``max_iter`` iterations or on a singular Jacobian."""
    n = model.n_state
    nm = model.nm
    omega = speed_rpm * RPM_TO_RAD_S
    tp = np.array([0.0, 1.0])
    wp = np.array([omega, omega])
    php = np.array([0.0, omega])
    args = model.args(tp, wp, php, unbalance=False)
    work = np.zeros(3 * n + 2 * nm)
    dy = np.zeros(n)

    def resid(u):
        y = y0.copy()
        y[iu] = u * scale
        rhs(0.0, y, dy, *args, work)
        return dy[ir].copy()

    u = y0[iu] / scale
    r = resid(u)
    for it in range(max_iter):
        J = np.empty((len(u), len(u)))
        rhs_fd_jacobian(u, y0, iu, ir, scale, *args, work, J)
        rowscale = np.maximum(np.abs(J).max(axis=1), 1e-300)
        try:
            step = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            raise ConvergenceError(f"static equilibrium of the run-up model at {speed_rpm:g} rpm did not "
                                   "converge (singular Newton matrix; a film clamped at contact?)",
                                   last=u * scale) from None
        lam_ = 1.0
        f0 = np.linalg.norm(r / rowscale)
        while True:
            un = u + lam_ * step
            rn = resid(un)
            if np.all(np.isfinite(rn)) and np.linalg.norm(rn / rowscale) <= (1 - 1e-4 * lam_) * f0 + 1e-300:
                break
            lam_ *= 0.5
            if lam_ < 1e-6:
                break
        u, r = un, rn
        if np.max(np.abs(lam_ * step)) < 1e-11:
            break
    else:
        raise ConvergenceError(f"static equilibrium of the run-up model at {speed_rpm:g} rpm did not "
                               "converge", last=u * scale)
    y = y0.copy()
    y[iu] = u * scale
    return y


def _fixed_ratio(model: _Model, y: np.ndarray, ring_ratio: tuple | None, omega: float) -> np.ndarray:
    """y with the ring speeds at the fixed ratios (ring_speed= a ratio), as the kernels hold them."""
    if ring_ratio is not None and model.nr:
        y[2 * model.nm + 4 * model.nr:] = np.asarray(ring_ratio) * omega
    return y
