"""RobotState's finiteness check: compiled, and the same source interpreted."""

from __future__ import annotations

import numpy as np
from doubles import interpreted

from balance_sim.robot.pose import Pose
from balance_sim.robot.state import RobotState


def _state(**changes: object) -> RobotState:
    fields: dict[str, object] = {
        "t": 0.0,
        "base_position": np.zeros(3),
        "base_quat": np.array([1.0, 0.0, 0.0, 0.0]),
        "base_rotation": np.eye(3),
        "base_linear_velocity": np.zeros(3),
        "base_angular_velocity": np.zeros(3),
        "q": np.zeros(5),
        "qdot": np.zeros(5),
        "com": np.zeros(3),
        "com_velocity": np.zeros(3),
        "frames": {"r_sole": Pose(np.zeros(3), np.eye(3))},
    }
    fields.update(changes)
    return RobotState(**fields)  # type: ignore[arg-type]


def _verdicts() -> list[bool]:
    """is_finite of a finite state, then of one NaN or inf in each kind of array."""
    rotation = np.eye(3)
    rotation[1, 2] = np.inf
    qdot = np.zeros(5)
    qdot[4] = np.nan
    return [
        _state().is_finite(),
        _state(base_rotation=rotation).is_finite(),
        _state(qdot=qdot).is_finite(),
        _state(frames={"r_sole": Pose(np.array([0.0, np.nan, 0.0]), np.eye(3))}).is_finite(),
        _state(com=np.array([1e308, -1e308, 0.0])).is_finite(),  # huge but finite
    ]


def test_is_finite_rejects_nan_and_inf_anywhere() -> None:
    assert _verdicts() == [True, False, False, False, True]


def test_the_same_source_interpreted_gives_the_same_verdicts() -> None:
    """NUMBA_DISABLE_JIT=1 runs the check as plain Python: the same answers."""
    assert interpreted(__file__, "_verdicts") == _verdicts()
