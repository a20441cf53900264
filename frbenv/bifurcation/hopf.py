"""Hopf points of the linear screen: speeds where a mode family's least damped eigenvalue crosses
the imaginary axis, with their criticality.

Location: the linear screen on a speed grid (``step_rpm``; with ``refine`` halved where a family's
log dec changes fast or nears 0, so that a destabilise/restabilise pair within a step is found), for
each family of the screen's labels (``Stability.shape``) the smallest log dec (the point metrics'
``family_min_logdec`` of the band: (1 Hz, ``max_frequency_hz``], or with ``band_hz="objective"`` the
linear objective's (1 Hz, running speed]; each HopfPoint's ``band`` says which), computed by the
compiled screen where it covers the design); each sign change is refined by Brent's
method to ``xtol_rpm`` (default 10 rpm ≪ the 0.1 krpm asked); a change across which the labels
jump (the family's log dec far from 0 at the root) is dropped, and so is a root whose mode is an
undamped local mode (no film damps it, |δ| and its films' damping below 5e-3:
`frbenv.linear.labels`), with an ``UndampedModeWarning`` naming it (``include_undamped=True``
keeps it). Criticality: the sign of the first
Lyapunov coefficient (`frbenv.bifurcation.lyapunov`) of the nonlinear vector field at the Hopf
speed — of floating ring designs at the run-up model's own Hopf speed (``model_speed_rpm``: the root of
its linearisation's critical real part near the linear screen's, `model_hopf_speed`) — the run-up model (``Flow``, ring spins included) for floating ring designs, nonlinear
short films on the linear screen's rotor for plain journal bearings. Cost: one Flow setup
(≈ 0.02 s after the first, ≈ 1 s cold) and a few hundred field evaluations per point;
``criticality=False`` skips it ("not computed").
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from frbenv.model.checks import real
from frbenv.model.design import Design, PlainJournalBearing
from frbenv.model.errors import InputError, InputTypeError

__all__ = ["HopfPoint", "hopf_points", "model_hopf_speed"]

#: a root whose family log dec is further than this from 0 is a label jump, not a crossing
ROOT_LOGDEC_TOL = 0.02


@dataclass(frozen=True)
class HopfPoint:
    """One Hopf point: speed (rpm), mode family (the energy family of frbenv.linear.labels.energy_families;
    the scan itself follows the linear screen's labels), whirl frequency (Hz),
    "destabilising" / "restabilising" with rising speed, and "supercritical" / "subcritical"
    (or "not computed" / "unknown").

    Attributes
    ----------
    speed_rpm : float
        Where the family's least damped log dec crosses 0 (to ``xtol_rpm``), rpm.
    family : str
        The energy family of that mode ("cylindrical", "conical", "bending", "ring").
    frequency_hz : float
        Its whirl frequency at the crossing, Hz.
    direction : str
        "destabilising" or "restabilising" with rising speed.
    criticality : str
        "supercritical" (a small stable limit cycle is born), "subcritical" (an unstable one: the
        whirl jumps to a large amplitude), "not computed" (``criticality=False``) or "unknown" (a
        design mixing floating ring and plain journal bearings).
    lyapunov : float
        The first Lyapunov coefficient, in scaled units (only its sign matters); NaN if not computed.
    model_speed_rpm : float
        Where the criticality was taken, rpm: the run-up model's own Hopf speed for floating ring
        designs (`model_hopf_speed`, else ``speed_rpm``); NaN if not computed.
    band : str
        The modes scanned (``hopf_points``' ``band_hz``), e.g. "(1 Hz, inf Hz]".
    """

    speed_rpm: float
    family: str
    frequency_hz: float
    direction: str
    criticality: str
    lyapunov: float = math.nan      # first Lyapunov coefficient (scaled units; its sign matters)
    model_speed_rpm: float = math.nan   # where the criticality was taken: the run-up model's own Hopf speed
    band: str = ""                  # the modes scanned (hopf_points' band_hz)


def _family_table(design, speeds_rpm, band, include_undamped=False) -> list[dict]:
    """Smallest log dec of each mode family at each speed, modes in ``band``: (lo, hi] Hz, or None
    for the linear objective's band (1 Hz, running speed] at each speed: the linear point metrics of
    that band (frbenv.linear.batch.screen_batch, the compiled screen where it covers the design;
    +inf where a family has no mode), undamped local modes left out unless ``include_undamped``
    (`hopf_points` names the ones it leaves out)."""
    import warnings

    from frbenv.linear.batch import screen_batch
    from frbenv.linear.labels import UndampedModeWarning
    from frbenv.linear.modes import SHAPES
    from frbenv.linear.system import LinearModel
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UndampedModeWarning)
        points = screen_batch(design, [{}] * len(speeds_rpm), [float(v) for v in speeds_rpm],
                              band_hz=band, threads=1,
                              model=LinearModel(include_undamped=bool(include_undamped)))
    return [{fam: p.family_min_logdec.get(fam, math.inf) for fam in SHAPES} for p in points]


def _band_at(band, rpm) -> tuple[float, float]:
    """The band (lo, hi] Hz at ``rpm``: ``band``, or the linear objective's (1 Hz, running speed]."""
    return band if band is not None else (1.0, max(rpm / 60.0, 1.0))


_LAST = threading.local()      # the last Stability of _family_logdec in this thread: (design, rpm, Stability)


def _family_logdec(design, rpm, family, band):
    """(log dec, frequency Hz, the undamped-local record or None) of the family's least damped mode
    in ``band`` (as `_family_table`)."""
    from frbenv.linear import stability
    s = stability(design, rpm)
    _LAST.value = (design, rpm, s)              # for _reported_family at the same root
    lo, hi = _band_at(band, rpm)
    sel = (s.shape == family) & (s.frequency_hz > lo) & (s.frequency_hz <= hi)
    if not sel.any():
        return math.inf, math.nan, None
    damped = sel & ~s.undamped
    if damped.any() and np.min(np.abs(s.logdec[damped])) < ROOT_LOGDEC_TOL:    # the film mode at its root
        j = np.flatnonzero(damped)[np.argmin(np.abs(s.logdec[damped]))]
    else:
        j = np.flatnonzero(sel)[np.argmin(s.logdec[sel])]
    local = {"frequency_hz": float(s.frequency_hz[j]), "station": str(s.station[j]), "logdec": float(s.logdec[j]),
             "speed_rpm": float(rpm)} if s.undamped[j] else None
    return float(s.logdec[j]), float(s.frequency_hz[j]), local


def _reported_family(design, rpm, family, frequency_hz) -> str:
    """The energy family (``Stability.family``, frbenv.linear.labels.energy_families) of the mode
    of screen family ``family`` nearest ``frequency_hz`` at ``rpm``: what the Hopf point reports
    (``family`` itself if the screen has no such mode there)."""
    from frbenv.linear import stability
    last = getattr(_LAST, "value", None)
    s = last[2] if last is not None and last[0] is design and last[1] == rpm else stability(design, rpm)
    sel = np.flatnonzero(s.shape == family)
    if not sel.size or not math.isfinite(frequency_hz):
        return family
    return str(s.families[sel[np.argmin(np.abs(s.frequency_hz[sel] - frequency_hz))]])


def _model_field(design, rpm):
    """(f, x0, scale) of the run-up model at constant speed ``rpm`` (floating ring designs)."""
    from frbenv.nonlinear.flow import Flow
    flow = Flow(design, rpm)
    return flow.derivative, flow.y_eq, flow.atol * 1e4


def _model_growth(design, rpm, frequency_hz) -> float:
    """Real part (1/s) of the run-up model's eigenvalue nearest i·2π·``frequency_hz`` at its
    equilibrium at ``rpm`` (the Jacobian by central differences, frbenv.bifurcation.lyapunov)."""
    from frbenv.bifurcation.lyapunov import jacobian
    f, x0, scale = _model_field(design, rpm)
    lam = np.linalg.eigvals(jacobian(f, x0, scale))
    up = lam[lam.imag > 0]
    return float(up[np.argmin(np.abs(up - 2j * math.pi * frequency_hz))].real)


def model_hopf_speed(design, rpm, frequency_hz, *, span: float = 0.03, xtol_rpm: float = 5.0) -> float:
    """The Hopf speed (rpm) of the run-up model's own linearisation near the linear screen's ``rpm``
    (the two models' equilibria and film linearisations differ slightly): the root of the real part
    of its eigenvalue nearest the Hopf frequency within ± ``span`` × ``rpm``; NaN if it has none there.

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    rpm : float
        The linear screen's Hopf speed, rpm.
    frequency_hz : float
        The Hopf frequency, Hz.
    span : float
        Half-width of the bracket, a fraction of ``rpm``.
    xtol_rpm : float
        Brent's tolerance, rpm.

    Returns
    -------
    float
        rpm, or NaN.
    """
    lo, hi = rpm * (1 - span), rpm * (1 + span)
    glo, ghi = _model_growth(design, lo, frequency_hz), _model_growth(design, hi, frequency_hz)
    if not (np.isfinite(glo) and np.isfinite(ghi)) or (glo > 0) == (ghi > 0):
        return math.nan
    return float(scipy.optimize.brentq(lambda r: _model_growth(design, r, frequency_hz), lo, hi, xtol=xtol_rpm))


def _criticality(design, rpm, frequency_hz):
    """(criticality, l1, the speed it is taken at): for floating ring designs the first Lyapunov
    coefficient of the run-up model at that model's own Hopf speed (`model_hopf_speed`, else
    the linear screen's ``rpm``)."""
    from frbenv.bifurcation.lyapunov import first_lyapunov, plain_bearing_field
    plain = any(isinstance(b, PlainJournalBearing) for b in design.bearings)
    at = rpm
    if design.floating_ring_bearings and not plain:
        own = model_hopf_speed(design, rpm, frequency_hz)
        at = own if math.isfinite(own) else rpm
        f, x0, scale = _model_field(design, at)
    elif plain and not design.floating_ring_bearings:
        f, x0, scale = plain_bearing_field(design, rpm)
    else:
        return "unknown", math.nan, math.nan
    l1, _ = first_lyapunov(f, x0, scale, 2 * math.pi * frequency_hz)
    return ("subcritical" if l1 > 0 else "supercritical"), l1, at


#: the scan's grid is refined (halved) where a family's least damped log dec changes by more than this
#: between neighbouring speeds, or where it comes within this × (the interval / the grid step) of 0 at
#: either end (from either side: a destabilise/restabilise pair may lie between). The nearness halves
#: with the interval: a family that stays near 0 over a wide range, changing slowly (the baseline's
#: conical family, within 0.05 of 0 from 100 to 220 krpm), is not halved down to the last level everywhere
REFINE_LOGDEC = 0.05
#: ... down to the grid step over this
REFINE_LEVELS = 16


def _refined(design, speeds, table, band, include_undamped, step_rpm):
    """(speeds, table) with midpoints added where some family's log dec changes fast or nears 0
    (REFINE_LOGDEC, the nearness scaled with the interval), level by level down to ``step_rpm`` /
    REFINE_LEVELS."""
    from frbenv.linear.modes import SHAPES
    speeds, table = list(speeds), list(table)
    h = step_rpm
    while h > step_rpm / REFINE_LEVELS * 1.000001:
        mids = []
        for i in range(len(speeds) - 1):
            if speeds[i + 1] - speeds[i] < 0.75 * h:
                continue
            near = REFINE_LOGDEC * h / step_rpm
            for fam in SHAPES:
                a, b = table[i][fam], table[i + 1][fam]
                if not (math.isfinite(a) and math.isfinite(b)):
                    continue
                if abs(b - a) > REFINE_LOGDEC or min(abs(a), abs(b)) < near:
                    mids.append(0.5 * (speeds[i] + speeds[i + 1]))
                    break
        if not mids:
            break
        rows = _family_table(design, mids, band, include_undamped)
        merged = sorted(zip(speeds + mids, table + rows), key=lambda v: v[0])
        speeds, table = [v[0] for v in merged], [v[1] for v in merged]
        h /= 2
    return np.array(speeds), table


def hopf_points(design: Design, start_rpm: float, stop_rpm: float, *, step_rpm: float = 2000.0,
                xtol_rpm: float = 10.0, criticality: bool = True,
                max_frequency_hz: float = math.inf, include_undamped: bool = False,
                band_hz=None, refine: bool = False) -> list[HopfPoint]:
    """Hopf points of ``design`` between ``start_rpm`` and ``stop_rpm`` (rpm > 0), by speed;
    undamped local modes left out (with a warning) unless ``include_undamped``.

    The modes scanned: ``band_hz`` (lo, hi) Hz; "objective": the linear objective's band, (1 Hz,
    running speed] at each speed (`frbenv.evaluation.objective.Objective` with ``band_hz``
    None); None (the default): (1 Hz, ``max_frequency_hz``]. ``refine``: the ``step_rpm`` grid is
    halved where a family's least damped log dec changes by more than REFINE_LOGDEC or comes within
    it (× the interval / ``step_rpm``) of 0, down to ``step_rpm`` / REFINE_LEVELS (so that a
    destabilise/restabilise pair within a step is not missed). Each HopfPoint's ``band`` says which band was scanned.

    Parameters
    ----------
    design : Design
        With fluid-film bearings.
    start_rpm, stop_rpm : float
        The speed range, rpm, 0 < start < stop.
    step_rpm : float
        The scan's grid step, rpm.
    xtol_rpm : float
        Brent's tolerance on each root, rpm (at most 100).
    criticality : bool
        Compute the criticality (the first Lyapunov coefficient; its cost: the module docstring).
    max_frequency_hz : float
        The upper end of the default band, Hz.
    include_undamped : bool
        Keep roots whose mode is an undamped local mode.
    band_hz : None, "objective" or (float, float)
        The modes scanned (above), Hz.
    refine : bool

    Returns
    -------
    list of HopfPoint
        By speed.

    Raises
    ------
    InputTypeError
        ``design`` is not a `Design`.
    InputError
        No fluid-film bearing, a speed range, step or tolerance out of range, or a bad ``band_hz``.

    Warns
    -----
    UndampedModeWarning
        Roots left out as undamped local modes.

    Examples
    --------
    >>> from frbenv import load_design
    >>> points = hopf_points(load_design(), 20_000, 240_000, step_rpm=10_000, criticality=False)
    >>> [(round(p.speed_rpm / 1e3), p.family, p.direction) for p in points]       # krpm
    [(52, 'cylindrical', 'destabilising'), (79, 'ring', 'destabilising'), (139, 'conical', 'destabilising')]
    """
    from frbenv.linear.labels import warn_undamped
    from frbenv.linear.modes import SHAPES
    if not isinstance(design, Design):
        raise InputTypeError(f"design must be a frbenv Design, got {type(design).__name__}")
    if not design.fluid_film_bearings:
        raise InputError(f"design {design.name!r} has no fluid-film bearings: no speed-dependent "
                         "cross-coupling, no Hopf point")
    lo = real(start_rpm, "start_rpm", low=0.0, low_open=True)
    hi = real(stop_rpm, "stop_rpm", low=lo, low_open=True)
    step = real(step_rpm, "step_rpm", low=0.0, low_open=True)
    xtol = real(xtol_rpm, "xtol_rpm", low=0.0, low_open=True, high=100.0)
    if band_hz is None:
        band, label = (1.0, float(max_frequency_hz)), f"(1 Hz, {max_frequency_hz:g} Hz]"
    elif isinstance(band_hz, str):
        if band_hz != "objective":
            raise InputError(f"band_hz must be None, 'objective' or (lo, hi) Hz, got {band_hz!r}")
        band, label = None, "(1 Hz, running speed]: the linear objective's default band"
    else:
        try:
            b_lo, b_hi = (float(v) for v in band_hz)
        except (TypeError, ValueError):
            raise InputError(f"band_hz must be None, 'objective' or (lo, hi) Hz, got {band_hz!r}") from None
        if not 0 <= b_lo < b_hi:
            raise InputError(f"band_hz must satisfy 0 <= lo < hi, got {band_hz!r}")
        band, label = (b_lo, b_hi), f"({b_lo:g} Hz, {b_hi:g} Hz]"
    speeds = np.linspace(lo, hi, max(2, math.ceil((hi - lo) / step) + 1))
    table = _family_table(design, speeds, band, include_undamped)
    if refine:
        speeds, table = _refined(design, speeds, table, band, include_undamped, float(speeds[1] - speeds[0]))
    out, left_out = [], []
    for fam in SHAPES:
        g = np.array([r[fam] for r in table])
        for i in range(len(g) - 1):
            if not (np.isfinite(g[i]) and np.isfinite(g[i + 1])) or (g[i] > 0) == (g[i + 1] > 0):
                continue
            root = scipy.optimize.brentq(lambda r: _family_table(design, [r], band,
                                                                 include_undamped)[0][fam],
                                         speeds[i], speeds[i + 1], xtol=xtol)
            ld, f_hz, local = _family_logdec(design, root, fam, band)
            if not abs(ld) < ROOT_LOGDEC_TOL:
                continue
            if local is not None and not include_undamped:
                left_out.append(local)
                continue
            direction = "destabilising" if g[i] > 0 else "restabilising"
            crit, l1, at = (_criticality(design, root, f_hz) if criticality
                            else ("not computed", math.nan, math.nan))
            out.append(HopfPoint(speed_rpm=float(root), family=_reported_family(design, root, fam, f_hz),
                                 frequency_hz=f_hz,
                                 direction=direction, criticality=crit, lyapunov=l1, model_speed_rpm=float(at),
                                 band=label))
    warn_undamped(left_out, "the Hopf points", "include_undamped=True")
    return sorted(out, key=lambda p: p.speed_rpm)
