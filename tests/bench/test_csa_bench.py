"""The CSA benchmark's fresh and moved stances (no times asserted)."""

import numpy as np

from balance_sim.balance.support_area import support_area
from balance_sim.bench.csa import FRESH_SHIFT, fresh_stances, stances


def test_fresh_stances_are_new_objects_with_the_same_values():
    contacts, mass, gravity = stances()["push_wall"]
    nxt = fresh_stances(contacts, 3, seed=0, shift=0.0)
    a, b = nxt(), nxt()
    for x, y, c in zip(a, b, contacts, strict=True):
        assert x is not y and x is not c
        np.testing.assert_array_equal(x.position, c.position)
        np.testing.assert_array_equal(x.rotation, c.rotation)
    ref = support_area(contacts, mass, gravity, method="exact")
    np.testing.assert_array_equal(
        support_area(a, mass, gravity, method="exact").vertices, ref.vertices
    )


def test_moved_stances_stay_within_the_shift_and_on_their_planes():
    contacts, mass, gravity = stances()["feet"]
    nxt = fresh_stances(contacts, 20, seed=1, shift=FRESH_SHIFT)
    moves = []
    for _ in range(20):
        for x, c in zip(nxt(), contacts, strict=True):
            d = x.position - c.position
            assert d[2] == 0.0  # flat feet stay on one floor: the closed form still applies
            moves.append(np.abs(d[:2]).max())
    assert 0.0 < max(moves) <= FRESH_SHIFT
    area = support_area(nxt(), mass, gravity, method="exact")
    assert "closed form" in " ".join(area.notes)
