"""The LP's verdict on the centroidal QP's constraints, against the world-variable LP."""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import FEET, MASS, G, hand, lp

from balance_sim.balance.centroidal import CentroidalSettings, build_problem, lp_feasible

SETTINGS = CentroidalSettings(MASS, G)


@pytest.mark.parametrize("force", [0.0, 60.0, 150.0, 180.0, 200.0, 400.0])
@pytest.mark.parametrize("mode", ["prescribed", "sliding"])
def test_lp_feasible_agrees_with_the_world_lp(mode, force):
    # a frictionless palm: the feet's friction (0.5 m g = 191 N) takes the push
    contacts = [*FEET, hand(mode, force, mu=0.0)]
    problem = build_problem(contacts, (0.0, 0.0), SETTINGS)
    assert lp_feasible(problem) is (lp(contacts).status == 0)


def test_a_box_beyond_the_region_is_infeasible():
    boxed = CentroidalSettings(MASS, G, com_bounds=np.array([[0.5, 0.6], [0.0, 0.1]]))
    assert not lp_feasible(build_problem(FEET, (0.0, 0.0), boxed))
    assert lp_feasible(build_problem(FEET, (0.0, 0.0), SETTINGS))
