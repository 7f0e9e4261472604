"""The compiled engines against the independent scipy path (gearplay.sim.scipy_engine).

Paper's Test 1 (sine) and Test 2 (steps), both contact models, both
readings, sampled-data and continuous control; plus the reference engine's
own checks (bounces, grazes, beta = 0, user controllers, event budget).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.sim.scipy_engine import simulate_reference
from gearplay.results.result import SimulationError
from gearplay.sim.run import simulate
from conftest import log_record, y_record
from gearplay.layout import LOG_S, LOG_X1D

TEST1 = ReferenceConfig()  # x3d = 2 sin(2 pi t / 50)
TEST2 = ReferenceConfig(kind="steps", times=(0, 15, 35, 55, 75), values=(1, -2, 0.5, -1.5, -0.75))
# a fast reference (reversals every second) with a strong load torque: separations, both flanks
FAST = ReferenceConfig(amplitude=0.5, period=2.0)
FAST_LOAD = DisturbanceConfig(amplitude=0.01, period=1.3)


def _paper(reference, contact, reading, rate, duration, restitution=0.0, disturbance=None, **sim):
    return Scenario(
        "cross-check",
        paper_table2(contact=contact, restitution=restitution),
        ControllerConfig(reading=reading, sample_rate=rate, bounds=paper_table4_bounds()),
        reference=reference,
        disturbance=disturbance or DisturbanceConfig(),
        simulation=SimulationConfig(duration=duration, output_rate=1000.0, max_events=5000, **sim),
    )


def assert_same_run(a, b, *, t_tol, rtol, atol, v_atol=1e-8):
    """Same event sequence, event times within t_tol, states within rtol (or atol)."""
    ea, eb = a.events_raw, b.events_raw
    assert [e["type"] for e in a.events] == [e["type"] for e in b.events]
    np.testing.assert_array_equal(ea[:, 2], eb[:, 2])  # sides
    np.testing.assert_array_equal(ea[:, 5], eb[:, 5])  # bounced
    np.testing.assert_allclose(ea[:, 0], eb[:, 0], rtol=0, atol=t_tol)
    # v_rel: the compiled engine locates an impact at its rounding guard g, late by g/v; for the
    # 3.5e-6 rad/s re-impact of the rigid model that is 2e-10 s and 1.3e-9 rad/s (rel 4e-4)
    np.testing.assert_allclose(ea[:, 3], eb[:, 3], rtol=1e-6, atol=v_atol)
    np.testing.assert_allclose(ea[:, 4], eb[:, 4], rtol=1e-6, atol=1e-12)  # energy lost
    assert a.data.shape == b.data.shape
    np.testing.assert_allclose(a.t, b.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.x, b.x, rtol=rtol, atol=atol)
    np.testing.assert_array_equal(a.plant_mode, b.plant_mode)
    np.testing.assert_array_equal(a.controller_mode, b.controller_mode)
    np.testing.assert_allclose(a.torque, b.torque, rtol=rtol, atol=atol)
    for col in ("x1d", "x3d", "T_L"):
        np.testing.assert_allclose(getattr(a, col), getattr(b, col), rtol=1e-12, atol=1e-15)


def _max_diffs(a, b):
    dt = np.abs(a.event_times() - b.event_times()).max() if len(a.events_raw) else 0.0
    return dt, np.abs(a.x - b.x).max()


# ----------------------------------------------------------------------------
# the paper's tests, sampled-data control
# ----------------------------------------------------------------------------
def _pairwise(cases, default):
    """``cases`` as pytest params, those not in ``default`` marked slow: the default set keeps a
    covering array (every pair of two factors' values once), ``-m slow`` runs the rest of the product."""
    return [c if c in default else pytest.param(*c, marks=pytest.mark.slow) for c in cases]


@pytest.mark.parametrize("test,reading,contact", _pairwise(
    [(t, r, c) for t in ("test1", "test2") for r in ("literal", "corrected") for c in ("paper", "rigid")],
    {("test1", "literal", "paper"), ("test1", "corrected", "rigid"), ("test2", "literal", "rigid"),
     ("test2", "corrected", "paper")}))
def test_paper_tests_sampled(test, reading, contact):
    """Test 1 / Test 2. Literal: 0.5 s, through the re-contact impact at ~0.316 s (10 kHz, the default
    rate); corrected: 2 s, no event in the first seconds (2 kHz keeps the scipy path quick)."""
    rate = 10000.0 if reading == "literal" else 2000.0
    sc = _paper(TEST1 if test == "test1" else TEST2, contact, reading, rate, 0.5 if reading == "literal" else 2.0)
    a = simulate(sc)
    b = simulate(sc, engine="reference")
    if reading == "literal":
        assert a.event_times("impact").size >= 1
    # measured: event times agree to ~1e-14 s (3e-12 for the 3.5e-6 rad/s re-impact of the rigid
    # model), states to ~1e-13; asserted far tighter than the 1e-6 the project asks for
    assert_same_run(a, b, t_tol=1e-9, rtol=1e-9, atol=1e-11)


@pytest.mark.parametrize("contact,restitution", _pairwise(
    [(c, e) for c in ("paper", "rigid") for e in (0.0, 0.5)], {("paper", 0.0), ("rigid", 0.5)}))
def test_fast_reference_with_separations_sampled(contact, restitution):
    """Reversals every second and a strong load torque: contacts, separations, impacts on both flanks."""
    sc = _paper(FAST, contact, "literal", 2000.0, 3.0, restitution=restitution, disturbance=FAST_LOAD)
    a = simulate(sc)
    b = simulate(sc, engine="reference")
    kinds = {e["type"] for e in a.events}
    sides = {e["side"] for e in a.events}
    assert "impact" in kinds and sides == {1, -1}
    if restitution == 0.0:
        assert {"contact", "separation"} <= kinds
    assert_same_run(a, b, t_tol=1e-9, rtol=1e-9, atol=1e-11)


# ----------------------------------------------------------------------------
# continuous control (the compiled DOPRI5 loop)
# ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "test,reading,contact",
    [
        ("test1", "literal", "paper"),
        ("test1", "literal", "rigid"),
        ("test1", "corrected", "paper"),
        ("test1", "corrected", "rigid"),
        ("test2", "literal", "paper"),
        ("test2", "literal", "rigid"),
        ("test2", "corrected", "paper"),
        ("test2", "corrected", "rigid"),
    ],
)
def test_paper_tests_continuous(test, reading, contact):
    """5 s, controller inside the right-hand side (the paper's setting); compiled at rtol 1e-12."""
    sc = _paper(TEST1 if test == "test1" else TEST2, contact, reading, 0.0, 5.0, rtol=1e-12, atol=1e-14)
    a = simulate(sc)
    b = simulate(sc, engine="reference")
    # the supervisor is also checked at each located plant event, so the ~2 ns contact-law
    # window before an impact is seen by both engines
    assert_same_run(a, b, t_tol=1e-6, rtol=1e-6, atol=1e-9)


def test_continuous_supervisor_decision_matches_the_state():
    """In continuous control the recorded law is the supervisor's decision at every output row."""
    from gearplay.control.paper_smc import supervise
    from gearplay.sim.packing import packed as _packed

    sc = _paper(FAST, "rigid", "literal", 0.0, 0.3696, disturbance=FAST_LOAD, rtol=1e-12, atol=1e-14)
    sc = sc.replace(simulation=SimulationConfig(duration=0.3696, output_rate=1e5, max_events=5000))
    _, _, _, _, _, C, CS, _ = _packed(sc)
    b = simulate(sc, engine="reference")
    dec = np.array([supervise(C, CS, t, y_record(x)) for t, x in zip(b.t, b.x)])
    # the gap enters the band before the closure at ~0.3694: the contact-mode law runs there
    assert np.any((b.controller_mode == 0) & (b.t > 0.3694))
    assert np.count_nonzero(dec != b.controller_mode) == 0


def test_continuous_band_visits_event_sequence():
    """The gap hovers at the edge of the contact-law band after a separation: both engines see
    the same events (no spurious impact) and the same event times."""
    sc = _paper(FAST, "rigid", "literal", 0.0, 0.45, disturbance=FAST_LOAD, rtol=1e-12, atol=1e-14)
    a = simulate(sc)
    b = simulate(sc, engine="reference")
    assert [e["type"] for e in a.events] == [e["type"] for e in b.events] == ["impact", "contact", "separation"]
    np.testing.assert_allclose([e["time"] for e in a.events], [e["time"] for e in b.events], atol=1e-6)


@pytest.mark.xfail(
    strict=True,
    reason="continuous.py: after the separation at 0.3682 s the gap hovers at the edge of the band "
    "beta - gap_tolerance, entering it for microseconds at a time (the contact law then pulls it out). "
    "With the supervisor probed at the gap's extrema the event sequence now matches the reference, "
    "but band decisions taken ~ns apart by the two integrators leave state differences of ~6e-9 rad "
    "(2.8e-6 relative on values of 2e-3), above the 1e-6 / 1e-9 asked for",
)
def test_continuous_band_visits_without_impact():
    sc = _paper(FAST, "rigid", "literal", 0.0, 0.45, disturbance=FAST_LOAD, rtol=1e-12, atol=1e-14)
    a = simulate(sc)
    b = simulate(sc, engine="reference")
    assert [e["type"] for e in b.events] == ["impact", "contact", "separation"]
    assert_same_run(a, b, t_tol=1e-6, rtol=1e-6, atol=1e-9)


def test_continuous_chattering_supervisor_is_reported():
    """Literal reading, paper contact model: at a reversal the contact law drives omega_m > 0 and the
    backlash law drives it back (a sliding regime of the switching rule): the scipy path stops with
    an error naming the time instead of spinning."""
    sc = _paper(FAST, "paper", "literal", 0.0, 3.0, disturbance=FAST_LOAD, rtol=1e-12, atol=1e-14)
    with pytest.raises(SimulationError, match=r"t = 1\.4997\d* s: the controller's supervisor chatters"):
        simulate_reference(sc)


# ----------------------------------------------------------------------------
# user-defined controllers (the Controller protocol)
# ----------------------------------------------------------------------------
class _PackedAsObject:
    """The paper's SMC through the plain-Python protocol (mode / torque), to check that path."""

    def __init__(self, sc):
        from gearplay.control.paper_smc import law, supervise
        from gearplay.sim.packing import packed as _packed

        _, _, self.R, self.RT, self.RV, self.C, self.CS, _ = _packed(sc)
        self._law, self._sup = law, supervise
        self.calls = 0

    def mode(self, t, x):
        return self._sup(self.C, self.CS, t, y_record(x))

    def torque(self, t, x, mode):
        self.calls += 1
        log = log_record()
        u = self._law(self.C, self.CS, t, y_record(x), mode, self.R, self.RT, self.RV, log)
        return u, log[LOG_S], log[LOG_X1D]


def test_user_controller_sampled_is_the_packed_path():
    sc = _paper(TEST1, "rigid", "literal", 2000.0, 0.5)
    obj = _PackedAsObject(sc)
    a = simulate_reference(sc)
    b = simulate_reference(sc, controller=obj)
    assert obj.calls >= 1000
    np.testing.assert_array_equal(a.data, b.data)
    np.testing.assert_array_equal(a.events_raw, b.events_raw)


def test_user_controller_continuous_generic_switching():
    """A user controller has no switching function: its mode changes are found by bisection of the
    decision itself; the result must match the paper-smc path with its continuous switching function."""
    sc = _paper(TEST1, "paper", "literal", 0.0, 1.0)
    a = simulate_reference(sc)
    b = simulate_reference(sc, controller=_PackedAsObject(sc))
    assert_same_run(a, b, t_tol=1e-10, rtol=1e-8, atol=1e-10)


class _ConstantTorque:
    def __init__(self, T):
        self.T = T

    def mode(self, t, x):
        return 0

    def torque(self, t, x, mode):
        return self.T, 0.0, 0.0, 0.0


@pytest.mark.parametrize("rate", [1000.0, 0.0])
def test_constant_motor_torque_bouncing_ball(rate):
    """e = 0.9, constant motor torque pushing the +beta flank, no damping, no load torque: impacts at
    v_k = 0.9^k v_0 until v_k < stick_velocity, then one plastic impact and contact for good."""
    e, vstick, T = 0.9, 1e-2, 4.0
    plant = paper_table2(motor_damping=0.0, load_damping=0.0, restitution=e, stick_velocity=vstick)
    sc = Scenario(
        "ball",
        plant,
        ControllerConfig(kind="none", sample_rate=rate),
        disturbance=DisturbanceConfig(kind="none"),
        simulation=SimulationConfig(duration=1.0, output_rate=100.0),
    )
    res = simulate_reference(sc, controller=_ConstantTorque(T))
    d2 = T / plant.motor_inertia  # relative acceleration of the free bodies
    v0 = math.sqrt(2 * plant.backlash * d2)
    t = math.sqrt(2 * plant.backlash / d2)
    k_star = next(k for k in range(10000) if v0 * e**k < vstick)
    imps = [ev for ev in res.events if ev["type"] == "impact"]
    assert len(imps) == k_star + 1 and k_star > 50
    for k, ev in enumerate(imps):
        if k:
            t += 2 * v0 * e**k / d2
        # ~80 bounces while the drive speeds up to ~80 rad/s: the solver's 1e-11 on the speeds
        assert ev["time"] == pytest.approx(t, abs=1e-9)
        assert ev["relative_velocity"] == pytest.approx(v0 * e**k, rel=1e-6)
        assert ev["bounced"] == (k < k_star)
    assert res.events[-1]["type"] == "contact"
    assert np.all(res.plant_mode[res.t > res.events[-1]["time"]] == 1)
    assert np.all(res.torque == T)


# ----------------------------------------------------------------------------
# the reference engine's own physics checks
# ----------------------------------------------------------------------------
def _ball(e, vstick, c=5.0, **sim):
    plant = paper_table2(motor_damping=0.0, load_damping=0.0, restitution=e, stick_velocity=vstick)
    d2 = plant.gear_ratio * c / plant.load_inertia
    sc = Scenario(
        "ball",
        plant,
        ControllerConfig(kind="none", sample_rate=1000.0),
        disturbance=DisturbanceConfig(kind="constant", amplitude=c, offset=0.0),
        simulation=SimulationConfig(duration=1.0, output_rate=100.0, **sim),
    )
    return sc, d2, math.sqrt(2 * plant.backlash * d2), math.sqrt(2 * plant.backlash / d2)


def test_reference_bouncing_ball_default_stick_velocity_finishes():
    """The compiled engine's closure guard keeps this ball bouncing for ever (xfail in test_engine.py);
    the unguarded closure of the scipy path lets it settle near the ideal count."""
    e = 0.9
    sc, d2, v0, t0 = _ball(e, 1e-6, max_events=2000)
    k_star = next(k for k in range(10000) if v0 * e**k < 1e-6)
    res = simulate_reference(sc)
    imps = [ev for ev in res.events if ev["type"] == "impact"]
    # the last bounces are ~1e-14 rad high, at the rounding of a gap between bodies ~12 rad away
    assert k_star + 1 <= len(imps) <= k_star + 20
    assert res.events[-1]["type"] == "contact"
    assert res.events[-1]["time"] == pytest.approx(t0 + 2 * v0 * e / (d2 * (1 - e)), abs=1e-6)


def test_reference_event_budget():
    e, budget = 0.9, 40
    sc, d2, v0, t0 = _ball(e, 0.0, max_events=budget)
    with pytest.raises(SimulationError) as info:
        simulate_reference(sc)
    m = re.search(r"t = ([0-9.eE+-]+) s", str(info.value))
    assert m and "event budget of 40 exceeded" in str(info.value)
    assert float(m.group(1)) == pytest.approx(t0 + sum(2 * v0 * e**k / d2 for k in range(1, budget + 1)), abs=1e-8)


@pytest.mark.parametrize("contact", ["rigid", "paper"])
@pytest.mark.parametrize("margin", [1e-10, 1e-12, -1e-12])
def test_reference_grazing_and_agreement(contact, margin):
    """The graze of tests/test_engine.py (apex of the gap at beta + margin inside a 1 ms sample)."""
    plant = paper_table2(motor_damping=0.0, load_damping=0.0, contact=contact)
    beta, N, Jl = plant.backlash, plant.gear_ratio, plant.load_inertia
    t_apex = 0.5005
    d2 = 2 * (beta + margin) / t_apex**2
    v0 = d2 * t_apex
    sc = Scenario(
        "graze",
        plant,
        ControllerConfig(kind="none", sample_rate=1000.0),
        disturbance=DisturbanceConfig(kind="constant", amplitude=-d2 * Jl / N, offset=0.0),
        simulation=SimulationConfig(duration=0.6, output_rate=10.0, initial_state=(0.0, v0, 0.0, 0.0)),
    )
    b = simulate_reference(sc)
    if margin < 0:
        assert b.events == []
    else:
        peak = v0**2 / (2 * d2)
        imp = [ev for ev in b.events if ev["type"] == "impact"]
        assert len(imp) == 1
        assert imp[0]["time"] == pytest.approx(t_apex - math.sqrt(2 * (peak - beta) / d2), abs=1e-8)
    # the compiled engine meets this 1.3e-6 rad/s touch at its guard, ~6e-10 s late
    assert_same_run(simulate(sc), b, t_tol=1e-8, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize("contact", ["rigid", "paper"])
def test_reference_direct_drive(contact):
    """beta = 0 with a sinusoidal load torque: flank changes only, at the same times in both engines."""
    plant = paper_table2(backlash=0.0, contact=contact)
    sc = Scenario(
        "direct",
        plant,
        ControllerConfig(kind="none", sample_rate=1000.0),
        disturbance=DisturbanceConfig(kind="sine", amplitude=0.05, period=0.8),
        simulation=SimulationConfig(duration=2.0, output_rate=100.0, initial_state=(0.0, 0.3, 0.0, 0.075)),
    )
    a = simulate(sc)
    b = simulate_reference(sc)
    assert len(b.events) >= 4 and {e["type"] for e in b.events} == {"flank-change"}
    assert_same_run(a, b, t_tol=1e-9, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
def test_reference_free_flight_bounces(e):
    """Zero torques from the middle of the gap: impacts at beta/v, then every 2 beta/(e^k v)."""
    plant = paper_table2(motor_damping=0.0, load_damping=0.0, restitution=e)
    x0 = (0.0, 2.0, 0.0, -0.3)
    v = 3.2
    sc = Scenario(
        "free",
        plant,
        ControllerConfig(kind="none", sample_rate=1000.0),
        disturbance=DisturbanceConfig(kind="none"),
        simulation=SimulationConfig(duration=1.2, output_rate=50.0, initial_state=x0),
    )
    b = simulate_reference(sc)
    imps = [ev for ev in b.events if ev["type"] == "impact"]
    pred = [plant.backlash / v]
    while e > 0.0 and pred[-1] + 2 * plant.backlash / (e ** len(pred) * v) <= 1.2:
        pred.append(pred[-1] + 2 * plant.backlash / (e ** len(pred) * v))
    assert len(imps) == len(pred)
    for k, (ev, t) in enumerate(zip(imps, pred)):
        assert ev["time"] == pytest.approx(t, abs=1e-12)
        assert ev["relative_velocity"] == pytest.approx((-e) ** k * v, rel=1e-12)
    # plastic: the bodies go on together (T_g = 0 without torques: the rigid rule keeps the contact)
    assert [ev["type"] for ev in b.events] == (["impact", "contact"] if e == 0.0 else ["impact"] * len(pred))
    assert_same_run(simulate(sc), b, t_tol=1e-12, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("contact", ["rigid", "paper"])
@pytest.mark.parametrize("rate", [1000.0, 0.0])
def test_reference_reversal_in_contact(contact, rate):
    """Coasting to a stop and reversing on +beta while a load torque presses the flank (the paper
    model's speed rule hands over to the torque rule): the same run, without an event, in both."""
    plant = paper_table2(contact=contact)
    sc = Scenario(
        "reversal",
        plant,
        ControllerConfig(kind="none", sample_rate=rate),
        disturbance=DisturbanceConfig(kind="constant", amplitude=0.2, offset=0.0),
        simulation=SimulationConfig(duration=2.0, output_rate=100.0, initial_state=(0.1, 1.0, 0.0, 0.25), rtol=1e-12, atol=1e-14),
    )
    a = simulate(sc)
    b = simulate_reference(sc)
    # the run starts on the flank at zero relative speed: in contact at once, no event in either
    assert a.events == [] and b.events == []
    assert b.omega_m[-1] < 0 and np.all(b.plant_mode == 1) and np.all(a.plant_mode == 1)
    assert_same_run(a, b, t_tol=1e-10, rtol=1e-9, atol=1e-11, v_atol=1e-8)


@pytest.mark.parametrize("kind", ["hybrid-smc", "pid"])
def test_other_controllers_sampled(kind):
    """The other built-in laws (with their discrete state updated by post_sample) through both paths."""
    import gearplay

    sc = gearplay.load_scenario("physical-test1", overrides={"simulation.duration": 1.0, "controller.kind": kind, "controller.sample_rate": 2000.0})
    a = simulate(sc)
    b = simulate(sc, engine="reference")
    assert len(b.events) >= 1
    assert_same_run(a, b, t_tol=1e-9, rtol=1e-9, atol=1e-11)


# the fuzz campaign's hang (issue 18, docs/reliability.md): free teeth (no input) pressed together by the
# motor's damping bounce with e = 1e-4; each flight (w^2 / 2a ~ 1e-23 rad) is below the gap event's rounding
# guard, so each impact is found only once the teeth are through the flank by the guard, at ~6.6e-7 rad/s,
# above stick_velocity = 2.75e-7: impacts 1.6e-8 s apart, milliseconds each, that the event budget of
# 200,000 would end only after ~20 minutes. The run stops with the one-line error in about a second.
_ZENO = {"simulation.duration": 0.163, "controller.kind": "none", "disturbance.kind": "none",
         "simulation.initial_state": [3.1412956910381666, 4.690083512930003, 0.7669783189687007, 1.424451655655219],
         "controller.sample_rate": 0.0, "plant.restitution": 0.00010174288292870126, "plant.motor_damping": 0.2500315445807226,
         "plant.stick_velocity": 2.753670103588032e-07, "simulation.engine": "reference"}


@pytest.mark.parametrize("friction", [{}, {"plant.load_coulomb": 2.0913190736981193e-10}], ids=["ideal", "friction"])
def test_unresolvable_bounce_chatter_stops_with_one_line(friction):
    import time

    from gearplay.scenario import load_scenario

    t0 = time.perf_counter()
    with pytest.raises(SimulationError, match=r"^simulation stopped at t = 0\.0683\d+ s: the teeth chatter \(200 bounces") as info:
        simulate(load_scenario("physical-test1", {**_ZENO, **friction}))
    assert "\n" not in str(info.value) and "state (theta_m, omega_m, theta_l, omega_l) = (" in str(info.value)
    assert time.perf_counter() - t0 < 20.0


@pytest.mark.parametrize("e", [0.5, 0.8])
def test_resolved_bounce_sequences_still_run_to_rest(e):
    """A bounce sequence the engine resolves (the load pushed onto its flank by a constant load torque, no
    controller) decays by e at each impact, ends in contact and is not stopped by the chatter watch; the
    compiled engine sees the same impacts (up to the last one, at stick_velocity)."""
    from gearplay.scenario import load_scenario

    ov = {"simulation.duration": 3.0 if e > 0.6 else 1.0, "controller.kind": "none", "disturbance.kind": "constant",
          "disturbance.amplitude": 0.0, "disturbance.offset": 0.5, "controller.sample_rate": 0.0, "plant.restitution": e}
    res = {eng: simulate(load_scenario("physical-test1", {**ov, "simulation.engine": eng})) for eng in ("reference", "compiled")}
    v = [abs(ev["relative_velocity"]) for ev in res["reference"].events if ev["type"] == "impact"]
    assert len(v) > 15 and res["reference"].events[-1]["type"] == "contact"
    assert np.allclose(np.array(v[1:]) / np.array(v[:-1]), e, rtol=0.01)
    assert abs(len(v) - sum(ev["type"] == "impact" for ev in res["compiled"].events)) <= 1  # the last, plastic one
