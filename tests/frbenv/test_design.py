"""Design files: round trip, clearance multipliers and one test per validation rule."""
import dataclasses
import tomllib
from pathlib import Path

import pytest

import frbenv
from frbenv.model.design import DesignError, FloatingRingBearing, load_design, parse_design

def baseline_data() -> dict:
    return tomllib.loads(load_design().to_toml())


def test_embedded_baseline_has_the_defining_numbers_of_the_reference_rotor():
    """frbenv/data/baseline.toml against the numbers of the baseline turbocharger as it was
    specified for this project (the reconstructed rotor of Tian et al.): 16 elements over 117 mm,
    nine disks of 731 g, two identical rings at nodes 6 and 11 (R = 4.5 mm, c_i = 15 µm,
    c_o = 45 µm, L_i = 5 mm, L_o = 5.625 mm, R_o = 8.1 mm), SAE 20 at 105 °C and 2 bar with
    rises of 20/10 K, four unbalances and four stations. Any edit of the embedded file fails here."""
    embedded = load_design()
    assert embedded.name == "baseline turbocharger"
    assert embedded.max_speed_rpm == 220000
    assert len(embedded.shaft) == 16 and len(embedded.disks) == 9
    assert sum(e.length_m for e in embedded.shaft) == pytest.approx(0.117, abs=1e-12)
    assert sum(k.mass_kg for k in embedded.disks) == pytest.approx(0.731, abs=1e-12)
    for frb, node in zip(embedded.bearings, (6, 11)):
        assert isinstance(frb, FloatingRingBearing)
        assert (frb.node, frb.journal_radius_m, frb.inner_clearance_m, frb.outer_clearance_m, frb.inner_length_m,
                frb.outer_length_m, frb.ring_outer_radius_m) == (node, 0.0045, 1.5e-05, 4.5e-05, 0.005, 0.005625,
                                                                 0.0081)
        assert frb.ring_mass == 7.053881e-03
    oil = embedded.oil
    assert (oil.grade, oil.inlet_temperature_c, oil.inlet_pressure_pa, oil.inner_film_temperature_rise_k,
            oil.outer_film_temperature_rise_k) == ("SAE20", 105.0, 200000.0, 20.0, 10.0)
    assert [(u.node, u.magnitude_kgm, u.phase_deg) for u in embedded.unbalance] == [
        (0, 5e-08, 0.0), (3, 5e-08, 90.0), (13, 1e-07, 180.0), (16, 1e-07, 270.0)]
    assert embedded.stations == {"compressor_nose": 0, "compressor_bearing": 6, "turbine_bearing": 11,
                                 "turbine_nose": 16}


def test_ring_mass_from_geometry_matches_baseline_values():
    """Baseline ring: bronze 8800 kg/m³, bore = journal radius, width = outer length."""
    frb = load_design().bearings[0]
    geo = dataclasses.replace(frb, ring_mass_kg=None, ring_polar_inertia_kgm2=None)
    assert geo.ring_mass == pytest.approx(frb.ring_mass, rel=1e-6)
    assert geo.ring_polar_inertia == pytest.approx(frb.ring_polar_inertia, rel=1e-6)


def test_load_save_load_is_identical(tmp_path):
    d1 = load_design()
    path = tmp_path / "b.toml"
    d1.to_toml(path)
    d2 = load_design(path)
    assert d2 == d1
    d2.to_toml(tmp_path / "c.toml")
    assert (tmp_path / "c.toml").read_text() == path.read_text()
    assert d2.hash == d1.hash


def test_with_clearances_multiplies_both_bearings_and_keeps_nominal_untouched():
    d = load_design()
    v = d.with_clearances(inner=1.2, outer=0.9)
    for b0, b1 in zip(d.bearings, v.bearings):
        assert b1.inner_clearance_m == pytest.approx(1.2 * b0.inner_clearance_m, rel=1e-15)
        assert b1.outer_clearance_m == pytest.approx(0.9 * b0.outer_clearance_m, rel=1e-15)
    assert d.bearings[0].inner_clearance_m == 1.5e-05
    assert v.hash != d.hash


def test_with_clearances_per_bearing():
    d = load_design()
    v = d.with_clearances(inner=1.5, bearing="turbine_side")
    assert v.bearings[0] == d.bearings[0]
    assert v.bearings[1].inner_clearance_m == pytest.approx(1.5 * 1.5e-05)
    assert d.with_clearances(outer=2.0, bearing=0).bearings[0].outer_clearance_m == pytest.approx(9e-05)
    with pytest.raises(ValueError, match="no bearing 'nope'"):
        d.with_clearances(inner=1.1, bearing="nope")
    with pytest.raises(ValueError, match="inner must be > 0"):
        d.with_clearances(inner=-1.0)


def test_public_api_names():
    assert frbenv.load_design is load_design
    assert isinstance(frbenv.__version__, str)


# --------------------------------------------------------------------------------------------
# validation: one rule per test, each checks file, table, index and field in the message
# --------------------------------------------------------------------------------------------
def _write(tmp_path, data, name="bad.toml") -> Path:
    from frbenv.model.design import dumps_toml
    p = tmp_path / name
    p.write_text(dumps_toml(data))
    return p


def _expect(tmp_path, data, *fragments):
    p = _write(tmp_path, data)
    with pytest.raises(DesignError) as info:
        load_design(p)
    msg = str(info.value)
    assert str(p) in msg
    for frag in fragments:
        assert frag in msg, msg


def test_unknown_top_level_key(tmp_path):
    d = baseline_data()
    d["max_sped_rpm"] = 1.0
    _expect(tmp_path, d, "top level", "unknown field 'max_sped_rpm'")


def test_unknown_key_in_bearing(tmp_path):
    d = baseline_data()
    d["bearing"][1]["inner_clearence_m"] = 1e-5
    _expect(tmp_path, d, "[[bearing]] #1 'turbine_side'", "unknown field 'inner_clearence_m'")


def test_missing_field(tmp_path):
    d = baseline_data()
    del d["shaft"][3]["outer_diameter_m"]
    _expect(tmp_path, d, "[[shaft]] #3", "missing field 'outer_diameter_m'")


def test_missing_top_level_table(tmp_path):
    d = baseline_data()
    del d["material"]
    _expect(tmp_path, d, "top level", "missing field 'material'")


def test_wrong_type(tmp_path):
    d = baseline_data()
    d["disk"][2]["mass_kg"] = "heavy"
    _expect(tmp_path, d, "[[disk]] #2", "'mass_kg' must be a number", "str")


def test_integer_node_required(tmp_path):
    d = baseline_data()
    d["disk"][0]["node"] = 1.5
    _expect(tmp_path, d, "[[disk]] #0", "'node' must be an integer")


def test_negative_length(tmp_path):
    d = baseline_data()
    d["shaft"][5]["length_m"] = -0.006
    _expect(tmp_path, d, "[[shaft]] #5", "'length_m' must be > 0", "-0.006")


def test_zero_clearance(tmp_path):
    d = baseline_data()
    d["bearing"][0]["outer_clearance_m"] = 0.0
    _expect(tmp_path, d, "[[bearing]] #0 'compressor_side'", "'outer_clearance_m' must be > 0")


def test_inner_diameter_not_below_outer(tmp_path):
    d = baseline_data()
    d["shaft"][2]["inner_diameter_m"] = 0.006
    _expect(tmp_path, d, "[[shaft]] #2", "'inner_diameter_m'", "smaller than outer_diameter_m")


def test_node_outside_shaft(tmp_path):
    d = baseline_data()
    d["unbalance"][3]["node"] = 17
    _expect(tmp_path, d, "[[unbalance]] #3", "'node' = 17 outside the shaft (nodes 0..16)")


def test_bearing_node_outside_shaft(tmp_path):
    d = baseline_data()
    d["bearing"][1]["node"] = -1
    _expect(tmp_path, d, "[[bearing]] #1 'turbine_side'", "outside the shaft")


def test_two_bearings_on_one_node(tmp_path):
    d = baseline_data()
    d["bearing"][1]["node"] = 6
    _expect(tmp_path, d, "[[bearing]] #1 'turbine_side'", "'node' = 6", "already sits on this node")


def test_duplicate_bearing_name(tmp_path):
    d = baseline_data()
    d["bearing"][1]["name"] = "compressor_side"
    _expect(tmp_path, d, "[[bearing]] #1", "repeats bearing #0")


def test_unknown_bearing_type(tmp_path):
    d = baseline_data()
    d["bearing"][0]["type"] = "ball"
    _expect(tmp_path, d, "[[bearing]] #0", "'type' must be 'floating_ring', 'plain_journal' or 'linear'")


def test_ring_outer_radius_must_exceed_bore(tmp_path):
    d = baseline_data()
    d["bearing"][0]["ring_outer_radius_m"] = 0.0045
    _expect(tmp_path, d, "[[bearing]] #0", "'ring_outer_radius_m' must exceed")


def test_clearance_not_a_film(tmp_path):
    d = baseline_data()
    d["bearing"][0]["inner_clearance_m"] = 1.5e-3
    _expect(tmp_path, d, "[[bearing]] #0", "'inner_clearance_m'", "not a film clearance")


def test_linear_bearing_matrix_shape(tmp_path):
    d = baseline_data()
    d["bearing"][1] = {"type": "linear", "name": "tb", "node": 11, "stiffness_n_m": [1e6, 1e6]}
    _expect(tmp_path, d, "[[bearing]] #1 'tb'", "'stiffness_n_m' must be a 2x2 array")


def test_oil_required_with_floating_rings(tmp_path):
    d = baseline_data()
    del d["oil"]
    _expect(tmp_path, d, "[oil]", "required when the design has a fluid-film bearing")


def test_oil_unknown_grade(tmp_path):
    d = baseline_data()
    d["oil"]["grade"] = "SAE99"
    _expect(tmp_path, d, "[oil]", "unknown oil grade 'SAE99'")


def test_oil_two_viscosity_models(tmp_path):
    d = baseline_data()
    d["oil"]["vogel"] = {"a_pa_s": 9.377e-5, "b_k": 706.44, "c_c": 70.56}
    _expect(tmp_path, d, "[oil]", "exactly one of 'grade', 'vogel', 'walther'")


def test_oil_vogel_missing_coefficient(tmp_path):
    d = baseline_data()
    del d["oil"]["grade"]
    d["oil"]["vogel"] = {"a_pa_s": 9.377e-5, "b_k": 706.44}
    _expect(tmp_path, d, "[oil.vogel]", "missing field 'c_c'")


def test_poisson_ratio_range(tmp_path):
    d = baseline_data()
    d["material"]["poisson_ratio"] = 0.6
    _expect(tmp_path, d, "[material]", "'poisson_ratio' must lie in (-1, 0.5)")


def test_station_outside_shaft(tmp_path):
    d = baseline_data()
    d["stations"]["probe"] = 40
    _expect(tmp_path, d, "[stations] 'probe'", "outside the shaft")


def test_non_finite_value(tmp_path):
    d = baseline_data()
    p = _write(tmp_path, d)
    p.write_text(p.read_text().replace("max_speed_rpm = 220000.0", "max_speed_rpm = nan"))
    with pytest.raises(DesignError, match="'max_speed_rpm' must be finite"):
        load_design(p)


def test_invalid_toml_syntax(tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text("name = \n")
    with pytest.raises(DesignError, match="broken.toml: not valid TOML"):
        load_design(p)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="design file not found"):
        load_design(tmp_path / "nope.toml")


def test_replace_bearing_revalidates():
    d = load_design()
    with pytest.raises(DesignError, match="'inner_length_m' must be > 0"):
        d.replace_bearing("compressor_side", inner_length_m=-1.0)
    assert d.replace_bearing("compressor_side", inner_length_m=6e-3).bearings[0].inner_length_m == 6e-3


def test_parse_design_source_in_message():
    data = baseline_data()
    data["shaft"] = []
    with pytest.raises(DesignError, match="mine.toml: \\[\\[shaft\\]\\]: at least one shaft element"):
        parse_design(data, source="mine.toml")


def test_with_clearances_refuses_multipliers_that_leave_the_film_regime():
    """Issue 16: ``with_clearances(inner=1000)`` was accepted (a 15 mm "film" in a 4.5 mm journal)."""
    d = load_design()
    with pytest.raises(DesignError, match=r"compressor_side' inner clearance .* not a film clearance"):
        d.with_clearances(inner=1000)
    with pytest.raises(DesignError, match=r"outer clearance .* not a film clearance"):
        d.with_clearances(outer=11.0)
    for bad, kind in ((True, TypeError), (float("nan"), ValueError), (0.0, ValueError), (-1.0, ValueError),
                      ("1.2", TypeError)):
        with pytest.raises(kind, match="clearance multiplier inner"):
            d.with_clearances(inner=bad)


def test_with_clearances_takes_numpy_scalars():
    """Issue 16: ``np.float32(1.1)`` was refused; NumPy floats and integers are numbers."""
    import numpy as np
    d = load_design()
    assert d.with_clearances(np.float64(1.1), np.int64(1)) == d.with_clearances(1.1, 1.0)
    b = d.with_clearances(np.float32(1.1)).bearings[0]
    assert b.inner_clearance_m == pytest.approx(1.1 * 15e-6, rel=1e-7)


def test_non_utf8_design_file_is_named_in_the_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes('name = "Kühler"\n'.encode("latin-1"))
    with pytest.raises(DesignError, match=r"latin1.toml: not a UTF-8 text file"):
        load_design(path)


def test_a_folder_is_not_a_design_file(tmp_path):
    with pytest.raises(DesignError, match="is a folder, not a design file"):
        load_design(tmp_path)
