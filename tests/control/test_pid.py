"""pid: the cascade baseline's tuning rule, anti-windup and closed loop."""

import math

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.control.packing import pack_controller
from gearplay.control.registry import design_keys
from gearplay.control.pid import DESIGN_DEFAULTS, Q_KI, Q_KV, S_I, design_pid, pid_post_sample
from gearplay.control.pid import law as pid_kernel
from gearplay.results.measures import metrics
from gearplay.model.params import paper_table2
from gearplay.model.reference import pack
from gearplay.scenario.load import load_scenario
from gearplay.sim.run import simulate
from gearplay.layout import LOG_S, LOG_X1D
from conftest import log_record, y_record

DESIGN_KEYS = design_keys()

STEPS = ReferenceConfig(kind="steps", times=(0.0, 15.0, 35.0, 55.0, 75.0), values=(1.0, -2.0, 0.5, -1.5, -0.75))


def scenario(ref=ReferenceConfig(), plant=None, duration=100.0, **ctrl):
    ctrl.setdefault("torque_limit", 0.4)
    c = ControllerConfig(kind="pid", sample_rate=10000.0, **ctrl)
    return Scenario("t", plant or paper_table2(), c, ref, DisturbanceConfig(), SimulationConfig(duration=duration))


def test_tuning_rule_on_the_paper_drive():
    d = design_pid(scenario())
    # t_gap = 2 sqrt(2 beta J_m / T_lim) = 2 sqrt(2 * 0.1 * 0.02 / 0.4) = 0.2 s -> 4 / t_gap = 20 rad/s,
    # below 2 pi f_s / 100 = 628 rad/s
    assert d.speed_bandwidth == pytest.approx(20.0)
    J, B = 0.0303125, 0.0024375
    assert d.K_v == pytest.approx(2 * J * 20.0 - B)  # 1.2100625 N m s/rad
    assert d.K_v == pytest.approx(1.2100625)
    assert d.K_i == pytest.approx(J * 400.0)  # 12.125 N m/rad
    assert d.K_p == pytest.approx(2.0)  # omega_v / 10
    assert not d.step_profile  # sine reference: nothing to shape


def test_tuning_rule_on_drive_n10_and_without_a_torque_limit():
    d = design_pid(load_scenario("drive-n10", {"controller.kind": "pid"}))
    t_gap = 2 * math.sqrt(2 * 0.03 * 0.005 / 2.0)  # 0.02449 s
    wv = 4 / t_gap  # 163.3 rad/s
    assert d.speed_bandwidth == pytest.approx(wv) and d.speed_bandwidth == pytest.approx(163.299, rel=1e-5)
    J, B = 0.005 + 0.8 / 100, 0.001 + 0.02 / 100
    assert d.K_v == pytest.approx(2 * J * wv - B) and d.K_v == pytest.approx(4.24458, rel=1e-5)
    assert d.K_i == pytest.approx(J * wv * wv) and d.K_i == pytest.approx(346.667, rel=1e-5)
    assert d.K_p == pytest.approx(wv / 10)
    # no torque limit: the sample-rate rule alone
    d = design_pid(scenario(torque_limit=None))
    assert d.speed_bandwidth == pytest.approx(2 * math.pi * 10000 / 100)
    # steps get the same torque-feasible profile as hybrid-smc (a_ref = eta T_lim (b_c - |db_c|) / N)
    d = design_pid(scenario(STEPS))
    assert d.step_profile and d.a_ref == pytest.approx(0.85 * 0.4 * (0.5 / 0.0303125) / 4)


def test_design_keys_and_choices():
    assert set(DESIGN_DEFAULTS) <= set(DESIGN_KEYS["pid"])
    d = design_pid(scenario(options=(("position_factor", 4.0), ("speed_bandwidth", 50.0))))
    assert d.speed_bandwidth == 50.0 and d.K_p == pytest.approx(12.5)
    with pytest.raises(ValueError, match="position_factor"):
        design_pid(scenario(options=(("position_factor", 0.5),)))
    with pytest.raises(ValueError, match="torque_limit"):
        design_pid(scenario(STEPS, torque_limit=None))  # a step profile needs a torque to plan with


def test_cascade_law_and_clamping_anti_windup():
    sc = scenario()
    C, CS = pack_controller(sc)
    R, RT, RV = pack(sc.reference)
    d = design_pid(sc)
    W = 2 * math.pi / 50
    x3r, v3r = 2 * math.sin(W), 2 * W * math.cos(W)
    # load 0.01 rad behind, motor 0.05 rad/s slower than N v3r
    x = np.array([4 * x3r, 4 * v3r - 0.05, x3r - 0.01, v3r])
    y, log = y_record(x), log_record()
    u = pid_kernel(C, CS, 1.0, y, 0, R, RT, RV, log)
    ev, x1d = log[LOG_S], log[LOG_X1D]  # pid logs its speed error and the motor reference
    assert x1d == pytest.approx(4 * x3r)
    assert ev == pytest.approx(4 * (v3r + d.K_p * 0.01) - x[1])  # N (v3r + K_p e) - omega_m = 0.13
    assert u == pytest.approx(d.K_v * ev) and abs(u) < 0.4
    # unsaturated sample: I += K_i h e_v (e_v rebuilt from the applied torque)
    pid_post_sample(C, CS, 1.0, y, u, 0)
    assert CS[S_I] == pytest.approx(C[Q_KI] * 1e-4 * ev)
    i1 = CS[S_I]
    # saturated sample: the integrator is frozen
    pid_post_sample(C, CS, 1.0, y, 0.4, 0)
    pid_post_sample(C, CS, 1.0, y, -0.4, 0)
    assert CS[S_I] == i1
    # and it never exceeds the limit
    CS[S_I] = 0.39
    pid_post_sample(C, CS, 1.0, y, 0.399, 0)  # e_v = 0.009 / K_v, large K_i h e_v would pass 0.4
    C[Q_KI] = 1e6
    pid_post_sample(C, CS, 1.0, y, 0.399, 0)
    assert CS[S_I] == pytest.approx(0.4)
    assert C[Q_KV] == pytest.approx(d.K_v)


def test_without_backlash_the_cascade_tracks_tightly():
    # the rule is sound as a linear design: with beta = 0 the loop is linear and tracks the sine
    m = metrics(simulate(scenario(plant=paper_table2(backlash=0.0), duration=30.0)))
    assert m["load_tracking"]["rms_after_5s"] < 1e-6 and m["n_impacts"] == 0  # measured 1.3e-10 rad (100 s)


def test_with_backlash_the_baseline_stays_bounded_but_hits_hard():
    # measured (100 s Test 1): rms 0.0145, max 0.0275 rad after 5 s; ~95 impacts up to 1.25 rad/s
    m = metrics(simulate(scenario()))
    lt = m["load_tracking"]
    assert lt["rms_after_5s"] < 0.05 and lt["max_abs_after_5s"] < 0.1
    assert m["max_impact_velocity"] > 0.1  # the hybrid controller lands below 0.0125 rad/s
