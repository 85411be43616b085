"""The controller's own model of the robot: pinocchio over the same MJCF.

Conventions (checked in tests/robot/test_pinocchio_model.py):

- MuJoCo ``qpos`` = (base position, base quaternion **w, x, y, z**, joints in
  :data:`balance_sim.robot.names.JOINTS` order). Pinocchio ``q`` = (base
  position, base quaternion **x, y, z, w**, joints in the parser's order). The
  joints are mapped by name, never by position.
- MuJoCo ``qvel`` of a free joint = (linear velocity of the body origin in the
  **world** frame, angular velocity in the **body** frame). Pinocchio's
  free-flyer ``v`` = (linear velocity of the body origin in the **body** frame,
  angular velocity in the **body** frame). So ``v[:3] = R^T qvel[:3]`` and
  ``v[3:6] = qvel[3:6]``.
- Frames: pinocchio 4.1's MJCF parser turns every ``<site>`` into an
  operational frame of the same name, placed as in the MJCF; the soles, palms
  and IMU are looked up by site name.

With an explicit ``<inertial>`` on every body (the model's rule), pinocchio's
mass, CoM and frames equal MuJoCo's to rounding error.

One ``pin.Data`` is kept and reused: every call overwrites it, so results are
returned as fresh numpy arrays (copies), never views into the data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from balance_sim.exceptions import InputError, ModelError
from balance_sim.robot import names
from balance_sim.robot.pose import Pose, quat_wxyz_to_matrix

Vec = NDArray[np.float64]

#: Frames the controller needs (MJCF site names).
DEFAULT_FRAMES: tuple[str, ...] = (
    names.R_SOLE,
    names.L_SOLE,
    names.R_PALM,
    names.L_PALM,
    names.IMU_SITE,
)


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
    base frame and velocities are those due to the joint velocities only,
    expressed in the base frame. The observer composes them with its estimate
    of the base pose and twist.

    Attributes:
        com: CoM in the base frame, m.
        com_velocity: d/dt of ``com`` (joint motion only), base frame, m/s.
        frames: Pose of each frame in the base frame.
        frame_motions: Velocity of each frame relative to the base, base axes.
    """

    com: Vec
    com_velocity: Vec
    frames: dict[str, Pose]
    frame_motions: dict[str, FrameMotion]


class RawBaseKinematics(NamedTuple):
    """:class:`BaseFrameKinematics` as plain Python floats, for the observer's hot path.

    Same quantities and frames (base at the identity, at rest), without numpy
    arrays or dictionaries: lists in the order of the frame ids asked for.

    Attributes:
        com: CoM in the base frame, m, [x, y, z].
        com_velocity: d/dt of ``com`` (joint motion only), base frame, m/s.
        placements: Each frame's pose in the base frame as its homogeneous
            matrix's rows, ``[[r00, r01, r02, x], [r10, r11, r12, y],
            [r20, r21, r22, z], [0, 0, 0, 1]]``.
        motions: Each motion frame's velocity relative to the base, base axes:
            ``[vx, vy, vz, wx, wy, wz]`` (origin's velocity, then angular), m/s
            and rad/s.
    """

    com: list[float]
    com_velocity: list[float]
    placements: list[list[list[float]]]
    motions: list[list[float]]


class RobotModel:
    """Pinocchio model of the robot, with MuJoCo <-> pinocchio conversions.

    Args:
        mjcf_path: The robot's MJCF (the robot alone or a scene including it).
        joint_names: Order of the joints in MuJoCo's ``qpos[7:]`` and in the
            measurements.
        frames: Site names to look up as frames.

    Raises:
        InputError: if the file does not exist.
        ModelError: if a joint or a frame is missing, or a joint is not 1-DoF.
    """

    def __init__(
        self,
        mjcf_path: Path | str = names.ROBOT_XML,
        joint_names: Sequence[str] = names.JOINTS,
        frames: Sequence[str] = DEFAULT_FRAMES,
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
        self.nq: int = model.nq
        self.nv: int = model.nv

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
        #: Pinocchio q index of each joint, in ``joint_names`` order.
        self.joint_q_index: NDArray[np.int64] = np.array(jq, dtype=np.int64)
        #: Pinocchio v index of each joint, in ``joint_names`` order.
        self.joint_v_index: NDArray[np.int64] = np.array(jv, dtype=np.int64)

        op_frames = [f.name for f in model.frames if f.type == pin.FrameType.OP_FRAME]
        self.frame_ids: dict[str, int] = {}
        for name in frames:
            if not model.existFrame(name):
                raise ModelError("frame (site)", name, op_frames)
            self.frame_ids[name] = model.getFrameId(name)

        #: Total mass, kg.
        self.mass: float = float(pin.computeTotalMass(model))
        self._q0 = pin.neutral(model)
        self._v0 = np.zeros(model.nv)
        # The joints are usually in the parser's order: a slice is cheaper than an index array.
        n = len(jq)
        self._q_slice = slice(7, 7 + n) if jq == list(range(7, 7 + n)) else None
        self._v_slice = slice(6, 6 + n) if jv == list(range(6, 6 + n)) else None

    # --- conversions -------------------------------------------------------

    def q_from_qpos(self, qpos: Vec) -> Vec:
        """Return pinocchio's q from MuJoCo's qpos."""
        q = np.empty(self.nq)
        q[0:3] = qpos[0:3]
        q[3:6] = qpos[4:7]
        q[6] = qpos[3]
        q[self.joint_q_index] = qpos[7:]
        return q

    def qpos_from_q(self, q: Vec) -> Vec:
        """Return MuJoCo's qpos from pinocchio's q."""
        qpos = np.empty(self.nq)
        qpos[0:3] = q[0:3]
        qpos[3] = q[6]
        qpos[4:7] = q[3:6]
        qpos[7:] = q[self.joint_q_index]
        return qpos

    def v_from_qvel(self, qpos: Vec, qvel: Vec) -> Vec:
        """Return pinocchio's v from MuJoCo's qvel (qpos gives the base rotation)."""
        rot = quat_wxyz_to_matrix(qpos[3:7])
        v = np.empty(self.nv)
        v[0:3] = rot.T @ qvel[0:3]
        v[3:6] = qvel[3:6]
        v[self.joint_v_index] = qvel[6:]
        return v

    def qvel_from_v(self, q: Vec, v: Vec) -> Vec:
        """Return MuJoCo's qvel from pinocchio's v (q gives the base rotation)."""
        rot = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        qvel = np.empty(self.nv)
        qvel[0:3] = rot @ v[0:3]
        qvel[3:6] = v[3:6]
        qvel[6:] = v[self.joint_v_index]
        return qvel

    def configuration(self, base: Pose, joints: Vec) -> Vec:
        """Return pinocchio's q for a base pose (world) and joint angles (rad)."""
        q = np.empty(self.nq)
        q[0:3] = base.position
        q[3:7] = pin.Quaternion(base.rotation).coeffs()  # x, y, z, w
        q[self.joint_q_index] = joints
        return q

    def velocity(
        self, base_rotation: NDArray[np.float64], linear: Vec, angular: Vec, joints_dot: Vec
    ) -> Vec:
        """Return pinocchio's v from the base twist in world axes and joint rates.

        Args:
            base_rotation: World from base rotation.
            linear: Velocity of the base origin, world axes, m/s.
            angular: Angular velocity of the base, world axes, rad/s.
            joints_dot: Joint velocities, rad/s, ``joint_names`` order.
        """
        v = np.empty(self.nv)
        v[0:3] = base_rotation.T @ linear
        v[3:6] = base_rotation.T @ angular
        v[self.joint_v_index] = joints_dot
        return v

    # --- kinematics ----------------------------------------------------------

    def total_mass(self) -> float:
        """Return the total mass, kg."""
        return self.mass

    def com(self, q: Vec) -> Vec:
        """Return the CoM, world frame, m."""
        return np.array(pin.centerOfMass(self.model, self.data, q, False))

    def com_velocity(self, q: Vec, v: Vec) -> Vec:
        """Return the CoM velocity, world frame, m/s."""
        pin.centerOfMass(self.model, self.data, q, v, False)
        return np.array(self.data.vcom[0])

    def frame_pose(self, q: Vec, name: str) -> Pose:
        """Return the world pose of a frame (site) at configuration q."""
        fid = self._frame_id(name)
        pin.framesForwardKinematics(self.model, self.data, q)
        oMf = self.data.oMf[fid]
        return Pose(np.array(oMf.translation), np.array(oMf.rotation))

    def frame_poses(self, q: Vec) -> dict[str, Pose]:
        """Return the world poses of all the model's named frames at q."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return {
            n: Pose(np.array(self.data.oMf[i].translation), np.array(self.data.oMf[i].rotation))
            for n, i in self.frame_ids.items()
        }

    def frame_jacobian(self, q: Vec, name: str) -> NDArray[np.float64]:
        """Return the 6 x nv Jacobian of a frame, LOCAL_WORLD_ALIGNED (linear first).

        Rows 0-2 map v to the velocity of the frame's origin in world axes,
        rows 3-5 to its angular velocity in world axes.
        """
        fid = self._frame_id(name)
        return np.array(
            pin.computeFrameJacobian(
                self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
        )

    def com_jacobian(self, q: Vec) -> NDArray[np.float64]:
        """Return the 3 x nv CoM Jacobian (world axes): ``vcom = J v``."""
        return np.array(pin.jacobianCenterOfMass(self.model, self.data, q, False))

    def centroidal_momentum(self, q: Vec, v: Vec) -> Vec:
        """Return the centroidal momentum (linear N s, angular about the CoM N m s), world."""
        h = pin.computeCentroidalMomentum(self.model, self.data, q, v)
        return np.concatenate([h.linear, h.angular])

    def base_frame_kinematics(
        self,
        joints: Vec,
        joints_dot: Vec,
        frames: Sequence[str] | None = None,
        motions: Sequence[str] | None = None,
    ) -> BaseFrameKinematics:
        """Return CoM and frames relative to the base from joint angles and rates.

        One forward pass (about 15-30 us): the base is put at the identity, at
        rest, so positions come out in the base frame and velocities are the
        joints' contribution, in base axes.

        Args:
            joints: Joint angles, rad, ``joint_names`` order.
            joints_dot: Joint velocities, rad/s.
            frames: Frames whose poses to return; all of ``frame_ids`` if None.
            motions: Frames whose velocities to return; ``frames`` if None.
        """
        q, v = self._base_at_rest(joints, joints_dot)
        model, data = self.model, self.data
        pin.centerOfMass(model, data, q, v, False)  # also runs forwardKinematics(q, v)
        pin.updateFramePlacements(model, data)
        ids = self.frame_ids
        names_f = ids if frames is None else frames
        names_m = names_f if motions is None else motions
        poses: dict[str, Pose] = {}
        for n in names_f:
            oMf = data.oMf[ids[n] if n in ids else self._frame_id(n)]
            poses[n] = Pose(oMf.translation.copy(), oMf.rotation.copy())
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        motion: dict[str, FrameMotion] = {}
        for n in names_m:
            mo = pin.getFrameVelocity(model, data, ids[n] if n in ids else self._frame_id(n), lwa)
            motion[n] = FrameMotion(mo.linear.copy(), mo.angular.copy())
        return BaseFrameKinematics(
            com=data.com[0].copy(),
            com_velocity=data.vcom[0].copy(),
            frames=poses,
            frame_motions=motion,
        )

    def base_kinematics_raw(
        self,
        joints: Vec,
        joints_dot: Vec,
        frame_ids: Sequence[int],
        motion_ids: Sequence[int],
    ) -> RawBaseKinematics:
        """Return :meth:`base_frame_kinematics`'s quantities as plain floats (a few us).

        The same pinocchio pass (CoM with its velocity, which runs the forward
        kinematics), then only the frames asked for are placed (pinocchio's
        ``updateFramePlacement`` for each, not all of the model's frames) and
        only the motion frames' velocities are read. Other frames in
        ``self.data.oMf`` are left as they were.

        Args:
            joints: Joint angles, rad, ``joint_names`` order.
            joints_dot: Joint velocities, rad/s.
            frame_ids: Pinocchio ids of the frames to place (see :meth:`frame_id`).
            motion_ids: Pinocchio ids of the frames whose velocities to return.
        """
        q, v = self._base_at_rest(joints, joints_dot)
        model, data = self.model, self.data
        com = pin.centerOfMass(model, data, q, v, False).tolist()
        ufp = pin.updateFramePlacement
        placements = [ufp(model, data, i).homogeneous.tolist() for i in frame_ids]
        gfv = pin.getFrameVelocity
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        motions = [gfv(model, data, i, lwa).vector.tolist() for i in motion_ids]
        return RawBaseKinematics(com, data.vcom[0].tolist(), placements, motions)

    def base_kinematics_into(
        self,
        joints: Vec,
        joints_dot: Vec,
        frame_ids: Sequence[int],
        motion_ids: Sequence[int],
        placements: NDArray[np.float64],
        motions: NDArray[np.float64],
        com: Vec,
        com_velocity: Vec,
    ) -> None:
        """Write :meth:`base_kinematics_raw`'s quantities into arrays (the compiled observer).

        The same pinocchio pass and the same values, written instead of
        returned as lists.

        Args:
            joints: Joint angles, rad, ``joint_names`` order.
            joints_dot: Joint velocities, rad/s.
            frame_ids: Pinocchio ids of the frames to place (see :meth:`frame_id`).
            motion_ids: Pinocchio ids of the frames whose velocities to return.
            placements: (len(frame_ids), 4, 4): each frame's homogeneous matrix
                in the base frame.
            motions: (len(motion_ids), 6): each motion frame's velocity
                relative to the base, base axes, linear then angular.
            com: (3,): the CoM in the base frame, m.
            com_velocity: (3,): its velocity due to the joints, m/s.
        """
        q, v = self._base_at_rest(joints, joints_dot)
        model, data = self.model, self.data
        com[:] = pin.centerOfMass(model, data, q, v, False)
        com_velocity[:] = data.vcom[0]
        ufp = pin.updateFramePlacement
        for k, i in enumerate(frame_ids):
            placements[k] = ufp(model, data, i).homogeneous
        gfv = pin.getFrameVelocity
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        for k, i in enumerate(motion_ids):
            motions[k] = gfv(model, data, i, lwa).vector

    def _base_at_rest(self, joints: Vec, joints_dot: Vec) -> tuple[Vec, Vec]:
        """Return (q, v) with the base at the identity, at rest, and these joints.

        The model's own buffers, filled in place (a slice where the joints are
        contiguous, cheaper than an index array; the same values).
        """
        q, v = self._q0, self._v0
        if self._q_slice is not None:
            q[self._q_slice] = joints
        else:
            q[self.joint_q_index] = joints
        if self._v_slice is not None:
            v[self._v_slice] = joints_dot
        else:
            v[self.joint_v_index] = joints_dot
        return q, v

    def frame_id(self, name: str) -> int:
        """Return the pinocchio id of a frame looked up at construction.

        Raises:
            ModelError: if the model was built without that frame.
        """
        return self._frame_id(name)

    def _frame_id(self, name: str) -> int:
        fid = self.frame_ids.get(name)
        if fid is None:
            raise ModelError("frame (site)", name, self.frame_ids)
        return fid
