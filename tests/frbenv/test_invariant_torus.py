"""Invariant tori computed directly (frbenv.bifurcation.invariant_torus): an invariant circle of a
return map by Newton, checked on a 4-D system whose torus, frequencies and rotation number are
closed forms, attracting and repelling (integration cannot find the latter), and on the baseline
rotor at 80 krpm, where the settled whirl's section is not a smooth curve (docs/bifurcation.md,
"Invariant tori computed directly"): the solve says so instead of raising."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from frbenv.bifurcation.families import FieldFamily
from frbenv.bifurcation.invariant_torus import (circle_from_crossings, invariant_circle, invariant_torus,
                                                shift_matrix)
from frbenv.model.errors import InputError

# normal-form coordinates x: r1' = r1 (1 - r1^2), th1' = W1 + A r2^2 + C x4,
# r2' = r2 (s (MU - r2^2) + EPS (r1^2 - 1)), th2' = W2 + B r2^2; the torus r1 = 1, r2 = sqrt(MU) is
# invariant for either sign s (attracting for s = 1, repelling in r2 for s = -1); on it th2 turns
# uniformly at W2 + B MU and th1 at W1 + A MU + C sqrt(MU) sin th2 (mean W1 + A MU: the return times
# vary along the circle). Observed through a fixed non-orthogonal matrix Q.
W1, W2, MU, A, B, C, EPS = 1.0, 0.3 * math.sqrt(2), 0.25, 0.2, -0.1, 0.3, 0.5
Q = np.array([[1.0, 0.2, 0.1, 0.0], [0.1, 1.0, 0.0, 0.3], [0.0, 0.2, 1.0, 0.1], [0.3, 0.0, 0.2, 1.0]])
QI = np.linalg.inv(Q)
F1 = (W1 + A * MU) / (2 * math.pi)                 # Hz (time unit 1 s)
RHO = ((W2 + B * MU) / (W1 + A * MU)) % 1.0


def _fx(x, s):
    x1, x2, x3, x4 = x
    r1, r2 = x1 * x1 + x2 * x2, x3 * x3 + x4 * x4
    g1, g2 = 1 - r1, s * (MU - r2) + EPS * (r1 - 1)
    t1, t2 = W1 + A * r2 + C * x4, W2 + B * r2
    return np.array([g1 * x1 - t1 * x2, g1 * x2 + t1 * x1, g2 * x3 - t2 * x4, g2 * x4 + t2 * x3])


def _jx(x, s):
    x1, x2, x3, x4 = x
    r1, r2 = x1 * x1 + x2 * x2, x3 * x3 + x4 * x4
    g1, g2 = 1 - r1, s * (MU - r2) + EPS * (r1 - 1)
    t1, t2 = W1 + A * r2 + C * x4, W2 + B * r2
    dg1, dg2 = np.array([-2 * x1, -2 * x2, 0, 0]), np.array([2 * EPS * x1, 2 * EPS * x2, -2 * s * x3, -2 * s * x4])
    dt1, dt2 = np.array([0, 0, 2 * A * x3, 2 * A * x4 + C]), np.array([0, 0, 2 * B * x3, 2 * B * x4])
    J = np.array([x1 * dg1 - x2 * dt1, x2 * dg1 + x1 * dt1, x3 * dg2 - x4 * dt2, x4 * dg2 + x3 * dt2])
    J += np.array([[g1, -t1, 0, 0], [t1, g1, 0, 0], [0, 0, g2, -t2], [0, 0, t2, g2]])
    return J


FAM = FieldFamily(lambda y, s: Q @ _fx(QI @ y, s), lambda y, s: Q @ _jx(QI @ y, s) @ QI, 4, steps_per_arc=160)
SECTION = (QI.T @ np.array([0.0, 1.0, 0.0, 0.0]), np.zeros(4))     # x2 = 0, crossed upwards at x1 > 0


def _check(circ, n_tol):
    X = QI @ circ.points.T
    assert circ.converged, circ.reason
    assert np.max(np.abs(np.hypot(X[0], X[1]) - 1)) < 2e-6            # RK4 steps: ~4e-8
    assert np.max(np.abs(np.hypot(X[2], X[3]) - math.sqrt(MU))) < n_tol
    assert np.max(np.abs(X[1])) < 1e-12 and np.all(X[0] > 0)          # on the section
    f1, f2, fm = circ.frequencies_hz()
    assert f1 == pytest.approx(F1, rel=1e-7)
    # the same torus: rho or 1 - rho (the circle's orientation), folded branch min(rho, 1 - rho)
    assert min(abs(circ.rotation - RHO), abs(circ.rotation - (1 - RHO))) < 1e-7
    assert fm == pytest.approx(min(RHO, 1 - RHO) * F1, rel=1e-6)
    assert circ.residual < 1e-10 and circ.defect < 1e-4
    # the return times vary along the circle (C ≠ 0): the per-point times are needed
    assert np.ptp(circ.return_times_s) > 0.1 * math.pi


def test_the_attracting_torus_from_a_long_integration():
    ev = lambda t, y: SECTION[0] @ y       # noqa: E731
    ev.direction = 1
    sol = solve_ivp(lambda t, y: Q @ _fx(QI @ y, 1.0), (0, 300), Q @ np.array([1.2, 0, 0.3, 0.1]),
                    events=ev, rtol=1e-10, atol=1e-12, method="DOP853")
    te, ye = sol.t_events[0], sol.y_events[0]
    keep = (te > 60) & ((QI @ ye.T)[0] > 0)
    U, T, rho = circle_from_crossings(ye[keep], te[keep], 15)
    circ = invariant_circle(FAM, 1.0, U, T, rho, SECTION, tol=1e-10)
    _check(circ, 2e-6)                     # N = 15: truncation ~1e-6 (1.6e-8 at N = 21)
    assert circ.n_points == 15 and circ.iterations <= 6


def test_the_repelling_torus_that_integration_cannot_find():
    """s = -1: the torus repels in r2; a start on it (to rounding) leaves it, the solve finds it from
    a distorted circle."""
    th = 2 * np.pi * np.arange(15) / 15
    r2 = 0.42 * (1 + 0.1 * np.cos(th))
    X = np.stack([np.ones(15), np.zeros(15), r2 * np.cos(th), r2 * np.sin(th)])
    circ = invariant_circle(FAM, -1.0, (Q @ X).T, 2 * math.pi / (W1 + A * 0.2), 0.35, SECTION, tol=1e-10)
    _check(circ, 2e-6)
    y, left = circ.points[0], False
    for _ in range(40):
        y, _ = FAM.arc(y, circ.mean_return_s, -1.0)
        x = QI @ y
        if abs(math.hypot(x[2], x[3]) - math.sqrt(MU)) > 1e-2:
            left = True
            break
    assert left


def test_shift_matrix_shifts_a_trigonometric_polynomial():
    th = 2 * np.pi * np.arange(9) / 9
    g = lambda t: 1 + np.cos(t) - 0.5 * np.sin(3 * t) + 0.2 * np.cos(4 * t)    # noqa: E731
    dg = lambda t: -np.sin(t) - 1.5 * np.cos(3 * t) - 0.8 * np.sin(4 * t)       # noqa: E731
    R, dR = shift_matrix(9, 0.137)
    assert np.allclose(R @ g(th), g(th + 2 * np.pi * 0.137), atol=1e-12)
    assert np.allclose(dR @ g(th), 2 * np.pi * dg(th + 2 * np.pi * 0.137), atol=1e-11)


def test_bad_input_names_the_option():
    U = np.zeros((15, 4))
    with pytest.raises(InputError, match="n_points"):
        invariant_circle(FAM, 1.0, np.zeros((14, 4)), 1.0, 0.3, SECTION)
    with pytest.raises(InputError, match="points"):
        invariant_circle(FAM, 1.0, np.zeros((15, 3)), 1.0, 0.3, SECTION)
    with pytest.raises(InputError, match="return_times_s"):
        invariant_circle(FAM, 1.0, U, -1.0, 0.3, SECTION)
    with pytest.raises(InputError, match="section"):
        invariant_circle(FAM, 1.0, U, 1.0, 0.3, (np.zeros(3), np.zeros(4)))
    with pytest.raises(InputError, match="max_iter"):
        invariant_circle(FAM, 1.0, U, 1.0, 0.3, SECTION, max_iter=0)
    with pytest.raises(InputError, match="times_s"):
        circle_from_crossings(np.zeros((10, 4)), np.ones(10), 15)


def test_a_diverging_guess_is_a_result_not_an_exception():
    th = 2 * np.pi * np.arange(7) / 7
    X = np.stack([np.full(7, 1e3), np.zeros(7), np.cos(th), np.sin(th)])
    circ = invariant_circle(FAM, 1.0, (Q @ X).T, 6.0, 0.3, SECTION)
    assert not circ.converged and circ.reason


def test_the_baseline_at_80_krpm_says_why_it_does_not_converge():
    """At 80 krpm the settled whirl is quasi-periodic (settled_torus) but its section crossings fill a
    band, not a curve: a short solve (N = 7, 2 iterations) returns converged False with its reason;
    the long integration that gave the guess has the settled torus's size (77.7 µm, within 5 %). The
    torus's size samples each arc of the circle over its return time: a "circle" of N copies of the
    periodic orbit's state has that orbit's size."""
    import frbenv
    from frbenv.bifurcation import limit_cycle
    from frbenv.bifurcation.invariant_torus import InvariantCircle, _FlowFamily, _torus_size
    from frbenv.bifurcation.shooting import SCALE_ATOL
    from frbenv.nonlinear.flow import Flow
    from frbenv.nonlinear.settings import SolverSettings
    d = frbenv.load_design()
    c = limit_cycle(d, 80_000)
    t = invariant_torus(d, 80_000, c, n_points=7, max_iter=2, crossings=60)
    assert not t.converged and t.reason and math.isnan(t.size_m)
    assert t.guess_size_m == pytest.approx(77.7e-6, rel=0.05)
    flow = Flow(d, 80_000, solver=SolverSettings(fixed_step_s=2e-5), newton_tol=1e-7)
    circ = InvariantCircle(np.tile(c.state, (7, 1)), np.full(7, c.period_s), 0.0, c.period_s, 0.0, 0.0, 0.0,
                           7, 0, 0, True, "", 0.0)
    size = _torus_size(_FlowFamily(flow, flow.atol * SCALE_ATOL), circ, flow.station_rows(d.stations["compressor_nose"]),
                       c.period_s, arcs=5)
    assert size == pytest.approx(c.orbit_size_m("compressor_nose"), rel=0.01)
    assert t.to_json()["guess_size_um"] == pytest.approx(t.guess_size_m * 1e6)
    with pytest.raises(InputError, match="n_points"):
        invariant_torus(d, 80_000, c, n_points=8)
    with pytest.raises(InputError, match="start"):
        invariant_torus(d, 80_000, None)
    with pytest.raises(InputError, match="station"):
        invariant_torus(d, 80_000, c, station="nowhere")
