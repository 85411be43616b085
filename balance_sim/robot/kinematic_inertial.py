"""The kinematic-inertial observer: the floating base from the IMU and the stance soles.

mc_rtc's KinematicInertial estimator, with the velocity from the gyro and
the kinematics. World frame z up, SI units. Each update, from the
measurements (:class:`~balance_sim.robot.measurements.Measurements`):

1. Joint kinematics relative to the base (one pinocchio pass,
   :meth:`~balance_sim.robot.pinocchio_model.RobotModel.base_frame_kinematics`):
   each sole's pose ``(R_s, t_s)`` and velocity in the base frame, the CoM.
2. Orientation ``R`` (world from base): the IMU's ``R_imu = Q B^T`` (``Q`` its
   quaternion, ``B`` base from IMU) turned about the world vertical,
   ``R = Rz(psi) R_imu``. The tilt is the IMU's; the IMU's yaw drifts, and
   the anchored stance soles do not turn about the vertical, so ``psi`` is
   the weighted circular mean of ``yaw(anchor_i) - yaw(R_imu R_s_i)`` (the
   heading of a sole's x axis seen from above, which a sole tilting about
   its toe, heel or side edge keeps). Without an anchored sole, the previous
   yaw is integrated with the previous yaw rate. At reset the yaw is the
   IMU's: this fixes the world heading.
3. Position: the point of a stance sole that does not move is its centre of
   pressure ``c_i`` (:mod:`balance_sim.robot.soles`; every point of a flat
   sole is fixed, a sole tilting about an edge has its CoP on that edge).
   Each anchored sole gives ``p_i = anchor_i * c_i - R p_ci`` (``p_ci`` the
   CoP in the base frame); ``p = sum w_i p_i`` with ``w_i = (f_i -
   threshold) / sum`` over the anchored soles (all loaded: ``f_i >
   threshold``): the fixed point slides between the feet with the load, and
   a foot's weight goes continuously to zero as it unloads.
4. Velocity, from the gyro and the kinematics (no finite difference, no
   lag): the CoP does not move, ``0 = v + w x (R p_ci) + R pdot_ci``, so ``v
   = -sum w_i (w x (R p_ci) + R pdot_ci)``, ``w = R B g`` the gyro ``g`` in
   world axes and ``pdot_ci`` the CoP's velocity relative to the base.
   Without an anchored sole the position is propagated with the last
   velocity.
5. CoM and the sole and palm frames from the estimated base.

Anchors: at reset every loaded sole is anchored and the world frame is fixed
so that the loaded soles' mean centre is at ``origin`` (the scene's world
origin is the soles' midpoint at half-sitting, on the floor). Afterwards a
sole that becomes loaded (lands) is anchored where the estimate puts it, a
sole that unloads, or that the controller slides (:meth:`set_sliding`),
loses its anchor.

The arithmetic is :func:`balance_sim.robot.observer_kernel.kinematic_inertial`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import AssumptionError
from balance_sim.robot import observer_kernel
from balance_sim.robot.measurements import Measurements
from balance_sim.robot.pinocchio_model import RobotModel, imu_in_base
from balance_sim.robot.pose import Pose
from balance_sim.robot.soles import DEFAULT_CONTACT_THRESHOLD_N, contact_threshold, read_soles
from balance_sim.robot.state import SOLES, STATE_FRAMES, RobotState


class KinematicInertialObserver:
    """Floating-base estimate from the IMU and the stance soles (module doc).

    Args:
        model: The controller's robot model.
        contact_threshold_N: Normal force above which a sole is in contact, N.
        origin: World position of the loaded soles' mean centre at reset, m.

    Raises:
        ModelError: if the model lacks a sole, palm or IMU frame.
        InputError: if the contact threshold is not positive.
    """

    def __init__(
        self,
        model: RobotModel,
        *,
        contact_threshold_N: float = DEFAULT_CONTACT_THRESHOLD_N,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
    ):
        self.model = model
        self.contact_threshold_N = contact_threshold(contact_threshold_N)
        self.origin = np.array(origin, dtype=float)
        self._imu_in_base = imu_in_base(model)
        # each sole's world pose where it is anchored (4x4), and whether it is
        self._anchors = np.tile(np.eye(4), (len(SOLES), 1, 1))
        self._anchored = np.zeros(len(SOLES), dtype=bool)
        # soles the controller slides on purpose: never an anchor while they slide
        self._sliding = np.zeros(len(SOLES), dtype=bool)
        self._values: NDArray[np.float64] | None = None  # the last estimate's
        self._t = 0.0
        self._sole_motions = np.zeros((0, 6))

    @property
    def anchors(self) -> dict[str, Pose]:
        """Return the world pose of each anchored sole (where it stood when anchored)."""
        return {
            s: Pose(self._anchors[i, :3, 3].copy(), self._anchors[i, :3, :3].copy())
            for i, s in enumerate(SOLES)
            if self._anchored[i]
        }

    def sole_rates(self) -> dict[str, tuple[float, float, float]]:
        """Return each sole's angular velocity relative to the base, base axes, rad/s.

        From the joint rates of the last :meth:`reset` or :meth:`update`
        (empty before the first). A sole fixed on the floor turns with the
        world, so the base turns at minus this rate.
        """
        return {
            s: (float(m[3]), float(m[4]), float(m[5]))
            for s, m in zip(SOLES, self._sole_motions, strict=False)
        }

    def set_sliding(self, sites: Sequence[str]) -> None:
        """Say which soles slide on purpose from now on (a foot shuffling).

        A sliding sole is no anchor, however loaded; once it stops sliding
        it is anchored where the estimate puts it, as a sole that lands.
        """
        self._sliding = np.array([s in sites for s in SOLES], dtype=bool)

    def reset(self, measurements: Measurements) -> RobotState:
        """Anchor the loaded soles, fix the world frame and return the initial state.

        Raises:
            AssumptionError: if no sole carries more than the contact threshold
                (the observer needs the robot standing to fix the world frame).
        """
        soles = read_soles(measurements)
        if not soles.loaded(self.contact_threshold_N).any():
            raise AssumptionError(
                "the kinematic-inertial observer must be reset with the robot standing: no "
                f"sole's normal force exceeds contact_threshold_N = "
                f"{self.contact_threshold_N} N (got "
                + ", ".join(f"{s}: {f:.1f} N" for s, f in soles.forces().items())
                + ")",
                field="robot.observer",
            )
        self._sliding[:] = False
        return self._estimate(measurements, reset=True)

    def update(self, measurements: Measurements) -> RobotState:
        """Return the state estimated from this tick's measurements (reset at the first)."""
        if self._values is None:
            return self.reset(measurements)
        return self._estimate(measurements, reset=False)

    def _estimate(self, measurements: Measurements, *, reset: bool) -> RobotState:
        kin = self.model.base_frame_kinematics(
            measurements.q, measurements.qdot, STATE_FRAMES, SOLES
        )
        self._sole_motions = kin.motions
        soles = read_soles(measurements)
        threshold = self.contact_threshold_N
        imu = measurements.imu
        values = np.empty(observer_kernel.VALUES_SIZE)
        observer_kernel.kinematic_inertial(
            kin.placements,
            kin.motions,
            kin.com,
            kin.com_velocity,
            np.asarray(imu.orientation, dtype=float),
            np.asarray(imu.gyro, dtype=float),
            self._imu_in_base,
            soles.normal_forces,
            soles.cops,
            soles.loaded(threshold) & ~self._sliding,
            threshold,
            self._anchors,
            self._anchored,
            reset,
            self.origin,
            values if self._values is None else self._values,
            0.0 if reset else max(measurements.t - self._t, 0.0),
            values,
        )
        self._values, self._t = values, measurements.t
        return observer_kernel.state_from_values(
            measurements.t,
            values,
            measurements.q,
            measurements.qdot,
            soles.stance(threshold),
            soles.forces(),
        )
