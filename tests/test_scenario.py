import math

import pytest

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


def write(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text)
    return p


def test_minimal_scenario_gets_the_documented_defaults(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL)).scenario
    assert s.control_period == 0.005
    assert s.substeps == 5
    assert s.sim_duration == pytest.approx(s.force.total)
    assert s.contact[0].mode == "fixed"


def test_digest_changes_with_content(tmp_path):
    a = load_scenario(write(tmp_path, MINIMAL)).scenario.digest()
    b = load_scenario(write(tmp_path, MINIMAL), {"seed": 3}).scenario.digest()
    assert a != b and len(a) == 64


@pytest.mark.parametrize(
    ("extra", "field", "allowed"),
    [
        ("timestep = 0.002\n", "timestep", "0.001 or 0.0025"),
        ("colour = 1\n", "colour", "unknown field"),
        ("seed = -1\n", "seed", "greater than or equal to 0"),
        ("duration = nan\n", "duration", "finite number"),
        (
            "[robot]\nobserver = 'magic'\n",
            "robot.observer",
            "'kinematic-inertial' or 'ground-truth'",
        ),
        (
            "[robot]\nforce_sensor_filter = 'kalman'\n",
            "robot.force_sensor_filter",
            "'tick-mean' or 'none'",
        ),
        ("[scene]\nwall_friction = -0.1\n", "scene.wall_friction", "greater than or equal to 0"),
        ("[scene]\nfloor_slope_deg = 20\n", "scene.floor_slope_deg", "less than or equal to 15"),
        (
            "[scene]\nfloor_slope_deg = 10\n",
            "controller.com_target",
            "is 'centroid', the paper's CoM support area, which assumes a flat floor; "
            "scene.floor_slope_deg is 10: allowed on a slope 'chebyshev'",
        ),
    ],
)
def test_bad_fields_are_named_with_what_is_allowed(tmp_path, extra, field, allowed):
    text = (
        extra + MINIMAL
        if not extra.startswith("[")
        else MINIMAL.replace("[[contact]]", extra + "[[contact]]")
    )
    with pytest.raises(InputError) as info:
        load_scenario(write(tmp_path, text))
    msg = str(info.value)
    assert str(tmp_path / "s.toml") in msg
    assert allowed in msg
    if field != "timestep":
        assert f"field '{field}'" in msg


def test_duplicate_contact_names_are_refused(tmp_path):
    with pytest.raises(InputError, match="duplicate contact names: right_foot"):
        load_scenario(
            write(tmp_path, MINIMAL + MINIMAL.split("\n", 2)[2].replace("r_sole", "l_sole"))
        )


def test_unknown_site_lists_the_sites(tmp_path):
    with pytest.raises(InputError, match="'r_sole', 'l_sole', 'r_palm' or 'l_palm'"):
        load_scenario(write(tmp_path, MINIMAL.replace("r_sole", "r_knee")))


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(InputError, match="not valid TOML"):
        load_scenario(write(tmp_path, "name = "))


def test_overrides_are_validated(tmp_path):
    with pytest.raises(InputError, match=r"field 'force\.target'"):
        load_scenario(write(tmp_path, MINIMAL), {"force.target": math.inf})


def test_find_scenario_lists_the_shipped_scenarios_but_not_the_baselines():
    from balance_sim.scenario import find_scenario, shipped_scenarios

    names = shipped_scenarios()
    assert "push_wall" in names and "faults/push" in names
    assert "baselines" not in names and not any(n.startswith("stances/") for n in names)
    assert find_scenario("push-wall").name == "push_wall.toml"
    with pytest.raises(InputError, match="one of: co_wipe, push_wall, ") as info:
        find_scenario("baselines")
    assert "baselines" not in str(info.value).split("one of:")[1]


def test_a_slope_takes_the_chebyshev_target(tmp_path):
    text = MINIMAL.replace(
        "[[contact]]",
        "[scene]\nfloor_slope_deg = -8.0\n[controller]\ncom_target = 'chebyshev'\n[[contact]]",
    )
    s = load_scenario(write(tmp_path, text)).scenario
    assert s.scene.floor_slope_deg == -8.0
    # the baseline has no CoM support area: it may stand on a slope
    base = load_scenario(
        write(
            tmp_path,
            MINIMAL.replace(
                "[[contact]]",
                "[scene]\nfloor_slope_deg = 5\n[controller]\nkind = 'fixed-com'\n[[contact]]",
            ),
        )
    ).scenario
    assert base.controller.com_target == "centroid"
