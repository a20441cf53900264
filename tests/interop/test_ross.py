"""frbenv <-> ROSS (frbenv.interop.ross; docs/ross.md): ROSS's modes and responses of an exported rotor are
frbenv's, imports and round trips keep the FE matrices, and what cannot be mapped is refused by name.

Skipped without ROSS (the [ross] extra), unless FRBENV_REQUIRE_ROSS=1 (CI): then a missing ROSS fails."""
import dataclasses
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest

if os.environ.get("FRBENV_REQUIRE_ROSS") != "1":
    pytest.importorskip("ross", reason="ROSS is the [ross] extra (FRBENV_REQUIRE_ROSS=1 makes its absence fail)")

import frbenv                                                     # noqa: E402
from frbenv.interop import (film_tables, from_ross, import_ross, ring_node, ross_dof_index,  # noqa: E402
                            ross_unbalance, to_ross)
from frbenv.linear import stability                               # noqa: E402
from frbenv.linear.system import LinearModel, system_matrices     # noqa: E402
from frbenv.model.errors import DesignError, InputError            # noqa: E402
from frbenv.model.units import RAD_S_TO_HZ, RPM_TO_RAD_S          # noqa: E402
from frbenv.rotor import assemble                                  # noqa: E402

rs = import_ross()                 # with FRBENV_REQUIRE_ROSS=1 and no ROSS: RossMissingError, the module fails
ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
FULL = LinearModel(reduce=False)
BASELINE_SPEEDS = (30_000.0, 100_000.0, 220_000.0)
TUTORIAL_SPEEDS = (1_500.0, 3_000.0, 6_000.0)
TOL = 1e-6                          # the tolerance; measured about 1e-9 (eigenvalues) and 1e-8 (log dec)


def _tutorial_rotor():
    import importlib.util
    spec = importlib.util.spec_from_file_location("ross_rotor_example", EXAMPLES / "ross_rotor.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.build_rotor()


def _rings() -> dict:
    return tomllib.loads((EXAMPLES / "bearings" / "ross_rings.toml").read_text())


@pytest.fixture(scope="module")
def baseline():
    d = frbenv.load_design()
    return d, to_ross(d, BASELINE_SPEEDS)


@pytest.fixture(scope="module")
def tutorial():
    """The ROSS tutorial rotor (ROSS's own terms), its bearings replaced by two frbenv floating rings."""
    ross_rotor = _tutorial_rotor()
    r = _rings()
    d = from_ross(ross_rotor, bearings=r["bearing"], oil=r["oil"], name=r["name"], max_speed_rpm=r["max_speed_rpm"],
                  unbalance=r["unbalance"], stations=r["stations"])
    return ross_rotor, d, to_ross(d, TUTORIAL_SPEEDS)


def _compare_modes(design, rotor, speeds_rpm, band_x: float = 3.0) -> tuple[float, float]:
    """Max relative differences (eigenvalue, log dec) of ROSS's lateral damped modes against frbenv's,
    every mode up to band_x times the running frequency, matched one to one."""
    idx = ross_dof_index(rotor)
    worst_lam = worst_ld = 0.0
    for s in speeds_rpm:
        band_hz = band_x * s / 60.0
        ours = stability(design, s, model=FULL, max_frequency_hz=band_hz)
        assert ours.eigenvalues.size >= 3 and ours.in_band().any()
        modal = rotor.run_modal(speed=s * RPM_TO_RAD_S, num_modes=2 * rotor.ndof, sparse=False)
        lam = np.asarray(modal.evalues)
        V = np.asarray(modal.evectors)[:rotor.ndof]
        lateral = (np.abs(V[idx]) ** 2).sum(0) > 0.5 * (np.abs(V) ** 2).sum(0)
        theirs = np.flatnonzero(lateral & (lam.imag > 0) & (lam.imag * RAD_S_TO_HZ <= band_hz))
        assert theirs.size == ours.eigenvalues.size, (s, lam[theirs] * RAD_S_TO_HZ, ours.frequency_hz)
        used = set()
        for lam_f, ld_f in zip(ours.eigenvalues, ours.logdec):
            k = int(theirs[np.argmin(np.abs(lam[theirs] - lam_f))])
            assert k not in used
            used.add(k)
            ld_r = float(modal.log_dec[k])          # ROSS's own: 2 pi zeta / sqrt(1 - zeta^2)
            worst_lam = max(worst_lam, abs(lam[k] - lam_f) / abs(lam_f))
            worst_ld = max(worst_ld, abs(ld_r - ld_f) / abs(ld_f))
    return worst_lam, worst_ld


def test_ross_modes_of_the_exported_baseline_are_frbenvs(baseline):
    design, rotor = baseline
    lam, ld = _compare_modes(design, rotor, BASELINE_SPEEDS)
    print(f"baseline: max relative difference eigenvalues {lam:.2e}, log dec {ld:.2e}")
    assert lam < TOL and ld < TOL


def test_ross_modes_of_a_rotor_written_in_ross_terms_are_frbenvs(tutorial):
    _, design, rotor = tutorial
    lam, ld = _compare_modes(design, rotor, TUTORIAL_SPEEDS)
    print(f"ROSS tutorial rotor on floating rings: max relative difference eigenvalues {lam:.2e}, log dec {ld:.2e}")
    assert lam < TOL and ld < TOL


def test_the_comparison_sees_a_wrong_film():
    """The same comparison on a rotor whose films are tabulated for other clearances fails by far."""
    d = frbenv.load_design()
    wrong = to_ross(d.with_clearances(1.05, 1.0), BASELINE_SPEEDS[:1])
    with pytest.raises(AssertionError):
        lam, ld = _compare_modes(d, wrong, BASELINE_SPEEDS[:1])
        assert lam < TOL and ld < TOL


def test_ross_matrices_are_frbenvs_system_matrices(baseline):
    """M, K and C + Omega G of ROSS on frbenv's DOFs (ross_dof_index) are frbenv's full linear system; the
    axial and torsional DOFs that ROSS adds do not couple to them."""
    design, rotor = baseline
    idx = ross_dof_index(rotor)
    other = np.setdiff1d(np.arange(rotor.ndof), idx)
    for s in BASELINE_SPEEDS:
        w = s * RPM_TO_RAD_S
        M, C, K, E, _, _ = system_matrices(design, s, FULL)
        assert np.allclose(E, np.eye(len(idx)))
        for ours, theirs in ((M, rotor.M()), (K, rotor.K(w)), (C, rotor.C(w) + w * rotor.G())):
            assert np.abs(theirs[np.ix_(idx, idx)] - ours).max() <= 1e-12 * np.abs(ours).max()
            assert not np.any(theirs[np.ix_(idx, other)])


def test_film_elements_hold_frbenvs_coefficients_and_ring_speeds(baseline):
    design, rotor = baseline
    tables = film_tables(design, BASELINE_SPEEDS)
    eq = stability(design, BASELINE_SPEEDS[1], model=FULL).equilibria
    films = {el.tag: el for el in rotor.bearing_elements}
    for b, e in zip(design.floating_ring_bearings, eq):
        inner, outer = films[f"{b.name} inner film"], films[f"{b.name} outer film"]
        assert inner.n == b.node and inner.n_link == ring_node(design, b.name) == outer.n and outer.n_link is None
        assert np.array_equal(inner.frbenv_ring_speed_ratio, tables[b.name]["ring_speed_ratio"])
        assert inner.frbenv_ring_speed_ratio[1] == pytest.approx(e.ring_speed_ratio, rel=1e-12)
        w = BASELINE_SPEEDS[1] * RPM_TO_RAD_S
        assert np.allclose(inner.K(w)[:2, :2], e.inner.stiffness_n_m, rtol=1e-12, atol=0)
        assert np.allclose(outer.C(w)[:2, :2], e.outer.damping_ns_m, rtol=1e-12, atol=0)
    masses = {p.tag: p for p in rotor.point_mass_elements}
    assert masses["compressor_side ring"].m == design.bearings[0].ring_mass


def test_between_the_tabulated_speeds_the_films_are_interpolated_smoothly():
    """PCHIP through the tabulated points (ROSS 3's default; ROSS 2.3's smoothing spline replaced): within
    a few % of frbenv's own coefficient half way between two of five speeds."""
    d = frbenv.load_design()
    speeds = np.linspace(40_000, 200_000, 5)
    rotor = to_ross(d, speeds)
    mid = 0.5 * (speeds[1] + speeds[2])
    exact = film_tables(d, [mid])["compressor_side"]["inner"]["kxx"][0]
    el = next(el for el in rotor.bearing_elements if el.tag == "compressor_side inner film")
    assert float(el.K(mid * RPM_TO_RAD_S)[0, 0]) == pytest.approx(exact, rel=0.03)


def _frbenv_unbalance_response(design, speed_rpm) -> np.ndarray:
    """frbenv's steady linear unbalance response (complex amplitude of every full DOF, e^{+i Omega t}):
    (K - Omega^2 M + i Omega C) X = U Omega^2 e^{i phi} (1, -i) on each unbalance node's (x, y)."""
    M, C, K, _, _, _ = system_matrices(design, speed_rpm, FULL)
    w = speed_rpm * RPM_TO_RAD_S
    f = np.zeros(M.shape[0], complex)
    for u in design.unbalance:
        a = u.magnitude_kgm * w ** 2 * np.exp(1j * np.radians(u.phase_deg))
        f[4 * u.node] += a
        f[4 * u.node + 1] += -1j * a
    return np.linalg.solve(K - w ** 2 * M + 1j * w * C, f)


@pytest.mark.parametrize("case", ["baseline", "tutorial"])
def test_ross_unbalance_response_is_frbenvs_linear_response(case, baseline, tutorial):
    design, rotor = baseline if case == "baseline" else tutorial[1:]
    speeds = BASELINE_SPEEDS if case == "baseline" else TUTORIAL_SPEEDS
    idx = ross_dof_index(rotor)
    nodes, mags, phases = ross_unbalance(design)
    resp = rotor.run_unbalance_response(nodes, mags, phases, np.asarray(speeds) * RPM_TO_RAD_S)
    X = np.asarray(resp.forced_resp)
    for j, s in enumerate(speeds):
        ours = _frbenv_unbalance_response(design, s)
        theirs = X[idx, j]
        assert np.abs(ours).max() > 1e-8                      # a response of micrometres, not nothing
        assert np.abs(theirs - ours).max() <= TOL * np.abs(ours).max(), (case, s)


def test_ross_time_response_of_the_linearised_system_stays_on_frbenvs_orbit(baseline):
    """ROSS integrates the exported linear system (scipy lsim) under the unbalance force in time from
    frbenv's steady response at t = 0: three revolutions later it is still on it (to the hold error of the
    sampled force), at a speed where every mode is damped."""
    design, rotor = baseline
    s = BASELINE_SPEEDS[0]
    assert stability(design, s, model=FULL).min_logdec > 0
    w = s * RPM_TO_RAD_S
    X = np.zeros(rotor.ndof, complex)
    X[ross_dof_index(rotor)] = _frbenv_unbalance_response(design, s)
    n_per_rev = 400
    t = np.linspace(0.0, 3 * 2 * np.pi / w, 3 * n_per_rev + 1)
    nodes, mags, phases = ross_unbalance(design)
    F = rotor.unbalance_force_over_time(nodes, mags, phases, w, t)
    x0 = np.concatenate([X.real, (1j * w * X).real])
    _, yout, _ = rotor.time_response(w, F.T, t, ic=x0)
    steady = (X[None, :] * np.exp(1j * w * t)[:, None]).real
    i = ross_dof_index(rotor)[:4 * design.n_nodes:4]         # x of every shaft node
    err = np.abs(yout[:, i] - steady[:, i]).max() / np.abs(X[i]).max()
    assert err < 2e-3, err
    # and a wrong phase convention (the force turned backwards) would be far off
    wrong = (np.conj(X)[None, :] * np.exp(1j * w * t)[:, None]).real
    assert np.abs(yout[:, i] - wrong[:, i]).max() / np.abs(X[i]).max() > 0.1


def test_round_trip_keeps_the_fe_matrices_and_the_bearings(baseline):
    design, rotor = baseline
    back = from_ross(rotor, max_speed_rpm=design.max_speed_rpm, unbalance=[vars(u) for u in design.unbalance],
                     stations=design.stations)
    a, b = assemble(design), assemble(back)
    for m in ("M", "K", "G", "C"):
        x, y = getattr(a, m), getattr(b, m)
        assert np.abs(x - y).max() <= 1e-12 * max(np.abs(x).max(), 1e-300)
    assert back.bearings == design.bearings and back.oil == design.oil and back.disks == design.disks
    assert back.name == design.name and back.hash == design.hash


def test_a_ross_rotor_imports_with_ross_own_fe_matrices(tutorial):
    """The imported shaft and disks are ROSS's: frbenv's M, K, G of the design from_ross made equal
    ROSS's matrices of the tutorial rotor (its constant bearings taken off K)."""
    ross_rotor, design, _ = tutorial
    idx = ross_dof_index(ross_rotor)
    fe = assemble(design)
    K = ross_rotor.K(0)[np.ix_(idx, idx)]
    for el in ross_rotor.bearing_elements:
        K[4 * el.n, 4 * el.n] -= float(np.ravel(el.kxx)[0])
        K[4 * el.n + 1, 4 * el.n + 1] -= float(np.ravel(el.kyy)[0])
    for ours, theirs in ((fe.M, ross_rotor.M()[np.ix_(idx, idx)]), (fe.K, K), (fe.G, ross_rotor.G()[np.ix_(idx, idx)])):
        assert np.abs(ours - theirs).max() <= 1e-12 * np.abs(ours).max()
    assert [b.type for b in design.bearings] == ["floating_ring", "floating_ring"]


def test_constant_ross_bearings_become_linear_bearings_and_back():
    """The linear-bearing rotor of the FE comparison (tests/frbenv/data): out to ROSS with no speed table,
    its modes are frbenv's, and back it is the same design."""
    d = frbenv.load_design(ROOT / "tests" / "frbenv" / "data" / "ross_linear_rotor.toml")
    rotor = to_ross(d)
    lam, ld = _compare_modes(d, rotor, (60_000.0, 120_000.0, 220_000.0), band_x=1.5)
    assert lam < TOL and ld < TOL
    back = from_ross(rotor, max_speed_rpm=d.max_speed_rpm, stations=d.stations, unbalance=[vars(u) for u in d.unbalance])
    assert back.bearings == d.bearings and back.hash == d.hash
    plain = from_ross(_tutorial_rotor(), max_speed_rpm=3000)
    assert [(b.type, b.node, b.stiffness_n_m) for b in plain.bearings] == [
        ("linear", 0, ((1e6, 0.0), (0.0, 0.8e6))), ("linear", 6, ((1e6, 0.0), (0.0, 0.8e6)))]


def test_what_cannot_be_mapped_is_refused_by_name():
    d = frbenv.load_design()
    with pytest.raises(InputError, match="speeds_rpm"):
        to_ross(d)
    with pytest.raises(InputError, match="strictly increasing"):
        to_ross(d, [100_000, 50_000])
    with pytest.raises(InputError, match="> 0"):
        to_ross(d, [0.0, 50_000])
    damped = dataclasses.replace(d, structural_damping={"alpha_1_s": 5.0, "beta_s": 0.0})
    with pytest.raises(DesignError, match="alpha_1_s"):
        to_ross(damped, [50_000])
    steel = rs.Material(name="steel_t", rho=7810, E=211e9, Poisson=0.3)
    shaft = [rs.ShaftElement(L=0.1, idl=0, odl=0.02, material=steel) for _ in range(3)]
    sd = rs.BearingElement(n=0, kxx=[1e6, 2e6], cxx=[10, 20], tag="tilting pad",
                           **{("frequency" if rs.__version__.startswith("2") else "speed"): [100.0, 200.0]})
    fixed = rs.BearingElement(n=3, kxx=1e6, cxx=0, tag="fixed")
    with pytest.raises(DesignError, match="'tilting pad' at node 0 has speed-dependent"):
        from_ross(rs.Rotor(shaft, [], [sd, fixed]), max_speed_rpm=1e4)
    tapered = [rs.ShaftElement(L=0.1, idl=0, odl=0.02, odr=0.03, material=steel)] + shaft[1:]
    with pytest.raises(DesignError, match="tapered"):
        from_ross(rs.Rotor(tapered, [], [fixed]), max_speed_rpm=1e4)
    with pytest.raises(InputError, match="max_speed_rpm"):
        from_ross(rs.Rotor(shaft, [], [fixed]))
    euler = [rs.ShaftElement(L=0.1, idl=0, odl=0.02, material=steel, shear_effects=False) for _ in range(3)]
    with pytest.raises(DesignError, match="shear_effects"):
        from_ross(rs.Rotor(euler, [], [fixed]), max_speed_rpm=1e4)
    support = rs.BearingElement(n=0, kxx=1e7, cxx=0, n_link=4, tag="pedestal")
    ground = rs.BearingElement(n=4, kxx=1e8, cxx=0, tag="foundation")
    mass = rs.PointMass(n=4, m=2.0, tag="pedestal mass")
    with pytest.raises(DesignError, match="'pedestal' at node 0 links to node 4"):
        from_ross(rs.Rotor(shaft, [], [support, ground, fixed], point_mass_elements=[mass]), max_speed_rpm=1e4)
    frb = dict(type="floating_ring", name="frb", node=0, journal_radius_m=0.01, inner_clearance_m=2e-5,
               outer_clearance_m=4e-5, inner_length_m=0.01, outer_length_m=0.012, ring_outer_radius_m=0.016)
    with pytest.raises(DesignError, match=r"\[oil\]"):      # the design-file rules apply, naming the table
        from_ross(rs.Rotor(shaft, [], [support, ground, fixed], point_mass_elements=[mass]), bearings=[frb],
                  max_speed_rpm=1e4)
    ok = from_ross(rs.Rotor(shaft, [], [support, ground, fixed], point_mass_elements=[mass]), bearings=[frb],
                   oil={"grade": "SAE20", "inlet_temperature_c": 90.0}, max_speed_rpm=1e4)
    assert [(b.name, b.type, b.node) for b in ok.bearings] == [("frb", "floating_ring", 0), ("fixed", "linear", 3)]
    with pytest.raises(DesignError, match="journal_radius_m"):       # a bearing of the wrong size, named
        from_ross(rs.Rotor(shaft, [], [fixed]), bearings=[dict(frb, journal_radius_m=0.05, ring_outer_radius_m=0.07)],
                  oil={"grade": "SAE20", "inlet_temperature_c": 90.0}, max_speed_rpm=1e4)
