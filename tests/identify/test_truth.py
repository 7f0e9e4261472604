"""The campaign's independent simulator (tests/identify/truth.py) against gearplay's engine on plants both
represent exactly (viscous friction only): the same torque gives the same angles."""

from __future__ import annotations

import numpy as np
import pytest

import truth
from gearplay.model.config import ControllerConfig, DisturbanceConfig, Scenario, SimulationConfig
from gearplay.model.params import PlantParams
from gearplay.sim.run import simulate

RATE = 2000.0
DUR = 1.0


def _torque():
    t = np.arange(int(DUR * RATE)) / RATE
    return 0.1 * np.sin(2 * np.pi * 1.5 * t) + 0.03 * np.sin(2 * np.pi * 23 * t)


@pytest.mark.parametrize("elastic", [True, False])
def test_truth_matches_the_engine_without_friction(elastic):
    tp = truth.TruePlant(J_m=0.02, J_l=0.165, B_m=0.002, B_l=0.007, N=4.0, beta=0.05, F_m=0.0, F_l=0.0,
                         k=5000.0 if elastic else 0.0, c=2.0 if elastic else 0.0)
    rig = truth.Rig(sample_rate=RATE, duration=DUR, motor_counts=0, load_counts=0, torque_limit=10.0, substeps=50)
    log, X = truth.simulate_log(tp, rig, u_ff=_torque())
    kw = dict(contact="elastic", mesh_stiffness=5000.0, mesh_damping=2.0) if elastic else {}
    plant = PlantParams(motor_inertia=0.02, load_inertia=0.165, motor_damping=0.002, load_damping=0.007,
                        gear_ratio=4.0, backlash=0.05, **kw)
    sc = Scenario("x", plant, ControllerConfig(kind="none", sample_rate=RATE), disturbance=DisturbanceConfig(kind="none"),
                  simulation=SimulationConfig(duration=DUR, output_rate=RATE))
    res = simulate(sc, torque_input=log["torque"])  # the truth's applied torque (one sample behind its command)
    n = len(log["t"])
    assert np.max(np.abs(X[:, 0])) > 0.1  # the motor crosses the play several times
    tol = 2e-6 if elastic else 1e-7  # RK4 across the mesh's engagement (its force jumps by c d') / bisected impacts
    np.testing.assert_allclose(res.theta_m[:n], X[:, 0], atol=tol)
    np.testing.assert_allclose(res.theta_l[:n], X[:, 2], atol=tol)


def test_truth_encoders_floor_the_angle():
    tp = truth.TruePlant(J_m=0.02, J_l=0.165, B_m=0.0, B_l=0.0, N=4.0, beta=0.05, F_m=0.0, F_l=0.0)
    rig = truth.Rig(sample_rate=RATE, duration=0.2, motor_counts=2 ** 10, load_counts=2 ** 12, torque_limit=1.0)
    log, X = truth.simulate_log(tp, rig, u_ff=np.full(400, 0.05))
    q = 2 * np.pi / 2 ** 10
    np.testing.assert_array_equal(log["theta_m"], np.floor(X[:, 0] / q) * q)
