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
