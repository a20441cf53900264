"""Lubricant viscosity against temperature: named grades, Vogel and Walther (ASTM D341) fits.

An oil is any object with the fields of `frbenv.model.design.Oil` (this module does not import
``design``): exactly one of ``grade`` (a key of `GRADES`), ``vogel`` = {a_pa_s, b_k, c_c}
or ``walther`` = {a, b, density_kg_m3}, plus ``inlet_temperature_c``,
``inner_film_temperature_rise_k`` and ``outer_film_temperature_rise_k``.

* Vogel: μ(T) = a_pa_s · exp(b_k / (T_C + c_c)), Pa s.
* Walther (ASTM D341): log10 log10(ν + 0.7) = a − b · log10(T_K), ν in cSt (mm²/s);
  μ = ρ ν. A user ``walther`` table has a constant density; the multigrade entries of
  `GRADES` carry a density at 15 °C (15.6 °C for 10W-30) and a thermal expansion coefficient.

Temperatures outside the valid range of a named grade's fit give an
`OilTemperatureWarning`; temperatures where a fit is undefined (at or below the Vogel
pole T = −c_c, at or below 0 K) raise ``ValueError``. User-supplied coefficients carry no valid
range, so they are never warned about.

Viscosities are the low-shear (Newtonian) values of the fits. Multigrade oils thin under the
shear rates of turbocharger films (10⁶–10⁷ 1/s, temporary viscosity loss); their high-shear
viscosity is lower (SAE J300 HTHS at 150 °C), which these fits do not model.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from frbenv.model.errors import InputTypeError
from frbenv.model.checks import real
from frbenv.model.units import CELSIUS_TO_KELVIN

__all__ = [
    "OilTemperatureWarning",
    "VogelFit",
    "WaltherFit",
    "GRADES",
    "viscosity_model",
    "viscosity_pa_s",
    "film_temperatures_c",
    "film_viscosities_pa_s",
]

_REYN_TO_PA_S = 6894.757293168    # 1 reyn = 1 lbf s / in²


class OilTemperatureWarning(UserWarning):
    """A temperature lies outside the range over which a named grade's viscosity fit is valid.

    Warned (not raised) by the fits' viscosity methods (`VogelFit.viscosity_pa_s`,
    `WaltherFit.viscosity_pa_s`), so by `viscosity_pa_s` and `film_viscosities_pa_s`, when a
    temperature, °C, lies outside the fit's ``valid_c``; the viscosity is then extrapolated. An
    oil's own ``vogel`` or ``walther`` coefficients have no range and never warn. The message
    names the oil, the temperature and the range; no attributes. Silence it with
    ``warnings.simplefilter("ignore", OilTemperatureWarning)``.
    """


def _check_range(valid_c, t, what):
    if valid_c is None:
        return
    lo, hi = valid_c
    tmin, tmax = float(np.min(t)), float(np.max(t))
    if tmin < lo or tmax > hi:
        bad = tmin if tmin < lo else tmax
        warnings.warn(f"{what}: temperature {bad:g} °C is outside the valid range "
                      f"{lo:g}–{hi:g} °C of the fit; the viscosity is extrapolated",
                      OilTemperatureWarning, stacklevel=4)


def _is_scalar(v) -> bool:
    return isinstance(v, (float, int, np.floating, np.integer)) and not isinstance(v, bool)


def _as_temperature(temperature_c, name="temperature_c"):
    try:
        t = np.asarray(temperature_c, dtype=float)
    except (TypeError, ValueError):
        raise InputTypeError(f"{name} must be a number or an array of numbers, got "
                             f"{type(temperature_c).__name__} {temperature_c!r}") from None
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name} must be finite, got {temperature_c!r}")
    return t


@dataclass(frozen=True)
class VogelFit:
    """Vogel fit μ = a_pa_s · exp(b_k / (T_C + c_c)) (Pa s, °C).

    Parameters
    ----------
    a_pa_s : float
        Pa s.
    b_k, c_c : float
        K and °C.
    valid_c : (float, float), optional
        Temperature range of the fit, °C (None: unknown, user coefficients); outside it
        `viscosity_pa_s` warns (`OilTemperatureWarning`).
    source : str
        Where the coefficients come from.
    """

    a_pa_s: float
    b_k: float
    c_c: float
    valid_c: tuple[float, float] | None = None   # None: no range known (user coefficients)
    source: str = ""

    def viscosity_pa_s(self, temperature_c, *, what: str = "Vogel fit"):
        """Dynamic viscosity at ``temperature_c`` (°C, scalar or array), Pa s."""
        if _is_scalar(temperature_c):          # fast path: plain floats (equilibria call this a lot)
            t = real(temperature_c, "temperature_c")
            if t + self.c_c <= 0.0:
                raise ValueError(f"{what}: temperature_c must be above the Vogel pole −c_c = "
                                 f"{-self.c_c:g} °C, got {t:g}")
            if self.valid_c is not None and not (self.valid_c[0] <= t <= self.valid_c[1]):
                _check_range(self.valid_c, t, what)
            return self.a_pa_s * math.exp(self.b_k / (t + self.c_c))
        t = _as_temperature(temperature_c)
        if np.any(t + self.c_c <= 0.0):
            raise ValueError(f"{what}: temperature_c must be above the Vogel pole −c_c = "
                             f"{-self.c_c:g} °C, got {float(np.min(t)):g}")
        _check_range(self.valid_c, t, what)
        mu = self.a_pa_s * np.exp(self.b_k / (t + self.c_c))
        return float(mu) if mu.ndim == 0 else mu


@dataclass(frozen=True)
class WaltherFit:
    """Walther (ASTM D341) fit log10 log10(ν_cSt + 0.7) = a − b log10(T_K) with a density.

    ρ(T) = density_kg_m3 / (1 + expansion_1_k · (T_C − reference_temperature_c)); with
    ``expansion_1_k = 0`` (user tables) the density is constant.

    Parameters
    ----------
    a, b : float
        Walther coefficients (ν in cSt, T in K).
    density_kg_m3 : float
        At ``reference_temperature_c``.
    expansion_1_k : float
        Thermal expansion, 1/K.
    reference_temperature_c : float
        °C.
    valid_c : (float, float), optional
        Temperature range of the fit, °C.
    source : str
    """

    a: float
    b: float
    density_kg_m3: float
    expansion_1_k: float = 0.0
    reference_temperature_c: float = 15.0
    valid_c: tuple[float, float] | None = None
    source: str = ""

    @classmethod
    def through(cls, kv40_cst: float, kv100_cst: float, density_kg_m3: float, **kw) -> "WaltherFit":
        """The Walther line through the kinematic viscosities at 40 °C and 100 °C (cSt)."""
        t1 = math.log10(40.0 + CELSIUS_TO_KELVIN)
        t2 = math.log10(100.0 + CELSIUS_TO_KELVIN)
        z1 = math.log10(math.log10(kv40_cst + 0.7))
        z2 = math.log10(math.log10(kv100_cst + 0.7))
        b = (z1 - z2) / (t2 - t1)
        return cls(a=z1 + b * t1, b=b, density_kg_m3=density_kg_m3, **kw)

    def kinematic_viscosity_cst(self, temperature_c, *, what: str = "Walther fit"):
        """Kinematic viscosity at ``temperature_c`` (°C), cSt = mm²/s."""
        if _is_scalar(temperature_c):
            t = real(temperature_c, "temperature_c")
            tk = t + CELSIUS_TO_KELVIN
            if tk <= 0.0:
                raise ValueError(f"{what}: temperature_c must be above absolute zero, got {t:g}")
            if self.valid_c is not None and not (self.valid_c[0] <= t <= self.valid_c[1]):
                _check_range(self.valid_c, t, what)
            return 10.0 ** (10.0 ** (self.a - self.b * math.log10(tk))) - 0.7
        t = _as_temperature(temperature_c)
        tk = t + CELSIUS_TO_KELVIN
        if np.any(tk <= 0.0):
            raise ValueError(f"{what}: temperature_c must be above absolute zero, got "
                             f"{float(np.min(t)):g}")
        _check_range(self.valid_c, t, what)
        nu = 10.0 ** (10.0 ** (self.a - self.b * np.log10(tk))) - 0.7
        return float(nu) if nu.ndim == 0 else nu

    def density(self, temperature_c):
        """Density at ``temperature_c`` (°C), kg/m³."""
        if _is_scalar(temperature_c):
            return self.density_kg_m3 / (1.0 + self.expansion_1_k
                                         * (float(temperature_c) - self.reference_temperature_c))
        t = np.asarray(temperature_c, dtype=float)
        rho = self.density_kg_m3 / (1.0 + self.expansion_1_k * (t - self.reference_temperature_c))
        return float(rho) if rho.ndim == 0 else rho

    def viscosity_pa_s(self, temperature_c, *, what: str = "Walther fit"):
        """Dynamic viscosity μ = ρ ν at ``temperature_c`` (°C), Pa s."""
        nu = self.kinematic_viscosity_cst(temperature_c, what=what)
        return self.density(temperature_c) * nu * 1e-6


def _seireg_dandage(mu0_microreyn: float, b_f: float, grade: str) -> VogelFit:
    """Shigley Table 12-1 row μ = μ0 exp(b/(T_F + 95)) (μ0 in μreyn, b in °F) in SI Vogel form.

    T_F + 95 = 1.8 (T_C + 70.56): a = μ0 · 6894.757 Pa s, b_k = b/1.8, c_c = 70.56.
    """
    return VogelFit(a_pa_s=round(mu0_microreyn * 1e-6 * _REYN_TO_PA_S, 8), b_k=round(b_f / 1.8, 2),
                    c_c=70.56, valid_c=_MONOGRADE_RANGE_C,
                    source=f"Seireg & Dandage fit of {grade}, Shigley, Mechanical Engineering Design, "
                           f"Table 12-1: mu0 = {mu0_microreyn} ureyn, b = {b_f} F")


# Valid range used for the named fits: 20–150 °C. Over it the Vogel fit of SAE 20 and the Walther
# line through the same 40 °C / 100 °C points (docs/validation.md §5) stay within 8 % of each other; at
# 0 °C they differ by 50 %. Turbocharger films run at 80–150 °C.
_MONOGRADE_RANGE_C = (20.0, 150.0)
_MULTIGRADE_RANGE_C = (20.0, 150.0)
# Thermal expansion of mineral and PAO engine oils, ≈ 6.5e-4 1/K (ASTM D1250 tables give
# 6.3e-4 to 7.0e-4 1/K for densities 840–870 kg/m³ at 15 °C).
_EXPANSION_1_K = 6.5e-4

# Product data sheets of the named multigrades: ExxonMobil Asia Pacific product pages, "Properties"
# tab (typical values, ASTM D445 kinematic viscosity, ASTM D4052 density), c. 2012, as archived in
# github.com/khwsab/Documentum, folder AP-English-LCW (file named in each grade's ``source``).
_MOBIL_AP = "ExxonMobil Asia Pacific product page (github.com/khwsab/Documentum AP-English-LCW/"


def _multigrade(grade: str, kv40: float, kv100: float, rho: float, rho_at_c: float, source: str) -> WaltherFit:
    """Walther line of a multigrade through KV40 and KV100 (cSt), density ``rho`` (kg/m³) at ``rho_at_c``."""
    return WaltherFit.through(kv40, kv100, rho, expansion_1_k=_EXPANSION_1_K, reference_temperature_c=rho_at_c,
                              valid_c=_MULTIGRADE_RANGE_C,
                              source=f"{grade}: KV40 {kv40:g} cSt, KV100 {kv100:g} cSt, {rho:g} kg/m3 at "
                                     f"{rho_at_c:g} C; {source}; typical values, low-shear (Newtonian): the "
                                     f"shear thinning of the VI improvers is not modelled")


#: Named grades. SAE monogrades: Seireg–Dandage fits (Shigley Table 12-1; SAE 20 exactly as in
#: docs/validation.md §5). Multigrades: Walther (ASTM D341) lines through the kinematic viscosities
#: at 40 °C and 100 °C, with the density at 15 °C expanding at 6.5e-4 1/K. 15W-40, 10W-30 and 5W-40
#: are the typical values of one named product data sheet each (SAE J300 grades; values in the
#: entry's ``source``). 0W-20, 5W-30 and 10W-40 are representative values of the grade (not one
#: product), within 4 % of named data: Mobil 1 0W-20 44.8 / 8.7 cSt, 0.841 kg/l at 15.6 °C; Mobil
#: Super 2000 5W-30 64 / 10.6 cSt, 0.86 kg/l (same archive); PQIA tests of five SAE 10W-40 oils, May
#: 2016 (pqiadata.org), 96.2–113.0 / 14.42–15.92 cSt. Every multigrade's KV100 lies inside its
#: SAE J300 band and its 150 °C low-shear viscosity above the J300 HTHS minimum of the grade
#: (tests/frbenv/test_oil.py). Valid 20–150 °C; multigrades are shear-thinning (VI improvers), which
#: is not modelled: film viscosities are the low-shear values.
GRADES: dict[str, VogelFit | WaltherFit] = {
    "SAE10": _seireg_dandage(0.0158, 1157.5, "SAE 10"),
    # docs/validation.md §5: 9.377e-5 · exp(706.44 / (T + 70.56)) Pa s
    "SAE20": _seireg_dandage(0.0136, 1271.6, "SAE 20"),
    "SAE30": _seireg_dandage(0.0141, 1360.0, "SAE 30"),
    "SAE40": _seireg_dandage(0.0121, 1474.4, "SAE 40"),
    "SAE50": _seireg_dandage(0.0170, 1509.6, "SAE 50"),
    "SAE60": _seireg_dandage(0.0187, 1564.0, "SAE 60"),
    # typical 0W-20 (synthetic, VI ≈ 170): KV40 = 45.0 cSt, KV100 = 8.6 cSt, 845 kg/m³ at 15 °C
    "0W-20": WaltherFit.through(45.0, 8.6, 845.0, expansion_1_k=_EXPANSION_1_K,
                                valid_c=_MULTIGRADE_RANGE_C,
                                source="typical 0W-20: KV40 45.0 cSt, KV100 8.6 cSt, 845 kg/m3 at 15 C"),
    # typical 5W-30 (VI ≈ 165): KV40 = 64.0 cSt, KV100 = 11.0 cSt, 855 kg/m³ at 15 °C
    "5W-30": WaltherFit.through(64.0, 11.0, 855.0, expansion_1_k=_EXPANSION_1_K,
                                valid_c=_MULTIGRADE_RANGE_C,
                                source="typical 5W-30: KV40 64.0 cSt, KV100 11.0 cSt, 855 kg/m3 at 15 C"),
    # typical 10W-40 (VI ≈ 150): KV40 = 100.0 cSt, KV100 = 14.5 cSt, 868 kg/m³ at 15 °C
    "10W-40": WaltherFit.through(100.0, 14.5, 868.0, expansion_1_k=_EXPANSION_1_K,
                                 valid_c=_MULTIGRADE_RANGE_C,
                                 source="typical 10W-40: KV40 100.0 cSt, KV100 14.5 cSt, 868 kg/m3 at 15 C"),
    # Mobil Delvac MX ESP 15W-40 (heavy-duty diesel, API CJ-4): HTHS 4.3 mPa s
    "15W-40": _multigrade("15W-40", 114.0, 15.0, 876.0, 15.0,
                          "Mobil Delvac MX ESP 15W-40, " + _MOBIL_AP
                          + "heavydutyoils_au_engine-oil-products_mobil-delvac-mx-esp-15w40.aspx)"),
    # Mobil 1 10W-30 (API SN, ILSAC GF-5): VI 146, HTHS 3.0 mPa s; density given at 15.6 °C (60 °F)
    "10W-30": _multigrade("10W-30", 63.2, 10.1, 859.0, 15.6,
                          "Mobil 1 10W-30, " + _MOBIL_AP + "carengineoils_au_products_mobil-1-10w30.aspx)"),
    # Mobil Super 3000 X2 5W-40 (API SN, ACEA A3/B4): VI 174, HTHS 3.7 mPa s
    "5W-40": _multigrade("5W-40", 83.0, 14.0, 860.0, 15.0,
                         "Mobil Super 3000 X2 5W-40, " + _MOBIL_AP
                         + "carengineoils_au_products_mobil-super-3000-x2-5w40.aspx)"),
}


def _finite(table: str, d: Any, key: str) -> float:
    try:
        v = d[key]
    except (KeyError, TypeError):
        raise ValueError(f"oil.{table}: missing field {key!r}") from None
    return real(v, f"oil.{table}.{key}")


def viscosity_model(oil) -> VogelFit | WaltherFit:
    """The viscosity fit of ``oil`` (a named grade or the oil's own coefficients).

    Parameters
    ----------
    oil : Oil or mapping
        Exactly one of ``grade`` (`GRADES`), ``vogel``, ``walther``.

    Returns
    -------
    VogelFit or WaltherFit

    Raises
    ------
    ValueError
        Not exactly one of them, an unknown grade, or non-positive coefficients.
    TypeError
        ``grade`` is not a string.
    """
    given = {k: getattr(oil, k, None) for k in ("grade", "vogel", "walther")}
    given = {k: v for k, v in given.items() if v is not None}
    if len(given) != 1:
        raise ValueError(f"oil: give exactly one of 'grade', 'vogel', 'walther' "
                         f"(got {sorted(given) or 'none'})")
    if "grade" in given:
        grade = given["grade"]
        if not isinstance(grade, str):
            raise TypeError(f"oil.grade must be a string, got {type(grade).__name__}")
        if grade not in GRADES:
            raise ValueError(f"oil.grade: unknown grade {grade!r} (known: {', '.join(GRADES)})")
        return GRADES[grade]
    if "vogel" in given:
        v = given["vogel"]
        a, b, c = (_finite("vogel", v, k) for k in ("a_pa_s", "b_k", "c_c"))
        if a <= 0.0 or b <= 0.0:
            raise ValueError(f"oil.vogel: a_pa_s and b_k must be > 0, got a_pa_s={a!r}, b_k={b!r}")
        return VogelFit(a_pa_s=a, b_k=b, c_c=c, source="user Vogel coefficients")
    w = given["walther"]
    a, b, rho = (_finite("walther", w, k) for k in ("a", "b", "density_kg_m3"))
    if b <= 0.0 or rho <= 0.0:
        raise ValueError(f"oil.walther: b and density_kg_m3 must be > 0, got b={b!r}, "
                         f"density_kg_m3={rho!r}")
    return WaltherFit(a=a, b=b, density_kg_m3=rho, source="user Walther coefficients")


def _name(oil) -> str:
    g = getattr(oil, "grade", None)
    return f"oil grade {g!r}" if g is not None else "oil"


def viscosity_pa_s(oil, temperature_c):
    """Dynamic viscosity of ``oil`` at ``temperature_c``.

    Parameters
    ----------
    oil : frbenv.model.design.Oil or any object with its fields
        Exactly one of ``grade``, ``vogel``, ``walther`` set.
    temperature_c : float or array_like
        Temperature, °C.

    Returns
    -------
    float or numpy.ndarray
        Viscosity, Pa s (float for a scalar temperature).

    Warns
    -----
    OilTemperatureWarning
        A temperature is outside the valid range of a named grade's fit.

    References
    ----------
    Shigley, Mechanical Engineering Design, Table 12-1; ASTM D341; docs/validation.md §5.
    """
    return viscosity_model(oil).viscosity_pa_s(temperature_c, what=_name(oil))


def film_temperatures_c(oil) -> tuple[float, float]:
    """(inner, outer) film temperatures, °C: inlet + the design's temperature rises.

    Parameters
    ----------
    oil : Oil

    Returns
    -------
    (float, float)
        Inner and outer film temperatures, °C.
    """
    t_in = _finite_attr(oil, "inlet_temperature_c")
    rise_i = _finite_attr(oil, "inner_film_temperature_rise_k", default=0.0)
    rise_o = _finite_attr(oil, "outer_film_temperature_rise_k", default=0.0)
    return t_in + rise_i, t_in + rise_o


def _finite_attr(oil, name, default=None):
    v = getattr(oil, name, default)
    if v is None:
        raise ValueError(f"oil: missing field {name!r}")
    return real(v, f"oil.{name}")


def film_viscosities_pa_s(oil) -> tuple[float, float]:
    """(μ_inner, μ_outer) in Pa s at the film temperatures (inlet + rises).

    Parameters
    ----------
    oil : Oil

    Returns
    -------
    (float, float)
        Inner and outer film viscosities, Pa s.

    Warns
    -----
    OilTemperatureWarning
        A film temperature is outside the fit's range.

    Examples
    --------
    >>> from frbenv import load_design
    >>> oil = load_design().oil                         # SAE 20 at 105 °C, films 20 K and 10 K warmer
    >>> film_temperatures_c(oil)
    (125.0, 115.0)
    >>> [round(mu * 1e3, 2) for mu in film_viscosities_pa_s(oil)]      # mPa s
    [3.47, 4.22]
    """
    model = viscosity_model(oil)
    t_i, t_o = film_temperatures_c(oil)
    what = _name(oil)
    return (model.viscosity_pa_s(t_i, what=f"{what}, inner film"),
            model.viscosity_pa_s(t_o, what=f"{what}, outer film"))
