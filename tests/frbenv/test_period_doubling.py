"""Branch switching at a period-doubling point (frbenv.bifurcation.period_doubling) on the Rössler
system x' = −y − z, y' = x + a y, z' = b + z (x − c), a = b = 0.2, parameter c.

Its period-1 orbit period-doubles near c ≈ 2.83 (the first flip of its period-doubling cascade); the
reference c_PD = 2.8324450, T = 5.7698200 was computed apart from this code: the orbit's Poincaré map
on y = 0 by SciPy's DOP853 (rtol = atol = 1e-12) with its variational equations, and Brent's method
on the real multiplier + 1 (to 1e-10)."""
import math

import numpy as np
import pytest

from frbenv.bifurcation.arclength import FieldFamily, continue_orbits, first_point
from frbenv.bifurcation.period_doubling import doubled_start, locate_period_doubling, period_doubling_points
from frbenv.model.errors import InputError

A = B = 0.2
C_PD, T_PD = 2.8324450, 5.7698200


def _f(u, c):
    x, y, z = u
    return np.array([-y - z, x + A * y, B + z * (x - c)])


def _jac(u, c):
    x, y, z = u
    return np.array([[0.0, -1.0, -1.0], [1.0, A, 0.0], [z, 0.0, x - c]])


@pytest.fixture(scope="module")
def rossler():
    fam = FieldFamily(_f, _jac, 3, section=1, amplitude=4.0, steps_per_arc=60)
    # the stable period-1 orbit at c = 2.5 crosses y = 0 near x = -3.707, z = 0.034
    start, system = first_point(fam, np.array([-3.707, 0.0, 0.034]), 5.75, 2.5)
    primary = continue_orbits(fam, start, system, 2.5, 3.2, ds=0.02, ds_max=0.05)
    (i, k), = period_doubling_points(primary.points)
    pd = locate_period_doubling(system, primary.points, i, k)
    first, doubled_system = doubled_start(system, pd)
    doubled = continue_orbits(fam, first, doubled_system, 2.5, 3.2, ds=0.02, ds_max=0.05)
    return fam, primary, pd, first, doubled


def test_the_period_doubling_point_is_located(rossler):
    """One flip between 2.5 and 3.2, located at the reference c to 1e-5 (RK4, T/240 steps: found to
    ~1e-6) with its multiplier at −1 to 1e-7 and the primary period to 1e-5."""
    _, primary, pd, _, _ = rossler
    assert pd.param == pytest.approx(C_PD, abs=1e-5)
    assert pd.period == pytest.approx(T_PD, rel=1e-5)
    assert pd.multiplier == pytest.approx(-1.0, abs=1e-7)
    i, k = pd.between
    assert primary.points[i].param < pd.param < primary.points[k].param
    assert primary.points[i].stable and not primary.points[k].stable       # the period-1 orbit loses stability


def test_the_doubled_branch_starts_at_twice_the_period_and_separates(rossler):
    """The new branch's first orbit lies at the flip (c within 2e-3, period 2T to 1e-4), on the side
    where the period-1 orbit is unstable (supercritical); it is stable (its multiplier from the squared
    −1 just inside the circle) and, away from the point, a true period-2 orbit: its state after one
    primary period is far from its start (the doubled primary orbit's would be on it), its period is not
    twice the primary's, and it stays stable up to c = 3.2 while the primary orbit is unstable."""
    fam, primary, pd, first, doubled = rossler
    assert first.param == pytest.approx(pd.param, abs=2e-3) and first.param > pd.param
    assert first.period == pytest.approx(2 * pd.period, rel=1e-4)
    assert first.states.shape[0] == 2 * pd.x[:-2].size // 3
    assert first.stable
    assert doubled.end == "upper parameter bound reached" and doubled.jumps == ()
    last = doubled.points[-1]
    assert last.param == pytest.approx(3.2, abs=1e-9)
    m = last.states.shape[0] // 2
    assert np.linalg.norm(last.states[m] - last.states[0]) > 1.0        # y(T) far from y(0): period 2
    top = primary.points[-1]
    assert top.param == pytest.approx(3.2, abs=1e-9) and not top.stable
    assert abs(last.period - 2 * top.period) > 1e-3 * last.period
    for q in doubled.points:
        assert abs(q.y0[1]) < 1e-6                                     # on the section
        assert q.stable
        rest = np.delete(np.abs(np.array(q.multipliers)), q.trivial_index)
        assert np.max(rest) < 1.0
    # the orbit closes after 2T (not after T): integrate its first state over the two halves
    y = last.y0
    for _ in range(2 * m):
        y, _ = fam.arc(y, last.period / (2 * m), last.param)
    assert np.linalg.norm(y - last.y0) < 1e-6
    assert math.isfinite(pd.residual) and pd.residual < 1e-7


def test_a_bad_step_is_refused(rossler):
    """A non-positive switching step names the option."""
    _, primary, pd, _, _ = rossler
    from frbenv.bifurcation.arc_system import _System
    with pytest.raises(InputError, match="step"):
        doubled_start(_System(FieldFamily(_f, _jac, 3, section=1), 4, 1.0, 1.0), pd, step=0.0)


def test_the_diagram_refuses_period_doubling_branches_without_arclength():
    """Branch switching needs the pseudo-arclength branch: with natural continuation the option is
    refused by name before anything is computed."""
    import frbenv
    from frbenv.bifurcation.continuation import bifurcation
    with pytest.raises(InputError, match="period_doubling"):
        bifurcation(frbenv.load_design(), 50_000.0, 60_000.0, continuation="natural", period_doubling=True)
