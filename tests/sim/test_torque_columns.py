"""The two torque columns of a sampled run: ``torque`` (held over the interval ending at the row) and
``torque_zoh`` (the command applied from the row's time on, the zero-order-hold reading of a log).

A log replayed as a zero-order hold from each row's time on, through an independent closed-form
motor model, must reproduce the run (the reading a user or another simulator takes); the ``torque``
column is the same sequence one row later.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearplay


def _free_motor_step(theta, omega, u, Jm, Bm, h):
    """J_m omega' = u - B_m omega over h with u held: the exact solution (B_m > 0)."""
    a = Bm / Jm
    e = math.exp(-a * h)
    w_inf = u / Bm
    omega1 = w_inf + (omega - w_inf) * e
    theta1 = theta + w_inf * h + (omega - w_inf) * (1.0 - e) / a
    return theta1, omega1


@pytest.mark.parametrize("kind", ["hybrid-smc", "paper-smc", "pid"])
def test_torque_zoh_replays_the_run(kind):
    rate = 1000.0
    sc = gearplay.load_scenario("physical-test1", overrides={
        "controller.kind": kind, "controller.sample_rate": rate, "simulation.output_rate": rate,
        "simulation.duration": 0.4})
    res = gearplay.simulate(sc)
    t_first = res.event_times()[0] if len(res.events_raw) else sc.simulation.duration
    p = sc.plant
    rows = np.flatnonzero(res.t[1:] <= t_first)  # rows k whose interval (t_k, t_k+1] is before the first event
    assert len(rows) >= 20
    h = 1.0 / rate
    zoh = res.torque_zoh
    for k in rows:
        th, w = _free_motor_step(res.theta_m[k], res.omega_m[k], zoh[k], p.motor_inertia, p.motor_damping, h)
        assert abs(th - res.theta_m[k + 1]) <= 1e-12 and abs(w - res.omega_m[k + 1]) <= 1e-10, k
    # the torque column holds the command one row later (over the interval ending at the row)
    np.testing.assert_array_equal(res.torque[1:], zoh[:-1])
    assert not np.array_equal(res.torque, zoh)


def test_torque_zoh_off_the_sample_grid_is_the_held_command():
    """Rows strictly inside a sample hold the sample's command in both columns."""
    sc = gearplay.load_scenario("physical-test1", overrides={
        "controller.sample_rate": 1000.0, "simulation.output_rate": 3000.0, "simulation.duration": 0.2})
    res = gearplay.simulate(sc)
    inside = np.abs(res.t * 1000.0 - np.round(res.t * 1000.0)) > 1e-6
    assert inside.sum() > 100
    np.testing.assert_array_equal(res.torque[inside], res.torque_zoh[inside])


def test_engines_agree_on_torque_zoh():
    sc = gearplay.load_scenario("paper-test2", overrides={"simulation.duration": 0.3, "controller.sample_rate": 1000.0,
                                                          "simulation.output_rate": 1000.0})
    a = gearplay.simulate(sc)
    b = gearplay.simulate(sc, engine="reference")
    np.testing.assert_allclose(a.torque_zoh, b.torque_zoh, rtol=1e-9, atol=1e-12)


def test_continuous_torque_zoh_is_the_torque():
    sc = gearplay.load_scenario("paper-test1", overrides={"controller.sample_rate": 0.0, "simulation.duration": 1.0})
    res = gearplay.simulate(sc)
    np.testing.assert_array_equal(res.torque, res.torque_zoh)
