"""``simulate(scenario, torque_input=...)``: a torque per control sample added to the command."""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearplay
from gearplay.sim.run import n_control_samples


def _open_loop(**over):
    base = {"simulation.duration": 0.5, "controller.kind": "none", "disturbance.kind": "none",
            "controller.sample_rate": 1000.0, "simulation.output_rate": 1000.0, "plant.backlash": 0.0}
    base.update(over)
    return gearplay.load_scenario("physical-test1", base)


def test_constant_input_in_contact_is_the_first_order_response():
    """beta = 0: one rigid body, J omega' = u - B omega, omega(t) = u/B (1 - exp(-B t / J))."""
    sc = _open_loop()
    u0 = 0.02
    res = gearplay.simulate(sc, torque_input=np.full(n_control_samples(sc), u0))
    p = sc.plant
    w = u0 / p.B * -np.expm1(-p.B * res.t / p.J)
    th = u0 / p.B * (res.t - p.J / p.B * -np.expm1(-p.B * res.t / p.J))
    np.testing.assert_allclose(res.omega_m, w, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(res.theta_m, th, rtol=1e-9, atol=1e-13)
    np.testing.assert_allclose(res.torque[1:], u0)


def test_input_is_held_per_sample_and_limited():
    """A square input through the torque limit: the applied torque is the clipped input, sample by sample."""
    sc = _open_loop(**{"controller.torque_limit": 0.03})
    n = n_control_samples(sc)
    k = np.arange(n)
    u = np.where((k // 50) % 2 == 0, 0.05, -0.01)
    res = gearplay.simulate(sc, torque_input=u)
    # the output row at t_k (k >= 1) reports the torque held over the sample that ends there
    rows = np.rint(res.t[1:] * 1000.0).astype(int)
    np.testing.assert_array_equal(res.torque[1:], np.clip(u[rows - 1], -0.03, 0.03))


def test_input_adds_to_a_controller():
    """With a controller the input is added to its command: zero input is the plain run, bit for bit."""
    sc = gearplay.load_scenario("physical-test1", {"simulation.duration": 0.3, "controller.kind": "pid"})
    plain = gearplay.simulate(sc)
    zero = gearplay.simulate(sc, torque_input=np.zeros(n_control_samples(sc)))
    np.testing.assert_allclose(zero.theta_l, plain.theta_l, rtol=0, atol=1e-12)
    kicked = gearplay.simulate(sc, torque_input=np.full(n_control_samples(sc), 0.01))
    assert np.max(np.abs(kicked.theta_m - plain.theta_m)) > 1e-6


@pytest.mark.parametrize("bad, msg", [
    (np.zeros(3), "one torque per control sample"),
    (np.zeros((500, 2)), "one torque per control sample"),
    (np.r_[np.zeros(499), math.nan], "must be finite"),
    (["a"] * 500, "array of numbers"),
])
def test_bad_input_names_the_argument(bad, msg):
    sc = _open_loop()
    with pytest.raises(ValueError, match=rf"^torque_input: .*{msg}"):
        gearplay.simulate(sc, torque_input=bad)


def test_continuous_control_refuses_an_input():
    sc = _open_loop(**{"controller.sample_rate": 0.0})
    with pytest.raises(ValueError, match="^torque_input: needs sampled control"):
        gearplay.simulate(sc, torque_input=np.zeros(10))
