"""The contact's mesh-twist observer (gearplay.control.observer.twist_gains; docs/hybrid-smc.md item 27).

With the design key ``twist_observer``, a load encoder and the mesh-aware contact law (its active damping on), the
observer no longer slaves the load to the rigid pair in contact: it observes the mesh deflection q and its speed, so that the law's active damping
-g_v (omega_m - N omega_l) sees the twist (before, the estimate's relative speed was 0 in contact: no damping at
all, and the sensed elastic-drive-n10 bounced in a 5 Hz limit cycle at up to 0.28 rad/s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearplay
from gearplay.control import observer as O
from gearplay.control.hybrid_design import design_hybrid, mesh_mode
from gearplay.control.hybrid_slots import observes_twist
from gearplay.layout import ES_SIZE, SN_SIZE

#: the encoders and actuator of realistic-test1 on the resonant drive
SENSED = {"sensors.motor_counts": 65536, "sensors.load_counts": 262144, "sensors.delay": 1, "actuator.lag": 2e-4}
TWIST = {**SENSED, "controller.design.twist_observer": True}


def _phi(g):
    """The 3 x 3 sampled model (q, q', b) and the gain vector from :func:`twist_gains`'s tuple."""
    p11, p12, p21, p22, g1, g2, l1, l2, l3 = g
    Phi = np.array([[p11, p12, g1], [p21, p22, g2], [0.0, 0.0, 1.0]])
    return Phi, np.array([l1, l2, l3])


@pytest.mark.parametrize("wn,zeta,h", [(314.16, 0.05, 1e-4), (62.8, 0.01, 1e-3), (6283.0, 0.3, 1e-3)])
def test_the_sampled_mode_is_the_damped_oscillator_and_the_poles_are_placed(wn, zeta, h):
    g = O.twist_gains((0.3, wn, zeta), h, 2.0 * wn)
    Phi, L = _phi(g)
    wd = wn * math.sqrt(1.0 - zeta * zeta)
    e = math.exp(-zeta * wn * h)
    # free response from q = 1: q(h) = e (cos wd h + zeta wn / wd sin wd h), q'(h) = -e wn^2 / wd sin wd h
    assert Phi[0, 0] == pytest.approx(e * (math.cos(wd * h) + zeta * wn / wd * math.sin(wd * h)), rel=1e-9, abs=1e-12)
    assert Phi[1, 0] == pytest.approx(-e * wn * wn / wd * math.sin(wd * h), rel=1e-9, abs=1e-9)
    # a held rest point r: the step response settles at q = r (Gamma = (I - Phi) (1, 0) in the steady state)
    assert Phi[0, 2] == pytest.approx(1.0 - Phi[0, 0], rel=1e-9, abs=1e-12)
    M = (np.eye(3) - np.outer(L, [1.0, 0.0, 0.0])) @ Phi
    p = math.exp(-2.0 * wn * h)
    assert np.allclose(np.poly(M), np.poly([p, p, p]), atol=1e-9)


def test_it_is_on_only_with_a_load_encoder_and_the_mesh_aware_law():
    def tw(name, **ov):
        sc = gearplay.load_scenario(name, overrides=ov)
        SN, ES = np.zeros(SN_SIZE), np.zeros(ES_SIZE)
        if sc.sensors is None:
            return observes_twist(sc, design_hybrid(sc)), None
        O.pack(sc, SN, ES)
        return observes_twist(sc, design_hybrid(sc)), ES[O.O_TW]

    on, share = tw("elastic-drive-n10", **TWIST)
    nom = gearplay.load_scenario("elastic-drive-n10").nominal
    assert on and share == pytest.approx(nom.load_inertia / (100.0 * nom.motor_inertia + nom.load_inertia))
    assert tw("elastic-drive-n10", **SENSED) == (False, 0.0)  # off by default
    assert tw("elastic-drive-n10", **{"controller.design.twist_observer": True}) == (False, None)  # exact state
    assert tw("elastic-drive-n10", **{**TWIST, "sensors.load_encoder": False}) == (False, 0.0)  # twist unmeasured
    # the rigid law keeps realistic-test1's 34 Hz mode stable: no active damping, nothing to observe it for
    assert tw("realistic-test1", **{"controller.design.twist_observer": True}) == (False, 0.0)


@pytest.fixture(scope="module")
def sensed_n10():
    sc = gearplay.load_scenario("elastic-drive-n10", overrides={**TWIST, "simulation.output_rate": 10000.0})
    return sc, gearplay.simulate(sc)


def test_the_observer_follows_the_twist_in_contact(sensed_n10):
    sc, r = sensed_n10
    N = sc.plant.gear_ratio
    s = r.sensing
    x = r.x
    contact = (s["mode_est"] != 0) & (r.plant_mode != 0) & (r.t > 4.0)
    assert contact.sum() > 20000
    rel = (x[:, 1] - N * x[:, 3])[contact]
    rel_est = (s["omega_m_est"] - N * s["omega_l_est"])[contact]
    assert np.std(rel) > 0.01  # the mesh mode is there to be seen (rad/s, motor side)
    assert np.corrcoef(rel, rel_est)[0, 1] > 0.6  # measured 0.77 (the slaved load of before: exactly 0)
    q = (x[:, 0] / N - x[:, 2])[contact]
    q_est = (s["theta_m_est"] / N - s["theta_l_est"])[contact]
    count = 2.0 * math.pi / sc.sensors.load_counts
    assert np.sqrt(np.mean((q_est - q) ** 2)) < 0.5 * count  # measured 0.33 counts (slaved: 0.79)


def test_the_sensed_resonant_drive_lands_softly(sensed_n10):
    """Measured: impact 0.277 -> 0.049 rad/s, rms after 5 s 1.3e-3 -> 1.9e-4 rad (hf_rms 0.063 -> 0.081 N m: not met)."""
    sc, r = sensed_n10
    m = gearplay.metrics(r)
    assert m["max_impact_velocity"] <= 0.05
    assert m["load_tracking"]["rms_after_5s"] <= 5e-4
    assert m["load_tracking"]["max_abs_after_5s"] <= 5e-3
    for step in m["steps"]:
        assert step["overshoot_pct"] <= 2.0 and step["steady_state_error"] <= 1e-3
        assert step["settling_time_2pct"] <= 3.0 + 1.5  # within 1.5 s of the move's end
    assert mesh_mode(sc.nominal) is not None
