"""The measurement and actuation chain ([sensors], [actuator]; gearplay.sim.chain) on the realistic loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay import simulate
from gearplay.layout import OUT_PMODE, OUT_THL, OUT_THM, OUT_TORQUE, OUT_WM
from gearplay.scenario.load import load_scenario

H = 1e-4  # 10 kHz
BASE = {"simulation.duration": 2.0, "simulation.output_rate": 10000.0, "controller.kind": "pid"}


def _run(name="physical-test1", **ov):
    return simulate(load_scenario(name, {**BASE, **ov}))


@pytest.fixture(scope="module")
def lagged():
    return _run(**{"actuator.lag": 5e-4})


def test_without_a_chain_no_sensing_columns():
    r = _run("physical-test1")
    assert getattr(r, "sensing", None) is None


def test_an_actuator_alone_records_only_the_motor_torque(lagged):
    """No [sensors]: nothing was measured or estimated, so the only sensing column is the actual torque."""
    assert list(lagged.sensing) == ["motor_torque"]
    assert np.isfinite(lagged.sensing["motor_torque"]).all()


def test_lag_is_the_exact_first_order_response(lagged):
    """T_m(t_(k+1)) = u_k + (T_m(t_k) - u_k) exp(-h / lag) at every sample (rows at the sample rate)."""
    tm = lagged.sensing["motor_torque"]
    u = lagged.data[:, OUT_TORQUE]  # torque: the command held over the interval that ends at the row
    e = math.exp(-H / 5e-4)
    pred = u[1:] + (tm[:-1] - u[1:]) * e
    assert tm[0] == 0.0
    np.testing.assert_allclose(tm[1:], pred, rtol=0, atol=1e-12 * (1 + np.abs(u).max()))
    assert np.abs(tm - u).max() > 1e-3  # the lag is visible: the command is not the torque


def test_lag_changes_the_motion_like_a_filtered_torque(lagged):
    """The motor sees the lagged torque: its speed differs from the instant actuator's run."""
    inst = _run()
    assert np.abs(lagged.data[:, OUT_WM] - inst.data[:, OUT_WM]).max() > 1e-6


def test_rate_limit_bounds_the_command():
    r = _run(**{"actuator.rate_limit": 50.0})
    du = np.diff(r.data[:, OUT_TORQUE])
    assert np.abs(du).max() <= 50.0 * H * (1 + 1e-9)
    assert np.abs(du).max() >= 0.99 * 50.0 * H  # active on the first samples of the run


def test_readings_are_counter_values_of_the_delayed_angle():
    """theta_m_meas = floor(theta_m(t_(k - d)) / q) q, the row at t_(k+1) showing sample k's reading."""
    counts, d = 4096, 3
    r = _run(**{"sensors.motor_counts": counts, "sensors.load_counts": counts, "sensors.delay": d})
    q = 2 * math.pi / counts
    th = r.data[:, OUT_THM]
    ym = r.sensing["theta_m_meas"]
    k = np.arange(d + 1, th.size)
    np.testing.assert_array_equal(ym[k], np.floor(th[k - 1 - d] / q) * q)
    assert set(np.unique(np.round(ym / q, 9) % 1.0)) == {0.0}


def test_no_load_encoder_gives_no_load_reading():
    r = _run(**{"sensors.load_encoder": False})
    assert np.isnan(r.sensing["theta_l_meas"]).all()
    assert np.isfinite(r.sensing["theta_l_est"]).all()


def test_noise_is_reproducible_by_seed():
    ov = {"sensors.motor_noise": 1e-4, "sensors.load_noise": 1e-4}
    a = _run(**ov)
    b = _run(**ov)
    c = _run(**ov, **{"simulation.seed": 7})
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.sensing["theta_m_meas"], b.sensing["theta_m_meas"])
    assert not np.array_equal(a.sensing["theta_m_meas"], c.sensing["theta_m_meas"])
    # the noise is what was asked for: readings minus the (one sample old) angle
    err = a.sensing["theta_m_meas"][2:] - a.data[1:-1, OUT_THM]
    assert 0.8e-4 < err.std() < 1.2e-4


def test_difference_estimator_speed():
    """pid's filtered difference is the recursion w_k = w_(k-1) + a ((y_k - y_(k-1)) / h - w_(k-1)),
    a = 1 - exp(-2 pi f_c h), f_c = f_s / 20, and follows the true speed between impacts."""
    r = _run(**{"sensors.delay": 0})
    y = r.sensing["theta_m_meas"][1:]  # sample k's reading, on the row that ends the sample
    we = r.sensing["omega_m_est"][1:]
    a = 1.0 - math.exp(-2 * math.pi * 500.0 * H)
    w = np.zeros_like(y)
    for k in range(1, y.size):
        w[k] = w[k - 1] + a * ((y[k] - y[k - 1]) / H - w[k - 1])
    np.testing.assert_allclose(we, w, rtol=1e-9, atol=1e-9)
    err = np.abs(we - r.data[1:, OUT_WM])
    assert np.median(err) < 0.01 * np.abs(r.data[:, OUT_WM]).max()


def test_chain_refuses_the_reference_engine():
    sc = load_scenario("physical-test1", {**BASE, "sensors.delay": 0, "simulation.engine": "reference"})
    with pytest.raises(ValueError, match="sensors / actuator"):
        simulate(sc)
