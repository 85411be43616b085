"""The controller's own model of the robot: pinocchio over the same MJCF.

The observers need the robot's kinematics relative to its floating base:
:meth:`RobotModel.base_frame_kinematics` puts the base at the identity, at
rest, and returns the CoM and the frames (MJCF sites) in the base frame, and
their velocities due to the joint rates in base axes. With the base pose
``(p, R)`` and twist ``(v, w)`` (world axes) the world values are

- position of a point ``x`` of the base frame: ``p + R x``;
- its velocity: ``v + w x (R x) + R xdot``;
- angular velocity of a frame: ``w + R w_rel``.

Conventions: pinocchio's free-flyer ``q`` holds the base quaternion as (x,
y, z, w), MuJoCo's ``qpos`` as (w, x, y, z); the joints are mapped by name,
never by position. Pinocchio 4.1's MJCF parser turns every ``<site>`` into an
operational frame of the same name, placed as in the MJCF.

With an explicit ``<inertial>`` on every body (the model's rule), pinocchio's
mass, CoM and frames equal MuJoCo's to rounding error
(tests/robot/test_pinocchio_model.py).

One ``pin.Data`` is kept and reused: every call overwrites it, so results are
returned as fresh numpy arrays, never views into the data.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_sim.exceptions import InputError, ModelError
from balance_sim.robot.description import CONTACT_SITES, IMU_FRAME, RobotDescription
from balance_sim.robot.pose import Pose

Vec = NDArray[np.float64]

#: Frames the controller needs (logical names): the contact sites, then the IMU.
DEFAULT_FRAMES: tuple[str, ...] = (*CONTACT_SITES, IMU_FRAME)

_LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class FrameMotion:
    """Velocity of a frame's origin and of its axes.

    Attributes:
        linear: Velocity of the origin, m/s, in the reference frame's axes.
        angular: Angular velocity, rad/s, in the reference frame's axes.
    """

    linear: Vec
    angular: Vec


@dataclass(frozen=True)
class BaseFrameKinematics:
    """Kinematics relative to the floating base, from the joints alone.

    Computed with the base at the identity and at rest: positions are in the
    base frame, velocities are those due to the joint velocities only, in
    base axes (see the module doc for the composition with the base's pose
    and twist).

    Attributes:
        frame_names: Frames placed, in the order of ``placements``.
        motion_names: Frames whose velocities are given, in the order of ``motions``.
        com: CoM in the base frame, m, shape (3,).
        com_velocity: d/dt of ``com`` (joint motion only), base frame, m/s.
        placements: Each frame's pose in the base frame as a homogeneous
            matrix, shape (len(frame_names), 4, 4).
        motions: Each motion frame's velocity relative to the base, base
            axes, shape (len(motion_names), 6): the origin's velocity (m/s)
            then the angular velocity (rad/s).
    """

    frame_names: tuple[str, ...]
    motion_names: tuple[str, ...]
    com: Vec
    com_velocity: Vec
    placements: NDArray[np.float64]
    motions: NDArray[np.float64]

    @property
    def frames(self) -> dict[str, Pose]:
        """Return each placed frame's pose in the base frame, by name."""
        return {
            n: Pose(h[:3, 3], h[:3, :3])
            for n, h in zip(self.frame_names, self.placements, strict=True)
        }

    @property
    def frame_motions(self) -> dict[str, FrameMotion]:
        """Return each motion frame's velocity relative to the base, by name."""
        return {
            n: FrameMotion(m[:3], m[3:])
            for n, m in zip(self.motion_names, self.motions, strict=True)
        }


class RobotModel:
    """Pinocchio model of the robot, with MuJoCo <-> pinocchio conversions.

    Args:
        mjcf_path: The robot's MJCF (the robot alone or a scene including it).
        joint_names: Order of the joints in MuJoCo's ``qpos[7:]`` and in the
            measurements.
        frames: Site names to look up as frames, or a map from the names the
            callers use (logical names) to the model's site names.

    Raises:
        InputError: if the file does not exist.
        ModelError: if a joint or a frame is missing, or a joint is not 1-DoF.
    """

    def __init__(
        self,
        mjcf_path: Path | str,
        joint_names: Sequence[str],
        frames: Sequence[str] | Mapping[str, str] = DEFAULT_FRAMES,
    ):
        path = Path(mjcf_path)
        if not path.is_file():
            raise InputError(f"the robot model file '{path}' does not exist", field="robot.model")
        model = pin.buildModelFromMJCF(str(path))
        if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
            # A fixed-base MJCF: give it the floating base the observer estimates.
            model, _ = pin.buildModelFromMJCF(
                str(path), pin.JointModel(pin.JointModelFreeFlyer()), "root"
            )
        self.model: pin.Model = model
        self.data: pin.Data = model.createData()
        self.joint_names: tuple[str, ...] = tuple(joint_names)

        available = [model.names[i] for i in range(2, model.njoints)]
        jq, jv = [], []
        for name in self.joint_names:
            if not model.existJointName(name):
                raise ModelError("joint", name, available)
            jm = model.joints[model.getJointId(name)]
            if jm.nq != 1 or jm.nv != 1:
                raise ModelError("1-DoF joint", name, available)
            jq.append(jm.idx_q)
            jv.append(jm.idx_v)
        if len(jq) != model.nq - 7:
            missing = sorted(set(available) - set(self.joint_names))
            raise ModelError("joint list entry", ", ".join(missing), self.joint_names)
        # pinocchio's q and v index of each joint, in joint_names order
        self._joint_q_index = np.array(jq, dtype=np.int64)
        self._joint_v_index = np.array(jv, dtype=np.int64)

        op_frames = [f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME]
        site_of = dict(frames) if isinstance(frames, Mapping) else {f: f for f in frames}
        self.frame_ids: dict[str, int] = {}
        for name, site in site_of.items():
            if not model.existFrame(site):
                raise ModelError("frame (site)", site, op_frames)
            self.frame_ids[name] = model.getFrameId(site)

        #: Total mass, kg.
        self.mass: float = float(pin.computeTotalMass(model))
        # base_frame_kinematics' last call: (frames, motions, the joints' and rates' bytes), result
        self._last_kinematics: tuple[tuple[object, ...], BaseFrameKinematics] | None = None
        self._q0 = pin.neutral(model)
        self._v0 = np.zeros(model.nv)
        # The joints are usually in the parser's order: a slice is cheaper than an index array.
        n = len(jq)
        self._q_slice = slice(7, 7 + n) if jq == list(range(7, 7 + n)) else None
        self._v_slice = slice(6, 6 + n) if jv == list(range(6, 6 + n)) else None

    @classmethod
    def of(cls, robot: RobotDescription) -> RobotModel:
        """Build the model of a robot description, its frames by logical name."""
        return cls(robot.robot_mjcf(), robot.joints, robot.frames())

    # --- kinematics ----------------------------------------------------------

    def base_frame_kinematics(
        self,
        joints: Vec,
        joints_dot: Vec,
        frames: Sequence[str] | None = None,
        motions: Sequence[str] | None = None,
    ) -> BaseFrameKinematics:
        """Return the CoM and frames relative to the base from joint angles and rates.

        One forward pass with the base at the identity, at rest (the CoM
        with its velocity, which runs the forward kinematics), then only the
        frames asked for are placed and only the motion frames' velocities
        are read. A call with the previous call's frames, joint angles and
        rates (the same bits) returns the previous result, the same object
        (the sensing step and the observer ask for one tick's kinematics):
        callers never write into it.

        Args:
            joints: Joint angles, rad, ``joint_names`` order.
            joints_dot: Joint velocities, rad/s.
            frames: Frames to place; all of ``frame_ids`` if None.
            motions: Frames whose velocities to return; ``frames`` if None.

        Raises:
            ModelError: if the model was built without one of the frames.
        """
        frame_names = tuple(self.frame_ids) if frames is None else tuple(frames)
        motion_names = frame_names if motions is None else tuple(motions)
        key = (
            frame_names,
            motion_names,
            np.asarray(joints, dtype=float).tobytes(),
            np.asarray(joints_dot, dtype=float).tobytes(),
        )
        last = self._last_kinematics
        if last is not None and last[0] == key:
            return last[1]
        q, v = self._base_at_rest(joints, joints_dot)
        model, data = self.model, self.data
        com = np.array(pin.centerOfMass(model, data, q, v, False))
        placements = np.empty((len(frame_names), 4, 4))
        for k, name in enumerate(frame_names):
            placements[k] = pin.updateFramePlacement(model, data, self._frame_id(name)).homogeneous
        velocities = np.empty((len(motion_names), 6))
        for k, name in enumerate(motion_names):
            velocities[k] = pin.getFrameVelocity(
                model, data, self._frame_id(name), _LOCAL_WORLD_ALIGNED
            ).vector
        result = BaseFrameKinematics(
            frame_names, motion_names, com, np.array(data.vcom[0]), placements, velocities
        )
        self._last_kinematics = (key, result)
        return result

    def _base_at_rest(self, joints: Vec, joints_dot: Vec) -> tuple[Vec, Vec]:
        """Return (q, v) with the base at the identity, at rest, and these joints.

        The model's own buffers, filled in place (a slice where the joints are
        contiguous, cheaper than an index array; the same values).
        """
        q, v = self._q0, self._v0
        if self._q_slice is not None:
            q[self._q_slice] = joints
        else:
            q[self._joint_q_index] = joints
        if self._v_slice is not None:
            v[self._v_slice] = joints_dot
        else:
            v[self._joint_v_index] = joints_dot
        return q, v

    def _frame_id(self, name: str) -> int:
        fid = self.frame_ids.get(name)
        if fid is None:
            raise ModelError("frame (site)", name, self.frame_ids)
        return fid


def imu_in_base(model: RobotModel) -> NDArray[np.float64]:
    """Return the rotation base-from-IMU (the IMU site is rigid on the base).

    Raises:
        ModelError: if the model was built without the IMU frame.
    """
    zeros = np.zeros(len(model.joint_names))
    kin = model.base_frame_kinematics(zeros, zeros, (IMU_FRAME,), ())
    return kin.placements[0, :3, :3].copy()
