"""Vector environments (frbenv.envs.vector): Gymnasium 1.x vector API, step-for-step equality with N
single environments (gymnasium's SyncVectorEnv over gym.make), autoreset, bad actions, batching."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, VectorEnv

import frbenv.envs  # noqa: F401  (registers the ids)
from frbenv.envs.vector import ClearanceDesignVectorEnv, ClearanceTuningVectorEnv

DESIGN, TUNING = "frbenv/ClearanceDesign-v0", "frbenv/ClearanceTuning-v0"
N = 3
KW = {"fidelity": "linear", "context": {"speed_rpm": (180_000.0, 220_000.0)}}


def _pair(env_id, **kwargs):
    ours = gym.make_vec(env_id, num_envs=N, vectorization_mode="vector_entry_point", **KW, **kwargs)
    sync = gym.make_vec(env_id, num_envs=N, vectorization_mode="sync", **KW, **kwargs)
    return ours, sync


@pytest.fixture(scope="module")
def design_pair():
    ours, sync = _pair(DESIGN)
    yield ours, sync
    ours.close()
    sync.close()


@pytest.fixture(scope="module")
def tuning_pair():
    ours, sync = _pair(TUNING, max_episode_steps=2)
    yield ours, sync
    ours.close()
    sync.close()


def _same(a, b, *, infos=("reward_raw", "objective", "parameters", "context", "fidelity", "action_clipped")):
    (oa, ra, ta, ua, ia), (ob, rb, tb, ub, ib) = a, b
    np.testing.assert_allclose(oa, ob, rtol=0, atol=1e-6)
    np.testing.assert_allclose(ra, rb, rtol=1e-12)
    np.testing.assert_array_equal(ta, tb)
    np.testing.assert_array_equal(ua, ub)
    assert sorted(k for k in ia if k != "cost_s" and k != "_cost_s") == \
        sorted(k for k in ib if k != "cost_s" and k != "_cost_s")
    for k in infos:
        if k in ib:
            assert str(ia[k]) == str(ib[k]), k
            np.testing.assert_array_equal(ia["_" + k], ib["_" + k])


def test_make_vec_gives_our_vector_env(design_pair, tuning_pair):
    ours, _ = design_pair
    assert isinstance(ours, ClearanceDesignVectorEnv) and isinstance(ours, VectorEnv)
    assert isinstance(tuning_pair[0], ClearanceTuningVectorEnv)
    assert ours.num_envs == N and ours.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert ours.observation_space.shape == (N,) + ours.single_observation_space.shape
    assert ours.action_space.shape == (N, 2) and ours.single_action_space.shape == (2,)
    assert tuning_pair[0].max_episode_steps == 2
    default = gym.make_vec(TUNING, num_envs=1, vectorization_mode="vector_entry_point", warm_up=False)
    assert default.max_episode_steps == 20
    default.close()


def test_vector_checks(design_pair):
    """What gymnasium's env checker asks of an env, for the vector form: reset determinism under a
    seed, observations in the space, returned arrays not reused, step return types."""
    env, _ = design_pair
    o1, _ = env.reset(seed=3)
    o2, _ = env.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    assert env.observation_space.contains(o1)
    o3, _ = env.reset(seed=4)
    assert not np.array_equal(o1, o3)
    obs, rew, term, trunc, info = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs) and obs is not env._obs
    assert rew.dtype == np.float64 and rew.shape == (N,)
    assert term.dtype == np.bool_ and trunc.dtype == np.bool_ and isinstance(info, dict)
    obs[:] = 5.0
    assert env.observation_space.contains(env._obs)
    with pytest.raises(ValueError, match="reset_mask"):
        env.reset(options={"reset_mask": np.zeros(N, dtype=bool)})


def test_design_matches_single_envs_with_autoreset(design_pair):
    ours, sync = design_pair
    a_obs, a_info = ours.reset(seed=11)
    b_obs, b_info = sync.reset(seed=11)
    np.testing.assert_allclose(a_obs, b_obs, atol=1e-6)
    assert str(a_info["context"]) == str(b_info["context"])
    rng = np.random.default_rng(0)
    for _ in range(4):                        # step, autoreset, step, autoreset
        actions = rng.uniform(-1.2, 1.2, size=(N, 2))
        _same(ours.step(actions), sync.step(actions))


def test_tuning_matches_single_envs_with_truncation(tuning_pair):
    ours, sync = tuning_pair
    ours.reset(seed=5, options={"context": {"speed_rpm": 200_000.0}})
    sync.reset(seed=5, options={"context": {"speed_rpm": 200_000.0}})
    rng = np.random.default_rng(1)
    truncated = False
    for _ in range(4):                        # 2 steps, truncation, autoreset, 1 step
        actions = rng.uniform(-1, 1, size=(N, 2))
        a, b = ours.step(actions), sync.step(actions)
        _same(a, b)
        np.testing.assert_allclose(a[4]["metrics"]["linear"]["min_logdec"], b[4]["metrics"]["linear"]["min_logdec"])
        truncated = truncated or bool(a[3].any())
    assert truncated


def test_bad_actions_refuse_the_whole_batch(design_pair):
    ours, sync = design_pair
    ours.reset(seed=2)
    sync.reset(seed=2)
    before = dict(ours.objective.stats)
    bad = np.zeros((N, 2))
    bad[1, 0] = np.nan
    with pytest.raises(ValueError, match=r"environment 1 of 3.*finite"):
        ours.step(bad)
    with pytest.raises(ValueError, match=r"shape \(3, 2\)"):
        ours.step(np.zeros((N + 1, 2)))
    with pytest.raises(ValueError, match="shape"):
        ours.step(np.zeros(2))
    assert ours.objective.stats["computed"] == before["computed"]
    good = np.full((N, 2), 0.25)
    _same(ours.step(good), sync.step(good))     # nothing was lost: the same state as never-refused


def test_batch_core_equals_single_evaluations(design_pair):
    ours, _ = design_pair
    obj = ours.objective
    ctx = {"inlet_temperature_c": 100.0, "speed_rpm": 200_000.0, "unbalance_scale": 1.0}
    X = np.array([[0.9, 1.0], [1.3, 1.2], [0.9, 1.0]])
    batch = obj.evaluate_batch(X, [ctx] * 3, need_linear=True)
    single = [obj.evaluate(dict(zip(obj.space.names, x)), ctx, need_linear=True) for x in X]
    assert [b["reward"] for b in batch] == [s["reward"] for s in single]
    with pytest.raises(ValueError, match="contexts"):
        obj.evaluate_batch(X, [ctx])


class _Mean:
    """A surrogate: mean = inner − outer, std = 0.1; counts its predict calls."""
    calls = 0

    def predict(self, X, return_std=False):
        type(self).calls += 1
        X = np.asarray(X)
        return X[:, 0] - X[:, 1], np.full(len(X), 0.1)


def test_surrogate_fidelity_predicts_once_per_batch():
    env = gym.make_vec(DESIGN, num_envs=4, vectorization_mode="vector_entry_point", fidelity="surrogate",
                       surrogate=_Mean(), surrogate_kappa=1.0, warm_up=False)
    env.reset(seed=0)
    _Mean.calls = 0
    actions = np.linspace(-1, 1, 8).reshape(4, 2)
    _, rew, *_ = env.step(actions)
    assert _Mean.calls == 1
    values = [env.envs[0].design_space.from_unit(a) for a in actions]
    np.testing.assert_allclose(rew, [v["inner"] - v["outer"] - 0.1 for v in values])
    env.close()
