"""The benchmark tasks (issue 30): definitions, shipped references, the tabular fidelity against live
evaluations, seeded resets, scores and the registered environments."""
import dataclasses
import hashlib
import itertools
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import frbenv.envs  # noqa: F401  (registers the ids)
from frbenv.envs.registration import TASK_IDS
from frbenv.evaluation.tasks import TASKS, ReferenceTable, Task, task_spec
from frbenv.evaluation.tasks.problem import check_pinned
from frbenv.evaluation.tasks.specs import L9, HELDOUT_CONTEXTS, l9_contexts
from frbenv.evaluation.tasks.table import DATA_DIR
from frbenv.model.errors import InputError

STEADY = [t for t, s in TASKS.items() if s.metric == "steady" and (DATA_DIR / f"{s.file_stem}.npz").exists()]


def test_every_task_is_registered_with_gymnasium():
    assert TASK_IDS == tuple(TASKS)
    for tid in TASK_IDS:
        assert tid in gym.registry and gym.registry[tid].kwargs == {"task": tid}


def test_l9_is_an_orthogonal_array_and_the_heldout_contexts_are_not_in_it():
    assert len(set(L9)) == 9
    for a, b in itertools.combinations(range(3), 2):              # every pair of factors: a full 3 x 3
        assert sorted((row[a], row[b]) for row in L9) == sorted(itertools.product(range(3), repeat=2))
    train = l9_contexts()
    assert all(h not in train for h in HELDOUT_CONTEXTS)
    for spec in TASKS.values():
        assert not spec.contextual or all(dict(h) not in spec.contexts for h in spec.heldout)


def test_a_task_built_with_another_metric_version_refuses_to_load():
    spec = task_spec("Steady2D-v0")
    check_pinned(spec)
    stale = dataclasses.replace(spec, pinned={**spec.pinned, "steady_point_version": spec.pinned["steady_point_version"] - 1})
    with pytest.raises(InputError, match="needs a new version"):
        Task(stale)


def test_the_shipped_references_are_small_and_data_only():
    files = sorted(DATA_DIR.glob("*"))
    assert sum(p.stat().st_size for p in files) < 20e6
    for p in files:
        if p.suffix == ".npz":
            with np.load(p, allow_pickle=False) as z:           # an object array would raise here
                assert all(z[k].dtype != object for k in z.files)


@pytest.mark.parametrize("tid", STEADY)
def test_a_table_holds_the_store_keys_of_its_task(tid, tmp_path):
    """The table's keys are the ones the task's objective computes (a sample), their digest the table
    key the task pins: a changed metric changes both."""
    from frbenv.evaluation.tasks.live import grid_axes, live_objective, point_key
    from frbenv.infra.keys import evaluation_key
    from frbenv.infra.store import EvaluationStore
    task = Task(tid)
    t = task.table
    assert t.table_key == hashlib.sha256(b"\n".join(t.keys.ravel())).hexdigest()
    assert task.spec.pinned.get("table_key") == t.table_key
    axes = grid_axes(task.spec)
    rng = np.random.default_rng(0)
    with EvaluationStore(tmp_path / "k.db") as st:
        obj = live_objective(task.spec, store=st)
        for _ in range(3):
            k, i, j = (int(rng.integers(n)) for n in t.keys.shape)
            ctx = task.spec.all_contexts()[k]
            key = evaluation_key(*point_key(obj, {task.names[0]: axes[0][i], task.names[1]: axes[1][j]}, ctx))
            assert key.encode() == t.keys[k, i, j]
        obj.close()


@pytest.mark.parametrize("tid", STEADY)
def test_tabular_at_a_node_is_the_table_and_reference_anchors_score_0_and_1(tid):
    task = Task(tid)
    t = task.table
    ctx = task.contexts[0]
    ref = task.reference(ctx)
    x = [ref["x"][n] for n in task.names]
    r = task.objective(x, "tabular", ctx)
    assert r["feasible"] and r["amplitude_um"] == pytest.approx(ref["amplitude_um"], rel=1e-12)
    assert r["amplitude_uncertainty_um"] == pytest.approx(ref["amplitude_uncertainty_um"], rel=1e-9)
    assert task.normalised_score(ref["value"], ctx) == pytest.approx(1.0)
    assert task.normalised_score(ref["random_value"], ctx) == pytest.approx(0.0, abs=1e-12)
    assert task.regret(r["value"], ctx) == pytest.approx(0.0, abs=1e-12)
    bad = np.argwhere(t.status[0] != 0)
    if len(bad):                                            # an infeasible node: the contact penalty
        i, j = bad[0]
        r = task.objective([t.axes[0][i], t.axes[1][j]], "tabular", ctx)
        assert not r["feasible"] and r["value"] == -10.0


def test_tabular_agrees_with_live_within_the_uncertainty_at_held_out_points():
    """Two points between the grid nodes (drawn by a seeded generator, not chosen) of Steady2D, each
    computed live (about 1-2 s), and one grid node recomputed: the same number as the table's."""
    task = Task("Steady2D-v0")
    rng = np.random.default_rng(30)
    axes = task.table.axes
    for _ in range(2):
        i, j = (int(rng.integers(5, len(a) - 5)) for a in axes)
        fx, fy = rng.uniform(0.25, 0.75, size=2)
        x = [axes[0][i] + fx * (axes[0][1] - axes[0][0]), axes[1][j] + fy * (axes[1][1] - axes[1][0])]
        tab, live = task.objective(x, "tabular"), task.live(x)
        assert tab["feasible"] == live["feasible"]
        if live["feasible"]:
            gap = abs(tab["amplitude_um"] - live["amplitude_um"])
            assert gap <= tab["amplitude_uncertainty_um"] + live["amplitude_uncertainty_um"], (x, tab, live)
    node = [float(axes[0][20]), float(axes[1][12])]
    live, tab = task.live(node), task.objective(node, "tabular")
    assert live["amplitude_um"] == pytest.approx(tab["amplitude_um"], rel=1e-9)
    ctask = Task("SteadyContextual-v0")            # the contextual table at a held-out context (about 2 s)
    ctx = ctask.heldout_contexts[1]
    (ax0, ax1) = ctask.table.axes
    x = [ax0[3] + 0.4 * (ax0[1] - ax0[0]), ax1[6] + 0.7 * (ax1[1] - ax1[0])]
    tab, live = ctask.objective(x, "tabular", ctx), ctask.live(x, ctx)
    assert tab["feasible"] and live["feasible"]          # a settled whirl there, so the values are compared
    gap = abs(tab["amplitude_um"] - live["amplitude_um"])
    assert gap <= tab["amplitude_uncertainty_um"] + live["amplitude_uncertainty_um"], (x, tab, live)


def test_seeded_reset_and_splits():
    task = Task("SteadyContextual-v0")
    draws = [task.reset(seed=s) for s in range(20)]
    assert draws == [Task("SteadyContextual-v0").reset(seed=s) for s in range(20)]
    assert all(d in task.contexts for d in draws) and len({tuple(d.values()) for d in draws}) > 3
    assert task.reset(seed=1, split="heldout") in task.heldout_contexts
    with pytest.raises(InputError, match="split"):
        task.reset(split="test")


def test_bad_input_names_the_option():
    task = Task("Steady2D-v0")
    with pytest.raises(InputError, match=r"x\['inner'\].*design space"):
        task.objective([2.0, 1.0])
    with pytest.raises(InputError, match="fidelity must be one of tabular, steady"):
        task.objective([1.0, 1.0], fidelity="runup")
    with pytest.raises(InputError, match="shape"):
        task.objective([1.0, 1.0, 1.0])
    with pytest.raises(InputError, match="give context="):
        Task("Linear4DContextual-v0").objective([1.0, 1.0, 1.0, 1.0])
    with pytest.raises(InputError, match="not one of the table's contexts"):
        task.objective([1.0, 1.0], "tabular", {"inlet_temperature_c": 100.0, "speed_rpm": 2e5, "unbalance_scale": 1.0})
    with pytest.raises(ValueError, match="unknown task"):
        Task("frbenv/Nope-v0")


def test_the_linear_reference_is_the_live_value_at_its_optimum():
    task = Task("Linear2D-v0")
    ref = task.reference()
    live = task.objective([ref["x"][n] for n in task.names])
    assert live["value"] == pytest.approx(ref["value"], abs=1e-9) and live["uncertainty"] == 0.0
    assert ref["random_value"] < ref["value"]
    assert task.nominal_cost_s("linear") == 0.003


def test_the_environment_steps_on_the_table_as_the_task_objective_says():
    env = gym.make("frbenv/Steady2D-v0")
    obs, info = env.reset(seed=0)
    assert np.all(obs == 0) and info["context"] == Task("Steady2D-v0").contexts[0]
    a = np.array([0.3, -0.4], dtype=np.float32)
    _, reward, terminated, _, info = env.step(a)
    task = env.unwrapped.task
    x = task.design_space.from_unit(a)
    assert reward == pytest.approx(task.objective(x, "tabular")["value"], rel=1e-12)
    assert terminated and info["task"]["feasible"] and math.isfinite(info["task"]["normalised_score"])
    assert info["task"]["nominal_cost_s"] == task.nominal_cost_s("steady")
    env.close()
    venv = gym.make_vec("frbenv/Steady2D-v0", num_envs=4, vectorization_mode="vector_entry_point",
                        autoreset_mode="SameStep")
    venv.reset(seed=0)
    _, r, term, _, _ = venv.step(np.tile(a, (4, 1)))
    assert np.allclose(r, reward) and term.all()
    venv.close()


def test_the_task_environments_refuse_what_the_task_fixes():
    with pytest.raises(ValueError, match="the task fixes"):
        gym.make("frbenv/Steady2D-v0", design_space=["inner"])
    assert Path(DATA_DIR).is_dir()


def test_a_table_with_another_key_or_format_is_refused(tmp_path, monkeypatch):
    import json

    import frbenv.evaluation.tasks.problem as problem
    with np.load(DATA_DIR / "Steady2D-v0.npz", allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta_json"]))
    np.savez(tmp_path / "Steady2D-v0.npz", **{**arrays, "meta_json": np.array(json.dumps({**meta, "table_key": "0" * 64}))})
    monkeypatch.setattr(problem, "DATA_DIR", tmp_path)
    with pytest.raises(InputError, match="the reference changed"):
        Task("Steady2D-v0").table
    np.savez(tmp_path / "old.npz", **{**arrays, "meta_json": np.array(json.dumps({**meta, "format": 0}))})
    with pytest.raises(InputError, match="table format"):
        ReferenceTable.load(tmp_path / "old.npz")


def test_score_a_policy_function_on_the_heldout_contexts():
    from agents.evaluate import score
    task = Task("Linear4DContextual-v0")
    report = score(lambda obs: np.array([1.0, 1.0, -1.0, -1.0]), "Linear4DContextual-v0")
    assert report["contexts"] == "heldout" and len(report["per_context"]) == len(task.heldout_contexts)
    for row in report["per_context"]:
        assert row["context"] in task.heldout_contexts and row["regret"] >= -1e-9
        assert row["normalised_score"] == pytest.approx(task.normalised_score(row["value"], row["context"]))
    # the best constant design is not optimal everywhere: the task needs its context
    assert report["median_regret"] > 0.01
    with pytest.raises(InputError, match="finite numbers"):
        score(lambda obs: np.array([np.nan] * 4), task)


def test_the_environment_observation_is_the_task_observation():
    env = gym.make("frbenv/SteadyContextual-v0", fidelity="steady", warm_up=False)     # no step: nothing computed
    obs, info = env.reset(seed=3)
    task = env.unwrapped.task
    assert np.array_equal(obs, task.observation(info["context"])) and info["context"] in task.contexts
    _, info = env.reset(seed=3)[0], env.reset(options={"context": task.contexts[4]})[1]
    assert info["context"] == task.contexts[4]
    env.close()


def test_every_task_has_its_section_in_docs_tasks_md():
    text = (Path(__file__).resolve().parents[2] / "docs" / "tasks.md").read_text(encoding="utf-8")
    for tid in TASKS:
        assert f"\n## {tid}\n" in text, tid


def test_a_task_environment_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env
    env = gym.make("frbenv/Steady2DSAE30-v0")
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
