"""The ``[controller]`` table: validated when the scenario file is loaded."""

import pytest

from balance_sim.control.config import task_gain
from balance_sim.exceptions import InputError
from balance_sim.scenario import load_scenario

FEET = """
name = "t"
[[contact]]
name = "right_foot"
site = "r_sole"
half_length = 0.12
half_width = 0.069
friction = 0.5
"""


def _load(tmp_path, table):
    p = tmp_path / "s.toml"
    p.write_text(FEET + table)
    return load_scenario(p), p


def test_an_absent_table_gets_the_authors_values(tmp_path):
    c = _load(tmp_path, "")[0].scenario.controller
    assert c.kind == "centroidal-qp"
    assert c.hand.admittance_push == 0.003 and c.hand.admittance_wipe == 0.002
    assert c.foot_force.admittance == 1e-4


def test_a_table_is_read_field_by_field(tmp_path):
    c = _load(tmp_path, "[controller]\nkind = 'fixed-com'\n[controller.hand]\npreload = 7.5\n")
    config = c[0].scenario.controller
    assert config.kind == "fixed-com" and config.hand.preload == 7.5
    assert config.hand.preload_time == 0.5  # the fields left out keep their defaults


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            "[controller.foot_force]\nadmittance = 1e-3\n",
            r"field 'controller.foot_force.admittance': .*0.0005",
        ),
        (
            "[controller]\nkind = 'pid'\n",
            r"field 'controller.kind': .*'centroidal-qp' or 'fixed-com'",
        ),
        ("[controller.hand]\nstifness = 3.0\n", r"field 'controller.hand.stifness': unknown field"),
        (
            "[controller.com]\nstiffness = nan\n",
            r"'controller.com.stiffness': must be a finite number",
        ),
        ("[controller.hand]\nadmittance_push = -1.0\n", r"'controller.hand.admittance_push'"),
    ],
)
def test_errors_name_the_file_and_the_field_on_load(tmp_path, table, message):
    with pytest.raises(InputError, match=message) as e:
        _load(tmp_path, table)
    assert str(e.value).startswith(str(tmp_path / "s.toml"))


def test_overrides_of_the_table_are_validated_too(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(FEET)
    with pytest.raises(InputError, match=r"field 'controller.ik.max_deflection'"):
        load_scenario(p, {"controller.ik.max_deflection": 0.0})


def test_task_gain_is_the_stiffness_times_the_period_capped_at_one():
    assert task_gain(2.0, 0.005) == pytest.approx(0.01)
    assert task_gain(500.0, 0.005) == 1.0
