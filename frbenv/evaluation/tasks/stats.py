"""Aggregate statistics of benchmark runs, the estimators of rliable (Agarwal et al. 2021, "Deep
reinforcement learning at the edge of the statistical precipice", NeurIPS) written plainly:

* `iqm`: the interquartile mean, the mean of the middle of the sorted scores, ``⌊n/4⌋`` dropped at
  each end (rliable's definition, ``scipy.stats.trim_mean(x, 0.25)``);
* `stratified_bootstrap_ci`: a statistic's percentile 95 % interval over ``n_boot`` stratified
  bootstrap resamples: within every task (stratum) its runs are resampled with replacement, so each
  task keeps its number of runs;
* `probability_of_improvement`: P(X > Y), the Mann-Whitney statistic of the runs of method X
  against those of Y (ties count one half), averaged over the tasks, with its stratified interval;
* `performance_profile`: the fraction of runs whose score exceeds each threshold τ.

Scores are "larger is better" (normalised scores: 0 a uniform random design, 1 the reference
optimum). A task's runs are the seeds; ``scores`` maps a task to its runs' scores.
"""
from __future__ import annotations

from typing import Callable, Mapping, Sequence

import numpy as np

__all__ = ["iqm", "performance_profile", "probability_of_improvement", "stratified_bootstrap_ci"]

N_BOOT = 2000


def iqm(x) -> float:
    """The interquartile mean of ``x`` (module docstring): the mean of its middle half.

    Parameters
    ----------
    x : array_like

    Returns
    -------
    float

    Examples
    --------
    >>> iqm([-100, 1, 1, 1, 1, 1, 1, 100])
    1.0
    """
    x = np.sort(np.asarray(x, dtype=float).ravel())
    n = x.size
    if n == 0:
        raise ValueError("iqm of no scores")
    cut = n // 4
    return float(x[cut:n - cut].mean())


def _pooled(scores: Mapping[str, Sequence[float]]) -> dict[str, np.ndarray]:
    out = {t: np.asarray(v, dtype=float).ravel() for t, v in scores.items()}
    if not out or any(v.size == 0 for v in out.values()):
        raise ValueError("every task needs at least one run")
    return out


def stratified_bootstrap_ci(scores: Mapping[str, Sequence[float]], statistic: Callable = iqm, *,
                            n_boot: int = N_BOOT, confidence: float = 0.95, seed: int = 0) -> tuple[float, float, float]:
    """``statistic`` of all tasks' runs pooled, and its percentile interval over stratified bootstrap
    resamples (each task's runs resampled within the task; module docstring).

    Parameters
    ----------
    scores : mapping of str to sequence of float
        Each task's run scores.
    statistic : callable
        Of the pooled scores; `iqm` by default.
    n_boot : int
        Bootstrap resamples.
    confidence : float
        Of the interval.
    seed : int

    Returns
    -------
    (float, float, float)
        Point estimate, low, high.

    Raises
    ------
    ValueError
        A task without runs.
    """
    s = _pooled(scores)
    rng = np.random.default_rng(seed)
    point = float(statistic(np.concatenate(list(s.values()))))
    boots = np.empty(int(n_boot))
    for b in range(int(n_boot)):
        boots[b] = statistic(np.concatenate([v[rng.integers(v.size, size=v.size)] for v in s.values()]))
    a = (1.0 - confidence) / 2.0
    return point, float(np.quantile(boots, a)), float(np.quantile(boots, 1.0 - a))


def _poi(x: Mapping[str, np.ndarray], y: Mapping[str, np.ndarray]) -> float:
    vals = []
    for t in x:
        a, b = x[t][:, None], y[t][None, :]
        vals.append(float(np.mean((a > b) + 0.5 * (a == b))))
    return float(np.mean(vals))


def probability_of_improvement(x: Mapping[str, Sequence[float]], y: Mapping[str, Sequence[float]], *,
                               n_boot: int = N_BOOT, confidence: float = 0.95,
                               seed: int = 0) -> tuple[float, float, float]:
    """P(X > Y) of method X's runs against Y's on the same tasks (module docstring): per task the
    Mann–Whitney probability that a run of X beats one of Y (ties count half), averaged over the tasks,
    with its stratified-bootstrap interval.

    Parameters
    ----------
    x, y : mapping of str to sequence of float
        Each method's run scores per task (the same tasks).
    n_boot, confidence, seed
        As `stratified_bootstrap_ci`'s.

    Returns
    -------
    (float, float, float)
        P(X > Y), low, high.

    Raises
    ------
    ValueError
        Different tasks, or a task without runs.
    """
    sx, sy = _pooled(x), _pooled(y)
    if set(sx) != set(sy):
        raise ValueError(f"the two methods were run on different tasks: {sorted(sx)} vs {sorted(sy)}")
    rng = np.random.default_rng(seed)
    point = _poi(sx, sy)
    boots = np.empty(int(n_boot))
    for b in range(int(n_boot)):
        boots[b] = _poi({t: v[rng.integers(v.size, size=v.size)] for t, v in sx.items()},
                        {t: v[rng.integers(v.size, size=v.size)] for t, v in sy.items()})
    a = (1.0 - confidence) / 2.0
    return point, float(np.quantile(boots, a)), float(np.quantile(boots, 1.0 - a))


def performance_profile(scores: Mapping[str, Sequence[float]], taus) -> np.ndarray:
    """The fraction of runs whose score exceeds each ``tau``: each task's fraction, averaged over the
    tasks (every task weighs the same whatever its number of runs).

    Parameters
    ----------
    scores : mapping of str to sequence of float
    taus : array_like
        Score thresholds.

    Returns
    -------
    ndarray
        One fraction per ``tau``.
    """
    s = _pooled(scores)
    taus = np.asarray(taus, dtype=float)
    return np.mean([np.mean(v[None, :] > taus[:, None], axis=1) for v in s.values()], axis=0)
