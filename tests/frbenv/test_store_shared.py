"""One store key per linear point metric: `frb map --store`, `frb optimize --store` and the
environments' ``store=`` read each other's evaluations (frbenv.model.identity.linear_point_spec)."""

import gymnasium as gym
import numpy as np
import pytest

import frbenv
import frbenv.envs  # noqa: F401
import frbenv.infra.keys as keys
from frbenv.cli import main
from frbenv.infra.store import EvaluationStore

DESIGN = frbenv.load_design()
CONTEXT = {"speed_rpm": float(DESIGN.max_speed_rpm), "inlet_temperature_c": float(DESIGN.oil.inlet_temperature_c)}


def _linear(db):
    with EvaluationStore(db) as st:
        return {r.key: r.created_at for r in st.records("linear")}


def _env_step(db, action, env_id="frbenv/ClearanceDesign-v0", options=None):
    env = gym.make(env_id, fidelity="linear", store=str(db), context=CONTEXT)
    env.reset(seed=0, options=options)
    obj = env.unwrapped.objective
    _, reward, *_ = env.step(np.asarray(action, dtype=np.float32))
    stats = dict(obj.stats)
    env.close()
    return reward, stats


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """map → an environment at a map point → optimize on the map's grid, in one store."""
    tmp = tmp_path_factory.mktemp("shared")
    s = tmp / "runs.db"
    assert main(["map", "--grid", "3", "--quiet", "--out", str(tmp / "m"), "--store", str(s)]) == 0
    out = {"store": s, "after_map": _linear(s), "map": np.load(tmp / "m" / "logdec_map.npz")}
    out["env_after_map"] = _env_step(s, [-1.0, 1.0])          # inner low, outer high: a grid corner
    assert main(["optimize", "--method", "grid", "--budget", "9", "--reference-grid", "0", "--quiet",
                 "--out", str(tmp / "o"), "--store", str(s)]) == 0
    out["after_optimize"] = _linear(s)
    return out


def test_optimize_reads_the_map_back(stores):
    assert len(stores["after_map"]) == 9
    assert set(stores["after_map"]) <= set(stores["after_optimize"])
    assert len(stores["after_optimize"]) == 9              # nothing recomputed, nothing added


def test_env_reads_the_map_back(stores):
    reward, stats = stores["env_after_map"]
    assert stats["store_hits"] == 1 and stats["computed"] == 0
    assert reward == pytest.approx(float(stores["map"]["min_logdec"][0, -1]), abs=0)


def test_env_reads_optimize_and_stays_on_the_shared_key(stores):
    db = stores["store"]
    before = _linear(db)
    assert len(before) >= 9
    for action in ([-1.0, -1.0], [1.0, 1.0]):          # two grid corners written by optimize: store hits
        _, stats = _env_step(db, action)
        assert stats["store_hits"] == 1 and stats["computed"] == 0
    _, stats = _env_step(db, [0.3, -0.2])              # a new point: computed once, stored under the key
    assert stats["computed"] == 1
    _, stats = _env_step(db, [0.3, -0.2])
    assert stats["store_hits"] == 1 and stats["computed"] == 0
    corner = {"inner": 0.78, "outer": 0.84}             # tuning: reset at a grid point, step in place
    _, stats = _env_step(db, [0.0, 0.0], env_id="frbenv/ClearanceTuning-v0", options={"design": corner})
    assert stats["store_hits"] >= 1 and stats["computed"] <= 1      # computed: the nominal power reference
    assert set(before) < set(_linear(db))


def test_a_new_metric_version_never_returns_old_values(stores, monkeypatch):
    monkeypatch.setattr(keys, "LINEAR_POINT_VERSION", keys.LINEAR_POINT_VERSION + 1000)
    _, stats = _env_step(stores["store"], [-1.0, -1.0])
    assert stats["store_hits"] == 0 and stats["computed"] == 1
