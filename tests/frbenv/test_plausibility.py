"""Plausibility checks of the design file: realistic slips that parse as numbers (a bearing in mm,
an inner clearance in µm typed as metres, an inertia ×1000, an oil inlet at 373 °C, a top speed in
krpm), each an error that names the field, the value and the rule."""
import copy

import pytest

import frbenv
from frbenv.model.design import parse_design
from frbenv.model.errors import DesignError

BASE = frbenv.load_design().to_dict()


def _with(change):
    d = copy.deepcopy(BASE)
    change(d)
    return d


def _frb(d):
    return next(b for b in d["bearing"] if b.get("type", "floating_ring") == "floating_ring")


@pytest.mark.parametrize("slip, field, words", [
    (lambda d: _frb(d).update(journal_radius_m=_frb(d)["journal_radius_m"] * 1000,
                              ring_outer_radius_m=_frb(d)["ring_outer_radius_m"] * 1000),
     "journal_radius_m", "radius in mm"),
    (lambda d: _frb(d).update(inner_clearance_m=18.0), "inner_clearance_m", "not a film clearance"),
    (lambda d: d["disk"][3].update(polar_inertia_kgm2=d["disk"][3]["polar_inertia_kgm2"] * 1000),
     "polar_inertia_kgm2", "radius of gyration"),
    (lambda d: d["oil"].update(inlet_temperature_c=373.0), "inlet_temperature_c", "viscosity fit"),
    (lambda d: d.update(max_speed_rpm=150.0), "max_speed_rpm", "krpm typed as rpm"),
])
def test_a_realistic_slip_is_an_error_naming_field_value_and_rule(slip, field, words):
    with pytest.raises(DesignError) as err:
        parse_design(_with(slip), source="my.toml")
    msg = str(err.value)
    assert msg.startswith("my.toml: ") and field in msg and words in msg


def test_an_inertia_x1000_of_a_small_wheel_is_caught():
    """The compressor wheel of a commercial-vehicle rotor: 0.28 kg; its polar inertia ×1000 puts the
    radius of gyration at about 1 m on a 12 mm shaft."""
    def slip(d):
        d["disk"][0].update(mass_kg=0.28, polar_inertia_kgm2=1.4e-4 * 1000)
    with pytest.raises(DesignError, match="polar_inertia_kgm2"):
        parse_design(_with(slip))


def test_the_embedded_design_and_the_examples_are_plausible():
    import pathlib
    for p in sorted(pathlib.Path(__file__).parents[2].joinpath("examples").glob("*.toml")):
        frbenv.load_design(p)
    parse_design(copy.deepcopy(BASE))


def test_a_design_without_stations_is_told_what_to_add(tmp_path, capsys):
    from frbenv.cli import main
    d = copy.deepcopy(BASE)
    d.pop("stations", None)
    p = tmp_path / "no_stations.toml"
    parse_design(d).to_toml(p)
    assert main(["runup", str(p), "--start-rpm", "50000", "--stop-rpm", "50000", "--duration-s", "0.001",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "[stations]" in err and "compressor_nose = 0" in err
