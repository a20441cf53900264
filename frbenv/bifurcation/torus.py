"""The settled torus above a Neimark–Sacker point: the quasi-periodic whirl the run-up model settles
on where the periodic orbit has lost its stability to a complex pair of Floquet multipliers.

`settled_torus` starts from the unstable orbit (plus a kick), lets the constant-speed model
settle and measures the orbit size at a station as the converged statistic of
`frbenv.bifurcation.settled` (value and uncertainty; its p-p envelope); the torus' two
frequencies are the record's main whirl line f₁ and the modulation frequency f_m of its whirl
cycles' sizes. Beside them the multipliers' angle frequency f_NS = |arg μ|/(2πT) of the
Neimark–Sacker point, defined modulo 1/T: ``match`` gives the integer k and sign with
f_m ≈ |k/T ± f_NS| (T the orbit's period there), and ``mismatch_hz`` what is left. **Stability** by
a perturbation test: the settled state is kicked (``kick`` × its size, in the rings) and measured
again; the torus is stable when the second measurement is quasi-periodic again and its size agrees
with the first within twice their uncertainties and 2 %.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from frbenv.model.checks import real
from frbenv.model.errors import InputError

__all__ = ["Torus", "settled_torus"]

#: sizes of the measurement and of its perturbation test agree within this share (and 2 uncertainties)
AGREE_RTOL = 0.02


@dataclass(frozen=True)
class Torus:
    """A settled whirl above a Neimark–Sacker point (module docstring); SI inside, Hz and rpm in names.

    Attributes
    ----------
    speed_rpm : float
    station : str
    size_m, uncertainty_m : float
        The orbit size at the station (the converged statistic; NaN if unsettled) and its
        uncertainty, m.
    settled, converged : bool
    quasi_periodic : bool
        The record does not repeat itself (a torus, not a periodic orbit).
    whirl_hz : float
        f₁, the main whirl line, Hz.
    modulation_hz : float
        f_m, the slow modulation of the whirl cycles' sizes, Hz (NaN if periodic).
    ns_frequency_hz, ns_modulo_hz : float
        f_NS = |arg μ|/(2πT) of the Neimark–Sacker point (NaN if not given) and 1/T there, Hz.
    match : (int, int)
        (k, sign): f_m ≈ |k/T + sign × f_NS|.
    mismatch_hz : float
        What is left, Hz.
    stable : bool or None
        The perturbation test (None if the first record did not settle).
    perturbed_size_m, perturbed_uncertainty_m : float
        The second measurement, m.
    record_s : float
        The first measurement's record, s.
    """

    speed_rpm: float
    station: str
    size_m: float                 # orbit size (converged statistic; NaN if unsettled)
    uncertainty_m: float
    settled: bool
    converged: bool
    quasi_periodic: bool          # the record does not repeat itself (a torus, not a periodic orbit)
    whirl_hz: float               # f1, the main whirl line
    modulation_hz: float          # f_m, the slow modulation of the whirl cycles' sizes (NaN if periodic)
    ns_frequency_hz: float        # f_NS = |arg μ|/(2πT) of the Neimark–Sacker point (NaN if not given)
    ns_modulo_hz: float           # 1/T there
    match: tuple                  # (k, sign): f_m ≈ |k/T + sign × f_NS|
    mismatch_hz: float
    stable: bool | None           # the perturbation test (None if the first record did not settle)
    perturbed_size_m: float
    perturbed_uncertainty_m: float
    record_s: float

    def to_json(self) -> dict:
        """A JSON-ready dict (µm for sizes)."""
        d = asdict(self)
        for k in ("size_m", "uncertainty_m", "perturbed_size_m", "perturbed_uncertainty_m"):
            d[k.replace("_m", "_um")] = d.pop(k) * 1e6
        d["match"] = list(self.match)
        return d


def _match(f_m: float, f_ns: float, f_orbit: float) -> tuple[tuple, float]:
    """(k, sign) and |f_m − |k f_orbit + sign f_ns|| minimised over k = 0..3, sign ±1."""
    if not (math.isfinite(f_m) and math.isfinite(f_ns) and math.isfinite(f_orbit)):
        return (0, 0), math.nan
    best = min(((k, s) for k in range(4) for s in (1, -1)), key=lambda v: abs(f_m - abs(v[0] * f_orbit + v[1] * f_ns)))
    return best, abs(f_m - abs(best[0] * f_orbit + best[1] * f_ns))


def settled_torus(design, speed_rpm: float, start, *, ns: dict | None = None, settings=None,
                  station: str | None = None, kick: float = 0.02, contact_limit: float = 0.98) -> Torus:
    """The settled whirl of ``design`` at ``speed_rpm`` from the LimitCycle ``start`` (an unstable
    orbit above a Neimark–Sacker point, at that speed or near it: its ring spins are scaled) with the
    `frbenv.bifurcation.settled.SettledSettings` ``settings`` (default: settle 0.1 s, at
    most 0.64 s); ``ns``: the Neimark–Sacker event of `frbenv.bifurcation.events` (its
    ``frequency_hz`` and ``frequency_modulo_hz``) to compare the modulation with. Module docstring.

    Parameters
    ----------
    design : Design
        With floating ring bearings.
    speed_rpm : float
        > 0.
    start : LimitCycle
        With a state.
    ns : dict, optional
    settings : SettledSettings, optional
    station : str, optional
        Default: the compressor nose, else the first station.
    kick : float
        The perturbation, a fraction of the settled size, in (0, 0.5].
    contact_limit : float
        The film eccentricity ratio counted as contact.

    Returns
    -------
    Torus

    Raises
    ------
    InputError
        A bad speed or kick, a ``start`` without a state, an unknown station.
    """
    from frbenv.bifurcation.settled import SettledSettings, measure, rest_floor_m
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.result import default_station
    rpm = real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
    kick = real(kick, "kick", low=0.0, low_open=True, high=0.5)
    if getattr(start, "state", None) is None:
        raise InputError("start must be a LimitCycle with a state (an orbit of the branch)")
    stations = dict(design.stations)
    station = default_station(stations) if station is None else station
    if station not in stations:
        raise InputError(f"station {station!r} is not a station of {design.name!r} ({', '.join(stations)})")
    settings = SettledSettings(settle_s=0.1, max_record_s=0.64) if settings is None else settings
    flow = Flow(design, rpm, contact_limit=contact_limit)
    rows = flow.station_rows(stations[station])
    floor = rest_floor_m(design)
    y = np.array(start.state, dtype=float)
    nm, nr = flow.nm, flow.nr
    y[2 * nm + 4 * nr:] *= rpm / start.speed_rpm
    frbs = design.floating_ring_bearings
    y[2 * nm] += 1e-3 * frbs[0].outer_clearance_m             # off the unstable orbit
    first = measure(flow, y, 0.0, rows, settings, floor)
    s1 = first.settled
    qp = bool(s1.settled and not s1.periodic and math.isfinite(s1.slow_hz))
    f_ns = float(ns["frequency_hz"]) if ns else math.nan
    f_orbit = float(ns["frequency_modulo_hz"]) if ns else start.frequency_hz
    match, miss = _match(s1.slow_hz, f_ns, f_orbit)
    stable, s2 = None, None
    if s1.settled and first.stop_reason == "completed":
        y2 = first.y.copy()
        for k in range(nr):
            y2[2 * nm + 4 * k] += kick * s1.size_m * (1 if k % 2 == 0 else -1)
        second = measure(flow, y2, first.t_s, rows, settings, floor)
        s2 = second.settled
        agree = abs(s2.size_m - s1.size_m) <= 2 * (s1.uncertainty_m + s2.uncertainty_m) + AGREE_RTOL * s1.size_m
        stable = bool(second.stop_reason == "completed" and s2.settled and agree
                      and (not s2.periodic) == (not s1.periodic))
    return Torus(speed_rpm=rpm, station=station, size_m=s1.size_m, uncertainty_m=s1.uncertainty_m,
                 settled=s1.settled, converged=s1.converged, quasi_periodic=qp, whirl_hz=abs(s1.whirl_hz),
                 modulation_hz=s1.slow_hz, ns_frequency_hz=f_ns, ns_modulo_hz=f_orbit, match=match,
                 mismatch_hz=miss, stable=stable, perturbed_size_m=s2.size_m if s2 else math.nan,
                 perturbed_uncertainty_m=s2.uncertainty_m if s2 else math.nan, record_s=s1.record_s)
