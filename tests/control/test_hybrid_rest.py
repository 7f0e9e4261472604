"""hybrid-smc with steps: the rest and hold bands, the move that begins from rest, the first step's wait,
the motor parked by its flank, the landing at the observer floor.

docs/hybrid-smc.md items 7, 18, 19, 20 and 21; the envelope with steps in docs/robustness.md. The runs
here are the envelope's points that these changes brought inside the step targets (each fails on the
tree before them): the gap of 0.5 rad, Coulomb friction at 5 % of the torque limit, a 20 kHz loop.
"""

from __future__ import annotations

import pytest

from conftest import load_benchmark

import gearplay
import numpy as np

from gearplay.control.hybrid_design import MU0_TOLS, crossing_time, design_hybrid, gap_tolerance
from gearplay.control.hybrid_plans import HOLD_BAND, HOLD_SHARE, REST_BAND, REST_SHARE, rest_bands

TLIM = 0.4  # the realistic built-ins' torque limit [N m]
#: when each shaped step comes to rest, counted as the envelope counts it (from the step, without the first
#: step's wait: the wait counts against the target)
_rest_times = load_benchmark("envelope")._rest_times


def _steps(**ov):
    return gearplay.load_scenario("realistic-test2", overrides=ov)


def test_the_bands_scale_with_the_gap_and_stay_inside_the_rest_tolerance():
    # the Table 2 drive (beta / N = 0.025 rad): the beta-scaled bands, bit for bit
    assert rest_bands(0.1, 4.0, 2e-3) == (REST_BAND * 0.1, HOLD_BAND * 0.1)
    assert rest_bands(0.01, 4.0, 2e-3) == (REST_BAND * 0.01, HOLD_BAND * 0.01)
    # a wide gap: 5/8 and 7/8 of the tolerance (load side), motor side
    assert rest_bands(0.5, 4.0, 2e-3) == (REST_SHARE * 2e-3 * 4.0, HOLD_SHARE * 2e-3 * 4.0)
    rest, hold = rest_bands(0.5, 4.0, 1e-3)
    assert hold / 4.0 < 1e-3 and rest < hold
    assert design_hybrid(_steps(**{"plant.backlash": 0.3})).rest_bands == rest_bands(0.3, 4.0, 2e-3)
    d = design_hybrid(_steps(**{"controller.design.rest_tolerance": 5e-4}))
    assert d.rest_bands == (REST_SHARE * 5e-4 * 4.0, HOLD_SHARE * 5e-4 * 4.0)


def test_a_bad_rest_tolerance_is_a_one_line_error():
    with pytest.raises(ValueError, match=r"^controller.design.rest_tolerance: must be in"):
        _steps(**{"controller.design.rest_tolerance": -1.0})


def test_the_first_step_waits_for_its_crossing_only_with_measured_feedback():
    sc = _steps()
    d = design_hybrid(sc)
    beta = sc.nominal.backlash  # the teeth start centred: half the play to the driving flank
    assert d.start_delay == crossing_time(beta, d.a_acc, d.a_b, d.creep_speed, d.curve_slope) > 0.0
    assert design_hybrid(gearplay.load_scenario("physical-test2", overrides={"controller.kind": "hybrid-smc"})).start_delay == 0.0
    assert design_hybrid(gearplay.load_scenario("realistic-test1")).start_delay == 0.0  # a sine
    # the teeth already on the flank that drives the first step (+1 rad): no wait; on the other one: the whole play
    assert design_hybrid(_steps(**{"simulation.initial_state": [beta, 0.0, 0.0, 0.0]})).start_delay == 0.0
    far = design_hybrid(_steps(**{"simulation.initial_state": [-beta, 0.0, 0.0, 0.0]}))
    assert far.start_delay == pytest.approx(crossing_time(2 * beta, d.a_acc, d.a_b, d.creep_speed, d.curve_slope), rel=1e-12)
    assert design_hybrid(_steps(**{"controller.design.step_profile": False})).start_delay == 0.0


def test_a_wide_gap_steps_settle_and_rest_within_the_targets():
    """beta = 0.5 rad, the first two steps: the first (from the centre of the gap) settled 3.32 s after its
    profile came to rest while the profile ran ahead of the crossing, and the second left the load 4.1e-3 rad
    off inside the old hold band (0.07 beta / N = 8.75e-3 rad). With the wait and the bands capped by the rest
    tolerance: 0.43 s (the wait included) and 9e-5 rad."""
    sc = _steps(**{"plant.backlash": 0.5, "simulation.duration": 34.0})
    m = gearplay.metrics(gearplay.simulate(sc))
    for s, rest in zip(m["steps"], _rest_times(sc)):
        assert s["settling_time_2pct"] - rest <= 1.5
        assert s["steady_state_error"] <= 2e-3 and s["overshoot_pct"] <= 5.0
    assert m["max_impact_velocity"] <= 0.05


def test_a_move_from_rest_on_friction_crosses_before_it_starts():
    """Coulomb friction at 5 % of the limit: before the step at 75 s the load stood 1.6e-3 rad short on the
    flank the next move does not drive on; the observer's T_L_hat was the friction's reaction to the hold
    torque, so the preview's need never reached the dead band and the crossing began at the step: the load
    started 0.4 s late and stopped 0.32 rad short (settled 2.11 s after its profile's rest). The move ahead
    now chooses the flank two planned crossings before it begins: -0.11 s."""
    fr = 0.05
    sc = _steps(**{"plant.motor_coulomb": fr * TLIM, "plant.load_coulomb": fr * 4 * TLIM,
                   "plant.motor_static": 1.5 * fr * TLIM, "plant.load_static": 1.5 * fr * 4 * TLIM})
    m = gearplay.metrics(gearplay.simulate(sc))
    for s, rest in zip(m["steps"], _rest_times(sc)):
        assert s["settling_time_2pct"] - rest <= 1.5
        assert s["steady_state_error"] <= 2e-3 and s["overshoot_pct"] <= 5.0
    assert m["max_impact_velocity"] <= 0.05 and m["motor_torque"]["hf_rms"] <= 0.025 * TLIM


def test_the_parking_distance_is_two_observer_margins_sensed_steps_only():
    sc = _steps()
    assert design_hybrid(sc).at_flank == 2.0 * MU0_TOLS * gap_tolerance(sc) > 0.0
    assert design_hybrid(gearplay.load_scenario("realistic-test1")).at_flank == 0.0  # a sine: unchanged
    exact = gearplay.load_scenario("physical-test2", overrides={"controller.kind": "hybrid-smc"})
    assert design_hybrid(exact).at_flank == 0.0  # exact state: no parking, no guard (bit for bit as before)


def test_a_motor_by_its_flank_at_rest_is_parked_not_turned_around():
    """A 20 kHz loop, the first step's rest (15-35 s): the landing stopped at the observer's margin
    (4e-4 rad short of the flank), crept on at 3e-4 rad/s estimated while its friction held it, broke away
    and slipped back and forth, and a scatter of the relative-speed estimate past v_land / 2 read as a
    heading for the other flank: a full-torque crossing every 0.43 s of the rest (hf_rms 0.021 N m). Now
    the motor parks there: no crossing between the landing after the step and the move ahead of the next."""
    sc = _steps(**{"controller.sample_rate": 20000.0, "simulation.duration": 34.0})
    r = gearplay.simulate(sc)
    t = r.t
    N, beta = sc.plant.gear_ratio, sc.plant.backlash
    gap = r.theta_m - N * r.theta_l
    w = (t >= 19.0) & (t <= 34.0)
    assert np.all(gap[w] < -0.9 * beta) or np.all(gap[w] > 0.9 * beta)  # on one flank all through the rest
    assert gearplay.metrics(r)["motor_torque"]["hf_rms"] <= 0.025 * TLIM


def test_a_landing_at_the_observer_floor_does_not_hover_while_the_braking_is_due():
    """Three counts of encoder noise, the step at 75 s (docs/hybrid-smc.md item 21): the landing on the
    braking flank at the coast's end reached the observer's floor (2 v_land h) with the teeth still 3-4e-3 rad
    apart, and the matched landing speed of a load that lags its profile was the creep speed: the motor hovered
    0.45 s short of the flank while the deceleration began, and the load overshot 11.3 %. Now it lands at
    v_land / 2 there: 1.57 % (the first step 4.84 -> 1.57 %)."""
    from dataclasses import replace

    env = load_benchmark("envelope")
    sc = env._scenario(env.BASE, env._noise(3.0), True, "steps")  # the envelope's noise point, 78 s of it
    m = gearplay.metrics(gearplay.simulate(sc.replace(simulation=replace(sc.simulation, duration=78.0))))
    assert max(s["overshoot_pct"] for s in m["steps"]) <= 5.0  # measured 1.57 (11.3 before)
    assert m["max_impact_velocity"] <= 0.05


@pytest.mark.parametrize("ov, what", [({"controller.sample_rate": 20000.0, "simulation.duration": 77.0}, "impact"),
                                      ({"plant.backlash": 0.3, "simulation.duration": 75.0}, "hf")])
def test_the_floor_landing_brings_20_khz_and_the_03_rad_gap_inside(ov, what):
    """The same change at 20 kHz (the landing at 76.02 s met the braking flank at 0.0515 rad/s; now the worst
    after 75 s is 0.0175) and with a gap of 0.3 rad (the step at 55 s stopped 2.58e-3 rad short, beyond the hold
    band, and the motor hunted between contact and free flight until 75 s: 91 impacts, hf_rms 0.037 N m after
    57 s; now it stops 1.21e-3 rad short and rests: 24 impacts, 0.0068 N m)."""
    from gearplay.results.highpass import hf_rms

    r = gearplay.simulate(_steps(**ov))
    if what == "impact":
        late = [abs(e["relative_velocity"]) for e in r.events if e["type"] == "impact" and e["time"] > 75.0]
        assert late and max(late) <= 0.05  # measured 0.0175 (0.0515 before)
    else:
        w = r.t >= 57.0
        assert hf_rms(r.torque[w], 1.0 / (r.t[1] - r.t[0])) <= 0.025 * TLIM  # measured 0.0068 (0.037 before)


def test_a_resting_load_is_pushed_only_toward_its_target():
    """docs/hybrid-smc.md item 23, the rule alone: beyond the rest band, at a resting reference, the flank is the one
    toward the target and a need that points away from it is set to 0; one that points toward it, a load inside the rest band,
    a load arriving faster than its friction stops it, and a drive whose |T_L| bound exceeds its friction are
    left alone."""
    from gearplay.control.hybrid_smc import _toward_target
    from gearplay.control.registry import spec_of
    from gearplay.control.hybrid_slots import H_REST, H_TLMAX
    from gearplay.layout import PR_CFRIC, XH_MODE
    from gearplay.sim.packing import packed

    sc = _steps()
    pk = packed(sc, spec_of("hybrid-smc"))
    R, C = pk[2], pk[5]
    N, Jl = sc.nominal.gear_ratio, sc.nominal.load_inertia
    fc = Jl * C[PR_CFRIC]
    assert fc > C[H_TLMAX] > 0.0
    el = 2.0 * C[H_REST] / N  # past the target by twice the rest band (load side)
    still = np.zeros(8)
    assert _toward_target(C, R, still, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.0, 0.0, -1.0)  # away from the target: kept out
    assert _toward_target(C, R, still, el, -0.01, 0.02, Jl, N, 0.0, 0.0) == (-0.01, 0.0, -1.0)
    assert _toward_target(C, R, still, -el, 0.01, -0.02, Jl, N, 0.0, 0.0) == (0.01, 0.0, 1.0)
    assert _toward_target(C, R, still, 0.5 * C[H_REST] / N, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.01, 0.02, 0.0)  # in the rest band
    fast = still.copy()
    fast[3] = -1.01 * np.sqrt(2.0 * fc * el / Jl)  # arriving: friction alone does not stop it short
    assert _toward_target(C, R, fast, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.01, 0.02, 0.0)
    fast[3] *= 0.98
    assert _toward_target(C, R, fast, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.0, 0.0, -1.0)
    C2 = C.copy()
    C2[H_TLMAX] = 1.01 * fc  # an external torque that friction may not hold
    assert _toward_target(C2, R, still, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.01, 0.02, 0.0)
    # a moving reference, a move ahead (item 18), measured feedback on a sine (at_flank = 0): no rule
    assert _toward_target(C, R, still, el, 0.01, 0.02, Jl, N, 0.1, 0.0) == (0.01, 0.02, 0.0)
    assert _toward_target(C, R, still, el, 0.01, 0.02, Jl, N, 0.0, 1.0) == (0.01, 0.02, 0.0)
    pk = packed(gearplay.load_scenario("realistic-test1"), spec_of("hybrid-smc"))
    sine, Rs = pk[5], pk[2]
    assert _toward_target(sine, Rs, still, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.01, 0.02, 0.0)
    # a sensed point-to-point move at rest (item 29): the rule; the same move with exact state (mode NaN): none
    mv = gearplay.load_scenario("realistic-test1", overrides={"reference.kind": "point-to-point", "reference.times": [0.0],
                                                               "reference.values": [0.5], "reference.transition": 1.0})
    pk = packed(mv, spec_of("hybrid-smc"))
    Cm, Rm = pk[5], pk[2]
    assert _toward_target(Cm, Rm, still, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.0, 0.0, -1.0)
    exact = still.copy()
    exact[XH_MODE] = np.nan
    assert _toward_target(Cm, Rm, exact, el, 0.01, 0.02, Jl, N, 0.0, 0.0) == (0.01, 0.02, 0.0)


def test_a_coarse_motor_encoder_rest_is_not_hunted():
    """The envelope's 2^12-count motor encoder, the first rest (5-15 s): the load stopped 3.2e-3 rad past its
    target, beyond the hold band; the push back broke it loose, and the disturbance estimate's transient (static
    -> Coulomb friction, the mesh unloading) turned the need's sign: a full-torque crossing to the other flank and
    back, again and again (22 impacts after 5 s, hf_rms 0.049 N m over 5-15 s). Now only the push toward the
    target decides: measured 0 impacts after 5 s, hf_rms 0.0050 N m, the step's steady-state error
    1.9e-3 -> 2.1e-4 rad."""
    from dataclasses import replace

    from gearplay.results.highpass import hf_rms

    env = load_benchmark("envelope")
    sc = env._scenario(env.BASE, {"sensors.motor_counts": 2**12}, True, "steps")
    r = gearplay.simulate(sc.replace(simulation=replace(sc.simulation, duration=15.0)))
    w = r.t >= 5.0
    assert hf_rms(r.torque[w], 1.0 / (r.t[1] - r.t[0])) <= 0.025 * TLIM  # measured 0.0050 (0.049 before)
    assert sum(1 for e in r.events if e["type"] == "impact" and e["time"] > 5.0) <= 2  # measured 0 (22 before)
    assert gearplay.metrics(r)["steps"][0]["steady_state_error"] <= 1e-3  # measured 2.1e-4 (1.9e-3 before)


def test_an_infeasible_move_at_rest_is_pushed_back_only_toward_its_target():
    """docs/hybrid-smc.md item 29: benchmarks/moves.py's 120 % moves (infeasible: the fastest feasible profile). The load
    overshot by 5.5e-3 rad and was still sliding on its friction; the need for braking it, the contact law's
    deceleration less the friction's, crossed zero as friction did the work, and the law crossed to the other flank and
    back (+-0.4 N m for 3-20 ms at a time): hf_rms 0.0126 N m against 0.01. Item 23's rule, now also for sensed
    profiled moves: 0.00754 N m (0.0079 / 0.0071 / 0.0098 at 30 / 60 / 90 %)."""
    r = load_benchmark("moves").row(1.2, {})
    assert r["hf_rms"] <= 0.9e-2
    assert r["overshoot_pct"] <= 5.0 and r["settling_s"] <= 2.5 and r["sse_rad"] <= 2e-3 and r["impact"] <= 0.05
