import pytest

from balance_sim.control.config import ControllerConfig, controller_config, task_gain
from balance_sim.exceptions import InputError


def test_defaults_are_the_authors_values():
    c = controller_config({}, "s.toml")
    assert c == ControllerConfig()
    assert c.hand.admittance_push == 0.003 and c.hand.admittance_wipe == 0.002
    assert c.foot_force.admittance == 1e-4


def test_errors_name_the_file_and_the_field():
    with pytest.raises(InputError) as e:
        controller_config({"foot_force": {"admittance": 1e-3}}, "scenarios/x.toml")
    msg = str(e.value)
    assert msg.startswith("scenarios/x.toml: field 'controller.foot_force.admittance'")
    assert "0.0005" in msg
    kinds = r"field 'controller.kind': .*'centroidal-qp' or 'fixed-com'"
    with pytest.raises(InputError, match=kinds):
        controller_config({"kind": "pid"}, "x.toml")
    with pytest.raises(InputError, match=r"field 'controller.hand.stifness': unknown field"):
        controller_config({"hand": {"stifness": 3.0}}, "x.toml")
    with pytest.raises(InputError, match=r"'controller.com.stiffness': must be a finite number"):
        controller_config({"com": {"stiffness": float("nan")}}, "x.toml")


def test_task_gain():
    assert task_gain(2.0, 0.005) == pytest.approx(0.01)
    assert task_gain(500.0, 0.005) == 1.0
