"""The sensors' settings: the ``[robot.sensors]`` table of a scenario.

Realistic by default: white noise and a constant bias on the IMU, white noise
on the force/torque sensors, quantised encoders, one control tick between a
measurement and the command computed from it, the base orientation estimated
by the controller's attitude filter (:mod:`balance_sim.robot.attitude`) and
the force/torque sensors' link weight compensated by the controller with that
estimate (:mod:`balance_sim.robot.sensing`). ``kind = "ideal"`` gives the
simulator's exact readings instead (no noise, bias, quantisation or latency;
the simulator's orientation; the link weight compensated in the plant with
the true orientation).

Every noise is Gaussian, independent per axis and per sample, drawn from a
generator seeded with (``seed``, or the scenario's seed) so that a scenario
and its seed give one run. A bias is drawn once per run: each axis from a
normal law of the given standard deviation. ``noise_scale`` multiplies every
white noise's standard deviation (the IMU's gyro and accelerometer, the
force/torque sensors'); the biases, the encoders' quantisation (their only
error: they have no white noise) and the latency are left as they are, so
that one number sweeps the sensors' noise level from exact readings plus
bias (0) through the defaults (1) to a worse sensor set.

The values are our choices for an HRP-4-class robot (no public datasheet of
its IMU, force sensors or encoders was found); the reason stands by each.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]

#: Encoder resolution, rad: a 1000-line motor encoder read in quadrature
#: (4000 counts per motor turn) behind a 100:1 harmonic drive, the usual
#: arrangement of a position-controlled humanoid's joint. Our choice.
DEFAULT_ENCODER_RESOLUTION = 2.0 * math.pi / (4000 * 100)


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ImuSensing(_Table):
    """The waist IMU (``[robot.sensors.imu]``).

    Attributes:
        orientation: "filter": the controller's attitude filter estimates the
            orientation from the gyro and the accelerometer; "simulator": the
            simulator's exact orientation (an idealisation, asked explicitly).
        tilt_reference: What corrects the gyro's integral: "accelerometer",
            its gravity direction (the IMU's kinematic acceleration taken
            out); "stance", the floor's up seen from the soles while one
            stands flat (loaded, not on an edge the body pivots about:
            :mod:`balance_sim.robot.sensing`), the accelerometer otherwise.
            "stance" by default: with
            "accelerometer" its bias (0.0084 m/s^2 along x with seed 0) puts
            the estimate 0.05 deg off the feet's level, the IK's feet tasks
            (holding the estimated soles flat) tilt the waist by about ten
            times that, and push_wall's palm leaves the wall at 4.46 s and
            holds 54.4 N for 60 (rmse 6.1 N); with "stance" it holds 59.6 N
            (rmse 1.7 N). ``balance-sim run push_wall --set
            robot.sensors.imu.tilt_reference=accelerometer`` reproduces it.
        gyro_noise: Standard deviation of the gyro's white noise per sample,
            rad/s. 0.005: a MEMS gyro's 0.03 deg/s/sqrt(Hz) over the 100 Hz
            band of a 200 Hz reading. Our choice.
        gyro_bias: Standard deviation of the gyro's constant bias, rad/s.
            0.002 (0.1 deg/s): what remains of a MEMS gyro's bias after the
            start-up calibration. Our choice.
        accel_noise: Standard deviation of the accelerometer's white noise,
            m/s^2. 0.02 (2 mg). Our choice.
        accel_bias: Standard deviation of its constant bias, m/s^2. 0.02
            (2 mg): a tilt error of bias / g = 0.12 deg. Our choice.
        bias_time: Time constant, s, of the gyro's bias learnt against the
            stance soles' rate while both soles are loaded. 0.1: the gyro's
            noise averaged over 20 ticks (0.001 rad/s left), and a bias that
            appears (fault_imu_bias: 0.05 rad/s) learnt before the IK acts on
            the estimate it would tilt: integrated unlearnt, it tilted the
            estimate, the IK turned the body to follow, and the gyro check
            never saw the gap persist (tests/control/test_fault_handling.py).
        filter_time: The attitude filter's crossover time constant, s: the
            accelerometer corrects the gyro's integration at the rate
            1 / filter_time. 1 s: a gyro bias b gives a steady tilt error
            b * filter_time (0.002 rad), and the body's accelerations
            (a fraction of a m/s^2 over a fraction of a second) are averaged
            out. Our choice.
    """

    orientation: Literal["filter", "simulator"] = "filter"
    tilt_reference: Literal["accelerometer", "stance"] = "stance"
    gyro_noise: NonNegative = 0.005
    gyro_bias: NonNegative = 0.002
    accel_noise: NonNegative = 0.02
    accel_bias: NonNegative = 0.02
    filter_time: Positive = 1.0
    bias_time: Positive = 0.1


class ForceTorqueSensing(_Table):
    """The six-axis force/torque sensors (``[robot.sensors.force_torque]``).

    Attributes:
        foot_force_noise: Standard deviation of a foot sensor's force noise
            per axis and per reading, N. 0.5: about 0.1 % of a foot's share
            of the robot's weight (190 N standing). Our choice.
        foot_torque_noise: The same for its torque, N m. 0.05: the force
            noise over a 0.1 m lever (a sole's half length). Our choice.
        hand_force_noise: A wrist sensor's force noise, N. 0.2: a smaller
            sensor, about 0.3 % of the 60 N push. Our choice.
        hand_torque_noise: Its torque noise, N m. 0.01: the force noise over
            a 0.05 m lever (the palm's half size). Our choice.
    """

    foot_force_noise: NonNegative = 0.5
    foot_torque_noise: NonNegative = 0.05
    hand_force_noise: NonNegative = 0.2
    hand_torque_noise: NonNegative = 0.01


class EncoderSensing(_Table):
    """The joint encoders (``[robot.sensors.encoders]``).

    Attributes:
        resolution: Every joint's angle step, rad (see
            :data:`DEFAULT_ENCODER_RESOLUTION`); 0: not quantised.
        joints: A joint's own step, rad, by the robot's joint name, where it
            differs (e.g. a joint with another reduction).
    """

    resolution: NonNegative = DEFAULT_ENCODER_RESOLUTION
    joints: dict[str, NonNegative] = Field(default_factory=dict)

    def step_of(self, joint: str) -> float:
        """Return a joint's resolution, rad."""
        return self.joints.get(joint, self.resolution)


class SensorsConfig(_Table):
    """How the robot's sensors read (``[robot.sensors]``).

    Attributes:
        kind: "realistic" (the tables below; the default, as on the robot)
            or "ideal" (the simulator's exact readings; the tables are then
            not used): a scenario that needs the simulator's truth says so.
        seed: Seed of the sensors' draws; the scenario's seed when absent.
        noise_scale: Factor, >= 0, on every white noise's standard deviation
            (:attr:`ImuSensing.gyro_noise`, ``accel_noise`` and the
            :class:`ForceTorqueSensing` values); biases and quantisation
            unchanged. 1: the tables' values as written; 0: no white noise.
        latency_ticks: Control ticks between a measurement and the command
            computed from it reaching the servos (1: the command of tick k
            is applied at tick k + 1, as on a robot whose controller reads,
            computes and sends once per tick).
        imu: See :class:`ImuSensing`.
        force_torque: See :class:`ForceTorqueSensing`.
        encoders: See :class:`EncoderSensing`.
    """

    kind: Literal["realistic", "ideal"] = "realistic"
    seed: Annotated[int, Field(ge=0)] | None = None
    noise_scale: NonNegative = 1.0
    latency_ticks: Annotated[int, Field(ge=0, le=10)] = 1
    imu: ImuSensing = ImuSensing()
    force_torque: ForceTorqueSensing = ForceTorqueSensing()
    encoders: EncoderSensing = EncoderSensing()

    @property
    def ideal(self) -> bool:
        """Whether the readings are the simulator's exact values."""
        return self.kind == "ideal"

    @property
    def latency(self) -> int:
        """Control ticks of latency in force (0 when ideal)."""
        return 0 if self.ideal else self.latency_ticks

    @property
    def estimated_orientation(self) -> bool:
        """Whether the controller estimates the orientation (else the simulator's)."""
        return not self.ideal and self.imu.orientation == "filter"

    def summary(self) -> dict[str, object]:
        """Return the sensing in force, for metrics.json (``sensing``)."""
        if self.ideal:
            return {"kind": "ideal", "latency_ticks": 0, "orientation": "simulator"}
        return {
            "kind": "realistic",
            "seed": self.seed,
            "noise_scale": self.noise_scale,
            "latency_ticks": self.latency_ticks,
            "orientation": self.imu.orientation,
            "imu": self.imu.model_dump(),
            "force_torque": self.force_torque.model_dump(),
            "encoders": self.encoders.model_dump(),
            "gravity_compensation": "controller",
        }


#: The simulator's exact readings: what a bare :class:`~balance_sim.sim.plant.Plant`
#: gives and a bare controller specification expects.
IDEAL_SENSING = SensorsConfig(kind="ideal")
