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
    """An argument has a bad value (non-finite, out of range, unknown option); the message names it.

    Raised by the argument checks of the public functions (a NaN, a number out of its range such
    as a clearance multiplier <= 0, an unknown option or field name, ...). Also a ``ValueError``.
    """


class InputTypeError(FrbError, TypeError):
    """An argument has the wrong type (a bool or a string where a number belongs, ...).

    Raised by the same checks as `InputError`, before a value is read; the message names the
    argument and the type it got. Also a ``TypeError``.
    """


class DesignError(FrbError, ValueError):
    """A design file or design value is invalid; the message names file, table, index and field.

    Raised by `frbenv.load_design` (not TOML, a missing, unknown or implausible field),
    `Design.with_clearances` (a clearance that is no film clearance), the rotor's assembly (a
    rotor its bearings do not hold) and `frbenv.interop.from_ross` (a ROSS rotor frbenv cannot
    represent). Also a ``ValueError``.
    """


class ConvergenceError(FrbError, RuntimeError):
    """An iterative solve did not converge; the message says which solve and where (speed, bearing).

    Raised by the ring equilibria of both film models, the finite-difference Reynolds solver, the
    static equilibrium of the run-up model, the lumped thermal balance and the shooting and
    continuation solvers of `frbenv.bifurcation`. Also a ``RuntimeError``.

    Parameters
    ----------
    message : str
    last : optional
        The last iterate.

    Attributes
    ----------
    last : ndarray or None
        The solver's last iterate (e.g. the pressures of the finite-difference Reynolds solver),
        when it gives one; None otherwise.
    """

    def __init__(self, message: str, last=None):
        super().__init__(message)
        self.last = last


class SimulationError(FrbError, ArithmeticError):
    """A time integration diverged (non-finite state, or the step size collapsed).

    Returned by `RunUp.failure` for a run-up that stopped for a numerical reason, and raised by
    the SciPy integrators of the run-up model when ``solve_ivp`` fails. Also an ``ArithmeticError``.

    Attributes
    ----------
    t_s : float
        Simulated time of the last good state, s (NaN when unknown).
    speed_rpm : float
        Rotor speed there, rpm (NaN when unknown).
    bearing : str
        The bearing of the most eccentric film at the last good state ("" when unknown).
    film : str
        That film, "inner" or "outer" ("" when unknown).
    eccentricity : float
        Its eccentricity ratio e / c (0 or NaN when unknown).
    """

    def __init__(self, message: str, *, t_s: float, speed_rpm: float, bearing: str, film: str,
                 eccentricity: float):
        super().__init__(message)
        self.t_s, self.speed_rpm, self.bearing = t_s, speed_rpm, bearing
        self.film, self.eccentricity = film, eccentricity

