"""One-parameter families of autonomous flows for `frbenv.bifurcation.arclength`: the
interface (`Family`) and a plain Python vector field with exact Runge–Kutta tangents
(`FieldFamily`); the run-up model's is `frbenv.bifurcation.rotor_branch.RotorFamily`."""
from __future__ import annotations

import numpy as np

from frbenv.model.errors import ConvergenceError, InputError

__all__ = ["Family", "FieldFamily"]


class Family:
    """A one-parameter family of autonomous flows ẏ = f(y; p) whose periodic orbits are continued.

    Subclasses set ``n`` (state length), ``section`` (the index k of the phase condition y[k] = 0),
    ``scale`` ((n,) state unit of the Newton unknowns), ``amplitude`` (a typical orbit size in those
    units: the metric's weight of the state) and implement `arc` and `derivative`;
    `equilibrium` (default the origin) and `field_jacobian` (default central differences)
    are used by `hopf_start`.

    Attributes
    ----------
    n : int
        State length.
    section : int
        The index k of the phase condition y[k] = 0.
    scale : ndarray (n,)
        State unit of the Newton unknowns.
    amplitude : float
        A typical orbit size in those units (the metric's weight of the state).
    """

    n: int = 0
    section: int = 0
    scale: np.ndarray = None
    amplitude: float = 1.0

    def arc(self, y, duration, p, jacobian: bool = False):
        """(end state, ∂end/∂y or None): the flow map over ``duration`` from ``y`` at parameter ``p``;
        raises ConvergenceError if the integration stops (a contact)."""
        raise NotImplementedError

    def derivative(self, y, p) -> np.ndarray:
        """f(y; p)."""
        raise NotImplementedError

    def equilibrium(self, p) -> np.ndarray:
        """The equilibrium at ``p`` (its orbits' reference for sizes; default the origin)."""
        return np.zeros(self.n)

    def field_jacobian(self, y, p) -> np.ndarray:
        """∂f/∂y at ``y`` (default: central differences of `derivative`)."""
        from frbenv.bifurcation.lyapunov import jacobian
        D = np.asarray(self.scale, dtype=float)
        return jacobian(lambda v: self.derivative(v, p), y, D) * D[:, None] / D[None, :]


class FieldFamily(Family):
    """A plain Python vector field ``f(y, p)`` (with its Jacobian ``jacobian(y, p)``, (n, n)) as a
    `Family`: each arc is ``steps_per_arc`` classical Runge–Kutta steps, its Jacobian the exact
    derivative of that discrete map (so the Newton matrix is exact and the multipliers converge with
    it). ``section``: index of the phase condition y[k] = 0; ``scale``: state unit (default ones);
    ``amplitude``: typical orbit size in those units; ``equilibrium(p)`` (default the origin).

    Parameters
    ----------
    f, jacobian : callable
        ``f(y, p) -> (n,)`` and ``jacobian(y, p) -> (n, n)``.
    n : int
    section : int
    scale : array_like (n,), optional
    amplitude : float
    steps_per_arc : int
    equilibrium : callable, optional

    Raises
    ------
    InputError
        ``f`` or ``jacobian`` not callable, a ``section`` outside the state, a non-positive
        ``scale`` or ``steps_per_arc`` < 1.
    """

    def __init__(self, f, jacobian, n: int, *, section: int = 0, scale=None, amplitude: float = 1.0,
                 steps_per_arc: int = 100, equilibrium=None):
        if not callable(f) or not callable(jacobian):
            raise InputError("FieldFamily needs callables f(y, p) and jacobian(y, p)")
        self.n = int(n)
        if not 0 <= int(section) < self.n:
            raise InputError(f"section must index the state (0..{self.n - 1}), got {section!r}")
        self.section = int(section)
        self.scale = np.ones(self.n) if scale is None else np.asarray(scale, dtype=float)
        if self.scale.shape != (self.n,) or not np.all(self.scale > 0):
            raise InputError(f"scale must be {self.n} positive numbers")
        self.amplitude = float(amplitude)
        self.steps = int(steps_per_arc)
        if self.steps < 1:
            raise InputError(f"steps_per_arc must be >= 1, got {steps_per_arc!r}")
        self._f, self._jac, self._eq = f, jacobian, equilibrium

    def derivative(self, y, p) -> np.ndarray:
        """f(y; p)."""
        return np.asarray(self._f(np.asarray(y, dtype=float), p), dtype=float)

    def field_jacobian(self, y, p) -> np.ndarray:
        """The given Jacobian ∂f/∂y."""
        return np.asarray(self._jac(np.asarray(y, dtype=float), p), dtype=float)

    def equilibrium(self, p) -> np.ndarray:
        """The given equilibrium at ``p`` (default the origin)."""
        return np.zeros(self.n) if self._eq is None else np.asarray(self._eq(p), dtype=float)

    def arc(self, y, duration, p, jacobian: bool = False):
        """RK4 over ``duration`` in ``steps_per_arc`` steps, with the exact Jacobian of those steps."""
        f, A = self._f, self._jac
        y = np.array(y, dtype=float)
        h = float(duration) / self.steps
        M = np.eye(self.n) if jacobian else None
        eye = np.eye(self.n)
        with np.errstate(over="ignore", invalid="ignore"):     # a diverging trial: ConvergenceError below
            return self._rk4(y, h, p, M, eye, f, A, jacobian)

    def _rk4(self, y, h, p, M, eye, f, A, jacobian):
        for _ in range(self.steps):
            k1 = f(y, p)
            k2 = f(y + 0.5 * h * k1, p)
            k3 = f(y + 0.5 * h * k2, p)
            k4 = f(y + h * k3, p)
            if jacobian:
                K1 = A(y, p)
                K2 = A(y + 0.5 * h * k1, p) @ (eye + 0.5 * h * K1)
                K3 = A(y + 0.5 * h * k2, p) @ (eye + 0.5 * h * K2)
                K4 = A(y + h * k3, p) @ (eye + h * K3)
                M = (eye + h / 6.0 * (K1 + 2 * K2 + 2 * K3 + K4)) @ M
            y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            if not np.all(np.isfinite(y)):
                raise ConvergenceError("FieldFamily: the integration diverged")
        return y, M
