"""No file a user hands to frbenv is unpickled: every load path refuses a real payload.

The payload is a pickle whose ``__reduce__`` opens (creates) a marker file: unpickling it runs that
call. Each path (GP surrogate load, ``frb surrogate check``, ``frb train --surrogate``, ``frb
evaluate MODEL.zip`` with a ``:serialized:`` entry or a weights member carrying it, VecNormalize
statistics, ``--init-model``) must refuse it with exit status 2 and a message, and the marker must
not exist afterwards. The legitimate round trips (GP save/load, a tiny SAC and a normalised PPO
run saved and evaluated from their files) keep working.

Budget: two runs of a few dozen steps (module fixtures), one-context evaluations on 3 x 3 grids.
"""
from __future__ import annotations

import base64
import io
import json
import pickle
import shutil
import zipfile

import numpy as np
import pytest

from frbenv.cli import main
from frbenv.model.errors import FrbError, InputError

pytest.importorskip("stable_baselines3")

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")


class Payload:
    """Unpickling this calls ``open(marker, "w")``: the marker file appears."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _pickled(marker) -> bytes:
    return pickle.dumps(Payload(marker))


@pytest.fixture
def marker(tmp_path):
    m = tmp_path / "MARKER"
    yield m
    assert not m.exists(), "the payload ran"


def _cli(capsys, *argv) -> tuple[int, str]:
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    return code, err


def _refused(code, err, command, *words):
    assert code == 2, err
    assert f"frb {command}: error:" in err and "Traceback" not in err, err
    for w in words:
        assert w in err, err


def test_the_payload_is_live(tmp_path):
    """Sanity: the test payload does run when unpickled (so its refusal below means something)."""
    m = tmp_path / "live"
    pickle.loads(_pickled(m)).close()
    assert m.exists()


# ------------------------------------------------------------------------------ GP surrogates
@pytest.fixture(scope="module")
def gp():
    from surrogate import GPSurrogate
    X = np.random.default_rng(0).uniform(size=(30, 2))
    return GPSurrogate(random_state=0, input_names=("inner", "outer")).fit(X, np.sin(3 * X[:, 0]) + X[:, 1] ** 2)


def _evil_gp_files(tmp_path, marker, gp):
    """Payload as a pickle, a joblib file, and inside a real GP file as an object array."""
    import joblib
    files = {"pickle": tmp_path / "evil.pkl", "joblib": tmp_path / "evil.joblib", "npz": tmp_path / "evil.npz"}
    files["pickle"].write_bytes(_pickled(marker))
    joblib.dump(Payload(marker), files["joblib"], compress=3)
    with np.load(gp.save(tmp_path / "good.npz"), allow_pickle=False) as z:
        entries = {k: z[k] for k in z.files}
    entries["meta"] = np.array([Payload(marker)], dtype=object)        # np.savez pickles object arrays
    np.savez(files["npz"], **entries)
    return files


@pytest.mark.parametrize("kind", ["pickle", "joblib", "npz"])
def test_gp_load_refuses_payloads(kind, tmp_path, marker, gp):
    from surrogate import GPSurrogate, load
    path = _evil_gp_files(tmp_path, marker, gp)[kind]
    for loader in (load, GPSurrogate.load):
        with pytest.raises(InputError, match="pickle|nothing in it is unpickled") as info:
            loader(path)
        assert isinstance(info.value, FrbError)
    if kind != "npz":
        assert "frb surrogate fit" in str(info.value)          # how to re-create the file


def test_gp_round_trip_is_exact(tmp_path, gp):
    from surrogate import load
    again = load(gp.save(tmp_path / "gp.npz"))
    X = np.random.default_rng(1).uniform(size=(40, 2))
    (m1, s1), (m2, s2) = gp.predict(X, return_std=True), again.predict(X, return_std=True)
    np.testing.assert_allclose(m2, m1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s2, s1, rtol=0, atol=1e-12)
    assert again.input_names_ == ("inner", "outer")


@pytest.mark.parametrize("kind", ["pickle", "joblib", "npz"])
def test_frb_surrogate_check_refuses_payloads(kind, tmp_path, marker, gp, capsys):
    path = _evil_gp_files(tmp_path, marker, gp)[kind]
    code, err = _cli(capsys, "surrogate", "check", path, "--cv", "2", "--out", tmp_path / "chk")
    _refused(code, err, "surrogate", str(path))


def test_frb_train_surrogate_refuses_payloads(tmp_path, marker, gp, capsys):
    files = _evil_gp_files(tmp_path, marker, gp)
    for kind in ("joblib", "npz"):
        code, err = _cli(capsys, "train", "--fidelity", "surrogate", "--surrogate", files[kind], "--timesteps", "8",
                         "--out", tmp_path / "run", "--quiet")
        _refused(code, err, "train", str(files[kind]))


# ------------------------------------------------------------------------------ policies
@pytest.fixture(scope="module")
def sac_run(tmp_path_factory):
    from agents.train import train
    box = {}
    res = train("sac", "design", "linear", timesteps=16, seed=0, out=tmp_path_factory.mktemp("sac"),
                overrides={"learning_starts": 8, "batch_size": 8}, eval_freq=16, n_eval_episodes=1,
                callback=_Capture(box))
    return res, box


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    from agents.train import train
    box = {}
    res = train("ppo", "design", "linear", timesteps=32, seed=1, out=tmp_path_factory.mktemp("ppo"),
                overrides={"normalize": True, "n_steps": 16, "batch_size": 8, "n_epochs": 1,
                           "policy_kwargs": "dict(net_arch=[16], activation_fn=nn.Tanh)"},
                eval_freq=16, n_eval_episodes=1, callback=_Capture(box))
    return res, box


class _Capture:
    def __new__(cls, box):
        from stable_baselines3.common.callbacks import BaseCallback

        class C(BaseCallback):
            def _on_step(self):
                return True

            def _on_training_end(self):
                box["model"], box["env"] = self.model, self.training_env
        return C()


def _copy_run(res, dst):
    from pathlib import Path
    shutil.copytree(Path(res.model_path).parent, dst)
    return dst / "model.zip"


def _rewrite_zip(path, data=None, members=None):
    """Rewrite the archive ``path`` with ``data(dict) -> dict`` applied and ``members`` replaced."""
    with zipfile.ZipFile(path) as z:
        content = {n: z.read(n) for n in z.namelist()}
    if data is not None:
        content["data"] = json.dumps(data(json.loads(content["data"]))).encode()
    content.update(members or {})
    with zipfile.ZipFile(path, "w") as z:
        for n, b in content.items():
            z.writestr(n, b)


def _serialized(marker) -> dict:
    return {":type:": "<class 'Payload'>", ":serialized:": base64.b64encode(_pickled(marker)).decode()}


def test_saved_runs_are_data_only(sac_run, ppo_run):
    from agents.files import sb3_loads_weights_only
    assert sb3_loads_weights_only()             # the installed SB3 reads .pth with weights_only=True
    for res, _ in (sac_run, ppo_run):
        from pathlib import Path
        run = Path(res.model_path).parent
        assert not list(run.glob("*.pkl")) and not list(run.glob("*.joblib"))
        cfg = json.loads((run / "config.json").read_text())
        assert cfg["format_version"] == 2 and cfg["sb3"]["policy"] == "MlpPolicy"
        with zipfile.ZipFile(res.model_path) as z:
            data = json.loads(z.read("data"))
        serialized = {k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v}
        from agents.files import _custom_objects
        from agents.train import _algo_class
        assert serialized <= set(_custom_objects(_algo_class(cfg["algo"]), cfg["sb3"], "x"))
    with np.load(ppo_run[0].vecnormalize_path, allow_pickle=False) as z:
        assert {"meta", "obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count"} <= set(z.files)


def test_legitimate_runs_load_and_evaluate(sac_run, ppo_run, capsys):
    from agents.train import load_agent
    obs = np.random.default_rng(3).uniform(-1, 1, size=(8, 3)).astype(np.float32)
    res, box = sac_run
    expected, _ = box["model"].predict(obs, deterministic=True)
    np.testing.assert_array_equal(load_agent(res.model_path).model.predict(obs, deterministic=True)[0], expected)
    res, box = ppo_run
    expected, _ = box["model"].predict(box["env"].normalize_obs(obs), deterministic=True)
    agent = load_agent(res.model_path)
    assert agent.model.policy_kwargs["activation_fn"].__name__ == "Tanh"
    np.testing.assert_allclose(np.array([agent.act(o) for o in obs]), expected, rtol=0, atol=1e-6)
    for r in (sac_run[0], ppo_run[0]):
        assert main(["evaluate", r.model_path, "--contexts", "1", "--grid", "3", "--no-polish", "--json",
                     "--quiet"]) == 0
        assert json.loads(capsys.readouterr().out)["n_contexts"] == 1


def test_frb_evaluate_refuses_an_unknown_serialized_entry(sac_run, tmp_path, marker, capsys):
    from agents.train import load_agent
    model = _copy_run(sac_run[0], tmp_path / "run")
    _rewrite_zip(model, data=lambda d: dict(d, evil_entry=_serialized(marker)))
    code, err = _cli(capsys, "evaluate", model, "--contexts", "1", "--grid", "3", "--no-polish", "--quiet")
    _refused(code, err, "evaluate", "evil_entry", "--trust-file")
    # sanity: the entry is a live payload, which SB3 would unpickle given the file's trust
    load_agent(model, trust_file=True)
    assert marker.exists()
    marker.unlink()


def test_payloads_in_rebuilt_entries_are_never_unpickled(sac_run, tmp_path, marker, capsys):
    """A payload in an entry frbenv rebuilds from config.json (spaces, schedule, policy class) is
    replaced, not read: the model loads and acts."""
    model = _copy_run(sac_run[0], tmp_path / "run")
    evil = {k: _serialized(marker) for k in ("observation_space", "lr_schedule", "policy_class", "train_freq",
                                               "_last_obs", "ep_info_buffer", "replay_buffer_class")}
    _rewrite_zip(model, data=lambda d: dict(d, **evil))
    assert main(["evaluate", str(model), "--contexts", "1", "--grid", "3", "--no-polish", "--json", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out)["n_contexts"] == 1


def test_frb_evaluate_refuses_a_weights_payload(sac_run, tmp_path, marker, capsys):
    import torch
    model = _copy_run(sac_run[0], tmp_path / "run")
    buf = io.BytesIO()
    torch.save({"actor.latent_pi.0.weight": Payload(marker)}, buf)      # torch pickles the payload
    _rewrite_zip(model, members={"policy.pth": buf.getvalue()})
    code, err = _cli(capsys, "evaluate", model, "--contexts", "1", "--grid", "3", "--no-polish", "--quiet")
    _refused(code, err, "evaluate", "weights_only=True")


def test_frb_evaluate_refuses_a_pickle_as_model(tmp_path, sac_run, marker, capsys):
    model = _copy_run(sac_run[0], tmp_path / "run")
    model.write_bytes(_pickled(marker))
    code, err = _cli(capsys, "evaluate", model, "--contexts", "1", "--quiet")
    _refused(code, err, "evaluate", "pickle")


def test_old_runs_are_refused_with_the_reason(tmp_path, sac_run, capsys):
    model = _copy_run(sac_run[0], tmp_path / "run")
    cfg_path = model.parent / "config.json"
    cfg = json.loads(cfg_path.read_text())
    cfg["format_version"] = 1
    del cfg["sb3"]
    cfg_path.write_text(json.dumps(cfg))
    code, err = _cli(capsys, "evaluate", model, "--contexts", "1", "--quiet")
    _refused(code, err, "evaluate", "older frbenv", "frb train")


def test_an_sb3_without_weights_only_loading_needs_trust(tmp_path, sac_run, monkeypatch):
    import agents.files
    from agents.train import load_agent
    monkeypatch.setattr(agents.files, "sb3_loads_weights_only", lambda: False)
    with pytest.raises(InputError, match="weights_only=True"):
        load_agent(sac_run[0].model_path)
    assert load_agent(sac_run[0].model_path, trust_file=True).act(np.zeros(3, np.float32)).shape == (2,)


@pytest.mark.parametrize("kind", ["pkl", "npz"])
def test_vecnormalize_payloads_are_refused(kind, ppo_run, tmp_path, marker, capsys):
    from agents.train import load_agent
    model = _copy_run(ppo_run[0], tmp_path / "run")
    run = model.parent
    for name in ("vecnormalize.npz", "best_vecnormalize.npz"):
        (run / name).unlink(missing_ok=True)
    if kind == "pkl":       # an old run's statistics: SB3's VecNormalize.save is a pickle
        (run / "vecnormalize.pkl").write_bytes(_pickled(marker))
    else:
        np.savez(run / "vecnormalize.npz", meta=np.array([Payload(marker)], dtype=object), obs_mean=np.zeros(3))
    with pytest.raises(InputError, match="pickle"):
        load_agent(model)
    code, err = _cli(capsys, "evaluate", model, "--contexts", "1", "--grid", "3", "--no-polish", "--quiet")
    _refused(code, err, "evaluate", "vecnormalize")


def test_init_model_refuses_payloads_and_fine_tunes_legitimate_runs(sac_run, tmp_path, marker, capsys):
    model = _copy_run(sac_run[0], tmp_path / "run")
    _rewrite_zip(model, data=lambda d: dict(d, evil_entry=_serialized(marker)))
    args = ["train", "--timesteps", "8", "--eval-freq", "8", "--eval-episodes", "1", "--quiet"]
    code, err = _cli(capsys, *args, "--init-model", model, "--out", tmp_path / "ft")
    _refused(code, err, "train", "evil_entry")
    pickled = _copy_run(sac_run[0], tmp_path / "run2")
    pickled.write_bytes(_pickled(marker))
    code, err = _cli(capsys, *args, "--init-model", pickled, "--out", tmp_path / "ft")
    _refused(code, err, "train", "pickle")
    alone = tmp_path / "alone.zip"
    shutil.copy(sac_run[0].model_path, alone)
    code, err = _cli(capsys, *args, "--init-model", alone, "--out", tmp_path / "ft")
    _refused(code, err, "train", "no config.json")
    # a legitimate run fine-tunes (and its own files are data-only again)
    assert main([*args, "--init-model", sac_run[0].model_path, "--out", str(tmp_path / "ok"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["timesteps"] == 8
    assert json.loads((tmp_path / "ok" / "config.json").read_text())["sb3"]["policy"] == "MlpPolicy"
