import math

import numpy as np
import pytest

from balance_sim.control.finite import all_finite


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_all_finite_rejects_nan_and_infinities_anywhere(bad):
    a = np.zeros(3)
    m = np.eye(3)
    m[2, 1] = bad
    assert not all_finite(a, m)
    assert not all_finite([1.0, bad])
    assert not all_finite(np.float64(bad))


def test_all_finite_agrees_with_numpy_on_random_arrays():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.normal(size=rng.integers(0, 7)) * 10.0 ** rng.integers(-300, 300)
        if a.size and rng.random() < 0.3:
            a[rng.integers(a.size)] = rng.choice([math.nan, math.inf, -math.inf])
        b = rng.normal(size=(2, 2))
        assert all_finite(a, b) == bool(np.all(np.isfinite(a)) and np.all(np.isfinite(b)))
    assert all_finite()  # nothing to check
    assert all_finite(np.array([1.7e308, -1.7e308]))  # large but finite
