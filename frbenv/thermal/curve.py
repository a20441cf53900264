"""Design-level thermal API: a bearing's state at a speed, curves over speed, film viscosities.

Static loads are the gravity shares of the FE static reactions (floating ring bearings as pinned
supports), as the linear screen takes them (`frbenv.rotor.static_deflection`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frbenv.films.state import frozen
from frbenv.model.checks import integer, real
from frbenv.model.errors import InputError, InputTypeError
from frbenv.rotor import static_deflection
from frbenv.thermal.lumped import MODES, ThermalState, bearing_thermal_state

__all__ = ["ThermalCurve", "thermal_state", "thermal_curve", "film_viscosities_pa_s", "bearing_loads_n"]

_FIELDS = ("ring_speed_ratio", "inner_temperature_c", "outer_temperature_c", "ring_temperature_c",
           "power_loss_w", "inner_viscosity_pa_s", "outer_viscosity_pa_s")


def bearing_loads_n(design) -> dict[str, tuple[float, float]]:
    """Static load on each floating ring bearing's journal, N, by bearing name (gravity shares).

    Parameters
    ----------
    design : Design

    Returns
    -------
    dict
        ``{bearing name: (fx, fy)}``, N (the weight share: fy < 0).
    """
    if not design.floating_ring_bearings:
        return {}
    static = static_deflection(design)
    return {b.name: tuple(float(f) for f in static.load_on_bearing_n(b.name)) for b in design.floating_ring_bearings}


def _spinning(design) -> tuple:
    """The floating ring bearings whose ring spins (semi-floating rings have no thermal model)."""
    return tuple(b for b in design.floating_ring_bearings if getattr(b, "type", "") != "semi_floating")


def _bearing(design, bearing_index):
    frbs = _spinning(design)
    if not frbs:
        raise InputError(f"design {design.name!r} has no (spinning) floating ring bearing")
    if isinstance(bearing_index, str):
        for b in frbs:
            if b.name == bearing_index:
                return b
        raise InputError(f"bearing_index: no floating ring bearing {bearing_index!r} in {design.name!r} "
                         f"(it has {', '.join(b.name for b in frbs)})")
    i = integer(bearing_index, "bearing_index", low=0, high=len(frbs) - 1)
    return frbs[i]


def _mode(model):
    if model is not None and model not in MODES:
        raise InputError(f"model must be None (each bearing's thermal option) or one of {MODES}, got {model!r}")
    return model


def thermal_state(design, bearing_index: int | str, speed_rpm: float, *, model: str | None = None,
                  pressure_torque: bool = True) -> ThermalState:
    """Thermal state of one floating ring bearing of ``design`` at ``speed_rpm`` under its gravity share.

    Parameters
    ----------
    design : Design
    bearing_index : int or str
        Index among the design's floating ring bearings, or the bearing's name.
    speed_rpm : float
        Shaft speed, rpm.
    model : {None, "lumped", "off"}
        None: the bearing's ``thermal`` option; "off": the fixed rises of ``[oil]``.
    pressure_torque : bool
        Pressure torques in the ring torque balance.

    Returns
    -------
    ThermalState
        Film and ring temperatures (°C), viscosities (Pa s), ring speed ratio, power loss (W).

    Warns
    -----
    OilTemperatureWarning
        A film temperature is outside the oil fit's range (the viscosity is extrapolated).
    """
    b = _bearing(design, bearing_index)
    loads = bearing_loads_n(design)
    return bearing_thermal_state(b, design.oil, speed_rpm, loads[b.name], model=_mode(model),
                                 pressure_torque=pressure_torque)


@dataclass(frozen=True)
class ThermalCurve:
    """Thermal states over speed: per bearing name, arrays over ``speeds_rpm`` (read-only).

    Attributes
    ----------
    speeds_rpm : ndarray
    bearings : dict
        ``{name: {field: array over speeds_rpm}}`` (``curve[name]``): ring speed ratio, film and
        ring temperatures, power loss and film viscosities, as in `ThermalState`.
    states : dict
        ``{name: tuple of ThermalState}``.
    models : dict
        ``{name: "lumped" or "off"}``.
    """

    speeds_rpm: np.ndarray
    bearings: dict                    # name -> {field: array}, fields of _FIELDS
    states: dict                      # name -> tuple[ThermalState, ...]
    models: dict                      # name -> "lumped" | "off"

    def __getitem__(self, name: str) -> dict:
        return self.bearings[name]

    def to_json(self) -> dict:
        """``{"speeds_rpm": [...], "bearings": {name: {ring_speed_ratio, inner_temperature_c,
        outer_temperature_c, ring_temperature_c, power_loss_w}}}`` (the ``frb thermal --json``)."""
        keep = ("ring_speed_ratio", "inner_temperature_c", "outer_temperature_c", "ring_temperature_c", "power_loss_w")
        return {"speeds_rpm": [float(s) for s in self.speeds_rpm],
                "bearings": {n: {k: [float(v) for v in d[k]] for k in keep} for n, d in self.bearings.items()}}


def _speeds(speeds_rpm) -> np.ndarray:
    try:
        s = np.atleast_1d(np.asarray(speeds_rpm, dtype=float))
    except (TypeError, ValueError):
        raise InputTypeError(f"speeds_rpm must be numbers, got {speeds_rpm!r}") from None
    if s.ndim != 1 or s.size == 0:
        raise InputError(f"speeds_rpm must be a non-empty 1-D sequence, got shape {s.shape}")
    for v in s:
        real(float(v), "speeds_rpm", low=0.0, low_open=True)
    return s


def thermal_curve(design, speeds_rpm, *, model: str | None = None, pressure_torque: bool = True) -> ThermalCurve:
    """`thermal_state` of every floating ring bearing at every speed of ``speeds_rpm``.

    Parameters
    ----------
    design : Design
    speeds_rpm : sequence of float
        Shaft speeds, rpm.
    model, pressure_torque
        As in `thermal_state`.

    Returns
    -------
    ThermalCurve
    """
    s = _speeds(speeds_rpm)
    model = _mode(model)
    loads = bearing_loads_n(design)
    if not loads:
        raise InputError(f"design {design.name!r} has no floating ring bearing")
    if not _spinning(design):
        raise InputError(f"design {design.name!r} has no spinning floating ring bearing (semi-floating rings "
                         "have no thermal model)")
    bearings, states, models = {}, {}, {}
    for b in _spinning(design):
        st = tuple(bearing_thermal_state(b, design.oil, float(v), loads[b.name], model=model,
                                         pressure_torque=pressure_torque) for v in s)
        states[b.name] = st
        models[b.name] = st[0].model
        bearings[b.name] = {f: frozen([getattr(x, f) for x in st]) for f in _FIELDS}
    return ThermalCurve(speeds_rpm=frozen(s), bearings=bearings, states=states, models=models)


def film_viscosities_pa_s(design, speed_rpm: float, *, model: str | None = None,
                          pressure_torque: bool = True) -> dict[str, tuple[float, float]]:
    """(μ_inner, μ_outer), Pa s, of every floating ring bearing at ``speed_rpm``, by name: the
    lumped thermal balance for bearings with ``thermal = "lumped"``, the fixed rises otherwise
    (equal to `frbenv.model.oil.film_viscosities_pa_s` of the design's oil). Semi-floating
    rings are left out (no thermal model), here and in `thermal_curve`.

    Parameters
    ----------
    design : Design
    speed_rpm : float
        Shaft speed, rpm.
    model, pressure_torque
        As in `thermal_state`.

    Returns
    -------
    dict
        ``{bearing name: (μ_inner, μ_outer)}``, Pa s.

    Examples
    --------
    >>> from frbenv import load_design
    >>> mu = film_viscosities_pa_s(load_design(), 200_000)      # the baseline: fixed rises
    >>> {name: round(m[0] * 1e3, 2) for name, m in mu.items()}     # inner films, mPa s
    {'compressor_side': 3.47, 'turbine_side': 3.47}
    """
    loads = bearing_loads_n(design)
    out = {}
    for b in _spinning(design):
        st = bearing_thermal_state(b, design.oil, speed_rpm, loads[b.name], model=_mode(model),
                                   pressure_torque=pressure_torque)
        out[b.name] = (st.inner_viscosity_pa_s, st.outer_viscosity_pa_s)
    return out
