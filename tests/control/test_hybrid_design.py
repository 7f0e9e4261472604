"""The design functions (hybrid-smc, pid): crossing time, and field-naming errors for impossible designs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gearplay.control.hybrid_design import (
    _crossing_time_direct,
    _crossing_time_stable,
    crossing_time,
    design_hybrid,
)
from gearplay.control.pid import design_pid
from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig
from gearplay.model.params import CoefficientBounds, paper_table2, paper_table4_bounds


def _planned_time(two_beta, a_acc, a_b, v_end, k_g, n=200_001):
    """The crossing time by brute force: bisection for the switch, then the integral of dd / v*(d)."""
    c = a_b / k_g

    def v_acc(d):  # full acceleration from rest at distance two_beta
        return math.sqrt(2.0 * a_acc * (two_beta - d))

    def v_curve(d):
        return v_end + math.sqrt(2.0 * a_b * d + c * c) - c

    lo, hi = 0.0, two_beta
    for _ in range(200):
        m = 0.5 * (lo + hi)
        lo, hi = (m, hi) if v_acc(m) > v_curve(m) else (lo, m)
    d_p = lo
    # 1/v* is sharp near the flank (width ~ v_end / K_g): a geometric grid resolves it
    d = np.concatenate([[0.0], np.geomspace(1e-6 * min(d_p, v_end / k_g), d_p, n)])
    v = v_end + np.sqrt(2.0 * a_b * d + c * c) - c
    return v_acc(d_p) / a_acc + np.trapezoid(1.0 / v, d)


@settings(max_examples=60, deadline=None, database=None)
@given(
    two_beta=st.floats(1e-4, 10.0), a_acc=st.floats(1e-3, 1e4), a_b=st.floats(1e-3, 1e4),
    v_end=st.floats(1e-8, 1e-2), k_g=st.floats(1e-1, 1e4),
)
def test_crossing_time_matches_the_planned_motion(two_beta, a_acc, a_b, v_end, k_g):
    t = crossing_time(two_beta, a_acc, a_b, v_end, k_g)
    if v_end * v_end >= 2.0 * a_acc * two_beta:
        assert t == pytest.approx(math.sqrt(2.0 * two_beta / a_acc), rel=1e-12)
    else:
        assert t == pytest.approx(_planned_time(two_beta, a_acc, a_b, v_end, k_g), rel=1e-4)


def test_crossing_time_stable_where_the_direct_form_cancels():
    # c = a_b / K_g = 6.6e4 rad/s >> v_end: the direct quadratic in r_p loses 25 % of the time
    args = (1.6571510289565622e-4, 0.01305271643284031, 8687.190588400046, 5.5431129796224866e-05, 0.13153338090178818)
    ref = _planned_time(*args)
    assert _crossing_time_direct(*args) == pytest.approx(1.8918, rel=1e-4)  # what the direct form gave
    assert crossing_time(*args) == pytest.approx(ref, rel=1e-6)
    assert _crossing_time_stable(*args) == crossing_time(*args)


def test_crossing_time_keeps_the_direct_form_for_the_paper_plant():
    # Table 2 plant, |T_m| <= 0.4 N m, 10 kHz: the committed results were computed with the direct form
    args = (0.2, 20.0, 8.5, 1e-5, 2 * math.pi * 1e4 / 80)
    assert crossing_time(*args) == _crossing_time_direct(*args)


def test_crossing_time_weak_actuator_is_pure_acceleration():
    # the torque limit 1e-12 N m once gave "math domain error": the curve is never reached
    a_acc = 1e-12 / 0.02
    t = crossing_time(0.2, a_acc, 0.85e-12 * 25, 1e-5, 785.4)
    assert t == pytest.approx(math.sqrt(2 * 0.2 / a_acc))


def make_scenario(controller, **sim):
    return Scenario("design", paper_table2(), controller, simulation=SimulationConfig(**sim))


def _hybrid(**ctrl):
    base = {"kind": "hybrid-smc", "torque_limit": 0.4, "bounds": paper_table4_bounds()}
    base.update(ctrl)
    return make_scenario(controller=ControllerConfig(**base), duration=0.05)


def test_hybrid_design_tiny_torque_limit_is_finite():
    d = design_hybrid(_hybrid(torque_limit=1e-12))
    assert all(math.isfinite(v) for v in d.as_dict().values() if isinstance(v, float))


@pytest.mark.parametrize(
    "ctrl, expected",
    [
        ({"bounds": CoefficientBounds(0.0403, 16.5, 0.0, 0.05, 0.02121, 25.0, 0.00303)}, "controller.bounds.d_c: hybrid-smc needs"),
        ({"bounds": CoefficientBounds(0.0403, 16.5, 0.00412, 0.05, 0.02121, 25.0, 0.0)}, "controller.bounds.d_b: hybrid-smc needs"),
        ({"bounds": None, "load_torque_max": 0.0}, "controller.load_torque_max: hybrid-smc needs"),
        ({"options": (("torque_margin", 0.0),)}, "controller.design.torque_margin: must be in [0.001, 1]"),
        ({"options": (("creep_speed", 5e-324),)}, "controller.design.creep_speed: must be in [1e-12, 1e+06]"),
        ({"options": (("gap_tolerance", math.inf),)}, "controller.design.gap_tolerance: must be in [0, 10]"),
        ({"sample_rate": 0.0}, "controller.sample_rate: hybrid-smc is a sampled-data design"),
        ({"torque_limit": None}, "controller.torque_limit: hybrid-smc plans"),
    ],
)
def test_hybrid_design_names_the_field(ctrl, expected):
    with pytest.raises(ValueError) as ei:
        design_hybrid(_hybrid(**ctrl))
    assert str(ei.value).startswith(expected), str(ei.value)


def test_pid_design_needs_a_positive_speed_gain():
    sc = make_scenario(
        controller=ControllerConfig(kind="pid", torque_limit=0.4, options=(("speed_bandwidth", 1e-3),)), duration=0.05
    )
    with pytest.raises(ValueError, match=r"^controller\.design\.speed_bandwidth: pid's speed gain K_v"):
        design_pid(sc)
    ok = make_scenario(controller=ControllerConfig(kind="pid", torque_limit=0.4), duration=0.05)
    assert design_pid(ok).K_v > 0


def test_pid_design_key_range():
    sc = make_scenario(controller=ControllerConfig(kind="pid", torque_limit=0.4, options=(("position_factor", 1e300),)))
    with pytest.raises(ValueError, match=r"^controller\.design\.position_factor: must be in \(1, 1e\+06\]"):
        design_pid(sc)


# --- the observer bandwidth against the measurement scatter (issue 20, section 1) -----------------
def _sc(**ov):
    import gearplay

    return gearplay.load_scenario("realistic-test1", overrides=ov)


def test_noise_bandwidth_follows_the_scatter_law():
    from gearplay.control.hybrid_design import SPEED_SCATTER, measurement_scatter, noise_bandwidth

    sc = _sc()
    q_m, q_l = 2 * math.pi / 65536, 2 * math.pi / 262144
    assert measurement_scatter(sc) == pytest.approx(q_m**2 / 12 + 16 * q_l**2 / 12, rel=1e-12)
    assert measurement_scatter(_sc(**{"sensors.load_encoder": False})) == pytest.approx(q_m**2 / 12, rel=1e-12)
    v = measurement_scatter(sc)
    L = noise_bandwidth(sc, 0.01)
    # sigma_y sqrt(h L^3) = v_land / 15
    assert math.sqrt(v * 1e-4 * L**3) == pytest.approx(0.01 / SPEED_SCATTER, rel=1e-12)
    # L ~ h^(-1/3): doubling the rate raises it by 2^(1/3); 4x the counts' step by 4^(2/3)
    assert noise_bandwidth(_sc(**{"controller.sample_rate": 20000.0}), 0.01) == pytest.approx(2 ** (1 / 3) * L, rel=1e-12)
    noisy = _sc(**{"sensors.motor_noise": 1e-3})
    assert noise_bandwidth(noisy, 0.01) < L / 3
    exact = _sc(**{"sensors.motor_counts": 0, "sensors.load_counts": 0})
    assert noise_bandwidth(exact, 0.01) == math.inf


def test_the_built_ins_keep_their_observer_and_coarse_sensing_slows_it():
    sc = _sc()
    ws = 2 * math.pi * 10000.0
    assert design_hybrid(sc).observer_bandwidth == ws / 500  # 142.6 > 125.7: unchanged
    from gearplay.control.hybrid_design import noise_bandwidth

    coarse = _sc(**{"sensors.motor_counts": 16384})
    L = design_hybrid(coarse).observer_bandwidth
    assert L == pytest.approx(noise_bandwidth(coarse, 0.01)) and L < ws / 500
    fast = _sc(**{"controller.sample_rate": 20000.0})
    assert design_hybrid(fast).observer_bandwidth < 2 * math.pi * 20000.0 / 500
    # the key still wins
    assert design_hybrid(_sc(**{"controller.design.observer_bandwidth": 300.0})).observer_bandwidth == 300.0


@pytest.mark.parametrize("ov", [{"controller.sample_rate": 20000.0}, {"sensors.motor_counts": 16384},
                                {"sensors.motor_noise": 2 * math.pi / 65536, "sensors.load_noise": 2 * math.pi / 262144}],
                         ids=["20kHz", "14-bit-motor", "1-count-noise"])
def test_envelope_points_the_scatter_cap_brings_inside_the_targets(ov):
    """Each failed a target with the ws / 500 observer (benchmarks/envelope.py: 20 kHz impact 0.063,
    hf 0.024; 14-bit motor impact 0.17; 1 count of noise hf 0.014)."""
    import gearplay
    from gearplay.results.measures import flatten_metrics

    m = flatten_metrics(gearplay.metrics(gearplay.simulate(_sc(**{"simulation.duration": 30.0, **ov}))))
    assert m["load_tracking.rms_after_5s"] <= 2e-3
    assert m["load_tracking.max_abs_after_5s"] <= 1e-2
    assert m["max_impact_velocity"] <= 0.05
    assert m["motor_torque.hf_rms"] <= 0.025 * 0.4


@pytest.mark.parametrize("ov", [{"sensors.motor_counts": 4096}, {"sensors.load_counts": 16384},
                                {"sensors.motor_noise": 3 * 2 * math.pi / 65536, "sensors.load_noise": 3 * 2 * math.pi / 262144}],
                         ids=["12-bit-motor", "14-bit-load", "3-counts-noise"])
def test_coarse_or_noisy_readings_land_faster_and_meet_every_target(ov):
    """The envelope's coarsest readings. The 2^12-count motor encoder landed at 0.32 rad/s until the contact ramp
    held from the landing sample on (docs/hybrid-smc.md item 13); then its max after 5 s was 0.0129 rad, the
    14-bit load encoder's 0.0134, 3 counts of noise 0.0148 (rms 2.3e-3): the landing crept over the observer's
    uncertain margin (two gap tolerances, 2.7-3.3e-3 rad) at 0.01 rad/s for 0.3 s. The landing speed now follows
    that margin (item 16: 0.02 here; the built-ins' encoders keep 0.01)."""
    import gearplay
    from gearplay.control.hybrid_design import LANDING_SPEED, LANDING_SPEED_MAX
    from gearplay.results.measures import flatten_metrics

    sc = _sc(**{"simulation.duration": 30.0, **ov})
    assert design_hybrid(sc).landing_speed == LANDING_SPEED_MAX
    assert design_hybrid(_sc()).landing_speed == LANDING_SPEED  # realistic-test1's own encoders
    m = flatten_metrics(gearplay.metrics(gearplay.simulate(sc)))
    assert m["load_tracking.rms_after_5s"] <= 2e-3  # measured 6.7e-4 / 6.9e-4 / 7.8e-4
    assert m["load_tracking.max_abs_after_5s"] <= 1e-2  # 4.6e-3 / 4.8e-3 / 5.4e-3
    assert m["max_impact_velocity"] <= 0.05
    assert m["motor_torque.hf_rms"] <= 0.025 * 0.4


def test_the_landing_speed_follows_the_observers_margin():
    from gearplay.control.hybrid_design import MARGIN_CREEP_TIME, MU0_TOLS, gap_tolerance, sensed_landing_speed

    one = _sc(**{"sensors.motor_noise": 2 * math.pi / 65536, "sensors.load_noise": 2 * math.pi / 262144})
    assert sensed_landing_speed(one) == pytest.approx(MU0_TOLS * gap_tolerance(one) / MARGIN_CREEP_TIME)
    assert 0.01 < sensed_landing_speed(one) < 0.02  # one count of noise: 0.0153
    import gearplay

    assert design_hybrid(gearplay.load_scenario("physical-test1")).landing_speed == 0.01  # exact state
    assert design_hybrid(_sc(**{"controller.design.landing_speed": 0.005,
                                "sensors.motor_counts": 4096})).landing_speed == 0.005  # the key still wins


def test_coulomb_friction_at_15_percent_of_the_limit_turns_in_time():
    """The envelope's Coulomb friction at 15 % of the torque limit (breakaway 1.5x): at each reversal of the
    sine the load sticks while T_L_hat still holds its friction of the old direction, and the flank change
    came 0.35 s late (max after 5 s 0.0103 rad against 0.01). The flank is now chosen with that friction
    turned (docs/hybrid-smc.md item 15): max 0.0051, rms 7.2e-4 rad; with the crossing centred on the turn
    (item 17) max 0.0067, rms 9.6e-4 rad."""
    import gearplay
    from gearplay.results.measures import flatten_metrics

    x, tlim, N = 0.15, 0.4, 4.0
    fr = {"plant.motor_coulomb": x * tlim, "plant.load_coulomb": x * N * tlim,
          "plant.motor_static": 1.5 * x * tlim, "plant.load_static": 1.5 * x * N * tlim}
    m = flatten_metrics(gearplay.metrics(gearplay.simulate(_sc(**{"simulation.duration": 30.0, **fr}))))
    assert m["load_tracking.max_abs_after_5s"] <= 0.7e-2
    assert m["load_tracking.rms_after_5s"] <= 1e-3
    assert m["max_impact_velocity"] <= 0.05 and m["motor_torque.hf_rms"] <= 0.025 * 0.4


def test_a_wide_gap_crosses_centred_on_the_sines_turn():
    """The envelope's gap of 0.5 rad: the flank change at each turn of the sine crosses 1 rad (0.73 s
    planned), and started at the turn, the load stood on its friction while the reference left it: max
    after 5 s 0.0112 rad, rms 2.3e-3 (targets 0.01, 2e-3). Started half a crossing before the turn
    (docs/hybrid-smc.md item 17) the reference comes back to the stopped load while the motor crosses:
    max 2.1e-3, rms 5.0e-4 rad."""
    import gearplay
    from gearplay.results.measures import flatten_metrics

    m = flatten_metrics(gearplay.metrics(gearplay.simulate(_sc(**{"simulation.duration": 30.0, "plant.backlash": 0.5}))))
    assert m["load_tracking.max_abs_after_5s"] <= 0.4e-2
    assert m["load_tracking.rms_after_5s"] <= 1e-3
    assert m["max_impact_velocity"] <= 0.05 and m["motor_torque.hf_rms"] <= 0.025 * 0.4


def test_landing_floor_keeps_the_crossing_within_its_stretch_of_bang_bang():
    from gearplay.control.hybrid_design import CROSSING_STRETCH, _landing_floor

    for two_beta, a_acc, a_b in ((0.2, 20.0, 8.5), (0.02, 20.0, 8.5), (1.0, 20.0, 8.5), (0.06, 2.0, 0.5)):
        kb = _landing_floor(two_beta, a_acc, a_b, 1e-5)
        t0 = crossing_time(two_beta, a_acc, a_b, 1e-5, 1e300)
        assert crossing_time(two_beta, a_acc, a_b, 1e-5, kb / 4) <= CROSSING_STRETCH * t0 * (1 + 1e-12)
        # the smallest such: 1 % slower a landing stretches the crossing beyond it
        assert crossing_time(two_beta, a_acc, a_b, 1e-5, 0.99 * kb / 4) > CROSSING_STRETCH * t0
    assert _landing_floor(0.0, 20.0, 8.5, 1e-5) == 0.0


def test_slow_rates_get_the_floors_and_the_built_ins_keep_their_rates():
    """Below about 5 kHz the proportional ws / 200 and ws / 500 are below the floors of the crossing;
    at 10 kHz (every built-in) and above they are not, so nothing there moves."""
    from gearplay.control.hybrid_design import OBSERVER_SETTLE, _landing_floor

    sc = _sc()
    d = design_hybrid(sc)
    ws = 2 * math.pi * 10000.0
    assert (d.gap_bandwidth, d.observer_bandwidth) == (ws / 200, ws / 500)
    floor = _landing_floor(0.2, 20.0, 8.5, 1e-5)
    assert 250 < floor < ws / 200
    slow = design_hybrid(_sc(**{"controller.sample_rate": 1000.0}))
    assert slow.gap_bandwidth == pytest.approx(floor, rel=1e-12)
    assert slow.observer_bandwidth == pytest.approx(1 / (OBSERVER_SETTLE * slow.crossing_time), rel=1e-12)
    # the design keys still win
    keyed = design_hybrid(_sc(**{"controller.sample_rate": 1000.0, "controller.design.gap_bandwidth": 31.0,
                                 "controller.design.observer_bandwidth": 12.0}))
    assert (keyed.gap_bandwidth, keyed.observer_bandwidth) == (31.0, 12.0)


@pytest.mark.parametrize("rate", [1000.0, 2000.0])
def test_envelope_slow_loops_meet_the_targets(rate):
    """1 and 2 kHz failed with the proportional rates (benchmarks/envelope.py: rms 4.4e-3 / 1.8e-3 rad,
    max 0.023 / 0.011 rad); with the crossing's floors they are inside every target."""
    import gearplay
    from gearplay.results.measures import flatten_metrics

    m = flatten_metrics(gearplay.metrics(gearplay.simulate(_sc(**{"simulation.duration": 30.0,
                                                                  "controller.sample_rate": rate}))))
    assert m["load_tracking.rms_after_5s"] <= 2e-3
    assert m["load_tracking.max_abs_after_5s"] <= 1e-2
    assert m["max_impact_velocity"] <= 0.05
    assert m["motor_torque.hf_rms"] <= 0.025 * 0.4


def test_moves_are_profiled_where_the_coast_is_long_against_them():
    from gearplay.control.hybrid_design import MOVE_COAST_SHARE

    p2p = {"reference.kind": "point-to-point", "reference.times": [0.0, 10.0], "reference.values": [0.3, 0.0],
           "reference.transition": 1.0}
    d = design_hybrid(_sc(**p2p))
    assert d.move_profile and d.coast_time >= MOVE_COAST_SHARE * 1.0
    assert not design_hybrid(_sc(**{**p2p, "reference.transition": 10.0})).move_profile  # 0.52 s < 1 s
    assert not design_hybrid(_sc(**{**p2p, "controller.design.step_profile": False})).move_profile
    assert not design_hybrid(_sc()).move_profile  # the sine
    import gearplay

    assert not design_hybrid(gearplay.load_scenario("drive-n10")).move_profile  # 0.047 s against 3 s


@pytest.mark.parametrize("share", [0.3, 0.6, 0.9])
def test_moves_near_the_torque_limit_meet_the_step_targets(share):
    """Quintic 1 s moves needing 30 / 90 % of the torque limit on the rigid pair overshot by 29 / 39 %
    (the flank change mid-move leaves the load coasting at its peak speed); profiled, they meet the
    overshoot, steady-state error and impact targets (docs/robustness.md), and since the rest band
    covers 0.05 beta / N (docs/hybrid-smc.md item 7) the settling one too (90 %: 2.59 -> 1.76 s).
    Since the sensed flank dead band covers the need's scatter (item 12), hf_rms as well
    (30 / 60 / 90 %: 0.0117 / 0.0108 / 0.0100 -> 0.0087 / 0.0094 / 0.0095 N m). With the hold band and the
    landing ramp (items 7, 13): hf_rms 0.0095 / 0.0089 / 0.0090 N m, settling 2.45 / 2.48 / 2.42 s."""
    import gearplay
    from gearplay.results.measures import flatten_metrics

    a = (share * 1.6 - 0.036) / (0.165 + 16 * 0.02)
    A = a / (10 * 3**0.5 / 3)
    sc = _sc(**{"reference.kind": "point-to-point", "reference.times": [0.0, 10.0], "reference.values": [A, 0.0],
                "reference.transition": 1.0, "simulation.duration": 20.0})
    m = gearplay.metrics(gearplay.simulate(sc))
    for st in m["steps"]:
        assert st["overshoot_pct"] <= 5.0
        assert abs(st["steady_state_error"]) <= 2e-3
        assert st["settling_time_2pct"] is not None and st["settling_time_2pct"] <= 2.5  # 1.5 s after the move
    assert m["max_impact_velocity"] <= 0.05
    assert m["motor_torque"]["hf_rms"] <= 0.025 * 0.4


def test_four_moves_are_untouched_by_the_steps_parking():
    """benchmarks/moves.py's four 30 % moves (40 s): item 20's parking (docs/hybrid-smc.md) is for sensed steps
    only (at_flank > 0), but its test d <= at_flank also held with at_flank = 0 wherever the estimate put the
    motor at or past its flank (d clamped to 0), and the moves' hf_rms rose 0.0093 -> 0.0102 N m, beyond 0.01.
    Guarded by at_flank > 0 (the parking and the flank guard) they are the moves of the tree before item 20
    again, bit for bit."""
    from conftest import load_benchmark

    r = load_benchmark("moves").row(0.3, {})
    assert r["hf_rms"] <= 0.025 * 0.4  # measured 0.00933 (0.0102 unguarded); 0.00792 with item 29
    assert r["overshoot_pct"] <= 5.0 and r["settling_s"] <= 2.5 and r["sse_rad"] <= 2e-3 and r["impact"] <= 0.05


def test_the_sensed_flank_dead_band_covers_the_needs_scatter():
    """With a load encoder the dead band is at least NEED_SCATTER times the need's change for the
    observer's speed scatter sigma_y sqrt(h L^3); without one (the load's state is the observer's
    open-loop prediction) and with exact state it is the old rule, bit for bit."""
    import gearplay
    from gearplay.control.hybrid_design import NEED_SCATTER, _landing_kick, speed_scatter

    sc = _sc()
    d = design_hybrid(sc)
    sv = speed_scatter(sc, d.observer_bandwidth)
    assert sv == pytest.approx(5.51e-4, rel=1e-2)  # realistic-test1's 2^18 / 2^20-count encoders at 10 kHz
    assert d.flank_hysteresis == pytest.approx(NEED_SCATTER * _landing_kick(sc.nominal, d.bandwidth, sv))
    assert d.flank_hysteresis > 8.0 * 0.25 * d.load_torque_bound  # the old rule: 1.25e-4 N m
    coarse = design_hybrid(_sc(**{"sensors.load_counts": 2**16}))
    assert coarse.flank_hysteresis > d.flank_hysteresis  # a coarser encoder, a wider band
    assert design_hybrid(_sc(**{"sensors.load_encoder": False})).flank_hysteresis == 0.25 * d.load_torque_bound
    assert design_hybrid(gearplay.load_scenario("physical-test1")).flank_hysteresis == 0.25 * d.load_torque_bound
    assert design_hybrid(_sc(**{"controller.design.flank_hysteresis": 3e-4})).flank_hysteresis == 3e-4


def test_with_a_load_encoder_the_contact_push_is_ramped():
    """The contact law's torque into the flank rises by the full limit in a quarter of the planned
    crossing with a load encoder; exact state and the motor encoder alone have no ramp (bit for bit)."""
    import gearplay
    from gearplay.control.hybrid_design import CONTACT_RAMP_SHARE

    d = design_hybrid(_sc())
    assert d.contact_ramp == pytest.approx(CONTACT_RAMP_SHARE * d.crossing_time)
    assert 0.09 < d.contact_ramp < 0.11  # realistic-test1: 0.0995 s
    assert design_hybrid(_sc(**{"plant.backlash": 0.01})).contact_ramp < 0.4 * d.contact_ramp  # a shorter crossing
    assert design_hybrid(_sc(**{"sensors.load_encoder": False})).contact_ramp == 0.0
    assert design_hybrid(gearplay.load_scenario("physical-test1")).contact_ramp == 0.0
    assert design_hybrid(_sc(**{"controller.design.contact_ramp": 0.02})).contact_ramp == 0.02


def test_teeth_parted_below_the_encoders_resolution_close_softly():
    """realistic-test2's draw 76 of the issue's box (seed 11; the load 19 % heavy, its friction 13 % high):
    in the coast of the 0.75 rad step at 75 s the teeth part by 2e-4 rad (motor side), below the
    observer's 2-count flank tolerance (3.8e-4 rad), and the deceleration's torque step closed them at
    0.058 rad/s. With the push into the flank ramped (docs/hybrid-smc.md item 13): 0.035 rad/s."""
    from dataclasses import replace

    import gearplay
    from gearplay.studies.uncertainty import keep_nominal

    draw = {"load_coulomb": 0.022538250236085484, "load_damping": 0.008039725061700202,
            "load_inertia": 0.19585234846984173, "mesh_stiffness": 4394.275292914338,
            "motor_coulomb": 0.0032634307008463695, "motor_damping": 0.0016323106262925403,
            "motor_inertia": 0.018159612448575068}
    base = gearplay.load_scenario("realistic-test2", {"simulation.duration": 77.0})
    m = gearplay.metrics(gearplay.simulate(replace(keep_nominal(base), plant=base.plant.replace(**draw))))
    late = [abs(i["relative_velocity"]) for i in m["impacts"] if i["time"] > 74.0]
    assert late and max(late) <= 0.05
