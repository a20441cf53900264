"""Per-bearing options of the run-up model: thermal film viscosities along the speed and the
semi-floating rings.

**Thermal rings** (``thermal = "lumped"``, `frbenv.thermal`): the film temperatures are taken
quasi-static along the speed. Before the run, the lumped thermal state of every thermal bearing
(gravity share of the FE static reactions, scaled by the run's gravity; the run's pressure-torque
switch) is computed on a speed grid spanning the run's speed range, spacing at most
`THERMAL_GRID_RPM`; the viscosities between grid speeds are interpolated linearly in
ln μ. The kernels' viscosities ``bpar[k, B_MU_I]``, ``bpar[k, B_MU_O]`` are set before every
integration segment to the interpolated values at the speed of the segment's middle time, with
segments at most `THERMAL_SEGMENT_RPM` of speed change long (and as many as the solver's
chunks otherwise). The ring spin stays the run-up's own state (its torque balance with the
current viscosities). Bearings with ``thermal = "off"`` keep the fixed rises: their parameters
are the same floats as without this module (designs without thermal bearings are untouched).

**Semi-floating rings** (``type = "semi_floating"``): ring spin fixed at 0 — the ring spin state is
kept (zero start, zero derivative: its polar inertia is packed as +inf, so the torque gives
Ω̇_r = T/∞ = 0), the inner film is the journal against the stationary ring and the outer film the
short-bearing π-film at zero spin, i.e. the π-film squeeze damper of
`frbenv.films.damper.squeeze_film_force` without seals. The full 2π film and end seals are
not in the run-up kernels (refused, `check_semi_floating`). A squeeze film has no static
stiffness: the start state has the semi-floating rings **centred at rest** (the rotor in
equilibrium on their inner films); from there the ring is free to sink or be lifted by the whirl.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from frbenv.model.design import is_semi_floating
from frbenv.model.errors import InputError
from frbenv.model.oil import OilTemperatureWarning, viscosity_model
from frbenv.model.units import GRAVITY_M_S2, RAD_S_TO_RPM
from frbenv.nonlinear import layout as lay

__all__ = ["THERMAL_GRID_RPM", "THERMAL_SEGMENT_RPM", "ThermalTable", "thermal_table", "check_semi_floating"]

#: largest spacing of the speed grid of the thermal table, rpm
THERMAL_GRID_RPM = 10_000.0
#: largest speed change of one integration segment between viscosity updates, rpm
THERMAL_SEGMENT_RPM = 1_000.0


def check_semi_floating(design, film_models) -> None:
    """Refuse, before any work, the semi-floating options the run-up kernels do not model."""
    for b, kind in zip(design.floating_ring_bearings, film_models):
        if not is_semi_floating(b):
            continue
        if kind != "short":
            raise InputError(f"bearing {b.name!r} (semi_floating): run-ups model its films as short bearings "
                             f"only, got film_model {kind!r}")
        if b.damper_film != "pi" or b.damper_seal > 0.0:
            raise InputError(
                f"bearing {b.name!r} (semi_floating): damper_film {b.damper_film!r}"
                f"{' with end seals' if b.damper_seal > 0 else ''} is not in the run-up model (its outer film is "
                f"the short-bearing π-film at zero spin = the open-ended π-film damper); the linear screen "
                f"(frb modal/campbell/map) takes it; for a run-up use damper_film = 'pi' without "
                f"damper_seal_length_m / damper_seal_gap_m")


class ThermalTable:
    """ln μ of the thermal bearings' films on a speed grid, and the update of a packed ``bpar``."""

    def __init__(self, rows: tuple[int, ...], names: tuple[str, ...], grid_rpm: np.ndarray,
                 log_mu: np.ndarray):
        self.rows = rows                  # ring indices k (in design.floating_ring_bearings) of thermal bearings
        self.names = names
        self.grid_rpm = grid_rpm          # (n,) speeds, rpm
        self.log_mu = log_mu              # (len(rows), 2, n): ln μ inner, outer

    def viscosities(self, speed_rpm: float) -> np.ndarray:
        """(len(rows), 2) film viscosities at ``speed_rpm`` (ln μ linear in speed; ends held)."""
        out = np.empty((len(self.rows), 2))
        for i in range(len(self.rows)):
            for f in range(2):
                out[i, f] = math.exp(float(np.interp(speed_rpm, self.grid_rpm, self.log_mu[i, f])))
        return out

    def apply(self, bpar: np.ndarray, speed_rpm: float) -> None:
        """Set the viscosities of the thermal bearings in ``bpar`` (in place) to those at ``speed_rpm``."""
        mu = self.viscosities(speed_rpm)
        for i, k in enumerate(self.rows):
            bpar[k, lay.B_MU_I] = mu[i, 0]
            bpar[k, lay.B_MU_O] = mu[i, 1]

    def segments(self, n_chunks: int, duration_s: float, tp, wp) -> int:
        """Number of integration segments: ``n_chunks``, or more so that none spans more than
        THERMAL_SEGMENT_RPM of speed (at most 20000)."""
        span = float(np.sum(np.abs(np.diff(wp)))) * RAD_S_TO_RPM
        return int(min(20000, max(n_chunks, math.ceil(span / THERMAL_SEGMENT_RPM))))

    def settings(self) -> dict:
        return {"bearings": list(self.names), "model": "lumped", "grid_rpm": [float(v) for v in self.grid_rpm],
                "interpolation": "ln(mu) linear in speed", "update": f"every integration segment (at most "
                f"{THERMAL_SEGMENT_RPM:g} rpm apart), at the speed of its middle time"}


def thermal_table(design, speeds_rpm, gravity_m_s2: float, pressure_torque: bool) -> ThermalTable | None:
    """The `ThermalTable` of the run's speed range, or None without thermal bearings."""
    frbs = design.floating_ring_bearings
    rows = tuple(k for k, b in enumerate(frbs) if getattr(b, "thermal", "off") == "lumped")
    if not rows:
        return None
    from frbenv.thermal import bearing_loads_n, bearing_thermal_state
    lo, hi = float(np.min(speeds_rpm)), float(np.max(speeds_rpm))
    n = max(2, int(math.ceil((hi - lo) / THERMAL_GRID_RPM)) + 1) if hi > lo else 1
    grid = np.linspace(lo, hi, n)
    loads = bearing_loads_n(design)
    scale = gravity_m_s2 / GRAVITY_M_S2
    log_mu = np.empty((len(rows), 2, n))
    for i, k in enumerate(rows):
        b = frbs[k]
        load = tuple(scale * f for f in loads[b.name])
        for j, s in enumerate(grid):
            with warnings.catch_warnings():       # an extrapolated viscosity fit: warned once, below
                warnings.simplefilter("ignore", OilTemperatureWarning)
                st = bearing_thermal_state(b, design.oil, float(s), load, pressure_torque=pressure_torque,
                                           gravity_m_s2=gravity_m_s2)
            log_mu[i, :, j] = math.log(st.inner_viscosity_pa_s), math.log(st.outer_viscosity_pa_s)
        fit = viscosity_model(design.oil)        # warns (once per film) at the top speed's temperatures
        fit.viscosity_pa_s(st.inner_temperature_c, what=f"bearing {b.name!r} inner film (thermal run-up)")
        fit.viscosity_pa_s(st.outer_temperature_c, what=f"bearing {b.name!r} outer film (thermal run-up)")
    return ThermalTable(rows, tuple(frbs[k].name for k in rows), grid, log_mu)
