"""The run-up model at constant speed as a flow map: y(t0) → y(t0 + T), for steady responses.

`Flow` packs a design once (the model of `frbenv.nonlinear.runup.simulate`, at one
speed) and integrates it from any state with the same IMEX stepper and settings. Without
unbalance the system is autonomous; with unbalance the forcing phase is Ω t, so ``t0`` matters.
The state is the kernels' (`frbenv.nonlinear.layout`): ``[η, η̇, ring (x, y, ẋ, ẏ)..., Ω_r...]``
in modal coordinates; `Flow.physical` turns output rows into station, journal and ring
displacements.
"""
from __future__ import annotations

import math

import numpy as np

from frbenv.model.checks import real
from frbenv.model.design import Design
from frbenv.model.errors import InputError
from frbenv.nonlinear import layout as lay
from frbenv.nonlinear.layout import Controls, Record
from frbenv.nonlinear.model import _rows
from frbenv.nonlinear.prepare import _setup
from frbenv.nonlinear.rhs_kernels import derivs
from frbenv.nonlinear.settings import DEFAULT_SOLVER, SolverSettings
from frbenv.nonlinear.stepper_kernels import advance

__all__ = ["Flow", "FlowResult"]

#: tolerance of the ring Newton solves, as a fraction of the ring position atol (as simulate)
_NEWTON_TOL = 1e-3
#: `Flow.tangent` carries its directions in a multiple of this many columns (zeros added; each column's
#: arithmetic is its own, so the others are bit for bit the same): the kernels' inner loops over the
#: columns then have no scalar remainder (measured on the baseline, 46 directions and the speed's:
#: 48 columns cost 0.92 of 47)
TANGENT_COLUMNS = 8


class FlowResult:
    """One integration of a `Flow`: end state, status, output rows and step counts."""

    __slots__ = ("y", "t_s", "rows", "status", "stop_reason", "t_stop_s", "steps", "rejected",
                 "peak_eccentricity")

    def __init__(self, y, t_s, rows, status, t_stop_s, steps, rejected, peak_eccentricity):
        self.y = y                        # state at the end; after a contact: at the start of the step
                                          # in which it occurred (t_stop_s is the contact time)
        self.t_s = t_s                    # output times, s
        self.rows = rows                  # (len(t_s), n_m + 3 n_r) output rows [η, ring x, y, Ω_r]
        self.status = status              # layout status code
        self.stop_reason = lay.STOP_REASON[status]
        self.t_stop_s = t_stop_s          # where the integration stopped, s
        self.steps = steps                # accepted steps
        self.rejected = rejected          # rejected steps
        self.peak_eccentricity = peak_eccentricity   # (n_r, 2) largest ε inner/outer seen

    @property
    def completed(self) -> bool:
        return self.status == lay.OK


class Flow:
    """The run-up model of ``design`` at the constant speed ``speed_rpm`` (rpm > 0).

    Keywords are those of `frbenv.nonlinear.runup.simulate` that describe the model
    (``unbalance_scale`` defaults to 0 here: the autonomous system). ``newton_tol``: tolerance of
    the ring Newton solves as a fraction of the ring position atol (simulate's 1e-3; shooting with
    finite-difference monodromies wants a smoother flow map, e.g. 1e-7). Attributes: ``y_eq`` (the
    static equilibrium of the model at this speed, kernel state), ``n`` (state length), ``nm``,
    ``nr``, ``omega`` (rad/s), ``model`` (the packed model), ``atol`` (per state component).
    """

    def __init__(self, design: Design, speed_rpm: float, *, unbalance_scale: float = 0.0,
                 contact_limit: float = 0.98, ring_speed="torque", n_modes=None, cutoff_hz=None,
                 gravity_m_s2: float | None = None, pressure_torque: bool = True,
                 solver: SolverSettings = DEFAULT_SOLVER, newton_tol: float = _NEWTON_TOL):
        from frbenv.model.units import GRAVITY_M_S2
        S = _setup(design, speed_rpm, speed_rpm, 1.0, solver=solver, profile=None,
                   unbalance_scale=unbalance_scale, contact_limit=contact_limit, ring_speed=ring_speed,
                   n_modes=n_modes, cutoff_hz=cutoff_hz, static_correction=False, perturbation=None,
                   seed=None, gravity_m_s2=GRAVITY_M_S2 if gravity_m_s2 is None else gravity_m_s2,
                   film_model="short", fdm_grid=(48, 12), fdm_cavitation="gumbel",
                   pressure_torque=pressure_torque)
        self._S = S
        self.design = design
        self.speed_rpm = float(speed_rpm)
        self.model = S.model
        self.nm, self.nr, self.n = S.model.nm, S.model.nr, S.model.n_state
        self.omega = S.w_top
        self._y_eq = S.y_eq.copy()
        self.atol = S.atol_v.copy()
        self.solver = solver
        self.contact_limit = S.contact_limit
        self._args = S.model.args(S.tp, S.wp, S.php)
        s = len(S.tab.b)
        n = self.n
        self._work = lay.new_work(s, n, self.nm, self.nr)
        self._butcher = S.tab.arrays
        self._ctl0 = dict(gamma=S.tab.gamma, order=float(S.tab.embedded_order + 1), rtol=solver.rtol,
                          atol=S.atol_v, fixed_step=solver.fixed_step_s or 0.0,
                          contact_limit=S.contact_limit,
                          newton_tol=real(newton_tol, "newton_tol", low=0.0, low_open=True))
        self.period_rev_s = 2 * math.pi / self.omega
        self._tangent_work = {}
        self._kw = dict(unbalance_scale=unbalance_scale, contact_limit=contact_limit, ring_speed=ring_speed,
                        n_modes=n_modes, cutoff_hz=cutoff_hz, gravity_m_s2=gravity_m_s2,
                        pressure_torque=pressure_torque, solver=solver, newton_tol=newton_tol)

    @property
    def y_eq(self) -> np.ndarray:
        """The static equilibrium of the model at this speed (kernel state; of a flow from
        `at_speed`, computed when first read)."""
        if self._y_eq is None:
            self._y_eq = np.asarray(self._S.equilibrium(self.speed_rpm), dtype=float).copy()
        return self._y_eq

    def at_speed(self, speed_rpm: float) -> "Flow":
        """The same model at another constant speed ``speed_rpm`` (rpm > 0) without a new setup
        (continuation changes the speed at every Newton step; this costs well under a hundredth of a
        setup: benchmarks/RESULTS.md, section "Costs and accuracies that docstrings quoted"): the packed model shared (modal basis, bearings, the implicit-journal choice of
        this flow), the speed profile and the speed-proportional tolerances (velocities, ring spins) at
        the new speed, ``y_eq`` computed when first read. It integrates as ``Flow(design, speed_rpm,
        ...)`` with this flow's keywords does (tests/frbenv/test_arclength.py), except that a new Flow
        would take its own implicit-journal choice at that speed. Thermal bearings (viscosities along
        the speed) and speeds above the design's max_speed_rpm with the default modal cutoff (a basis
        of more modes) get a new Flow."""
        import copy
        from frbenv.model.units import RPM_TO_RAD_S
        from frbenv.nonlinear.model import _profile
        rpm = real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
        default_basis = self._kw["n_modes"] is None and self._kw["cutoff_hz"] is None
        if self._S.thermal is not None or (default_basis and rpm > max(self.design.max_speed_rpm, self.speed_rpm)):
            return Flow(self.design, rpm, **self._kw)
        new = copy.copy(self)
        w = rpm * RPM_TO_RAD_S
        ratio = w / self.omega
        tp, wp, php, _ = _profile(rpm, rpm, 1.0, None)
        new._args = self.model.args(tp, wp, php)
        new.speed_rpm, new.omega, new.period_rev_s = rpm, w, 2 * math.pi / w
        atol = self.atol.copy()
        nm, nr = self.nm, self.nr
        atol[nm:2 * nm] *= ratio                              # modal velocities
        for k in range(nr):
            atol[2 * nm + 4 * k + 2:2 * nm + 4 * k + 4] *= ratio    # ring velocities
        atol[2 * nm + 4 * nr:] *= ratio                       # ring spins
        new.atol = atol
        new._ctl0 = dict(self._ctl0, atol=atol)
        new._work = lay.new_work(len(self._butcher.b), self.n, nm, nr)
        new._tangent_work = {}
        new._y_eq = None
        return new

    def derivative(self, y: np.ndarray, t0: float = 0.0) -> np.ndarray:
        """dy/dt at state ``y`` and time ``t0`` (the full right-hand side f_E + f_I)."""
        y = np.ascontiguousarray(y, dtype=float)
        fE = np.zeros(self.n)
        fI = np.zeros(self.n)
        w = self._work
        w.have[:] = 0                     # no film force cached by an earlier call (e.g. a failed ring Newton)
        derivs(float(t0), y, fE, fI, *self._args, w.fm, w.have, w.fcache)
        return fE + fI

    def integrate(self, y0: np.ndarray, duration_s: float, *, t0: float = 0.0, n_samples: int = 0,
                  max_steps: int | None = None, h0: float | None = None) -> FlowResult:
        """Integrate from state ``y0`` at time ``t0`` (s) for ``duration_s`` (s > 0).

        ``n_samples`` ≥ 2: output rows at that many equally spaced times over [t0, t0 + T]
        (both ends included); 0: none. Stops early at a contact (``stop_reason`` "contact"),
        divergence or the step limit (``max_steps``, default the solver's). ``h0``: first step.
        """
        if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
            raise InputError(f"duration_s must be a finite number > 0, got {duration_s!r}")
        y = np.array(y0, dtype=float)
        if y.shape != (self.n,) or not np.all(np.isfinite(y)):
            raise InputError(f"y0 must be a finite state of length {self.n}, got shape {y.shape}")
        n, nr = self.n, self.nr
        f0 = np.zeros((2, n))
        w = self._work
        w.have[:] = 0
        derivs(float(t0), y, f0[0], f0[1], *self._args, w.fm, w.have, w.fcache)
        t_end = float(t0) + float(duration_s)
        t_out, rows, pos = self._outputs(y, float(t0), t_end, n_samples)
        emax = np.zeros((max(nr, 1), 2))
        info = np.zeros(lay.NINFO)
        st = np.zeros(lay.NST)
        st[lay.ST_T] = float(t0)
        st[lay.ST_H] = h0 if h0 else (self.solver.fixed_step_s or min(1e-6, self.period_rev_s / 100))
        st[lay.ST_ERR_PREV] = 1e-4
        limit = self.solver.max_steps if max_steps is None else int(max_steps)
        ctl = Controls(h_max=float(self.solver.max_step_s or self.period_rev_s / 8),
                       max_steps=limit, **self._ctl0)
        rec = Record(t_out, rows, pos, emax, info)
        status = advance(t_end, st, y, f0, self._butcher, ctl, *self._args, rec, w)
        t_stop = float(info[lay.I_T]) if status == lay.CONTACT else float(st[lay.ST_T])
        m = int(pos[0])
        return FlowResult(y=y, t_s=t_out[:m].copy() if n_samples >= 2 else np.zeros(0),
                          rows=rows[:m].copy() if n_samples >= 2 else np.zeros((0, rows.shape[1])),
                          status=status, t_stop_s=t_stop, steps=int(st[lay.ST_ACCEPTED]),
                          rejected=int(st[lay.ST_REJECTED]), peak_eccentricity=emax[:nr].copy())

    def _outputs(self, y, t0: float, t_end: float, n_samples: int):
        """(t_out, rows, pos) of a Record: ``n_samples`` ≥ 2 rows at equally spaced times over
        [t0, t_end] (the first from y), else none."""
        nm, nr = self.nm, self.nr
        t_out = np.linspace(t0, t_end, int(n_samples)) if n_samples >= 2 else np.array([t_end + 1.0])
        rows = np.zeros((len(t_out), nm + 3 * nr))
        pos = np.array([0], dtype=np.int64)
        if n_samples >= 2:
            rows[0, :nm] = y[:nm]
            for k in range(nr):
                rows[0, nm + 2 * k:nm + 2 * k + 2] = y[2 * nm + 4 * k:2 * nm + 4 * k + 2]
                rows[0, nm + 2 * nr + k] = y[2 * nm + 4 * nr + k]
            pos[0] = 1
        return t_out, rows, pos

    # ---------------------------------------------------------------------------------------------
    # variational equations (frbenv.nonlinear.variational_kernels)
    @property
    def tangent_supported(self) -> bool:
        """True when `tangent` applies: fixed steps, short-bearing films, explicit journal loads."""
        fdm = self._args[2]
        return (bool(self.solver.fixed_step_s) and not self.model.ipar[lay.P_IMPLICIT_JOURNALS]
                and not np.any(fdm.frpar[:, lay.F_IS_FDM] != 0.0))

    @property
    def speed_derivative_supported(self) -> bool:
        """True when `tangent`'s ``speed_derivative`` applies: as `tangent_supported`, and no thermal
        bearings (their film viscosities change with the speed, which the speed direction holds fixed)."""
        return self.tangent_supported and self._S.thermal is None

    def jacobians(self, y: np.ndarray, t0: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(∂f_E/∂y, ∂f_I/∂y), (n, n) each, at state ``y`` and time ``t0`` (s): the analytic
        Jacobians of the variational kernels (short-bearing films, explicit journal loads)."""
        from frbenv.nonlinear import variational_kernels as vk
        y = np.ascontiguousarray(y, dtype=float)
        JE = np.zeros((self.n, self.n))
        JI = np.zeros((self.n, self.n))
        vk.jacobians(y, float(t0), self._args[0], self._args[1], JE, JI,
                     np.zeros((max(self.nr, 1), vk.NVJ)), np.zeros((vk.NT, self.n)))
        return JE, JI

    def tangent(self, y0: np.ndarray, duration_s: float, *, t0: float = 0.0,
                directions: np.ndarray | None = None, speed_derivative: bool = False, n_samples: int = 0):
        """Integrate from ``y0`` at ``t0`` for ``duration_s`` (s) with the variational equations of
        the discrete flow map beside the state (fixed steps only, `tangent_supported`).

        Returns (result, M): the integration (``result.y`` as `integrate`'s to rounding; with
        ``n_samples`` the output rows `integrate` writes, which leave the integration as it is) and
        M = ∂y(t0 + T)/∂y0 @ ``directions`` ((n, k), default the identity: the full Jacobian). After a stop (contact) M is that at the start of the failed step.
        ``speed_derivative``: (result, M, dy) with dy = ∂y(t0 + T)/∂(speed) (per rpm) of the
        model at constant speed with the film viscosities held (one more direction; the autonomous
        model only: no unbalance, no thermal bearings, `speed_derivative_supported`).
        """
        from frbenv.nonlinear import variational_kernels as vk
        if not self.tangent_supported:
            raise InputError("Flow.tangent needs a fixed step (SolverSettings(fixed_step_s=...)), "
                             "short-bearing films and explicit journal loads")
        if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
            raise InputError(f"duration_s must be a finite number > 0, got {duration_s!r}")
        y = np.array(y0, dtype=float)
        if y.shape != (self.n,) or not np.all(np.isfinite(y)):
            raise InputError(f"y0 must be a finite state of length {self.n}, got shape {y.shape}")
        n, nr = self.n, self.nr
        V = np.eye(n) if directions is None else np.array(directions, dtype=float, order="C")
        if V.ndim != 2 or V.shape[0] != n:
            raise InputError(f"directions must be (n, k) with n = {n}")
        pc = -1
        if speed_derivative:
            if self._kw["unbalance_scale"]:
                raise InputError("Flow.tangent(speed_derivative=True) needs the model without unbalance")
            if self._S.thermal is not None:
                raise InputError("Flow.tangent(speed_derivative=True) does not cover thermal bearings (their "
                                 "viscosities change with the speed): use a difference in speed")
            pc = V.shape[1]
        k = V.shape[1]
        nc = -(-(k + (pc >= 0)) // TANGENT_COLUMNS) * TANGENT_COLUMNS
        if nc != k:              # zero columns up to a multiple of TANGENT_COLUMNS (the speed's first)
            V = np.ascontiguousarray(np.concatenate([V, np.zeros((n, nc - k))], axis=1))
        f0 = np.zeros((2, n))
        w = self._work
        w.have[:] = 0
        derivs(float(t0), y, f0[0], f0[1], *self._args, w.fm, w.have, w.fcache)
        t_end = float(t0) + float(duration_s)
        emax = np.zeros((max(nr, 1), 2))
        info = np.zeros(lay.NINFO)
        st = np.zeros(lay.NST)
        st[lay.ST_T] = float(t0)
        st[lay.ST_H] = self.solver.fixed_step_s
        st[lay.ST_ERR_PREV] = 1e-4
        ctl = Controls(h_max=float(self.solver.max_step_s or self.period_rev_s / 8),
                       max_steps=self.solver.max_steps, **self._ctl0)
        t_out, rows, pos = self._outputs(y, float(t0), t_end, n_samples)
        rec = Record(t_out, rows, pos, emax, info)
        key = V.shape[1]
        tw = self._tangent_work.get(key)
        if tw is None:
            tw = self._tangent_work[key] = vk.new_tangent_work(len(self._butcher.b), n, nr, key)
        h = min(float(self.solver.fixed_step_s), ctl.h_max)
        status = vk.advance_tangent(t_end, h, st, y, f0, self._butcher, ctl, *self._args, rec, w, V, tw, pc)
        t_stop = float(info[lay.I_T]) if status == lay.CONTACT else float(st[lay.ST_T])
        m = int(pos[0]) if n_samples >= 2 else 0
        res = FlowResult(y=y, t_s=t_out[:m].copy(), rows=rows[:m].copy(), status=status,
                         t_stop_s=t_stop, steps=int(st[lay.ST_ACCEPTED]), rejected=int(st[lay.ST_REJECTED]),
                         peak_eccentricity=emax[:nr].copy())
        if speed_derivative:
            from frbenv.model.units import RPM_TO_RAD_S
            return res, V[:, :pc].copy(), V[:, pc] * RPM_TO_RAD_S
        return res, (V if nc == k else V[:, :k].copy())

    # ---------------------------------------------------------------------------------------------
    # reading states and rows
    def station_rows(self, node: int) -> np.ndarray:
        """(2, n_m) rows of Φ at a shaft node: x = rows[0] @ η, y = rows[1] @ η."""
        return _rows(self.model.basis.phi, int(node))

    def eccentricities(self, rows: np.ndarray) -> np.ndarray:
        """(len(rows), n_r, 2) film eccentricity ratios (inner, outer) of output rows (or states
        passed through `state_rows`)."""
        nm, nr = self.nm, self.nr
        rows = np.atleast_2d(rows)
        out = np.zeros((len(rows), nr, 2))
        for k, b in enumerate(self.model.frbs):
            journal = rows[:, :nm] @ self.model.phib[k].T
            ring = rows[:, nm + 2 * k:nm + 2 * k + 2]
            out[:, k, 0] = np.hypot(*(journal - ring).T) / b.inner_clearance_m
            out[:, k, 1] = np.hypot(*ring.T) / b.outer_clearance_m
        return out

    def state_rows(self, y: np.ndarray) -> np.ndarray:
        """Output rows [η, ring x, y, Ω_r] of states y (n,) or (m, n)."""
        y = np.atleast_2d(y)
        nm, nr = self.nm, self.nr
        ring = np.concatenate([y[:, 2 * nm + 4 * k:2 * nm + 4 * k + 2] for k in range(nr)], axis=1) \
            if nr else np.zeros((len(y), 0))
        return np.concatenate([y[:, :nm], ring, y[:, 2 * nm + 4 * nr:]], axis=1)

    def ring_speed_ratio(self, rows: np.ndarray) -> np.ndarray:
        """(len(rows), n_r) Ω_r/Ω of output rows."""
        nm, nr = self.nm, self.nr
        return np.atleast_2d(rows)[:, nm + 2 * nr:nm + 3 * nr] / self.omega
