import pytest

from balance_sim.control.references import ForceReference
from balance_sim.control.spec import ForceProfile


def test_the_trapezoid_after_the_approach():
    profile = ForceProfile(target=60.0, approach=4, ramp_up=3, hold=5, ramp_down=3, rest=2)
    ref = ForceReference(profile)
    assert ref.starts == (4.0, 7.0, 12.0, 15.0) and ref.t_rest == 15.0
    assert ref.force(0.0) == 0.0 and ref.force(3.99) == 0.0
    assert ref.force(5.5) == pytest.approx(30.0)  # half way up the ramp
    assert ref.force(7.0) == 60.0 and ref.force(11.99) == 60.0
    assert ref.force(13.5) == pytest.approx(30.0)  # half way down
    assert ref.force(15.0) == 0.0 and ref.force(16.9) == 0.0


def test_the_force_is_continuous_at_every_phase_boundary():
    profile = ForceProfile(target=7.3, approach=0.1, ramp_up=0.2, hold=0.3, ramp_down=0.7, rest=1)
    ref = ForceReference(profile)
    for t in ref.starts:
        assert ref.force(t - 1e-9) == pytest.approx(ref.force(t), abs=1e-6)
