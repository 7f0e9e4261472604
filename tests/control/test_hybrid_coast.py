"""The push a step profile's coast keeps on the braking flank with measured feedback (hybrid_plans.coast_push).

A braking landing's mesh rings; where the coast needs no gear torque the teeth part at the last bounce, which the
motor encoder alone cannot see (and a load encoder not within its tolerance), and the deceleration's push crossed
the parting at 0.10-0.14 rad/s on the envelope's motor-only steps. The coast now decelerates by N p_h / J_l more
than the load's own friction and damping give, so the contact law keeps p_h on the braking flank
(docs/hybrid-smc.md item 26).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import load_benchmark

import gearplay
from gearplay.control.hybrid_design import design_hybrid
from gearplay.control.packing import pack_controller
from gearplay.control.profile import rest_to_rest
from gearplay.layout import PR_CFRIC, PR_CPUSH

envelope = load_benchmark("envelope")


def _steps(load_encoder=True, **design):
    """The envelope's steps on realistic-test1's drive (realistic-test2's references), with the design keys."""
    sc = envelope._scenario(envelope.BASE, {} if load_encoder else {"sensors.load_encoder": False}, True, "steps")
    return sc.replace(controller=replace(sc.controller, options=tuple(design.items()))) if design else sc


def test_it_is_on_only_with_measured_feedback_and_an_elastic_model():
    sc = _steps(False)
    nom = sc.nominal
    d = design_hybrid(sc)
    assert d.coast_push_accel == pytest.approx(nom.gear_ratio * 0.005 * d.torque / nom.load_inertia, rel=1e-15)
    C, _ = pack_controller(sc)
    assert C[PR_CPUSH] == d.coast_push_accel and C[PR_CFRIC] == nom.load_coulomb / nom.load_inertia
    assert design_hybrid(_steps()).coast_push_accel == d.coast_push_accel  # with a load encoder too
    rigid = nom.replace(contact="rigid", mesh_stiffness=0.0, mesh_damping=0.0)
    assert design_hybrid(sc.replace(controller=replace(sc.controller, nominal=rigid))).coast_push_accel == 0.0
    exact = gearplay.load_scenario("elastic-test2")  # exact state
    assert design_hybrid(exact).coast_push_accel == 0.0
    C, _ = pack_controller(gearplay.load_scenario("realistic-test2", overrides={"controller.kind": "pid"}))
    assert C[PR_CPUSH] == 0.0  # pid shapes its steps without it
    # the design key, in N m on the motor side
    keyed = _steps(False, coast_push=0.01)
    assert design_hybrid(keyed).coast_push_accel == pytest.approx(nom.gear_ratio * 0.01 / nom.load_inertia)


@pytest.mark.parametrize("push", [0.0, 0.05, 0.3])
def test_the_coast_decelerates_by_the_push_and_the_profile_still_rests_at_its_target(push):
    """Accelerate / coast / decelerate: the coast's deceleration is B_l / J_l v_p + F_c,l / J_l + the push, the
    speed is continuous and integrates to the position, and the profile rests at the target."""
    x0, x1, a, tc, cdamp, afric = 0.0, -3.0, 1.4, 0.52, 0.042, 0.121
    ts = np.arange(0.0, 4.0, 1e-4)
    prof = np.array([rest_to_rest(x0, x1, t, a, tc, cdamp, afric + push) for t in ts])
    x, v, acc = prof.T
    assert x[-1] == x1 and v[-1] == 0.0
    assert np.max(np.abs(np.diff(v))) <= a * 1e-4 * (1 + 1e-9)  # no speed jump
    assert np.max(np.abs(np.diff(x) - 0.5 * (v[1:] + v[:-1]) * 1e-4)) <= a * 1e-8  # x integrates v (exact but where a jumps)
    coast = np.abs(acc) < a * 0.999
    coast &= np.abs(acc) > 0
    vp = np.max(np.abs(v))  # the peak speed, at the coast's start (sampled: within a h of it)
    assert np.allclose(np.abs(acc[coast]), cdamp * vp + afric + push, rtol=0.0, atol=cdamp * a * 1e-4)


def test_the_motor_only_steps_keep_every_impact_within_the_target():
    """The envelope's motor-only steps (100 s): every impact within the motor-only target of 0.1 rad/s with the
    push (0.048 rad/s); without it (``coast_push = 0``, the tree before) 0.136 rad/s at 76.08 s, the deceleration's
    push across a parting left by a braking landing's last bounce."""
    sc = _steps(False)

    def worst(s):
        res = gearplay.simulate(s)
        return max(abs(e["relative_velocity"]) for e in res.events if e["type"] == "impact")

    assert worst(sc) <= 0.1
    off = _steps(False, coast_push=0.0)
    assert design_hybrid(off).coast_push_accel == 0.0
    assert worst(off) > 0.1
