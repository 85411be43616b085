"""Names of the HRP-4-class robot in models/hrp4_mjcf.

These are the contract between the MJCF model, the plant, the pinocchio model
and the controller. The joint names are the HRP-4 community names (mc_rtc's
robot module, pymanoid). The order below is the order of the joints in
``qpos[7:]`` and of the actuators in ``ctrl``.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Final

_LEG: Final = ("HIP_Y", "HIP_R", "HIP_P", "KNEE_P", "ANKLE_P", "ANKLE_R")
_ARM: Final = (
    "SHOULDER_P",
    "SHOULDER_R",
    "SHOULDER_Y",
    "ELBOW_P",
    "WRIST_Y",
    "WRIST_P",
    "WRIST_R",
)

RIGHT_LEG: Final[tuple[str, ...]] = tuple(f"R_{j}" for j in _LEG)
LEFT_LEG: Final[tuple[str, ...]] = tuple(f"L_{j}" for j in _LEG)
WAIST: Final[tuple[str, ...]] = ("CHEST_P", "CHEST_Y")
NECK: Final[tuple[str, ...]] = ("NECK_Y", "NECK_P")
RIGHT_ARM: Final[tuple[str, ...]] = tuple(f"R_{j}" for j in _ARM)
LEFT_ARM: Final[tuple[str, ...]] = tuple(f"L_{j}" for j in _ARM)

#: The 30 actuated joints, in qpos/ctrl order.
JOINTS: Final[tuple[str, ...]] = RIGHT_LEG + LEFT_LEG + WAIST + NECK + RIGHT_ARM + LEFT_ARM

#: Floating base body (the waist) and the free joint that carries it.
BASE_BODY: Final = "body"
TORSO_BODY: Final = "torso"

#: Contact frames: sites at the sole centres (on the sole's bottom face) and on
#: the palm pads' faces. Each site frame is the paper's contact frame: z is the
#: contact normal into the robot (sole: up; palm: along the hand towards the
#: wrist) and x the pad's length direction (sole: forward). See
#: models/hrp4_mjcf/README.md.
R_SOLE: Final = "r_sole"
L_SOLE: Final = "l_sole"
R_PALM: Final = "r_palm"
L_PALM: Final = "l_palm"

#: Force/torque sensors (MuJoCo sensor name prefixes: NAME_force, NAME_torque).
RIGHT_FOOT_SENSOR: Final = "RightFootForceSensor"
LEFT_FOOT_SENSOR: Final = "LeftFootForceSensor"
RIGHT_HAND_SENSOR: Final = "RightHandForceSensor"
LEFT_HAND_SENSOR: Final = "LeftHandForceSensor"
FORCE_SENSORS: Final[tuple[str, ...]] = (
    RIGHT_FOOT_SENSOR,
    LEFT_FOOT_SENSOR,
    RIGHT_HAND_SENSOR,
    LEFT_HAND_SENSOR,
)

#: IMU on the waist: site and MuJoCo sensor names.
IMU_SITE: Final = "imu"
IMU_GYRO: Final = "imu_gyro"
IMU_ACCEL: Final = "imu_accel"
IMU_QUAT: Final = "imu_quat"

#: Keyframe of the half-sitting posture, standing on the floor.
HALF_SITTING_KEY: Final = "half_sitting"

MODEL_DIR: Final[Path] = Path(str(files("balance_sim"))) / "models" / "hrp4_mjcf"
ROBOT_XML: Final[Path] = MODEL_DIR / "hrp4.xml"
SCENE_XML: Final[Path] = MODEL_DIR / "scene.xml"
