"""Monodromy from the variational equations (frbenv.nonlinear.variational_kernels) against finite
differences, and the stability edge of frbenv.bifurcation (trivial multiplier, failed cold starts)."""
import numpy as np
import pytest

import frbenv
from frbenv.bifurcation import limit_cycle
from frbenv.bifurcation.limit_cycle import _flows
from frbenv.bifurcation.shooting import SCALE_ATOL, monodromy, monodromy_variational, trivial_multiplier
from frbenv.nonlinear.rhs_kernels import derivs

DESIGN = frbenv.load_design()


@pytest.fixture(scope="module")
def orbit60():
    lc = limit_cycle(DESIGN, 60_000)
    _, fh = _flows(DESIGN, 60_000, 0.0, 0.98, None)
    return lc, fh


def _split_rhs(flow, y):
    fE, fI = np.zeros(flow.n), np.zeros(flow.n)
    w = flow._work
    w.have[:] = 0
    derivs(0.0, np.ascontiguousarray(y), fE, fI, *flow._args, w.fm, w.have, w.fcache)
    return fE, fI


@pytest.mark.parametrize("kick", [0.0, 0.3])
def test_analytic_jacobians_match_central_differences_of_the_forces(orbit60, kick):
    """∂f_E/∂y and ∂f_I/∂y (films, ring torque, modal rows) against central differences of the
    nonlinear right-hand side, at a point of the 60 krpm orbit and one pushed 0.3 c_outer further
    out (outer ε ≈ 0.9): every row, scaled by the state's atol, within 1e-6 of the row's largest entry."""
    lc, fh = orbit60
    y = lc.state.copy()
    j = 2 * fh.nm
    y[j] += kick * DESIGN.floating_ring_bearings[0].outer_clearance_m
    JE, JI = fh.jacobians(y)
    S = fh.atol
    for A, part in ((JE, 0), (JI, 1)):
        F = np.zeros_like(A)
        for c in range(fh.n):
            e = 1e-2 * S[c]
            yp, ym = y.copy(), y.copy()
            yp[c] += e
            ym[c] -= e
            F[:, c] = (_split_rhs(fh, yp)[part] - _split_rhs(fh, ym)[part]) / (2 * e)
        As, Fs = A * S[None, :] / S[:, None], F * S[None, :] / S[:, None]
        for r in range(fh.n):
            top = np.max(np.abs(Fs[r]))
            assert np.max(np.abs(As[r] - Fs[r])) <= 1e-6 * top + 1e-9, (part, r)
    # the ring-spin rows depend on the films (not a zero row that passes trivially)
    o_s = 2 * fh.nm + 4 * fh.nr
    assert np.max(np.abs(JE[o_s])) > 0 and np.max(np.abs(JI[2 * fh.nm + 2])) > 0


def test_variational_multipliers_match_finite_differences(orbit60):
    """The stable 60 krpm orbit: the variational monodromy's multipliers and the finite-difference
    ones pair up within 1e-4; the trivial one (found by its eigenvector, parallel to f(y0)) is 1 to
    1e-6 (finite differences: ~3e-5), and the period integration's end state is Flow.integrate's."""
    lc, fh = orbit60
    scale = fh.atol * SCALE_ATOL
    yT, Mv = monodromy_variational(fh, lc.state, lc.period_s, scale)
    r = fh.integrate(lc.state, lc.period_s)
    assert np.max(np.abs(yT - r.y) / fh.atol) < 1e-5
    Mf = monodromy(fh, lc.state, lc.period_s, r.y, scale)
    mv, mf = np.linalg.eigvals(Mv), np.linalg.eigvals(Mf)
    assert max(np.min(np.abs(mf - m)) for m in mv) < 1e-4
    mu, j, cos = trivial_multiplier(fh, lc.state, Mv, scale)
    assert cos > 0.99 and abs(mu[j] - 1.0) < 1e-6
    assert lc.trivial_index >= 0 and abs(lc.floquet_multipliers[lc.trivial_index] - 1.0) < 1e-6
    assert lc.stable and lc.floquet_tol == pytest.approx(1e-3)
    # directions: a subset of columns is the same Jacobian's columns
    _, Mc = fh.tangent(lc.state, lc.period_s, directions=np.eye(fh.n)[:, :3])
    _, Mall = fh.tangent(lc.state, lc.period_s)
    assert np.allclose(Mc, Mall[:, :3], rtol=1e-12, atol=0)


def test_cold_start_that_cannot_converge_is_a_result():
    """215 krpm cold (Newton from the settled torus stalls): exists=False, kind 'failed' and the
    reason, no exception."""
    lc = limit_cycle(DESIGN, 215_000)
    assert not lc.exists and lc.kind == "failed" and lc.state is None
    assert "did not converge" in lc.message and lc.to_json()["message"] == lc.message


@pytest.mark.parametrize("kick", [0.0, 0.3])
def test_speed_derivative_matches_central_differences(orbit60, kick):
    """Flow.tangent(speed_derivative=True): ∂y(T/4)/∂(speed) from the variational equations against
    central differences of the flow map in the speed (flows at ±1e-5 relative by Flow.at_speed), at
    the 60 krpm orbit and one pushed 0.3 c_outer out: within 1e-5 of its largest (atol-scaled) entry;
    the state Jacobian the same as without it."""
    lc, fh = orbit60
    y = lc.state.copy()
    y[2 * fh.nm] += kick * DESIGN.floating_ring_bearings[0].outer_clearance_m
    T = lc.period_s / 4
    r, M, dy = fh.tangent(y, T, speed_derivative=True)
    r0, M0 = fh.tangent(y, T)
    assert np.array_equal(M, M0) and np.array_equal(r.y, r0.y)
    p, dp = fh.speed_rpm, 1e-5 * fh.speed_rpm
    fd = (fh.at_speed(p + dp).integrate(y, T).y - fh.at_speed(p - dp).integrate(y, T).y) / (2 * dp)
    S = fh.atol
    assert np.max(np.abs((dy - fd) / S)) <= 1e-5 * np.max(np.abs(fd / S))


def test_thermal_rings_take_the_speed_derivative_by_a_difference():
    """Thermal rings' film viscosities change with the speed, which the variational speed direction
    holds fixed: Flow.tangent refuses it by name, and the branch family's ∂end/∂speed falls back to a
    difference (RotorFamily.arc_with_param gives None; the arc system then takes PARAM_FD_REL forward),
    which agrees with central differences of the family's flows at ±1e-4 relative to 2 % of the
    largest (atol-scaled) entry."""
    from frbenv.bifurcation.arc_system import PARAM_FD_REL
    from frbenv.bifurcation.rotor_branch import RotorFamily
    from frbenv.model.errors import InputError
    from frbenv.model.variants import with_bearing_options
    d = with_bearing_options(DESIGN, thermal="lumped")
    p = 80_000.0
    fam = RotorFamily(d, p, d.max_speed_rpm)
    f = fam.flow(p)
    assert f.tangent_supported and not f.speed_derivative_supported
    y = f.y_eq.copy()
    y[2 * f.nm] += 0.02 * d.floating_ring_bearings[0].outer_clearance_m
    T = 0.5 * 60.0 / p
    with pytest.raises(InputError, match="thermal"):
        f.tangent(y, T, speed_derivative=True)
    end, M, dy = fam.arc_with_param(y, T, p)
    assert dy is None and M is not None
    h, dp = 1e-4 * p, PARAM_FD_REL * p
    central = (fam.arc(y, T, p + h, False)[0] - fam.arc(y, T, p - h, False)[0]) / (2 * h)
    forward = (fam.arc(y, T, p + dp, False)[0] - end) / dp
    S = f.atol
    assert np.max(np.abs((forward - central) / S)) <= 0.02 * np.max(np.abs(central / S))


def test_tangent_samples_rows_and_the_branch_reads_its_orbits_from_them(orbit60):
    """Flow.tangent(n_samples=...) writes `integrate`'s rows (to 1e-9 of their largest) and leaves
    the integration and M bit for bit as they are (also with its directions padded to 8 columns:
    5 given); RotorFamily.cycle reads an orbit from the rows its Jacobian's arcs just wrote, equal to
    one integration on the same grid (m × 100 + 1 rows) to 1e-9 relative."""
    from frbenv.bifurcation.arclength import first_point
    from frbenv.bifurcation.rotor_branch import ARC_SAMPLES, RotorFamily
    lc, fh = orbit60
    y, T = lc.state, lc.period_s / 4
    r0, M0, d0 = fh.tangent(y, T, speed_derivative=True)
    r1, M1, d1 = fh.tangent(y, T, speed_derivative=True, n_samples=51)
    assert np.array_equal(M0, M1) and np.array_equal(d0, d1) and np.array_equal(r0.y, r1.y)
    ri = fh.integrate(y, T, n_samples=51)
    assert r1.rows.shape == ri.rows.shape == (51, fh.nm + 3 * fh.nr)
    assert np.max(np.abs(r1.rows - ri.rows)) <= 1e-9 * np.max(np.abs(ri.rows))
    V = np.random.default_rng(0).normal(size=(fh.n, 5))
    _, M5 = fh.tangent(y, T, directions=V)
    assert M5.shape == (fh.n, 5)
    assert np.allclose(M5, M0 @ V, rtol=1e-9, atol=1e-9 * np.max(np.abs(M0 @ V)))
    fam = RotorFamily(DESIGN, 60_000, DESIGN.max_speed_rpm)
    q, _ = first_point(fam, lc.state, lc.period_s, 60_000.0)
    cached = fam.cycle(q)
    fam._arc_rows.clear()
    fresh = fam.cycle(q)
    for st, v in cached.peak_to_peak.items():
        assert np.allclose(v, fresh.peak_to_peak[st], rtol=1e-9)
    assert len(q.states) * (ARC_SAMPLES - 1) + 1 == 401
