"""The static equilibrium's Newton (frbenv.nonlinear.equilibrium): its central-difference Jacobian
in one compiled call (`rhs_fd_jacobian`) is the one-residual-at-a-time difference bit for bit and
the analytic Jacobian of the variational kernels to the difference's accuracy; the static deflection
handed in by the flows (computed once per flow, not per speed) gives the same equilibrium."""
import numpy as np
import pytest

import frbenv
from frbenv.model.units import RPM_TO_RAD_S
from frbenv.nonlinear import equilibrium as eq
from frbenv.nonlinear.flow import Flow
from frbenv.nonlinear.rhs_kernels import rhs, rhs_fd_jacobian
from frbenv.rotor import static_deflection

BASE = frbenv.load_design()


def _problem(rpm):
    flow = Flow(BASE, rpm)
    model = flow._S.model
    y0, _ = eq._guess(model, BASE, rpm, None, None, None, True)
    iu, ir, scale = eq._unknowns(model, None, rpm * RPM_TO_RAD_S)
    tp, wp, php = np.array([0.0, 1.0]), np.full(2, rpm * RPM_TO_RAD_S), np.array([0.0, rpm * RPM_TO_RAD_S])
    return flow, model, y0, iu, ir, scale, model.args(tp, wp, php, unbalance=False)


@pytest.mark.parametrize("rpm", [40_000.0, 180_000.0])
def test_fd_jacobian_is_the_residual_loop_bit_for_bit(rpm):
    _, model, y0, iu, ir, scale, args = _problem(rpm)
    n = model.n_state
    work = np.zeros(3 * n + 2 * model.nm)
    u = y0[iu] / scale

    def resid(v):
        y = y0.copy()
        y[iu] = v * scale
        dy = np.zeros(n)
        rhs(0.0, y, dy, *args, work)
        return dy[ir].copy()

    ref = np.empty((u.size, u.size))
    for i in range(u.size):
        du = 1e-7 * max(1.0, abs(u[i]))
        up, um = u.copy(), u.copy()
        up[i] += du
        um[i] -= du
        ref[:, i] = (resid(up) - resid(um)) / (2 * du)
    J = np.empty_like(ref)
    rhs_fd_jacobian(u, y0, iu, ir, scale, *args, work, J)
    assert np.array_equal(J, ref)


def test_fd_jacobian_matches_the_analytic_one():
    """At the solved equilibrium, the difference quotient agrees with ∂(f_E + f_I)/∂y of the
    variational kernels on the unknowns' rows and columns (scaled) to 1e-5 of its largest entry: a
    wrong index or scale fails by O(1)."""
    rpm = 120_000.0
    flow, model, _, iu, ir, scale, args = _problem(rpm)
    y = flow.y_eq
    J = np.empty((iu.size, iu.size))
    rhs_fd_jacobian(y[iu] / scale, y, iu, ir, scale, *args, np.zeros(3 * model.n_state + 2 * model.nm), J)
    JE, JI = flow.jacobians(y)
    exact = (JE + JI)[np.ix_(ir, iu)] * scale[None, :]
    assert np.max(np.abs(J - exact)) < 1e-5 * np.max(np.abs(exact))


def test_static_deflection_handed_in_gives_the_same_equilibrium():
    flow = Flow(BASE, 90_000.0)
    model = flow._S.model
    static = static_deflection(BASE, model.rotor)
    for rpm in (30_000.0, 90_000.0, 210_000.0):
        a = eq.static_equilibrium(model, BASE, rpm, None)
        b = eq.static_equilibrium(model, BASE, rpm, None, static=static)
        assert np.array_equal(a, b)
    assert np.array_equal(flow.y_eq, eq.static_equilibrium(model, BASE, 90_000.0, None))
