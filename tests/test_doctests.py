"""The public API's examples run as doctests (numpydoc "Examples" sections): the docstrings that a
user copies first. Each listed object's examples must exist and pass."""
import doctest
import sys

import pytest

from agents.evaluate import regret_stats
from agents.train import env_id
from frbenv.envs.design_env import ClearanceDesignEnv
from frbenv.envs.registration import make_env, register_envs
from frbenv.envs.tuning_env import ClearanceTuningEnv
from frbenv.bifurcation.hopf import hopf_points
from frbenv.bifurcation.lyapunov import first_lyapunov
from frbenv.bifurcation.maps import steady_amplitude
from frbenv.bifurcation.settled import SettledSettings, rest_floor_m
from frbenv.evaluation.objective import Objective
from frbenv.evaluation.spaces import design_space, nominal_context
from frbenv.films.short import short_bearing_force
from frbenv.interop.ross import film_tables, ring_node, ross_unbalance
from frbenv.linear.batch import screen_batch
from frbenv.linear.labels import undamped_local, whirl_direction
from frbenv.linear.modes import stability
from frbenv.linear.points import evaluate_point
from frbenv.model.design import Design, FloatingRingBearing, load_design
from frbenv.model.oil import film_viscosities_pa_s
from frbenv.model.tip import tip_margins
from frbenv.nonlinear.result import RunUp
from frbenv.plots.linear import campbell as plot_campbell
from frbenv.plots.linear import logdec_map as plot_logdec_map
from frbenv.nonlinear.runup import simulate
from frbenv.rotor.fe import assemble, static_deflection
from frbenv.signal.peaks import shape_from_phase
from frbenv.signal.series import sample_rate_hz
from frbenv.signal.waterfall import waterfall
from frbenv.thermal.curve import film_viscosities_pa_s as thermal_film_viscosities
from surrogate.acquisition import probability_of_improvement
from surrogate.bo import BayesianOptimizer
from surrogate.campaign import optimize
from frbenv.evaluation.tasks import Task
from frbenv.evaluation.tasks.scoring import score_policy
from frbenv.evaluation.tasks.stats import iqm
from frbenv.linear.eigen import logdec
from surrogate.constrained import hypervolume_2d
from surrogate.gp import GPSurrogate
from surrogate.robust import corner_names, tolerance_corners

OBJECTS = [load_design, Design.with_clearances, FloatingRingBearing, stability, evaluate_point, film_viscosities_pa_s,
           short_bearing_force, assemble, static_deflection,
           thermal_film_viscosities, Objective, design_space, nominal_context, screen_batch, plot_campbell, plot_logdec_map, simulate, RunUp, waterfall,
           sample_rate_hz, shape_from_phase, register_envs, make_env,
           ClearanceDesignEnv, ClearanceTuningEnv, optimize, BayesianOptimizer, GPSurrogate,
           probability_of_improvement, corner_names, tolerance_corners, hypervolume_2d, env_id, regret_stats,
           film_tables, ring_node, ross_unbalance, whirl_direction, undamped_local, tip_margins, hopf_points,
           steady_amplitude, SettledSettings, rest_floor_m, first_lyapunov, Task, score_policy, iqm, logdec]


@pytest.mark.parametrize("obj", OBJECTS, ids=lambda o: o.__qualname__)
def test_the_examples_run(obj):
    module = sys.modules[obj.__module__]        # the examples see their module's names, as doctest's do
    tests = doctest.DocTestFinder(recurse=False).find(obj, obj.__qualname__, globs=dict(vars(module)))
    examples = sum(len(t.examples) for t in tests)
    assert examples >= 1, f"{obj.__qualname__} has no Examples section"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {obj.__qualname__} failed"
