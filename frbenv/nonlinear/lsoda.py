"""The run-up integrated by SciPy: `solve_ivp_runup`, the cross-check of the IMEX stepper and
the reference route of benchmarks/bench_runup.py."""
from __future__ import annotations

import math
import time

import numpy as np

from frbenv.model.design import Design
from frbenv.model.errors import InputError, SimulationError
from frbenv.model.units import GRAVITY_M_S2, RAD_S_TO_RPM
from frbenv.nonlinear import layout as lay
from frbenv.nonlinear.model import _speed_angle
from frbenv.nonlinear.prepare import _finish, _setup
from frbenv.nonlinear.result import RunUp
from frbenv.nonlinear.rhs_kernels import rhs, speed_at
from frbenv.nonlinear.settings import DEFAULT_SOLVER, DEFAULT_UNBALANCE_SCALE, SolverSettings

__all__ = ["solve_ivp_runup"]

#: the model options of simulate and their defaults
MODEL_OPTIONS = dict(profile=None, unbalance_scale=DEFAULT_UNBALANCE_SCALE, contact_limit=0.98,
                     ring_speed="torque", n_modes=None, cutoff_hz=None, static_correction=False,
                     perturbation=None, seed=None, gravity_m_s2=GRAVITY_M_S2, film_model=None,
                     fdm_grid=(48, 12), fdm_cavitation="gumbel", pressure_torque=True)


def solve_ivp_runup(design: Design, start_rpm: float, stop_rpm: float, duration_s: float, *,
                    method: str = "LSODA", solver: SolverSettings = DEFAULT_SOLVER,
                    **options) -> RunUp:
    """The same run-up (same model, equilibrium, tolerances per component, output grid) integrated
    by `scipy.integrate.solve_ivp` driving the numba right-hand side ``rhs``.

    A cross-check and the benchmark's reference route; no contact detection. ``method`` is the
    SciPy method ("LSODA", "Radau", "BDF", ...). Of ``solver`` (`SolverSettings`) it takes
    ``rtol``, ``atol`` (per component as in `simulate`),
    ``samples_per_rev`` and ``max_step_s`` (SciPy's ``max_step``; None: unbounded); the tableau,
    ``implicit_modes``, ``max_steps`` and ``fdm_jacobian`` do not apply, and ``fixed_step_s``
    must be None.

    Parameters
    ----------
    design : Design
    start_rpm, stop_rpm : float
        Speeds at t = 0 and t = ``duration_s``, rpm.
    duration_s : float
        Simulated time, s.
    method : str
        The `scipy.integrate.solve_ivp` method.
    solver : SolverSettings
    **options
        The model options of `simulate` (``unbalance_scale``, ``ring_speed``, ``n_modes``, ...).

    Returns
    -------
    RunUp

    Raises
    ------
    TypeError
        An unknown option or a ``solver`` that is not a SolverSettings.
    InputError
        ``solver.fixed_step_s`` given.
    SimulationError
        SciPy's integration failed.
    """
    import scipy.integrate
    t_wall = time.perf_counter()
    unknown = set(options) - set(MODEL_OPTIONS)
    if unknown:
        raise TypeError(f"solve_ivp_runup: unknown options {sorted(unknown)}")
    if not isinstance(solver, SolverSettings):
        raise TypeError(f"solver must be a SolverSettings, got {type(solver).__name__}")
    if solver.fixed_step_s is not None:
        raise InputError("solve_ivp_runup: fixed_step_s does not apply (SciPy's methods are adaptive)")
    kw = dict(MODEL_OPTIONS)
    kw.update(options)
    S = _setup(design, start_rpm, stop_rpm, duration_s, solver=solver, **kw)
    model = S.model
    nm, nr, n = model.nm, model.nr, model.n_state
    args = model.args(S.tp, S.wp, S.php)
    work = np.zeros(3 * n + 2 * nm)
    calls = [0]

    def fun(t, y):
        dy = np.empty(n)
        rhs(t, y, dy, *args, work)
        calls[0] += 1
        return dy

    extra = {} if solver.max_step_s is None else {"max_step": solver.max_step_s}
    t_k = time.perf_counter()
    sol = scipy.integrate.solve_ivp(fun, (0.0, S.duration_s), S.y0, method=method, rtol=solver.rtol,
                                    atol=S.atol_v, t_eval=S.t_out, **extra)
    t_k = time.perf_counter() - t_k
    if sol.status != 0:
        raise SimulationError(f"solve_ivp ({method}) failed: {sol.message}", t_s=float(sol.t[-1]),
                              speed_rpm=float(speed_at(sol.t[-1], S.tp, S.wp, S.php)[0] * RAD_S_TO_RPM),
                              bearing="", film="", eccentricity=math.nan)
    Y = sol.y
    rows = [Y[:nm]] + [Y[2 * nm + 4 * k + c][None] for k in range(nr) for c in (0, 1)] \
        + [Y[2 * nm + 4 * nr:2 * nm + 5 * nr]]
    out = np.concatenate(rows, axis=0).T
    if model.ipar[lay.P_FIXED_RATIO]:
        om, _ = _speed_angle(S.t_out[:out.shape[0]], S.tp, S.wp, S.php)
        out[:, nm + 2 * nr:] = model.bpar[:nr, lay.B_RATIO][None, :] * om[:, None]
    peak = np.zeros((nr, 2))
    stats = {"steps": int(sol.t.size), "rejected": 0, "rhs_evaluations": int(sol.nfev),
             "jacobian_evaluations": int(sol.njev), "integration_wall_s": t_k,
             "method": f"scipy {method}"}
    r = _finish(S, out, peak, None, stats, t_wall)
    if nr:
        r.peak_eccentricity[:] = r.eccentricity.max(axis=0)
    return r
