"""The pid's linear loop: its transfer functions and margins against the engine and the formulas."""

from __future__ import annotations

import dataclasses
import math

import control as ct
import numpy as np
import pytest

import gearplay
from gearplay.analysis.loop import check_linear_kind, loop_margins, pid_loop


def _pid(name, **over):
    return gearplay.load_scenario(name, {"controller.kind": "pid", **over})


def test_loop_gain_is_the_cascade_on_the_held_plant():
    """L(z) = C_v(z) (N K_p P_l(z) + P_w(z)), with P the ZOH transfers of the contact model."""
    lp = pid_loop(_pid("elastic-test1"))
    P = lp.plant
    labels = list(P.output_labels)
    for f in (0.3, 7.0, 34.0, 900.0):
        z = np.exp(2j * math.pi * f * lp.h)
        pl = P[labels.index("theta_l"), 0](z)
        pw = P[labels.index("omega_m"), 0](z)
        assert lp.L(z) == pytest.approx(lp.cv(z) * (lp.N * lp.K_p * pl + pw), rel=1e-9)


def test_loop_gain_with_sensors_has_the_delay_and_the_speed_filter():
    sc = _pid("realistic-test1")
    lp = pid_loop(sc)
    assert lp.delay == 1 and lp.lag == pytest.approx(2e-4)
    a = 1 - math.exp(-2 * math.pi * (sc.controller.sample_rate / 20) * lp.h)
    assert lp.filter_a == pytest.approx(a)
    P = lp.plant
    labels = list(P.output_labels)
    for f in (0.5, 20.0, 400.0):
        z = np.exp(2j * math.pi * f * lp.h)
        F = a * (z - 1) / (lp.h * (z - (1 - a)))
        expect = lp.cv(z) / z * (lp.N * lp.K_p * P[labels.index("theta_l"), 0](z) + F * P[labels.index("theta_m"), 0](z))
        assert lp.L(z) == pytest.approx(expect, rel=1e-8)


def test_linear_loop_reproduces_the_engine_without_backlash():
    """beta = 0, a limit never reached: the engine's pid run from a load offset equals the discrete linear loop."""
    sc = _pid("physical-test1", **{"plant.backlash": 0.0, "reference.kind": "steps", "reference.times": [0.0],
                                   "reference.values": [0.0], "disturbance.kind": "none", "simulation.duration": 1.0,
                                   "simulation.output_rate": 10000.0, "controller.torque_limit": 100.0,
                                   "controller.design.step_profile": False})
    sc = sc.replace(simulation=dataclasses.replace(sc.simulation, initial_state=(0.04, 0.0, 0.01, 0.0)))
    res = gearplay.simulate(sc)
    assert np.max(np.abs(res.torque)) < 100.0
    lp = pid_loop(sc)
    P = lp.plant  # states (theta_m, omega_m) of the rigid pair, input u
    x = np.array([0.04, 0.0])
    i_state = 0.0
    out = list(P.output_labels)
    th = []
    for _ in range(len(res.t)):
        y = P.C @ x
        th.append(y[out.index("theta_l")])
        ev = -(lp.N * lp.K_p * y[out.index("theta_l")] + y[out.index("omega_m")])
        u = lp.K_v * ev + i_state
        i_state += lp.K_i * lp.h * ev
        x = P.A @ x + P.B[:, 0] * u
    np.testing.assert_allclose(res.theta_l, th, rtol=0, atol=1e-11)


def test_margins_are_where_the_loop_becomes_marginal():
    lp = pid_loop(_pid("drive-n10"))
    m = loop_margins(lp)
    assert m["closed_loop_stable"]
    assert 60 < m["phase_margin_deg"] < 80 and m["Ms"] >= 1
    for g in (m["gain_margin"], m["lower_gain_margin"]):
        r = np.max(np.abs(ct.feedback(g * lp.L, 1).poles()))
        assert r == pytest.approx(1.0, abs=1e-6)
    # the bandwidth: |T| is 3 dB down there
    w = 2 * math.pi * m["bandwidth_hz"]
    Lz = lp.L(np.exp(1j * w * lp.h))
    assert 20 * math.log10(abs(Lz / (1 + Lz))) == pytest.approx(-3.0, abs=0.01)


@pytest.mark.parametrize("kind", ["hybrid-smc", "paper-smc", "none"])
def test_kinds_without_a_linear_form(kind):
    with pytest.raises(ValueError, match=rf"^controller.kind: {kind} has no linear form"):
        check_linear_kind(kind)
