"""The sliding direction figure: 0 deg when the QP's friction opposes the motion, 180 along it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from balance_sim.metrics.sliding_direction import (
    direction_error_p95_deg,
    direction_errors_deg,
    wrong_way_fraction,
)

DT = 0.005
NORMAL = np.array([-1.0, 0.0, 0.0])  # a wall ahead, its normal into the robot


def _stroke(lag_s: float = 0.0, speed: float = 0.1):
    """A palm moving +y then -y; the QP's friction -mu N along the velocity ``lag_s`` later."""
    t = np.arange(0.0, 6.0, DT)
    y = 0.15 * (1 - np.cos(np.pi * t / 3.0)) * speed / 0.1  # out at +y, back at 3 s
    palm = np.column_stack([np.full_like(t, 0.5), y, np.full_like(t, 1.1)])
    vy = np.gradient(np.interp(t + lag_s, t, y), t)
    friction = np.column_stack([30.0 * np.ones_like(t), -9.0 * np.sign(vy), np.zeros_like(t)])
    return t, friction, palm


def test_friction_against_the_motion_gives_zero_and_along_it_180():
    t, friction, palm = _stroke()
    e = direction_errors_deg(t, friction, palm, NORMAL, np.ones_like(t))
    counted = np.isfinite(e)
    assert np.count_nonzero(counted) > 0.8 * len(t)
    assert np.nanmax(e) == pytest.approx(0.0, abs=1e-6)
    e_wrong = direction_errors_deg(t, -friction * [0, 1, 1], palm, NORMAL, np.ones_like(t))
    assert np.nanmin(e_wrong) == pytest.approx(180.0, abs=1e-6)
    assert wrong_way_fraction(e_wrong) == 1.0


@pytest.mark.parametrize(("lead_s", "p95"), [(0.1, 0.0), (0.6, 180.0)])
def test_a_preview_that_flips_the_friction_early_shows_in_the_p95(lead_s, p95):
    """The QP's direction ``lead_s`` ahead: wrong from the flip to the palm's reversal."""
    t, friction, palm = _stroke(lag_s=lead_s)
    e = direction_errors_deg(t, friction, palm, NORMAL, np.ones_like(t))
    wrong = wrong_way_fraction(e)
    # wrong for at most lead_s before the reversal (less: the slow ticks there do not count)
    assert 0.0 < wrong < 2.0 * lead_s / 6.0
    assert direction_error_p95_deg(e) == pytest.approx(p95, abs=1e-6)


def test_ticks_not_sliding_or_at_rest_do_not_count():
    t, friction, palm = _stroke()
    e = direction_errors_deg(t, friction, palm, NORMAL, np.zeros_like(t))
    assert not np.any(np.isfinite(e))
    assert math.isnan(direction_error_p95_deg(e))
    still = np.repeat(palm[:1], len(t), axis=0)
    assert not np.any(
        np.isfinite(direction_errors_deg(t, friction, still, NORMAL, np.ones_like(t)))
    )
