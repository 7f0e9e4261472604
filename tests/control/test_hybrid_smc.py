"""hybrid-smc: the design rule, the kernels, and the targets of docs/hybrid-smc.md.

Targets (Table 2 plant, rigid contact, e = 0, |T_m| <= 0.4 N m, 10 kHz,
T_L = 0.00035 sin(2 pi t / 50), 100 s):

* Test 1 (x3d = 2 sin(2 pi t / 50)): rms error after 5 s <= 0.005 rad, max
  after 5 s <= 0.02 rad, every impact <= 0.02 rad/s, every backlash interval
  after the first <= 0.3 s;
* Test 2 (steps 1, -2, 0.5, -1.5, -0.75 at 0, 15, 35, 55, 75 s): every step
  settles to 2 % in <= 3 s, overshoot <= 5 %, steady-state error <= 0.005 rad,
  every impact <= 0.05 rad/s;
* robustness: true plants drawn in the Table 4 box, Test 1 figures within
  twice the bounds, no run diverges.
"""

import dataclasses
import math

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.control.packing import pack_controller
from gearplay.control.registry import design_keys
from gearplay.control.hybrid_design import DESIGN_DEFAULTS, crossing_time, design_hybrid
from gearplay.control.hybrid_smc import S_TL, hybrid_supervise
from gearplay.control.profile import rest_to_rest
from gearplay.control.hybrid_smc import law as hybrid_kernel
from gearplay.results.measures import metrics
from gearplay.model.params import PlantParams, paper_table2
from gearplay.model.reference import pack
from gearplay.layout import K_BM, K_JM
from gearplay.scenario.load import load_scenario
from gearplay.sim.run import simulate
from conftest import log_record, y_record

DESIGN_KEYS = design_keys()

SINE = ReferenceConfig()
STEPS = ReferenceConfig(kind="steps", times=(0.0, 15.0, 35.0, 55.0, 75.0), values=(1.0, -2.0, 0.5, -1.5, -0.75))
N10 = PlantParams(motor_inertia=0.005, load_inertia=0.8, motor_damping=0.001, load_damping=0.02, gear_ratio=10.0, backlash=0.03)


def scenario(ref=SINE, plant=None, duration=100.0, nominal=None, **ctrl):
    ctrl.setdefault("torque_limit", 0.4)
    c = ControllerConfig(kind="hybrid-smc", sample_rate=10000.0, nominal=nominal, **ctrl)
    return Scenario("t", plant or paper_table2(), c, ref, DisturbanceConfig(), SimulationConfig(duration=duration))


def intervals_after_first(m):
    return [iv["duration"] for iv in m["backlash_intervals"][1:]]


# ----------------------------------------------------------------------------
# design rule, checked against hand-computed values
# ----------------------------------------------------------------------------
def _hand_crossing_time(two_beta, a_acc, a_b, v_end, kg):
    # independent of the module: bisection on the distance balance, and the time
    # on the braking curve dt = dd / v* by a midpoint rule in s = ln(v*)
    # (dd = r dr / a_b with r = sqrt(2 a_b d + c^2) = v* - v_end + c, so
    # dt = r ds / a_b: smooth in s even where v* -> v_end is tiny)
    c = a_b / kg

    def dist(vp):
        r = vp - v_end + c
        return vp * vp / (2 * a_acc) + (r * r - c * c) / (2 * a_b)

    lo, hi = v_end, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if dist(mid) < two_beta else (lo, mid)
    vp = lo
    n = 200000
    s0, s1 = math.log(v_end), math.log(vp)
    sv = s0 + (np.arange(n) + 0.5) * (s1 - s0) / n
    r = np.exp(sv) - v_end + c
    t_curve = float(np.sum(r / a_b) * (s1 - s0) / n)
    return vp / a_acc + t_curve


def test_design_of_the_paper_drive_from_its_parameters():
    d = design_hybrid(scenario())
    # bounds: coeff_rel = 0.5 and |T_L| <= 0.0005 N m (= Table 4)
    assert d.a_acc == pytest.approx(0.4 / 0.02)  # T_lim / J_m = 20 rad/s^2
    assert d.a_b == pytest.approx(0.85 * 0.4 * (50.0 - 25.0))  # eta T_lim (b_bn - |db_b|) = 8.5
    assert d.gap_bandwidth == pytest.approx(2 * math.pi * 10000 / 20)  # K_b = 3141.6 1/s
    assert d.curve_slope == pytest.approx(2 * math.pi * 10000 / 80)  # K_g = K_b / 4
    assert d.landing_speed == 0.01 and d.creep_speed == pytest.approx(1e-5)
    # rigid inertia J = 0.0303125, b_c = 32.9897, |db_c| = 16.4948: a_ref = eta T_lim (b_c - db_c) / N
    assert d.a_ref == pytest.approx(0.85 * 0.4 * (0.5 / 0.0303125) / 4.0, rel=1e-12)
    assert d.a_ref == pytest.approx(1.402062, rel=1e-6)
    tc = _hand_crossing_time(0.2, 20.0, 8.5, 1e-5, 2 * math.pi * 10000 / 80)
    assert tc == pytest.approx(0.27288, abs=2e-5)
    assert d.crossing_time == pytest.approx(tc, rel=1e-6)
    assert d.bandwidth == pytest.approx(1.0 / tc, rel=1e-6)  # omega_b = 1 / t_c = 3.665 1/s
    assert d.preview == d.coast_time == pytest.approx(tc, rel=1e-6)
    assert d.flank_hysteresis == pytest.approx(0.25 * 0.0005)  # the kick term is smaller here
    assert d.small_need == pytest.approx(2 * 0.165 * (0.01 * 0.1 / 4) / tc**2, rel=1e-6)
    assert d.observer_bandwidth == pytest.approx(2 * math.pi * 10000 / 50)
    assert d.observer_alpha == pytest.approx(1 - math.exp(-2 * math.pi / 50))
    assert d.torque == 0.4 and d.step_profile


def test_design_of_drive_n10_from_its_parameters():
    sc = load_scenario("drive-n10")
    assert sc.controller.kind == "hybrid-smc" and sc.controller.options == ()  # no hand tuning
    d = design_hybrid(sc)
    assert d.a_acc == pytest.approx(2.0 / 0.005)  # 400 rad/s^2
    assert d.a_b == pytest.approx(0.85 * 2.0 * (200.0 - 100.0))  # 170 rad/s^2
    J = 0.005 + 0.8 / 100
    assert d.a_ref == pytest.approx(0.85 * 2.0 * (0.5 / J) / 10.0, rel=1e-12)  # 6.538 rad/s^2
    tc = _hand_crossing_time(0.06, 400.0, 170.0, 1e-5, 2 * math.pi * 10000 / 80)
    assert tc == pytest.approx(0.04677, abs=2e-5)
    assert d.crossing_time == pytest.approx(tc, rel=1e-6)
    assert d.bandwidth == pytest.approx(1 / tc, rel=1e-6)  # 21.4 1/s
    assert d.flank_hysteresis == pytest.approx(0.25 * 0.07)  # |T_L| bound of the scenario
    assert d.small_need == pytest.approx(2 * 0.8 * (0.01 * 0.03 / 10) / tc**2, rel=1e-6)


def test_crossing_time_closed_form_matches_an_independent_evaluation():
    for args in ((0.2, 20.0, 8.5, 1e-5, 785.0), (0.06, 400.0, 170.0, 1e-3, 100.0), (1.0, 5.0, 1.0, 0.05, 20.0)):
        assert crossing_time(*args) == pytest.approx(_hand_crossing_time(*args), rel=1e-6)
    assert crossing_time(0.0, 20.0, 8.5, 1e-5, 785.0) == 0.0


def test_design_choices_change_the_design():
    base = design_hybrid(scenario())
    d = design_hybrid(scenario(options=(("bandwidth", 10.0), ("landing_speed", 0.004), ("torque_margin", 0.5))))
    assert d.bandwidth == 10.0 and d.landing_speed == 0.004 and d.creep_speed == pytest.approx(4e-6)
    assert d.a_b == pytest.approx(0.5 / 0.85 * base.a_b) and d.crossing_time > base.crossing_time
    with pytest.raises(ValueError, match="torque_margin"):
        design_hybrid(scenario(options=(("torque_margin", 1.5),)))


def test_design_keys_are_registered_for_the_scenario_loader():
    keys = DESIGN_KEYS["hybrid-smc"]
    assert set(DESIGN_DEFAULTS) <= set(keys)
    sc = load_scenario("drive-n10", {"controller.design.bandwidth": 12.5, "controller.design.step_profile": False})
    d = design_hybrid(sc)
    assert d.bandwidth == 12.5 and d.step_profile is False


def test_needs_a_sample_rate_and_a_torque_to_plan_with():
    with pytest.raises(ValueError, match="torque_limit"):
        pack_controller(scenario(torque_limit=None))
    with pytest.raises(ValueError, match="sample_rate"):
        pack_controller(dataclasses.replace(scenario(), controller=dataclasses.replace(scenario().controller, sample_rate=0.0)))
    d = design_hybrid(scenario(torque_limit=None, options=(("design_torque", 0.4),)))
    assert d.torque == 0.4 and d.a_b == pytest.approx(design_hybrid(scenario()).a_b)


# ----------------------------------------------------------------------------
# kernels
# ----------------------------------------------------------------------------
def test_rest_to_rest_profile():
    a, tc, cd = 1.4, 0.27, 0.04
    x0, x1 = 1.0, -2.0
    ts = np.linspace(0.0, 4.0, 40001)
    prof = np.array([rest_to_rest(x0, x1, t, a, tc, cd, 0.0) for t in ts])
    x, v, acc = prof.T
    assert x[0] == x0 and x[-1] == x1 and v[-1] == 0.0
    assert np.max(np.abs(acc)) == pytest.approx(a)
    # continuous position and speed, acceleration bounded by a; position = integral of speed
    assert np.max(np.abs(np.diff(x))) < 1e-3 and np.max(np.abs(np.diff(v))) < 2e-4
    assert np.allclose(np.cumsum(v[:-1] * np.diff(ts)) + x0, x[1:], atol=5e-4)
    # monotone (no overshoot) and the coast lasts tc with the load's own damping
    assert np.all(np.diff(x) <= 1e-15)
    coast = np.abs(acc) < 0.5 * a
    assert np.sum(coast[(ts > 0.01) & (x != x1)]) * 1e-4 == pytest.approx(tc, abs=2e-4)
    # zero-length step and before the start
    assert rest_to_rest(0.5, 0.5, 1.0, a, tc, cd, 0.0) == (0.5, 0.0, 0.0)
    assert rest_to_rest(0.0, 1.0, -1.0, a, tc, cd, 0.0) == (0.0, 0.0, 0.0)


def test_law_is_a_pure_function_of_its_arguments():
    sc = scenario()
    C, CS = pack_controller(sc)
    R, RT, RV = pack(sc.reference)
    CS[S_TL] = 1e-4  # some observer state (the load-torque estimate)
    before = CS.copy()
    for x in (np.array([0.0, 0.0, 0.0, 0.0]), np.array([0.5, 0.3, 0.1, 0.075]), np.array([0.4, 0.0, 0.075, 0.0])):
        y = y_record(x)
        cm = hybrid_supervise(C, CS, 1.0, y)
        log1, log2 = log_record(), log_record()
        u1 = hybrid_kernel(C, CS, 1.0, y, cm, R, RT, RV, log1)
        u2 = hybrid_kernel(C, CS, 1.0, y, cm, R, RT, RV, log2)
        assert u1 == u2 and abs(u1) <= 0.4 and np.array_equal(log1, log2)
    assert np.array_equal(CS, before)
    # the supervisor reads contact only on a flank with zero relative speed
    assert hybrid_supervise(C, CS, 0.0, y_record([0.4, 0.0, 0.075, 0.0])) == 0  # delta = +beta
    assert hybrid_supervise(C, CS, 0.0, y_record([0.4, 0.01, 0.075, 0.0])) == 1  # moving off
    assert hybrid_supervise(C, CS, 0.0, y_record([0.0, 0.0, 0.0, 0.0])) == 1  # gap open


# ----------------------------------------------------------------------------
# targets on the nominal plant
# ----------------------------------------------------------------------------
def test_test1_targets_on_the_paper_drive():
    m = metrics(simulate(scenario(SINE)))
    lt = m["load_tracking"]
    assert lt["rms_after_5s"] <= 0.005 and lt["max_abs_after_5s"] <= 0.02
    assert m["max_impact_velocity"] <= 0.02
    assert max(intervals_after_first(m)) <= 0.3
    assert m["motor_torque"]["peak_abs"] <= 0.4 + 1e-12
    # regression (measured: rms 1.9e-7, max 2.4e-6 rad, impacts <= 0.0111 rad/s,
    # crossings <= 0.274 s, 7 backlash intervals)
    assert lt["rms_after_5s"] < 2e-6 and lt["max_abs_after_5s"] < 2e-5
    assert m["max_impact_velocity"] < 0.0125
    assert len(m["backlash_intervals"]) <= 10


def test_test2_targets_on_the_paper_drive():
    m = metrics(simulate(scenario(STEPS)))
    steps = m["steps"]
    assert len(steps) == 5
    for s in steps:
        assert s["settling_time_2pct"] is not None and s["settling_time_2pct"] <= 3.0, s
        assert s["overshoot_pct"] <= 5.0, s
        assert s["steady_state_error"] <= 0.005, s
    assert m["max_impact_velocity"] <= 0.05
    # regression (measured: settling <= 2.646 s, overshoot < 0.01 %, sse <= 7.5e-5 rad,
    # impacts <= 0.0113 rad/s, 12 backlash intervals)
    assert max(s["settling_time_2pct"] for s in steps) < 2.7
    assert max(s["steady_state_error"] for s in steps) < 5e-4
    assert m["max_impact_velocity"] < 0.0125
    assert len(m["backlash_intervals"]) <= 16


def test_drive_n10_bounded_tracking_and_soft_landings():
    sc = load_scenario("drive-n10")
    m = metrics(simulate(sc))
    lt = m["load_tracking"]
    # measured: rms 2e-6, max 2.4e-5 rad on 1.5 rad moves; impacts <= 0.0106 rad/s
    assert lt["max_abs"] < 1e-3 and lt["rms"] < 1e-4
    assert m["max_impact_velocity"] <= 2 * design_hybrid(sc).landing_speed
    assert all(s["settling_time_2pct"] is not None and s["settling_time_2pct"] <= 3.0 for s in m["steps"])
    assert max(intervals_after_first(m)) < 0.2


# ----------------------------------------------------------------------------
# robustness: true plants inside the Table 4 box
# ----------------------------------------------------------------------------
def table4_box_draws(n, seed=0, rel=0.5):
    """True plants: J_m, J_l, B_m, B_l uniform in +/- rel, kept only if every model
    coefficient (a_c, b_c, a_1, a_2, b_b) stays within +/- rel of nominal (Table 4)."""
    rng = np.random.default_rng(seed)
    nom = paper_table2()
    out = []
    while len(out) < n:
        f = rng.uniform(1 - rel, 1 + rel, 4)
        p = nom.replace(motor_inertia=nom.motor_inertia * f[0], load_inertia=nom.load_inertia * f[1],
                        motor_damping=nom.motor_damping * f[2], load_damping=nom.load_damping * f[3])
        if all(abs(getattr(p, k) / getattr(nom, k) - 1) <= rel for k in ("a_c", "b_c", "a_1", "a_2", "b_b")):
            out.append(p)
    return out


def _robust_test1(n):
    from gearplay.studies.batch import RunError, simulate_batch

    scs = [scenario(SINE, plant=p, nominal=paper_table2()) for p in table4_box_draws(n)]

    def fig(r):
        m = metrics(r)
        return (m["load_tracking"]["rms_after_5s"], m["load_tracking"]["max_abs_after_5s"],
                m["max_impact_velocity"], max(intervals_after_first(m)))

    res = simulate_batch(scs, metrics_fn=fig)
    assert not [r for r in res if isinstance(r, RunError)]
    a = np.array(res)
    assert np.all(a[:, 0] <= 2 * 0.005) and np.all(a[:, 1] <= 2 * 0.02)
    assert np.all(a[:, 2] <= 2 * 0.02) and np.all(a[:, 3] <= 2 * 0.3)
    return a


def test_table4_box_draws_are_inside_the_box_and_spread():
    ps = table4_box_draws(50)
    jm = np.array([p.motor_inertia / 0.02 for p in ps])
    assert jm.min() >= 1 / 1.5 - 1e-12 and jm.max() <= 1.5 and jm.max() - jm.min() > 0.5


def test_robustness_10_draws():
    a = _robust_test1(10)
    # measured over these draws: rms <= 1.9e-6, max <= 1.7e-5 rad, impacts <= 0.0123 rad/s
    assert a[:, 0].max() < 1e-4 and a[:, 2].max() < 0.015


@pytest.mark.slow
def test_robustness_200_draws():
    a = _robust_test1(200)
    # measured: rms <= 1.9e-6, max <= 1.7e-5 rad, impacts <= 0.0123 rad/s, intervals <= 0.543 s
    assert a[:, 0].max() < 1e-4 and a[:, 2].max() < 0.015


def test_the_estimator_identifies_the_motors_coulomb_friction():
    """The free-motor RLS (docs/hybrid-smc.md item 11) recovers inertia, damping and Coulomb errors of
    a motor y = theta_J w' + theta_B w + theta_F sat(w / v_land) from noisy samples at random speeds;
    with no friction in the model it identifies none (theta_F stays 0)."""
    from gearplay.control.hybrid_smc import H_FCM, H_VMAX, S_DM, S_TB, S_TF, S_TJ, _rls_update

    sc = load_scenario("elastic-drive-n10")
    C, CS = pack_controller(sc)
    true = (4e-4, 2e-4, 0.01)  # J 8 % heavy, B 20 % high, F_c,m 20 % high (0.05 in the model)
    rng = np.random.default_rng(3)
    for _ in range(4000):
        w = rng.uniform(-20.0, 20.0)
        wd = rng.uniform(-400.0, 400.0)
        fs = max(-1.0, min(1.0, w / C[H_VMAX]))
        y = true[0] * wd + true[1] * w + true[2] * fs + rng.normal(0.0, 1e-4)
        _rls_update(C, CS, y, wd, w, fs, C[K_JM], C[K_BM], 0.1)
    assert C[H_FCM] == 0.05
    assert CS[S_TJ] == pytest.approx(true[0], rel=0.02)
    assert CS[S_TB] == pytest.approx(true[1], rel=0.1)
    assert CS[S_TF] == pytest.approx(true[2], rel=0.05)
    assert abs(CS[S_DM]) < 1e-3
    C0, CS0 = pack_controller(load_scenario("drive-n10"))  # no friction in the model
    for _ in range(200):
        w, wd = rng.uniform(-20.0, 20.0), rng.uniform(-400.0, 400.0)
        _rls_update(C0, CS0, 0.02 * np.sign(w), wd, w, max(-1.0, min(1.0, w / C0[H_VMAX])), C0[K_JM], C0[K_BM], 0.1)
    assert CS0[S_TF] == 0.0
