"""Lumped thermo-hydrodynamic floating ring bearing: one bulk temperature per film, solved with the
ring torque balance (docs/thermal.md).

Nodes: inner film T_i, outer film T_o, ring T_r (a linear node, eliminated). At a rotor speed Ω and
a static load, with ε, λ = Ω_r/Ω and the film powers P_i, P_o of the short-bearing ring
equilibrium (`frbenv.films.short_ring.ring_equilibrium_short` at μ_i = μ(T_i), μ_o = μ(T_o)):

    inner:  P_i = ṁ_i c_p (T_i − T_in) + G_s (T_i − T_s) + G_r (T_i − T_o)
    outer:  P_o + G_r (T_i − T_o) = ṁ_o c_p (T_o − T_in) + G_h (T_o − T_h)

ṁ = ρ (Q_leak + Q_supply) (`film_flows`); G_s, G_h: film-side h_f = Nu k_oil / c in series with
the shaft / housing coefficients; G_r = 1/(R_ir + R_ro), the ring wall's conduction split at the
geometric-mean radius in series with the film-side coefficients (`conductances`). The
temperatures are the root of these two residuals, found by Newton's method with a central-difference
Jacobian (each evaluation solves the ring torque balance anew); the energy balance then closes to
rounding (`HeatBalance.residual_w`).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from frbenv.films.short_ring import ring_equilibrium_short
from frbenv.films.state import RingEquilibrium
from frbenv.model.checks import real
from frbenv.model.errors import ConvergenceError, InputError
from frbenv.model.feed import inner_supply_pressure_pa
from frbenv.model.oil import OilTemperatureWarning, film_temperatures_c, film_viscosities_pa_s, viscosity_model
from frbenv.model.units import RPM_TO_RAD_S
from frbenv.thermal.inputs import ThermalInputs, thermal_inputs

__all__ = ["HeatBalance", "ThermalState", "Conductances", "conductances", "film_flows", "bearing_thermal_state",
           "MODES"]

MODES = ("off", "lumped")
_MAX_ITER = 60
_TOL_K = 1e-10
_T_MAX_C = 600.0


@dataclass(frozen=True)
class Conductances:
    """Thermal conductances of a bearing, W/K (``ring_inner_k_w`` etc.: resistances, K/W).

    Built by `conductances` (docs/thermal.md §1); a zero conductance (an infinite resistance)
    cuts that path.

    Attributes
    ----------
    shaft_w_k : float
        Inner film → shaft bulk: the film-side coefficient in series with the shaft's, W/K.
    housing_w_k : float
        Outer film → housing bulk, W/K.
    ring_w_k : float
        Inner film → outer film through the ring, 1/(R_ir + R_ro), W/K.
    ring_inner_k_w : float
        R_ir, inner film → ring node (film side and the inner half of the ring wall), K/W.
    ring_outer_k_w : float
        R_ro, ring node → outer film, K/W.
    """

    shaft_w_k: float          # inner film → shaft bulk
    housing_w_k: float        # outer film → housing bulk
    ring_w_k: float           # inner film → outer film through the ring, 1/(R_ir + R_ro)
    ring_inner_k_w: float     # R_ir: inner film → ring node
    ring_outer_k_w: float     # R_ro: ring node → outer film

    def ring_temperature_c(self, inner_c: float, outer_c: float) -> float:
        """Ring node temperature, °C: the conduction-weighted mean of the film temperatures."""
        ri, ro = self.ring_inner_k_w, self.ring_outer_k_w
        if math.isinf(ri) and math.isinf(ro):
            return 0.5 * (inner_c + outer_c)
        if math.isinf(ri):
            return outer_c
        if math.isinf(ro):
            return inner_c
        return (inner_c * ro + outer_c * ri) / (ri + ro)


def _series(*g: float) -> float:
    """Conductance of conductances in series (any zero → 0)."""
    if any(x <= 0.0 for x in g):
        return 0.0
    return 1.0 / sum(1.0 / x for x in g)


def conductances(bearing, inputs: ThermalInputs) -> Conductances:
    """Shaft, housing and ring conductances of ``bearing`` (docs/thermal.md §1).

    Parameters
    ----------
    bearing : FloatingRingBearing
    inputs : ThermalInputs

    Returns
    -------
    Conductances
        W/K (the ring's radial resistances in K/W).
    """
    ri, ci, li = bearing.journal_radius_m, bearing.inner_clearance_m, bearing.inner_length_m
    ro, co, lo = bearing.ring_outer_radius_m, bearing.outer_clearance_m, bearing.outer_length_m
    a_i = 2.0 * math.pi * ri * li
    a_o = 2.0 * math.pi * ro * lo
    hf_i = inputs.film_nusselt * inputs.oil_conductivity_w_mk / ci
    hf_o = inputs.film_nusselt * inputs.oil_conductivity_w_mk / co
    g_s = _series(hf_i * a_i, inputs.shaft_htc_w_m2k * a_i)
    g_h = _series(hf_o * a_o, inputs.housing_htc_w_m2k * a_o)
    rb = ri + ci                                   # ring bore radius
    rm = math.sqrt(rb * ro)                        # splits ln(R_o/R_b) in two equal halves
    k = inputs.ring_conductivity_w_mk
    inf = math.inf
    wall = (math.log(rm / rb) / (2.0 * math.pi * k * lo)) if k > 0.0 else inf
    r_ir = (1.0 / (hf_i * a_i) if hf_i > 0.0 else inf) + wall
    r_ro = wall + (1.0 / (hf_o * a_o) if hf_o > 0.0 else inf)
    g_r = 0.0 if math.isinf(r_ir + r_ro) else 1.0 / (r_ir + r_ro)
    return Conductances(shaft_w_k=g_s, housing_w_k=g_h, ring_w_k=g_r, ring_inner_k_w=r_ir, ring_outer_k_w=r_ro)


def film_flows(eccentricity: float, omega_sum: float, mu: float, radius: float, length: float,
               clearance: float, supply_pa: float, feed=None) -> tuple[float, float]:
    """(side leakage, pressure-fed supply flow) of one film, m³/s.

    Leakage of the short-bearing π-film of a static journal: Q = ε c R L |ω̄| (both ends; the axial
    flow L·G/4 per unit circumference at each end, G = ω̄ e sin(β − θ) integrated over its positive
    half). Supply flow at gauge ``supply_pa`` through the lands, with the circumferential mean
    h̄³ = c³(1 + 1.5 ε²): a groove of width w (``feed`` None: a line groove, w = 0)
    Q = π R h̄³ p / (3 μ ℓ), ℓ = (L − w)/2; ``n`` holes of diameter d, each a radial source to the
    lands, Q = n π h̄³ p / (6 μ ln(L/d)), at most the groove flow with w = d.

    Parameters
    ----------
    eccentricity : float
        ε = e / c.
    omega_sum : float
        ω̄ = Ω_journal + Ω_bearing, rad/s.
    mu : float
        Viscosity, Pa s.
    radius, length, clearance : float
        m.
    supply_pa : float
        Gauge supply pressure, Pa.
    feed : optional
        The film's feed (groove width or holes, `frbenv.model.feed`); None: a line groove.

    Returns
    -------
    (float, float)
        Side leakage and supply flow, m³/s.
    """
    eps = min(max(eccentricity, 0.0), 1.0)
    leak = eps * clearance * radius * length * abs(omega_sum)
    if supply_pa <= 0.0:
        return leak, 0.0
    h3 = clearance ** 3 * (1.0 + 1.5 * eps * eps)
    kind = getattr(feed, "type", "groove")
    width = getattr(feed, "groove_width_m", 0.0) if kind == "groove" else feed.hole_diameter_m
    groove = math.pi * radius * h3 * supply_pa / (3.0 * mu * 0.5 * (length - width))
    if kind == "groove":
        return leak, groove
    holes = feed.n_holes * math.pi * h3 * supply_pa / (6.0 * mu * math.log(length / feed.hole_diameter_m))
    return leak, min(holes, groove)


@dataclass(frozen=True)
class HeatBalance:
    """Where the heat of a lumped bearing goes, W (and the film flows, m³/s).

    The ``heat`` of a lumped `ThermalState`: the films' friction power leaves with the oil flows
    (heated from the inlet temperature to the film's), into the shaft and into the housing; the
    ring passes heat from the inner to the outer film.

    Attributes
    ----------
    inner_power_w, outer_power_w : float
        Friction power of the inner and outer films at the ring equilibrium, W.
    inner_oil_w, outer_oil_w : float
        Carried away by each film's oil, ρ c_p (Q_leak + Q_supply) (T_film − T_in), W.
    shaft_w : float
        Inner film → shaft, W.
    housing_w : float
        Outer film → housing, W.
    ring_w : float
        Inner film → outer film through the ring, W (negative: the other way).
    inner_leakage_m3_s, inner_supply_m3_s, outer_leakage_m3_s, outer_supply_m3_s : float
        Side leakage and pressure-fed supply flow of each film (`film_flows`), m³/s.
    generated_w : float
        ``inner_power_w + outer_power_w``, W.
    removed_w : float
        ``inner_oil_w + outer_oil_w + shaft_w + housing_w``, W.
    residual_w : float
        ``generated_w - removed_w``, W (zero to rounding at a converged state).
    """

    inner_power_w: float
    outer_power_w: float
    inner_oil_w: float
    outer_oil_w: float
    shaft_w: float
    housing_w: float
    ring_w: float             # inner film → outer film through the ring
    inner_leakage_m3_s: float
    inner_supply_m3_s: float
    outer_leakage_m3_s: float
    outer_supply_m3_s: float

    @property
    def generated_w(self) -> float:
        """Friction power of both films, W."""
        return self.inner_power_w + self.outer_power_w

    @property
    def removed_w(self) -> float:
        """Heat carried away by the oil and into the shaft and the housing, W."""
        return self.inner_oil_w + self.outer_oil_w + self.shaft_w + self.housing_w

    @property
    def residual_w(self) -> float:
        """Generated − removed (zero to rounding at a converged state)."""
        return self.generated_w - self.removed_w


@dataclass(frozen=True)
class ThermalState:
    """One floating ring bearing at one speed: film temperatures, viscosities, ring speed, power.

    Attributes
    ----------
    bearing : str
    speed_rpm : float
    model : {"lumped", "off"}
        "off": the design's fixed film rises.
    ring_speed_ratio : float
        Ω_ring / Ω.
    inner_temperature_c, outer_temperature_c, ring_temperature_c : float
        °C.
    inner_viscosity_pa_s, outer_viscosity_pa_s : float
        Pa s.
    power_loss_w : float
        Friction power of the films at the ring equilibrium, W.
    equilibrium : RingEquilibrium
        The ring's equilibrium at these viscosities.
    heat : HeatBalance or None
        Where the heat goes (None for "off").
    iterations : int
        Of the energy balance.
    """

    bearing: str
    speed_rpm: float
    model: str                       # "lumped" or "off" (the design's fixed film rises)
    ring_speed_ratio: float
    inner_temperature_c: float
    outer_temperature_c: float
    ring_temperature_c: float
    inner_viscosity_pa_s: float
    outer_viscosity_pa_s: float
    power_loss_w: float
    equilibrium: RingEquilibrium
    heat: HeatBalance | None         # None for model "off"
    iterations: int


class _Problem:
    """The two residuals of the lumped energy balance as a function of (T_i, T_o)."""

    def __init__(self, bearing, oil, speed_rpm, load_n, inputs, pressure_torque, gravity_m_s2):
        self.bearing, self.oil, self.speed_rpm, self.load_n = bearing, oil, speed_rpm, load_n
        self.inputs, self.pressure_torque, self.gravity = inputs, pressure_torque, gravity_m_s2
        self.model = viscosity_model(oil)
        self.t_in = real(oil.inlet_temperature_c, "oil.inlet_temperature_c")
        self.g = conductances(bearing, inputs)
        feed = getattr(bearing, "feed", None)
        self.feed = feed
        if feed is None:
            p = float(getattr(oil, "inlet_pressure_pa", 0.0) or 0.0)
            self.p_inner, self.p_outer, self.centrifugal = p, p, True
        else:
            self.p_inner, self.p_outer = feed.supply_pa("inner", oil), feed.supply_pa("outer", oil)
            self.centrifugal = feed.ring_centrifugal
        self.rho_cp = inputs.oil_density_kg_m3 * inputs.oil_specific_heat_j_kgk
        self.evaluations = 0

    def evaluate(self, t_i: float, t_o: float):
        """(residuals, equilibrium, heat balance) at film temperatures (t_i, t_o), °C."""
        b, inp = self.bearing, self.inputs
        t_i, t_o = float(t_i), float(t_o)
        mu_i = self.model.viscosity_pa_s(t_i)
        mu_o = self.model.viscosity_pa_s(t_o)
        eq = ring_equilibrium_short(b, None, self.speed_rpm, self.load_n, pressure_torque=self.pressure_torque,
                                    viscosities_pa_s=(mu_i, mu_o), gravity_m_s2=self.gravity)
        self.evaluations += 1
        omega = self.speed_rpm * RPM_TO_RAD_S
        wr = eq.ring_speed_rad_s
        p_i = self.p_inner
        if self.centrifugal:
            p_i = inner_supply_pressure_pa(p_i, wr, b.ring_outer_radius_m, b.journal_radius_m + b.inner_clearance_m,
                                           inp.oil_density_kg_m3)
        feed_i = getattr(self.feed, "inner", None)
        feed_o = getattr(self.feed, "outer", None)
        qi_l, qi_s = film_flows(eq.inner.eccentricity, omega + wr, mu_i, b.journal_radius_m, b.inner_length_m,
                                b.inner_clearance_m, p_i, feed_i)
        qo_l, qo_s = film_flows(eq.outer.eccentricity, wr, mu_o, b.ring_outer_radius_m, b.outer_length_m,
                                b.outer_clearance_m, self.p_outer, feed_o)
        g = self.g
        heat = HeatBalance(
            inner_power_w=eq.inner.power_loss_w, outer_power_w=eq.outer.power_loss_w,
            inner_oil_w=self.rho_cp * (qi_l + qi_s) * (t_i - self.t_in),
            outer_oil_w=self.rho_cp * (qo_l + qo_s) * (t_o - self.t_in),
            shaft_w=g.shaft_w_k * (t_i - inp.shaft_temperature_c),
            housing_w=g.housing_w_k * (t_o - inp.housing_temperature_c),
            ring_w=g.ring_w_k * (t_i - t_o), inner_leakage_m3_s=qi_l, inner_supply_m3_s=qi_s,
            outer_leakage_m3_s=qo_l, outer_supply_m3_s=qo_s)
        r = np.array([heat.inner_power_w - heat.inner_oil_w - heat.shaft_w - heat.ring_w,
                      heat.outer_power_w + heat.ring_w - heat.outer_oil_w - heat.housing_w])
        return r, eq, heat


def _solve(prob: _Problem, t0: tuple[float, float]) -> tuple[np.ndarray, int]:
    """Newton's method on the two residuals (central-difference Jacobian, backtracking)."""
    t_lo = min(prob.t_in, prob.inputs.shaft_temperature_c, prob.inputs.housing_temperature_c) - 1.0
    t_lo = max(t_lo, -getattr(prob.model, "c_c", 273.15) + 1.0)
    t = np.clip(np.array(t0, dtype=float), t_lo, _T_MAX_C)
    r = prob.evaluate(*t)[0]
    scale = 1.0
    for it in range(1, _MAX_ITER + 1):
        h = 1e-3
        jac = np.empty((2, 2))
        for k in range(2):
            dt = np.zeros(2)
            dt[k] = h
            jac[:, k] = (prob.evaluate(*(t + dt))[0] - prob.evaluate(*(t - dt))[0]) / (2.0 * h)
        scale = max(scale, float(np.max(np.abs(np.diag(jac)))))
        try:
            step = np.linalg.solve(jac, -r)
        except np.linalg.LinAlgError:
            step = -r / scale
        big = float(np.max(np.abs(step)))
        if big > 50.0:
            step *= 50.0 / big
        lam = 1.0
        norm0 = float(np.max(np.abs(r)))
        while True:
            tn = np.clip(t + lam * step, t_lo, _T_MAX_C)
            rn = prob.evaluate(*tn)[0]
            if float(np.max(np.abs(rn))) <= norm0 or lam < 1e-4:
                break
            lam *= 0.5
        moved = float(np.max(np.abs(tn - t)))
        t, r = tn, rn
        if moved < _TOL_K or float(np.max(np.abs(r))) < 1e-13 * scale:
            return t, it
    raise ConvergenceError(f"bearing {getattr(prob.bearing, 'name', '')!r} at {prob.speed_rpm:g} rpm: the lumped "
                           f"thermal balance did not converge in {_MAX_ITER} Newton steps (last T_i, T_o = "
                           f"{t[0]:.6g}, {t[1]:.6g} C, residuals {r[0]:.3g}, {r[1]:.3g} W)", last=t.copy())


def bearing_thermal_state(bearing, oil, speed_rpm: float, load_n, *, model: str | None = None,
                          inputs: ThermalInputs | None = None, pressure_torque: bool = True,
                          gravity_m_s2: float = 9.80665) -> ThermalState:
    """Thermal state of one floating ring bearing under a static journal load.

    Parameters
    ----------
    bearing : frbenv.model.design.FloatingRingBearing
    oil : frbenv.model.design.Oil
        Viscosity fit, inlet temperature and supply pressure (and the fixed rises for model "off").
    speed_rpm : float
        Rotor speed, rpm (> 0).
    load_n : (float, float)
        Static load on the journal, N (the gravity share: (0, −m g)).
    model : {"lumped", "off"}, optional
        Default: the bearing's ``thermal`` option. "off": film temperatures = inlet + the oil's
        fixed rises, the equilibrium of `frbenv.films.ring.ring_equilibrium` (short films).
    inputs : ThermalInputs, optional
        Default `frbenv.thermal.inputs.thermal_inputs` of the bearing.
    pressure_torque : bool
        Pressure torques in the torque balance and in the film powers.

    Returns
    -------
    ThermalState

    Raises
    ------
    ConvergenceError
        The ring torque balance has no forward root at some iterate, or Newton did not converge.

    Notes
    -----
    Films are the short-bearing model whatever the bearing's ``film_model``. Viscosity fits warn
    (`OilTemperatureWarning`) once, at the converged temperatures.
    """
    mode = getattr(bearing, "thermal", "off") if model is None else model
    if mode not in MODES:
        raise InputError(f"model must be one of {MODES}, got {mode!r}")
    if oil is None:
        raise InputError("bearing_thermal_state: the design has no [oil]")
    if getattr(bearing, "type", "") == "semi_floating":
        raise InputError(f"bearing {getattr(bearing, 'name', '')!r} is semi_floating: the lumped thermal model "
                         "solves the ring speed of a spinning ring; it has no semi-floating variant")
    speed = real(speed_rpm, "speed_rpm", low=0.0, low_open=True)
    inputs = thermal_inputs(bearing, oil) if inputs is None else inputs
    if not isinstance(inputs, ThermalInputs):
        raise InputError(f"inputs must be a ThermalInputs, got {type(inputs).__name__}")
    g = conductances(bearing, inputs)
    name = getattr(bearing, "name", "")
    if mode == "off":
        t_i, t_o = film_temperatures_c(oil)
        mu_i, mu_o = film_viscosities_pa_s(oil)
        eq = ring_equilibrium_short(bearing, None, speed, load_n, pressure_torque=pressure_torque,
                                    viscosities_pa_s=(mu_i, mu_o), gravity_m_s2=gravity_m_s2)
        return ThermalState(bearing=name, speed_rpm=speed, model="off", ring_speed_ratio=eq.ring_speed_ratio,
                            inner_temperature_c=t_i, outer_temperature_c=t_o,
                            ring_temperature_c=g.ring_temperature_c(t_i, t_o), inner_viscosity_pa_s=mu_i,
                            outer_viscosity_pa_s=mu_o, power_loss_w=eq.power_loss_w, equilibrium=eq, heat=None,
                            iterations=0)
    prob = _Problem(bearing, oil, speed, load_n, inputs, pressure_torque, gravity_m_s2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OilTemperatureWarning)
        t, iters = _solve(prob, film_temperatures_c(oil))
        _, eq, heat = prob.evaluate(*t)
    t_i, t_o = float(t[0]), float(t[1])
    mu_i = prob.model.viscosity_pa_s(t_i, what=f"bearing {name!r} inner film")   # warns once if extrapolated
    mu_o = prob.model.viscosity_pa_s(t_o, what=f"bearing {name!r} outer film")
    return ThermalState(bearing=name, speed_rpm=speed, model="lumped", ring_speed_ratio=eq.ring_speed_ratio,
                        inner_temperature_c=t_i, outer_temperature_c=t_o, ring_temperature_c=g.ring_temperature_c(t_i, t_o),
                        inner_viscosity_pa_s=mu_i, outer_viscosity_pa_s=mu_o, power_loss_w=eq.power_loss_w,
                        equilibrium=eq, heat=heat, iterations=iters)
