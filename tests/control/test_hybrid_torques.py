"""hybrid-smc's model torques: the disturbance estimate read as the free load's own torque (docs/hybrid-smc.md
item 22), in the contact clamp and in the backlash law's free-load deceleration.

The run is the envelope's point with steps where the true inertias are 35 % below the controller's model
(docs/robustness.md, "The envelope with steps"); it fails on the tree before item 22.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from conftest import load_benchmark

import gearplay
from gearplay.control.hybrid_design import design_hybrid
from gearplay.control.hybrid_torques import FREE_LOAD_BOUNDS, _clamp_torque, free_load_torque
from gearplay.control.packing import pack_controller
from gearplay.layout import K_BM, K_JM

TLIM = 0.4  # the realistic built-ins' torque limit [N m]


def test_the_free_load_torque_is_the_estimate_within_its_bound():
    sc = gearplay.load_scenario("realistic-test1")
    C, _ = pack_controller(sc)
    nom = sc.nominal
    lim = FREE_LOAD_BOUNDS * (nom.load_coulomb + design_hybrid(sc).load_torque_bound)  # F_c,l + d_b J_l
    assert lim == pytest.approx(5 * (0.02 + 0.00049995), rel=1e-12)
    for tl in (0.0, 0.02, -0.07, lim, -lim):
        assert free_load_torque(C, tl) == tl  # an estimate a free load can have passes as it is
    assert free_load_torque(C, 0.9) == pytest.approx(lim, rel=1e-12)
    assert free_load_torque(C, -0.9) == pytest.approx(-lim, rel=1e-12)
    # the clamp reads the bounded estimate: an inertia error's 0.9 N m asks no more torque than the bound does
    args = (C, 2.0, C[K_JM], C[K_BM])
    assert _clamp_torque(*args, 0.9, 1.0, 0.0) == _clamp_torque(*args, lim, 1.0, 0.0)
    assert _clamp_torque(*args, 0.01, 1.0, 0.0) != _clamp_torque(*args, 0.02, 1.0, 0.0)


def test_a_drive_35_percent_lighter_than_its_model_does_not_overshoot_its_steps():
    """True inertias 35 % below the model, the first two steps: the observer reads the inertia error as a load
    torque (T_L_hat about 0.54 x N x the applied torque, 0.87 N m while braking at 0.4 N m), and the backlash law
    and the clamp made the motor follow the free load that torque would decelerate: torque fed back into itself
    (gain N^2 J_m 0.54 / J_l = 1.05), the braking held at the limit past the load's stop. Before item 22: overshoot
    2.5 / 6.9 %, settling 3.1 s after the rest, hf_rms 0.025 N m; now 0 / 0 %, 0.16 s, 0.0048 N m."""
    env = load_benchmark("envelope")
    value, ov, keep = next(p for p in env.AXES["inertia"][2] if p[0] == pytest.approx(0.65))
    sc = env._scenario(env.BASE, ov, keep, "steps")
    sc = sc.replace(simulation=replace(sc.simulation, duration=35.0))
    m = gearplay.metrics(gearplay.simulate(sc))
    assert max(s["overshoot_pct"] for s in m["steps"]) <= 5.0  # measured 0 (6.93 before)
    assert env._settling_after_rest(m, env._rest_times(sc)) <= 1.5  # measured 0.16 s (3.11 before)
    assert m["max_impact_velocity"] <= 0.05  # 0.023 (0.044 before)
    assert m["motor_torque"]["hf_rms"] <= 0.025 * TLIM  # 0.0048 (0.025 before)
