"""``--com-target`` on push-wall, wipe and run: controller.com_target, validated."""

from __future__ import annotations

import pytest
from doubles import command_args

from balance_sim.commands import push_wall, run, wipe
from balance_sim.commands.run import common_overrides, experiment_overrides
from balance_sim.exceptions import InputError
from balance_sim.scenario import SCENARIO_DIR, load_scenario


@pytest.mark.parametrize(("module", "name"), [(push_wall, "push_wall"), (wipe, "wipe")])
def test_the_flag_sets_the_target(module, name):
    args = command_args(module, "--com-target", "chebyshev")
    loaded = load_scenario(SCENARIO_DIR / f"{name}.toml", experiment_overrides(args))
    assert loaded.scenario.controller.com_target == "chebyshev"
    assert load_scenario(SCENARIO_DIR / f"{name}.toml").scenario.controller.com_target == (
        "centroid"
    )


def test_run_takes_it_and_a_slope_refuses_the_centroid():
    args = command_args(run, "push_wall_slope", "--com-target", "centroid")
    with pytest.raises(InputError) as info:
        load_scenario(SCENARIO_DIR / "push_wall_slope.toml", common_overrides(args))
    msg = str(info.value)
    assert "--com-target" in msg and "assumes a flat floor" in msg


def test_an_unknown_target_is_refused(capsys):
    with pytest.raises(SystemExit) as e:
        command_args(push_wall, "--com-target", "middle")
    assert e.value.code == 2
    assert "invalid choice: 'middle' (choose from 'centroid', 'chebyshev')" in (
        capsys.readouterr().err
    )
