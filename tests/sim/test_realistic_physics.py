"""The realistic plant (elastic mesh, friction with sticking) against known solutions, in both engines.

Engines: the exact sampled-data loop (:mod:`gearplay.sim.realistic_loop`, through
``simulate`` with sample_rate > 0) and the independent scipy path
(:mod:`gearplay.sim.scipy_realistic`). With controller kind ``none`` (T_m = 0)
the sampled and the continuous-time runs are the same physics.

Known solutions used (k, c on the load side; B = 0 where stated):

* Coulomb deceleration, J w' = -F_c: stop after t = w0 J / F_c at
  theta0 + w0^2 J / (2 F_c).
* Breakaway of a body at rest under T_L = A sin(2 pi t / P): it slips when
  |T_L| = F_s, at t = P / (2 pi) asin(F_s / A).
* Stick-slip of a load pulled through the (undamped) mesh spring by a motor at
  constant load-side speed V (a motor of huge inertia): with f = k d the spring
  torque and Delta F = F_s - F_c, z = f - F_c obeys z'' = -(k / J_l) z while the
  load slips, starting at z = Delta F, z' = k V; the slip ends when the load's
  speed V - z'/k is zero again: t_slip = (pi + 2 phi) / omega_0,
  phi = atan2(k V / omega_0, Delta F), omega_0 = sqrt(k / J_l), with
  f = 2 F_c - F_s; the stick that follows lasts 2 Delta F / (k V). The load
  advances V T per period T = t_slip + t_stick, all of it during the slip.
* Energy: E = J_m w_m^2 / 2 + J_l w_l^2 / 2 + k max(0, d_s)^2 / 2 (both flanks)
  is non-increasing without input: dE/dt = -c d'^2 engaged, and k d d' < 0
  while d > 0 but the mesh is released (k d + c d' < 0 there), minus the
  friction and viscous losses.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig
from gearplay.model.params import paper_table2
from gearplay.sim.run import simulate
from gearplay.sim.scipy_realistic import simulate_realistic_reference
from tests.conftest import free_plant_scenario, make_scenario

FRICTION = dict(motor_coulomb=0.004, load_coulomb=0.02, motor_static=0.006, load_static=0.03)


def _elastic(**kw):
    return paper_table2(contact="elastic", mesh_stiffness=kw.pop("mesh_stiffness", 5000.0), **kw)


def _both(sc):
    """(sampled engine, scipy engine) results of ``sc`` (sample_rate > 0)."""
    return simulate(sc), simulate_realistic_reference(sc)


def _events(r, typ, side=None):
    return [e for e in r.events if e["type"] == typ and (side is None or e["side"] == side)]


def _rows_at(r, t):
    return np.flatnonzero(np.abs(r.t - t) < 1e-12)[0]


# ------------------------------------------------------------------------------------------
# (1) Coulomb deceleration: stop time and stop position
# ------------------------------------------------------------------------------------------
def test_coulomb_deceleration_stop_time_and_position_free_bodies():
    p = _elastic(motor_damping=0.0, load_damping=0.0, motor_coulomb=0.004, load_coulomb=0.02)
    wm0, wl0 = 0.0517, 0.0213  # stops at 0.2585 s and 0.175725 s, inside 1 ms samples
    sc = free_plant_scenario(p, (0.0, wm0, 0.0, wl0), duration=0.5, sample_rate=1000.0, output_rate=200.0)
    t_m, t_l = wm0 * p.motor_inertia / p.motor_coulomb, wl0 * p.load_inertia / p.load_coulomb
    th_m, th_l = wm0**2 * p.motor_inertia / (2 * p.motor_coulomb), wl0**2 * p.load_inertia / (2 * p.load_coulomb)
    for r in _both(sc):
        sm, sl = _events(r, "stick", 1), _events(r, "stick", -1)
        assert len(sm) == 1 and len(sl) == 1 and len(r.events) == 2
        assert sm[0]["time"] == pytest.approx(t_m, abs=1e-9)
        assert sl[0]["time"] == pytest.approx(t_l, abs=1e-9)
        assert r.theta_m[-1] == pytest.approx(th_m, abs=1e-9) and r.omega_m[-1] == 0.0
        assert r.theta_l[-1] == pytest.approx(th_l, abs=1e-9) and r.omega_l[-1] == 0.0
        # stuck: the positions are held exactly, no chatter
        after = r.t > t_m + 1e-3
        assert np.all(r.theta_m[after] == r.theta_m[-1]) and np.all(r.omega_m[after] == 0.0)


def test_coulomb_deceleration_of_the_rigid_pair():
    """Rigid contact: a plastic impact joins the bodies, the pair then stops under the load's friction."""
    p = paper_table2(motor_damping=0.0, load_damping=0.0, load_coulomb=0.02)
    N, Jm, Jl, F = p.gear_ratio, p.motor_inertia, p.load_inertia, p.load_coulomb
    wl0, eps = 0.05, 1e-3
    x0 = (p.backlash - eps, N * wl0, 0.0, wl0)  # zero relative speed; the load decelerates into the flank
    sc = free_plant_scenario(p, x0, duration=1.5, sample_rate=1000.0, output_rate=200.0)
    a = F / Jl
    t_i = math.sqrt(2 * eps / (N * a))  # delta = beta - eps + N a t^2 / 2
    wc = (Jm * N * wl0 + Jl / N**2 * N * (wl0 - a * t_i)) / p.J  # plastic impact: momentum kept
    t_stop = t_i + wc * p.J * N / F
    th_stop = x0[0] + N * wl0 * t_i + wc**2 * p.J * N / (2 * F)
    for r in _both(sc):
        assert [e["type"] for e in r.events] == ["impact", "contact", "stick"]
        assert r.events[0]["time"] == pytest.approx(t_i, abs=1e-9)
        assert r.events[2]["time"] == pytest.approx(t_stop, abs=1e-9) and r.events[2]["side"] == 2
        assert r.theta_m[-1] == pytest.approx(th_stop, abs=1e-9)
        assert r.theta_m[-1] - N * r.theta_l[-1] == pytest.approx(p.backlash, abs=1e-12)


# ------------------------------------------------------------------------------------------
# (2) breakaway at exactly the static level; sticking with F_s > F_c
# ------------------------------------------------------------------------------------------
def test_breakaway_at_exactly_the_static_level():
    p = _elastic(load_coulomb=0.02, load_static=0.03)
    A, P = 0.05, 20.0
    sc = free_plant_scenario(p, (0.0, 0.0, 0.0, 0.0), duration=2.5, sample_rate=100.0, output_rate=100.0,
                             disturbance=DisturbanceConfig(kind="sine", amplitude=A, period=P))
    t_star = P / (2 * math.pi) * math.asin(p.load_static / A)
    for r in _both(sc):
        slips = _events(r, "slip", -1)
        assert len(slips) == 1 and slips[0]["time"] == pytest.approx(t_star, abs=1e-6)
        assert abs(slips[0]["relative_velocity"]) == pytest.approx(p.load_static, rel=1e-9)
        before = r.t < t_star
        assert np.all(r.theta_l[before] == 0.0) and np.all(r.omega_l[before] == 0.0)
        assert r.omega_l[-1] < 0.0  # T_L > 0 pushes the load backwards


@pytest.mark.parametrize("static", [0.03, None])
def test_a_body_slowing_down_sticks_iff_static_exceeds_the_applied_torque(static):
    """T_L = 0.025 N m against a load moving forward: F_c = 0.02 < T_L, so it reverses unless F_s = 0.03 holds it."""
    p = _elastic(load_coulomb=0.02, load_static=static, load_damping=0.0)
    tau, wl0 = 0.025, 0.01
    sc = free_plant_scenario(p, (0.0, 0.0, 0.0, wl0), duration=0.3, sample_rate=1000.0, output_rate=100.0,
                             disturbance=DisturbanceConfig(kind="constant", amplitude=tau, offset=0.0))
    t_stop = wl0 * p.load_inertia / (tau + p.load_coulomb)
    for r in _both(sc):
        if static is None:
            assert not _events(r, "stick")
            assert r.omega_l[-1] == pytest.approx(-(tau - p.load_coulomb) / p.load_inertia * (0.3 - t_stop), rel=1e-9)
        else:
            st_ = _events(r, "stick", -1)
            assert len(st_) == 1 and st_[0]["time"] == pytest.approx(t_stop, abs=1e-9)
            assert r.omega_l[-1] == 0.0 and not _events(r, "slip")


# ------------------------------------------------------------------------------------------
# (3) stick-slip of a load pulled through the mesh spring
# ------------------------------------------------------------------------------------------
def _stick_slip_analytic(k, J, Fc, Fs, V):
    w0 = math.sqrt(k / J)
    dF = Fs - Fc
    phi = math.atan2(k * V / w0, dF)
    t_slip = (math.pi + 2 * phi) / w0
    return t_slip, 2 * dF / (k * V), V * t_slip + 2 * dF / k


def test_stick_slip_period_and_amplitude():
    k, Fc, Fs, V = 5000.0, 0.02, 0.03, 1e-4
    # a motor of huge inertia keeps the driving speed N V (its relative change over the run: ~1e-9)
    p = _elastic(mesh_stiffness=k, motor_inertia=1e9, motor_damping=0.0, load_damping=0.0, load_coulomb=Fc,
                 load_static=Fs)
    N, beta = p.gear_ratio, p.backlash
    sc = free_plant_scenario(p, (beta, N * V, 0.0, 0.0), duration=0.5, sample_rate=1000.0, output_rate=100.0)
    t_slip, t_stick, dx = _stick_slip_analytic(k, p.load_inertia, Fc, Fs, V)
    assert Fc > math.hypot(Fs - Fc, k * V / math.sqrt(k / p.load_inertia))  # the spring never pulls
    for r in _both(sc):
        slips = [e["time"] for e in _events(r, "slip", -1)]
        sticks = [e["time"] for e in _events(r, "stick", -1)]
        assert len(slips) >= 7 and len(sticks) >= 7
        assert slips[0] == pytest.approx(Fs / (k * V), abs=1e-9)  # first stick: the spring loads from 0
        for a, b in zip(slips, sticks):
            assert b - a == pytest.approx(t_slip, rel=1e-6)
        for a, b in zip(sticks, slips[1:]):
            assert b - a == pytest.approx(t_stick, rel=1e-6)
        assert not _events(r, "separation")
    # amplitude: the load's advance per slip (stuck load: rows between the events hold theta_l exactly)
    a, b = _both(sc)
    for r in (a, b):
        ths = [r.theta_l[np.searchsorted(r.t, t) + 1] for t in (e["time"] for e in _events(r, "stick", -1))]
        assert np.allclose(np.diff(ths), dx, rtol=1e-6)


# ------------------------------------------------------------------------------------------
# (4) energy never increases without input
# ------------------------------------------------------------------------------------------
def _energy(r):
    p = r.scenario.plant
    N, beta, k = p.gear_ratio, p.backlash, p.mesh_stiffness
    e = 0.5 * p.motor_inertia * r.omega_m**2 + 0.5 * p.load_inertia * r.omega_l**2
    for s in (1, -1):
        d = s * (r.theta_m / N - r.theta_l) - beta / N
        e = e + 0.5 * k * np.maximum(d, 0.0) ** 2
    return e


@settings(max_examples=6, deadline=None)
@given(
    wm0=st.floats(-4.0, 4.0),
    wl0=st.floats(-1.0, 1.0),
    k=st.sampled_from([500.0, 5000.0, 50000.0]),
    zeta=st.sampled_from([0.0, 0.05, 0.5]),
    fric=st.floats(0.0, 3.0),
)
def test_energy_never_increases_without_input(wm0, wl0, k, zeta, fric):
    base = paper_table2()
    mu_l = base.reduced_inertia * base.gear_ratio**2  # load-side reduced inertia
    c = 2 * zeta * math.sqrt(k * mu_l)
    p = _elastic(mesh_stiffness=k, mesh_damping=c, **{n: v * fric for n, v in FRICTION.items()})
    sc = free_plant_scenario(p, (0.0, wm0, 0.0, wl0), duration=1.0, sample_rate=1000.0, output_rate=5000.0)
    r = simulate(sc)
    e = _energy(r)
    assert np.all(np.diff(e) <= 1e-12 * (1.0 + e[0]))
    assert e[-1] <= e[0]


# ------------------------------------------------------------------------------------------
# (5) the two engines agree
# ------------------------------------------------------------------------------------------
def _assert_same_events(a, b, t_tol):
    ea, eb = a.events, b.events
    assert [(e["type"], e["side"]) for e in ea] == [(e["type"], e["side"]) for e in eb]
    for x, y in zip(ea, eb):
        assert abs(x["time"] - y["time"]) <= t_tol, (x, y)


def test_engines_agree_on_a_free_run_with_elastic_mesh_and_friction():
    p = _elastic(mesh_damping=2.0, motor_coulomb=0.01, load_coulomb=0.03, motor_static=0.015, load_static=0.045)
    sc = free_plant_scenario(p, (0.0, 2.0, 0.0, -0.2), duration=2.0, sample_rate=1000.0, output_rate=250.0)
    a, b = _both(sc)
    assert len(_events(a, "stick")) >= 2 and len(_events(a, "impact")) >= 3
    _assert_same_events(a, b, 1e-9)
    assert np.max(np.abs(a.x - b.x)) < 1e-8
    assert np.array_equal(a.plant_mode, b.plant_mode)


def test_engines_agree_closed_loop_hybrid_smc():
    p = _elastic(mesh_damping=2.0, **FRICTION)
    sc = make_scenario(p, controller=ControllerConfig(kind="hybrid-smc", sample_rate=10000.0, torque_limit=0.4),
                       duration=1.0, output_rate=1000.0)
    a, b = _both(sc)
    assert np.max(np.abs(a.x - b.x)) < 1e-6
    assert np.max(np.abs(a.torque - b.torque)) < 1e-6
    _assert_same_events(a, b, 1e-6)


def test_continuous_control_of_a_realistic_plant_runs_on_the_compiled_dopri5():
    """sample_rate = 0 (T_m = 0 here, so the same physics as the sampled run) on the compiled DOPRI5 stepper,
    which the scipy engine checks; engine='reference' runs the scipy engine."""
    p = _elastic(mesh_damping=2.0, **FRICTION)
    sc_s = free_plant_scenario(p, (0.0, 2.0, 0.0, 0.0), duration=1.0, sample_rate=1000.0)
    sc_c = free_plant_scenario(p, (0.0, 2.0, 0.0, 0.0), duration=1.0, sample_rate=0.0, rtol=1e-12, atol=1e-14)
    a, c = simulate(sc_s), simulate(sc_c)
    assert c.engine == "dopri5" and a.engine == "driver"
    _assert_same_events(a, c, 1e-9)
    assert np.max(np.abs(a.x - c.x)) < 1e-8
    q = simulate(sc_c, engine="reference")
    _assert_same_events(c, q, 1e-8)
    ref = simulate(sc_s, engine="reference")
    assert np.array_equal(ref.data, simulate_realistic_reference(sc_s).data)
    with pytest.raises(ValueError, match="controller.sample_rate"):
        simulate(make_scenario(p, controller=ControllerConfig(kind="hybrid-smc", sample_rate=0.0), duration=0.1))


# ------------------------------------------------------------------------------------------
# (6) a Stribeck curve: the sampled engine converges to the continuous evaluation
# ------------------------------------------------------------------------------------------
def test_stribeck_sampled_engine_converges_with_the_sample_rate():
    p = _elastic(motor_coulomb=0.004, motor_static=0.012, load_coulomb=0.02, load_static=0.06,
                 stribeck_velocity=0.05)
    x0 = (0.0, 0.1, 0.0, 0.08)
    kw = dict(duration=0.8, output_rate=50.0)
    ref = simulate_realistic_reference(free_plant_scenario(p, x0, sample_rate=0.0, **kw))
    t_ref = [e["time"] for e in ref.events]
    assert len(_events(ref, "stick")) == 2
    errs = []
    for rate in (1e3, 1e4, 1e5):
        r = simulate(free_plant_scenario(p, x0, sample_rate=rate, **kw))
        assert [(e["type"], e["side"]) for e in r.events] == [(e["type"], e["side"]) for e in ref.events]
        errs.append(max(np.max(np.abs(r.x - ref.x)), max(abs(e["time"] - t) for e, t in zip(r.events, t_ref))))
    assert errs[1] < 0.3 * errs[0] and errs[2] < 0.3 * errs[1], errs


def test_continuous_control_is_the_limit_of_sampled_control():
    """paper-smc on the realistic plant: continuous-time control (scipy engine, supervisor events inside the
    right-hand side) is the limit of the sampled loop as the rate grows (first order: / 10 per decade)."""
    p = _elastic(mesh_damping=2.0, **FRICTION)

    def run(rate):
        return simulate(make_scenario(p, controller=ControllerConfig(kind="paper-smc", sample_rate=rate, torque_limit=0.4),
                                      reference=ReferenceConfig(amplitude=0.5, period=2.0), duration=0.5,
                                      output_rate=1000.0, initial_state=(0.0, 3.0, 0.0, 0.0)))

    c = run(0.0)
    assert [e["type"] for e in c.events] == ["impact", "contact", "slip", "separation"]
    errs = [np.max(np.abs(run(rate).x - c.x)) for rate in (1e3, 1e4)]
    assert errs[1] < 0.2 * errs[0], errs


_F2 = dict(motor_coulomb=0.01, load_coulomb=0.03, motor_static=0.015, load_static=0.045)


@pytest.mark.parametrize("plant, x0, disturbance", [
    (paper_table2(restitution=0.5, **_F2), (0.0, 3.0, 0.0, -0.3), None),  # rigid teeth, bounces, then a pair
    (paper_table2(contact="paper", **_F2), (0.0, 3.0, 0.0, -0.3), None),
    (paper_table2(backlash=0.0, **_F2), (0.0, 3.0, 0.0, 0.75), DisturbanceConfig(amplitude=0.2, period=0.7)),
    (_elastic(**_F2), (0.0, 3.0, 0.0, -0.3), DisturbanceConfig(amplitude=0.05, period=0.7)),  # c = 0: release at d = 0
], ids=["rigid-bounce", "paper", "no-play", "elastic-undamped-sine-load"])
def test_engines_agree_on_every_contact_model_with_friction(plant, x0, disturbance):
    sc = free_plant_scenario(plant, x0, duration=1.0, sample_rate=1000.0, output_rate=250.0, disturbance=disturbance)
    a, b = _both(sc)
    assert len(a.events) >= 2
    _assert_same_events(a, b, 1e-9)
    assert np.max(np.abs(a.x - b.x)) < 1e-8


@pytest.mark.parametrize("contact", ["rigid", "paper"])
def test_stuck_pair_breaks_away_when_no_gear_torque_is_admissible(contact):
    """No play: the pair at rest under T_L = A sin(2 pi t / P), T_m = 0, breaks when T_L > N F_s,m + F_s,l.

    (Found with this test: in paper contact the sampled engine watched no breakaway of a stuck pair and
    released it only at the next sample, up to one sample late.)"""
    p = paper_table2(contact=contact, backlash=0.0, **_F2)
    A, P = 0.2, 8.0
    sc = free_plant_scenario(p, (0.0, 0.0, 0.0, 0.0), duration=1.0, sample_rate=1000.0, output_rate=250.0,
                             disturbance=DisturbanceConfig(amplitude=A, period=P))
    t_star = P / (2 * math.pi) * math.asin((p.gear_ratio * p.motor_breakaway + p.load_breakaway) / A)
    for r in _both(sc):
        slips = _events(r, "slip", 2)
        assert len(slips) == 1 and slips[0]["time"] == pytest.approx(t_star, abs=1e-6)
        assert np.all(r.x[r.t < t_star] == 0.0) and r.omega_m[-1] < 0.0


# fuzz campaign, issue 18 (docs/reliability.md): a paper pair with friction that entered contact on the torque
# rule (sigma omega_m < 0) was watched by the speed exit only, already true: the reference engine entered and left
# contact at one instant, every ~6e-7 s, and took minutes to exhaust the event budget; the compiled engine holds
# the contact. Now the paper pair leaves on speed only if it entered on speed (as gearplay.model.contact.pair).
@pytest.mark.parametrize("x0, extra", [
    ([-2.383299706388389, 2.7054530710328306, -0.5970791368132136, -1.4827394483587546], {}),  # torque entry
    ([0.1, 0.2, 0.0, 0.0], {"simulation.duration": 3.0, "plant.motor_coulomb": 0.01}),  # speed entry, re-contact
    ([0.1, 0.2, 0.0, 0.0], {"simulation.duration": 3.0, "plant.load_coulomb": 0.05, "plant.motor_coulomb": 0.0}),
], ids=["torque-entry", "speed-entry", "speed-entry-load-friction"])
def test_paper_pair_with_friction_reference_matches_compiled(x0, extra):
    import gearplay
    from gearplay.scenario import load_scenario

    ov = {"simulation.duration": 0.0525, "controller.kind": "none", "disturbance.kind": "none", "controller.sample_rate": 0.0,
          "plant.motor_coulomb": 0.000594796230987998, "plant.motor_damping": 0.0, "plant.contact": "paper",
          "simulation.initial_state": x0, **extra}
    ref, comp = (gearplay.simulate(load_scenario("paper-test2", {**ov, "simulation.engine": e})) for e in ("reference", "compiled"))
    assert [(e["type"], e["side"]) for e in ref.events] == [(e["type"], e["side"]) for e in comp.events]
    assert len(ref.events) <= 6
    assert np.abs(ref.x - comp.x).max() < 1e-9
