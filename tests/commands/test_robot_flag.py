"""``--robot`` on the experiment commands: the robot's shipped version of the experiment."""

from __future__ import annotations

import pytest
from doubles import command_args

from balance_sim.commands import push_wall, wipe
from balance_sim.commands.run import experiment_overrides, experiment_scenario
from balance_sim.scenario import SCENARIO_DIR, load_scenario


@pytest.mark.parametrize(("module", "default"), [(push_wall, "push_wall"), (wipe, "wipe")])
def test_the_robot_picks_its_version_of_the_default_scenario(module, default):
    args = command_args(module, "--robot", "g1")
    path = experiment_scenario(args, default)
    assert path == SCENARIO_DIR / f"{default}_g1.toml"
    loaded = load_scenario(path, experiment_overrides(args))
    assert loaded.scenario.robot.model == "g1"
    assert loaded.scenario.scene.palm_height == 0.95


def test_without_the_flag_the_scenario_is_the_default():
    args = command_args(push_wall)
    assert experiment_scenario(args, "push_wall") == SCENARIO_DIR / "push_wall.toml"
    assert "robot.model" not in experiment_overrides(args)


def test_an_unknown_robot_is_refused(capsys):
    with pytest.raises(SystemExit) as e:
        command_args(push_wall, "--robot", "atlas")
    assert e.value.code == 2
    assert "invalid choice: 'atlas' (choose from 'hrp4', 'g1')" in capsys.readouterr().err
