"""Signal analysis of run-ups and probe records: waterfalls, envelopes, sub-synchronous regimes."""
