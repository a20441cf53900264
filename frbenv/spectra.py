"""Public path of the run-up spectra (kept for users' scripts): see :mod:`frbenv.signal.spectra`."""
from frbenv.signal.spectra import (SYNC, Envelope, Probe, RegimeSummary, RunUpSpectra, Waterfall, analyse,
                                   displacement_envelope, identify_regimes, load_source, read_probe, similarity,
                                   waterfall, write_probe)

__all__ = ["SYNC", "Envelope", "Probe", "RegimeSummary", "RunUpSpectra", "Waterfall", "analyse",
           "displacement_envelope", "identify_regimes", "load_source", "read_probe", "similarity", "waterfall",
           "write_probe"]
