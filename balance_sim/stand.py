"""The stand experiment: half-sitting held under position control, nothing else acting.

The robot starts in the half-sitting keyframe and its servos hold the
half-sitting angles. It is the smoke test of the model, the contact settings
and the sensor pipeline: the soles' measured vertical forces must add up to
the robot's weight, and neither the waist nor a sole may move.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.description import SOLES
from balance_sim.robot.robots import DEFAULT_ROBOT, get_robot
from balance_sim.sim.plant import Plant, Status
from balance_sim.sim.scene import SceneConfig, build_model

#: Control rate of the hold loop, Hz (the targets are re-sent and the sensors
#: read at this rate, as a controller would).
CONTROL_RATE_HZ = 250.0
#: Settling time, s, after which drift and slip are measured.
SETTLE_S = 0.5
#: Window, s, at the end of the run over which the foot force sum is averaged.
FORCE_WINDOW_S = 1.0
MIN_DURATION_S = 1.0
MAX_DURATION_S = 3600.0


@dataclass(frozen=True)
class StandMetrics:
    """Results of a stand run (the fields of metrics.json).

    Attributes:
        status: "ok", "fell" or "diverged".
        fault: What ended the run early, or None.
        duration_s: Simulated time, s.
        mass_kg: Robot mass, kg.
        height_m: Standing height of the model (straight posture), m.
        weight_N: Robot weight m g, N.
        foot_force_sum_N: Sum of the two soles' measured vertical contact
            forces, mean over the last second, N.
        foot_force_error: (foot_force_sum_N - weight_N) / weight_N.
        max_base_drift_m: Largest displacement of the waist after settling, m.
        max_foot_slip_m: Largest displacement of either sole centre after
            settling, m.
        waist_height_m: Waist height above the floor at the end, m.
        com_height_m: CoM height above the floor at the end, m.
        realtime_factor: Simulated time over wall-clock time of the loop.
        timestep_s: Physics time step, s.
        control_rate_hz: Rate of the hold loop, Hz.
        mujoco_warnings: MuJoCo's warning counters (all zero in a good run).
    """

    status: str
    fault: str | None
    duration_s: float
    mass_kg: float
    height_m: float
    weight_N: float
    foot_force_sum_N: float
    foot_force_error: float
    max_base_drift_m: float
    max_foot_slip_m: float
    waist_height_m: float
    com_height_m: float
    realtime_factor: float
    timestep_s: float
    control_rate_hz: float
    mujoco_warnings: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """Return the metrics as a JSON-ready dict (NaN becomes null)."""
        out = asdict(self)
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                out[k] = None
        return out


def simulate_stand(
    duration: float, scene: SceneConfig | None = None, robot: str = DEFAULT_ROBOT
) -> StandMetrics:
    """Hold the standing keyframe for ``duration`` seconds and measure the run.

    Args:
        duration: Simulated time, s (at least 1 s: the force sum is averaged
            over the last second, drift and slip are measured after 0.5 s).
        scene: Scene settings; the defaults if None.
        robot: The robot's name (see :mod:`balance_sim.robot.robots`).

    Returns:
        The metrics of the run.
    """
    if not (math.isfinite(duration) and MIN_DURATION_S <= duration <= MAX_DURATION_S):
        raise InputError(
            f"must be a number of seconds in [{MIN_DURATION_S:g}, {MAX_DURATION_S:g}], "
            f"got {duration!r}",
            field="--duration",
        )
    description = get_robot(robot)
    model = build_model(description, scene)
    plant = Plant(description, model)
    targets = mjcf.standing_targets(model, description)
    substeps = max(1, round(1.0 / (CONTROL_RATE_HZ * plant.timestep)))
    tick = substeps * plant.timestep
    n_ticks = round(duration / tick)
    settle_tick = round(SETTLE_S / tick)
    window = max(1, round(FORCE_WINDOW_S / tick))
    sole_sites = SOLES

    force_sum = np.full(n_ticks, np.nan)
    base_ref = np.zeros(3)
    sole_ref = np.zeros((2, 3))
    drift = 0.0
    slip = 0.0
    start = time.perf_counter()
    for k in range(n_ticks):
        plant.apply(targets)
        if plant.step(substeps) is not Status.OK:
            break
        meas = plant.read()
        force_sum[k] = meas.wrenches[SOLES[0]].force[2] + meas.wrenches[SOLES[1]].force[2]
        truth = plant.ground_truth(with_contacts=False)
        soles = np.array([truth.sites[s] for s in sole_sites])
        if k == settle_tick:
            base_ref = truth.base_position.copy()
            sole_ref = soles
        elif k > settle_tick:
            drift = max(drift, float(np.linalg.norm(truth.base_position - base_ref)))
            slip = max(slip, float(np.max(np.linalg.norm(soles - sole_ref, axis=1))))
    wall = time.perf_counter() - start

    truth = plant.ground_truth(with_contacts=False)
    mass = plant.mass
    weight = mass * float(np.linalg.norm(model.opt.gravity))
    last = force_sum[max(0, n_ticks - window) :]
    mean_force = float(np.mean(last)) if plant.status is Status.OK else float("nan")
    return StandMetrics(
        status=plant.status.value,
        fault=plant.fault,
        duration_s=float(plant.time),
        mass_kg=mass,
        height_m=mjcf.standing_height(model, description),
        weight_N=weight,
        foot_force_sum_N=mean_force,
        foot_force_error=(mean_force - weight) / weight,
        max_base_drift_m=drift if plant.status is Status.OK else float("nan"),
        max_foot_slip_m=slip if plant.status is Status.OK else float("nan"),
        waist_height_m=float(truth.base_position[2]),
        com_height_m=float(truth.com[2]),
        realtime_factor=float(plant.time / wall) if wall > 0 else float("nan"),
        timestep_s=plant.timestep,
        control_rate_hz=1.0 / tick,
        mujoco_warnings=plant.warning_counts(),
    )
