"""finite.all_finite, the per-sample finiteness check, against numpy's isfinite: compiled
where numba is enabled, and the same code run as Python."""
import numpy as np
import pytest

from rov_adaptive_control import finite

FORMS = [finite.all_finite] + ([finite.all_finite.py_func]
                               if hasattr(finite.all_finite, "py_func") else [])


@pytest.mark.parametrize("all_finite", FORMS)
@pytest.mark.parametrize("length", [6, 12, 13])
def test_all_finite_is_numpys_isfinite_all_for_every_bad_entry(all_finite, length):
    rng = np.random.default_rng(length)
    v = rng.normal(scale=1e3, size=length)
    assert all_finite(v) is True or all_finite(v) == True  # noqa: E712 (numba's bool)
    assert all_finite(np.full(length, np.finfo(float).max))
    for index in range(length):
        for bad in (np.nan, np.inf, -np.inf):
            w = v.copy()
            w[index] = bad
            assert not all_finite(w), (index, bad)
            assert bool(all_finite(w)) == bool(np.isfinite(w).all())


def test_all_finite_of_an_empty_vector_is_true():
    assert finite.all_finite(np.zeros(0))
