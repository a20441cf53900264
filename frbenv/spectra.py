"""Public path of the run-up spectra (kept for users' scripts): the names of `frbenv.signal`.

Waterfalls `frbenv.signal.waterfall`, envelopes `frbenv.signal.envelope`, peak tracking
`frbenv.signal.peaks`, regimes `frbenv.signal.regimes`, similarity
`frbenv.signal.similarity`, probe records `frbenv.signal.probe`, and `analyse`
(`frbenv.signal.analysis`).
"""
from frbenv.signal.analysis import RunUpSpectra, analyse
from frbenv.signal.envelope import Envelope, displacement_envelope, quasi_static
from frbenv.signal.peaks import Peaks, RegimeThresholds, shape_from_phase, track_peaks
from frbenv.signal.probe import Probe, load_source, read_probe, write_probe
from frbenv.signal.regimes import (LABELS, SYNC, FilmSignals, Regime, RegimeSummary, Transition,
                                   identify_regimes)
from frbenv.signal.series import M_TO_UM, UM_TO_M, sample_rate_hz
from frbenv.signal.similarity import similarity
from frbenv.signal.waterfall import Waterfall, waterfall

__all__ = ["SYNC", "LABELS", "M_TO_UM", "UM_TO_M", "Envelope", "FilmSignals", "Peaks", "Probe", "Regime",
           "RegimeSummary", "RegimeThresholds", "RunUpSpectra", "Transition", "Waterfall", "analyse",
           "displacement_envelope", "identify_regimes", "load_source", "quasi_static", "read_probe",
           "sample_rate_hz", "shape_from_phase", "similarity", "track_peaks", "waterfall", "write_probe"]
