"""hybrid-smc's observer (gearplay.control.observer) against the exact state, and the realistic targets.

The realistic built-ins are the issue-12 drive: elastic mesh and friction, 2^16 / 2^18-count encoders,
one sample of delay, a 0.2 ms current loop (docs/realism.md has the table these numbers belong to).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from gearplay import simulate
from gearplay.control.observer import observer_gains
from gearplay.results.measures import metrics
from gearplay.layout import ES_SIZE, OUT_PMODE, OUT_THL, OUT_THM, OUT_TORQUE, OUT_WM, SN_LAG, SN_QM, XH_MODE
from gearplay.scenario.load import load_scenario


@pytest.mark.parametrize("J, wo", [(0.02, 126.0), (0.0303, 63.0), (0.165, 500.0)])
def test_gains_place_the_error_eigenvalues(J, wo):
    h = 1e-4
    L = np.array(observer_gains(J, h, wo))
    A = np.array([[1.0, h, h * h / (2 * J)], [0.0, 1.0, h / J], [0.0, 0.0, 1.0]])
    Cm = np.array([[1.0, 0.0, 0.0]])
    F = (np.eye(3) - np.outer(L, Cm)) @ A
    p = math.exp(-wo * h)
    # a triple eigenvalue: the characteristic polynomial is (z - p)^3
    np.testing.assert_allclose(np.poly(F), np.poly([p, p, p]), atol=1e-9)


@pytest.fixture(scope="module")
def test1():
    return simulate(load_scenario("realistic-test1"))


def test_observer_tracks_the_exact_state(test1):
    r = test1
    S = r.sensing
    d = r.data
    N = r.scenario.plant.gear_ratio
    late = r.t >= 5.0
    # angles to a few encoder counts, speeds to a few % of the peak
    assert np.abs(S["theta_l_est"] - d[:, OUT_THL])[late].max() < 1e-3
    contact = (d[:, OUT_PMODE] != 0) & late
    assert np.abs(S["omega_m_est"] - d[:, OUT_WM])[contact].max() < 0.05 * np.abs(d[:, OUT_WM]).max()
    # the flank: the observer agrees with the plant's mode nearly all the time
    agree = (np.sign(S["mode_est"]) == np.sign(d[:, OUT_PMODE]))[late]
    assert agree.mean() > 0.97
    # and its gap estimate with the true gap
    gap = d[:, OUT_THM] - N * d[:, OUT_THL]
    assert np.abs((S["theta_m_est"] - N * S["theta_l_est"]) - gap)[late].max() < 0.02


def test_realistic_test1_targets(test1):
    """Issue 12's Test 1 targets on realistic-test1 (measured: docs/realism.md)."""
    m = metrics(test1)
    assert m["load_tracking"]["rms_after_5s"] <= 2e-3
    assert m["load_tracking"]["max_abs_after_5s"] <= 1e-2
    assert m["max_impact_velocity"] <= 0.05
    assert m["motor_torque"]["hf_rms"] <= 0.01  # no chattering through the quantised estimates


def test_motor_encoder_only_targets():
    """Issue 12's motor-encoder-only targets on realistic-test1 with sensors.load_encoder = false."""
    r = simulate(load_scenario("realistic-test1", {"sensors.load_encoder": False}))
    m = metrics(r)
    assert m["load_tracking"]["rms_after_5s"] <= 5e-3
    assert m["load_tracking"]["max_abs_after_5s"] <= 2e-2
    assert m["max_impact_velocity"] <= 0.1
    assert np.isnan(r.sensing["theta_l_meas"]).all()  # it never saw the load


def test_realistic_test2_targets():
    """Issue 12's Test 2 targets on realistic-test2: every step settles (2 %) in 3.5 s, overshoot 5 %, error 2e-3 rad."""
    m = metrics(simulate(load_scenario("realistic-test2")))
    for s in m["steps"]:
        assert s["settling_time_2pct"] is not None and s["settling_time_2pct"] <= 3.5
        assert s["overshoot_pct"] <= 5.0
        assert abs(s["steady_state_error"]) <= 2e-3


@pytest.mark.parametrize("jm", [0.016, 0.0165])
def test_a_lighter_motor_is_not_read_as_a_contact(jm):
    """A motor 17.5-20 % lighter than the model (the box of realistic-test1; the controller keeps the model):
    after braking, the disturbance estimate's memory of the inertia error looked like the mesh within one
    count of the flank, the contact was declared early and the contact law pushed into the flank at 0.066
    (0.026) rad/s -- the 8 failing draws of the issue's Monte Carlo. The threshold now covers the bounds'
    inertia error times the recent drive torque."""
    from dataclasses import replace

    from gearplay.studies.uncertainty import keep_nominal

    base = load_scenario("realistic-test1", {"simulation.duration": 2.0})
    m = metrics(simulate(replace(keep_nominal(base), plant=base.plant.replace(motor_inertia=jm))))
    assert m["max_impact_velocity"] <= 0.025


def test_contact_threshold_follows_the_bounds_and_the_torque():
    from gearplay.control import observer as ob

    sc = load_scenario("realistic-test1")
    ES = np.zeros(ES_SIZE)
    ob.pack(sc, None, ES)
    assert ES[ob.O_KJ] == pytest.approx(25.0 / 50.0)  # Delta b_b / b_b of the bounds
    assert ES[ob.O_DENV] == pytest.approx(math.exp(-2 * math.pi * 10000.0 / 500 * 1e-4 / 3))


def test_realistic_test2_holds_its_flank_at_rest():
    """At a step's end the load's Coulomb friction holds it on either flank: a need inside that band keeps
    the flank (measured: hf_rms 0.0248 -> 0.0169 N m, impacts 213 -> 154 over the 100 s; with the braking
    flank kept through the profile's coast, 0.0105 N m and 123; with the band over 0.05 beta / N of the target
    and deciding the flank before the small-need test, 0.0062 N m and 51: inside 2.5 % of the limit)."""
    m = metrics(simulate(load_scenario("realistic-test2")))
    assert m["motor_torque"]["hf_rms"] <= 0.025 * 0.4
    assert m["n_impacts"] <= 80


def test_a_step_profile_keeps_its_braking_flank_through_the_coast():
    """Draw 88 of the issue's realistic-test2 Monte Carlo (load 9 % light, its friction 11 % strong): in the
    coast of the last step (0.75 rad) the load lagged the profile a little, the need turned positive, the
    motor crossed back to the driving flank and then again to the braking one, and the step overshot by
    19.6 %. The profile planned the crossing to the braking flank there, so that flank is kept."""
    from dataclasses import replace

    from gearplay.studies.uncertainty import keep_nominal

    base = load_scenario("realistic-test2")
    plant = base.plant.replace(load_coulomb=0.022276572611121224, load_damping=0.007180222480127135,
                               load_inertia=0.15065991390805586, mesh_stiffness=4857.49154334932,
                               motor_coulomb=0.003928199678187534, motor_damping=0.0022291549440988556,
                               motor_inertia=0.02292918279702711)
    m = metrics(simulate(replace(keep_nominal(base), plant=plant)))
    for st in m["steps"]:
        assert st["overshoot_pct"] <= 5.0
        assert st["settling_time_2pct"] is not None and st["settling_time_2pct"] <= 3.0


def _free_motor_run(jm_true: float, n: int = 6000):
    """The motor-only observer on a free motor (mid-gap, the load at rest) of inertia ``jm_true`` under
    a bang-bang torque that returns it to rest every 0.2 s: (ES after the run, the largest |r|/threshold
    seen by the contact test, kappa_hat history)."""
    from gearplay.control import observer as ob
    from gearplay.control.packing import pack_controller
    from gearplay.control.registry import spec_of
    from gearplay.layout import XH_SIZE
    from gearplay.sim.chain import pack_chain

    sc = load_scenario("realistic-test1", {"sensors.load_encoder": False, "sensors.delay": 0})
    C, _ = pack_controller(sc)
    SN, ES, UH, _, _, _ = pack_chain(sc, spec_of("hybrid-smc"), 0, n)
    SN[SN_LAG] = SN[SN_QM] = 0.0  # an ideal actuator, the exact angle
    h = 1.0 / sc.controller.sample_rate
    nom = sc.nominal
    Bm, Fc = nom.motor_damping, nom.motor_coulomb
    th = w = 0.0
    XH = np.zeros(XH_SIZE)
    kap = []
    for k in range(n):
        ob.estimate(C, SN, ES, UH, k, k * h, th, 0.0, XH)
        assert XH[XH_MODE] == 0.0, f"false contact at t = {k * h:.4f} s"
        kap.append(ES[ob.I_KAP])
        ph = (k * h) % 0.2
        u = 0.4 if ph < 0.05 else (-0.4 if ph < 0.15 else 0.4)
        UH[k % UH.shape[0]] = u
        # the true free motor over the sample (exact for a constant torque, friction against the motion)
        f = -Fc if w > 0 else (Fc if w < 0 else 0.0)
        a = (u - Bm * w + f) / jm_true
        th += h * w + 0.5 * h * h * a
        w += h * a
    return ES, np.array(kap), 0.02 / jm_true - 1.0


@pytest.mark.parametrize("jm", [0.016, 0.02, 0.024])
def test_the_motor_only_observer_identifies_the_motor_inertia(jm):
    """kappa = J_m,model / J_m - 1 from the free-motor phases (normalised LMS on the disturbance estimate
    against the observer's own response to the drive torque, G(T_d)): a 20 % error of the motor's inertia
    is identified within 1 % of the input gain in 0.1 s of bang-bang torque, its uncertainty shrinks to the
    floor, and no sample of the run is read as a contact (before: the error, up to 0.25 x 0.4 N m, was above
    the 0.0124 N m threshold at every full-torque sample)."""
    from gearplay.control import observer as ob

    ES, kap, kappa = _free_motor_run(jm)
    assert abs(kap[1000] - kappa) <= 0.01  # measured: 2e-4 .. 2e-3
    assert abs(kap[-1] - kappa) <= 0.005
    assert ES[ob.I_KU] == pytest.approx(ob.ID_FLOOR)


@pytest.mark.parametrize("jm", [0.016, 0.024])
def test_motor_only_first_engagements_land_softly_with_the_motor_inertia_off(jm):
    """Motor encoder only, the true motor inertia 20 % off the model (the box of realistic-test1): the
    free motor's inertia error read as the mesh at full torque, the observer declared contacts on the
    wrong flank and the drive hit its flanks at 0.94-1.16 rad/s in the first 3 s (178 of the issue's 200
    draws). With the inertia identified in the free-motor phases: 0.014 / 0.041 rad/s."""
    from dataclasses import replace

    from gearplay.studies.uncertainty import keep_nominal

    base = load_scenario("realistic-test1", {"simulation.duration": 3.0, "sensors.load_encoder": False})
    m = metrics(simulate(replace(keep_nominal(base), plant=base.plant.replace(motor_inertia=jm))))
    assert m["max_impact_velocity"] <= 0.1


def test_a_load_stopped_just_past_its_step_target_is_not_hunted():
    """Draw 95 of the issue's realistic-test2 Monte Carlo (seed 11; load 15 % light, its friction 14 % strong):
    after the 0.5 rad step the load stuck 3e-4 rad past the target, outside the rest band's 0.01 beta / N, and
    the flank choice flickered with the estimate: 117 full-torque pulses in 15 s, hf_rms 0.0156 N m. The band
    now spans 0.05 beta / N (inside the 2e-3 rad steady-state target) and decides before the small-need test."""
    from gearplay.studies.study import draw_scenarios

    _, scs = draw_scenarios(load_scenario("realistic-test2"), draws=96, seed=11)
    m = metrics(simulate(scs[95]))
    assert m["motor_torque"]["hf_rms"] <= 0.025 * 0.4  # measured 0.0053
    for st in m["steps"]:
        assert st["overshoot_pct"] <= 5.0 and abs(st["steady_state_error"]) <= 2e-3


def _t2_draw(i, duration):
    """Draw ``i`` of the issue's realistic-test2 Monte Carlo (200 draws, seed 11), ``duration`` s of it."""
    from gearplay.studies.study import draw_scenarios

    _, scs = draw_scenarios(load_scenario("realistic-test2"), draws=200, seed=11)
    return scs[i].replace(simulation=replace(scs[i].simulation, duration=duration))


def test_a_load_stuck_against_its_push_is_held_in_position():
    """Draw 168 (load friction 15 % strong, its inertia 19 % light): after the step at 55 s the load sticks
    1.41e-3 rad short of -1.5 rad (outside the rest band's 1.25e-3) with the motor on the flank that pushes it
    back; pushing and crossing to break it loose went on for 20 s (140 impacts, hf_rms 0.0177 N m). A load
    that has stood still for REST_DWELL / omega_b within HOLD_BAND beta / N is now held where it stands."""
    from gearplay.results.highpass import hf_rms

    res = simulate(_t2_draw(168, 62.0))
    t = res.t
    assert abs(res.theta_l[-1] + 1.5) <= 2e-3  # inside the steady-state target
    # left alone: before, 58-62 s had 30 impacts and the torque's hf_rms was ~0.08 N m
    assert sum(1 for e in res.events if e["type"] == "impact" and e["time"] > 58.0) <= 2  # measured 1
    assert hf_rms(res.torque[t >= 58.0], 1.0 / (t[1] - t[0])) <= 0.005


def test_the_landing_sample_pushes_no_harder_than_the_ramp():
    """Draw 10, held in position 1.3e-3 rad off its target before the 3 rad step at 15 s: on landing the estimate
    put the teeth together 5.8e-5 rad (half a motor count) before they met, and the contact law's full push on
    that landing sample hit the flank at 0.0514 rad/s (with the hold and without this ramp; seed 13 had two such
    draws before the hold). The push into the flank rises by the ramp from the landing sample on as well
    (docs/hybrid-smc.md item 13)."""
    m = metrics(simulate(_t2_draw(10, 16.0)))
    assert m["max_impact_velocity"] <= 0.025  # measured 0.0169
