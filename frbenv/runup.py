"""Public path of the run-up (kept for users' scripts): see `frbenv.nonlinear.runup`."""
from frbenv.nonlinear.runup import (ARK436, ARK548, DEFAULT_UNBALANCE_SCALE, FDM_JACOBIANS, Contact, FdmOptions,
                                    ModalBasis, RunUp, SimulationError, SolverSettings, modal_basis, simulate,
                                    solve_ivp_runup)

__all__ = ["ARK436", "ARK548", "DEFAULT_UNBALANCE_SCALE", "FDM_JACOBIANS", "Contact", "FdmOptions", "ModalBasis",
           "RunUp", "SimulationError", "SolverSettings", "modal_basis", "simulate", "solve_ivp_runup"]
