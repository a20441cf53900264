"""Oil viscosity: docs/validation.md §5 values, grade fits against SAE J300, warnings and bad input."""
import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from frbenv.model.design import Oil
from frbenv.model.oil import (GRADES, OilTemperatureWarning, WaltherFit, film_temperatures_c,
                        film_viscosities_pa_s, viscosity_model, viscosity_pa_s)


def oil(**kw):
    base = dict(grade=None, vogel=None, walther=None, inlet_temperature_c=105.0,
                inner_film_temperature_rise_k=20.0, outer_film_temperature_rise_k=10.0)
    base.update(kw)
    return SimpleNamespace(**base)


@pytest.mark.parametrize("t_c, mpa_s, tol", [(40, 55.9, 0.05), (100, 5.90, 0.005), (105, 5.24, 0.005),
                                             (120, 3.82, 0.005)])
def test_sae20_vogel_values(t_c, mpa_s, tol):
    """docs/validation.md §5: SAE 20 (Seireg–Dandage, Shigley Table 12-1) μ = 55.9, 5.90, 5.24, 3.82 mPa s
    at 40, 100, 105, 120 °C, to the printed digits."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert viscosity_pa_s(oil(grade="SAE20"), t_c) * 1e3 == pytest.approx(mpa_s, abs=tol)


def test_sae20_is_the_validation_fit():
    """docs/validation.md §5 coefficients exactly: 9.377e-5 · exp(706.44/(T + 70.56)) Pa s."""
    m = GRADES["SAE20"]
    assert (m.a_pa_s, m.b_k, m.c_c) == (9.377e-5, 706.44, 70.56)


def test_explicit_vogel_equals_formula():
    """A design's own Vogel table: μ = a·exp(b/(T + c))."""
    v = {"a_pa_s": 1.2e-4, "b_k": 800.0, "c_c": 90.0}
    assert viscosity_pa_s(oil(vogel=v), 77.0) == pytest.approx(1.2e-4 * math.exp(800.0 / 167.0), rel=1e-14)


def test_walther_line_of_validation_through_the_same_points():
    """docs/validation.md §5: log10 log10(ν + 0.7) = 10.5729 − 4.1319 log10(T/K) passes through the Vogel
    fit at 40 °C and 100 °C; with ρ = 850 kg/m³ (implied, not printed) μ = 55.9 and 5.90 mPa s."""
    w = oil(walther={"a": 10.5729, "b": 4.1319, "density_kg_m3": 850.0})
    assert viscosity_pa_s(w, 40.0) * 1e3 == pytest.approx(55.9, abs=0.05)
    assert viscosity_pa_s(w, 100.0) * 1e3 == pytest.approx(5.90, abs=0.005)
    # and the kinematic form itself: ν(100 °C) = 10^(10^(a − b log10 373.15)) − 0.7
    nu = 10 ** (10 ** (10.5729 - 4.1319 * math.log10(373.15))) - 0.7
    assert viscosity_pa_s(w, 100.0) == pytest.approx(850.0 * nu * 1e-6, rel=1e-13)


def test_walther_through_two_points():
    """WaltherFit.through reproduces the two kinematic viscosities it was built from."""
    f = WaltherFit.through(64.0, 11.0, 850.0)
    assert f.kinematic_viscosity_cst(40.0) == pytest.approx(64.0, rel=1e-12)
    assert f.kinematic_viscosity_cst(100.0) == pytest.approx(11.0, rel=1e-12)


def test_required_grade_names():
    """The design loader validates ``grade`` against these keys."""
    assert {"SAE20", "SAE30", "SAE40", "0W-20", "5W-30", "10W-40"} <= set(GRADES)
    assert all(m.source for m in GRADES.values())


@pytest.mark.parametrize("grade, lo, hi", [("SAE20", 5.6, 9.3), ("SAE30", 9.3, 12.5), ("SAE50", 16.3, 21.9),
                                           ("SAE60", 21.9, 26.1)])
def test_monograde_kv100_in_j300_band(grade, lo, hi):
    """SAE J300 kinematic viscosity bands at 100 °C (SAE 20 band as quoted in docs/validation.md §5; the
    2013+ edition starts it at 6.9) for the Seireg–Dandage fits, with a 100 °C density of 830–860
    kg/m³. (The SAE 40 fit gives 11.8–12.2 cSt, just under its 12.5 cSt band: a known property of
    the 1982 fit, not tested.)"""
    mu = viscosity_pa_s(oil(grade=grade), 100.0)
    for rho in (830.0, 860.0):
        assert lo <= mu / rho * 1e6 < hi


@pytest.mark.parametrize("grade, kv40, kv100, band, hths", [
    ("0W-20", 45.0, 8.6, (6.9, 9.3), 2.6), ("5W-30", 64.0, 11.0, (9.3, 12.5), 2.9),
    ("10W-40", 100.0, 14.5, (12.5, 16.3), 2.9)])
def test_multigrades(grade, kv40, kv100, band, hths):
    """Multigrade Walther lines: through their KV40/KV100 (cSt), KV100 inside the SAE J300 band, and
    the low-shear viscosity at 150 °C above the J300 HTHS minimum (mPa s) of the grade."""
    m = GRADES[grade]
    assert m.kinematic_viscosity_cst(40.0) == pytest.approx(kv40, rel=1e-12)
    assert m.kinematic_viscosity_cst(100.0) == pytest.approx(kv100, rel=1e-12)
    assert band[0] <= m.kinematic_viscosity_cst(100.0) < band[1]
    assert viscosity_pa_s(oil(grade=grade), 150.0) * 1e3 > hths
    # μ = ρ(T) ν(T) with the density expanding from its 15 °C value
    assert viscosity_pa_s(oil(grade=grade), 100.0) == pytest.approx(
        m.density_kg_m3 / (1 + m.expansion_1_k * 85.0) * kv100 * 1e-6, rel=1e-12)


def test_grades_ordered_and_decreasing():
    """Higher SAE numbers are thicker, and every fit thins with temperature over 20–150 °C."""
    t = np.linspace(20.0, 150.0, 27)
    mus = [viscosity_pa_s(oil(grade=g), t) for g in ("SAE10", "SAE20", "SAE30", "SAE40", "SAE50", "SAE60")]
    for a, b in zip(mus, mus[1:]):
        assert np.all(b > a)
    for g in GRADES:
        mu = viscosity_pa_s(oil(grade=g), t)
        assert np.all(np.diff(mu) < 0)


def test_array_matches_scalars():
    t = np.array([30.0, 80.0, 125.0])
    o = oil(grade="5W-30")
    arr = viscosity_pa_s(o, t)
    assert isinstance(arr, np.ndarray) and arr.shape == (3,)
    assert arr == pytest.approx([viscosity_pa_s(o, float(x)) for x in t], rel=1e-15)
    assert isinstance(viscosity_pa_s(o, 80.0), float)


def test_film_viscosities_at_inlet_plus_rises():
    """Film temperatures = inlet + the design's rises (baseline: 105 + 20 and 105 + 10 °C)."""
    o = oil(grade="SAE20")
    assert film_temperatures_c(o) == (125.0, 115.0)
    mi, mo = film_viscosities_pa_s(o)
    assert mi == pytest.approx(9.377e-5 * math.exp(706.44 / (125 + 70.56)), rel=1e-14)
    assert mo == pytest.approx(9.377e-5 * math.exp(706.44 / (115 + 70.56)), rel=1e-14)


def test_design_oil_dataclass():
    """Works on frbenv.model.design.Oil as loaded from a design."""
    o = Oil(inlet_temperature_c=90.0, inner_film_temperature_rise_k=15.0, grade="10W-40")
    mi, mo = film_viscosities_pa_s(o)
    assert mi == pytest.approx(viscosity_pa_s(o, 105.0)) and mo == pytest.approx(viscosity_pa_s(o, 90.0))


def test_warns_outside_valid_range():
    """A temperature outside a named fit's range warns (OilTemperatureWarning), inside it is silent."""
    with pytest.warns(OilTemperatureWarning, match="outside the valid range"):
        viscosity_pa_s(oil(grade="SAE30"), 170.0)
    with pytest.warns(OilTemperatureWarning):
        viscosity_pa_s(oil(grade="0W-20"), np.array([0.0, 50.0]))
    with pytest.warns(OilTemperatureWarning, match="inner film"):
        film_viscosities_pa_s(oil(grade="SAE20", inlet_temperature_c=140.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        viscosity_pa_s(oil(grade="SAE30"), 150.0)
        film_viscosities_pa_s(oil(grade="SAE20"))
        viscosity_pa_s(oil(vogel={"a_pa_s": 1e-4, "b_k": 700.0, "c_c": 70.0}), 300.0)  # no known range


@pytest.mark.parametrize("kw, err, match", [
    (dict(), ValueError, "exactly one"),
    (dict(grade="SAE20", vogel={"a_pa_s": 1e-4, "b_k": 700.0, "c_c": 70.0}), ValueError, "exactly one"),
    (dict(grade="SAE 20"), ValueError, "unknown grade"),
    (dict(grade=20), TypeError, "grade"),
    (dict(vogel={"a_pa_s": 1e-4, "b_k": 700.0}), ValueError, "c_c"),
    (dict(vogel={"a_pa_s": -1e-4, "b_k": 700.0, "c_c": 70.0}), ValueError, "a_pa_s"),
    (dict(vogel={"a_pa_s": "x", "b_k": 700.0, "c_c": 70.0}), TypeError, "a_pa_s"),
    (dict(walther={"a": 10.0, "b": 4.0, "density_kg_m3": 0.0}), ValueError, "density_kg_m3"),
])
def test_bad_oil(kw, err, match):
    with pytest.raises(err, match=match):
        viscosity_model(oil(**kw))


def test_bad_temperatures():
    with pytest.raises(ValueError, match="Vogel pole"):
        viscosity_pa_s(oil(grade="SAE20"), -80.0)
    with pytest.raises(ValueError, match="finite"):
        viscosity_pa_s(oil(grade="SAE20"), float("nan"))
    with pytest.raises(ValueError, match="absolute zero"):
        viscosity_pa_s(oil(walther={"a": 10.0, "b": 4.0, "density_kg_m3": 850.0}), -300.0)
    with pytest.raises(ValueError, match="inlet_temperature_c"):
        film_viscosities_pa_s(oil(grade="SAE20", inlet_temperature_c=None))


def test_numbers_go_through_the_one_validator():
    """NumPy scalars are numbers (same value), bools are not: TypeError naming the field."""
    assert viscosity_pa_s(oil(grade="SAE20"), np.float64(100.0)) == viscosity_pa_s(oil(grade="SAE20"), 100.0)
    assert film_temperatures_c(oil(inlet_temperature_c=np.int64(105))) == film_temperatures_c(oil())
    with pytest.raises(TypeError, match="oil.inlet_temperature_c must be a number"):
        film_temperatures_c(oil(inlet_temperature_c=True))
    with pytest.raises(TypeError, match="oil.vogel.b_k must be a number"):
        viscosity_model(oil(vogel={"a_pa_s": 1e-4, "b_k": False, "c_c": 70.0}))
