"""Signal analysis of run-ups and probe records: waterfalls, envelopes, sub-synchronous regimes.

Modules: `series` (input checks, sampling rate), `waterfall`,
`envelope`, `peaks`, `regimes`,
`similarity`, `probe` (probe files, ``load_source``),
`analysis` (``analyse``). The public names are gathered at `frbenv.spectra`.
"""
