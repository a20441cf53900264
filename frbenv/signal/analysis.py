"""One call for a run-up or a probe record: waterfall, regime summary and displacement envelope of
one station (`analyse`, `RunUpSpectra`).

Plain arrays in, frozen dataclasses out, so a simulated run-up (``frbenv.nonlinear.runup.RunUp``,
duck-typed) and a measured probe record (`frbenv.signal.probe.read_probe`) go through the same
code. No matplotlib here (see ``frbenv.plots.runup``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from frbenv.signal.envelope import Envelope, displacement_envelope
from frbenv.signal.peaks import RegimeThresholds
from frbenv.signal.probe import Probe, load_source
from frbenv.signal.regimes import FilmSignals, RegimeSummary, identify_regimes
from frbenv.signal.waterfall import Waterfall, waterfall

__all__ = ["RunUpSpectra", "analyse"]


@dataclass(frozen=True)
class RunUpSpectra:
    """Waterfall, regimes and displacement envelope of one station of a run-up or probe record.

    Attributes
    ----------
    waterfall : Waterfall
    regimes : RegimeSummary
        Per-segment labels, contiguous regimes and their transitions.
    envelope : Envelope
    station : str
        The station analysed ("probe" for a probe record).
    direction : str
        "x", "y", "xy" or "displacement".
    """

    waterfall: Waterfall
    regimes: RegimeSummary
    envelope: Envelope
    station: str
    direction: str


def _signal(source, station, direction: str) -> np.ndarray:
    if isinstance(source, Probe):
        return source.displacement(station, direction)
    if direction == "xy":
        return source.displacement(station, "x") + 1j * source.displacement(station, "y")
    return source.displacement(station, direction)


def analyse(source, *, station=None, direction: str | None = "x", n_bins: int = 100,
            thresholds: RegimeThresholds | None = None, label: str = "", **waterfall_kw) -> RunUpSpectra:
    """Waterfall, regime summary and envelope of a run-up (RunUp-like) or a `Probe`.

    From a simulated run-up (attributes of docs/runup.md) the ring speed (mean over the floating
    ring bearings of ``ring_speed_ratio`` × speed), the first and last journals (mode shape) and
    each bearing's film whirls and eccentricities (CLC) are used too; a probe gives only what it
    holds (ring speed if it has the column).

    Parameters
    ----------
    source : RunUp, Probe, str or Path
        A run-up (`frbenv.runup.simulate`), a probe record, or a file of either (`load_source`:
        probe CSV/NPZ, or a saved run-up NPZ).
    station : str, optional
        Station whose displacement is analysed; None: ``compressor_nose`` if the run-up has it,
        else its first station (`frbenv.nonlinear.result.default_station`).
    direction : "x", "y", "xy" or None
        "xy": the complex signal x + iy (forward and backward whirl); None for a single-channel probe.
    n_bins : int
        Speed bins of the displacement envelope.
    thresholds : RegimeThresholds, optional
        Regime detection thresholds (default ``RegimeThresholds()``).
    label : str
        Name carried to plots ("simulated", "measured", ...).
    **waterfall_kw
        Passed to `waterfall` (window, overlap, frequency range, ...).

    Returns
    -------
    RunUpSpectra
        ``waterfall``, ``regimes`` (`RegimeSummary`), ``envelope``, ``station``, ``direction``.

    Raises
    ------
    TypeError
        ``source`` has no ``t_s``, ``speed_rpm`` and ``displacement``.
    """
    if isinstance(source, (str, Path)):
        source = load_source(source)
    for attr in ("t_s", "speed_rpm", "displacement"):
        if not hasattr(source, attr):
            raise TypeError(f"source must be a RunUp-like object or a Probe (no attribute {attr!r}), "
                            f"got {type(source).__name__}")
    if isinstance(source, Probe) and direction == "x" and "x" not in source.channels:
        direction = None
    if station is None and not isinstance(source, Probe):
        from frbenv.nonlinear.result import default_station
        station = default_station(getattr(source, "station_names", ()), getattr(source, "station_nodes", ()))
    t, speed = np.asarray(source.t_s, dtype=float), np.asarray(source.speed_rpm, dtype=float)
    sig = _signal(source, station, direction)
    name = "probe" if isinstance(source, Probe) else str(station)
    wf = waterfall(t, speed, sig, label=label, **waterfall_kw)
    ring = journals = None
    films = []
    if isinstance(source, Probe):
        ring = source.ring_speed_rpm
    elif hasattr(source, "ring_speed_ratio") and hasattr(source, "journal_xy_m"):
        rsr = np.asarray(source.ring_speed_ratio, dtype=float)
        if rsr.ndim == 2 and rsr.shape[1] > 0:
            ring = speed * rsr.mean(axis=1)
        jxy = np.asarray(source.journal_xy_m, dtype=float)
        pick = (lambda a: a[..., 0] + 1j * a[..., 1]) if np.iscomplexobj(sig) else (
            lambda a: a[..., 1] if direction == "y" else a[..., 0])
        if jxy.ndim == 3 and jxy.shape[1] >= 2:
            journals = (pick(jxy[:, 0]), pick(jxy[:, -1]))
        if hasattr(source, "ring_xy_m") and hasattr(source, "eccentricity"):
            rxy = np.asarray(source.ring_xy_m, dtype=float)
            ecc = np.asarray(source.eccentricity, dtype=float)
            names = tuple(getattr(source, "bearing_names", ())) or tuple(f"bearing{i}" for i in range(jxy.shape[1]))
            for i, bname in enumerate(names):
                films.append(FilmSignals(name=bname, inner_m=pick(jxy[:, i] - rxy[:, i]), outer_m=pick(rxy[:, i]),
                                         inner_eccentricity=ecc[:, i, 0], outer_eccentricity=ecc[:, i, 1]))
    regimes = identify_regimes(wf, ring_speed_rpm=ring, journals=journals, films=films, thresholds=thresholds)
    env = displacement_envelope(t, speed, sig, n_bins=n_bins, label=label)
    return RunUpSpectra(waterfall=wf, regimes=regimes, envelope=env, station=name,
                        direction=direction or "displacement")
