"""The reported mode family from the modal energy distribution (frbenv.linear.labels.energy_families):
closed-form rigid-body and bending cases, the baseline's labels, and the cv_turbo onset mode."""
import math
from pathlib import Path

import numpy as np
import pytest

import frbenv
from frbenv.linear import modal
from frbenv.model.design import Design, LinearBearing, Material, ShaftElement, load_design

CV = Path(__file__).parents[2] / "examples" / "cv_turbo.toml"
STEEL = Material(youngs_modulus_pa=211e9, poisson_ratio=0.3, density_kg_m3=7810.0)
RIGID = Material(youngs_modulus_pa=211e13, poisson_ratio=0.3, density_kg_m3=7810.0)   # 1e4 x steel


def _springs(k, nodes):
    return tuple(LinearBearing(f"k{i}", n, ((k, 0.0), (0.0, k))) for i, n in enumerate(nodes))


def test_rigid_rotor_on_soft_springs_cylindrical_and_conical_with_no_shaft_strain():
    """A rigid cylinder (L = 0.1 m, d = 0.08 m) on two springs k = 1e5 N/m at its ends, at rest:
    ω_cyl = √(2k/m), ω_con = √(2k (L/2)² / I_t), I_t = m (L²/12 + r²/4) about the centre of mass.
    Both carry no shaft strain energy (< 1e-3), their shapes are rigid (flexible kinetic share
    < 1e-6) and all translation / all tilt."""
    L, d, k = 0.1, 0.08, 1e5
    design = Design(name="rigid", max_speed_rpm=1e4, material=RIGID,
                    shaft=tuple(ShaftElement(L / 4, d) for _ in range(4)), bearings=_springs(k, (0, 4)))
    m = 7810.0 * math.pi * d ** 2 / 4 * L
    w_cyl = math.sqrt(2 * k / m)
    w_con = math.sqrt(2 * k * (L / 2) ** 2 / (m * (L ** 2 / 12 + (d / 2) ** 2 / 4)))
    s = modal(design, 0.0, max_frequency_hz=200.0)
    assert len(s.frequency_hz) == 4                        # two planes each
    for j in range(4):
        w = 2 * math.pi * s.frequency_hz[j]
        family = "cylindrical" if abs(w / w_cyl - 1) < 1e-3 else "conical"
        assert w == pytest.approx(w_cyl if family == "cylindrical" else w_con, rel=1e-4)
        assert s.family[j] == family
        assert s.shaft_strain_share[j] < 1e-3 and s.flex_share[j] < 1e-6
        assert s.tilt_share[j] == pytest.approx(0.0 if family == "cylindrical" else 1.0, abs=1e-6)
    assert sorted(s.family) == ["conical", "conical", "cylindrical", "cylindrical"]


def test_pinned_pinned_shaft_on_stiff_supports_is_bending():
    """A slender steel shaft (L = 0.5 m, d = 20 mm) pinned at its ends (springs 1e12 N/m): its first
    mode at (π/L)² √(EI/ρA) (Euler-Bernoulli; Timoshenko 0.2 % lower) stores its restoring energy in
    the shaft (share > 0.9999), and a half sine's flexible kinetic share is 1 − 8/π² (its
    projection on the rigid-body motions is its mean 2/π)."""
    L, d = 0.5, 0.02
    design = Design(name="pp", max_speed_rpm=1e4, material=STEEL,
                    shaft=tuple(ShaftElement(L / 20, d) for _ in range(20)), bearings=_springs(1e12, (0, 20)))
    area, inertia = math.pi * d ** 2 / 4, math.pi * d ** 4 / 64
    f1 = (math.pi / L) ** 2 * math.sqrt(211e9 * inertia / (7810.0 * area)) / (2 * math.pi)
    s = modal(design, 0.0, max_frequency_hz=1.5 * f1)
    assert s.frequency_hz == pytest.approx([f1, f1], rel=3e-3)
    assert list(s.family) == ["bending", "bending"]
    assert np.all(s.shaft_strain_share > 0.9999)
    assert s.flex_share == pytest.approx([1 - 8 / math.pi ** 2] * 2, abs=2e-3)
    assert np.all(s.shape == "bending")                   # the screen's residual test agrees here


def test_baseline_labels_unchanged_at_top_speed():
    """The baseline at 220 krpm: the energy family is the screen's label for every mode below 4 kHz
    (cylindrical pair 133/138 Hz, forward conical 391 Hz held by gyroscopics: shaft strain share
    0.39, flexible kinetic share 0.026; bending 95-3388 Hz; ring modes)."""
    s = modal(frbenv.load_design(), 220_000, max_frequency_hz=4000)
    assert list(s.family) == list(s.shape)
    j = int(np.argmin(np.abs(s.frequency_hz - 391.3)))
    assert s.family[j] == "conical" and s.whirl[j] == "forward"
    assert s.shaft_strain_share[j] == pytest.approx(0.394, abs=0.01) and s.flex_share[j] < 0.05
    assert s.tilt_share[j] > 0.99


def test_cv_turbo_onset_mode_is_a_rigid_body_mode_not_bending():
    """cv_turbo's forward mode that crosses zero log dec near 32.5 krpm (317 Hz): the screen's rigid-line
    residual (0.36 > 0.35) calls it bending, but the shaft stores 38 % of its restoring energy and
    87 % of the shaft's kinetic energy is rigid-body motion, 58 % of that translation: cylindrical.
    Read off the shape itself: every shaft node whirls within 10° of the compressor journal (no
    node point: the two journals in phase), the compressor journal 2.4x the turbine journal."""
    d = load_design(CV)
    s = modal(d, 32_500, max_frequency_hz=1000)
    j = int(np.argmin(np.abs(s.frequency_hz - 316.6)))
    assert s.frequency_hz[j] == pytest.approx(316.6, abs=1.0) and s.whirl[j] == "forward"
    assert abs(s.logdec[j]) < 0.05 and s.shape[j] == "bending"
    assert s.family[j] == "cylindrical"
    assert s.shaft_strain_share[j] == pytest.approx(0.381, abs=0.01)
    assert s.flex_share[j] == pytest.approx(0.128, abs=0.01)
    assert s.tilt_share[j] == pytest.approx(0.419, abs=0.01)
    x, y = s.vectors[0:4 * 17:4, j], s.vectors[1:4 * 17:4, j]
    amp = (x - 1j * y) / 2 if s.whirl[j] == "backward" else (x + 1j * y) / 2
    phase = np.degrees(np.angle(amp / amp[6]))
    assert np.max(np.abs(phase)) < 10.0                   # 17 shaft nodes; journals at nodes 6 and 11
    assert abs(amp[6]) / abs(amp[11]) == pytest.approx(2.4, abs=0.1)
    # the other families at 150 krpm as before (tests/frbenv/test_mode_families.py)
    s = modal(d, 150_000, max_frequency_hz=2500)
    fam = {round(float(f)): str(sh) for f, sh in zip(s.frequency_hz, s.family)}
    assert fam[166] == fam[168] == "cylindrical" and fam[210] == "conical" and fam[1450] == "ring"


def test_spinning_rigid_rotor_keeps_its_families_under_gyroscopic_stiffening():
    """The rigid cylinder of the first test spinning at Ω = 1000 rad/s: its conical pair splits into
    the closed-form roots of I_t ω² ∓ I_p Ω ω − k_θ = 0 (k_θ = 2k (L/2)², I_p = m r²/2), forward
    stiffened by the gyroscopic moment and backward softened, and both stay conical with no shaft
    strain energy; the gyroscopic work is no shaft energy, so it cannot make a rigid mode bending."""
    L, d, k, spin = 0.1, 0.08, 1e5, 1000.0
    design = Design(name="rigid", max_speed_rpm=1e4, material=RIGID,
                    shaft=tuple(ShaftElement(L / 4, d) for _ in range(4)), bearings=_springs(k, (0, 4)))
    m = 7810.0 * math.pi * d ** 2 / 4 * L
    i_t, i_p, k_theta = m * (L ** 2 / 12 + (d / 2) ** 2 / 4), m * (d / 2) ** 2 / 2, 2 * k * (L / 2) ** 2
    root = math.sqrt((i_p * spin) ** 2 + 4 * i_t * k_theta)
    w_forward, w_backward = (i_p * spin + root) / (2 * i_t), (-i_p * spin + root) / (2 * i_t)
    s = modal(design, spin * 60 / (2 * math.pi), max_frequency_hz=200.0)
    conical = [j for j in range(len(s.frequency_hz)) if s.family[j] == "conical"]
    assert len(conical) == 2 and sorted(s.family) == ["conical", "conical", "cylindrical", "cylindrical"]
    got = sorted(2 * math.pi * s.frequency_hz[j] for j in conical)
    assert got == pytest.approx([w_backward, w_forward], rel=1e-3)
    assert {s.whirl[j] for j in conical} == {"forward", "backward"}
    assert all(s.shaft_strain_share[j] < 1e-3 and s.tilt_share[j] > 0.999 for j in conical)
