"""Public path of the environments' objective (kept for users' scripts): see
:mod:`frbenv.evaluation.problem`."""
from frbenv.evaluation.problem import (CONTEXT_NAMES, FAMILIES, FIDELITIES, LOGDEC_CAP, Box, NonlinearSettings,
                                       Objective, context_space, design_space, nominal_values, resolve_design,
                                       warm_up)

__all__ = ["CONTEXT_NAMES", "FIDELITIES", "FAMILIES", "LOGDEC_CAP", "Box", "NonlinearSettings", "Objective",
           "context_space", "design_space", "nominal_values", "resolve_design", "warm_up"]
