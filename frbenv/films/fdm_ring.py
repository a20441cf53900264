"""The finite-difference film model's equilibria (``film_model="fdm"``): one film's static
equilibrium and a floating ring bearing's ring equilibrium, both films linearised by perturbation.

The films are those of `frbenv.films.fdm` (the solver); the results are the shared types of
`frbenv.films.state`. This module knows nothing of the short-bearing model: its Newton and
Brent iterations start from an ``estimate``, any other film model's equilibrium function, which
`frbenv.films.ring.ring_equilibrium` and `frbenv.films.ring.film_equilibrium` take from
the film-model registry (`frbenv.films.registry`: the short bearing's closed form).
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from frbenv.films.fdm import _LIN_TOL, DEFAULT_GRID, FdmGrid, _Film, _film
from frbenv.films.state import FilmState, RingEquilibrium, fixed_ring_speed_ratio, frozen, ring_inputs
from frbenv.model.checks import real
from frbenv.model.errors import ConvergenceError, InputError, InputTypeError
from frbenv.model.feed import BearingFeed, inner_supply_pressure_pa
from frbenv.model.units import GRAVITY_M_S2

__all__ = ["film_equilibrium_fdm", "ring_equilibrium_fdm"]


def film_equilibrium_fdm(load_n, omega_journal: float, omega_bearing: float, mu: float,
                         radius: float, length: float, clearance: float, *,
                         pressure_torque: bool = True, rel_step: float = 1e-4,
                         force_tol: float = 1e-7, max_newton: int = 50, start_m=None,
                         estimate: Callable[..., FilmState] | None = None, **options) -> FilmState:
    """Static equilibrium of one FDM film under ``load_n`` and its K, C.

    The FDM model behind `frbenv.films.ring.film_equilibrium` (same
    `FilmState`): Newton on the journal position with the
    finite-difference Jacobian (backtracking keeps ε < 0.995), from ``start_m``, else from the
    equilibrium of ``estimate`` (the dispatcher passes the short-bearing one), else from ε = 0.3
    along the load, until |F + load| ≤ ``force_tol`` × |load| (+ 1e-12 N).

    Parameters
    ----------
    load_n : (float, float)
        Static load on the journal, N; the film force balances it.
    omega_journal, omega_bearing, mu, radius, length, clearance : float
        As in `frbenv.films.short.short_bearing_force`; ω̄ = Ω_j + Ω_b must be > 0.
    pressure_torque : bool
        Include −½(r × F)_z in the torques.
    rel_step : float
        Relative step of the central differences (K, C and the Newton Jacobian).
    start_m : (float, float), optional
        Initial journal position, m.
    estimate : callable, optional
        A film equilibrium of another film model, called as
        ``estimate(load_n, omega_journal, omega_bearing, mu, radius, length, clearance,
        pressure_torque=False)``; its position (pulled in to ε ≤ 0.9) starts Newton when
        ``start_m`` is None.
    **options
        Film options of `solve_film` (grid, feed, supply_pressure_pa, cavitation, ...).

    Raises
    ------
    ConvergenceError
        Newton did not reach the tolerance in ``max_newton`` steps.
    """
    a = np.asarray(load_n, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise InputError(f"load_n must be a finite pair (x, y) in N, got {load_n!r}")
    wj = real(omega_journal, "film_equilibrium_fdm: omega_journal")
    wb = real(omega_bearing, "film_equilibrium_fdm: omega_bearing")
    if not wj + wb > 0.0:
        raise InputError("omega_journal + omega_bearing must be > 0 for a static film equilibrium, "
                         f"got {wj!r} + {wb!r}")
    f = _film(wj, wb, mu, radius, length, clearance, options)
    c = f.c
    if start_m is not None:
        q = np.array(_vec(start_m, "start_m"))
    elif estimate is not None:
        s = estimate(a, wj, wb, f.mu, f.r, f.l, c, pressure_torque=False)
        q = np.array([s.x_m, s.y_m])
        e = math.hypot(*q) / c
        if e > 0.9:
            q *= 0.9 / e
    else:
        w = float(np.hypot(*a))
        q = 0.3 * c * a / w if w > 0.0 else np.array([0.0, -0.3 * c])
    q, out = _static(f, a, q, rel_step, force_tol, max_newton, "film_equilibrium_fdm")
    return _film_state_fdm(f, q, out, a, pressure_torque, rel_step)


def _position_jacobian(f: _Film, q, rel_step):
    h = rel_step * f.c
    jq = np.empty((2, 2))
    for j, (a, b) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        fp = f.force(q[0] + a * h, q[1] + b * h)
        fm = f.force(q[0] - a * h, q[1] - b * h)
        jq[:, j] = (fp - fm) / (2.0 * h)
    return jq


def _vec(v, name):
    a = np.asarray(v, dtype=float)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be a finite pair (x, y), got {v!r}")
    return float(a[0]), float(a[1])


def _static(f: _Film, a: np.ndarray, q: np.ndarray, rel_step: float, force_tol: float,
            max_newton: int, where: str):
    """Newton on the journal position of film ``f`` until F(q) = −a; returns (q, kernel output)."""
    c = f.c
    tol_f = force_tol * float(np.hypot(*a)) + 1e-12
    out = f.set_base(*q)
    r = np.array([out[0], out[1]]) + a
    for _ in range(max_newton):
        rn = float(np.hypot(*r))
        if rn <= tol_f:
            return q, out
        jq = _position_jacobian(f, q, rel_step)
        try:
            step = -np.linalg.solve(jq, r)
        except np.linalg.LinAlgError:
            raise ConvergenceError(f"{where}: singular film Jacobian", last=q.copy()) from None
        lam = 1.0
        while True:
            qn = q + lam * step
            if math.hypot(*qn) / c < 0.995:
                outn = f.full(*qn)
                if np.hypot(outn[0] + a[0], outn[1] + a[1]) < rn or lam < 1e-3:
                    break
            lam *= 0.5
            if lam < 1e-6:
                raise ConvergenceError(f"{where}: line search failed (load beyond the film's "
                                       f"capacity? ε = {math.hypot(*q) / c:.4f})", last=q.copy())
        q = qn
        out = f.set_base(*q)
        r = np.array([out[0], out[1]]) + a
    if np.hypot(*r) > tol_f:
        raise ConvergenceError(f"{where}: |F + W| = {np.hypot(*r):.3e} N after {max_newton} "
                               "Newton steps", last=q.copy())
    return q, out


def _film_state_fdm(f: _Film, q, out, a, pressure_torque: bool, rel_step: float) -> FilmState:
    dq, dv = f.jacobian(q[0], q[1], 0.0, 0.0, rel_step)
    fx, fy, tj, tb = out[0], out[1], out[2], out[3]
    if not pressure_torque:
        half = 0.5 * (q[0] * fy - q[1] * fx)
        tj += half
        tb += half
    eps = math.hypot(*q) / f.c
    w = float(np.hypot(*a))
    if w > 0.0 and eps > 0.0:
        beta = math.atan2(q[1], q[0])
        gam = math.atan2(-a[1], -a[0])
        phi = abs((beta - (gam - math.pi) + math.pi) % (2.0 * math.pi) - math.pi)
    else:
        phi = 0.5 * math.pi
    return FilmState(eccentricity=eps, attitude_angle_rad=float(phi), x_m=float(q[0]),
                     y_m=float(q[1]), force_n=frozen((fx, fy)), stiffness_n_m=frozen(-dq),
                     damping_ns_m=frozen(-dv), omega_journal_rad_s=f.wj, omega_bearing_rad_s=f.wb,
                     viscosity_pa_s=float(f.mu), torque_journal_nm=float(tj),
                     torque_bearing_nm=float(tb), power_loss_w=float(-(tj * f.wj + tb * f.wb)))


def ring_equilibrium_fdm(bearing, oil, speed_rpm: float, load_n, *,
                         ring_speed_ratio: float | None = None, pressure_torque: bool = True,
                         viscosities_pa_s: tuple[float, float] | None = None,
                         gravity_m_s2: float | None = None, grid: FdmGrid = DEFAULT_GRID,
                         cavitation: str = "gumbel", feed: "BearingFeed | None | str" = "bearing",
                         rel_step: float = 1e-4, force_tol: float = 1e-8, lam_tol: float = 1e-9,
                         tol: float = _LIN_TOL, max_iter: int = 20000,
                         estimate: Callable[..., RingEquilibrium] | None = None) -> RingEquilibrium:
    """Static equilibrium of a floating ring bearing with both films by finite differences.

    The FDM model behind `frbenv.films.ring.ring_equilibrium` (``film_model="fdm"``; same
    arguments and the same `RingEquilibrium`): for a ring speed ratio λ
    each film is brought to its static equilibrium by Newton (`film_equilibrium_fdm`), and λ
    is the root of the net torque on the ring (Brent, bracketed around the ratio of ``estimate``,
    to ``lam_tol``). K and C of both films come from central differences of the FDM force about the
    equilibrium (the linearisation by perturbation).

    Parameters
    ----------
    bearing, oil, speed_rpm, load_n, ring_speed_ratio, pressure_torque, viscosities_pa_s
        As in `frbenv.films.ring.ring_equilibrium`.
    gravity_m_s2 : float, optional
        Gravity for the ring weight (default standard gravity).
    grid, cavitation
        FDM grid and cavitation model of both films (`solve_film`).
    feed : BearingFeed, None or "bearing"
        Oil feed; "bearing" (default) takes ``bearing.feed`` (None: plain films, ambient lands).
        Supply pressures default to ``oil.inlet_pressure_pa``; with ``ring_centrifugal`` the
        inner supply is `inner_supply_pressure_pa` at the ring speed. Ring holes are taken
        at ring angle 0 (the static problem freezes the ring's rotation).
    estimate : callable, optional
        A ring equilibrium of another film model with the arguments of
        `frbenv.films.ring.ring_equilibrium` (the dispatcher passes the short-bearing one):
        its ring speed ratio and film positions start the solve. None, or a
        `ConvergenceError` from it: λ = 0.3 (or the fixed ratio) and
        films at ε = 0.3 below the centre.

    Returns
    -------
    RingEquilibrium
        ``evaluations`` counts film solves.
    """
    from scipy.optimize import brentq

    g = GRAVITY_M_S2 if gravity_m_s2 is None else gravity_m_s2
    (ri, ci, li, ro, co, lo, omega, wx, wy, mui, muo, wr_y) = ring_inputs(
        "ring_equilibrium_fdm", bearing, speed_rpm, load_n, oil, viscosities_pa_s, g)
    if isinstance(feed, str):
        if feed != "bearing":
            raise InputError(f"feed must be a BearingFeed, None or 'bearing', got {feed!r}")
        feed = getattr(bearing, "feed", None)
    if feed is not None and not isinstance(feed, BearingFeed):
        raise InputTypeError(f"feed must be a BearingFeed or None, got {type(feed).__name__}")
    lam_fixed = fixed_ring_speed_ratio(ring_speed_ratio)
    name = getattr(bearing, "name", "")
    a_in = np.array([wx, wy])
    a_out = np.array([wx, wy + wr_y])
    p_out = feed.supply_pa("outer", oil) if feed is not None else 0.0
    p_in0 = feed.supply_pa("inner", oil) if feed is not None else 0.0
    common = dict(grid=grid, cavitation=cavitation, tol=tol, max_iter=max_iter)
    opt_in = dict(common, feed=feed.inner if feed is not None else None)
    opt_out = dict(common, feed=feed.outer if feed is not None else None, supply_pressure_pa=p_out)

    # the estimate (another film model's equilibrium): Newton starts and the bracket of λ
    lam0 = 0.3 if lam_fixed is None else lam_fixed
    starts = [np.zeros(2), np.zeros(2)]
    if estimate is not None:
        try:
            est = estimate(bearing, oil, speed_rpm, (wx, wy), ring_speed_ratio=ring_speed_ratio,
                           pressure_torque=pressure_torque, viscosities_pa_s=(mui, muo), gravity_m_s2=g)
            lam0 = est.ring_speed_ratio
            starts = [np.array([est.inner.x_m, est.inner.y_m]),
                      np.array([est.outer.x_m, est.outer.y_m])]
        except ConvergenceError:
            pass
    for k, (s, c) in enumerate(zip(starts, (ci, co))):
        e = math.hypot(*s) / c
        if e > 0.9 or e == 0.0:
            starts[k] = s * (0.9 / e) if e > 0.0 else np.array([0.0, -0.3 * c])
    count = [0]
    cache: dict[float, tuple] = {}

    def films(lam: float):
        if lam in cache:
            return cache[lam]
        wr = lam * omega
        p_in = p_in0
        if feed is not None and feed.inner is not None and feed.ring_centrifugal:
            p_in = inner_supply_pressure_pa(p_in0, wr, ro, ri, feed.oil_density_kg_m3)
        fi = _film(omega, wr, mui, ri, li, ci, dict(opt_in, supply_pressure_pa=p_in))
        fo = _film(wr, 0.0, muo, ro, lo, co, opt_out)
        qi, oi = _static(fi, a_in, starts[0].copy(), rel_step, force_tol, 60,
                         f"bearing {name!r} inner film at λ = {lam:.6f}")
        qo, oo = _static(fo, a_out, starts[1].copy(), rel_step, force_tol, 60,
                         f"bearing {name!r} outer film at λ = {lam:.6f}")
        count[0] += fi.evaluations + fo.evaluations
        starts[0], starts[1] = qi, qo
        tb_i = oi[3]
        tj_o = oo[2]
        if not pressure_torque:
            tb_i += 0.5 * (qi[0] * oi[1] - qi[1] * oi[0])
            tj_o += 0.5 * (qo[0] * oo[1] - qo[1] * oo[0])
        res = (tb_i + tj_o, fi, qi, oi, fo, qo, oo)
        cache[lam] = res
        return res

    if lam_fixed is not None:
        lam = lam_fixed
    else:
        torque = lambda lam: films(lam)[0]          # noqa: E731
        lo_, hi_ = max(1e-4, 0.9 * lam0), min(1.0, 1.1 * lam0)
        t_lo, t_hi = torque(lo_), torque(hi_)
        for _ in range(12):
            if t_lo > 0.0 > t_hi:
                break
            if t_lo <= 0.0:
                if lo_ <= 1e-4:
                    raise ConvergenceError(
                        f"bearing {name!r} at {speed_rpm:g} rpm: no forward ring speed balances "
                        "the FDM film torques", last=np.array([lo_, t_lo]))
                lo_, t_lo = max(1e-4, 0.7 * lo_), torque(max(1e-4, 0.7 * lo_))
            if t_hi >= 0.0:
                if hi_ >= 1.0:
                    raise ConvergenceError(f"bearing {name!r} at {speed_rpm:g} rpm: ring torque > 0 "
                                           "at λ = 1", last=np.array([hi_, t_hi]))
                hi_, t_hi = min(1.0, 1.3 * hi_), torque(min(1.0, 1.3 * hi_))
        else:
            raise ConvergenceError(f"bearing {name!r} at {speed_rpm:g} rpm: no bracket of the ring "
                                   "speed ratio", last=np.array([lo_, hi_, t_lo, t_hi]))
        lam = float(brentq(torque, lo_, hi_, xtol=lam_tol, rtol=1e-12))
    _, fi, qi, oi, fo, qo, oo = films(lam)
    inner = _film_state_fdm(fi, qi, oi, a_in, pressure_torque, rel_step)
    outer = _film_state_fdm(fo, qo, oo, a_out, pressure_torque, rel_step)
    count[0] += 16
    ring = np.array([outer.x_m, outer.y_m])
    return RingEquilibrium(
        bearing=name, speed_rpm=float(speed_rpm), ring_speed_ratio=lam, ring_speed_rad_s=lam * omega,
        mu_inner_pa_s=mui, mu_outer_pa_s=muo, load_n=frozen((wx, wy)),
        ring_weight_n=frozen((0.0, wr_y)), inner=inner, outer=outer,
        journal_position_m=frozen(ring + (inner.x_m, inner.y_m)), ring_position_m=frozen(ring),
        pressure_torque=bool(pressure_torque), evaluations=int(count[0]))
