"""hybrid-smc on the realistic plant (issue 11): the targets on the Table 2 drive, 10 kHz, |T_m| <= 0.4 N m.

Mesh 5000 N m/rad with damping ratio 0.05, Coulomb 0.004 / 0.02 N m, static 1.5 x Coulomb, each
effect alone and both together (the built-ins ``elastic-test1`` / ``elastic-test2``), perfect
sensing. Test 1: rms after 5 s <= 1e-3 rad, max after 5 s <= 5e-3 rad, largest engagement (impact)
speed <= 0.02 rad/s, total variation of T_m <= 1 N m/s. Test 2: every step settles (2 %) in <= 3 s,
overshoot <= 5 %, steady-state error <= 1e-3 rad. (On ``elastic-drive-n10`` the design does not
carry over: docs/realistic-plant.md.)
"""

from __future__ import annotations

import dataclasses

import pytest

from gearplay.results.measures import flatten_metrics, metrics
from gearplay.scenario.load import load_scenario
from gearplay.sim.run import simulate

MESH = ("contact", "mesh_stiffness", "mesh_damping")
FRICTION = ("motor_coulomb", "load_coulomb", "motor_static", "load_static")


def _variant(test: str, keys) -> "Scenario":  # noqa: F821
    full = load_scenario(f"elastic-{test}")
    base = load_scenario(f"physical-{test}")
    return dataclasses.replace(base, plant=base.plant.replace(**{k: getattr(full.plant, k) for k in keys}))


EFFECTS = {"elastic": MESH, "friction": FRICTION, "both": MESH + FRICTION}


@pytest.mark.parametrize("effect", list(EFFECTS))
def test_test1_targets(effect):
    sc = load_scenario("elastic-test1") if effect == "both" else _variant("test1", EFFECTS[effect])
    r = simulate(sc)
    m = flatten_metrics(metrics(r))
    assert m["load_tracking.rms_after_5s"] <= 1e-3
    assert m["load_tracking.max_abs_after_5s"] <= 5e-3
    assert m["max_impact_velocity"] <= 0.02
    assert m["motor_torque.total_variation_per_s"] <= 1.0
    if effect != "friction":
        assert m["n_impacts"] > 0 and any(e["type"] == "contact" for e in r.events)  # the mesh did engage


@pytest.mark.parametrize("effect", list(EFFECTS))
def test_test2_targets(effect):
    sc = load_scenario("elastic-test2") if effect == "both" else _variant("test2", EFFECTS[effect])
    m = metrics(simulate(sc))
    steps = m["steps"]
    assert len(steps) == 5
    for s in steps:
        assert s["settling_time_2pct"] is not None and s["settling_time_2pct"] <= 3.0
        assert s["overshoot_pct"] <= 5.0
        assert s["steady_state_error"] <= 1e-3


def test_builtins_are_the_issue_drive():
    p = load_scenario("elastic-test1").plant
    assert (p.contact, p.mesh_stiffness, p.motor_coulomb, p.load_coulomb) == ("elastic", 5000.0, 0.004, 0.02)
    assert p.motor_breakaway == pytest.approx(1.5 * p.motor_coulomb) and p.load_breakaway == pytest.approx(1.5 * p.load_coulomb)
    from gearplay.model.mesh import mesh_properties

    assert mesh_properties(p).damping_ratio == pytest.approx(0.05, rel=1e-5)
    assert load_scenario("elastic-test2").plant == p


def test_the_start_up_catch_up_keeps_a_motor_encoder_only_drive_on_its_flank():
    """docs/hybrid-smc.md item 14: draw 1 of issue 20's box (seed 11; the load 17 % heavy, its friction
    12 % low), motor encoder alone. Without the catch-up the load overtakes the sine, coasts at zero gear
    torque, parts unseen and meets the motor again at > 0.1 rad/s; with it the teeth stay together."""
    from gearplay.studies.study import draw_scenarios

    out = {}
    for share in (0.0, 0.5):
        base = load_scenario("realistic-test1", {"sensors.load_encoder": False, "simulation.duration": 4.0,
                                                 "controller.design.startup_share": share})
        sc = draw_scenarios(base, draws=2, seed=11)[1][1]
        out[share] = simulate(sc)
    assert metrics(out[0.0])["max_impact_velocity"] > 0.1  # the 48 of 200 (docs/robustness.md)
    assert metrics(out[0.5])["max_impact_velocity"] < 0.05
    # the catch-up ends on the sine: the load's error 3-4 s after the start is the steady tracking's
    from gearplay.layout import OUT_T, OUT_THL, OUT_X3D

    late = out[0.5].data[:, OUT_T] >= 3.0
    err = out[0.5].data[late, OUT_X3D] - out[0.5].data[late, OUT_THL]
    assert abs(err).max() < 5e-3
