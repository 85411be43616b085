"""The HRP-4-class humanoid of ``balance_sim/models/hrp4_mjcf`` (our own model).

Built from the public figures in shared/model/HRP4-FACTS.md; see the model's
README for each number's source. The names are the HRP-4 community names
(mc_rtc's robot module, pymanoid).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
from typing import Final

import mujoco

from balance_sim.robot.description import CONTACT_SITES, ImuNames, RobotDescription

MODEL_DIR: Final[Path] = Path(str(files("balance_sim"))) / "models" / "hrp4_mjcf"
ROBOT_XML: Final[Path] = MODEL_DIR / "hrp4.xml"
SCENE_XML: Final[Path] = MODEL_DIR / "scene.xml"

_LEG: Final = ("HIP_Y", "HIP_R", "HIP_P", "KNEE_P", "ANKLE_P", "ANKLE_R")
_ARM: Final = ("SHOULDER_P", "SHOULDER_R", "SHOULDER_Y", "ELBOW_P", "WRIST_Y", "WRIST_P", "WRIST_R")
RIGHT_ARM: Final = tuple(f"R_{j}" for j in _ARM)
LEFT_ARM: Final = tuple(f"L_{j}" for j in _ARM)
JOINTS: Final = (
    tuple(f"R_{j}" for j in _LEG)
    + tuple(f"L_{j}" for j in _LEG)
    + ("CHEST_P", "CHEST_Y", "NECK_Y", "NECK_P")
    + RIGHT_ARM
    + LEFT_ARM
)


def _scene_spec() -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(SCENE_XML))


def _robot_mjcf() -> Path:
    return ROBOT_XML


HRP4: Final = RobotDescription(
    name="hrp4",
    joints=JOINTS,
    base_body="body",
    torso_body="torso",
    sites={s: s for s in CONTACT_SITES},
    force_sensors={
        "r_sole": "RightFootForceSensor",
        "l_sole": "LeftFootForceSensor",
        "r_palm": "RightHandForceSensor",
        "l_palm": "LeftHandForceSensor",
    },
    arms={"r_palm": RIGHT_ARM, "l_palm": LEFT_ARM},
    imu=ImuNames(site="imu", gyro="imu_gyro", accel="imu_accel", quat="imu_quat"),
    standing_key="half_sitting",
    scene_spec=_scene_spec,
    robot_mjcf=_robot_mjcf,
    credit="balance-sim's own HRP-4-class model (see models/hrp4_mjcf/README.md).",
)
