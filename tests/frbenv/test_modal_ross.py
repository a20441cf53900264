"""Agreement with ROSS (docs/validation.md §7) on a rotor with cross-coupled linear bearings.

Reference values in tests/frbenv/data/ross_reference.json were produced with ROSS 2.3.0
(ross-rotordynamics, in its own venv, not a dependency) by benchmarks/ross_reference.py from
tests/frbenv/data/ross_linear_rotor.toml: Rotor.run_modal(speed, num_modes=2*ndof, sparse=False),
Cowper shear, rotary inertia and gyroscopics on, hollow elements 12–15. Required: frequencies
≤ 0.1 %, log dec ≤ 1e-3 absolute; a correct model reaches ~1e-9, a solid-section shear factor on
the hollow elements alone already misses by 0.13 %, so the tolerances below are tight.
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from frbenv.model.design import load_design
from frbenv.linear import modal
from frbenv.rotor import assemble, static_deflection

DATA = Path(__file__).parent / "data"
REF = json.loads((DATA / "ross_reference.json").read_text())
DESIGN = load_design(DATA / "ross_linear_rotor.toml")


def test_mass_matches_ross():
    assert assemble(DESIGN).mass_kg == pytest.approx(REF["rotor"]["mass_kg"], rel=1e-12)


@pytest.mark.parametrize("speed", REF["speeds"], ids=lambda s: f"{s['speed_rpm']:.0f}rpm")
def test_damped_modes_match_ross(speed):
    ref = speed["modes"]
    result = modal(DESIGN, speed["speed_rpm"], max_frequency_hz=1.01 * ref[-1]["wd_hz"])
    ours = result.frequency_hz[: len(ref)]
    assert len(result.frequency_hz) >= len(ref)
    np.testing.assert_allclose(ours, [m["wd_hz"] for m in ref], rtol=1e-6)
    np.testing.assert_allclose(result.logdec[: len(ref)], [m["log_dec"] for m in ref], atol=1e-6)
    lam = np.array([m["eigenvalue"][0] + 1j * m["eigenvalue"][1] for m in ref])
    np.testing.assert_allclose(result.eigenvalues[: len(ref)], lam, rtol=1e-6)
    # whirl: where ROSS calls a mode Forward/Backward at every node, we agree
    for j, m in enumerate(ref):
        if m["whirl"] in ("Forward", "Backward") and not m["near_degenerate"]:
            assert result.whirl[j] == m["whirl"].lower(), (j, m["wd_hz"])


def test_free_free_frequencies_match_ross():
    import scipy.linalg
    r = assemble(DESIGN)
    w2 = scipy.linalg.eigh(r.K, r.M, eigvals_only=True)
    f = np.sqrt(np.clip(w2, 0, None))[4:] / (2 * np.pi)
    pairs = f[::2][: len(REF["free_free"]["frequency_hz"])]
    np.testing.assert_allclose(pairs, REF["free_free"]["frequency_hz"], rtol=1e-7)


def test_static_deflection_on_linear_bearings_matches_ross():
    s = static_deflection(DESIGN)
    ref = REF["static"]["linear_bearing_deflection"]
    for name, st in ref["stations"].items():
        node = DESIGN.stations[name]
        np.testing.assert_allclose(s.displacement_m[4 * node: 4 * node + 4],
                                   [st["x_m"], st["y_m"], st["alpha_rad"], st["beta_rad"]], rtol=1e-7, atol=1e-15)
    for name, f in ref["bearing_force_on_shaft"].items():
        assert s.reactions_n[name][1] == pytest.approx(f["fy_n"], rel=1e-8)


def test_frb_modal_json_layout():
    """`frb modal --json` prints the layout of docs/architecture.md (public API), modes sorted by frequency."""
    out = subprocess.run([sys.executable, "-m", "frbenv.cli", "modal", str(DATA / "ross_linear_rotor.toml"),
                          "--speed-rpm", "60000", "--json"], capture_output=True, text=True, check=True)
    data = json.loads(out.stdout)
    assert data["speed_rpm"] == 60000
    modes = data["modes"]
    assert [set(m) >= {"frequency_hz", "logdec", "eigenvalue", "whirl", "shape"} for m in modes] == [True] * len(modes)
    f = [m["frequency_hz"] for m in modes]
    assert f == sorted(f)
    ref = REF["speeds"][1]["modes"]
    np.testing.assert_allclose(f[:len(ref)], [m["wd_hz"] for m in ref], rtol=1e-6)
    np.testing.assert_allclose([m["logdec"] for m in modes[:len(ref)]], [m["log_dec"] for m in ref], atol=1e-6)
