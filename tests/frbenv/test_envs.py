"""Gymnasium environments (issue 6): registration, both checkers, vector envs, fidelities, caching.

Rewards are checked against the analysis functions they must call (one physics path:
frbenv.linear.evaluate_point, the run-up reward formula of frbenv.evaluation.objective) and against the
physics of the baseline (linear screen: every design unstable at 220 krpm, min log dec ≈ −2 to −3).
"""
import functools
import itertools
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import frbenv
import frbenv.envs
from frbenv.envs import ENV_IDS, make_env, register_envs
from frbenv.evaluation.spaces import design_space
from frbenv.linear import evaluate_point

DESIGN_ID, TUNING_ID = ENV_IDS
BASE = frbenv.load_design()
T_NOM, TOP = 105.0, 220_000.0
BASE_SPACE = design_space(None)


def _nominal_linear(values, speed_rpm=TOP, temperature_c=T_NOM):
    return evaluate_point(BASE, {**values, "inlet_temperature_c": temperature_c}, speed_rpm)


def _action_for(env, values):
    return env.unwrapped.design_space.to_unit(values).astype(np.float32)


# ------------------------------------------------------------------------ registration, checkers
def test_registration_is_idempotent_with_the_documented_limits():
    assert register_envs() == ENV_IDS
    assert register_envs() == ENV_IDS
    assert gym.spec(DESIGN_ID).max_episode_steps is None
    assert gym.spec(TUNING_ID).max_episode_steps == 20
    assert gym.spec(DESIGN_ID).entry_point == "frbenv.envs.design_env:ClearanceDesignEnv"


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id):
    from gymnasium.utils.env_checker import check_env
    env = gym.make(env_id)
    check_env(env.unwrapped)          # includes the rgb_array render check through env.spec
    env.close()


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_stable_baselines3_check_env(env_id):
    pytest.importorskip("stable_baselines3", reason="SB3 is the [rl] extra")
    from stable_baselines3.common.env_checker import check_env
    env = gym.make(env_id)
    check_env(env.unwrapped, warn=True)
    env.close()


def test_spaces_and_return_types():
    for env_id, n_obs in ((DESIGN_ID, 3), (TUNING_ID, 2 + 12 + 3)):
        env = gym.make(env_id)
        for space in (env.observation_space, env.action_space):
            assert isinstance(space, gym.spaces.Box) and space.dtype == np.float32
            assert np.all(np.isfinite(space.low)) and np.all(np.isfinite(space.high))
            assert np.all(space.low == -1) and np.all(space.high == 1)
        assert env.observation_space.shape == (n_obs,) and env.action_space.shape == (2,)
        assert len(env.unwrapped.observation_names) == n_obs
        obs, info = env.reset(seed=3)
        assert obs.dtype == np.float32 and obs in env.observation_space
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
        assert obs.dtype == np.float32 and obs in env.observation_space
        assert info["fidelity"] == "linear" and info["cost_s"] > 0
        assert set(info["design"]["bearings"]) == {"compressor_side", "turbine_side"}
        env.close()


def test_seeded_reset_is_deterministic():
    a, b = gym.make(TUNING_ID), gym.make(TUNING_ID)
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    np.testing.assert_array_equal(oa, ob)
    a.action_space.seed(5)
    actions = [a.action_space.sample() for _ in range(4)]
    for act in actions:
        ra, rb = a.step(act), b.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1] == rb[1]
    oc, _ = a.reset(seed=12)
    assert not np.array_equal(oa, oc)
    ctx = b.reset(seed=11)[1]["context"]
    lo, hi = 0.8 * TOP, TOP
    assert lo <= ctx["speed_rpm"] <= hi and 90 <= ctx["inlet_temperature_c"] <= 120
    assert 0.25 <= ctx["unbalance_scale"] <= 1.0


# ------------------------------------------------------------------------ linear fidelity
def test_design_action_maps_onto_the_paper_domain_and_the_linear_screen():
    """Corners of [−1, 1]² are the paper's domain (inner 0.78–1.65, outer 0.84–1.40); the reward is
    evaluate_point's min log dec exactly; the nominal baseline at 220 krpm is unstable (≈ −2.3)."""
    env = gym.make(DESIGN_ID, context="nominal")
    for action, expected in (([-1, -1], {"inner": 0.78, "outer": 0.84}), ([1, 1], {"inner": 1.65, "outer": 1.40})):
        env.reset(seed=0)
        _, reward, terminated, truncated, info = env.step(np.array(action, dtype=np.float32))
        assert info["parameters"] == pytest.approx(expected, abs=1e-12)
        assert reward == _nominal_linear(info["parameters"]).min_logdec
        assert terminated is True and truncated is False
        c = info["design"]["bearings"]["compressor_side"]
        assert c["inner_clearance_m"] == pytest.approx(15e-6 * expected["inner"], rel=1e-12)
        assert c["outer_clearance_m"] == pytest.approx(45e-6 * expected["outer"], rel=1e-12)
    env.reset(seed=0)
    _, reward, *_ = env.step(_action_for(env, {"inner": 1.0, "outer": 1.0}))
    assert -3.0 < reward < -2.0
    assert reward == pytest.approx(_nominal_linear({"inner": 1.0, "outer": 1.0}).min_logdec, abs=1e-6)


def test_out_of_range_actions_are_clipped_and_non_finite_ones_raise():
    env = gym.make(DESIGN_ID, context="nominal")
    env.reset(seed=0)
    _, r_clip, *_, info = env.step(np.array([5.0, -7.0], dtype=np.float32))
    assert info["action_clipped"] is True
    env.reset(seed=0)
    _, r_edge, *_, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    assert r_clip == r_edge and info["action_clipped"] is False
    for bad in ([np.nan, 0.0], [0.0, np.inf]):
        env.reset(seed=0)
        with pytest.raises(ValueError, match="finite"):
            env.step(np.array(bad, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, dtype=np.float32))
    env.step(np.zeros(2, dtype=np.float32))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))


def test_worst_over_speeds_one_family_and_affine_normalisation():
    env = gym.make(DESIGN_ID, context="nominal", speeds=(0.5, 0.75, 1.0))
    env.reset(seed=0)
    _, reward, *_, info = env.step(_action_for(env, {"inner": 1.2, "outer": 1.1}))
    values = info["parameters"]
    ref = {s: _nominal_linear(values, s) for s in (0.5 * TOP, 0.75 * TOP, TOP)}
    assert reward == pytest.approx(min(p.min_logdec for p in ref.values()), abs=1e-9)
    assert len(info["metrics"]["objective_by_speed_rpm"]) == 3
    env = gym.make(DESIGN_ID, context="nominal", family="conical", reward_scale=0.5, reward_offset=1.0)
    env.reset(seed=0)
    _, reward, *_, info = env.step(_action_for(env, values))
    assert info["reward_raw"] == pytest.approx(ref[TOP].family_min_logdec["conical"], abs=1e-9)
    assert reward == pytest.approx(0.5 * info["reward_raw"] + 1.0, abs=1e-12)


def test_friction_power_penalty_and_budget():
    """reward = δ − w (P/P_ref − 1) − k max(0, P/B − 1), P and P_ref from the linear screen; Couette
    friction (docs/validation.md §4, T ∝ 1/c) makes the tight-clearance corner the lossy one."""
    tight, loose = {"inner": 0.78, "outer": 0.84}, {"inner": 1.65, "outer": 1.40}
    p_nom = _nominal_linear({"inner": 1.0, "outer": 1.0}).power_loss_w
    pt, pl = _nominal_linear(tight), _nominal_linear(loose)
    assert pt.power_loss_w > p_nom > pl.power_loss_w
    env = gym.make(DESIGN_ID, context="nominal", power_weight=2.0, power_budget="nominal", power_budget_penalty=10.0)
    for values, point in ((tight, pt), (loose, pl)):
        env.reset(seed=0)
        _, reward, *_, info = env.step(_action_for(env, values))
        ratio = point.power_loss_w / p_nom
        expected = point.min_logdec - 2.0 * (ratio - 1.0) - 10.0 * max(0.0, ratio - 1.0)
        assert reward == pytest.approx(expected, abs=1e-9)
        assert info["metrics"]["power"]["power_ref_w"] == pytest.approx(p_nom, rel=1e-12)
    env.reset(seed=0)
    _, reward, *_, info = env.step(_action_for(env, {"inner": 1.0, "outer": 1.0}))
    assert info["metrics"]["power"]["penalty"] == pytest.approx(0.0, abs=1e-5)   # float32 action


def test_tolerance_reward_is_the_worst_over_corners_and_centre():
    tol = 0.05
    env = gym.make(DESIGN_ID, context="nominal", tolerance=tol)
    env.reset(seed=0)
    _, reward, *_, info = env.step(_action_for(env, {"inner": 1.1, "outer": 1.0}))
    values = info["parameters"]                     # the float32 action's design
    points = [values] + [{"inner": values["inner"] + si * tol, "outer": values["outer"] + so * tol}
                         for si, so in itertools.product((-1, 1), repeat=2)]
    worst = min(_nominal_linear(p).min_logdec for p in points)
    assert reward == pytest.approx(worst, abs=1e-9)
    assert len(info["metrics"]["tolerance"]["points"]) == 5
    assert info["metrics"]["linear"]["min_logdec"] == pytest.approx(_nominal_linear(values).min_logdec, abs=1e-9)


def test_enlarged_design_space_takes_the_oil_temperature_out_of_the_context():
    names = ["inner", "outer", "inner_length", "outer_length", "ring_radius_ratio", "inlet_temperature_c"]
    env = gym.make(DESIGN_ID, design_space=names, context={"speed_rpm": TOP, "unbalance_scale": 1.0})
    assert env.action_space.shape == (6,) and env.observation_space.shape == (2,)
    env.reset(seed=0)
    a = np.array([0.1, -0.3, 0.5, -0.5, 0.2, -0.8], dtype=np.float32)
    _, reward, *_, info = env.step(a)
    expected = env.unwrapped.design_space.from_unit(a)
    assert info["parameters"] == pytest.approx(expected, rel=1e-12)
    assert reward == evaluate_point(BASE, expected, TOP).min_logdec
    assert info["design"]["oil_inlet_temperature_c"] == pytest.approx(expected["inlet_temperature_c"])
    b = info["design"]["bearings"]["turbine_side"]
    assert b["ring_outer_radius_m"] == pytest.approx(4.5e-3 * expected["ring_radius_ratio"], rel=1e-12)
    with pytest.raises(ValueError, match="design parameter"):
        gym.make(DESIGN_ID, design_space=names, context={"inlet_temperature_c": 100.0})


# ------------------------------------------------------------------------ caching and the store
def test_identical_evaluations_are_computed_once_and_shared_through_the_store(tmp_path):
    path = tmp_path / "evals.sqlite"
    env = gym.make(DESIGN_ID, context="nominal", store=str(path))
    stats = env.unwrapped.objective.stats
    act = _action_for(env, {"inner": 1.3, "outer": 0.9})
    env.reset(seed=0)
    r1, info1 = env.step(act)[1::3]
    computed = stats["computed"]
    env.reset(seed=0)
    r2, info2 = env.step(act)[1::3]
    assert stats["computed"] == computed and stats["cache_hits"] >= 1
    assert r1 == r2 and info1["cost_s"] == info2["cost_s"]
    env.close()
    other = gym.make(DESIGN_ID, context="nominal", store=str(path))
    other.reset(seed=0)
    r3, info3 = other.step(act)[1::3]
    s = other.unwrapped.objective.stats
    assert s["computed"] == 0 and s["store_hits"] == 1
    assert r3 == r1 and info3["cost_s"] == pytest.approx(info1["cost_s"], rel=1e-12)
    other.close()


# ------------------------------------------------------------------------ surrogate fidelity
class _Quadratic:
    """Not scikit-learn: a closed-form 'surrogate' of (inner, speed_rpm) with std 0.1."""

    def __init__(self, std=True):
        self.std = std

    def predict(self, X, return_std=False):
        X = np.asarray(X, dtype=float)
        mean = -(X[:, 0] - 1.2) ** 2 - 1e-6 * X[:, 1]
        return (mean, np.full(len(X), 0.1)) if return_std and self.std else mean


def test_surrogate_fidelity_uses_any_predict_with_return_std():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel
    env = gym.make(DESIGN_ID, context="nominal")
    grid = [env.unwrapped.design_space.from_unit([a, b]) for a in (-1, 0, 1) for b in (-1, 0, 1)]
    X = np.array([[g["inner"], g["outer"]] for g in grid])
    y = np.array([_nominal_linear(g).min_logdec for g in grid])
    gp = GaussianProcessRegressor(ConstantKernel() * RBF([0.5, 0.5]), normalize_y=True, alpha=1e-10,
                                  random_state=0).fit(X, y)
    env = gym.make(DESIGN_ID, context="nominal", fidelity="surrogate", surrogate=gp)
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.array([0.0, 1.0], dtype=np.float32))   # a training point
    assert reward == pytest.approx(y[5], abs=1e-4)
    assert "linear" not in info["metrics"]            # the one-shot env needs no linear screen here
    a = np.array([0.3, -0.45], dtype=np.float32)
    env.reset(seed=0)
    _, reward, *_, info = env.step(a)
    v = env.unwrapped.design_space.from_unit(a)
    mean, std = gp.predict(np.array([[v["inner"], v["outer"]]]), return_std=True)
    assert reward == pytest.approx(float(mean[0]), abs=1e-12)
    assert info["metrics"]["surrogate"]["std"] == pytest.approx(float(std[0]), abs=1e-12)
    env = gym.make(DESIGN_ID, context="nominal", fidelity="surrogate", surrogate=gp, surrogate_kappa=1.0)
    env.reset(seed=0)
    assert env.step(a)[1] == pytest.approx(float(mean[0] - std[0]), abs=1e-12)
    # any object with predict(X, return_std=True), with context columns in X
    env = gym.make(DESIGN_ID, fidelity="surrogate", surrogate=_Quadratic(), surrogate_inputs=["inner", "speed_rpm"],
                   surrogate_kappa=2.0)
    env.reset(seed=3)
    _, reward, *_, info = env.step(a)
    v, ctx = info["parameters"], info["context"]
    assert ctx["speed_rpm"] != TOP and info["metrics"]["surrogate"]["inputs"] == ["inner", "speed_rpm"]
    assert reward == pytest.approx(-(v["inner"] - 1.2) ** 2 - 1e-6 * ctx["speed_rpm"] - 2.0 * 0.1, abs=1e-12)
    env = gym.make(DESIGN_ID, fidelity="surrogate", surrogate=_Quadratic(std=False))
    env.reset(seed=0)
    with pytest.raises(TypeError, match="mean, std"):
        env.step(a)
    with pytest.raises(ValueError, match="surrogate"):
        gym.make(DESIGN_ID, fidelity="surrogate")
    with pytest.raises(TypeError, match="predict"):
        gym.make(DESIGN_ID, fidelity="surrogate", surrogate=object())
    with pytest.raises(ValueError, match="inputs"):
        gym.make(DESIGN_ID, fidelity="surrogate", surrogate=gp, surrogate_inputs=["inner", "outer", "speed_rpm"])


# ------------------------------------------------------------------------ tuning env
def test_tuning_random_rollout_is_truncated_at_20_steps_with_bounded_moves():
    env = gym.make(TUNING_ID)
    env.action_space.seed(0)
    obs, info = env.reset(seed=0)
    u = obs[:2].copy()
    for step in range(1, 21):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.all(np.abs(obs[:2] - u) <= 0.25 + 1e-6)
        u = obs[:2].copy()
        assert terminated is False and truncated is (step == 20) and math.isfinite(reward)
        assert reward == pytest.approx(info["metrics"]["linear"]["min_logdec"], abs=1e-12)
        assert obs[2] == pytest.approx(math.tanh(reward / 2), abs=1e-6)       # the min log dec feature
    start = env.reset(seed=0, options={"design": {"inner": 1.0, "outer": 1.0}})[0]
    np.testing.assert_allclose(start[:2], env.unwrapped.design_space.to_unit({"inner": 1.0, "outer": 1.0}), atol=1e-7)
    env2 = gym.make(TUNING_ID, start="nominal", context="nominal")
    np.testing.assert_array_equal(env2.reset(seed=1)[0], env2.reset(seed=2)[0])   # nothing random left
    with pytest.raises(ValueError, match="outside"):
        env.reset(options={"context": {"speed_rpm": 1.0}})


# ------------------------------------------------------------------------ vectorised
def test_vector_envs_sync_async_and_sb3_subproc():
    """2 envs each; the worker processes start from a forkserver (safe with the threads of torch,
    BLAS, dask in this process). Preloading the workers' modules there (if this test starts the
    server) imports torch once for the four workers instead of in each SB3 worker."""
    import multiprocessing
    pytest.importorskip("stable_baselines3", reason="SB3 is the [rl] extra")
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv
    multiprocessing.set_forkserver_preload(["frbenv.envs.design_env", "frbenv.envs.tuning_env",
                                            "gymnasium.vector.async_vector_env",
                                            "stable_baselines3.common.vec_env.subproc_vec_env"])
    fns = [functools.partial(make_env, TUNING_ID, context="nominal")] * 2
    sync = gym.vector.SyncVectorEnv(fns)
    obs_s, _ = sync.reset(seed=[1, 2])
    acts = np.stack([np.array([0.5, -0.5], np.float32), np.array([-1.0, 1.0], np.float32)])
    for _ in range(3):
        obs_s, rew_s, *_ = sync.step(acts)
    sync.close()
    asyn = gym.vector.AsyncVectorEnv(fns, context="forkserver")
    obs_a, _ = asyn.reset(seed=[1, 2])
    for _ in range(3):
        obs_a, rew_a, term, trunc, infos = asyn.step(acts)
    asyn.close()
    np.testing.assert_array_equal(obs_s, obs_a)
    np.testing.assert_array_equal(rew_s, rew_a)
    assert rew_a.shape == (2,) and np.all(rew_a < 0)
    sb3 = make_vec_env("frbenv.envs:frbenv/ClearanceDesign-v0", n_envs=2, vec_env_cls=SubprocVecEnv,
                       env_kwargs={"context": "nominal"}, vec_env_kwargs={"start_method": "forkserver"})
    sb3.reset()
    _, rewards, dones, infos = sb3.step(acts)
    sb3.close()
    for a, r in zip(acts, rewards):
        assert r == pytest.approx(_nominal_linear(BASE_SPACE.from_unit(a)).min_logdec, abs=1e-6)
    assert np.all(dones)


# ------------------------------------------------------------------------ rendering
def test_render_rgb_array_draws_the_design_space_and_the_map():
    env = gym.make(DESIGN_ID, context="nominal", render_mode="rgb_array", render_map_grid=3)
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 10
    m = env.unwrapped.compute_map(3)
    assert m.min_logdec.shape == (3, 3)
    assert m.min_logdec[0, -1] == pytest.approx(_nominal_linear({"inner": 0.78, "outer": 1.40}).min_logdec, abs=1e-9)
    env.close()


# ------------------------------------------------------------------------ nonlinear fidelity
NONLINEAR_SHORT = {"duration_s": 0.1}


def test_nonlinear_fidelity_reward_from_amplitude_and_subsynchronous_share():
    """Baseline at 220 krpm: linearly unstable, so the run-up settles into a sub-synchronous whirl
    (share > 0.8 of the vibration energy); reward = −A/(2(c_i + c_o)) − S with 2(15 + 45) µm."""
    from frbenv.nonlinear.runup import simulate  # noqa: F401  (the fidelity needs the run-up module)
    env = gym.make(DESIGN_ID, fidelity="runup", context="nominal", runup=NONLINEAR_SHORT)
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(_action_for(env, {"inner": 1.0, "outer": 1.0}))
    nl = info["metrics"]["runup"]
    assert nl["contact"]["occurred"] is False and nl["diverged"]["occurred"] is False
    assert terminated is True and truncated is False
    assert env.unwrapped.objective.amplitude_ref_m == pytest.approx(120e-6, rel=1e-12)
    assert reward == pytest.approx(-nl["amplitude_pp_m"] / 120e-6 - nl["subsync_share"], abs=1e-12)
    assert 0.8 < nl["subsync_share"] <= 1.0
    assert 10e-6 < nl["amplitude_pp_m"] < 500e-6
    assert 0 < nl["subsync_peak_frequency_hz"] < 0.9 * TOP / 60
    assert info["cost_s"] >= nl["runup_wall_s"] > 0


def test_nonlinear_contact_gives_the_penalty_and_terminates():
    # a narrow design space: with contact_limit 0.5 its corners must still start below the limit
    # (frbenv.envs.checks refuses a design space where a run-up cannot start)
    kwargs = dict(fidelity="runup", context="nominal", design_space={"inner": (0.95, 1.05), "outer": (0.95, 1.05)},
                  runup={**NONLINEAR_SHORT, "runup": {"contact_limit": 0.5}, "contact_penalty": -7.0})
    env = gym.make(TUNING_ID, start="nominal", **kwargs)
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    contact = info["metrics"]["runup"]["contact"]
    assert reward == -7.0 and terminated is True and truncated is False
    assert contact["occurred"] is True and contact["eccentricity"] >= 0.5
    assert contact["bearing"] in ("compressor_side", "turbine_side") and contact["film"] in ("inner", "outer")
    assert math.isnan(info["metrics"]["runup"]["value"])          # no figure of a run that touched
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))


# ------------------------------------------------------------------------ bad input
def test_bad_arguments_raise_clear_errors():
    with pytest.raises(ValueError, match="fidelity"):
        gym.make(DESIGN_ID, fidelity="quantum")
    with pytest.raises(ValueError, match="unknown design parameter"):
        gym.make(DESIGN_ID, design_space={"bogus": None})
    with pytest.raises(ValueError, match="speed_rpm"):
        gym.make(DESIGN_ID, context={"speed_rpm": (-1.0, 2.0)})
    with pytest.raises(ValueError, match="unknown name"):
        gym.make(DESIGN_ID, context={"humidity": 0.5})
    with pytest.raises(ValueError, match="power_budget"):
        gym.make(DESIGN_ID, power_budget=-5.0)
    with pytest.raises(ValueError, match="unknown setting"):
        gym.make(DESIGN_ID, fidelity="runup", runup={"duration": 1.0})
    env = gym.make(TUNING_ID)
    with pytest.raises(ValueError, match="options\\['design'\\]"):
        env.reset(options={"design": {"inner": 9.0, "outer": 1.0}})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.reset(seed=0)


# ------------------------------------------------------------------------ import-time registration, warm-up
_FRESH_PROCESS = r"""
import sys, warnings
warnings.simplefilter("error")                  # a second registration would warn "Overriding environment"
import frbenv
assert "frbenv.envs.registration" in sys.modules
assert not {"frbenv.envs.design_env", "frbenv.envs.tuning_env", "frbenv.evaluation.objective", "frbenv.linear"} & set(sys.modules)
import gymnasium as gym
assert {"frbenv/ClearanceDesign-v0", "frbenv/ClearanceTuning-v0"} <= set(gym.registry)
import frbenv.envs
frbenv._register_envs(); frbenv.envs.register_envs()
with warnings.catch_warnings(record=True) as caught:     # the warning that idempotence avoids
    warnings.simplefilter("always")
    gym.register("frbenv/ClearanceDesign-v0", entry_point="frbenv.envs.design_env:ClearanceDesignEnv")
assert any("Overriding" in str(w.message) for w in caught), [str(w.message) for w in caught]
env = gym.make("frbenv/ClearanceDesign-v0", context="nominal")
env.reset(seed=0)
_, reward, terminated, *_ = env.step(env.action_space.sample() * 0)
print(repr(reward), terminated)
"""


def test_import_frbenv_registers_the_ids_in_a_fresh_process_without_warnings():
    """`import frbenv` alone registers both ids (importing no env class); registering again is silent."""
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-W", "error", "-c", _FRESH_PROCESS], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    reward, terminated = out.stdout.split()
    centre = BASE_SPACE.from_unit([0.0, 0.0])          # action 0: the centre of the paper's domain
    assert float(reward) == _nominal_linear(centre).min_logdec and terminated == "True"


def _frbenv_kernels():
    import sys
    from numba.core.registry import CPUDispatcher
    return {(m, n): o for m, mod in list(sys.modules.items()) if m.startswith("frbenv") for n, o in vars(mod).items()
            if isinstance(o, CPUDispatcher)}


def test_warm_up_compiles_the_cached_kernels_once_per_process(monkeypatch):
    """After warm_up the linear screen's numba kernels are compiled (cache=True: worker processes load
    them from the on-disk cache) and stepping compiles nothing more; a second warm-up does nothing."""
    from frbenv import linear
    from frbenv.envs import problem
    with pytest.raises(ValueError, match="fidelity"):
        problem.warm_up("quantum")
    problem.warm_up("linear")
    kernels = _frbenv_kernels()
    compiled = {k: len(o.signatures) for k, o in kernels.items()}
    assert compiled[("frbenv.films.short_ring", "_ring_kernel")] >= 1
    assert all(type(o._cache).__name__ == "FunctionCache" for o in kernels.values())    # cache=True

    def fail():
        raise AssertionError("warm-up ran twice")
    monkeypatch.setattr(linear, "warm_up", fail)
    problem.warm_up("linear")
    env = gym.make(TUNING_ID, warm_up=True)
    env.reset(seed=4)
    env.step(env.action_space.sample())
    assert {k: len(o.signatures) for k, o in kernels.items()} == compiled
    env.close()


def test_the_rl_users_example_in_docs_runs_and_prints_what_the_doc_says(capsys):
    """docs/rl.md's example, executed as written: a seeded random rollout truncated at 20 steps whose
    printed figures are the ones the doc quotes, with the linear screen's min log dec."""
    import pathlib
    import re
    doc = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "rl.md").read_text(encoding="utf-8")
    code = re.search(r"## For RL users\n\n```python\n(.*?)```", doc, re.S).group(1)
    assert len(code.strip().splitlines()) <= 12
    ns: dict = {}
    exec(compile(code, "docs/rl.md", "exec"), ns)
    printed = capsys.readouterr().out
    assert ns["truncated"] is True and ns["terminated"] is False and ns["step"] == 19
    info = ns["info"]
    assert ns["reward"] == info["reward_raw"]
    lin = _nominal_linear(info["parameters"])
    assert info["metrics"]["linear"]["min_logdec"] == lin.min_logdec
    quoted = re.search(r"This prints `\{.*?\} (reward .*?)`", doc).group(1)
    assert quoted in printed and f"min log dec {lin.min_logdec:+.3f}" in quoted
    ns["env"].close()


@pytest.mark.parametrize("env_id, options", [("frbenv/ClearanceDesign-v0", {"contxt": {}}),
                                             ("frbenv/ClearanceDesign-v0", {"design": "centre"}),
                                             ("frbenv/ClearanceTuning-v0", {"seed": 3})])
def test_unknown_reset_options_are_refused(env_id, options):
    """Issue 16: unknown ``reset(options=...)`` keys were silently ignored."""
    import gymnasium as gym
    env = gym.make(env_id, fidelity="linear")
    with pytest.raises(ValueError, match=r"unknown key\(s\)"):
        env.reset(seed=0, options=options)
    env.reset(seed=0, options={"context": {}})          # the known key still works


def test_complex_action_is_refused_not_truncated():
    """Issue 16: a complex action was silently cast to its real part."""
    import gymnasium as gym
    env = gym.make("frbenv/ClearanceDesign-v0", fidelity="linear")
    env.reset(seed=0)
    with pytest.raises(TypeError, match="complex"):
        env.step(np.array([0.1 + 0.5j, 0.2]))
