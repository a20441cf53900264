"""agents/: SB3 training, saving/loading, YAML hyperparameters, CLI, per-context search baselines.

Budget ~90 s on 2 loaded cores: one SAC run of 800 steps (module fixture), tiny runs otherwise.
"""
from __future__ import annotations

import json

import importlib.util

import numpy as np
import pytest

from agents.evaluate import contexts, evaluate, optima
from agents.search import ContextProblem, bo_search, dense_optimum, random_search
from agents.train import HYPERPARAMS_DIR, fit_default_surrogate, hyperparams, load_agent, train

CORNER = (1.65, 1.40)       # default space: the largest clearances are the least unstable at every context


class _Capture:
    """An SB3 callback keeping the in-memory model and training env at the end of training."""

    def __new__(cls, box: dict):
        from stable_baselines3.common.callbacks import BaseCallback

        class C(BaseCallback):
            def _on_step(self):
                return True

            def _on_training_end(self):
                box["model"], box["env"] = self.model, self.training_env
        return C()


#: SB3 training, saved agents and the YAML hyperparameters need the [rl] extra; the searches and the
#: surrogate here do not, so those tests run on a core install too
needs_rl = pytest.mark.skipif(any(importlib.util.find_spec(m) is None for m in ("torch", "stable_baselines3", "yaml")),
                              reason="needs the [rl] extra (torch, stable-baselines3, PyYAML)")


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory):
    box = {}
    res = train("sac", "design", "linear", timesteps=800, seed=0, out=tmp_path_factory.mktemp("sac"),
                eval_freq=400, n_eval_episodes=5, callback=_Capture(box))
    return res, box


@pytest.fixture(scope="module")
def held_out():
    ctxs = contexts({}, 12)
    return ctxs, optima({}, ctxs, grid=7, polish=False)


@needs_rl
def test_short_sac_run_beats_random_policy_by_more_than_its_spread(sac_run, held_out):
    res, _ = sac_run
    assert res.wall_s < 60.0
    assert res.linear_evaluations == 800            # one linear reward per one-shot step (eval env separate)
    ctxs, opts = held_out
    rep = evaluate(res.model_path, ctxs=ctxs, optimum_results=opts)
    rnd = rep.random_reward
    assert rep.reward["mean"] > rnd["mean"] + rnd["std"], (rep.reward, rnd)
    # the policy learnt the physics: large clearances (the corner of the default space)
    designs = np.array([[r["design"]["inner"], r["design"]["outer"]] for r in rep.per_context])
    assert np.all(designs[:, 0] > 1.45) and np.all(designs[:, 1] > 1.25), designs
    # regret is optimum − reward, per context
    for row in rep.per_context:
        assert row["regret"] == pytest.approx(row["optimum"] - row["reward"])
    assert rep.regret["median"] < 0.15
    assert rep.evaluations_per_context == 1


@needs_rl
def test_save_load_reproduces_deterministic_actions(sac_run, tmp_path):
    res, box = sac_run
    obs = np.random.default_rng(3).uniform(-1, 1, size=(32, 3)).astype(np.float32)
    expected, _ = box["model"].predict(obs, deterministic=True)
    agent = load_agent(res.model_path)
    np.testing.assert_array_equal(agent.model.predict(obs, deterministic=True)[0], expected)
    np.testing.assert_allclose(np.array([agent.act(o) for o in obs]), expected, rtol=0, atol=1e-6)
    agent.model.save(tmp_path / "again.zip")
    from agents.files import load_model
    again = load_model(tmp_path / "again.zip", agent.config)       # pickle-free, with the run's config
    np.testing.assert_array_equal(again.predict(obs, deterministic=True)[0], expected)
    # the best model of the EvalCallback is a different file that loads too
    assert res.best_model_path is not None
    assert load_agent(res.best_model_path).act(obs[0]).shape == (2,)
    # a run directory means its final model (the callback's best is chosen on freshly drawn contexts)
    from pathlib import Path
    assert load_agent(Path(res.model_path).parent).path == load_agent(res.model_path).path


def test_the_optimum_grid_scales_with_dimension_and_refuses_unbounded_work():
    from agents.evaluate import optimum_grid
    from frbenv.model.errors import InputError
    assert [optimum_grid("linear", d, None, 20) for d in (2, 3, 4)] == [21, 8, 5]
    assert [optimum_grid("steady", d, None, 20) for d in (2, 3, 4)] == [7, 4, 3]
    assert optimum_grid("linear", 2, 41, 20) == 41
    with pytest.raises(InputError, match=r"--grid 21 in 4-D is 194481 linear evaluations per context .* about 3\.2 h"):
        optimum_grid("linear", 4, 21, 20)
    with pytest.raises(InputError, match="--grid 21 in 2-D is 441 steady"):
        optimum_grid("steady", 2, 21, 20)


@needs_rl
def test_vecnormalize_statistics_are_saved_and_applied(tmp_path):
    box = {}
    res = train("ppo", "design", "linear", timesteps=64, seed=1, out=tmp_path, overrides={
        "normalize": True, "n_steps": 32, "batch_size": 16, "n_epochs": 2}, eval_freq=32, n_eval_episodes=2,
        callback=_Capture(box))
    assert res.vecnormalize_path is not None and res.vecnormalize_path.endswith("vecnormalize.npz")
    assert not list(tmp_path.glob("*.pkl"))
    obs = np.random.default_rng(4).uniform(-1, 1, size=(16, 3)).astype(np.float32)
    venv = box["env"]
    assert np.any(venv.obs_rms.var != 1.0)           # statistics were learnt
    expected, _ = box["model"].predict(venv.normalize_obs(obs), deterministic=True)
    agent = load_agent(res.model_path)
    np.testing.assert_allclose(agent.obs_rms.mean, venv.obs_rms.mean)
    np.testing.assert_allclose(agent.obs_rms.var, venv.obs_rms.var)
    assert agent.clip_obs == venv.clip_obs and agent.epsilon == venv.epsilon
    np.testing.assert_allclose(np.array([agent.act(o) for o in obs]), expected, rtol=0, atol=1e-6)


@needs_rl
@pytest.mark.parametrize("algo", ["sac", "ppo"])
@pytest.mark.parametrize("env", ["design", "tuning"])
def test_every_yaml_entry_loads_and_trains(algo, env, tmp_path):
    hp = hyperparams(algo, env)
    assert hp["policy"] == "MlpPolicy" and hp["n_timesteps"] >= 1000
    tiny = {"learning_starts": 8, "batch_size": 8} if algo == "sac" else {"n_steps": 16, "batch_size": 8, "n_epochs": 1}
    res = train(algo, env, "linear", timesteps=16, seed=0, out=tmp_path, overrides=tiny, eval_freq=16, n_eval_episodes=1)
    agent = load_agent(res.model_path)
    cfg = json.loads((tmp_path / "config.json").read_text())
    assert cfg["hyperparams"]["learning_rate"] == hp["learning_rate"]
    assert (res.vecnormalize_path is not None) == bool(hp["normalize"])
    obs_dim = 3 if env == "design" else 2 + 12 + 3
    assert agent.act(np.zeros(obs_dim, dtype=np.float32)).shape == (2,)


@needs_rl
def test_hyperparameter_errors(tmp_path):
    bad = tmp_path / "bad.yml"
    bad.write_text("frbenv/ClearanceDesign-v0:\n  n_timesteps: 10\n  policy_kwargs: \"dict(net_arch=__import__('os'))\"\n")
    with pytest.raises(ValueError, match="policy_kwargs"):
        hyperparams("sac", "design", bad)
    with pytest.raises(ValueError, match="no entry"):
        hyperparams("sac", "tuning", bad)
    with pytest.raises(ValueError, match="algo"):
        hyperparams("dqn", "design")
    with pytest.raises(ValueError, match="env"):
        hyperparams("sac", "cartpole")
    assert sorted(p.name for p in HYPERPARAMS_DIR.glob("*.yml")) == ["ppo.yml", "sac.yml"]


@needs_rl
def test_cli_train_and_evaluate_end_to_end(tmp_path, capsys):
    from frbenv.cli import main
    out = tmp_path / "run"
    assert main(["train", "--timesteps", "40", "--seed", "2", "--out", str(out), "--eval-freq", "20",
                 "--eval-episodes", "2", "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["timesteps"] == 40 and summary["linear_evaluations"] == 40
    assert main(["evaluate", str(out / "model.zip"), "--contexts", "2", "--grid", "4", "--no-polish", "--json",
                 "--quiet"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["n_contexts"] == 2 and rep["evaluations_per_context"] == 1
    assert rep["optimum"]["evaluations_per_context"] == 16
    assert rep["regret"]["min"] >= -0.3          # a 4x4 grid optimum can be beaten a little, not by much
    assert main(["evaluate", str(tmp_path / "missing.zip")]) == 2
    assert "no such model file" in capsys.readouterr().err
    assert main(["train", "--surrogate", "x.joblib", "--out", str(out)]) == 2


@pytest.fixture(scope="module")
def gp():
    return fit_default_surrogate({}, grid=4, seed=0)


def test_default_surrogate_matches_linear_reward(gp):
    model, n = gp
    assert n == 4 * 4 * 9                  # 4 x 4 map at 3 temperatures x 3 top speeds
    assert model.input_names_ == ("inner", "outer", "inlet_temperature_c", "speed_rpm")
    problem = ContextProblem.from_env_kwargs({"inlet_temperature_c": 104.0, "speed_rpm": 201_000.0,
                                              "unbalance_scale": 1.0})
    X = np.random.default_rng(5).uniform([0.78, 0.84], [1.65, 1.40], size=(8, 2))
    truth = np.array([problem(x) for x in X])
    pred = model.predict(np.column_stack([X, np.full(8, 104.0), np.full(8, 201_000.0)]))
    assert np.sqrt(np.mean((pred - truth) ** 2)) < 0.05, (pred, truth)


@needs_rl
def test_cli_surrogate_fidelity(gp, tmp_path, capsys):
    from frbenv.cli import main
    path = gp[0].save(tmp_path / "gp.npz")
    out = tmp_path / "given"
    assert main(["train", "--fidelity", "surrogate", "--surrogate", str(path), "--timesteps", "20", "--out", str(out),
                 "--eval-freq", "20", "--eval-episodes", "1", "--quiet", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["linear_evaluations"] == 0    # a surrogate step costs no linear analysis
    agent = load_agent(out)
    assert agent.env_kwargs("surrogate")["surrogate"].input_names_ == gp[0].input_names_
    out = tmp_path / "default"             # without --surrogate: fit one on a coarse linear map first
    assert main(["train", "--fidelity", "surrogate", "--surrogate-grid", "3", "--timesteps", "20", "--out", str(out),
                 "--eval-freq", "20", "--eval-episodes", "1", "--quiet", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["linear_evaluations"] == 3 * 3 * 9
    assert (out / "surrogate.npz").is_file() and not list(out.glob("*.joblib"))


def test_search_baselines_on_the_default_space():
    ctx = {"inlet_temperature_c": 100.0, "speed_rpm": 210_000.0, "unbalance_scale": 0.5}
    problem = ContextProblem.from_env_kwargs(ctx)
    opt = dense_optimum(problem, grid=7, polish=False)
    assert opt.x == pytest.approx(CORNER) and opt.n_evaluations == 49
    assert opt.value == pytest.approx(problem(CORNER))
    bo = bo_search(problem, budget=12, seed=0)
    rnd = random_search(problem, budget=12, seed=0)
    assert bo.n_evaluations == 12 and rnd.n_evaluations == 12
    assert bo.value <= opt.value + 1e-9 and opt.value - bo.value < 0.01     # BO reaches the corner
    assert rnd.value < bo.value
    assert list(bo.best_so_far) == sorted(bo.best_so_far)
    with pytest.raises(ValueError, match="budget"):
        bo_search(problem, budget=0)
    with pytest.raises(ValueError, match="x must have 2"):
        problem([1.0])


@needs_rl
def test_surrogate_pretraining_charges_the_map_and_fine_tunes(held_out, tmp_path):
    from agents.pretrain import Curve, evaluations_to_reach, sample_efficiency
    ctxs, opts = held_out
    values = [o.value for o in opts[:2]]
    se = sample_efficiency({}, ctxs[:2], values, out=tmp_path, linear_steps=40, surrogate_steps=40,
                           finetune_steps=40, every=20, targets=(10.0,))
    lin, ft = se["linear_only"], se["finetune"]
    assert lin["steps"] == [0, 20, 40] and lin["evaluations"] == lin["steps"]
    assert se["surrogate_fit_evaluations"] == 324
    assert ft["steps"] == [0, 20, 40] and ft["evaluations"] == [324, 344, 364]   # fresh counter after init_model
    assert se["surrogate_phase"]["evaluations"] == [324, 324, 324]               # surrogate steps cost no linear analysis
    assert se["reach"]["10"] == {"target": 10.0, "linear_only": 0, "pretrained": 324, "gain": 0.0}
    assert all(m >= -0.3 for m in lin["median"] + ft["median"])                 # regret vs a 7x7 grid optimum
    c = Curve("x", steps=[0, 1], evaluations=[5, 9], median=[0.3, 0.1], q1=[0, 0], q3=[0, 0])
    assert evaluations_to_reach(c, 0.2) == 9 and evaluations_to_reach(c, 0.05) is None
