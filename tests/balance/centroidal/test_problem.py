"""CentroidalSettings' checks and CentroidalProblem's views of a point."""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import FEET, MASS, G, hand

from balance_sim.balance.centroidal import CentroidalSettings, build_problem
from balance_sim.exceptions import InputError


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gravity": 0.0}, "gravity must be a finite number > 0; got 0.0"),
        ({"com_weight": float("nan")}, "com_weight must be a finite number > 0; got nan"),
        ({"com_height": float("inf")}, "com_height must be a finite number, m; got inf"),
        ({"com_bounds": [[0.0, 1.0]]}, "com_bounds must be [[xmin, xmax], [ymin, ymax]]"),
    ],
)
def test_settings_name_the_field_and_the_allowed_values(kwargs, message):
    with pytest.raises(InputError) as info:
        CentroidalSettings(MASS, **kwargs)
    assert message in str(info.value) and info.value.field == next(iter(kwargs))


def test_one_sided_rows_are_the_two_sided_rows():
    settings = CentroidalSettings(MASS, G, com_bounds=np.array([[-0.2, 0.2], [-0.1, 0.1]]))
    problem = build_problem([*FEET, hand("sliding", 30.0)], (0.0, 0.0), settings)
    Gm, h = problem.one_sided()
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.normal(scale=30.0, size=problem.n)
        cx = problem.C @ x
        inside = bool(np.all(cx <= problem.u) and np.all(cx >= problem.l))
        assert inside is bool(np.all(Gm @ x <= h))
        _, ineq = problem.violation(x)
        assert ineq == pytest.approx(max(0.0, float(np.max(Gm @ x - h))))
    assert np.all(np.isfinite(h))
