"""What every film model returns and the inputs every ring equilibrium checks.

The result types `FilmState` (one film in static equilibrium, with its K and C) and
`RingEquilibrium` (a floating ring bearing: ring speed and both films), and the validated
inputs of a ring equilibrium (`ring_inputs`). The short-bearing model
(`frbenv.films.short_ring`) and the finite-difference model (`frbenv.films.fdm_ring`)
both build on this module and on nothing of each other.

Conventions (docs/architecture.md): SI units, fixed x–y frame, film force on the journal;
inner film q = shaft − ring, outer film q = ring − housing.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from frbenv.model.checks import real
from frbenv.model.errors import InputError
from frbenv.model.oil import film_viscosities_pa_s
from frbenv.model.units import RAD_S_TO_RPM, RPM_TO_RAD_S

__all__ = ["FilmState", "RingEquilibrium", "ring_inputs", "fixed_ring_speed_ratio", "load_pair", "positive"]


def frozen(a) -> np.ndarray:
    """A read-only float copy of ``a``."""
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class FilmState:
    """Static equilibrium of one film and its linearisation (fixed x–y frame).

    ``x_m, y_m`` is the journal centre relative to the bearing centre (inner film: shaft − ring;
    outer film: ring − housing). Linearisation: ΔF = −K Δq − C Δq̇ for the film force on the
    journal, q = (x, y) of the journal relative to the bearing.
    """

    eccentricity: float
    attitude_angle_rad: float      # angle from the load line to the line of centres, tan φ = π√(1−ε²)/(4ε)
    x_m: float
    y_m: float
    force_n: np.ndarray            # (2,) film force on the journal at equilibrium (= −load)
    stiffness_n_m: np.ndarray      # (2, 2) [[kxx, kxy], [kyx, kyy]]
    damping_ns_m: np.ndarray       # (2, 2), symmetric
    omega_journal_rad_s: float
    omega_bearing_rad_s: float
    viscosity_pa_s: float
    torque_journal_nm: float       # film torque on the journal surface (N m, + from +x to +y)
    torque_bearing_nm: float       # film torque on the bearing surface
    power_loss_w: float

    @property
    def position_m(self) -> np.ndarray:
        """(x, y) of the journal relative to the bearing, m."""
        return np.array([self.x_m, self.y_m])

    @property
    def load_n(self) -> float:
        """Magnitude of the load the film carries, N."""
        return float(np.hypot(*self.force_n))


@dataclass(frozen=True)
class RingEquilibrium:
    """Static equilibrium of a floating ring bearing at one rotor speed.

    ``journal_position_m`` and ``ring_position_m`` are absolute (housing frame); ``inner`` and
    ``outer`` hold the films (inner: q = shaft − ring, outer: q = ring − housing).
    """

    bearing: str
    speed_rpm: float
    ring_speed_ratio: float
    ring_speed_rad_s: float
    mu_inner_pa_s: float
    mu_outer_pa_s: float
    load_n: np.ndarray             # (2,) static load on the journal
    ring_weight_n: np.ndarray      # (2,) (0, −m_ring g)
    inner: FilmState
    outer: FilmState
    journal_position_m: np.ndarray
    ring_position_m: np.ndarray
    pressure_torque: bool
    evaluations: int               # torque evaluations of the ring-speed solve (0: ratio fixed)

    @property
    def ring_speed_rpm(self) -> float:
        return self.ring_speed_rad_s * RAD_S_TO_RPM

    @property
    def ring_torque_nm(self) -> float:
        """Net film torque on the ring (inner film's bearing torque + outer film's journal torque)."""
        return self.inner.torque_bearing_nm + self.outer.torque_journal_nm

    @property
    def power_loss_w(self) -> float:
        return self.inner.power_loss_w + self.outer.power_loss_w

    @property
    def max_eccentricity(self) -> float:
        return max(self.inner.eccentricity, self.outer.eccentricity)


# ---------------------------------------------------------------------------------------------
# checked inputs
def positive(name: str, v) -> float:
    """``v`` as a float, finite and > 0 (`frbenv.model.checks.real`, message naming ``name``)."""
    return real(v, name, low=0.0, low_open=True)


def load_pair(name: str, v) -> tuple[float, float]:
    """A finite pair (x, y) in N."""
    a = np.asarray(v, dtype=float)
    if a.shape != (2,):
        raise InputError(f"{name} must be a pair (x, y) in N, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, got {v!r}")
    return float(a[0]), float(a[1])


def fixed_ring_speed_ratio(ring_speed_ratio) -> float | None:
    """None, or a fixed ring speed ratio Ω_r/Ω checked to lie in (0, 1]."""
    if ring_speed_ratio is None:
        return None
    return real(ring_speed_ratio, "ring_speed_ratio", low=0.0, high=1.0, low_open=True)


def ring_inputs(who, bearing, speed_rpm, load_n, oil, viscosities_pa_s, gravity_m_s2):
    """Validated inputs of a ring equilibrium: radii, clearances, lengths (m), ω (rad/s), the load
    (N), both film viscosities (Pa·s) and the ring weight along y (N); InputError naming the field.

    Returns ``(ri, ci, li, ro, co, lo, omega, wx, wy, mu_inner, mu_outer, ring_weight_y)``.
    """
    ri = positive("bearing.journal_radius_m", bearing.journal_radius_m)
    ci = positive("bearing.inner_clearance_m", bearing.inner_clearance_m)
    li = positive("bearing.inner_length_m", bearing.inner_length_m)
    ro = positive("bearing.ring_outer_radius_m", bearing.ring_outer_radius_m)
    co = positive("bearing.outer_clearance_m", bearing.outer_clearance_m)
    lo = positive("bearing.outer_length_m", bearing.outer_length_m)
    omega = positive("speed_rpm", speed_rpm) * RPM_TO_RAD_S
    wx, wy = load_pair("load_n", load_n)
    if viscosities_pa_s is not None:
        mui, muo = (positive("viscosities_pa_s[0]", viscosities_pa_s[0]),
                    positive("viscosities_pa_s[1]", viscosities_pa_s[1]))
    elif oil is None:
        raise InputError(f"{who}: give an oil or viscosities_pa_s")
    else:
        mui, muo = film_viscosities_pa_s(oil)
    g = real(gravity_m_s2, "gravity_m_s2", low=0.0)
    wr_y = -positive("bearing.ring_mass", bearing.ring_mass) * g
    return ri, ci, li, ro, co, lo, omega, wx, wy, mui, muo, wr_y
