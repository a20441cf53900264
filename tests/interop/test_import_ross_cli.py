"""``frb import-ross MODULE:FUNCTION``: a ROSS-built rotor becomes a design that frb modal, map and runup
accept; bad input is refused naming the option, without a traceback. Skipped without ROSS unless
FRBENV_REQUIRE_ROSS=1 (the option checks that need no ROSS run anyway)."""
import os
from pathlib import Path

import numpy as np
import pytest

import frbenv
from frbenv.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "ross_rotor.py"
RINGS = ROOT / "examples" / "bearings" / "ross_rings.toml"


def _have_ross() -> bool:
    if os.environ.get("FRBENV_REQUIRE_ROSS") == "1":
        return True                      # and a missing ROSS fails the tests that need it
    try:
        import ross  # noqa: F401
    except ImportError:
        return False
    return True


needs_ross = pytest.mark.skipif(not _have_ross(), reason="ROSS is the [ross] extra")


def _run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@needs_ross
def test_a_ross_rotor_becomes_a_design_that_frb_runs(tmp_path, capsys):
    out = tmp_path / "tutorial.toml"
    code, stdout, err = _run(capsys, "import-ross", f"{EXAMPLE}:build_rotor", "--bearings", RINGS, "--out", out)
    assert code == 0, err
    assert f"wrote {out}" in stdout
    d = frbenv.load_design(out)
    assert [(b.name, b.type, b.node) for b in d.bearings] == [("drive_end", "floating_ring", 0),
                                                              ("free_end", "floating_ring", 6)]
    assert len(d.shaft) == 6 and [k.node for k in d.disks] == [2, 4] and d.max_speed_rpm == 6000
    assert d.disks[0].mass_kg == pytest.approx(np.pi / 4 * (0.28**2 - 0.05**2) * 0.07 * 7810, rel=1e-12)
    code, stdout, err = _run(capsys, "modal", out, "--speed-rpm", 6000, "--json")
    assert code == 0, err
    code, _, err = _run(capsys, "map", out, "--grid", 3, "--quiet", "--out", tmp_path / "map")
    assert code == 0, err
    assert (tmp_path / "map" / "logdec_map.json").is_file()
    code, _, err = _run(capsys, "runup", out, "--start-rpm", 3000, "--duration-s", 0.1, "--quiet",
                        "--out", tmp_path / "runup")
    assert code == 0, err
    assert (tmp_path / "runup" / "runup.npz").is_file()


@needs_ross
def test_a_dotted_module_and_ring_nodes_from_the_command_line(tmp_path, capsys, monkeypatch):
    (tmp_path / "my_rotors.py").write_text(
        "import importlib.util\n"
        f"spec = importlib.util.spec_from_file_location('ex', {str(EXAMPLE)!r})\n"
        "ex = importlib.util.module_from_spec(spec); spec.loader.exec_module(ex)\n"
        "def tutorial():\n    return ex.build_rotor()\n")
    monkeypatch.chdir(tmp_path)
    code, _, err = _run(capsys, "import-ross", "my_rotors:tutorial", "--bearings", RINGS, "--ring", "free_end=5",
                        "--name", "moved", "--out", "moved.toml")
    assert code == 0, err
    d = frbenv.load_design(tmp_path / "moved.toml")
    # the ring moved to node 5; ROSS's own constant bearing on node 6 stays, as a linear bearing
    assert d.name == "moved"
    assert [(b.type, b.node) for b in d.bearings] == [("floating_ring", 0), ("floating_ring", 5), ("linear", 6)]
    code, _, err = _run(capsys, "import-ross", "my_rotors:tutorial", "--bearings", RINGS, "--out", "moved.toml")
    assert code == 2 and "--overwrite" in err


@pytest.mark.parametrize("argv, says", [
    (["nocolon", "--out", "{tmp}/x.toml"], "MODULE:FUNCTION must name a module and a function"),
    (["{example}:build_rotor", "--out", "{tmp}/x.txt"], "--out must be a .toml file"),
    (["{example}:build_rotor", "--out", "{tmp}/nofolder/x.toml"], "does not exist"),
    (["{example}:build_rotor", "--bearings", "{tmp}/none.toml", "--out", "{tmp}/x.toml"], "--bearings"),
    (["{example}:build_rotor", "--bearings", "{rings}", "--ring", "drive_end", "--out", "{tmp}/x.toml"],
     "--ring must be NAME=NODE"),
    (["{example}:build_rotor", "--bearings", "{rings}", "--ring", "nope=3", "--out", "{tmp}/x.toml"],
     "no bearing 'nope'"),
    (["{example}:build_rotor", "--bearings", "{tmp}/extra.toml", "--out", "{tmp}/x.toml"], "unknown key(s) ['shaft']"),
])
def test_bad_options_are_refused_by_name(argv, says, tmp_path, capsys):
    (tmp_path / "extra.toml").write_text("[[shaft]]\nlength_m = 0.1\nouter_diameter_m = 0.01\n")
    argv = [a.format(tmp=tmp_path, example=EXAMPLE, rings=RINGS) for a in argv]
    code, _, err = _run(capsys, "import-ross", *argv)
    assert code == 2 and says in err and "Traceback" not in err, err
    assert err.startswith("frb import-ross: error:")


@needs_ross
@pytest.mark.parametrize("body, target, says", [
    ("def make():\n    return 42\n", "make", "returned int, not a ross.Rotor"),
    ("def make():\n    raise RuntimeError('boom')\n", "make", "the function raised RuntimeError: boom"),
    ("raise ValueError('at import')\n", "make", "raised ValueError: at import"),
    ("def make():\n    pass\n", "other", "has no function 'other'"),
    ("import ross\ndef make():\n    s = ross.Material(name='s', rho=7800, E=2e11, Poisson=0.3)\n"
     "    sh = [ross.ShaftElement(L=0.1, idl=0, odl=0.02, material=s) for _ in range(2)]\n"
     "    return ross.Rotor(sh, [], [ross.BearingElement(n=0, kxx=[1e6, 2e6], cxx=[1, 2], tag='tp', "
     "**{('frequency' if ross.__version__.startswith('2') else 'speed'): [1.0, 2.0]})], max_w=1000)\n",
     "make", "'tp' at node 0 has speed-dependent coefficients"),
])
def test_a_bad_module_is_refused_with_what_went_wrong(body, target, says, tmp_path, capsys):
    path = tmp_path / "rotor_mod.py"
    path.write_text(body)
    code, _, err = _run(capsys, "import-ross", f"{path}:{target}", "--out", tmp_path / "x.toml")
    assert code == 2 and says in err and "Traceback" not in err, err
    assert not (tmp_path / "x.toml").exists()


@needs_ross
def test_a_bearing_field_error_names_the_field(tmp_path, capsys):
    bad = RINGS.read_text().replace("inner_clearance_m = 50e-6", "inner_clearance_m = -50e-6", 1)
    (tmp_path / "bad.toml").write_text(bad)
    code, _, err = _run(capsys, "import-ross", f"{EXAMPLE}:build_rotor", "--bearings", tmp_path / "bad.toml",
                        "--out", tmp_path / "x.toml")
    assert code == 2 and "'drive_end'" in err and "inner_clearance_m" in err and "Traceback" not in err, err


def test_the_help_says_the_module_is_imported_and_run_and_nothing_unpickled(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["import-ross", "--help"])
    assert exc.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "IMPORTS AND RUNS that module" in text and "Nothing is unpickled" in text
    assert "name only code you trust" in text
