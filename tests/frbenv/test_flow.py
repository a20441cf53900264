"""Flow (the run-up model at constant speed): its derivative reads no state of an earlier call."""
import numpy as np

import frbenv
from frbenv.nonlinear.flow import Flow

DESIGN = frbenv.load_design()


def test_derivative_ignores_film_forces_cached_by_an_earlier_call():
    flow = Flow(DESIGN, 100_000.0)
    y = flow.y_eq.copy()
    y[2 * flow.nm + 1] -= 4e-6
    fresh = Flow(DESIGN, 100_000.0).derivative(y)
    w = flow._work
    w.have[:] = 1                     # as a ring Newton that failed mid-step leaves them
    w.fcache[:] = 1e9
    np.testing.assert_array_equal(flow.derivative(y), fresh)
