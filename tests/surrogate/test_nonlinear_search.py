"""Nonlinear-first search (`frb optimize --fidelity steady`, surrogate.nonlinear_loop): the steady
whirl metric has one store key shared by `frb map --fidelity steady`, the optimiser and the
environments' "steady" fidelity, and constrained BO on a small grid finds the grid's best cell."""
import json

import gymnasium as gym
import numpy as np
import pytest

import frbenv
import frbenv.envs  # noqa: F401
from frbenv.cli import main
from frbenv.infra.store import EvaluationStore

DESIGN = frbenv.load_design()
SWEEP = "0.7,1"
LEVELS = 4


def _count(db):
    with EvaluationStore(db) as st:
        return len(st.records("nonlinear"))


@pytest.fixture(scope="module")
def grid_map(tmp_path_factory):
    """A 4 x 4 nonlinear map in a store (the ground truth of the grid, computed once)."""
    tmp = tmp_path_factory.mktemp("nlsearch")
    db = tmp / "runs.db"
    assert main(["map", "--fidelity", "steady", "--grid", str(LEVELS), "--sweep", SWEEP, "--quiet",
                 "--out", str(tmp / "m"), "--store", str(db)]) == 0
    z = np.load(tmp / "m" / "nonlinear_map.npz")
    return {"db": db, "tmp": tmp, "x": z["x"], "y": z["y"], "top_pp_um": z["top_pp_um"],
            "ecc": z["max_eccentricity"], "n_stored": _count(db)}


def test_the_map_stores_one_record_per_point(grid_map):
    assert grid_map["n_stored"] == LEVELS * LEVELS


def test_bo_on_the_grid_finds_its_best_cell_and_recomputes_nothing(grid_map, capsys):
    pp = np.where(np.isfinite(grid_map["top_pp_um"]) & (grid_map["ecc"] <= 0.95), grid_map["top_pp_um"], np.inf)
    assert np.isfinite(pp).sum() >= 3, "the test grid needs feasible cells"
    i, j = np.unravel_index(int(np.argmin(pp)), pp.shape)
    budget = 12                                  # of 16 cells (the best sits at the eccentricity limit: 0.945 of 0.95)
    capsys.readouterr()
    assert main(["optimize", "--fidelity", "steady", "--over", "top", "--method", "bo", "--levels", str(LEVELS), "--budget",
                 str(budget), "--sweep", SWEEP, "--store", str(grid_map["db"]), "--out",
                 str(grid_map["tmp"] / "o"), "--quiet", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["evaluations"] == budget
    lucky = s["best_sample"]                     # the smallest measured whirl: the grid's best cell
    assert lucky["inner"] == pytest.approx(grid_map["x"][i], abs=1e-12)
    assert lucky["outer"] == pytest.approx(grid_map["y"][j], abs=1e-12)
    assert lucky["amplitude_um"] == pytest.approx(pp[i, j], rel=1e-12)
    # the recommendation is the best posterior mean (the GP knows each point's uncertainty): the
    # lucky cell, or one that ties with it within their uncertainties
    rec = s["best"]
    assert rec["chosen_by"] == "best posterior mean"
    assert rec["amplitude_um"] <= lucky["amplitude_um"] + 2 * (rec["uncertainty_um"] + lucky["uncertainty_um"])
    assert _count(grid_map["db"]) == grid_map["n_stored"]     # every point read back from the map's records
    assert (grid_map["tmp"] / "o" / "convergence.png").stat().st_size > 1000


def test_a_steady_environment_reads_the_maps_points(grid_map):
    env = gym.make("frbenv/ClearanceDesign-v0", fidelity="steady", store=str(grid_map["db"]),
                   steady={"fractions": (0.7, 1.0)}, warm_up=False,
                   context={"speed_rpm": float(DESIGN.max_speed_rpm),
                            "inlet_temperature_c": float(DESIGN.oil.inlet_temperature_c), "unbalance_scale": 1.0})
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(np.array([-1.0, 1.0], dtype=np.float32))   # grid corner (0, 3)
    stats = dict(env.unwrapped.objective.stats)
    env.close()
    assert stats["computed"] == 0 and stats["store_hits"] == 1
    b = DESIGN.floating_ring_bearings[0]
    ref_um = 2e6 * (b.inner_clearance_m + b.outer_clearance_m)
    pp = grid_map["top_pp_um"][0, -1]
    if np.isfinite(pp):
        assert not terminated
        assert reward == pytest.approx(-pp / ref_um, rel=1e-12)
    else:
        assert terminated and reward == -10.0


def test_nonlinear_optimize_refuses_linear_only_methods(grid_map, capsys):
    assert main(["optimize", "--fidelity", "steady", "--over", "top", "--method", "pareto", "--store",
                 str(grid_map["tmp"] / "x.db"), "--quiet"]) == 2
    assert "--fidelity steady takes --method bo, robust, mfbo, random, grid" in capsys.readouterr().err


def test_multifidelity_bo_spends_the_linear_screen_first(grid_map, capsys):
    """mfbo: the 9 x 9 linear grid (stored under the linear point key), then steady points by co-kriging EI."""
    assert main(["optimize", "--fidelity", "steady", "--over", "top", "--method", "mfbo", "--levels", str(LEVELS), "--budget", "5",
                 "--sweep", SWEEP, "--store", str(grid_map["db"]), "--out", str(grid_map["tmp"] / "mf"),
                 "--quiet", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["evaluations"] == 5 and s["linear_evaluations"] == 81
    with EvaluationStore(grid_map["db"]) as st:
        assert len(st.records("linear", campaign=f"optimize-nonlinear-mfbo-s0-{DESIGN.hash[:12]}:linear")) == 81
    pp = np.where(np.isfinite(grid_map["top_pp_um"]) & (grid_map["ecc"] <= 0.95), grid_map["top_pp_um"], np.inf)
    assert s["best"]["amplitude_um"] <= np.sort(pp.ravel())[2]       # among the grid's three best cells
