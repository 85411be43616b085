"""[robot.sensors] is validated on load: errors name the file, the field and what is allowed."""

import pytest

from balance_sim.cli import main
from balance_sim.exceptions import InputError
from balance_sim.scenario import load_scenario

MINIMAL = """
name = "t"
[[contact]]
name = "right_foot"
site = "r_sole"
half_length = 0.12
half_width = 0.065
friction = 0.5
"""


@pytest.mark.parametrize(
    ("table", "field", "allowed"),
    [
        ("[robot.sensors]\nkind = 'perfect'\n", "robot.sensors.kind", "'realistic' or 'ideal'"),
        (
            "[robot.sensors.imu]\ngyro_noise = -1.0\n",
            "robot.sensors.imu.gyro_noise",
            "greater than or equal to 0",
        ),
        (
            "[robot.sensors.imu]\norientation = 'magic'\n",
            "robot.sensors.imu.orientation",
            "'filter' or 'simulator'",
        ),
        (
            "[robot.sensors.imu]\nfilter_time = 0\n",
            "robot.sensors.imu.filter_time",
            "greater than 0",
        ),
        (
            "[robot.sensors]\nnoise_scale = -0.5\n",
            "robot.sensors.noise_scale",
            "greater than or equal to 0",
        ),
        (
            "[robot.sensors]\nnoise_scale = 'loud'\n",
            "robot.sensors.noise_scale",
            "valid number",
        ),
        (
            "[robot.sensors]\nlatency_ticks = 11\n",
            "robot.sensors.latency_ticks",
            "less than or equal to 10",
        ),
        (
            "[robot.sensors.force_torque]\nnoise = 1\n",
            "robot.sensors.force_torque.noise",
            "unknown field",
        ),
        (
            "[robot.sensors.encoders.joints]\nR_KNEE = 1e-4\n",
            "robot.sensors.encoders.joints",
            "no joint 'R_KNEE' on robot 'hrp4'; allowed: R_HIP_Y,",
        ),
    ],
)
def test_bad_sensor_fields_are_named_with_what_is_allowed(tmp_path, table, field, allowed):
    p = tmp_path / "s.toml"
    p.write_text(MINIMAL.replace("[[contact]]", table + "[[contact]]"))
    with pytest.raises(InputError) as info:
        load_scenario(p)
    msg = str(info.value)
    assert msg.startswith(f"{p}: field '{field}': ")
    assert allowed in msg


def test_the_default_is_realistic_and_a_joint_resolution_is_kept(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(
        MINIMAL.replace(
            "[[contact]]", "[robot.sensors.encoders.joints]\nR_KNEE_P = 1e-4\n[[contact]]"
        )
    )
    sensors = load_scenario(p).scenario.robot.sensors
    assert sensors.kind == "realistic" and sensors.latency == 1
    assert sensors.estimated_orientation
    ideal = load_scenario(p, {"robot.sensors.kind": "ideal"}).scenario.robot.sensors
    assert ideal.latency == 0 and not ideal.estimated_orientation
    assert sensors.encoders.step_of("R_KNEE_P") == 1e-4
    assert sensors.encoders.step_of("L_KNEE_P") == sensors.encoders.resolution


def test_a_bad_noise_scale_override_exits_2_naming_it_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "push_wall", "--set", "robot.sensors.noise_scale=-1", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert (
        "--set robot.sensors.noise_scale=-1: field 'robot.sensors.noise_scale': "
        "input should be greater than or equal to 0" in err
    )
    assert "Traceback" not in err and not out.exists()
