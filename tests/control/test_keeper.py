"""Controller kind ``keeper``: the PD law, its design keys, and the closed loop against its transfer function."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay.control.keeper import keeper_gains
from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import PlantParams
from gearplay.scenario import load_scenario
from gearplay.sim.run import n_control_samples, simulate

RATE = 2000.0


def _scenario(kp=None, kd=None, duration=6.0, x0=(0.0, 0.0, 0.0, 0.0)):
    plant = PlantParams(motor_inertia=0.02, load_inertia=0.165, motor_damping=0.002, load_damping=0.007,
                        gear_ratio=4.0, backlash=0.0)
    opts = tuple(sorted({k: v for k, v in (("position_gain", kp), ("speed_gain", kd)) if v is not None}.items()))
    return Scenario("k", plant, ControllerConfig(kind="keeper", sample_rate=RATE, options=opts),
                    reference=ReferenceConfig(kind="sine", amplitude=0.05, period=1.0),
                    disturbance=DisturbanceConfig(kind="none"),
                    simulation=SimulationConfig(duration=duration, output_rate=RATE, initial_state=x0))


def test_default_gains_are_critically_damped_at_10_rad_s():
    sc = _scenario()
    J = sc.plant.J
    assert keeper_gains(sc) == pytest.approx((100.0 * J, 20.0 * J))
    assert keeper_gains(_scenario(kp=2.0, kd=0.3)) == (2.0, 0.3)


def test_first_command_is_the_law():
    """u_0 = K_p (N x3d(0) - theta_m(0)) + K_d (N xdot_3d(0) - omega_m(0)), the exact state (no [sensors])."""
    sc = _scenario(kp=2.0, kd=0.3, duration=0.01, x0=(0.01, 0.2, 0.0025, 0.05))
    res = simulate(sc, torque_input=np.zeros(n_control_samples(sc)))
    w = 2 * math.pi
    expected = 2.0 * (0.0 - 0.01) + 0.3 * (4.0 * 0.05 * w - 0.2)
    assert res.torque_zoh[0] == pytest.approx(expected, rel=1e-12)


def test_tracks_like_its_transfer_function():
    """Rigid pair (no play): J theta'' + B theta' = K_p (r - theta) + K_d (r' - theta'), so at steady state
    theta / r = (K_d s + K_p) / (J s^2 + (B + K_d) s + K_p) at s = j omega (to the sample-and-hold's phase)."""
    kp, kd = 3.0, 0.4
    sc = _scenario(kp=kp, kd=kd)
    res = simulate(sc, torque_input=np.zeros(n_control_samples(sc)))
    J, B, w = sc.plant.J, sc.plant.B, 2 * math.pi
    H = (kd * 1j * w + kp) / (J * (1j * w) ** 2 + (B + kd) * 1j * w + kp)
    t = res.t
    sel = t >= 4.0  # transients (time constant 2 J / (B + K_d) ~ 0.15 s) gone
    # least-squares phasor of the motor angle, theta = Re(P e^(j w t)); the reference N A sin(w t) has P_r = -j N A
    A = np.column_stack([np.cos(w * t[sel]), np.sin(w * t[sel])])
    c, s = np.linalg.lstsq(A, res.theta_m[sel], rcond=None)[0]
    ratio = (c - 1j * s) / (-1j * 4.0 * 0.05)
    assert ratio == pytest.approx(H * np.exp(-1j * w * 0.5 / RATE), rel=2e-3)  # half a sample of hold delay


def test_keeper_kind_in_a_scenario():
    sc = load_scenario("realistic-test1", {"controller.kind": "keeper", "controller.design.position_gain": 1.5,
                                           "controller.design.speed_filter": 10.0})
    assert sc.controller.option("position_gain") == 1.5
    with pytest.raises(ValueError, match="controller.design.position_gain"):
        simulate(load_scenario("realistic-test1", {"controller.kind": "keeper", "controller.design.position_gain": -1.0,
                                                   "simulation.duration": 0.01}))
