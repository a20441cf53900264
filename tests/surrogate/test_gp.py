"""GPSurrogate: accuracy on a closed-form function, sklearn conventions, persistence, map/records."""
import json
import warnings
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.stats import qmc
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.utils.estimator_checks import check_estimator

from surrogate import GPSurrogate, load
from surrogate._hyper import _free_mask, log_marginal_likelihood

pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")


def _sobol(n, bounds, seed):
    b = np.asarray(bounds, dtype=float)
    return qmc.scale(qmc.Sobol(b.shape[0], seed=seed).random(n), b[:, 0], b[:, 1])


BRANIN_BOUNDS = [(-5.0, 10.0), (0.0, 15.0)]


@pytest.fixture(scope="module")
def branin_gp(branin):
    X = _sobol(64, BRANIN_BOUNDS, 0)
    return GPSurrogate(bounds=BRANIN_BOUNDS, random_state=0).fit(X, branin(X))


def test_recovers_branin_rmse(branin_gp, branin):
    """64 Sobol samples of Branin (std ≈ 51 on the box): hold-out RMSE < 0.5 on 2000 Halton points
    (1 % of the spread; an isotropic or unscaled model is several times worse) and the ±2σ band
    covers ≥ 95 % of them."""
    b = np.asarray(BRANIN_BOUNDS)
    Xt = qmc.scale(qmc.Halton(2, seed=1).random(2000), b[:, 0], b[:, 1])
    mean, std = branin_gp.predict(Xt, return_std=True)
    err = mean - branin(Xt)
    assert np.sqrt(np.mean(err**2)) < 0.5
    assert np.mean(np.abs(err) <= 2 * std) >= 0.95
    assert np.std(branin(Xt)) > 45  # the error is small against a large spread


def test_fast_prediction_matches_sklearn(branin_gp):
    """The closed-form Matérn path equals GaussianProcessRegressor.predict (mean and std)."""
    X = qmc.scale(qmc.Halton(2, seed=3).random(50), [-5, 0], [10, 15])
    mean, std = branin_gp.predict(X, return_std=True)
    U = branin_gp._unit(X)
    ref_m, ref_s = branin_gp.gp_.predict(U, return_std=True)
    noise = branin_gp.gp_.kernel_.k2.noise_level  # sklearn's std includes the white noise
    assert mean == pytest.approx(ref_m * branin_gp.y_scale_ + branin_gp.y_offset_, rel=1e-7, abs=1e-7)
    assert std == pytest.approx(np.sqrt(np.maximum(ref_s**2 - noise, 0)) * branin_gp.y_scale_, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("nu", [0.5, 1.5, 2.5])
def test_closed_form_likelihood_matches_sklearn(nu):
    """surrogate/_hyper.py: LML and gradient equal GaussianProcessRegressor.log_marginal_likelihood."""
    rng = np.random.default_rng(0)
    U = rng.uniform(size=(25, 3))
    y = np.sin(3 * U[:, 0]) + U[:, 1] ** 2
    y = (y - y.mean()) / y.std()
    kernel = GPSurrogate(nu=nu)._kernel(3)
    gp = GaussianProcessRegressor(kernel=kernel, optimizer=None).fit(U, y)
    theta = np.log([2.0, 0.3, 0.7, 1.5, 1e-3])
    ref, gref = gp.log_marginal_likelihood(theta, eval_gradient=True)
    free, _ = _free_mask(kernel)
    mine, g = log_marginal_likelihood(theta, U, y, nu, free)
    assert mine == pytest.approx(ref, rel=1e-12)
    assert g == pytest.approx(gref, rel=1e-9, abs=1e-9)


def test_check_estimator():
    """scikit-learn's estimator checks (sklearn ≥ 1.6 API), all must pass."""
    # one optimiser start keeps the 52 checks to a few seconds; restarts do not change the API
    results = check_estimator(GPSurrogate(n_restarts=0), on_fail=None)
    failed = [(r["check_name"], repr(r["exception"])) for r in results if r["status"] == "failed"]
    assert failed == []
    assert len(results) >= 40


def test_fit_conventions():
    gp = GPSurrogate(bounds=[(0, 1), (0, 2)], random_state=1)
    params = gp.get_params()
    X = np.random.default_rng(0).uniform(size=(10, 2))
    assert gp.fit(X, X[:, 0]) is gp
    assert gp.get_params() == params
    assert gp.bounds_.tolist() == [[0.0, 1.0], [0.0, 2.0]]
    assert gp.input_names_ == ("x0", "x1")


def test_save_load_round_trip(tmp_path, branin_gp):
    """Saved (NPZ + JSON, no pickle) and loaded model predicts identically and carries its metadata."""
    path = branin_gp.save(tmp_path / "gp.npz")
    assert path == tmp_path / "gp.npz"
    with np.load(path, allow_pickle=False) as z:          # data only: plain arrays and one JSON text
        assert {"meta", "X_train", "y_train", "bounds", "length_scale", "theta"} <= set(z.files)
        assert all(z[k].dtype.kind in "fU" for k in z.files)
        saved = json.loads(str(z["meta"]))
    assert saved["format_version"] == 2 and saved["kernel"]["length_scale"] == branin_gp.length_scales_.tolist()
    again = load(path)
    X = _sobol(32, BRANIN_BOUNDS, 5)
    m1, s1 = branin_gp.predict(X, return_std=True)
    m2, s2 = again.predict(X, return_std=True)
    assert np.array_equal(m1, m2) and np.array_equal(s1, s2)
    p1, p2 = branin_gp.get_params(), again.get_params()
    assert np.array_equal(p1.pop("bounds"), p2.pop("bounds")) and p1 == p2     # (JSON: bounds as lists)
    assert np.array_equal(again.gp_.kernel_.theta, branin_gp.gp_.kernel_.theta)
    assert again.log_marginal_likelihood_ == pytest.approx(branin_gp.log_marginal_likelihood_, rel=1e-12)
    meta = again.metadata_
    assert meta["n_samples"] == 64 and meta["input_names"] == ["x0", "x1"]
    assert meta["bounds"] == [[-5.0, 10.0], [0.0, 15.0]]
    assert {"numpy", "scipy", "scikit-learn", "python", "frbenv"} <= set(meta["versions"])
    assert "fitted_at" in meta and "saved_at" in meta
    json.dumps(meta)  # JSON-ready
    assert np.array_equal(GPSurrogate.load(path).predict(X[:3]), branin_gp.predict(X[:3]))
    # any file name: the format is in the content (an old "model.joblib" name keeps working)
    assert np.array_equal(load(branin_gp.save(tmp_path / "gp.joblib")).predict(X), m1)


def test_load_rejects_other_files(tmp_path, branin_gp):
    import joblib

    from frbenv.model.errors import InputError

    joblib.dump({"format": "something else"}, tmp_path / "x.joblib")
    with pytest.raises(InputError, match="is a pickle .* re-create the model|is a pickle"):
        load(tmp_path / "x.joblib")
    (tmp_path / "x.txt").write_text("hello")
    with pytest.raises(ValueError, match="not a GPSurrogate"):
        load(tmp_path / "x.txt")
    np.savez(tmp_path / "x.npz", a=np.zeros(3))
    with pytest.raises(ValueError, match="not a GPSurrogate"):
        load(tmp_path / "x.npz")
    with np.load(branin_gp.save(tmp_path / "gp.npz"), allow_pickle=False) as z:
        entries = {k: z[k] for k in z.files}
    meta = json.loads(str(entries["meta"]))
    for key, value in (("format", "something else"), ("format_version", 1)):
        bad = dict(meta, **{key: value})
        np.savez(tmp_path / "bad.npz", **dict(entries, meta=np.array(json.dumps(bad))))
        with pytest.raises(ValueError, match="not a GPSurrogate|format_version 1"):
            load(tmp_path / "bad.npz")
    np.savez(tmp_path / "short.npz", **dict(entries, X_train=entries["X_train"][:5]))
    with pytest.raises(ValueError, match="not a valid GPSurrogate"):
        load(tmp_path / "short.npz")
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "missing.npz")


def test_cross_validate_report(branin_gp):
    """5-fold CV on the 64 Branin samples: R² > 0.999, RMSE < 2 (≈4 % of the spread)."""
    rep = branin_gp.cross_validate(k=5)
    assert rep.k == 5 and rep.n_samples == 64
    assert rep.r2 > 0.999
    assert rep.rmse < 2.0 and rep.mae <= rep.rmse <= rep.max_error
    assert 0.8 <= rep.coverage_2sigma <= 1.0
    assert set(rep.as_dict()) == {"k", "n_samples", "rmse", "mae", "max_error", "r2", "coverage_2sigma"}
    with pytest.raises(ValueError, match="k must be"):
        branin_gp.cross_validate(k=1)


@dataclass(frozen=True)
class _Map:
    """A log-dec map shaped like frbenv.linear.logdec_map's result (plain data, not a mock)."""

    inner: np.ndarray
    outer: np.ndarray
    min_logdec: np.ndarray
    speed_rpm: float | None = None


def _toy_logdec(i, o, s=1.0):
    return 0.3 * np.sin(2.0 * i) * np.cos(1.5 * o) * s - 0.05 * (i - o) ** 2


def test_fit_map_single_and_speeds():
    inner = np.linspace(0.78, 1.65, 9)
    outer = np.linspace(0.84, 1.40, 7)
    gi, go = np.meshgrid(inner, outer, indexing="ij")
    m = _Map(inner, outer, _toy_logdec(gi, go), 220_000.0)
    gp = GPSurrogate.fit_map(m, random_state=0)
    assert gp.input_names_ == ("inner", "outer") and gp.n_features_in_ == 2
    assert gp.metadata_["source"] == "logdec_map" and gp.metadata_["speed_rpm"] == 220_000.0
    assert gp.predict([[1.2, 1.1]])[0] == pytest.approx(_toy_logdec(1.2, 1.1), abs=5e-3)
    maps = [_Map(inner, outer, _toy_logdec(gi, go, s), rpm) for s, rpm in ((0.8, 100_000.0), (1.2, 200_000.0))]
    gp3 = GPSurrogate.fit_map(maps, random_state=0)
    assert gp3.input_names_ == ("inner", "outer", "speed_rpm") and gp3.metadata_["n_samples"] == 126
    assert gp3.predict([[1.2, 1.1, 150_000.0]])[0] == pytest.approx(_toy_logdec(1.2, 1.1, 1.0), abs=0.02)


def test_fit_map_rejects_bad_maps():
    inner, outer = np.linspace(1, 2, 3), np.linspace(1, 2, 4)
    with pytest.raises(ValueError, match="shape"):
        GPSurrogate.fit_map(_Map(inner, outer, np.zeros((4, 3))))
    z = np.zeros((3, 4))
    z[1, 1] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        GPSurrogate.fit_map(_Map(inner, outer, z))
    gp = GPSurrogate.fit_map(_Map(inner, outer, z + np.arange(4)), nonfinite="drop", random_state=0)
    assert gp.metadata_["n_samples"] == 11 and gp.metadata_["n_dropped"] == 1
    with pytest.raises(ValueError, match="speed_rpm"):
        GPSurrogate.fit_map([_Map(inner, outer, np.zeros((3, 4))), _Map(inner, outer, np.zeros((3, 4)))])
    with pytest.raises(TypeError, match="min_logdec"):
        GPSurrogate.fit_map(object())


def test_fit_records():
    rng = np.random.default_rng(2)
    X = rng.uniform(0.8, 1.4, size=(20, 2))
    recs = [{"x": list(x), "y": float(np.sum(x))} for x in X]
    gp = GPSurrogate.fit_records(recs, input_names=("inner", "outer"), random_state=0)
    assert gp.predict([[1.0, 1.1]])[0] == pytest.approx(2.1, abs=1e-3)
    named = [{"x": {"inner": x[0], "outer": x[1]}, "y": float(np.sum(x))} for x in X]
    assert GPSurrogate.fit_records(named, random_state=0).input_names_ == ("inner", "outer")
    with pytest.raises(ValueError, match="not finite"):
        GPSurrogate.fit_records([{"x": [1.0, 1.0], "y": float("nan")}])
    with pytest.raises(TypeError, match="keys 'x' and 'y'"):
        GPSurrogate.fit_records([{"x": [1.0]}])


def test_bad_inputs_raise():
    X = np.random.default_rng(0).uniform(size=(5, 2))
    with pytest.raises(ValueError, match="bounds"):
        GPSurrogate(bounds=[(0, 1)]).fit(X, X[:, 0])
    with pytest.raises(ValueError, match="low < high"):
        GPSurrogate(bounds=[(0, 1), (1, 1)]).fit(X, X[:, 0])
    with pytest.raises(ValueError):
        GPSurrogate().fit(X, np.array([0, 1, np.nan, 2, 3.0]))
    with pytest.raises(ValueError, match="n_restarts"):
        GPSurrogate(n_restarts=-1).fit(X, X[:, 0])


def test_noise_floor_warning_not_passed_on():
    """Interpolating a deterministic function puts the noise at its floor: no warning for that."""
    X = np.linspace(0, 1, 12)[:, None]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gp = GPSurrogate(random_state=0).fit(X, np.sin(6 * X[:, 0]))
    assert gp.noise_ <= 1.01e-8 * gp.y_scale_**2
    assert not [w for w in caught if issubclass(w.category, ConvergenceWarning) and "noise_level" in str(w.message)]


def test_large_maps_are_fitted_on_a_space_filling_subset_that_keeps_the_best_point():
    from surrogate.gp import space_filling_subset
    inner = np.linspace(0.78, 1.65, 41)
    outer = np.linspace(0.84, 1.40, 41)
    gi, go = np.meshgrid(inner, outer, indexing="ij")
    z = _toy_logdec(gi, go)
    gp = GPSurrogate.fit_map(_Map(inner, outer, z), random_state=0, max_samples=80)
    assert len(gp.y_train_) == 80 and gp.metadata_["subsampled_from"] == 41 * 41
    assert gp.y_train_.max() == pytest.approx(z.max())          # the best point is kept
    X = np.column_stack([gi.ravel(), go.ravel()])
    # the subset spans the whole map, and the GP on it reproduces every map point
    assert np.ptp(gp.X_train_, axis=0) == pytest.approx(np.ptp(X, axis=0))
    assert np.max(np.abs(gp.predict(X) - z.ravel())) < 0.01        # the whole 1681-point map, |z| ≤ 0.3
    idx = space_filling_subset(X, 9)
    assert len(set(idx)) == 9 and {0, 40, 1640, 1680} <= set(idx)  # farthest-point: the corners first
    with pytest.raises(ValueError, match="max_samples"):
        GPSurrogate.fit_map(_Map(inner, outer, z), max_samples=1)
    assert len(GPSurrogate.fit_map(_Map(inner[:5], outer[:5], z[:5, :5]), max_samples=None).y_train_) == 25
