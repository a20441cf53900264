"""How a run-up is integrated: `SolverSettings` (tolerances, tableau, step limits, output rate).

The model of the run-up (design, speeds, films, loads) is given to
`frbenv.nonlinear.runup.simulate` as keywords; everything that only changes how accurately
and how fast that model is integrated is in this one frozen object (docs/runup.md).
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping

from frbenv.model.checks import integer, real
from frbenv.model.errors import InputError, InputTypeError
from frbenv.nonlinear.model import FDM_JACOBIANS
from frbenv.nonlinear.tableaux import METHODS

__all__ = ["SolverSettings", "DEFAULT_SOLVER", "DEFAULT_UNBALANCE_SCALE", "DEFAULT_MAX_OUTPUT_BYTES",
           "JOURNAL_STIFF_1_S"]

#: The one default of ``unbalance_scale`` (simulate, ``frb runup``): 1.0, the design's unbalance
#: as its file states it. The design file is where an unbalance belongs; a screening fraction (the
#: paper's run-ups use 1/4 of the balancing limits) is a choice of the study and is passed
#: explicitly (``--unbalance-scale 0.25``, frbenv.evaluation.runups.RunUpSettings). 1.0 also keeps
#: every stored run-up reference (tests/data/references.npz) valid.
DEFAULT_UNBALANCE_SCALE = 1.0
#: Journal film eigenvalue (1/s) above which ``implicit_journals="auto"`` treats the journals
#: implicitly (SolverSettings).
JOURNAL_STIFF_1_S = 2e5
#: Default budget of a run-up's output arrays (``SolverSettings.max_output_bytes``), bytes.
DEFAULT_MAX_OUTPUT_BYTES = 2e9


@dataclass(frozen=True)
class SolverSettings:
    """Settings of the run-up integrator (IMEX Runge–Kutta with error control, docs/runup.md).

    Parameters
    ----------
    rtol : float
        Relative tolerance of the error control (> 0). Default 1e-6.
    atol : float
        Absolute tolerance in metres of physical displacement (> 0); velocities: atol × top speed
        in rad/s; ring speeds: atol × top speed / inner clearance. Default 1e-10 m.
    samples_per_rev : float
        Output samples per revolution at the top speed of the run (> 0; the output rate is
        fixed). Default 30.
    method : {"ark548", "ark436"}
        IMEX tableau: ARK5(4)8L[2]SA (default) or ARK4(3)6L[2]SA (Kennedy & Carpenter 2003).
    implicit_modes : bool
        Treat the diagonal modal terms implicitly (default True) or explicitly.
    implicit_journals : "auto", True or False
        Treat the inner-film loads on the journals implicitly, in one Newton solve with the rings
        (`frbenv.nonlinear.journal_kernels`; short films and implicit modes only), or
        explicitly as the baseline needs. "auto" (default) measures at the start equilibrium the
        journal's film eigenvalue λ_J = max |eig(Φ_J Φ_Jᵀ C_inner)| (1/s) and goes implicit when
        it exceeds `JOURNAL_STIFF_1_S` (2e5 1/s: the explicit stability limit h ≈ 3/λ_J then
        falls below 15 µs, the baseline's typical step); baseline 3.2e4 1/s (explicit), the light-
        journal Jeffcott rotor of the tests 5.9e6 1/s at 600 rpm (implicit).
    fixed_step_s : float or None
        Fixed step size, s (> 0; no error control), for convergence tests. Default None (adaptive).
    max_step_s : float or None
        Upper bound of the step size, s (> 0). Default None: 1/8 of the revolution at the start
        speed.
    max_steps : int
        Limit on accepted steps (≥ 1; rejected steps do not count): a run that reaches it stops
        with ``stop_reason="max_steps"`` and a checkpoint, and ``simulate(..., resume=run)``
        continues it (max_steps more accepted steps). Default 20 000 000.
    max_output_bytes : float
        Budget of the output arrays, bytes (> 0): a run whose estimated output (samples × values
        per sample × 8 bytes) exceeds it is refused before any work, with the estimate. Default
        2e9.
    fdm_jacobian : {"fd-step", "fd-stage", "fd-reuse", "short"}
        Newton matrix of the implicit ring solve with fdm films: "fd-step" (default: forward
        differences of the FDM force at the first implicit stage of every step, reused by its
        later stages), "fd-stage" (at every stage), "fd-reuse" (kept over steps until the Newton
        contracts worse than 0.1 per iteration) or "short" (the short-bearing closed-form Jacobian
        at every iterate, a quasi-Newton). All converge; film solves and wall time of each in
        docs/film-models.md. Used only by bearings with fdm films.

    Raises
    ------
    frbenv.model.errors.InputTypeError, frbenv.model.errors.InputError
        A value of the wrong type (a bool where a number belongs, ...) or out of range (NaN,
        ≤ 0, an unknown method); the message names the field.
    """

    rtol: float = 1e-6
    atol: float = 1e-10
    samples_per_rev: float = 30.0
    method: str = "ark548"
    implicit_modes: bool = True
    implicit_journals: bool | str = "auto"
    fixed_step_s: float | None = None
    max_step_s: float | None = None
    max_steps: int = 20_000_000
    fdm_jacobian: str = "fd-step"
    max_output_bytes: float = DEFAULT_MAX_OUTPUT_BYTES

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        for name in ("rtol", "atol", "samples_per_rev", "max_output_bytes"):
            put(name, real(getattr(self, name), name, low=0.0, low_open=True))
        for name in ("fixed_step_s", "max_step_s"):
            if getattr(self, name) is not None:
                put(name, real(getattr(self, name), name, low=0.0, low_open=True))
        put("max_steps", integer(self.max_steps, "max_steps", low=1))
        if type(self.implicit_modes).__name__ not in ("bool", "bool_"):
            raise InputTypeError(f"implicit_modes must be a bool, got {type(self.implicit_modes).__name__} "
                                 f"{self.implicit_modes!r}")
        put("implicit_modes", bool(self.implicit_modes))
        if isinstance(self.implicit_journals, str):
            if self.implicit_journals != "auto":
                raise InputError(f"implicit_journals must be 'auto', True or False, got "
                                 f"{self.implicit_journals!r}")
        elif type(self.implicit_journals).__name__ in ("bool", "bool_"):
            put("implicit_journals", bool(self.implicit_journals))
        else:
            raise InputTypeError(f"implicit_journals must be 'auto', True or False, got "
                                 f"{type(self.implicit_journals).__name__} {self.implicit_journals!r}")
        if not isinstance(self.method, str) or self.method not in METHODS:
            raise InputError(f"method must be one of {sorted(METHODS)}, got {self.method!r}")
        if not isinstance(self.fdm_jacobian, str) or self.fdm_jacobian not in FDM_JACOBIANS:
            raise InputError(f"fdm_jacobian must be one of {sorted(FDM_JACOBIANS)}, "
                             f"got {self.fdm_jacobian!r}")

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The field names."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def split(cls, options: Mapping[str, Any]) -> tuple["SolverSettings", dict]:
        """(SolverSettings of the solver keys of ``options``, the other keys): for keyword mappings
        written before the solver settings had their own object (e.g. the ``runup`` mapping of
        frbenv.evaluation's NonlinearSettings, ``{"rtol": 1e-5, "contact_limit": 0.95}``)."""
        rest = dict(options)
        solver = rest.pop("solver", None)
        own = {k: rest.pop(k) for k in cls.names() if k in rest}
        if solver is not None:
            if not isinstance(solver, SolverSettings):
                raise InputTypeError(f"solver must be a SolverSettings, got {type(solver).__name__}")
            if own:
                raise InputError(f"give the solver settings either as solver= or as keys, not both "
                                 f"(got solver= and {sorted(own)})")
            return solver, rest
        return cls(**own), rest


#: the defaults (frozen: safe as a default argument)
DEFAULT_SOLVER = SolverSettings()
