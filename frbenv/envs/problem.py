"""Public path of the environments' objective and spaces (kept for users' scripts): see
`frbenv.evaluation.objective` and `frbenv.evaluation.spaces`."""
from frbenv.evaluation.objective import NonlinearSettings, Objective, RunupSettings
from frbenv.evaluation.runtime import warm_up
from frbenv.evaluation.spaces import (CONTEXT_NAMES, FAMILIES, FIDELITIES, LOGDEC_CAP, Box, context_space,
                                      design_space, nominal_values, resolve_design)

__all__ = ["CONTEXT_NAMES", "FIDELITIES", "FAMILIES", "LOGDEC_CAP", "Box", "NonlinearSettings", "Objective", "RunupSettings",
           "context_space", "design_space", "nominal_values", "resolve_design", "warm_up"]
