"""Design space and operating context of the frbenv environments (no Gymnasium here).

`design_space` and `context_space` build the named boxes (`Box`) the
environments and search loops act in; `nominal_values` and `nominal_context` give the
design's own point in them; `resolve_design` the design they act on. The objective over
these spaces is `frbenv.evaluation.objective.Objective`.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from frbenv.linear import SHAPES
from frbenv.model.design import Design, load_design
from frbenv.model.parameters import PARAMETERS

__all__ = ["CONTEXT_NAMES", "CONTEXT_UNITS", "FIDELITIES", "FAMILIES", "LOGDEC_CAP", "Box", "canonical_fidelity",
           "context_space", "design_space", "nominal_context", "nominal_values", "resolve_design"]

CONTEXT_NAMES = ("inlet_temperature_c", "speed_rpm", "unbalance_scale")
CONTEXT_UNITS = {"inlet_temperature_c": "degC", "speed_rpm": "rpm", "unbalance_scale": "-"}
#: the objective's fidelities, one name per metric: the linear screen's min log dec, a short run-up's
#: reward, the settled (steady) whirl of the nonlinear model, a surrogate's prediction
FIDELITIES = ("linear", "runup", "steady", "surrogate")
#: old names that keep working with a DeprecationWarning: "nonlinear" was the run-up reward here
#: while the frb commands called the settled whirl "nonlinear"
DEPRECATED_FIDELITIES = {"nonlinear": "runup"}
FAMILIES = tuple(SHAPES)
LOGDEC_CAP = 10.0          # a log dec above this (or +inf: no mode in the band) counts as this
DEFAULT_DESIGN_SPACE = ("inner", "outer")
DEFAULT_TEMPERATURE_RANGE_C = (90.0, 120.0)
DEFAULT_SPEED_FRACTION = (0.8, 1.0)        # of the design's max_speed_rpm
DEFAULT_UNBALANCE_RANGE = (0.25, 1.0)      # the paper screens with 1/4 of the limits


# --------------------------------------------------------------------------------------------
# spaces
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Box:
    """Named axis-aligned box; ``to_unit`` maps it onto [−1, 1] per axis (0 where low == high).

    Attributes
    ----------
    names : tuple of str
        The parameters (or context variables).
    low, high : tuple of float
        Bounds, in each one's unit.
    units : tuple of str
        "-" for multipliers and ratios, "°C", "rpm".
    """

    names: tuple[str, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    units: tuple[str, ...] = ()

    @property
    def dim(self) -> int:
        return len(self.names)

    @property
    def fixed(self) -> tuple[bool, ...]:
        return tuple(lo == hi for lo, hi in zip(self.low, self.high))

    def to_unit(self, values: Mapping[str, float]) -> np.ndarray:
        """[−1, 1] coordinates of ``values`` (clipped into the box)."""
        out = np.zeros(self.dim)
        for i, (name, lo, hi) in enumerate(zip(self.names, self.low, self.high)):
            if hi > lo:
                out[i] = 2.0 * (float(values[name]) - lo) / (hi - lo) - 1.0
        return np.clip(out, -1.0, 1.0)

    def from_unit(self, u) -> dict[str, float]:
        """Values at [−1, 1] coordinates ``u`` (clipped into [−1, 1] first)."""
        u = np.clip(np.asarray(u, dtype=float), -1.0, 1.0)
        return {name: float(lo + 0.5 * (ui + 1.0) * (hi - lo))
                for name, lo, hi, ui in zip(self.names, self.low, self.high, u)}

    def contains(self, name: str, value: float) -> bool:
        i = self.names.index(name)
        return self.low[i] <= value <= self.high[i]

    def as_dict(self) -> dict:
        return {n: [lo, hi] for n, lo, hi in zip(self.names, self.low, self.high)}


def canonical_fidelity(fidelity: str, *, stacklevel: int = 3) -> str:
    """The fidelity's one name (`FIDELITIES`).

    Parameters
    ----------
    fidelity : str
        A name of `FIDELITIES`, or a deprecated one (`DEPRECATED_FIDELITIES`), mapped with a
        ``DeprecationWarning``.
    stacklevel : int
        Of the warning.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        Anything else (the message lists the names).
    """
    if fidelity in DEPRECATED_FIDELITIES:
        import warnings
        new = DEPRECATED_FIDELITIES[fidelity]
        warnings.warn(f"fidelity {fidelity!r} is deprecated: the run-up reward is {new!r}, the settled whirl "
                      f"of the nonlinear model is 'steady'", DeprecationWarning, stacklevel=stacklevel)
        return new
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {FIDELITIES}, got {fidelity!r}")
    return fidelity


def settings_from_any(cls, spec, what: str):
    """A frozen settings dataclass ``cls`` from None (its defaults), an instance, or a mapping of its
    fields; ``what`` names the option in the errors."""
    import dataclasses
    if spec is None:
        return cls()
    if isinstance(spec, cls):
        return spec
    if isinstance(spec, Mapping):
        unknown = set(spec) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"{what}: unknown setting(s) {sorted(unknown)} "
                             f"(known: {', '.join(f.name for f in dataclasses.fields(cls))})")
        return cls(**spec)
    raise TypeError(f"{what} must be None, a mapping or {cls.__name__}, got {type(spec).__name__}")


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def _range(name: str, spec) -> tuple[float, float]:
    try:
        lo, hi = spec
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a (low, high) pair, got {spec!r}") from None
    lo, hi = _finite(f"{name} low", lo), _finite(f"{name} high", hi)
    if not lo <= hi:
        raise ValueError(f"{name}: low must be <= high, got ({lo!r}, {hi!r})")
    return lo, hi


def resolve_design(design) -> Design:
    """A Design from None (the embedded baseline), a path, or a Design.

    Parameters
    ----------
    design : None, str, Path or Design

    Returns
    -------
    Design

    Raises
    ------
    TypeError
        Anything else.
    ValueError
        A design without a floating ring bearing or without ``[oil]``.
    """
    if design is None:
        design = load_design()
    elif isinstance(design, (str, os.PathLike)):
        design = load_design(design)
    elif not isinstance(design, Design):
        raise TypeError(f"design must be None, a path or a frbenv Design, got {type(design).__name__}")
    if not design.floating_ring_bearings:
        raise ValueError(f"design {design.name!r} has no floating ring bearing to design")
    if design.oil is None:
        raise ValueError(f"design {design.name!r} has no [oil] table")
    return design


def design_space(spec=None) -> Box:
    """The design space of an environment or objective.

    Parameters
    ----------
    spec : None, sequence of str or mapping
        None: the inner and outer clearance multipliers over the paper's domain; a sequence of
        parameter names (`frbenv.model.parameters`, their default ranges); or a mapping
        ``{name: (low, high) or None (default range)}``.

    Returns
    -------
    Box

    Raises
    ------
    ValueError
        No parameter, an unknown one, or a range with low >= high (or low <= 0 for a ratio).
    TypeError
        ``spec`` is neither a sequence of names nor a mapping.

    Examples
    --------
    >>> design_space(None)
    Box(names=('inner', 'outer'), low=(0.78, 0.84), high=(1.65, 1.4), units=('-', '-'))
    """
    if spec is None:
        spec = DEFAULT_DESIGN_SPACE
    if isinstance(spec, str):
        raise TypeError(f"design_space must be a sequence of parameter names or a mapping, got {spec!r}")
    if not isinstance(spec, Mapping):
        spec = {name: None for name in spec}
    if not spec:
        raise ValueError("design_space must name at least one design parameter")
    names, low, high, units = [], [], [], []
    for name, rng in spec.items():
        if name not in PARAMETERS:
            raise ValueError(f"design_space: unknown design parameter {name!r} (known: {', '.join(PARAMETERS)})")
        lo, hi = PARAMETERS[name].default_range if rng is None else _range(f"design_space[{name!r}]", rng)
        if not lo < hi:
            raise ValueError(f"design_space[{name!r}]: low must be < high, got ({lo!r}, {hi!r})")
        if PARAMETERS[name].unit == "-" and lo <= 0:
            raise ValueError(f"design_space[{name!r}]: {name} is a positive ratio, low must be > 0, got {lo!r}")
        names.append(name)
        low.append(float(lo))
        high.append(float(hi))
        units.append(PARAMETERS[name].unit)
    return Box(tuple(names), tuple(low), tuple(high), tuple(units))


def nominal_context(design: Design) -> dict[str, float]:
    """The design's own operating point: its oil inlet temperature, its top speed, unbalance 1.

    Parameters
    ----------
    design : Design

    Returns
    -------
    dict
        ``{"inlet_temperature_c": °C, "speed_rpm": rpm, "unbalance_scale": 1.0}``.

    Examples
    --------
    >>> from frbenv import load_design
    >>> nominal_context(load_design())
    {'inlet_temperature_c': 105.0, 'speed_rpm': 220000.0, 'unbalance_scale': 1.0}
    """
    return {"inlet_temperature_c": float(design.oil.inlet_temperature_c),
            "speed_rpm": float(design.max_speed_rpm), "unbalance_scale": 1.0}


def context_space(spec, design: Design, space: Box) -> Box:
    """The context box of an environment or objective.

    The oil inlet temperature leaves the context when it is a design parameter.

    Parameters
    ----------
    spec : None, "nominal" or mapping
        None: the module's default ranges (`CONTEXT_NAMES`: oil inlet temperature, °C; top speed,
        rpm; unbalance scale); "nominal": all fixed at `nominal_context`; or a mapping
        ``{name: (low, high) | value (fixed) | None (default)}``.
    design : Design
        Its top speed and oil give the default ranges.
    space : Box
        The design space (`design_space`).

    Returns
    -------
    Box
    """
    nominal = nominal_context(design)
    default = {"inlet_temperature_c": DEFAULT_TEMPERATURE_RANGE_C,
               "speed_rpm": tuple(f * design.max_speed_rpm for f in DEFAULT_SPEED_FRACTION),
               "unbalance_scale": DEFAULT_UNBALANCE_RANGE}
    if spec is None:
        spec = {}
    elif isinstance(spec, str):
        if spec != "nominal":
            raise ValueError(f"context must be None, 'nominal' or a mapping, got {spec!r}")
        spec = {name: nominal[name] for name in CONTEXT_NAMES if name not in space.names}
    elif not isinstance(spec, Mapping):
        raise TypeError(f"context must be None, 'nominal' or a mapping, got {type(spec).__name__}")
    for name in spec:
        if name not in CONTEXT_NAMES:
            raise ValueError(f"context: unknown name {name!r} (known: {', '.join(CONTEXT_NAMES)})")
        if name in space.names:
            raise ValueError(f"context: {name!r} is a design parameter of this environment; "
                             f"remove it from the context or from the design space")
    names, low, high, units = [], [], [], []
    for name in CONTEXT_NAMES:
        if name in space.names:
            continue
        rng = spec.get(name)
        if rng is None:
            lo, hi = default[name]
        elif isinstance(rng, (int, float, np.integer, np.floating)) and not isinstance(rng, bool):
            lo = hi = _finite(f"context[{name!r}]", rng)
        else:
            lo, hi = _range(f"context[{name!r}]", rng)
        if name == "speed_rpm" and not lo > 0:
            raise ValueError(f"context['speed_rpm'] must be > 0 rpm, got low {lo!r}")
        if name == "unbalance_scale" and not lo >= 0:
            raise ValueError(f"context['unbalance_scale'] must be >= 0, got low {lo!r}")
        names.append(name)
        low.append(float(lo))
        high.append(float(hi))
        units.append(CONTEXT_UNITS[name])
    return Box(tuple(names), tuple(low), tuple(high), tuple(units))


def nominal_values(design: Design, space: Box) -> dict[str, float]:
    """The design's own values of the design parameters.

    Parameters
    ----------
    design : Design
    space : Box
        The design space (`design_space`).

    Returns
    -------
    dict
        ``{parameter: value}``: multipliers 1, the design's ring radius ratio and oil inlet
        temperature (°C).
    """
    out = {}
    for name in space.names:
        if name == "ring_radius_ratio":
            b = design.floating_ring_bearings[0]
            out[name] = b.ring_outer_radius_m / b.journal_radius_m
        elif name == "inlet_temperature_c":
            out[name] = float(design.oil.inlet_temperature_c)
        else:
            out[name] = 1.0
    return out

