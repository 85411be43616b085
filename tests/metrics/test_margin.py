"""The margin figures against a synthetic series of known margins, and the signed margin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.balance.polygon import signed_margin
from balance_sim.metrics.margin import margin_figures

SQUARE = np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]])


def test_signed_margin_of_a_square():
    assert signed_margin(SQUARE, (0.0, 0.0)) == pytest.approx(0.1, abs=1e-15)
    assert signed_margin(SQUARE, (0.07, 0.02)) == pytest.approx(0.03, abs=1e-15)
    assert signed_margin(SQUARE, (0.13, 0.0)) == pytest.approx(-0.03, abs=1e-15)
    assert signed_margin(SQUARE, (0.13, 0.14)) == pytest.approx(-0.05, abs=1e-15)
    assert math.isnan(signed_margin(np.zeros((0, 2)), (0.0, 0.0)))


def test_the_smallest_margin_of_a_com_crossing_the_edge():
    # the CoM walks from the centre to 2 cm beyond the right edge and back
    t = np.linspace(0.0, 2.0, 201)
    x = 0.12 * np.sin(math.pi * t / 2.0)
    margins = [signed_margin(SQUARE, (xi, 0.0)) for xi in x]
    fig = margin_figures(t, margins)
    assert fig.csa_margin_min_m == pytest.approx(-0.02, abs=1e-12)
    assert fig.csa_margin_min_t_s == pytest.approx(1.0, abs=1e-12)
    assert fig.csa_margin_empty_ticks == 0


def test_ticks_without_a_region_are_counted_not_minimised():
    fig = margin_figures([0.0, 0.1, 0.2, 0.3], [0.05, -math.inf, 0.04, math.nan])
    assert fig.csa_margin_min_m == 0.04
    assert fig.csa_margin_min_t_s == 0.2
    assert fig.csa_margin_empty_ticks == 1  # -inf: empty; NaN: not sampled
    none = margin_figures([0.0, 0.1], [-math.inf, math.nan])
    assert math.isnan(none.csa_margin_min_m) and none.csa_margin_empty_ticks == 1
