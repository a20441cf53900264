"""Signal analysis of run-ups and probe records: waterfalls, envelopes, sub-synchronous regimes.

Modules: :mod:`~frbenv.signal.series` (input checks, sampling rate), :mod:`~frbenv.signal.waterfall`,
:mod:`~frbenv.signal.envelope`, :mod:`~frbenv.signal.peaks`, :mod:`~frbenv.signal.regimes`,
:mod:`~frbenv.signal.similarity`, :mod:`~frbenv.signal.probe` (probe files, ``load_source``),
:mod:`~frbenv.signal.analysis` (``analyse``). The public names are gathered at :mod:`frbenv.spectra`.
"""
