"""Nonlinear run-up: integrator, model consistency with the linear analysis, contact, results.

Sources: Kennedy & Carpenter (2003) ARK order conditions; docs/validation.md §4 (ring torques), §6
(run-up loads); frbenv.linear.stability (the linearised FRB model at the same equilibrium).
"""
import math
import re

import numpy as np
import pytest

import frbenv
import frbenv.nonlinear.film_kernels as fk
import frbenv.nonlinear.rhs_kernels as rhk
import frbenv.nonlinear.stepper_kernels as sk
from frbenv.films.short import film_torques
from frbenv.rotor import assemble
from frbenv.model.errors import InputError, InputTypeError
from frbenv.nonlinear.model import _pack, _profile, _speed_angle
from frbenv.nonlinear.runup import (ARK436, ARK548, RunUp, SimulationError, SolverSettings, modal_basis,
                                    simulate)
from frbenv.model.units import RPM_TO_RAD_S

DESIGN = frbenv.load_design()


# ---------------------------------------------------------------------------------------------
# helpers
def pencil(X: np.ndarray, dt: float, order: int) -> np.ndarray:
    """Poles λ (1/s) of a multi-channel signal X (n_samples, n_channels) by the matrix pencil
    method (Hua & Sarkar 1990): stacked Hankel matrices, rank-``order`` SVD, shift invariance."""
    n = X.shape[0]
    L = n // 3
    H = np.vstack([np.lib.stride_tricks.sliding_window_view(x, L + 1) for x in X.T])
    _, _, vt = np.linalg.svd(H, full_matrices=False)
    V = vt[:order].T
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    return np.log(z.astype(complex)) / dt


def channels(r: RunUp, ref: RunUp) -> np.ndarray:
    """Journal and ring displacements about the equilibrium ``ref``, each channel normalised."""
    X = np.concatenate([(r.journal_xy_m - ref.journal_xy_m[0]).reshape(len(r.t_s), -1),
                        (r.ring_xy_m - ref.ring_xy_m[0]).reshape(len(r.t_s), -1)], axis=1)
    return X / X.std(axis=0)


def eigen_perturbation(st, j, amplitude):
    """(dq, dv) along linear mode j: journal displacement ``amplitude`` × inner clearance."""
    v = st.vectors[:, j]
    lam = st.eigenvalues[j]
    rows = [4 * b.node + k for b in DESIGN.floating_ring_bearings for k in (0, 1)]
    scale = amplitude * DESIGN.floating_ring_bearings[0].inner_clearance_m / np.abs(v[rows]).max()
    return np.real(v) * scale, np.real(lam * v) * scale


# ---------------------------------------------------------------------------------------------
# integrator pieces
@pytest.mark.parametrize("tab", [ARK548, ARK436], ids=lambda t: t.name)
def test_ark_tableaux_order_conditions(tab):
    """Kennedy & Carpenter (2003): both tableaux share b, c; c = row sums; every (coupled) order
    condition up to order 4 holds for the main method, up to order 3 for the embedded one."""
    c = tab.c
    for A in (tab.ae, tab.ai):
        assert A.sum(axis=1) == pytest.approx(c, abs=1e-12)
    assert np.allclose(np.triu(tab.ae), 0.0)
    assert np.allclose(np.diag(tab.ai)[1:], tab.gamma)
    assert tab.ai[-1] == pytest.approx(tab.b, abs=1e-12)       # stiffly accurate ESDIRK
    for w, p in ((tab.b, 4), (tab.bhat, tab.embedded_order)):
        assert w.sum() == pytest.approx(1.0, abs=1e-12)
        assert w @ c == pytest.approx(1 / 2, abs=1e-12)
        if p >= 3:
            assert w @ c**2 == pytest.approx(1 / 3, abs=1e-12)
            for A in (tab.ae, tab.ai):
                assert w @ A @ c == pytest.approx(1 / 6, abs=1e-12)
        if p >= 4:
            assert w @ c**3 == pytest.approx(1 / 4, abs=1e-12)
            for A in (tab.ae, tab.ai):
                assert (w * c) @ A @ c == pytest.approx(1 / 8, abs=1e-12)
                assert w @ A @ c**2 == pytest.approx(1 / 12, abs=1e-12)
                for B in (tab.ae, tab.ai):
                    assert w @ A @ B @ c == pytest.approx(1 / 24, abs=1e-12)
    assert tab.b @ c**4 == pytest.approx(1 / 5, abs=1e-12) if tab.order == 5 else True
    # the embedded solution differs from the main one (there is an error estimate)
    assert np.abs(tab.b - tab.bhat).max() > 1e-3


def test_hermite5_reproduces_quintic():
    """Quintic Hermite dense output is exact for a degree-5 polynomial (value, slope, curvature)."""
    p = np.polynomial.Polynomial([0.3, -1.2, 0.7, 2.0, -0.9, 0.45])
    d1, d2 = p.deriv(1), p.deriv(2)
    t0, h = 0.4, 0.7
    for th in (0.0, 0.13, 0.5, 0.91, 1.0):
        got = sk.hermite5(p(t0), d1(t0), d2(t0), p(t0 + h), d1(t0 + h), d2(t0 + h), h, th)
        assert got == pytest.approx(p(t0 + th * h), rel=1e-13, abs=1e-13)


def test_speed_profile_angle_exact():
    """φ(t) = ∫Ω dt of a piecewise-linear profile equals the closed form of a linear ramp."""
    tp, wp, php, kind = _profile(10_000, 220_000, 2.0, None)
    assert kind == "linear"
    w0, a = 10_000 * RPM_TO_RAD_S, 210_000 * RPM_TO_RAD_S / 2.0
    for t in (0.0, 0.37, 1.5, 2.0):
        om, dom, phi = rhk.speed_at(t, tp, wp, php)
        assert (om, dom, phi) == pytest.approx((w0 + a * t, a, w0 * t + 0.5 * a * t * t), rel=1e-13)
    # a table profile, inside and beyond its ends: kernel and vectorised result views agree
    tp, wp, php, kind = _profile(1.0, 1.0, 1.0, (np.array([-0.1, 0.2, 0.5, 1.0]),
                                                 np.array([2e4, 5e4, 3e4, 3e4])))
    t = np.array([0.0, 0.1, 0.2, 0.33, 0.9, 1.0, 1.2])
    om, phi = _speed_angle(t, tp, wp, php)
    for k in range(len(t)):
        ref = rhk.speed_at(t[k], tp, wp, php)
        assert (om[k], phi[k]) == pytest.approx((ref[0], ref[2]), rel=1e-12, abs=1e-9)
    assert phi[0] == pytest.approx(0.0, abs=1e-9)


def test_ring_torque_matches_film_torques():
    """The run-up's ring torque = inner film's bearing torque + outer film's journal torque of
    frbenv.films.short.film_torques (VALIDATION.md §4), at an arbitrary eccentric, moving state."""
    bp = np.array([0.0035, 4.5e-3, 5e-3, 15e-6, 0.0042, 8.1e-3, 5.625e-3, 45e-6, 7e-3, 3e-7, 0.0, 1.0])
    xj, yj, xr, yr = 9e-6, -12e-6, 4e-6, -20e-6
    vxj, vyj, vxr, vyr = 0.01, -0.02, 0.003, 0.001
    om, omr = 12_000.0, 3_000.0
    fix, fiy, fox, foy = fk.film_pair(xj, yj, vxj, vyj, xr, yr, vxr, vyr, om, omr, bp)
    got = fk.ring_torque(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp)
    _, tb_i, _ = film_torques(xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr, *bp[:4])
    tj_o, _, _ = film_torques(xr, yr, vxr, vyr, omr, 0.0, *bp[4:8])
    assert got == pytest.approx(tb_i + tj_o, rel=1e-12)
    # pressure_torque=False (layout.B_PTORQUE = 0): the Couette torques alone
    bp[-1] = 0.0
    got = fk.ring_torque(xj, yj, xr, yr, om, omr, fix, fiy, fox, foy, bp)
    _, tb_i, _ = film_torques(xj - xr, yj - yr, vxj - vxr, vyj - vyr, om, omr, *bp[:4], pressure=False)
    tj_o, _, _ = film_torques(xr, yr, vxr, vyr, omr, 0.0, *bp[4:8], pressure=False)
    assert got == pytest.approx(tb_i + tj_o, rel=1e-12)


def test_rhs_unbalance_and_speed_change_terms():
    """VALIDATION.md §6: modal load of an unbalance during a ramp is Φᵀ U(φ̇² cos + φ̈ sin,
    φ̇² sin − φ̈ cos); the Ω̇ term is −Ω̇ Φᵀ G Φ η (disk angular momentum)."""
    rotor = assemble(DESIGN)
    basis = modal_basis(rotor, n_modes=18)
    model = _pack(DESIGN, basis, rotor, unbalance_scale=3.0, ring_ratio=None, implicit_modes=False,
                  gravity_m_s2=0.0)
    tp, wp, php, _ = _profile(50_000, 150_000, 0.1, None)
    args = model.args(tp, wp, php)
    n, nm, nr = model.n_state, model.nm, model.nr
    y = np.zeros(n)
    rng = np.random.default_rng(1)
    y[:nm] = rng.normal(size=nm) * 1e-7
    for k in range(nr):      # rings following the journals: films carry nothing at rest
        j = 2 * nm + 4 * k
        y[j:j + 2] = model.phib[k] @ y[:nm]
    dy = np.zeros(n)
    t = 0.043
    rhk.rhs(t, y, dy, *args, np.zeros(3 * n + nm))
    om, dom, phi = rhk.speed_at(t, tp, wp, php)
    q = basis.phi @ y[:nm]
    f = np.zeros(rotor.n_dof)
    for u in DESIGN.unbalance:
        a = phi + math.radians(u.phase_deg)
        U = 3.0 * u.magnitude_kgm
        f[4 * u.node] += U * (om**2 * math.cos(a) + dom * math.sin(a))
        f[4 * u.node + 1] += U * (om**2 * math.sin(a) - dom * math.cos(a))
    expected = basis.phi.T @ (f - dom * rotor.G @ q - rotor.K @ q)
    assert dy[nm:2 * nm] == pytest.approx(expected, rel=1e-9, abs=1e-9 * np.abs(expected).max())


def test_modal_basis_orthonormal_and_complete():
    """Φᵀ M Φ = I, Φᵀ K Φ = diag(ω²), four rigid-body modes; with "all" the modes span the FE
    model (same frequencies as the generalized eigenproblem of K, M)."""
    rotor = assemble(DESIGN)
    full = modal_basis(rotor, n_modes="all")
    P = full.phi
    assert P.shape == (rotor.n_dof, rotor.n_dof)
    assert P.T @ rotor.M @ P == pytest.approx(np.eye(rotor.n_dof), abs=1e-9)
    K = P.T @ rotor.K @ P
    assert np.diag(K) == pytest.approx(full.omega2, rel=1e-8, abs=1e-3)
    assert np.abs(K - np.diag(np.diag(K))).max() < 1e-6 * full.omega2.max()
    assert np.all(full.omega2[:4] == 0.0) and full.omega2[4] > (2 * np.pi * 500) ** 2
    import scipy.linalg
    ref = np.sort(np.sqrt(np.abs(scipy.linalg.eigh(rotor.K, rotor.M, eigvals_only=True))))[4:]
    assert np.sort(np.sqrt(full.omega2))[4:] == pytest.approx(ref, rel=1e-8)
    red = simulate(DESIGN, 20_000, 20_000, 1e-4).settings
    assert red["n_modes"] == 18 and red["max_mode_hz"] < red["cutoff_hz"] == pytest.approx(11_000.0)


# ---------------------------------------------------------------------------------------------
# model consistency with the linear analysis
@pytest.mark.parametrize("speed_rpm, duration_s", [(10_000, 0.05), (100_000, 0.015)])
def test_linear_nonlinear_consistency(speed_rpm, duration_s):
    """A perturbation of 1e-3 clearance along the least-stable linear mode (no unbalance, ring speed
    frozen at the equilibrium ratio as in the linear model) decays/grows with the linear eigenvalue:
    multi-channel matrix pencil fit vs frbenv.linear.stability, |Δλ|/|λ| ≤ 1e-3 (10 krpm: stable,
    σ < 0; 100 krpm: unstable cylindrical whirl, σ > 0)."""
    from frbenv.linear import stability
    from frbenv.linear.system import LinearModel
    st = stability(DESIGN, speed_rpm, model=LinearModel(reduce=False))
    j = st.least_stable
    lam = st.eigenvalues[j]
    ratios = [e.ring_speed_ratio for e in st.equilibria]
    kw = dict(unbalance_scale=0.0, ring_speed=ratios, solver=SolverSettings(rtol=1e-10, atol=1e-15))
    ref = simulate(DESIGN, speed_rpm, speed_rpm, 1e-6, **kw)
    r = simulate(DESIGN, speed_rpm, speed_rpm, duration_s, perturbation=eigen_perturbation(st, j, 1e-3), **kw)
    X = channels(r, ref)
    step = max(1, len(r.t_s) // 1500)
    poles = pencil(X[::step], (r.t_s[1] - r.t_s[0]) * step, order=6)
    fit = poles[np.argmin(np.abs(poles - lam))]
    assert abs(fit - lam) / abs(lam) <= 1e-3
    assert np.sign(fit.real) == np.sign(lam.real) == (1 if speed_rpm == 100_000 else -1)


def test_unbalance_response_equals_linear():
    """Tiny unbalance at 10 krpm (linearly stable): the steady 1X response at every station equals
    the linear forced response (−Ω²M + iΩC + K) Q = F of the linear FRB model, to 1 %."""
    from frbenv.linear.system import LinearModel, system_matrices
    speed = 10_000.0
    om = speed * RPM_TO_RAD_S
    M, C, K, E, _, eqs = system_matrices(DESIGN, speed, LinearModel(reduce=False))
    assert np.array_equal(E, np.eye(M.shape[0]))
    ratios = [e.ring_speed_ratio for e in eqs]
    scale = 1e-3
    F = np.zeros(M.shape[0], dtype=complex)
    for u in DESIGN.unbalance:
        a = scale * u.magnitude_kgm * om**2 * np.exp(1j * math.radians(u.phase_deg))
        F[4 * u.node] += a
        F[4 * u.node + 1] += -1j * a
    Q = np.linalg.solve(-om**2 * M + 1j * om * C + K, F)
    kw = dict(ring_speed=ratios, solver=SolverSettings(rtol=1e-9, atol=1e-14))
    ref = simulate(DESIGN, speed, speed, 1e-6, unbalance_scale=0.0, **kw)
    revs = 40
    r = simulate(DESIGN, speed, speed, revs * 2 * np.pi / om, unbalance_scale=scale, **kw)
    tail = r.t_s > (revs - 8) * 2 * np.pi / om           # transients (σ ≤ −52 1/s) have decayed
    t = r.t_s[tail]
    E = np.exp(1j * om * t)
    for i, node in enumerate(r.station_nodes):
        for c in (0, 1):
            sig = r.station_xy_m[tail, i, c] - ref.station_xy_m[0, i, c]
            # least squares a cos + b sin → complex amplitude A with sig = Re(A e^{iΩt})
            G = np.column_stack([E.real, -E.imag])
            (ar, ai), *_ = np.linalg.lstsq(G, sig, rcond=None)
            A = ar + 1j * ai
            expect = Q[4 * node + c]
            assert abs(A - expect) <= 1e-2 * abs(Q[4 * node:4 * node + 2]).max()


def test_stable_rotor_without_unbalance_stays_at_equilibrium():
    """At 10 krpm (all modes damped) with no unbalance the start state is an equilibrium of the
    nonlinear model: nothing moves by more than 1e-6 clearance in 0.1 s."""
    r = simulate(DESIGN, 10_000, 10_000, 0.1, unbalance_scale=0.0, solver=SolverSettings(rtol=1e-9, atol=1e-14))
    drift = np.abs(r.journal_xy_m - r.journal_xy_m[0]).max()
    assert drift < 1e-12
    assert np.abs(r.ring_speed_ratio - r.ring_speed_ratio[0]).max() < 1e-9
    assert r.contact is None


def test_start_equals_frb_equilibrium():
    """The run-up's start state (rotor + rings in static equilibrium) puts journals and rings where
    frbenv.films.ring.ring_equilibrium does, at the torque-balance ring speed (two bearings: statically
    determinate loads)."""
    from frbenv.linear import stability
    st = stability(DESIGN, 60_000)
    r = simulate(DESIGN, 60_000, 60_000, 1e-6, unbalance_scale=0.0)
    for i, eq in enumerate(st.equilibria):
        assert r.journal_xy_m[0, i] == pytest.approx(eq.journal_position_m, abs=1e-6 * 15e-6)
        assert r.ring_xy_m[0, i] == pytest.approx(eq.ring_position_m, abs=1e-6 * 45e-6)
        assert r.ring_speed_ratio[0, i] == pytest.approx(eq.ring_speed_ratio, rel=1e-8)


def test_ring_speed_converges_to_torque_balance():
    """Ring spin as a state: after a ramp 8 → 10 krpm the ring speeds relax (time constant
    I_r/(∂T/∂Ω_r) ≈ 0.1 s) to the torque-balance ratio of frbenv.films.ring.ring_equilibrium."""
    from frbenv.linear import stability
    eqs = stability(DESIGN, 10_000).equilibria
    profile = (np.array([0.0, 0.005, 1.5]), np.array([8_000.0, 10_000.0, 10_000.0]))
    r = simulate(DESIGN, 8_000, 10_000, 1.5, profile=profile, unbalance_scale=0.0,
                 solver=SolverSettings(samples_per_rev=4))
    early = r.ring_speed_ratio[np.searchsorted(r.t_s, 0.006)]
    for i, eq in enumerate(eqs):
        assert abs(early[i] - eq.ring_speed_ratio) > 1e-3 * eq.ring_speed_ratio   # it did lag
        assert r.ring_speed_ratio[-1, i] == pytest.approx(eq.ring_speed_ratio, rel=1e-4)


# ---------------------------------------------------------------------------------------------
# numerical convergence
def test_adaptive_agrees_with_fine_fixed_step():
    """Adaptive ARK5(4) (rtol 1e-8) and a fixed step of 0.2 µs (about 30× smaller than the
    adaptive steps) give the same unbalance response during a 120 → 130 krpm ramp, to 1e-5."""
    kw = dict(unbalance_scale=1.0)
    a = simulate(DESIGN, 120_000, 130_000, 0.004, solver=SolverSettings(rtol=1e-8, atol=1e-13, samples_per_rev=30),
                 **kw)
    f = simulate(DESIGN, 120_000, 130_000, 0.004, solver=SolverSettings(fixed_step_s=2e-7, samples_per_rev=30), **kw)
    assert a.settings["steps"] * 10 < f.settings["steps"]
    xa, xf = a.station_xy_m, f.station_xy_m
    dev = xa - xa[0]
    assert np.abs(xa - xf).max() <= 1e-5 * np.abs(dev).max()


def test_reduced_model_agrees_with_full_model():
    """Modal reduction error against the unreduced FE model (68 modes), unbalance response during a
    25 → 30 krpm ramp (linearly stable): 18 free–free modes (cut-off 11 kHz) within 2 % of the
    response amplitude at every station (measured 1.3 %); with the static correction vectors of
    the bearing and unbalance nodes (30 modes) within 0.2 % (measured 0.07 %)."""
    kw = dict(unbalance_scale=1.0, solver=SolverSettings(rtol=1e-8, atol=1e-13))
    full = simulate(DESIGN, 25_000, 30_000, 0.015, n_modes="all", **kw)
    red = simulate(DESIGN, 25_000, 30_000, 0.015, **kw)
    cor = simulate(DESIGN, 25_000, 30_000, 0.015, static_correction=True, **kw)
    assert (red.settings["n_modes"], cor.settings["n_modes"], full.settings["n_modes"]) == (18, 30, 68)
    worst = {}
    for label, r in (("reduced", red), ("corrected", cor)):
        worst[label] = max(np.abs(r.displacement(name, c) - full.displacement(name, c)).max()
                           / np.abs(full.displacement(name, c) - full.displacement(name, c)[0]).max()
                           for name in r.station_names for c in "xy")
    assert worst["reduced"] <= 2e-2
    assert worst["corrected"] <= 2e-3
    assert worst["corrected"] < 0.25 * worst["reduced"]


# ---------------------------------------------------------------------------------------------
# contact, errors, results
def test_contact_is_reported_not_crashed():
    """A huge unbalance drives a film to the contact limit: the run stops there cleanly, the
    result ends at the contact time and ``contact`` says where."""
    r = simulate(DESIGN, 60_000, 60_000, 0.05, unbalance_scale=200.0, contact_limit=0.9)
    c = r.contact
    assert c is not None
    assert c.bearing in r.bearing_names and c.film in ("inner", "outer")
    assert c.eccentricity == pytest.approx(0.9, abs=1e-6)
    assert 0.0 < c.t_s < 0.05 and r.t_s[-1] <= c.t_s
    assert c.speed_rpm == pytest.approx(60_000)
    assert np.all(np.isfinite(r.station_xy_m))
    i = r.bearing_names.index(c.bearing)
    assert r.max_eccentricity[c.bearing][c.film] == pytest.approx(0.9, abs=1e-6)
    assert r.eccentricity[:, i, ("inner", "outer").index(c.film)].max() <= 0.9 + 1e-9


def test_contact_inside_a_step_is_caught():
    """A fixed step of 0.15 ms at 50 krpm is unstable for the explicit part: the films are driven
    beyond the limit between step ends. The dense output is checked inside every step, so the
    run stops at contact and no output sample shows a film beyond the limit."""
    r = simulate(DESIGN, 50_000, 50_000, 0.02, solver=SolverSettings(fixed_step_s=1.5e-4), unbalance_scale=0.0,
                 perturbation=1e-3, seed=1)
    assert r.contact is not None and r.contact.eccentricity == pytest.approx(0.98, abs=1e-6)
    assert r.eccentricity.max() <= 0.98 + 1e-9
    assert max(max(v.values()) for v in r.max_eccentricity.values()) <= 0.98 + 1e-9


@pytest.mark.parametrize("kwargs, what, reason", [
    (dict(max_steps=20), "stopped at t = .* s, .* rpm: max_steps = 20 accepted steps reached", "max_steps"),
    # a 3 ms fixed step: the ring Newton solve cannot converge (the state runs away in one step)
    (dict(fixed_step_s=3e-3, max_step_s=3e-3), "diverged at t = .* s, .* rpm: the ring Newton solve failed",
     "newton_failed"),
])
def test_early_stop_returns_what_was_integrated(kwargs, what, reason):
    """A run that cannot finish returns its partial result; failure() is the SimulationError
    carrying time, speed, bearing and film."""
    r = simulate(DESIGN, 50_000, 60_000, 0.01, solver=SolverSettings(**kwargs))
    assert r.stop_reason == reason and not r.completed and r.contact is None
    e = r.failure()
    assert isinstance(e, SimulationError)
    assert re.search(r"run-up of 'baseline turbocharger' " + what, str(e))
    assert e.bearing in ("compressor_side", "turbine_side") and e.film in ("inner", "outer")
    assert e.bearing in str(e) and f"{e.film} film" in str(e)
    assert 0.0 <= e.t_s < 0.01 and 50_000 <= e.speed_rpm < 60_000
    assert 0.0 < e.eccentricity < 1.0      # the start state's films count (static eccentricity)
    assert len(r.t_s) >= 1 and r.t_s[-1] <= e.t_s + 1e-12 and r.checkpoint
    if reason == "max_steps":
        assert r.settings["steps"] == 20


def test_save_load_round_trip(tmp_path):
    r = simulate(DESIGN, 50_000, 52_000, 0.002, unbalance_scale=0.25)
    p = r.save(tmp_path / "run.npz")
    s = RunUp.load(p)
    assert s.station_names == r.station_names and s.bearing_names == r.bearing_names
    for f in ("t_s", "speed_rpm", "station_xy_m", "journal_xy_m", "ring_xy_m", "ring_speed_ratio",
              "eccentricity", "angle_rad"):
        assert np.array_equal(getattr(s, f), getattr(r, f))
    assert s.settings == r.settings and s.contact == r.contact
    assert s.max_eccentricity == r.max_eccentricity
    assert np.array_equal(s.displacement("compressor_nose", "y"), r.displacement(0, "y"))


def test_output_grid_and_shapes():
    r = simulate(DESIGN, 30_000, 60_000, 0.01, solver=SolverSettings(samples_per_rev=32))
    n = len(r.t_s)
    assert r.sample_rate_hz == pytest.approx(32 * 60_000 / 60, rel=1e-9)
    assert np.allclose(np.diff(r.t_s), 1 / r.sample_rate_hz)
    assert r.station_xy_m.shape == (n, 4, 2) and r.journal_xy_m.shape == (n, 2, 2)
    assert r.ring_speed_ratio.shape == (n, 2) and r.eccentricity.shape == (n, 2, 2)
    assert r.speed_rpm[0] == pytest.approx(30_000) and r.speed_rpm[-1] == pytest.approx(60_000, rel=1e-3)
    assert np.array_equal(r.displacement("compressor_bearing", "x"), r.journal_xy_m[:, 0, 0])


@pytest.mark.parametrize("kwargs, match", [
    (dict(duration_s=-1.0), "duration_s"),
    (dict(start_rpm=0.0), "start_rpm"),
    (dict(solver=dict(rtol=float("nan"))), "rtol"),
    (dict(contact_limit=1.0), "contact_limit"),
    (dict(ring_speed="fixed"), "ring_speed"),
    (dict(ring_speed=[0.2]), "ring_speed"),
    (dict(solver=dict(method="rk4")), "method"),
    (dict(n_modes=7), "n_modes"),
    (dict(profile=(np.array([0.0, 0.5]), np.array([1e4, 2e4]))), "cover"),
    (dict(profile=lambda t: -1.0), "profile"),
])
def test_bad_input_is_rejected(kwargs, match):
    base = dict(start_rpm=10_000.0, stop_rpm=20_000.0, duration_s=1.0)
    base.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=match):
        if "solver" in base:
            base["solver"] = SolverSettings(**base["solver"])
        simulate(DESIGN, base.pop("start_rpm"), base.pop("stop_rpm"), base.pop("duration_s"), **base)
    with pytest.raises(ValueError, match="station"):
        simulate(DESIGN, 1e4, 1e4, 1e-5).displacement("nowhere", "x")


# ---------------------------------------------------------------------------------------------
# finite-difference Reynolds films (film_model "fdm")
def test_short_films_override_is_bit_identical_to_the_plain_short_run():
    """A bearing marked fdm in the design and overridden with film_model="short" runs the very
    short-film kernels: a 50 → 56 krpm run with unbalance is bit for bit the plain design's run on
    this machine (two code paths, one machine). Against the kernels before fdm films existed
    (c663b03), the same run is a stored reference (``runup_unbalance_*`` in tests/test_references.py,
    within a tolerance, since another CPU rounds differently)."""
    b = DESIGN.floating_ring_bearings[0]
    runs = [simulate(d, 50_000, 56_000, 0.003, unbalance_scale=1.0, film_model=fm)
            for d, fm in ((DESIGN, None), (DESIGN.replace_bearing(b.name, film_model="fdm"), "short"))]
    for r in runs:
        assert r.settings["film_models"] == ["short", "short"] and "fdm_solves" not in r.settings
    assert runs[0].settings["steps"] == runs[1].settings["steps"]
    assert runs[0].settings["newton_iterations"] == runs[1].settings["newton_iterations"]
    np.testing.assert_array_equal(runs[0].station_xy_m, runs[1].station_xy_m)
    np.testing.assert_array_equal(runs[0].ring_speed_ratio, runs[1].ring_speed_ratio)


def test_fdm_runup_stays_at_fdm_equilibrium():
    """fdm films at 20 krpm (linearly stable, least-stable σ ≈ −116 1/s), no unbalance: the start
    state is the FDM ring equilibrium of the linear screen (journal positions to 1e-12 m, ring speed
    ratios to 1e-8), it is an equilibrium of the nonlinear fdm model (nothing moves by more than
    1e-12 m in 0.01 s) and it differs from the short-bearing one (the finite film carries less:
    larger eccentricities)."""
    from frbenv.linear import stability
    from frbenv.linear.system import LinearModel
    st = stability(DESIGN, 20_000, model=LinearModel(film_model="fdm"))
    r = simulate(DESIGN, 20_000, 20_000, 0.01, unbalance_scale=0.0, solver=SolverSettings(rtol=1e-9, atol=1e-14),
                 film_model="fdm")
    assert r.settings["film_models"] == ["fdm", "fdm"] and r.settings["fdm_solves"] > 0
    for i, eq in enumerate(st.equilibria):
        assert r.journal_xy_m[0, i] == pytest.approx(eq.journal_position_m, abs=1e-12)
        assert r.ring_xy_m[0, i] == pytest.approx(eq.ring_position_m, abs=1e-12)
        assert r.ring_speed_ratio[0, i] == pytest.approx(eq.ring_speed_ratio, rel=1e-8)
    assert np.abs(r.journal_xy_m - r.journal_xy_m[0]).max() < 1e-12
    assert np.abs(r.ring_xy_m - r.ring_xy_m[0]).max() < 1e-12
    assert np.abs(r.ring_speed_ratio - r.ring_speed_ratio[0]).max() < 1e-9
    assert r.contact is None
    short = simulate(DESIGN, 20_000, 20_000, 1e-6, unbalance_scale=0.0)
    assert np.all(r.eccentricity[0] > short.eccentricity[0] + 0.005)      # measured +0.007..+0.05


def test_fdm_linear_nonlinear_consistency():
    """As test_linear_nonlinear_consistency with fdm films at 20 krpm: a 1e-3 clearance
    perturbation along the least-stable mode decays with the eigenvalue of the fdm linear model
    (K, C by central differences of the same FDM force), |Δλ|/|λ| ≤ 2e-3 (measured 2.6e-4; looser
    than the short model's 1e-3 as K, C carry the O(step²) error of the perturbation)."""
    from frbenv.linear import stability
    from frbenv.linear.system import LinearModel
    st = stability(DESIGN, 20_000, model=LinearModel(reduce=False, film_model="fdm"))
    j = st.least_stable
    lam = st.eigenvalues[j]
    short = stability(DESIGN, 20_000, model=LinearModel(reduce=False)).eigenvalues
    kw = dict(unbalance_scale=0.0, ring_speed=[e.ring_speed_ratio for e in st.equilibria],
              solver=SolverSettings(rtol=1e-10, atol=1e-15), film_model="fdm")
    ref = simulate(DESIGN, 20_000, 20_000, 1e-6, **kw)
    r = simulate(DESIGN, 20_000, 20_000, 0.02, perturbation=eigen_perturbation(st, j, 1e-3), **kw)
    X = channels(r, ref)
    step = max(1, len(r.t_s) // 1500)
    poles = pencil(X[::step], (r.t_s[1] - r.t_s[0]) * step, order=6)
    fit = poles[np.argmin(np.abs(poles - lam))]
    assert abs(fit - lam) / abs(lam) <= 2e-3
    assert fit.real < 0.0
    # the fdm mode is not the short-bearing one (the test can tell the models apart)
    assert np.min(np.abs(short - lam)) / abs(lam) > 5 * abs(fit - lam) / abs(lam)


@pytest.fixture(scope="module")
def unbalance_pair():
    """Baseline 30 → 32 krpm in 0.03 s, design unbalance: short and fdm films (same everything)."""
    return {fm: simulate(DESIGN, 30_000, 32_000, 0.03, unbalance_scale=1.0, film_model=fm)
            for fm in ("short", "fdm")}


def test_fdm_and_short_runups_agree_on_the_baseline(unbalance_pair):
    """Baseline (L/D 0.56 inner, 0.35 outer): the orbit amplitudes (half the peak-to-peak, x and y
    averaged, second half of the run) of the fdm run-up are within 15 % of the short-bearing ones at
    every station (measured −1.8 % compressor nose, +1.6 %, −11.8 % at the bearings, −6.2 % turbine
    nose), and every film runs more eccentric with fdm (the finite film's load capacity is below
    the short-bearing closed form's), by less than 0.06 in ε (measured 0.004–0.049)."""
    s, f = unbalance_pair["short"], unbalance_pair["fdm"]
    assert f.settings["fdm_solves"] > 20 * f.settings["steps"]
    tail = slice(len(s.t_s) // 2, None)
    for name in s.station_names:
        a = [0.5 * sum(np.ptp(r.displacement(name, c)[tail]) for c in "xy") for r in (s, f)]
        assert a[1] == pytest.approx(a[0], rel=0.15), name
    es, ef = s.eccentricity[tail].mean(axis=0), f.eccentricity[tail].mean(axis=0)
    assert np.all(ef > es) and np.all(ef - es < 0.06)


def test_fdm_newton_matrices_agree():
    """The four Newton matrices of the fdm ring solve converge to the same run-up (40 → 42 krpm
    with unbalance, rtol 1e-8): station displacements within 1e-6 of the response amplitude."""
    kw = dict(unbalance_scale=1.0, film_model="fdm")
    runs = {jac: simulate(DESIGN, 40_000, 42_000, 0.002, solver=SolverSettings(rtol=1e-8, atol=1e-13, fdm_jacobian=jac),
                          **kw)
            for jac in ("fd-step", "fd-stage", "fd-reuse", "short")}
    ref = runs["fd-step"].station_xy_m
    amp = np.abs(ref - ref[0]).max()
    for jac, r in runs.items():
        assert r.settings["fdm_jacobian"] == jac
        assert np.abs(r.station_xy_m - ref).max() <= 1e-6 * amp, jac
    # the quasi-Newton needs more iterations than Newton with the FD Jacobian
    assert runs["short"].settings["newton_iterations"] > runs["fd-stage"].settings["newton_iterations"]


def test_fdm_contact_is_reported():
    """fdm films and a huge unbalance: the run stops cleanly at the contact limit with where/when."""
    r = simulate(DESIGN, 60_000, 60_000, 0.05, unbalance_scale=200.0, contact_limit=0.9,
                 film_model="fdm")
    c = r.contact
    assert c is not None and c.bearing in r.bearing_names and c.film in ("inner", "outer")
    assert c.eccentricity == pytest.approx(0.9, abs=1e-6)
    assert 0.0 < c.t_s < 0.05 and r.t_s[-1] <= c.t_s
    assert np.all(np.isfinite(r.station_xy_m)) and r.eccentricity.max() <= 0.9 + 1e-9


def test_mixed_and_design_film_models():
    """film_model from the design per bearing (one fdm, one short), overridden per call."""
    b = DESIGN.floating_ring_bearings[0]
    d = DESIGN.replace_bearing(b.name, film_model="fdm")
    mixed = simulate(d, 20_000, 20_000, 1e-6, unbalance_scale=0.0)
    fdm = simulate(DESIGN, 20_000, 20_000, 1e-6, unbalance_scale=0.0, film_model="fdm")
    short = simulate(d, 20_000, 20_000, 1e-6, unbalance_scale=0.0, film_model="short")
    assert mixed.settings["film_models"] == ["fdm", "short"]
    assert mixed.eccentricity[0, 0] == pytest.approx(fdm.eccentricity[0, 0], abs=1e-4)
    assert mixed.eccentricity[0, 1] == pytest.approx(short.eccentricity[0, 1], abs=1e-4)
    assert abs(fdm.eccentricity[0, 0, 1] - short.eccentricity[0, 0, 1]) > 0.01


@pytest.mark.parametrize("feed, where", [
    ("groove", "outer-film groove 1 mm at 4 bar (direct solve of the lands)"),
    ("holes", "outer hole Ø1.5 mm at the top at 4 bar + 4 ring holes Ø1 mm to the inner film with the "
              "centrifugal head (SOR, warm-started)"),
])
def test_fdm_feed_runup_starts_at_the_fed_equilibrium(feed, where):
    """Fed fdm films in the run-up: the start state is the FDM ring equilibrium with the same feed
    and supply of the linear screen (journals to 1e-11 m, ring speed ratios to 1e-7), the feed
    moves it (vs plain films), and 2 ms at 30 krpm without unbalance stay there (1e-9 m)."""
    from frbenv.linear import stability
    from frbenv.linear.system import LinearModel
    from frbenv.films.fdm import BearingFeed, Feed
    if feed == "groove":
        bf = BearingFeed(outer=Feed("groove", groove_width_m=1e-3), pressure_pa=4e5)
    else:
        bf = BearingFeed(outer=Feed("holes", n_holes=1, hole_diameter_m=1.5e-3, angle_deg=90),
                         inner=Feed("holes", n_holes=4, hole_diameter_m=1e-3), pressure_pa=4e5)
    d = DESIGN
    for b in DESIGN.floating_ring_bearings:
        d = d.replace_bearing(b.name, feed=bf)
    st = stability(d, 30_000, model=LinearModel(film_model="fdm"))
    r = simulate(d, 30_000, 30_000, 0.002, unbalance_scale=0.0, film_model="fdm")
    plain = simulate(DESIGN, 30_000, 30_000, 1e-6, unbalance_scale=0.0, film_model="fdm")
    for i, eq in enumerate(st.equilibria):
        assert r.journal_xy_m[0, i] == pytest.approx(eq.journal_position_m, abs=1e-11), where
        assert r.ring_speed_ratio[0, i] == pytest.approx(eq.ring_speed_ratio, rel=1e-7), where
    assert np.abs(r.eccentricity[0, :, 1] - plain.eccentricity[0, :, 1]).min() > 0.02
    assert np.abs(r.journal_xy_m - r.journal_xy_m[0]).max() < 1e-9
    assert r.contact is None


@pytest.mark.parametrize("kwargs, match", [
    (dict(film_model="long"), "film_model"),
    (dict(film_model="fdm", solver=dict(fdm_jacobian="exact")), "fdm_jacobian"),
    (dict(film_model="fdm", fdm_cavitation="jfo"), "fdm_cavitation"),
    (dict(film_model="fdm", fdm_grid=(48, 5)), "n_z"),
])
def test_fdm_bad_options_are_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        if "solver" in kwargs:
            kwargs = {**kwargs, "solver": SolverSettings(**kwargs["solver"])}
        simulate(DESIGN, 1e4, 1e4, 1e-5, **kwargs)


@pytest.mark.parametrize("kwargs, error, match", [
    (dict(rtol=True), InputTypeError, r"rtol must be a number, got bool True"),
    (dict(atol=float("nan")), InputError, r"atol must be finite, got nan"),
    (dict(rtol=-1e-6), InputError, r"rtol must be > 0, got -1e-06"),
    (dict(samples_per_rev=0), InputError, r"samples_per_rev must be > 0, got 0"),
    (dict(fixed_step_s=-1e-7), InputError, r"fixed_step_s must be > 0"),
    (dict(max_step_s=float("inf")), InputError, r"max_step_s must be finite"),
    (dict(max_steps=1e6), InputTypeError, r"max_steps must be an integer, got float"),
    (dict(max_steps=0), InputError, r"max_steps must be >= 1, got 0"),
    (dict(max_steps=np.True_), InputTypeError, r"max_steps must be an integer"),
    (dict(implicit_modes=1), InputTypeError, r"implicit_modes must be a bool"),
    (dict(method="rk4"), InputError, r"method must be one of \['ark436', 'ark548'\], got 'rk4'"),
    (dict(fdm_jacobian="exact"), InputError, r"fdm_jacobian must be one of .*, got 'exact'"),
])
def test_solver_settings_reject_bad_values(kwargs, error, match):
    """SolverSettings checks every field on construction with frbenv.model.checks (bool refused, NaN,
    negative and unknown names rejected) and says which field; the errors are ValueError/TypeError."""
    with pytest.raises(error, match=match):
        SolverSettings(**kwargs)
    assert issubclass(error, (ValueError, TypeError))


def test_solver_settings_defaults_and_numpy_scalars():
    """The documented defaults; NumPy scalars are accepted and stored as Python numbers; frozen."""
    s = SolverSettings()
    assert (s.rtol, s.atol, s.samples_per_rev, s.method, s.implicit_modes, s.fixed_step_s, s.max_step_s,
            s.max_steps, s.fdm_jacobian) == (1e-6, 1e-10, 30.0, "ark548", True, None, None, 20_000_000, "fd-step")
    t = SolverSettings(rtol=np.float32(1e-5), samples_per_rev=np.int64(16), max_steps=np.int64(100),
                       implicit_modes=np.bool_(False))
    assert type(t.rtol) is float and t.samples_per_rev == 16.0 and type(t.max_steps) is int
    assert t.implicit_modes is False
    with pytest.raises(AttributeError):
        t.rtol = 1e-3
    solver, rest = SolverSettings.split({"rtol": 1e-5, "contact_limit": 0.95})
    assert solver == SolverSettings(rtol=1e-5) and rest == {"contact_limit": 0.95}
