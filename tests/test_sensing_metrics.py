"""metrics.sensing: the tilt error of the observer and the sensing table."""

import math

import numpy as np
import pytest

from balance_sim.logging.series import RunSeries
from balance_sim.metrics.sensing import max_tilt_error_deg, sensing_figures, tilt_error_deg
from balance_sim.robot.sensor_config import SensorsConfig


def up(angle_deg: float, axis: int = 0) -> tuple[float, float, float]:
    a = math.radians(angle_deg)
    v = [0.0, 0.0, math.cos(a)]
    v[axis] = math.sin(a)
    return (v[0], v[1], v[2])


def series(estimates, truths) -> RunSeries:
    s = RunSeries(capacity=len(estimates), meta={})
    for k, (e, g) in enumerate(zip(estimates, truths, strict=True)):
        row = {"base_up_gt": g, "ctl/base_up_x": e[0], "ctl/base_up_y": e[1], "ctl/base_up_z": e[2]}
        s.append(0.005 * k, row)
    return s


def test_tilt_error_is_the_angle_between_the_up_directions() -> None:
    est = np.array([up(0.3), up(-0.2, 1), up(5.0)])
    gt = np.array([up(0.0), up(0.3, 1), up(5.0)])
    assert tilt_error_deg(est, gt) == pytest.approx([0.3, 0.5, 0.0], abs=1e-9)
    # any norm; NaN rows stay NaN
    assert tilt_error_deg(2 * est[:1], gt[:1])[0] == pytest.approx(0.3, abs=1e-9)
    assert math.isnan(tilt_error_deg(np.array([[np.nan, 0, 1.0]]), gt[:1])[0])


def test_max_over_the_run_and_its_direction() -> None:
    s = series([up(0.1), up(0.7), up(0.2)], [up(0.0), up(0.0), up(0.4)])
    assert max_tilt_error_deg(s) == pytest.approx(0.7, abs=1e-9)
    worse = series([up(0.1), up(1.7), up(0.2)], [up(0.0), up(0.0), up(0.4)])
    assert max_tilt_error_deg(worse) > max_tilt_error_deg(s)


def test_without_the_columns_it_is_nan() -> None:
    s = RunSeries(capacity=1, meta={})
    s.append(0.0, {"com_gt": (0.0, 0.0, 0.8)})
    assert math.isnan(max_tilt_error_deg(s))


def test_sensing_table_echoes_the_settings_and_the_seed_used() -> None:
    s = series([up(0.0)], [up(0.0)])
    real = sensing_figures(SensorsConfig(kind="realistic"), 12, s)
    assert real["sensing"]["kind"] == "realistic"
    assert real["sensing"]["seed"] == 12
    assert real["sensing"]["latency_ticks"] == 1
    assert real["sensing"]["imu"]["gyro_noise"] == SensorsConfig(kind="realistic").imu.gyro_noise
    assert real["sensing"]["noise_scale"] == 1.0
    assert sensing_figures(SensorsConfig(noise_scale=2.5), 12, s)["sensing"]["noise_scale"] == 2.5
    ideal = sensing_figures(SensorsConfig(kind="ideal"), 12, s)["sensing"]
    assert ideal == {"kind": "ideal", "latency_ticks": 0, "orientation": "simulator"}
