"""Floating ring bearing (FRB) equilibria and linearised films, for either film model.

`ring_equilibrium` (ring speed, both films' position, torques, K and C) and
`film_equilibrium` (one film) dispatch on ``film_model`` through the film-model registry
(`frbenv.films.registry`): "short" is the closed-form short bearing
(`frbenv.films.short_ring`, docs/validation.md §2, §4), "fdm" the finite-difference Reynolds
film (`frbenv.films.fdm_ring`), whose iterations start from the short-bearing equilibrium.
Both return the shared result types of `frbenv.films.state`.

The short-bearing-only helpers (`film_coefficients`, `film_eccentricity_from_load`,
`ring_speed_ratio_centred`) are re-exported here from `frbenv.films.short_ring`.
Conventions (docs/architecture.md): ΔF = −K Δq − C Δq̇ in the fixed x–y frame, q = journal
centre − bearing centre (inner film: shaft − ring; outer film: ring − housing).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from frbenv.films import registry
from frbenv.films.short_ring import (NO_FORWARD_ROOT, NOT_CONVERGED, OK, film_coefficients,
                                     film_eccentricity_from_load, ring_speed_ratio_centred)
from frbenv.films.state import FilmState, RingEquilibrium
from frbenv.model.errors import InputError, InputTypeError
from frbenv.model.units import GRAVITY_M_S2

if TYPE_CHECKING:  # pragma: no cover
    from frbenv.model.design import FloatingRingBearing, Oil

__all__ = [
    "FilmState",
    "RingEquilibrium",
    "film_equilibrium",
    "film_coefficients",
    "ring_equilibrium",
    "ring_speed_ratio_centred",
    "film_eccentricity_from_load",
    "OK",
    "NO_FORWARD_ROOT",
    "NOT_CONVERGED",
]


def _with_estimate(who: str, model: registry.FilmModel, options: dict, which: str) -> dict:
    """``options`` checked against ``model``, plus the ``estimate`` the model starts from."""
    if options and not model.takes_options:
        takers = " or ".join(f"film_model={n!r}" for n in registry.names()
                             if registry.film_model(n).takes_options)
        raise InputTypeError(f"{who}: options {sorted(options)} need {takers}")
    if model.estimate is not None and "estimate" not in options:
        options = dict(options, estimate=getattr(registry.film_model(model.estimate), which))
    return options


def ring_equilibrium(bearing: "FloatingRingBearing", oil: "Oil | None", speed_rpm: float,
                     load_n, *, ring_speed_ratio: float | None = None,
                     pressure_torque: bool = True,
                     viscosities_pa_s: tuple[float, float] | None = None,
                     gravity_m_s2: float = GRAVITY_M_S2, film_model: str | None = "short",
                     **options) -> RingEquilibrium:
    """Static equilibrium of a floating ring bearing at ``speed_rpm`` under ``load_n``.

    Parameters
    ----------
    bearing : frbenv.model.design.FloatingRingBearing
        Geometry (any object with its fields and ``ring_mass``).
    oil : frbenv.model.design.Oil or None
        Film viscosities at inlet + the design's temperature rises
        (`frbenv.model.oil.film_viscosities_pa_s`); may be None with ``viscosities_pa_s``.
    speed_rpm : float
        Rotor speed, rpm (> 0).
    load_n : (float, float)
        Static load the rotor puts on the journal, N (gravity share: (0, −m g)); any direction.
    ring_speed_ratio : float, optional
        Fix Ω_r/Ω in (0, 1] instead of solving the torque balance.
    pressure_torque : bool
        Include the pressure torques ½(r × F)_z in the torque balance and the torques.
    viscosities_pa_s : (float, float), optional
        (μ_inner, μ_outer), Pa s, overriding ``oil``.
    gravity_m_s2 : float
        Gravity for the ring weight (0, −m_ring g) carried by the outer film.
    film_model : {"short", "fdm", None}
        Film model (default "short"; None: ``bearing.film_model``, as the linear screen does).
        "fdm": `frbenv.films.fdm_ring.ring_equilibrium_fdm` with ``options`` (grid,
        cavitation, feed, ...), started from the short-bearing equilibrium; options with the
        short model raise ``TypeError``. A semi-floating bearing (``type = "semi_floating"``) gives
        `frbenv.films.damper.semi_floating_equilibrium` (ring spin 0, ``ring_speed_ratio``
        ignored; short films only).

    Returns
    -------
    RingEquilibrium

    Raises
    ------
    ConvergenceError
        No forward-spinning ring speed balances the torques (short bearing: inner-film pressure
        torque larger than its Couette torque, far outside the theory's validity), or the solve
        did not converge; ``last`` holds the last iterate or kernel output.

    Notes
    -----
    Nothing here clips ε: check ``max_eccentricity`` (short-bearing theory, ε < 1; the film
    kernels clamp at ``frbenv.films.short.EPS_MAX``).
    """
    if getattr(bearing, "type", "") == "semi_floating":     # ring spin 0: the centred-damper linearisation
        if film_model not in (None, "short") or options:
            raise InputError(f"bearing {bearing.name!r} (semi_floating): short films only, got film_model="
                             f"{film_model!r}{' and options ' + str(sorted(options)) if options else ''}")
        from frbenv.films.damper import semi_floating_equilibrium
        return semi_floating_equilibrium(bearing, oil, speed_rpm, load_n, pressure_torque=pressure_torque,
                                         viscosities_pa_s=viscosities_pa_s, gravity_m_s2=gravity_m_s2)
    kind = getattr(bearing, "film_model", "short") if film_model is None else film_model
    model = registry.film_model(kind)
    options = _with_estimate("ring_equilibrium", model, options, "ring_equilibrium")
    return model.ring_equilibrium(bearing, oil, speed_rpm, load_n, ring_speed_ratio=ring_speed_ratio,
                                  pressure_torque=pressure_torque, viscosities_pa_s=viscosities_pa_s,
                                  gravity_m_s2=gravity_m_s2, **options)


def film_equilibrium(load_n, omega_journal: float, omega_bearing: float, mu: float,
                     radius: float, length: float, clearance: float, *,
                     pressure_torque: bool = True, film_model: str = "short", **options) -> FilmState:
    """Static equilibrium of a single film under ``load_n`` and its K, C.

    Parameters
    ----------
    load_n : (float, float)
        External static load on the journal, N; the film force balances it (F = −load_n).
    omega_journal, omega_bearing : float
        Surface spins, rad/s; ω̄ = Ω_j + Ω_b must be > 0.
    mu, radius, length, clearance : float
        Viscosity Pa s; film radius, length, radial clearance, m.
    pressure_torque : bool
        Include ½(r × F)_z in the torques.
    film_model : {"short", "fdm"}
        "short": the closed form (docs/validation.md §2, rotated by the load); "fdm":
        `frbenv.films.fdm_ring.film_equilibrium_fdm` with ``options``, Newton from the
        short-bearing equilibrium.

    Returns
    -------
    FilmState
    """
    model = registry.film_model(film_model)
    options = _with_estimate("film_equilibrium", model, options, "film_equilibrium")
    return model.film_equilibrium(load_n, omega_journal, omega_bearing, mu, radius, length, clearance,
                                  pressure_torque=pressure_torque, **options)
