"""The errors of frbenv: one base class, `FrbError`, for every user-data and domain error.

The ``frb`` command turns any `FrbError` (and ``OSError``) into ``frb CMD: error: ...`` and
exit status 2; anything else is a bug and keeps its traceback. Each class also derives from the
built-in exception a caller would expect (``ValueError``, ``TypeError``, ...), so ``except
ValueError`` keeps working.
"""
from __future__ import annotations

from frbenv.infra.errors import FrbError, StoreError  # noqa: F401  (defined in infra: it imports no layer)

__all__ = ["FrbError", "InputError", "InputTypeError", "DesignError", "ConvergenceError", "SimulationError",
           "StoreError"]


class InputError(FrbError, ValueError):
    """An argument has a bad value (non-finite, out of range, unknown option); the message names it."""


class InputTypeError(FrbError, TypeError):
    """An argument has the wrong type (a bool or a string where a number belongs, ...)."""


class DesignError(FrbError, ValueError):
    """A design file or design value is invalid; the message names file, table, index and field."""


class ConvergenceError(FrbError, RuntimeError):
    """An iterative solve did not converge; ``last`` carries the last iterate."""

    def __init__(self, message: str, last=None):
        super().__init__(message)
        self.last = last


class SimulationError(FrbError, ArithmeticError):
    """A time integration diverged (non-finite state, or the step size collapsed).

    Attributes ``t_s``, ``speed_rpm``, ``bearing``, ``film`` (the most eccentric film at the last
    good state) and ``eccentricity`` locate it.
    """

    def __init__(self, message: str, *, t_s: float, speed_rpm: float, bearing: str, film: str,
                 eccentricity: float):
        super().__init__(message)
        self.t_s, self.speed_rpm, self.bearing = t_s, speed_rpm, bearing
        self.film, self.eccentricity = film, eccentricity

