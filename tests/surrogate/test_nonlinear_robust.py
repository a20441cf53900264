"""Robust nonlinear-first search and tolerance boxes (surrogate.nonlinear_loop): the robust method's
value is the worst steady whirl over each design's tolerance box, every box inside the bounds; a
tolerance check states whether the box leaves the bounds; an optimum on a bound is warned about."""
import json

import numpy as np
import pytest

import frbenv
from frbenv.bifurcation.maps import steady_amplitude, steady_point
from frbenv.cli import main
from surrogate._common import BoundWarning, bounds_touched
from surrogate.nonlinear_loop import SteadyProblem, run_nonlinear_campaign

DESIGN = frbenv.load_design()
BOUNDS = [(0.78, 1.65), (0.84, 1.40)]
FRACTIONS = (0.7, 1.0)
ROBUST_BOUNDS = [(1.0, 1.4), (0.84, 0.94)]        # feasible boxes (film eccentricity <= 0.95) on this sweep
TOL = (0.05, 0.02)


def test_bounds_touched_names_the_bound():
    names = ("inner", "outer")
    assert bounds_touched({"inner": 0.78, "outer": 1.0}, names, BOUNDS) == ["inner = 0.78 (lower bound)"]
    assert bounds_touched({"inner": 1.0, "outer": 1.3999}, names, BOUNDS) == ["outer = 1.4 (upper bound)"]
    assert bounds_touched({"inner": 1.0, "outer": 1.0}, names, BOUNDS) == []


def test_robust_steady_search_is_the_worst_of_each_box_inside_the_bounds(tmp_path):
    problem = SteadyProblem.make(DESIGN, ("inner", "outer"), ROBUST_BOUNDS, fractions=FRACTIONS)
    s = run_nonlinear_campaign(problem, method="robust", budget=3, store=str(tmp_path / "r.db"), levels=3,
                               tolerance=TOL, seed=1)
    assert s["evaluations"] == 3 and s["n_feasible"] >= 1
    best = s["best"]
    t = s["tolerance_check"]
    assert t["inside_bounds"] and t["outside_bounds"] == []
    for c in t["corners"].values():                       # every corner inside the search box
        assert ROBUST_BOUNDS[0][0] - 1e-12 <= c["inner"] <= ROBUST_BOUNDS[0][1] + 1e-12
        assert ROBUST_BOUNDS[1][0] - 1e-12 <= c["outer"] <= ROBUST_BOUNDS[1][1] + 1e-12
    # the told value is the worst of the box: recomputed here, point by point, from the steady metric
    amps = []
    for di in (-TOL[0], 0.0, TOL[0]):
        for do in (-TOL[1], 0.0, TOL[1]):
            if (di == 0.0) != (do == 0.0):
                continue                                  # the centre and the four corners
            m = steady_point(DESIGN, {"inner": best["inner"] + di, "outer": best["outer"] + do},
                             DESIGN.max_speed_rpm, station="compressor_nose", fractions=FRACTIONS)
            got = steady_amplitude(m, "top")
            amps.append(np.inf if got is None else got[0])
    assert best["amplitude_um"] == pytest.approx(max(amps), rel=1e-12)
    assert t["box_worst_amplitude_um"] == pytest.approx(max(amps), rel=1e-12)
    assert max(amps) > amps[2]                            # worse than its centre alone (index 2: 0, 0)


def test_robust_needs_a_tolerance_that_fits(tmp_path):
    problem = SteadyProblem.make(DESIGN, ("inner", "outer"), BOUNDS, fractions=FRACTIONS)
    with pytest.raises(ValueError, match="needs a --tolerance > 0"):
        run_nonlinear_campaign(problem, method="robust", budget=1, store=str(tmp_path / "a.db"))
    with pytest.raises(ValueError, match="fits the bounds of outer"):
        run_nonlinear_campaign(problem, method="robust", budget=1, store=str(tmp_path / "b.db"), tolerance=0.3)


def test_a_bound_optimum_is_warned_and_its_tolerance_box_stated_outside(tmp_path, capsys):
    """A 2-level grid has only corner designs: the optimum sits on two bounds, and the best design's
    tolerance box leaves the search box; both are stated (stderr and JSON)."""
    argv = ["optimize", "--fidelity", "steady", "--method", "grid", "--levels", "2", "--budget", "4",
            "--sweep", "0.7,1", "--tolerance", "0.05", "--store", str(tmp_path / "g.db"),
            "--out", str(tmp_path / "o"), "--quiet"]
    assert main([*argv, "--json"]) == 0
    out = capsys.readouterr()
    s = json.loads(out.out)
    assert len(s["on_bounds"]) == 2
    t = s["tolerance_check"]
    assert not t["inside_bounds"] and len(t["outside_bounds"]) == 2
    assert s["over"] == "range"                           # frb optimize's default: the operating range
    problem = SteadyProblem.make(DESIGN, ("inner", "outer"), None, fractions=FRACTIONS, over="range")
    with pytest.warns(BoundWarning, match="sits on the search bound"):
        run_nonlinear_campaign(problem, method="grid", levels=2, budget=4, store=str(tmp_path / "g.db"),
                               campaign=s["campaign"], resume=True)
    assert main([*argv, "--resume", "--campaign", s["campaign"]]) == 0
    text = capsys.readouterr()
    assert text.err.count("warning: the optimum sits on the search bound") == 2
    assert "the box leaves the search bounds" in text.out
