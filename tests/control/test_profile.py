"""control.profile: the start-up catch-up's planned lag (analytic checks; the loop test is in
tests/control/test_hybrid_realistic.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay.control.profile import catch_up, plan_catch_up


@pytest.mark.parametrize("E,Ed,a,d", [(0.06, 0.25, 1.4, 0.066), (0.1, 0.0, 1.4, 0.02), (1e-3, -0.01, 3.0, 0.5)])
def test_the_lag_goes_from_its_start_to_zero_with_the_planned_accelerations(E, Ed, a, d):
    up = plan_catch_up(E, Ed, a, d)
    assert up > 0.0 and up ** 2 * (0.5 / a + 0.5 / d) == pytest.approx(E + Ed * Ed / (2 * a), rel=1e-12)
    t1, t2 = (Ed + up) / a, (Ed + up) / a + up / d
    e0, ed0, edd0, on = catch_up(0.0, E, Ed, up, a, d)
    assert (e0, ed0, edd0, on) == (E, Ed, -a, True)
    # e is the integral of e', e' of e'': check by quadrature over a fine grid
    tau = np.linspace(0.0, t2 * (1 - 1e-12), 200001)
    rows = np.array([catch_up(x, E, Ed, up, a, d)[:3] for x in tau])
    de = np.cumsum((rows[1:, 1] + rows[:-1, 1]) / 2 * np.diff(tau))
    assert np.allclose(rows[1:, 0] - E, de, atol=1e-9 + 1e-6 * abs(E))
    assert set(np.unique(rows[:, 2])) == {-a, d}
    e_end = catch_up(t2 * (1 - 1e-12), E, Ed, up, a, d)
    assert abs(e_end[0]) < 1e-9 and abs(e_end[1]) < 1e-9  # it ends on the reference, at its speed
    assert catch_up(t2 * (1 + 1e-9), E, Ed, up, a, d) == (0.0, 0.0, 0.0, False)
    # the speed is continuous at the switch to the deceleration
    before, after = catch_up(t1 * (1 - 1e-12), E, Ed, up, a, d), catch_up(t1 * (1 + 1e-12), E, Ed, up, a, d)
    assert before[1] == pytest.approx(-up, abs=1e-9) and after[1] == pytest.approx(-up, abs=1e-9)


def test_no_catch_up_when_the_load_is_not_behind():
    assert plan_catch_up(-0.01, 0.0, 1.4, 0.066) == 0.0  # ahead, at the same speed
    assert plan_catch_up(0.0, -0.3, 1.4, 0.066) == 0.0  # level, and faster
    assert plan_catch_up(0.01, 0.1, 0.0, 0.066) == 0.0  # no acceleration planned


def test_the_design_plans_it_only_for_a_sine_that_starts_from_rest():
    from gearplay.control.hybrid_design import design_hybrid
    from gearplay.control.hybrid_plans import STARTUP_LINEAR_TOL
    from gearplay.scenario.load import load_scenario

    V, x0, a, d, t_max = design_hybrid(load_scenario("realistic-test1")).startup
    assert V == pytest.approx(2.0 * 2 * math.pi / 50) and x0 == 0.0 and a > 0
    assert d == pytest.approx(0.5 * (0.02 + 0.007 * V) / 0.165)  # half the nominal load's own deceleration
    assert 2.0 * (2 * math.pi / 50 * t_max) ** 3 / 6 == pytest.approx(STARTUP_LINEAR_TOL)
    assert design_hybrid(load_scenario("realistic-test2")).startup == (0.0,) * 5  # steps start at rest
    off = load_scenario("realistic-test1", {"controller.design.startup_share": 0.0})
    assert design_hybrid(off).startup == (0.0,) * 5
    moving = load_scenario("realistic-test1", {"simulation.initial_state": [0.0, 1.0, 0.0, 0.25]})
    assert design_hybrid(moving).startup == (0.0,) * 5
