"""Initial configurations with the feet apart (``stance.feet_width``) or on a slope.

The half-sitting keyframe puts the soles' centres 0.157 m apart. For a wider
stance (the paper's second CoM-support-area figure, feet about 0.45 m apart)
the robot starts in half-sitting with its hips rolled out: a differential IK
(mink, the same library as the controller) moves both soles sideways, keeping
them flat at the keyframe's floor height and heading, keeps the waist upright
and centred between them (its height free: it drops as the legs spread), and
stays as close as it can to half-sitting otherwise. The result is a full
MuJoCo qpos for ``Plant.reset`` and the controller's posture target.

On a floor of slope a (``scene.floor_slope_deg``, the plane z = x tan a
through the origin) the same IK turns each sole by -a about the world y axis
about its own centre and lifts that centre by x tan a, onto the plane: the ankles pitch by
the slope and the waist stays upright above the same point, so that the CoM's
vertical stays over the soles (a static equilibrium when the feet's friction
is at least tan a).
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

from balance_sim.exceptions import InputError
from balance_sim.robot import mjcf
from balance_sim.robot.description import SOLES, RobotDescription

#: Residual of the soles' placement that counts as converged, m.
STANCE_TOL = 1e-6


def stance_qpos(
    model: mujoco.MjModel,
    robot: RobotDescription,
    feet_width: float | None,
    floor_slope_deg: float = 0.0,
    iterations: int = 400,
) -> NDArray[np.float64]:
    """Return the standing posture with the soles ``feet_width`` apart (y), flat on the floor.

    Args:
        model: The robot's MjModel (the robot alone, or the scene).
        robot: The robot's description.
        feet_width: Distance between the soles' centres, m; None: the keyframe's.
        floor_slope_deg: The floor's slope about y, deg (rising towards +x).
        iterations: IK iterations (each removes most of the remaining error).

    Raises:
        InputError: the IK cannot place the soles within 1 micrometre (out of
            the legs' reach, field ``stance.feet_width``, or of the ankles',
            field ``scene.floor_slope_deg``).
    """
    q0 = mjcf.standing_qpos(model, robot)
    conf = mink.Configuration(model, q0)
    d = conf.data
    sole_tasks = {}
    a = np.radians(floor_slope_deg)
    tan_a = float(np.tan(a))
    tilt = np.array([[np.cos(a), 0.0, -np.sin(a)], [0.0, 1.0, 0.0], [np.sin(a), 0.0, np.cos(a)]])
    for logical, side in zip(SOLES, (-1.0, 1.0), strict=True):  # right, left
        site = robot.site(logical)
        sid = mjcf.site_id(model, site)
        p = np.array(d.site_xpos[sid])
        if feet_width is not None:
            p[1] = side * 0.5 * feet_width
        rot = np.array(d.site_xmat[sid]).reshape(3, 3)
        if floor_slope_deg != 0.0:  # on the plane, as far below it as the keyframe's sole
            p[2] += p[0] * tan_a
            rot = tilt @ rot
        task = mink.FrameTask(site, "site", position_cost=1e3, orientation_cost=1e3)
        task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(rot), p))
        sole_tasks[site] = task
    base = robot.base_body
    bid = mjcf.body_id(model, base)
    waist = mink.FrameTask(base, "body", position_cost=[10.0, 10.0, 0.0], orientation_cost=100.0)
    waist.set_target(
        mink.SE3.from_rotation_and_translation(
            mink.SO3.from_matrix(np.array(d.xmat[bid]).reshape(3, 3)), np.array(d.xpos[bid])
        )
    )
    posture = mink.PostureTask(model, cost=1e-2)
    posture.set_target(q0)
    tasks = [*sole_tasks.values(), waist, posture]
    limits = [mink.ConfigurationLimit(model)]
    dt = 0.05
    for _ in range(iterations):
        v = mink.solve_ik(conf, tasks, dt, "daqp", damping=1e-6, limits=limits)
        conf.integrate_inplace(v, dt)
    err = max(float(np.linalg.norm(t.compute_error(conf))) for t in sole_tasks.values())
    if not err < STANCE_TOL and feet_width is None:
        raise InputError(
            f"cannot place the soles flat on a {floor_slope_deg:g} deg slope (residual "
            f"{err:.2g}): beyond the ankles' reach; allowed: a smaller slope",
            field="scene.floor_slope_deg",
        )
    if not err < STANCE_TOL:
        raise InputError(
            f"cannot place the soles {feet_width} m apart (residual {err:.2g}); "
            "allowed: a width the legs reach, e.g. 0.14 to 0.5 m",
            field="stance.feet_width",
        )
    return np.array(conf.q)
