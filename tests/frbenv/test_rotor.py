"""FE rotor verification: element matrices, beams against analytic Timoshenko theory, gyroscopics."""
import math

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from frbenv.model.design import Design, Disk, LinearBearing, Material, ShaftElement, load_design
from frbenv.rotor import assemble, cowper_shear_factor, element_matrices, section, static_deflection
from frbenv.model.units import GRAVITY_M_S2

STEEL = Material(youngs_modulus_pa=211e9, poisson_ratio=0.3, density_kg_m3=7810.0)


def uniform_design(n_el, length_m, od, idm=0.0, disks=(), bearings=(), material=STEEL) -> Design:
    shaft = tuple(ShaftElement(length_m=length_m / n_el, outer_diameter_m=od, inner_diameter_m=idm)
                  for _ in range(n_el))
    return Design(name="test", max_speed_rpm=1e5, material=material, shaft=shaft,
                  disks=tuple(disks), bearings=tuple(bearings))


# --------------------------------------------------------------------------------------------
# element matrices against the closed forms of Friswell et al. (2010) ch. 5, in their 8×8 layout
# --------------------------------------------------------------------------------------------
def friswell_stiffness(E, I, L, phi):
    """Timoshenko element stiffness, DOFs (u1, v1, θ1, ψ1, u2, v2, θ2, ψ2), Friswell et al. eq. (5.103)."""
    a, b, c, d = 12.0, 6 * L, (4 + phi) * L**2, (2 - phi) * L**2
    K = np.array([
        [a, 0, 0, b, -a, 0, 0, b],
        [0, a, -b, 0, 0, -a, -b, 0],
        [0, -b, c, 0, 0, b, d, 0],
        [b, 0, 0, c, -b, 0, 0, d],
        [-a, 0, 0, -b, a, 0, 0, -b],
        [0, -a, b, 0, 0, a, b, 0],
        [0, -b, d, 0, 0, b, c, 0],
        [b, 0, 0, d, -b, 0, 0, c]])
    return E * I / ((1 + phi) * L**3) * K


def friswell_mass_euler(rho, A, I, L):
    """Euler–Bernoulli (Φ = 0) consistent translational + rotary mass, Friswell et al. eqs (5.97), (5.99)."""
    t = rho * A * L / 420 * np.array([
        [156, 0, 0, 22 * L, 54, 0, 0, -13 * L],
        [0, 156, -22 * L, 0, 0, 54, 13 * L, 0],
        [0, -22 * L, 4 * L**2, 0, 0, -13 * L, -3 * L**2, 0],
        [22 * L, 0, 0, 4 * L**2, 13 * L, 0, 0, -3 * L**2],
        [54, 0, 0, 13 * L, 156, 0, 0, -22 * L],
        [0, 54, -13 * L, 0, 0, 156, 22 * L, 0],
        [0, 13 * L, -3 * L**2, 0, 0, 22 * L, 4 * L**2, 0],
        [-13 * L, 0, 0, -3 * L**2, -22 * L, 0, 0, 4 * L**2]])
    r = rho * I / (30 * L) * np.array([
        [36, 0, 0, 3 * L, -36, 0, 0, 3 * L],
        [0, 36, -3 * L, 0, 0, -36, -3 * L, 0],
        [0, -3 * L, 4 * L**2, 0, 0, 3 * L, -L**2, 0],
        [3 * L, 0, 0, 4 * L**2, -3 * L, 0, 0, -L**2],
        [-36, 0, 0, -3 * L, 36, 0, 0, -3 * L],
        [0, -36, 3 * L, 0, 0, 36, 3 * L, 0],
        [0, -3 * L, -L**2, 0, 0, 3 * L, 4 * L**2, 0],
        [3 * L, 0, 0, -L**2, -3 * L, 0, 0, 4 * L**2]])
    return t + r


def test_cowper_factor_solid_and_hollow():
    """Cowper (1966): solid circle 6(1+ν)/(7+6ν); thin tube (m → 1) 2(1+ν)/(4+3ν)."""
    assert cowper_shear_factor(0.01, 0.0, 0.3) == pytest.approx(6 * 1.3 / (7 + 1.8), rel=1e-14)
    assert cowper_shear_factor(1.0, 0.999999, 0.3) == pytest.approx(2 * 1.3 / (4 + 0.9), rel=1e-6)


@pytest.mark.parametrize("L, od, idm", [(0.007, 0.009, 0.0), (0.009, 0.024, 0.004), (0.05, 0.01, 0.0)])
def test_element_stiffness_matches_friswell(L, od, idm):
    el = ShaftElement(length_m=L, outer_diameter_m=od, inner_diameter_m=idm)
    sec = section(el, STEEL)
    _, K, _ = element_matrices(el, STEEL)
    assert sec.phi > 0.01 if L < 0.01 else True   # short elements: shear matters
    np.testing.assert_allclose(K, friswell_stiffness(211e9, sec.second_moment_m4, L, sec.phi),
                               rtol=1e-12, atol=1e-9 * np.abs(K).max())


def test_element_stiffness_is_inverse_of_timoshenko_cantilever_flexibility():
    """Independent check: clamp node 1, the node-2 block inverts the tip flexibility
    [[L³/3EI + L/κGA, L²/2EI], [L²/2EI, L/EI]] of a Timoshenko cantilever."""
    el = ShaftElement(length_m=0.008, outer_diameter_m=0.009, inner_diameter_m=0.003)
    sec = section(el, STEEL)
    _, K, _ = element_matrices(el, STEEL)
    E, G, L, I = 211e9, STEEL.shear_modulus_pa, 0.008, sec.second_moment_m4
    flex = np.array([[L**3 / (3 * E * I) + L / (sec.shear_factor * G * sec.area_m2), L**2 / (2 * E * I)],
                     [L**2 / (2 * E * I), L / (E * I)]])
    np.testing.assert_allclose(K[np.ix_([4, 7], [4, 7])], np.linalg.inv(flex), rtol=1e-12)


def test_element_mass_euler_limit_matches_friswell():
    """Φ → 0 (a slender element, L/D = 500): consistent mass equals the Euler–Bernoulli closed form."""
    el = ShaftElement(length_m=5.0, outer_diameter_m=0.01)
    sec = section(el, STEEL)
    M, _, _ = element_matrices(el, STEEL)
    assert sec.phi < 1e-5
    ref = friswell_mass_euler(7810.0, sec.area_m2, sec.second_moment_m4, 5.0)
    np.testing.assert_allclose(M, ref, rtol=2e-5, atol=1e-12 * np.abs(ref).max())


def test_element_mass_and_gyroscopic_rigid_body_invariants():
    """Rigid translation carries ρAL; rigid tilt about the centre carries ρAL³/12 + ρIL;
    spin gyroscopics of a rigid tilt equal the polar inertia ρ(2I)L."""
    L, od, idm = 0.009, 0.024, 0.004
    el = ShaftElement(length_m=L, outer_diameter_m=od, inner_diameter_m=idm)
    sec = section(el, STEEL)
    M, _, G = element_matrices(el, STEEL)
    rho = 7810.0
    tx = np.array([1, 0, 0, 0, 1, 0, 0, 0.0])
    assert tx @ M @ tx == pytest.approx(rho * sec.area_m2 * L, rel=1e-13)
    # tilt θy = 1 about the element centre: x = z − L/2
    tilt_y = np.array([-L / 2, 0, 0, 1, L / 2, 0, 0, 1.0])
    tilt_x = np.array([0, L / 2, 1, 0, 0, -L / 2, 1, 0.0])      # θx = 1: y = −(z − L/2)
    inertia = rho * sec.area_m2 * L**3 / 12 + rho * sec.second_moment_m4 * L
    assert tilt_y @ M @ tilt_y == pytest.approx(inertia, rel=1e-12)
    assert tilt_x @ M @ tilt_x == pytest.approx(inertia, rel=1e-12)
    assert tilt_x @ G @ tilt_y == pytest.approx(rho * 2 * sec.second_moment_m4 * L, rel=1e-12)
    np.testing.assert_allclose(G, -G.T, atol=1e-20)


# --------------------------------------------------------------------------------------------
# beams against analytic Timoshenko frequencies
# --------------------------------------------------------------------------------------------
def _undamped_frequencies_hz(M, K, free=None):
    if free is not None:
        M, K = M[np.ix_(free, free)], K[np.ix_(free, free)]
    w2 = scipy.linalg.eigh(K, M, eigvals_only=True)
    return np.sqrt(np.clip(w2, 0, None)) / (2 * np.pi)


def ss_timoshenko_hz(n, L, E, G, rho, A, I, kappa):
    """Simply supported Timoshenko beam, mode n: lower root of
    EI k⁴ − (ρA + ρI k²(1 + E/κG)) ω² + (ρ²I/κG) ω⁴ = 0, k = nπ/L."""
    k = n * np.pi / L
    a = rho**2 * I / (kappa * G)
    b = -(rho * A + rho * I * k**2 * (1 + E / (kappa * G)))
    c = E * I * k**4
    w2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return math.sqrt(w2) / (2 * np.pi)


def test_simply_supported_thick_beam_matches_timoshenko_theory():
    """L/D = 5: shear lowers mode 3 by > 10 % below Euler–Bernoulli; FE (100 el.) within 0.03 %,
    converging at second order (10 elements: 1.3 % on mode 3)."""
    L, od = 0.05, 0.01
    d = uniform_design(100, L, od)
    r = assemble(d)
    sec = section(d.shaft[0], STEEL)
    n_nodes = d.n_nodes
    fixed = [0, 1, 4 * (n_nodes - 1), 4 * (n_nodes - 1) + 1]
    free = [i for i in range(r.n_dof) if i not in fixed]
    f_fe = _undamped_frequencies_hz(r.M, r.K, free)[::2]   # each frequency twice (x and y planes)
    G = STEEL.shear_modulus_pa
    for n in (1, 2, 3):
        f_an = ss_timoshenko_hz(n, L, 211e9, G, 7810.0, sec.area_m2, sec.second_moment_m4, sec.shear_factor)
        f_eb = (n * np.pi / L) ** 2 * math.sqrt(211e9 * sec.second_moment_m4 / (7810.0 * sec.area_m2)) / (2 * np.pi)
        assert f_fe[n - 1] == pytest.approx(f_an, rel=3e-4)
        if n == 3:
            assert f_an < 0.9 * f_eb


def free_free_timoshenko_hz(n_modes, L, E, G, rho, A, I, kappa):
    """Roots of the free–free Timoshenko frequency determinant (w = Σ c e^{rz}, ψ = Σ c P(r) e^{rz};
    M = EIψ' = 0 and V = κGA(w' − ψ) = 0 at both ends), below the second-spectrum cut-off."""
    kGA = kappa * G * A

    def det(w):
        # r² from EI r² P + κGA(r − P) + ρIω² P = 0 with P = (κGA r² + ρAω²)/(κGA r)
        a4 = E * I
        a2 = E * I * rho * A * w**2 / kGA + rho * I * w**2
        a0 = rho * I * w**2 * rho * A * w**2 / kGA - rho * A * w**2
        s = np.roots([a4, a2, a0])
        alpha = math.sqrt(max(s.real))
        beta = math.sqrt(-min(s.real))
        cols = []
        for r in (alpha, -alpha, 1j * beta, -1j * beta):
            P = (kGA * r * r + rho * A * w * w) / (kGA * r)
            cols.append([r * P, r - P, r * P * np.exp(r * L), (r - P) * np.exp(r * L)])
        c = np.array(cols, dtype=complex).T
        real = np.column_stack([c[:, 0].real, c[:, 1].real, c[:, 2].real, (c[:, 2] / 1j).real])
        return np.linalg.det(real / np.abs(real).max(axis=0))

    roots, grid = [], np.linspace(2 * np.pi * 50, 2 * np.pi * 1.2e5, 6000)
    vals = [det(w) for w in grid]
    for i in range(len(grid) - 1):
        if vals[i] * vals[i + 1] < 0:
            w = scipy.optimize.brentq(det, grid[i], grid[i + 1], xtol=1e-10)
            roots.append(w / (2 * np.pi))
            if len(roots) == n_modes:
                break
    return np.array(roots)


def test_free_free_thick_beam_matches_timoshenko_theory():
    """Free–free, L/D = 6: first three flexible modes within 0.03 % of the analytic roots."""
    L, od = 0.06, 0.01
    d = uniform_design(100, L, od)
    r = assemble(d)
    sec = section(d.shaft[0], STEEL)
    f_fe = _undamped_frequencies_hz(r.M, r.K)
    flexible = np.unique(np.round(f_fe[f_fe > 1.0], 3))[:3]
    f_an = free_free_timoshenko_hz(3, L, 211e9, STEEL.shear_modulus_pa, 7810.0, sec.area_m2,
                                   sec.second_moment_m4, sec.shear_factor)
    np.testing.assert_allclose(flexible, f_an, rtol=3e-4)
    # four rigid-body modes per plane pair (two translations, two tilts)
    assert np.sum(f_fe < 1e-3 * f_fe.max()) == 4


# --------------------------------------------------------------------------------------------
# gyroscopics: rigid disk on a massless cantilever
# --------------------------------------------------------------------------------------------
def test_disk_on_massless_cantilever_gyroscopic_split():
    """Complex coordinates r = x + iy, φ = θy − iθx: det(K − ω² diag(m, Id) + Ωω diag(0, Ip)) = 0,
    ω > 0 forward, ω < 0 backward; K = inverse Timoshenko tip flexibility of the cantilever."""
    m, Id, Ip = 2.0, 4e-3, 8e-3
    L, od = 0.2, 0.02
    massless = Material(youngs_modulus_pa=211e9, poisson_ratio=0.3, density_kg_m3=1e-9)
    d = uniform_design(1, L, od, disks=[Disk(node=1, mass_kg=m, diametral_inertia_kgm2=Id,
                                             polar_inertia_kgm2=Ip)], material=massless)
    r = assemble(d)
    sec = section(d.shaft[0], massless)
    E, G = 211e9, massless.shear_modulus_pa
    flex = np.array([[L**3 / (3 * E * sec.second_moment_m4) + L / (sec.shear_factor * G * sec.area_m2),
                      L**2 / (2 * E * sec.second_moment_m4)],
                     [L**2 / (2 * E * sec.second_moment_m4), L / (E * sec.second_moment_m4)]])
    k = np.linalg.inv(flex)
    free = [4, 5, 6, 7]
    for speed_rad_s in (0.0, 500.0, 3000.0):
        # analytic: quartic in ω
        c4 = m * Id
        c3 = -m * Ip * speed_rad_s
        c2 = -(k[0, 0] * Id + k[1, 1] * m)
        c1 = k[0, 0] * Ip * speed_rad_s
        c0 = k[0, 0] * k[1, 1] - k[0, 1] ** 2
        w = np.roots([c4, c3, c2, c1, c0]).real
        forward = np.sort(w[w > 0]) / (2 * np.pi)
        backward = np.sort(-w[w < 0]) / (2 * np.pi)
        Mf, Kf = r.M[np.ix_(free, free)], r.K[np.ix_(free, free)]
        Gf = speed_rad_s * r.G[np.ix_(free, free)]
        n = 4
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(Mf, Kf), -np.linalg.solve(Mf, Gf)]])
        lam = np.linalg.eigvals(A)
        f_fe = np.sort(lam.imag[lam.imag > 0]) / (2 * np.pi)
        np.testing.assert_allclose(f_fe, np.sort(np.concatenate([forward, backward])), rtol=1e-6)
        if speed_rad_s > 0:   # conical forward mode stiffens, backward softens
            assert forward[1] > backward[1] * 1.01


# --------------------------------------------------------------------------------------------
# assembled baseline rotor, static reactions
# --------------------------------------------------------------------------------------------
def test_baseline_mass_and_symmetry():
    """Baseline rotor mass 844.1 g (baseline.toml header); M, K symmetric, G skew."""
    r = assemble(load_design())
    assert r.mass_kg == pytest.approx(0.8441, abs=5e-5)
    assert r.node_z_m[-1] == pytest.approx(0.117, abs=1e-12)
    np.testing.assert_allclose(r.M, r.M.T, atol=0)
    np.testing.assert_allclose(r.K, r.K.T, rtol=0, atol=1e-6 * np.abs(r.K).max())
    np.testing.assert_allclose(r.G, -r.G.T, atol=0)


def test_static_reactions_balance_weight_and_moments():
    """Two pinned supports: reactions from statics of the rigid rotor (weight and its centre)."""
    d = load_design()
    r = assemble(d)
    s = static_deflection(d, r)
    W = r.mass_kg * GRAVITY_M_S2
    (_, f1), (_, f2) = s.reactions_n["compressor_side"], s.reactions_n["turbine_side"]
    assert f1 + f2 == pytest.approx(W, rel=1e-12)
    # moment balance about the compressor-side bearing with the rotor's mass centre
    ty = r.translation("y")
    z = np.repeat(r.node_z_m, 4)
    z_cg = float(ty @ r.M @ (ty * z) / (ty @ r.M @ ty))
    z1, z2 = r.node_z_m[6], r.node_z_m[11]
    assert f2 == pytest.approx(W * (z_cg - z1) / (z2 - z1), rel=1e-9)
    assert s.load_on_bearing_n("turbine_side") == pytest.approx((0.0, -f2))


def test_static_reactions_three_supports_and_linear_bearing():
    """Indeterminate beam: uniform beam on three equally spaced pins carries 3/16, 10/16, 3/16 of
    its weight (Euler–Bernoulli; a slender beam makes shear negligible)."""
    from frbenv.model.design import FloatingRingBearing, Oil
    frb = dict(journal_radius_m=4.5e-3, inner_clearance_m=1.5e-5, outer_clearance_m=4.5e-5,
               inner_length_m=5e-3, outer_length_m=5e-3, ring_outer_radius_m=8e-3)
    d = uniform_design(40, 2.0, 0.01, bearings=[FloatingRingBearing(name=f"b{i}", node=n, **frb)
                                               for i, n in enumerate((0, 20, 40))])
    d = Design(**{**d.__dict__, "oil": Oil(inlet_temperature_c=100.0, grade="SAE20")})
    s = static_deflection(d)
    W = assemble(d).mass_kg * GRAVITY_M_S2
    fy = [s.reactions_n[f"b{i}"][1] / W for i in range(3)]
    assert fy == pytest.approx([3 / 16, 10 / 16, 3 / 16], rel=2e-4)
    # a rotor on two linear springs: reaction = −K q
    lb = [LinearBearing(name=f"k{i}", node=n, stiffness_n_m=((1e7, 0.0), (0.0, 1e7))) for i, n in enumerate((0, 40))]
    s2 = static_deflection(uniform_design(40, 2.0, 0.01, bearings=lb))
    assert s2.reactions_n["k0"][1] + s2.reactions_n["k1"][1] == pytest.approx(W, rel=1e-10)


def test_unsupported_rotor_is_a_clear_error():
    from frbenv.model.errors import DesignError
    with pytest.raises(DesignError, match="not held by its bearings"):
        static_deflection(uniform_design(4, 0.1, 0.01))
