"""The runner's command latency: a measurement of tick k reaches the servos at tick k + 1."""

import numpy as np
import pytest
from doubles import standing_scenario

from balance_sim.control.interface import ControlOutput, Telemetry
from balance_sim.runner import run_scenario
from balance_sim.scenario import load_scenario

STEP = 1e-4  # rad per tick on the first joint: the command names its tick


class CountingController:
    """Commands the initial posture with the first joint moved by ``STEP`` times the tick index."""

    def __init__(self):
        self.q0 = None
        self.k = 0

    def reset(self, measurements):
        self.q0 = measurements.q.copy()

    def step(self, measurements, t):
        q = self.q0.copy()
        q[0] += STEP * self.k
        self.k += 1
        return ControlOutput(q, telemetry=Telemetry(phase="stand"))


@pytest.mark.parametrize("latency", [0, 1, 2])
def test_the_command_of_tick_k_reaches_the_servos_at_tick_k_plus_latency(tmp_path, latency):
    p = tmp_path / "hold.toml"
    p.write_text(
        standing_scenario(
            "hold", 0.1, f"[robot.sensors]\nkind = 'realistic'\nlatency_ticks = {latency}\n"
        )
    )
    loaded = load_scenario(p)
    applied = []
    controller = CountingController()
    run_scenario(
        loaded,
        log=False,
        controller_factory=lambda loaded, ground_truth: controller,
        on_tick=lambda plant, measured, out: applied.append(plant.joint_targets[0]),
    )
    q0 = controller.q0[0]
    applied = np.array(applied)
    ticks = np.arange(len(applied))
    assert len(applied) == 20
    # until the first command arrives the servos keep their initial targets
    assert np.all(applied[:latency] == applied[0])
    assert np.array_equal(applied[latency:], q0 + STEP * (ticks[latency:] - latency))


def test_ideal_sensing_has_no_latency(tmp_path):
    p = tmp_path / "hold.toml"
    extra = "[robot.sensors]\nkind = 'ideal'\nlatency_ticks = 3\n"
    p.write_text(standing_scenario("hold", 0.05, extra))
    applied = []
    controller = CountingController()
    run_scenario(
        load_scenario(p),
        log=False,
        controller_factory=lambda loaded, ground_truth: controller,
        on_tick=lambda plant, measured, out: applied.append(plant.joint_targets[0]),
    )
    assert np.array_equal(np.array(applied), controller.q0[0] + STEP * np.arange(len(applied)))
