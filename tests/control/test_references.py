import pytest

from balance_sim.control.references import ForceReference, Phase
from balance_sim.scenario import ForceProfile


def test_trapezoid_and_phases():
    profile = ForceProfile(target=60.0, approach=4, ramp_up=3, hold=5, ramp_down=3, rest=2)
    ref = ForceReference(profile)
    assert ref.force(0.0) == 0.0 and ref.phase(3.99) is Phase.APPROACH
    assert ref.force(5.5) == pytest.approx(30.0) and ref.phase(5.5) is Phase.RAMP_UP
    assert ref.force(7.0) == pytest.approx(60.0) and ref.phase(9.0) is Phase.HOLD
    assert ref.force(13.5) == pytest.approx(30.0) and ref.phase(13.5) is Phase.RAMP_DOWN
    assert ref.force(15.0) == 0.0 and ref.phase(16.9) is Phase.REST
    assert (ref.t_ramp, ref.t_hold, ref.t_down, ref.t_rest) == (4.0, 7.0, 12.0, 15.0)


def test_phase_starts_are_the_sums_in_order():
    # awkward durations: the cached starts must be the left-to-right sums, bit for bit
    profile = ForceProfile(target=7.3, approach=0.1, ramp_up=0.2, hold=0.3, ramp_down=0.7, rest=1)
    ref = ForceReference(profile)
    t_hold = 0.1 + 0.2
    assert ref.t_hold == t_hold and ref.t_down == t_hold + 0.3
    assert ref.t_rest == t_hold + 0.3 + 0.7
    assert ref.force(0.25) == 7.3 * (0.25 - 0.1) / 0.2
