"""BO that knows the noise: each point's reported uncertainty is its own observation noise in the
GP, and the recommendation is the best posterior mean among the evaluated points, not the luckiest
sample (surrogate.bo.SequentialDesign.recommend)."""
import numpy as np
import pytest

from surrogate.bo import BayesianOptimizer
from surrogate.gp import GPSurrogate


def truth(x):
    return -(x[0] - 0.3) ** 2 - 0.5 * (x[1] - 0.6) ** 2


def noise_sd(x):                       # heteroscedastic: large noise towards x0 = 1
    return 0.02 + 0.15 * x[0]


def _run(seed, budget=24):
    rng = np.random.default_rng(1000 + seed)
    opt = BayesianOptimizer(np.array([[0.0, 1.0], [0.0, 1.0]]), seed=seed, n_initial=8, budget=budget)
    for _ in range(budget):
        x = np.asarray(opt.ask(), dtype=float).reshape(-1)
        sd = noise_sd(x)
        opt.tell(x, truth(x) + sd * rng.standard_normal(), sd)
    return truth(np.array(opt.recommend().x)), truth(np.array(opt.best.x))


def test_the_recommendation_beats_the_best_sample_on_average_over_seeds():
    got = np.array([_run(s) for s in range(12)])
    rec, lucky = got[:, 0], got[:, 1]
    assert rec.mean() > lucky.mean()                 # closer to the true optimum (0) on average
    assert (rec >= lucky - 1e-12).mean() >= 0.6      # and at least as good in most seeds


def test_per_point_noise_enters_the_gp_as_its_own_variance():
    """Two observations at one point, one precise and one noisy: the posterior mean sits near the
    precise one (inverse-variance weighting), and a point told noiseless is interpolated."""
    X = np.array([[0.5], [0.5], [0.0], [1.0]])
    y = np.array([1.0, 3.0, 0.0, 0.0])
    gp = GPSurrogate(bounds=[[0.0, 1.0]], random_state=0, noise_bounds="fixed", noise=1e-8)
    gp.fit(X, y, noise_var=np.array([0.01, 1.0, 1e-6, 1e-6]))
    m = float(gp.predict(np.array([[0.5]]))[0])
    assert m == pytest.approx((1.0 / 0.01 + 3.0 / 1.0) / (1 / 0.01 + 1 / 1.0), abs=0.05)
    with pytest.raises(ValueError, match="noise_var"):
        gp.fit(X, y, noise_var=np.array([0.1, -1.0, 0.0, 0.0]))


def test_with_no_told_noise_the_recommendation_is_the_best_sample():
    opt = BayesianOptimizer(np.array([[0.0, 1.0]]), seed=0, n_initial=4, budget=6)
    for _ in range(6):
        x = np.asarray(opt.ask(), dtype=float).reshape(-1)
        opt.tell(x, float(-(x[0] - 0.4) ** 2))
    assert opt.recommend() is opt.best


def test_the_told_noise_survives_fantasies_save_load_and_cross_validation(tmp_path):
    """A model fitted with per-point noise keeps it: in the constant liar's fantasies
    (with_observations), after save/load (the same predictions) and in its cross-validation folds."""
    from surrogate.gp import GPSurrogate
    rng = np.random.default_rng(0)
    X = rng.uniform(size=(12, 2))
    y = np.sin(3 * X[:, 0]) + X[:, 1] + 0.1 * rng.standard_normal(12)
    nv = np.full(12, 0.1 ** 2)
    gp = GPSurrogate(bounds=[[0, 1], [0, 1]], random_state=0).fit(X, y, noise_var=nv)
    Xt = rng.uniform(size=(5, 2))
    # a fantasy at the model's own mean leaves the posterior mean where it was (the data stay noisy)
    x_new = np.array([[0.5, 0.5]])
    fant = gp.with_observations(x_new, gp.predict(x_new))
    np.testing.assert_allclose(fant.predict(Xt), gp.predict(Xt), atol=0.05)
    assert fant.noise_var_.shape == (13,) and fant.noise_var_[-1] == 0.0
    p = gp.save(tmp_path / "gp.npz")
    back = GPSurrogate.load(p)
    np.testing.assert_allclose(back.predict(Xt), gp.predict(Xt), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(back.noise_var_, nv)
    assert np.isfinite(gp.cross_validate(k=3, random_state=0).rmse)
