"""Stored references, compared within tolerances that hold on any x86-64 machine and that a
slightly wrong model fails.

tests/data/references.npz was written on other machines (tests/data/make_references.py says which).
Another CPU or OpenBLAS kernel orders floating-point sums differently, so equality across machines
is no property of the code; bit-identity is checked on one machine instead, between code paths
(tests of their own) and before/after a refactor (``benchmarks/bench_before_after.py
--write-references REV``).

Each tolerance bounds the largest difference scaled by the array's largest magnitude
(``max|got - ref| / max|ref|``), unless its kind says "each" (every element against itself).
``benchmarks/bench_reference_spread.py`` measures both sides of each tolerance, in RESULTS.md:
the spread across this machine, OpenBLAS's Sandybridge and Prescott kernels and numba's generic
CPU target (at most 5e-11, and 6e-6 on the whirl statistic), and the change that a model 0.01 %
off makes (inner clearances ×1.0001: at least 3.4e-5, and 4.3e-5 on the whirl statistic).
"""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"

LAPACK = "eigenvalues of dgeev, whose blocked and unblocked sums differ by kernel"
SHORT_RUN = ("a short run-up (at most a few hundred steps, no whirl grown yet): rounding of the LU "
             "and matrix products differs by kernel and stays near its own size")
# name -> (tolerance, kind, reason)
TOLERANCES = {
    "stability_eigenvalues": (1e-10, "scaled", LAPACK + "; seen 3e-14"),
    "stability_logdec": (1e-9, "scaled", "-2πσ/ω of those eigenvalues: a small σ amplifies their rounding; "
                                         "seen 4e-12"),
    "map_min_logdec": (1e-8, "scaled", "the least log dec of a map: the same eigenvalues at each point; seen 1e-11"),
    "runup_t_s": (1e-14, "scaled", "the output grid: IEEE arithmetic, but NumPy dispatches SIMD by CPU"),
    "runup_speed_rpm": (1e-14, "scaled", "the speed schedule on that grid"),
    "runup_angle_rad": (1e-14, "scaled", "the rotation angle on that grid"),
    "runup_station_xy_m": (1e-8, "scaled", SHORT_RUN + "; seen 3e-12"),
    "runup_journal_xy_m": (1e-8, "scaled", SHORT_RUN),
    "runup_ring_xy_m": (1e-8, "scaled", SHORT_RUN),
    "runup_ring_speed_ratio": (1e-8, "scaled", SHORT_RUN + "; seen 5e-15"),
    "runup_eccentricity": (1e-8, "scaled", SHORT_RUN),
    "runup_peak_eccentricity": (1e-8, "scaled", SHORT_RUN + "; seen 5e-11, the largest"),
    "runup_fdm_station_xy_m": (1e-8, "scaled", SHORT_RUN + " with fdm films (their own LU); seen 7e-12"),
    "runup_fdm_ring_speed_ratio": (1e-8, "scaled", SHORT_RUN + " with fdm films"),
    "runup_unbalance_station_xy_m": (1e-8, "scaled", SHORT_RUN + " with unbalance"),
    "runup_unbalance_ring_speed_ratio": (1e-8, "scaled", SHORT_RUN + " with unbalance"),
    "runup_unbalance_steps_newton": (0.03, "each", "adaptive step and Newton counts (89, 1249): a step accepted "
                                                   "near the error bound may go either way on another kernel"),
    "env_linear_rewards_observations": (1e-8, "scaled", "linear-screen rewards and observations; seen 4e-12"),
    "env_nonlinear_reward_observation": (2e-5, "scaled",
                                         "a statistic (the orbit size) of a grown whirl after 0.3 s: the "
                                         "trajectory's rounding grows with the whirl; seen 6e-6, a 0.01 % model "
                                         "change moves it 4.3e-5"),
}


@pytest.fixture(scope="module")
def now():
    spec = importlib.util.spec_from_file_location("make_references", DATA / "make_references.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.compute()


def test_every_stored_reference_has_a_tolerance():
    assert sorted(np.load(DATA / "references.npz").files) == sorted(TOLERANCES)


@pytest.mark.parametrize("name", sorted(TOLERANCES))
def test_output_matches_the_stored_reference_within_its_tolerance(now, name):
    ref = np.load(DATA / "references.npz")[name]
    got = now[name]
    tol, kind, reason = TOLERANCES[name]
    assert got.shape == ref.shape
    if kind == "each":
        bad = np.abs(got - ref) > tol * np.abs(ref)
        assert not bad.any(), f"{name}: {got[bad]} vs {ref[bad]} (each within {tol:g}: {reason})"
    else:
        scaled = np.abs(got - ref).max() / np.abs(ref).max()
        assert scaled <= tol, f"{name}: max|got - ref| / max|ref| = {scaled:.3g} > {tol:g} ({reason})"
