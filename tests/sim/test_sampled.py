"""The compiled engine (gearplay.sim.run.simulate) against physics it must obey.

Hand-built scenarios: controller kind ``none`` (zero motor torque) or the
paper's SMC, load torque ``none`` / ``constant`` / ``sine``. Predictions are
closed-form (free flight, bounce sequences, the bouncing ball with sticking)
or conservation laws (energy, momentum).
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.model.plant import angular_momentum, kinetic_energy
from gearplay.layout import FREE
from gearplay.results.result import SimulationError
from gearplay.sim.run import simulate

NONE = ControllerConfig(kind="none", sample_rate=1000.0)
NO_LOAD = DisturbanceConfig(kind="none")


def _sc(plant, *, duration, x0=(0.0, 0.0, 0.0, 0.0), controller=NONE, disturbance=NO_LOAD, output_rate=1000.0, max_events=200000, reference=None, **sim):
    return Scenario(
        "test",
        plant,
        controller,
        reference=reference or ReferenceConfig(),
        disturbance=disturbance,
        simulation=SimulationConfig(duration=duration, output_rate=output_rate, initial_state=tuple(x0), max_events=max_events, **sim),
    )


def _undamped(**kw):
    return paper_table2(motor_damping=0.0, load_damping=0.0, **kw)


def _events(res, kind=None):
    return [e for e in res.events if kind is None or e["type"] == kind]


def _check_geometry(res, tol=1e-12):
    """No penetration anywhere; exactly on the flank while in contact."""
    p = res.scenario.plant
    gap = res.gap
    scale = 1.0 + np.abs(res.theta_m)
    assert np.all(np.abs(gap) <= p.backlash + tol * scale)
    on = res.plant_mode != 0
    assert np.all(np.abs(gap[on] - res.plant_mode[on] * p.backlash) <= tol * scale[on])


# ----------------------------------------------------------------------------
# conservation: zero torques
# ----------------------------------------------------------------------------
X_BOUNCE = (0.0, 2.0, 0.0, -0.3)  # v_rel = 2 + 4 * 0.3 = 3.2 rad/s from the middle of the gap


@pytest.mark.parametrize("contact", ["rigid", "paper"])
@pytest.mark.parametrize("e", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("damped", [False, True])
def test_energy_and_momentum_with_zero_torques(contact, e, damped):
    plant = (paper_table2 if damped else _undamped)(restitution=e, contact=contact)
    res = simulate(_sc(plant, duration=1.5, x0=X_BOUNCE, output_rate=2000.0))
    assert len(_events(res, "impact")) >= 1
    ke = kinetic_energy(plant, res.x)
    ke0 = kinetic_energy(plant, np.array(X_BOUNCE))
    # never increases along the output samples ...
    assert np.all(np.diff(ke) <= 1e-12 * ke0)
    # ... nor across events: KE(t) <= KE(0) - (energy lost in impacts up to t), equality without damping
    ev_t = np.array([ev["time"] for ev in res.events])
    ev_loss = np.array([ev["energy_lost"] for ev in res.events])
    assert np.all(ev_loss >= 0.0)
    lost = np.array([ev_loss[ev_t <= t].sum() for t in res.t])
    if damped:
        assert np.all(ke <= ke0 - lost + 1e-12 * ke0)
    else:
        np.testing.assert_allclose(ke, ke0 - lost, rtol=0, atol=1e-12 * ke0)
    if not damped:
        # no external torque at all: the momentum is conserved by every impact and in between
        mom = angular_momentum(plant, res.x)
        mom0 = angular_momentum(plant, np.array(X_BOUNCE))
        np.testing.assert_allclose(mom, mom0, rtol=1e-12)
        if e == 1.0:
            np.testing.assert_allclose(ke, ke0, rtol=1e-12)
            assert all(ev["bounced"] and ev["energy_lost"] == 0.0 for ev in _events(res, "impact"))
    _check_geometry(res)


@pytest.mark.parametrize("e", [0.5, 1.0])
def test_momentum_and_restitution_across_each_impact(e):
    """Undamped free flight: the rows either side of an impact give the velocities just before/after."""
    plant = _undamped(restitution=e)
    res = simulate(_sc(plant, duration=1.0, x0=X_BOUNCE, output_rate=10000.0))
    N = plant.gear_ratio
    imps = _events(res, "impact")
    assert len(imps) >= 4
    for ev in imps:
        i = np.searchsorted(res.t, ev["time"])  # first row after the impact
        before, after = res.x[i - 1], res.x[i]
        assert angular_momentum(plant, after) == pytest.approx(angular_momentum(plant, before), rel=1e-12)
        vb = before[1] - N * before[3]
        va = after[1] - N * after[3]
        assert vb == pytest.approx(ev["relative_velocity"], rel=1e-12)
        assert va == pytest.approx(-e * vb, rel=1e-12)
        drop = kinetic_energy(plant, before) - kinetic_energy(plant, after)
        assert drop == pytest.approx(ev["energy_lost"], rel=1e-9, abs=1e-14)


# ----------------------------------------------------------------------------
# event location
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("e", [0.6, 0.8])
def test_free_flight_impact_times_and_geometric_bounces(e):
    """No damping, no torque: constant relative speed v; impacts at beta/v, then every 2 beta/(e^k v)."""
    plant = _undamped(restitution=e)
    beta = plant.backlash
    v = X_BOUNCE[1] - plant.gear_ratio * X_BOUNCE[3]
    res = simulate(_sc(plant, duration=2.5, x0=X_BOUNCE, output_rate=10.0))
    imps = _events(res, "impact")
    assert len(imps) >= 5
    assert all(ev["bounced"] for ev in imps)
    t_pred = beta / v
    for k, ev in enumerate(imps):
        if k > 0:
            t_pred += 2 * beta / (e**k * v)
        assert abs(ev["time"] - t_pred) <= 1e-9
        assert ev["side"] == (1 if k % 2 == 0 else -1)
        assert ev["relative_velocity"] == pytest.approx((-e) ** k * v, rel=1e-12)
    # the next impact lies beyond the horizon, and nothing else happened
    assert t_pred + 2 * beta / (e ** len(imps) * v) > 2.5
    assert len(res.events) == len(imps)


def _state_just_before(sc, t_event, eps=1e-7):
    """Re-run up to t_event - eps and propagate the last (free) state to t_event in closed form."""
    t_stop = t_event - eps
    early = simulate(sc.replace(simulation=dataclasses.replace(sc.simulation, duration=t_stop, output_rate=1.0 / t_stop)))
    assert early.t[-1] == pytest.approx(t_stop, rel=1e-12)
    assert early.plant_mode[-1] == FREE
    from conftest import propagate

    return propagate(sc.plant, sc.disturbance, early.x[-1], t_stop, early.torque[-1], FREE, eps)


LITERAL = ControllerConfig(reading="literal", bounds=paper_table4_bounds())


@pytest.mark.parametrize(
    "case",
    ["paper-smc-literal-paper", "paper-smc-literal-rigid", "bounce-damped", "sine-load"],
)
def test_gap_at_each_impact_is_on_the_flank(case):
    """|theta_m - N theta_l -/+ beta| <= 1e-9 at the instant of every impact (state just before it)."""
    if case.startswith("paper-smc"):
        plant = paper_table2(contact=case.rsplit("-", 1)[1])
        sc = _sc(plant, duration=0.5, controller=LITERAL, disturbance=DisturbanceConfig())
    elif case == "bounce-damped":
        sc = _sc(paper_table2(restitution=0.6), duration=0.6, x0=X_BOUNCE)
    else:
        sc = _sc(paper_table2(restitution=0.4), duration=0.6, x0=X_BOUNCE, disturbance=DisturbanceConfig(amplitude=0.4, period=0.37))
    res = simulate(sc)
    _check_geometry(res)
    N, beta = sc.plant.gear_ratio, sc.plant.backlash
    ts = sorted({ev["time"] for ev in res.events if ev["type"] == "impact"})
    assert ts
    # a distinct impact needs the previous event further back than the probe offset
    checked = 0
    prev = -1.0
    for ev in _events(res, "impact"):
        if ev["time"] - prev > 1e-6 and ev["time"] - math.floor(ev["time"] * 1e4) / 1e4 > 2e-7:
            x = _state_just_before(sc, ev["time"])
            assert abs(x[0] - N * x[2] - ev["side"] * beta) <= 1e-9
            assert x[1] - N * x[3] == pytest.approx(ev["relative_velocity"], rel=1e-6, abs=1e-9)
            checked += 1
        prev = ev["time"]
    assert checked >= 1


@pytest.mark.parametrize("contact", ["rigid", "paper"])
@pytest.mark.parametrize("margin", [1e-10, 1e-12, -1e-12, -1e-10])
def test_grazing_inside_one_sample(contact, margin):
    """The gap peaks at beta + margin in the middle of a 1 ms sample (both ends ~1e-7 rad short of the flank).

    Zero damping, zero motor torque, constant load torque c < 0: delta'' = N c / J_l.
    A touch (margin > 0) must give exactly one impact at the predicted time; a
    near miss (margin < 0) must give no event at all.
    """
    plant = _undamped(contact=contact)
    beta, N, Jl = plant.backlash, plant.gear_ratio, plant.load_inertia
    t_apex = 0.5005
    d2 = 2 * (beta + margin) / t_apex**2  # |delta''|
    v0 = d2 * t_apex
    c = -d2 * Jl / N
    sc = _sc(plant, duration=1.0, x0=(0.0, v0, 0.0, 0.0), disturbance=DisturbanceConfig(kind="constant", amplitude=c, offset=0.0), output_rate=10.0)
    res = simulate(sc)
    peak = v0**2 / (2 * d2)  # the apex of the gap as the floats see it
    if margin < 0:
        assert peak < beta
        assert res.events == []
        return
    imps = _events(res, "impact")
    assert len(imps) == 1
    dt = math.sqrt(2 * (peak - beta) / d2)
    assert imps[0]["time"] == pytest.approx(t_apex - dt, abs=1e-8)
    assert imps[0]["relative_velocity"] == pytest.approx(d2 * dt, rel=1e-3)
    # the contact that follows: paper rule (omega_m > 0) holds it; the rigid teeth cannot pull
    if contact == "paper":
        assert [e["type"] for e in res.events] == ["impact", "contact"]
    else:
        assert [e["type"] for e in res.events] == ["impact"]
    _check_geometry(res)


# ----------------------------------------------------------------------------
# direct drive and sticking
# ----------------------------------------------------------------------------
def _rigid_body_gear_torque(plant, d: DisturbanceConfig, w0, t):
    """T_g along the rigid motion (eq 6) from omega_m(0) = w0 under T_m = 0, T_L = A sin(W t).

    J w' = -B w - A sin(W t)/N solved in closed form: w = w_p + (w0 - w_p(0)) exp(-a t).
    """
    N, J, B, Jl, Bl = plant.gear_ratio, plant.J, plant.B, plant.load_inertia, plant.load_damping
    A, W = d.amplitude, 2 * math.pi / d.period
    a = B / J
    cs = -A / (N * J)
    Pp = a * cs / (a * a + W * W)
    Qp = -W * cs / (a * a + W * W)
    t = np.asarray(t, dtype=float)
    w = Pp * np.sin(W * t) + Qp * np.cos(W * t) + (w0 - Qp) * np.exp(-a * t)
    TL = A * np.sin(W * t)
    wd = (-B * w - TL / N) / J
    return Jl / N * wd + Bl / N * w + TL


@pytest.mark.parametrize("contact", ["rigid", "paper"])
def test_direct_drive_beta_zero(contact):
    """beta = 0: always in contact; the rigid teeth change flank exactly where T_g changes sign."""
    from scipy.optimize import brentq

    plant = paper_table2(backlash=0.0, contact=contact)
    d = DisturbanceConfig(kind="sine", amplitude=0.05, period=0.8)
    w0 = 0.3
    sc = _sc(plant, duration=2.0, x0=(0.0, w0, 0.0, w0 / plant.gear_ratio), disturbance=d, output_rate=1000.0)
    res = simulate(sc)
    assert all(ev["type"] == "flank-change" for ev in res.events)
    assert np.all(res.plant_mode != 0)
    assert np.all(np.abs(res.gap) <= 1e-12 * (1 + np.abs(res.theta_m)))
    # the flank changes where T_g of the rigid motion crosses zero
    grid = np.linspace(0.0, 2.0, 4001)
    tg = _rigid_body_gear_torque(plant, d, w0, grid)
    roots = [brentq(lambda t: float(_rigid_body_gear_torque(plant, d, w0, t)), grid[i], grid[i + 1], xtol=1e-15)
             for i in np.nonzero(np.sign(tg[:-1]) * np.sign(tg[1:]) < 0)[0]]
    assert len(roots) >= 4
    flips = [ev["time"] for ev in res.events]
    assert len(flips) == len(roots)
    np.testing.assert_allclose(flips, roots, rtol=0, atol=1e-9)
    sides = [ev["side"] for ev in res.events]
    assert sides[0] == -int(np.sign(tg[0]))
    assert all(a == -b for a, b in zip(sides, sides[1:]))
    # the initial flank is the sign of T_g at t = 0
    assert res.plant_mode[0] == np.sign(tg[0])


@pytest.mark.parametrize("contact", ["rigid", "paper"])
def test_contact_survives_a_reversal_while_the_load_pushes(contact):
    """Start on +beta at zero relative speed (in contact from the start), T_m = 0, a load torque T_L =
    0.2 N m pressing the load back onto the motor's flank: the drive coasts to a stop and reverses *in
    contact*. For the paper model the speed rule ends the contact at omega_m = 0, but the free bodies
    would push through the wall, so the contact must go on (exit on torque) with no event recorded."""
    plant = paper_table2(contact=contact)
    N, beta, J, B = plant.gear_ratio, plant.backlash, plant.J, plant.B
    w0, TL = 1.0, 0.2
    sc = _sc(plant, duration=2.0, x0=(beta, w0, 0.0, w0 / N), output_rate=100.0,
             disturbance=DisturbanceConfig(kind="constant", amplitude=TL, offset=0.0))
    res = simulate(sc)
    assert res.events == []  # it starts in contact (on the flank at zero relative speed): no event at all
    assert np.all(res.plant_mode == 1)
    assert res.omega_m[0] > 0 > res.omega_m[-1]  # it did reverse
    # the rigid body of eq 6: J w' = -B w - T_L/N
    c = TL / N
    w = (w0 + c / B) * np.exp(-B * res.t / J) - c / B
    np.testing.assert_allclose(res.omega_m, w, rtol=1e-9, atol=1e-12)
    _check_geometry(res)


def _bouncing_ball(e, vstick, c=5.0):
    """Constant load torque c > 0 presses the gap onto +beta (delta'' = N c/J_l) from rest at delta = 0."""
    plant = _undamped(restitution=e, stick_velocity=vstick)
    d2 = plant.gear_ratio * c / plant.load_inertia
    v0 = math.sqrt(2 * plant.backlash * d2)
    t0 = math.sqrt(2 * plant.backlash / d2)
    return plant, DisturbanceConfig(kind="constant", amplitude=c, offset=0.0), d2, v0, t0


def _check_bounce_sequence_prefix(imps, e, d2, v0, t0, n, t_tol=1e-9, v_rel=1e-5):
    t = t0
    for k, ev in enumerate(imps[:n]):
        if k:
            t += 2 * v0 * e**k / d2
        assert ev["time"] == pytest.approx(t, abs=t_tol)
        assert ev["relative_velocity"] == pytest.approx(v0 * e**k, rel=v_rel)


def _check_bounce_sequence(res, e, d2, v0, t0, k_star, t_tol=2e-10, v_rel=2e-6):
    imps = _events(res, "impact")
    assert len(imps) == k_star + 1
    assert all(ev["bounced"] for ev in imps[:-1]) and not imps[-1]["bounced"]
    t = t0
    for k, ev in enumerate(imps):
        if k:
            t += 2 * v0 * e**k / d2  # flight of a bounce launched at e^k v0
        assert ev["side"] == 1
        assert ev["time"] == pytest.approx(t, abs=t_tol)
        assert ev["relative_velocity"] == pytest.approx(v0 * e**k, rel=v_rel)
    assert [ev["type"] for ev in res.events] == ["impact"] * len(imps) + ["contact"]
    # ... and it stays in contact on +beta
    after = res.t > res.events[-1]["time"]
    assert after.any() and np.all(res.plant_mode[after] == 1)


def test_sticking_bounds_the_bounces():
    """e = 0.9: bounces at v_k = 0.9^k v_0 until v_k < stick_velocity, then a plastic impact and contact.

    stick_velocity = 1e-3 rad/s: the last bounce is 4e-9 rad high, far above the
    rounding of the gap, so the count is an exact prediction, and the times
    and speeds match the analytic sequence to 2e-10 s / 2e-6 over the 82 impacts (the last, at 1e-3
    rad/s, to 1.2e-6: the state at an impact is composed of up to 62 dyadic steps, each rounded).
    """
    e, vstick = 0.9, 1e-3
    plant, d, d2, v0, t0 = _bouncing_ball(e, vstick)
    k_star = next(k for k in range(10000) if v0 * e**k < vstick)
    assert k_star > 50
    res = simulate(_sc(plant, duration=1.0, disturbance=d, output_rate=100.0))
    _check_bounce_sequence(res, e, d2, v0, t0, k_star)


def test_sticking_with_the_default_stick_velocity_finishes():
    """The same ball with the default stick_velocity = 1e-6 rad/s must still come to rest in finite time.

    By then the drive has turned ~12 rad, so the last bounces (v < 1e-5 rad/s,
    heights v^2/(2 delta'') < 1e-12 rad, a few hundred ulp of the gap) are
    rounding-limited: near v ~ 1e-6 rad/s a bounce is ~1 ulp of the gap high, so the
    count of the tail is arbitrary (measured: 313 against the ideal 147 + 1; 182 with
    the earlier closed-form engine), but it must stop, on time (the Zeno time to 1e-5 s).
    (Before the impact was located at the unguarded flank crossing the guard fed energy
    back and it never stopped.)
    """
    e = 0.9
    plant, d, d2, v0, t0 = _bouncing_ball(e, 1e-6)
    k_star = next(k for k in range(10000) if v0 * e**k < 1e-6)
    res = simulate(_sc(plant, duration=1.0, disturbance=d, output_rate=100.0, max_events=10 * k_star))
    imps = _events(res, "impact")
    assert k_star + 1 <= len(imps) <= 3 * k_star
    assert res.events[-1]["type"] == "contact"
    assert res.events[-1]["time"] == pytest.approx(t0 + 2 * v0 * e / (d2 * (1 - e)), abs=1e-5)
    # above the rounding-limited tail the sequence is the analytic one
    _check_bounce_sequence_prefix(imps, e, d2, v0, t0, n=60)


def test_event_budget_raises_with_time_and_state():
    """Without the sticking rule the bounces never stop (Zeno): the event budget stops the run."""
    e, budget = 0.9, 40
    plant, d, d2, v0, t0 = _bouncing_ball(e, 0.0)
    sc = _sc(plant, duration=1.0, disturbance=d, output_rate=100.0, max_events=budget)
    with pytest.raises(SimulationError) as info:
        simulate(sc)
    msg = str(info.value)
    m = re.search(r"t = ([0-9.eE+-]+) s", msg)
    assert m, msg
    t_fail = t0 + sum(2 * v0 * e**k / d2 for k in range(1, budget + 1))  # the (budget+1)-th impact
    assert float(m.group(1)) == pytest.approx(t_fail, abs=1e-6)
    assert "event budget" in msg and "theta_m" in msg
    # with the sticking rule back on and a budget that suffices it finishes
    res = simulate(sc.replace(plant=plant.replace(stick_velocity=1e-3), simulation=SimulationConfig(duration=1.0, output_rate=100.0, max_events=500)))
    assert budget < len(res.events) <= 500


# ----------------------------------------------------------------------------
# sampled-data vs continuous control
# ----------------------------------------------------------------------------
def _paper_sc(rate, reading, contact="paper", duration=2.0):
    return Scenario(
        "t1",
        paper_table2(contact=contact),
        ControllerConfig(reading=reading, sample_rate=rate, bounds=paper_table4_bounds()),
        simulation=SimulationConfig(duration=duration, output_rate=1000.0, rtol=1e-12, atol=1e-14),
    )


def test_sampled_converges_to_continuous_smooth():
    """Corrected reading, no events: the ZOH error falls ~10x per decade of sample rate (first order)."""
    cont = simulate(_paper_sc(0.0, "corrected"))
    errs = []
    for rate in (1e3, 1e4, 1e5):
        r = simulate(_paper_sc(rate, "corrected"))
        assert r.events == []
        errs.append(np.abs(r.theta_m - cont.theta_m).max())
    assert errs[2] < 1e-8
    for a, b in zip(errs, errs[1:]):
        assert 5.0 < a / b < 20.0


@pytest.mark.parametrize("contact", ["paper", "rigid"])
def test_sampled_converges_to_continuous_with_impact(contact):
    """Literal reading: the re-contact impact moves by O(h): (t_k - t_cont) * rate is the same for all rates."""
    cont = simulate(_paper_sc(0.0, "literal", contact, duration=0.5))
    t_c = cont.event_times("impact")[0]
    scaled = []
    for rate in (1e3, 1e4, 1e5):
        r = simulate(_paper_sc(rate, "literal", contact, duration=0.5))
        scaled.append((r.event_times("impact")[0] - t_c) * rate)
        if rate == 1e5:
            assert np.abs(r.theta_l - cont.theta_l).max() < 1e-6
    assert scaled[0] != 0.0
    np.testing.assert_allclose(scaled, scaled[0], rtol=0.05)


@pytest.mark.parametrize("rate, orate, test", [(10000.0, 1000.0, "1"), (10000.0, 333.0, "2"), (0.0, 1000.0, "1"),
                                               (0.0, 250.0, "2")])
def test_engines_write_every_output_cell(rate, orate, test):
    """simulate() hands the engines np.empty buffers: every cell of rows < n (events < n_ev) must be written.

    The buffer is prefilled with NaN here; output times off the sample grid (333 Hz at
    10 kHz) and Test 2's level steps take the exact paths. Guards the np.empty in simulate().
    """
    from gearplay.control.registry import spec_of
    from gearplay.layout import EV_COLS, FAIL_SIZE, OUT_COLS
    from gearplay.apps.paper.scenarios import scenario as paper_scenario
    from gearplay.model.contact import contact_of
    from gearplay.sim.chain import pack_chain
    from gearplay.sim.dopri5 import run_dopri5
    from gearplay.sim.driver import run_driver
    from gearplay.sim.packing import breakpoints_of as _breakpoints, packed as _packed

    sc = paper_scenario(f"test{test}", "paper-literal", duration=14.0 if test == "1" else 16.0)  # a reversal / a level step
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, sample_rate=rate),
                             simulation=dataclasses.replace(sc.simulation, output_rate=orate))
    P, D, R, RT, RV, C, CS, x0 = _packed(sc)
    sim = sc.simulation
    n_out = int(np.floor(sim.duration * orate + 1e-9)) + 1
    OUT = np.full((n_out, OUT_COLS), np.nan)
    EV = np.full((sim.max_events + 1, EV_COLS), np.nan)
    fail = np.zeros(FAIL_SIZE)
    spec = spec_of(sc.controller.kind)
    contact = contact_of(sc.plant.contact)
    if rate > 0:
        chain = pack_chain(sc, spec, n_out, int(np.ceil(sim.duration * rate)) + 1)
        status, n, n_ev, _ = run_driver(spec, contact, P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / rate, 1.0 / orate,
                                        OUT, EV, sim.max_events, fail, chain)
    else:
        status, n, n_ev, _ = run_dopri5(spec, contact, P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / orate, OUT, EV,
                                        sim.max_events, fail, _breakpoints(sc), sim.rtol, sim.atol)
    assert status == 0 and n == n_out and n_ev > 0
    assert np.isfinite(OUT[:n]).all(), np.argwhere(~np.isfinite(OUT[:n]))[:5]
    assert np.isfinite(EV[:n_ev]).all() and np.isnan(EV[n_ev]).all()
    ref = simulate(sc)
    np.testing.assert_array_equal(OUT[:n], ref.data)
    np.testing.assert_array_equal(EV[:n_ev], ref.events_raw)
    assert ref.events_raw.base is None or ref.events_raw.base.shape[0] == n_ev  # not a view of the buffer
