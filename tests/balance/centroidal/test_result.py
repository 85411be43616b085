"""Results: residuals recomputed from the contacts, the check, the JSON form."""

from __future__ import annotations

import numpy as np
import pytest
from qp_reference import FEET, MASS, G, hand

from balance_sim.balance.centroidal import CentroidalQP, QPStatus, contact_residuals
from balance_sim.balance.wrench import Wrench
from balance_sim.exceptions import SolverError

MG = MASS * G


def _standing():
    """Both feet carrying half the weight each, below a CoM at the origin."""
    return {c.name: Wrench(np.array([0.0, 0.0, MG / 2]), np.array([MG * c.position[1] / 2, 0, 0]))
            for c in FEET}  # fmt: skip


def test_residuals_of_a_hand_made_equilibrium_and_of_its_perturbations():
    w = _standing()
    # tau about each point balances p x f: sum p x f = (MG/2)(y1 + y2, 0, 0) = 0 here
    w = {k: Wrench(v.force, np.zeros(3)) for k, v in w.items()}
    r = contact_residuals(FEET, w, [0.0, 0.0, 0.8], MASS, G)
    assert r.ok(1e-12) and r.newton_euler <= 1e-12
    pushed = dict(w, right_foot=Wrench(w["right_foot"].force + np.array([2.0, 0, 0]), np.zeros(3)))
    assert contact_residuals(FEET, pushed, [0.0, 0.0, 0.8], MASS, G).newton_euler == pytest.approx(
        2.0
    )
    # a CoM 1 cm forward with the same forces: the moment misses m g 0.01 N m
    r = contact_residuals(FEET, w, [0.01, 0.0, 0.8], MASS, G)
    assert r.newton_euler == pytest.approx(MG * 0.01)
    # a tangential force beyond mu f_z breaks the cone row by the excess
    slip = dict(w, left_foot=Wrench(np.array([0.0, 0.6 * MG / 2, MG / 2]), np.zeros(3)))
    assert contact_residuals(FEET, slip, [0.0, 0.0, 0.8], MASS, G).inequality == pytest.approx(
        0.1 * MG / 2
    )
    box = [[0.1, 0.2], [-0.1, 0.1]]
    assert contact_residuals(FEET, w, [0.0, 0.0, 0.8], MASS, G, box).inequality == pytest.approx(
        0.1
    )


def test_a_solved_result_checks_itself_and_a_broken_one_says_why():
    r = CentroidalQP(MASS).solve_contacts([*FEET, hand("sliding", 30.0)], (0.05, 0.0))
    r.check()
    assert r.residuals.ok() and r.status is QPStatus.SOLVED
    assert r.as_dict()["status"] == "solved" and len(r.as_dict()["com"]) == 3
    r.wrenches["right_hand"] = Wrench(r.wrenches["right_hand"].force + 1.0, np.zeros(3))
    r.__dict__.pop("residuals", None)
    with pytest.raises(SolverError, match="fails its own check") as info:
        r.check()
    assert info.value.result is r


def test_a_failed_result_has_nan_com_no_wrenches_and_an_empty_json_com():
    c = hand(force=60.0).with_changes(max_normal_force=50.0)
    r = CentroidalQP(MASS).solve_contacts([*FEET, c], (0.1, 0.0))
    assert np.all(np.isnan(r.com)) and r.wrenches == {}
    assert r.as_dict() == {
        "status": "infeasible",
        "com": [],
        "wrenches": {},
        "solve_time_us": r.total_time_us,
    }
    assert np.isnan(r.residuals.newton_euler)
