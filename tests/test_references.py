"""Refactors change no number: today's outputs against tests/data/references.npz, written by
tests/data/make_references.py from the code before the redesign (a50a08f). Run-ups are compared
bit for bit; eigenvalue-based values (LAPACK) within 1 ulp."""
import importlib.util
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data"
LAPACK = ("stability_eigenvalues", "stability_logdec", "map_min_logdec", "env_rewards_observations")


@pytest.fixture(scope="module")
def now():
    spec = importlib.util.spec_from_file_location("make_references", DATA / "make_references.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.compute()


@pytest.mark.parametrize("name", sorted(np.load(DATA / "references.npz").files))
def test_output_is_bit_identical_to_the_stored_reference(now, name):
    ref = np.load(DATA / "references.npz")[name]
    got = now[name]
    assert got.shape == ref.shape
    if name in LAPACK:
        for part in ((got.real, ref.real), (got.imag, ref.imag)) if np.iscomplexobj(ref) else ((got, ref),):
            np.testing.assert_array_max_ulp(*part, maxulp=1)
    else:
        np.testing.assert_array_equal(got, ref)
