"""The wiping path: rest to rest, smooth, the planned length and speed."""

import math

import numpy as np
import pytest

from balance_sim.control.spec import WipeSpec
from balance_sim.control.wipe_path import WipePath
from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR, load_scenario

ORIGIN = np.array([-0.3, 1.1])


def _trace(spec, dt=1e-3):
    path = WipePath(spec, ORIGIN, 2.0)
    ts = np.arange(1.9, path.t_end + 0.1, dt)
    samples = [path.sample(float(t)) for t in ts]
    return (
        path,
        ts,
        np.array([s.position for s in samples]),
        np.array([s.velocity for s in samples]),
    )


@pytest.mark.parametrize("pattern", ["strokes", "circle"])
def test_velocity_is_the_derivative_and_continuous(pattern):
    spec = WipeSpec(pattern=pattern)
    _, ts, p, v = _trace(spec)
    dp = np.gradient(p, ts, axis=0)
    assert np.max(np.abs(dp[1:-1] - v[1:-1])) < 2e-4
    # no velocity jump: the largest change per ms is v * pi / (2 Ta) * 1 ms
    jump = spec.speed * math.pi / (2 * spec.accel_time) * 1e-3
    assert np.max(np.abs(np.diff(v, axis=0))) <= jump * 1.01
    assert np.max(np.linalg.norm(v, axis=1)) <= spec.speed + 1e-12


def test_strokes_span_the_stroke_length_and_end_at_rest():
    spec = WipeSpec(strokes=3, stroke_length=0.3, speed=0.1, accel_time=0.5)
    path, _, p, v = _trace(spec)
    assert p[:, 0].min() == pytest.approx(ORIGIN[0], abs=1e-9)
    assert p[:, 0].max() == pytest.approx(ORIGIN[0] + 0.3, abs=1e-9)
    assert np.ptp(p[:, 1]) == pytest.approx(0.0, abs=1e-12)
    assert path.sample(path.t_end).position[0] == pytest.approx(ORIGIN[0] + 0.3)
    assert np.all(v[0] == 0) and np.all(v[-1] == 0)
    assert spec.duration == pytest.approx(3 * (3.0 + 1.0 * (1 - 2 / math.pi)))


def test_circle_has_its_radius_and_closes():
    spec = WipeSpec(pattern="circle", radius=0.1, turns=1.0)
    path, _, p, _ = _trace(spec)
    centre = ORIGIN + np.array([0.0, 0.1])
    assert np.allclose(np.linalg.norm(p - centre, axis=1), 0.1, atol=1e-12)
    assert np.allclose(path.sample(path.t_end).position, ORIGIN, atol=1e-12)
    assert np.allclose(path.points()[[0, -1]], [ORIGIN, ORIGIN], atol=1e-12)


def test_sliding_flag_off_at_the_reversals():
    spec = WipeSpec(strokes=2)
    path = WipePath(spec, ORIGIN, 0.0)
    assert not path.sample(spec.segment_time).sliding  # reversal: at rest
    assert path.sample(0.5 * spec.segment_time).sliding
    assert not path.sample(-0.1).sliding and not path.sample(spec.duration + 0.1).sliding


def test_a_path_too_long_for_the_hold_is_rejected():
    with pytest.raises(InputError, match=r"wipe.start \+ the sliding time .* force.hold"):
        load_scenario(SCENARIO_DIR / "wipe.toml", {"wipe.strokes": 20})


def test_a_stroke_too_short_to_reach_speed_is_rejected():
    with pytest.raises(InputError, match="too short to reach speed"):
        load_scenario(SCENARIO_DIR / "wipe.toml", {"wipe.stroke_length": 0.05})
