"""The benchmark tasks (issue 30): versioned problems with fixed contexts, fidelities with costs and
a shipped reference. Definitions in :mod:`frbenv.evaluation.tasks.specs`, the live objective in
:mod:`frbenv.evaluation.tasks.live`."""
