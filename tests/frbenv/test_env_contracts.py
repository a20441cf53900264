"""What an RL user may rely on (issue 28, item 5): infos of one structure whatever the outcome (so
every Gymnasium vector env merges them), actions of exactly the action space's shape and a real dtype.

Contact designs at the run-up and steady fidelities were found by a quick exploration on the
baseline at its nominal context (105 °C, 220 krpm, unbalance 1): inner multiplier 0.78 (action
(−1, 0)) touches a film in a 0.05 s run-up and on a (0.85, 1.0) sweep; the centre (0, 0) does not.
"""
import json
import math

import gymnasium as gym
import numpy as np
import pytest

import frbenv
import frbenv.envs  # noqa: F401  (registers the ids)
from frbenv.evaluation.spaces import FAMILIES

DESIGN, TUNING = "frbenv/ClearanceDesign-v0", "frbenv/ClearanceTuning-v0"
BASE = frbenv.load_design()
NO_CONTACT, CONTACT = [0.0, 0.0], [-1.0, 0.0]
FIDELITY_KW = {"nonlinear": {"fidelity": "nonlinear", "nonlinear": {"duration_s": 0.05}},
               "steady": {"fidelity": "steady", "steady": {"fractions": (0.85, 1.0)}}}


def _structure(d):
    """The nested keys and value kinds of an info (what Gymnasium's vector envs merge on)."""
    if isinstance(d, dict):
        return {k: _structure(v) for k, v in d.items() if k != "least_stable"}
    if isinstance(d, (bool, np.bool_)):
        return "bool"
    if isinstance(d, (int, float, np.number)):
        return "number"
    return type(d).__name__


# ------------------------------------------------------------------------ one info structure
@pytest.mark.parametrize("fidelity", ["nonlinear", "steady"])
def test_infos_with_and_without_contact_have_one_structure(fidelity):
    env = gym.make(DESIGN, context="nominal", warm_up=False, **FIDELITY_KW[fidelity])
    infos = []
    for a in (NO_CONTACT, CONTACT):
        env.reset(seed=0)
        _, reward, terminated, _, info = env.step(np.array(a, dtype=np.float32))
        infos.append((reward, info))
        json.dumps(info)                                   # plain data (NaN/inf as the store keeps them)
    (r0, i0), (r1, i1) = infos
    assert r0 > -10.0 and r1 == -10.0
    assert _structure(i0) == _structure(i1)
    m0, m1 = i0["metrics"][fidelity], i1["metrics"][fidelity]
    if fidelity == "nonlinear":
        assert m0["contact"]["occurred"] is False and m1["contact"]["occurred"] is True
        assert m1["contact"]["bearing"] and m1["contact"]["film"] in ("inner", "outer")
        assert math.isnan(m1["value"]) and math.isfinite(m0["value"])
        assert m0["diverged"] == {"occurred": False, "message": "", "t_s": m0["diverged"]["t_s"],
                                  "speed_rpm": m0["diverged"]["speed_rpm"], "bearing": "", "film": "",
                                  "eccentricity": m0["diverged"]["eccentricity"]}
    else:
        assert math.isnan(m0["contact_rpm"]) and math.isfinite(m1["contact_rpm"])
        assert m0["failed"] == m1["failed"] == ""
    env.close()


@pytest.mark.parametrize("mode", ["vector_entry_point", "sync", "async"])
@pytest.mark.parametrize("fidelity", ["nonlinear", "steady"])
def test_a_batch_mixing_contact_and_none_merges_in_every_vector_env(fidelity, mode):
    """Used to raise AttributeError ('numpy.ndarray' object has no attribute 'get') in Gymnasium's
    _add_info as soon as a design without contact came before one with contact."""
    envs = gym.make_vec(DESIGN, num_envs=3, vectorization_mode=mode, context="nominal", warm_up=False,
                        **FIDELITY_KW[fidelity])
    try:
        envs.reset(seed=0)
        actions = np.array([NO_CONTACT, CONTACT, NO_CONTACT], dtype=np.float32)
        _, rewards, terminated, truncated, infos = envs.step(actions)
        assert terminated.all() and not truncated.any()
        assert rewards[1] == -10.0 and (rewards[[0, 2]] > -10.0).all()
        m = infos["metrics"][fidelity]
        if fidelity == "nonlinear":
            np.testing.assert_array_equal(m["contact"]["occurred"], [False, True, False])
            np.testing.assert_array_equal(m["diverged"]["occurred"], [False, False, False])
            assert np.isnan(m["value"][1]) and np.isfinite(m["value"][[0, 2]]).all()
        else:
            np.testing.assert_array_equal(np.isfinite(m["contact_rpm"]), [False, True, False])
        envs.step(actions)                                 # autoreset (NEXT_STEP): reset infos
        _, again, *_ = envs.step(actions[::-1].copy())      # contact now in the middle, other order
        np.testing.assert_array_equal(again, rewards[::-1])
    finally:
        envs.close(terminate=True)          # AsyncVectorEnv: no waiting on workers after a failure


def test_the_tuning_vector_env_merges_a_contact_next_to_none():
    envs = gym.make_vec(TUNING, num_envs=2, vectorization_mode="vector_entry_point", context="nominal",
                        warm_up=False, start="centre", max_step=1.0, **FIDELITY_KW["nonlinear"])
    envs.reset(seed=0)
    _, rewards, terminated, _, infos = envs.step(np.array([NO_CONTACT, CONTACT], dtype=np.float32))
    np.testing.assert_array_equal(terminated, [False, True])
    np.testing.assert_array_equal(infos["metrics"]["nonlinear"]["contact"]["occurred"], [False, True])
    assert {k for k in infos["metrics"]["linear"]["family_min_logdec"] if not k.startswith("_")} == set(FAMILIES)
    envs.close()


# ------------------------------------------------------------------------ actions
@pytest.mark.parametrize("env_id", [DESIGN, TUNING])
def test_actions_must_have_the_spaces_shape_and_a_real_dtype(env_id):
    """(1, 2) and (2, 1) used to be reshaped silently, bool actions accepted."""
    env = gym.make(env_id, context="nominal", warm_up=False)
    env.reset(seed=0)
    for bad in (np.zeros((1, 2)), np.zeros((2, 1)), [[0.1, 0.2]]):
        with pytest.raises(ValueError, match=r"shape \(2,\) exactly"):
            env.step(bad)
    with pytest.raises(TypeError, match=r"shape \(2,\); got a bool array"):
        env.step(np.array([True, False]))
    for good in (np.array([1, 0]), [0.25, -0.5], np.zeros(2, dtype=np.float16)):
        assert math.isfinite(env.step(good)[1])
        env.reset(seed=0)


def test_vector_actions_must_be_n_rows_of_the_spaces_shape_and_a_real_dtype():
    envs = gym.make_vec(DESIGN, num_envs=2, vectorization_mode="vector_entry_point", context="nominal",
                        warm_up=False)
    envs.reset(seed=0)
    for bad in (np.zeros((2, 1, 2)), np.zeros((1, 2, 2)), np.zeros(4)):
        with pytest.raises(ValueError, match=r"shape \(2, 2\) exactly"):
            envs.step(bad)
    with pytest.raises(TypeError, match=r"bool array"):
        envs.step(np.ones((2, 2), dtype=bool))
    _, rewards, *_ = envs.step(np.array([[1, 0], [0, -1]]))                # integers: fine
    assert np.isfinite(rewards).all()
    envs.close()
