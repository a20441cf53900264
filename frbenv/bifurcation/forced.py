"""The settled response with unbalance at constant speed (quasi-periodic: whirl + 1X).

A constant-speed adaptive integration of the forced run-up model, warm-started from the autonomous
limit cycle (or the equilibrium), in windows of ``window_periods`` whirl periods. Settling test:
the peak-to-peak at every station and the largest film eccentricity change by less than
``settle_rtol`` (relative) from one window to the next; the last window is reported.
"""
from __future__ import annotations

import math
import time

import numpy as np

from frbenv.model.errors import ConvergenceError
from frbenv.model.units import RAD_S_TO_HZ

__all__ = ["forced_response"]

#: a frequency below this fraction of 1X counts as sub-synchronous
SUB_FRACTION = 0.9


def _window_metrics(flow, rows, design):
    from frbenv.bifurcation.limit_cycle import _orbit_metrics
    return _orbit_metrics(flow, rows, design)


def forced_response(design, y0, speed_rpm, unbalance_scale, base, f_whirl_hz, *, contact_limit,
                    window_periods, settle_rtol, max_windows, t_wall):
    """Settle the forced model from ``y0`` and return a quasi-periodic LimitCycle.

    Integrated at constant speed in windows of whole revolutions covering ``window_periods`` whirl
    periods of ``f_whirl_hz``, until the windows' peak-to-peaks and largest eccentricities change by
    less than ``settle_rtol`` (relative) or ``max_windows`` have run; the LimitCycle's
    ``frequency_hz`` is the strongest line below 0.9 × 1X at the first station,
    ``subsynchronous_share`` that band's share of the power, ``residual`` the last window's change.

    Parameters
    ----------
    design : Design
    y0 : ndarray
        The start: a limit cycle's or the equilibrium's kernel state.
    speed_rpm, unbalance_scale : float
    base : dict
        The LimitCycle's ``speed_rpm``, ``station_nodes`` and ``min_logdec``.
    f_whirl_hz : float
        Hz.
    contact_limit, window_periods, settle_rtol, max_windows, t_wall
        As `frbenv.bifurcation.limit_cycle.limit_cycle`'s; ``t_wall`` its start (``perf_counter``).

    Returns
    -------
    LimitCycle
        ``kind="quasi-periodic"``.

    Raises
    ------
    ConvergenceError
        An integration stopped (a contact, ...).
    """
    from frbenv.bifurcation.limit_cycle import LimitCycle
    from frbenv.nonlinear.flow import Flow
    flow = Flow(design, speed_rpm, unbalance_scale=unbalance_scale, contact_limit=contact_limit)
    f_rev = flow.omega * RAD_S_TO_HZ
    # a window of whole revolutions (the forcing phase) covering window_periods whirl periods
    n_rev = max(1, math.ceil(window_periods * f_rev / max(f_whirl_hz, 1e-9)))
    span = n_rev / f_rev
    samples = max(400, min(40 * n_rev + 1, 200_001))
    y, t0 = np.array(y0, dtype=float), 0.0
    prev = None
    change = math.inf
    for w in range(1, max_windows + 1):
        r = flow.integrate(y, span, t0=t0, n_samples=samples)
        if not r.completed:
            raise ConvergenceError(f"forced response at {speed_rpm:g} rpm stopped in window {w}: "
                                   f"{r.stop_reason}")
        y, t0 = r.y, t0 + span
        pp, emax, ratio = _window_metrics(flow, r.rows, design)
        vec = np.array([v for p in pp.values() for v in p]
                       + [e for b in emax.values() for e in b.values()])
        if prev is not None:
            change = float(np.max(np.abs(vec - prev) / np.maximum(np.abs(prev), 1e-300)))
            if change < settle_rtol:
                break
        prev = vec
    else:
        w = max_windows
    name, node = next(iter(design.stations.items()))
    x = r.rows[:-1, :flow.nm] @ flow.station_rows(node)[0]
    x = x - x.mean()
    dt = r.t_s[1] - r.t_s[0]
    P = np.abs(np.fft.rfft(x * np.hanning(len(x)))) ** 2
    f = np.fft.rfftfreq(len(x), dt)
    sub = (f > 1.0) & (f < SUB_FRACTION * f_rev)
    share = float(P[sub].sum() / max(P.sum(), 1e-300))
    f_sub = float(f[sub][np.argmax(P[sub])]) if sub.any() else math.nan
    return LimitCycle(exists=True, kind="quasi-periodic", stable=None, period_s=math.nan,
                      frequency_hz=f_sub, peak_to_peak=pp, max_eccentricity=emax,
                      ring_speed_ratio=ratio, floquet_multipliers=(), residual=change,
                      wall_s=time.perf_counter() - t_wall, iterations=w, subsynchronous_share=share,
                      message=("settled" if change < settle_rtol else
                               f"not settled after {w} windows (change {change:.2%})")
                      + f"; sub-synchronous share at {name} x", state=y.copy(), **base)
