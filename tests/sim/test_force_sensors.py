"""Force/torque sensors: the wrench pair's weight terms, compiled and interpreted alike."""

from __future__ import annotations

import numpy as np
import pytest
from doubles import interpreted

from balance_sim.robot.robots.hrp4 import HRP4
from balance_sim.sim.force_sensors import ForceSensors
from balance_sim.sim.plant import Plant, Status


def _standing_plant() -> Plant:
    plant = Plant(HRP4)
    for _ in range(500):  # 1 s: settled on its feet
        assert plant.step(2) is Status.OK, plant.fault
    return plant


def _pair_floats() -> list[list[float]]:
    plant = _standing_plant()
    sensors = ForceSensors.of(plant.model, HRP4)
    compensated, raw = sensors.world_wrench_pair(plant.data, plant.data.sensordata)
    return [compensated.ravel().tolist(), raw.ravel().tolist()]


def test_the_pair_differs_by_the_links_weight_and_its_moment() -> None:
    plant = _standing_plant()
    sensors, d = ForceSensors.of(plant.model, HRP4), plant.data
    compensated, raw = sensors.world_wrench_pair(d, d.sensordata)
    weight = sensors.link_weight
    lever = d.subtree_com[sensors.link] - d.site_xpos[sensors.contact_site]
    np.testing.assert_array_equal(compensated[0], raw[0] - weight)
    np.testing.assert_allclose(compensated[1], raw[1] - np.cross(lever, weight), atol=1e-12)
    # standing still, the soles' compensated vertical forces carry the robot's weight
    feet = [0, 1]  # CONTACT_SITES: soles first
    assert compensated[0, feet, 2].sum() == pytest.approx(plant.mass * 9.81, rel=0.01)


def test_the_kernel_interpreted_gives_the_same_floats() -> None:
    """NUMBA_DISABLE_JIT=1 runs environment_wrenches as plain Python: the same bits."""
    assert interpreted(__file__, "_pair_floats") == _pair_floats()
