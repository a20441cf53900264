"""What the environments check when they are made, so that a step never fails on its arguments.

* `check_fidelity_options`: options the chosen fidelity ignores (``runup=`` at the
  linear fidelity, ``steady=`` anywhere but the steady one, ...) are reported
  (`IgnoredOptionWarning`) instead of silently dropped.
* `check_tolerance`: the tolerance box around every design of the design space must stay
  valid designs (multipliers > 0, a ring left); the error names ``tolerance``.
* `check_context`: the context's top speeds within the bounded-work limit of the design
  (`frbenv.model.limits.speed_limit_rpm`, the limit of the ``frb`` commands), and the
  lowest of them one the model runs: at the slowest speed the fidelity evaluates (a fraction of
  the context's lowest top speed), the ring equilibrium of the linear model, and for the run-up
  and steady fidelities the start state of the run-up or of the sweep, at every corner of the
  design space (widened by the tolerance) and of the context's oil temperatures. Errors name
  ``context`` and the key.
* `check_action`: exactly the action space's shape, real numbers (float or integer; not
  bool, not complex), finite.

The probes of the model are cached per process (vector environments make N copies).
"""
from __future__ import annotations

import dataclasses
import itertools
import math
import warnings
from typing import Mapping

import numpy as np

from frbenv.evaluation.spaces import Box, nominal_values
from frbenv.model.errors import FrbError
from frbenv.model.limits import speed_limit_rpm, speed_limit_text
from frbenv.model.parameters import PARAMETERS, apply_parameters

__all__ = ["IgnoredOptionWarning", "check_action", "check_context", "check_fidelity_options", "check_tolerance"]

#: steady_point (frbenv.bifurcation.maps) scans the linear model for Hopf points from this
#: fraction of the top speed up
STEADY_HOPF_SCAN_FROM = 0.1
#: simulated time of the run-up probe (the start state is what is probed), s
RUNUP_PROBE_S = 1e-5
_MODEL_ERRORS = (FrbError, ValueError, ArithmeticError, RuntimeError, np.linalg.LinAlgError)
_PROBED: set = set()        # probes that passed (kind, design hash, point, speed, settings)


class IgnoredOptionWarning(UserWarning):
    """An option the environment's fidelity does not use was given (it has no effect)."""


# ------------------------------------------------------------------------ options
def check_fidelity_options(fidelity: str, *, speeds, family, runup, steady, surrogate, surrogate_inputs,
                           surrogate_kappa) -> None:
    """Warn (IgnoredOptionWarning) about every given option the fidelity ignores."""
    ignored = []
    if fidelity != "linear":
        if tuple(speeds) != (1.0,):
            ignored.append("speeds")
        if family is not None:
            ignored.append("family")
    if fidelity != "runup" and runup is not None:
        if fidelity == "steady":           # the steady fidelity takes amplitude_ref_m from runup=
            from frbenv.evaluation.reward_runup import RunupSettings
            given = RunupSettings.from_any(runup).as_dict()
            default = RunupSettings().as_dict()
            extra = sorted(k for k in given if k != "amplitude_ref_m" and given[k] != default[k])
            if extra:
                ignored.append(f"runup {extra} (the steady fidelity uses its amplitude_ref_m only)")
        else:
            ignored.append("runup")
    if fidelity != "steady" and steady is not None:
        ignored.append("steady")
    if fidelity != "surrogate":
        ignored += [name for name, v in (("surrogate", surrogate), ("surrogate_inputs", surrogate_inputs))
                    if v is not None]
        if surrogate_kappa != 0:
            ignored.append("surrogate_kappa")
    if ignored:
        warnings.warn(f"fidelity={fidelity!r} ignores {', '.join(ignored)}: drop them, or choose the fidelity "
                      f"that uses them", IgnoredOptionWarning, stacklevel=4)


# ------------------------------------------------------------------------ tolerance
def check_tolerance(objective) -> None:
    """Refuse a tolerance whose box leaves the parameters' domain somewhere in the design space."""
    tol, space = objective.tolerance, objective.space
    if not tol:
        return
    for name, lo, t in zip(space.names, space.low, tol):
        if PARAMETERS[name].unit == "-" and not lo - t > 0:
            raise ValueError(f"tolerance: half-width {t:g} of {name!r} takes the design space's low end {lo:g} to "
                             f"{lo - t:g}, but {name} must stay > 0; the tolerance of {name!r} must be < {lo:g}")
    for p in _corners(space, tol):
        try:
            apply_parameters(objective.design, p)
        except ValueError as exc:
            raise ValueError(f"tolerance {dict(zip(space.names, tol))}: the tolerance box around the design space "
                             f"reaches an invalid design at {_fmt(p)}: {exc}") from None


def _corners(space: Box, tol=()) -> list[dict[str, float]]:
    tol = tol or (0.0,) * space.dim
    axes = [(lo - t, hi + t) for lo, hi, t in zip(space.low, space.high, tol)]
    return [dict(zip(space.names, c)) for c in itertools.product(*axes)]


def _fmt(p: Mapping[str, float]) -> str:
    return ", ".join(f"{k}={v:.4g}" for k, v in p.items())


# ------------------------------------------------------------------------ context
def check_context(objective, box: Box, *, needs_linear: bool) -> None:
    """Refuse a context box whose speeds exceed the design's bounded-work limit or that the model
    cannot run at its lowest speed (module docstring). ``needs_linear``: the environment's
    observation needs the linear screen at the top speed (the tuning environment)."""
    if "speed_rpm" not in box.names:
        return
    design = objective.design
    i = box.names.index("speed_rpm")
    lo, hi = float(box.low[i]), float(box.high[i])
    if hi > speed_limit_rpm(design):
        raise ValueError(f"context['speed_rpm']: {hi:g} rpm is above the bounded-work limit of {design.name!r}, "
                         f"{speed_limit_text(design)}; give top speeds up to that limit")
    points = _probe_points(objective, box, needs_linear)
    fidelity = objective.fidelity
    uses_linear = fidelity in ("linear", "steady") or needs_linear or objective.uses_power()
    if uses_linear:
        frac = {"linear": min(objective.speeds),
                "steady": min(STEADY_HOPF_SCAN_FROM, objective.steady.fractions[0])}.get(fidelity, 1.0)
        bad = _linear_failure(objective, points, frac * lo)
        if bad is not None:
            limit = speed_limit_rpm(design)
            low = _lowest_linear_speed(objective, points, frac * lo, frac * limit)
            hint = (f"give top speeds from about {math.ceil(low / frac):.0f} rpm" if low is not None
                    else f"no top speed up to the limit {limit:g} rpm runs")
            at = "the lowest top speed" if frac == 1.0 else f"{frac:g} x the lowest top speed"
            raise ValueError(f"context['speed_rpm']: {lo:g} rpm is too low for the model: at {frac * lo:g} rpm "
                             f"({at}, the slowest the {fidelity} fidelity evaluates) the linear model has no "
                             f"ring equilibrium at {_fmt(bad[0])}: {bad[1]}; {hint}")
    if fidelity == "runup":
        _check_record(objective, lo)
    if fidelity in ("runup", "steady"):
        frac = (1.0 - objective.runup_settings.band_fraction if fidelity == "runup"
                else objective.steady.fractions[0])
        what = "run-up" if fidelity == "runup" else "steady sweep"
        bad = (_runup_failure if fidelity == "runup" else _sweep_failure)(objective, points, frac * lo)
        if bad is not None:
            raise ValueError(f"context['speed_rpm']: the {what} cannot start at {frac * lo:g} rpm ({frac:g} x "
                             f"the lowest top speed {lo:g} rpm) at {_fmt(bad[0])} of the design space: {bad[1]}")


def _check_record(objective, top_rpm: float) -> None:
    """The run-up's record after the settle fraction must be long enough for the reward's spectra
    (frbenv.signal.series: 2 x MIN_SEGMENT_SAMPLES); its output rate is samples_per_rev at the top speed."""
    from frbenv.nonlinear.runup import SolverSettings
    from frbenv.signal.series import MIN_SEGMENT_SAMPLES
    s = objective.runup_settings
    per_rev = SolverSettings.split(s.runup)[0].samples_per_rev
    n = int(s.duration_s * top_rpm / 60.0 * per_rev)          # the record has this or one more
    kept, need = n - int(n * s.settle_fraction), 2 * MIN_SEGMENT_SAMPLES
    if kept < need:
        rpm = math.ceil(need / ((1.0 - s.settle_fraction) * s.duration_s * per_rev / 60.0) * 1.02)
        raise ValueError(f"context['speed_rpm']: at {top_rpm:g} rpm a run-up of runup duration_s "
                         f"{s.duration_s:g} keeps about {kept} samples after its settle_fraction "
                         f"({per_rev:g} per revolution); the reward's spectra need {need}: give top speeds "
                         f"from about {rpm} rpm or a longer duration_s")


def _probe_points(objective, box: Box, needs_linear: bool) -> list[dict[str, float]]:
    """The design space's corners (widened by the tolerance) at the context's oil temperature
    extremes, and the nominal design behind the power terms."""
    space = objective.space
    designs = _corners(space, objective.tolerance)
    if objective.uses_power():
        designs.append(nominal_values(objective.design, space))
    if "inlet_temperature_c" in space.names:
        return designs
    j = box.names.index("inlet_temperature_c")
    temps = sorted({float(box.low[j]), float(box.high[j])})
    return [{**d, "inlet_temperature_c": t} for d in designs for t in temps]


def _probe(kind: str, objective, points, speed_rpm: float, extra, run) -> tuple | None:
    """The first (point, error) for which ``run(point)`` fails, None if none (passes cached)."""
    for p in points:
        key = (kind, objective.design.hash, tuple(sorted(p.items())), float(speed_rpm), extra)
        if key in _PROBED:
            continue
        try:
            with warnings.catch_warnings():          # a probe is silent (e.g. a viscosity fit extrapolated)
                warnings.simplefilter("ignore")
                run(p)
        except _MODEL_ERRORS as exc:
            return p, exc
        if len(_PROBED) > 100_000:
            _PROBED.clear()
        _PROBED.add(key)
    return None


def _linear_failure(objective, points, speed_rpm: float) -> tuple | None:
    from frbenv.linear.system import LinearModel, film_equilibria
    model = LinearModel(pressure_torque=objective.pressure_torque)
    frozen = objective._frozen_rotor()

    def run(p):
        film_equilibria(dataclasses.replace(frozen, design=apply_parameters(objective.design, p)), speed_rpm, model)
    return _probe("linear", objective, points, speed_rpm, objective.pressure_torque, run)


def _lowest_linear_speed(objective, points, failing: float, top: float) -> float | None:
    """About the lowest speed (within 1 %) above ``failing`` where every point has a ring equilibrium."""
    if _linear_failure(objective, points, top) is not None:
        return None
    lo, hi = failing, top
    while hi > 1.01 * lo:
        mid = math.sqrt(lo * hi)
        if _linear_failure(objective, points, mid) is None:
            hi = mid
        else:
            lo = mid
    return hi


def _runup_failure(objective, points, start_rpm: float) -> tuple | None:
    from frbenv.nonlinear.runup import SolverSettings, simulate
    s = objective.runup_settings
    solver, options = SolverSettings.split(s.runup)

    def run(p):
        simulate(apply_parameters(objective.design, p), start_rpm, start_rpm, RUNUP_PROBE_S, unbalance_scale=0.0,
                 solver=solver, pressure_torque=objective.pressure_torque, **options)
    extra = (repr(sorted(s.runup.items())), objective.pressure_torque)
    return _probe("runup", objective, points, start_rpm, extra, run)


def _sweep_failure(objective, points, start_rpm: float) -> tuple | None:
    """The start state of the steady fidelity's sweep (frbenv.bifurcation.continuation.sweep: the
    run-up model at the first sweep speed, contact limit 0.98)."""
    from frbenv.nonlinear.flow import Flow

    def run(p):
        Flow(apply_parameters(objective.design, p), start_rpm, unbalance_scale=0.0)
    return _probe("sweep", objective, points, start_rpm, None, run)


# ------------------------------------------------------------------------ actions
def check_action(action, shape: tuple[int, ...], what: str = "action", *, finite: bool = True) -> np.ndarray:
    """``action`` as a float array of exactly ``shape`` (not clipped). TypeError for what is not
    real numbers (None, strings, mappings, bool, complex, objects), ValueError for a wrong shape or
    (``finite``) a non-finite entry; both name the expected shape."""
    expected = f"a float or integer array of shape {shape}"
    if action is None or isinstance(action, (str, bytes, Mapping)):
        raise TypeError(f"{what} must be {expected}, got {action!r}")
    try:
        a = np.asarray(action)
    except ValueError:
        raise ValueError(f"{what} must be {expected}, got a ragged sequence {action!r}") from None
    if a.dtype.kind not in "iuf":
        kind = {"b": "bool", "c": "complex"}.get(a.dtype.kind, a.dtype.name)
        raise TypeError(f"{what} must be real numbers, {expected}; got a {kind} array {a.tolist()!r}")
    if a.shape != tuple(shape):
        raise ValueError(f"{what} must have shape {tuple(shape)} exactly, got shape {a.shape} (nothing is reshaped)")
    a = a.astype(float)
    if finite and not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {a.tolist()}")
    return a
