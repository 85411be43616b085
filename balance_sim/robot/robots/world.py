"""The world every robot stands in: ``models/world.xml`` with a robot included.

``world.xml`` holds the simulation options, the floor and the wall (world
geoms) and a light, and no robot. :func:`scene_spec` reads it and includes
one robot's MJCF file before the world's own elements, as an ``<include>``
would, so that the robot is body 1 (mink's ``ComTask`` reads the subtree of
body 1) and every robot meets the same physics.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from importlib.resources import files
from pathlib import Path
from typing import Final

import mujoco

WORLD_XML: Final[Path] = Path(str(files("balance_sim"))) / "models" / "world.xml"


def scene_spec(robot_xml: Path) -> mujoco.MjSpec:
    """Return a fresh MjSpec of the world with the robot of ``robot_xml`` in it.

    Args:
        robot_xml: An MJCF file holding the robot alone (its body under
            ``worldbody``, its actuators, sensors and keyframes); included by
            absolute path, so its own relative paths resolve from its folder.
    """
    root = ET.parse(WORLD_XML).getroot()
    root.insert(0, ET.Element("include", file=str(Path(robot_xml).resolve())))
    return mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
