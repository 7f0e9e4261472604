"""Property tests (hypothesis) of event location on full runs of both compiled engines.

The plant is left to itself (controller kind ``"none"``: T_m = 0) or driven
by a small load torque, so that each mode is a linear system whose solution
is known in closed form (plant module docstring, eq 14)::

    backlash mode:  J_m omega_m' = -B_m omega_m,   J_l omega_l' = -B_l omega_l - T_L
    gap:            delta = theta_m - N theta_l,   flanks at delta = +/- beta

* no damping, T_L = 0: the relative speed v = omega_m - N omega_l is
  constant in free flight, so the first closure is at
  t1 = (beta - sigma delta0) / (sigma v0), sigma = sign(v0); after an
  impact v -> -e v (Newton) and the gap crosses 2 beta to the other flank:
  the whole impact sequence is analytic;
* no damping, constant T_L: delta'' = N T_L / J_l, a quadratic in t;
* damping, T_L = 0: omega(t) = omega0 exp(-a t), a = B/J of each body,
  delta(t) = delta0 + omega_m0 E(a_m, t) - N omega_l0 E(a_l, t) with
  E(a, t) = (1 - exp(-a t))/a; its first root is found here by bracketing
  on the pieces where delta is monotone and Brent's method (scipy).

Engines: ``sampled`` (controller.sample_rate = 1000 Hz: the closed-form
per-mode step, events located inside the sample) and ``continuous``
(sample_rate = 0: compiled DOPRI5 with dense output). The paper's
controller (``paper-smc``, continuous engine) is checked for the
statements that hold whatever the torque.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import free_plant_scenario
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

import gearplay
from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import PlantParams, paper_table2
from conftest import accelerations_at, propagate
from gearplay.layout import FREE
from gearplay.model.plant import angular_momentum, kinetic_energy
from gearplay.results.result import COLUMNS

EPS = np.finfo(float).eps
I_T, I_TM, I_WM, I_TL, I_WL = (COLUMNS.index(c) for c in ("t", "theta_m", "omega_m", "theta_l", "omega_l"))
I_TORQUE, I_MODE = COLUMNS.index("torque"), COLUMNS.index("plant_mode")
STATE = [I_TM, I_WM, I_TL, I_WL]

DURATION = 2.0  # s
SAMPLE_RATE = 1000.0  # Hz, the sampled engine's
ENGINES = {"sampled": SAMPLE_RATE, "continuous": 0.0}
TIME_TOL = 1e-9  # s: a located event time against the analytic one
# s: how closely the engines place an event on the zero of its function (bisection to
# ~1e-14 (1 + t) s on the closed form in the sampled engine, on the dense output in the
# continuous one); a quantity q that vanishes at the event is allowed |q'| T_RES there
T_RES = 1e-12
# the continuous engine's integrator tolerances for the runs checked against closed forms
# (with damping the solution is an exponential, which DOPRI5 follows to ~rtol; the defaults
# 1e-9 / 1e-11 would allow event-time errors of ~1e-9 s over the run)
CONT_TOL = {"rtol": 1e-12, "atol": 1e-14}

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _log_uniform(lo_exp: float, hi_exp: float):
    return st.floats(lo_exp, hi_exp, allow_nan=False).map(lambda z: 10.0**z)


RESTITUTION = st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0, allow_nan=False))
# restitution whose rebound speed e |v| is resolved in floating point (e = 1e-100 leaves v_rel = 0
# exactly after the "bounce", and the bodies, stuck in all but name, re-close at rounding level)
RESOLVED_RESTITUTION = st.one_of(st.just(0.0), st.just(1.0), st.floats(1e-3, 1.0))


@st.composite
def plants(draw, damped: bool, restitution=RESTITUTION, contact=st.sampled_from(["rigid", "paper"])):
    """Random physical plants; ``damped``: B_m, B_l drawn (a = B/J up to 2 1/s), else zero."""
    jm = draw(_log_uniform(-3, 0))
    jl = draw(_log_uniform(-2, 1))
    return PlantParams(
        motor_inertia=jm,
        load_inertia=jl,
        motor_damping=jm * draw(st.floats(0.0, 2.0)) if damped else 0.0,
        load_damping=jl * draw(st.floats(0.0, 2.0)) if damped else 0.0,
        gear_ratio=draw(_log_uniform(-0.3, 1.3)),
        backlash=draw(_log_uniform(-3, -0.5)),
        restitution=draw(restitution),
        contact=draw(contact),
    )


@st.composite
def starts(draw, p: PlantParams, t1=st.floats(0.0123, 1.5)):
    """Initial state inside the gap whose free, undamped flight closes on flank sigma at t1.

    Returns (x0, sigma, t1): t1 recomputed from the rounded x0 (the analytic closure time).
    """
    N, beta = p.gear_ratio, p.backlash
    sigma = draw(st.sampled_from([-1, 1]))
    theta_m = draw(st.floats(-1.0, 1.0))
    delta = beta * draw(st.floats(-0.95, 0.95))
    theta_l = (theta_m - delta) / N
    omega_l = draw(st.floats(-5.0, 5.0)) / N
    v0 = sigma * (beta - sigma * delta) / draw(t1)
    omega_m = N * omega_l + v0
    x0 = (theta_m, omega_m, theta_l, omega_l)
    d0, v = _gap(p, x0), omega_m - N * omega_l
    return x0, sigma, (beta - sigma * d0) / (sigma * v)


def _gap(p: PlantParams, x) -> float:
    return x[0] - p.gear_ratio * x[2]


def _run(p, x0, engine, **kw):
    extra = CONT_TOL if engine == "continuous" else {}
    sc = free_plant_scenario(p, x0, duration=DURATION, sample_rate=ENGINES[engine], **{**extra, **kw})
    return gearplay.simulate(sc)


def _check_times(res, duration=DURATION):
    t = np.array([e["time"] for e in res.events])
    assert np.all(t > 0.0) and np.all(t <= duration), t
    assert np.all(np.diff(t) >= 0.0), "events out of time order"
    return t


def _state_at_event(res, t_ev, after=0.0):
    """(row index, mode, state at t_ev + after, domega_m/dt) from the last output row strictly before t_ev.

    The exact solution of the row's mode with T_m = 0 (conftest.propagate): valid when no event lies
    between that row and t_ev (the caller checks); ``after`` > 0 extrapolates the same mode.
    """
    sc = res.scenario
    k = int(np.searchsorted(res.data[:, I_T], t_ev, side="left")) - 1
    row = res.data[k]
    tau = t_ev - row[I_T] + after
    mode = int(row[I_MODE])
    out = propagate(sc.plant, sc.disturbance, row[STATE], row[I_T], 0.0, mode, tau)
    if mode != FREE:  # the load on the flank, as the rigid pair holds it
        out[2] = (out[0] - mode * sc.plant.backlash) / sc.plant.gear_ratio
        out[3] = out[1] / sc.plant.gear_ratio
    wdm, _ = accelerations_at(sc.plant, sc.disturbance, row[I_T] + tau, out, 0.0, mode)
    return k, mode, out, wdm


def _time_tol(res, t, v) -> float:
    """Allowed |t_located - t_analytic| for a closure at t reached at relative speed v [rad/s].

    TIME_TOL, plus what the rounding of the positions does to a crossing time: the sampled
    engine advances theta_m and theta_l one sample at a time, so by t they carry up to
    ~ (t / h) eps (|theta_m| + N |theta_l|) of accumulated rounding, which moves the crossing
    of a gap closing at speed |v| by that over |v| (4x margin; the continuous engine, with far
    fewer steps, is held to the same). Matters only for slow closures at large angles (e.g.
    |v| = 6e-5 rad/s at theta ~ 1 rad after 1000 samples: 1e-9 s).
    """
    p = res.scenario.plant
    rows = res.data[res.data[:, I_T] <= t + 1.0 / res.scenario.simulation.output_rate]
    size = float(np.max(np.abs(rows[:, I_TM]) + p.gear_ratio * np.abs(rows[:, I_TL])))
    return TIME_TOL + 4 * EPS * size * (1.0 + t * SAMPLE_RATE) / max(abs(v), 1e-300)


def _gap_tol(p: PlantParams, x, t, engine) -> float:
    """Allowed |delta - sigma beta| at a closure located at t (state x there).

    Rounding of theta_m - N theta_l, plus the event-time resolution times the gap's rate, plus
    (continuous engine) 100 x the integrator's local tolerance on theta_m and N theta_l: the
    output row the state is rebuilt from is DOPRI5's solution, not the closed form.
    """
    N = p.gear_ratio
    size = abs(x[0]) + N * abs(x[2])
    tol = 64 * EPS * (size + p.backlash) + abs(x[1] - N * x[3]) * T_RES * (1.0 + t)
    if engine == "continuous":
        tol += 100.0 * (CONT_TOL["rtol"] * size + (1.0 + N) * CONT_TOL["atol"])
    return tol


def _first_root(f, t_split, T):
    """Smallest t in (0, T] with f(t) = 0, f monotone on the pieces cut at ``t_split`` (or None)."""
    cuts = [0.0] + sorted(s for s in t_split if 0.0 < s < T) + [T]
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        flo, fhi = f(lo), f(hi)
        if flo == 0.0 and lo > 0.0:
            return lo
        if (flo < 0.0) != (fhi < 0.0) or fhi == 0.0:
            return brentq(f, lo, hi, xtol=1e-16, rtol=4 * EPS, maxiter=500)
    return None


def _first_closure(gap, t_ext, beta, T):
    """(t, sigma) of the first time |gap(t)| = beta in (0, T], gap monotone between the ``t_ext``."""
    best = None
    for sigma in (1, -1):
        t = _first_root(lambda s: sigma * gap(s) - beta, t_ext, T)
        if t is not None and (best is None or t < best[0]):
            best = (t, sigma)
    return best


# ----------------------------------------------------------------------------
# the first closure against closed forms
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("engine", list(ENGINES))
@SETTINGS
@given(data=st.data())
def test_first_closure_of_free_flight_is_analytic(engine, data):
    p = data.draw(plants(damped=False))
    x0, sigma, t1 = data.draw(starts(p))
    res = _run(p, x0, engine)
    _check_times(res)
    ev = res.events[0]
    assert ev["type"] == "impact" and ev["side"] == sigma
    v0 = x0[1] - p.gear_ratio * x0[3]
    assert abs(ev["time"] - t1) <= _time_tol(res, t1, v0), (ev["time"], t1)
    assert abs(ev["relative_velocity"] - v0) <= 1e-12 * (abs(x0[1]) + p.gear_ratio * abs(x0[3]))
    # the gap at the located time, from the output row before it and the closed form of the mode
    _, mode, x, _ = _state_at_event(res, ev["time"])
    assert mode == FREE
    assert abs(_gap(p, x) - sigma * p.backlash) <= _gap_tol(p, x, ev["time"], engine)


@pytest.mark.parametrize("engine", list(ENGINES))
@SETTINGS
@given(data=st.data())
def test_first_closure_under_constant_load_torque_is_analytic(engine, data):
    """No damping, T_L constant: delta(t) = delta0 + v0 t + 1/2 (N T_L / J_l) t^2."""
    p = data.draw(plants(damped=False))
    x0, _, _ = data.draw(starts(p, t1=st.floats(0.05, 1.5)))
    N, beta = p.gear_ratio, p.backlash
    # |T_L| up to what moves the gap by ~ 4 beta in the run
    TL = data.draw(st.floats(-1.0, 1.0)) * 8.0 * beta * p.load_inertia / (N * DURATION**2)
    dist = DisturbanceConfig(kind="constant", amplitude=TL, offset=0.0)
    d0, v0, acc = _gap(p, x0), x0[1] - N * x0[3], N * TL / p.load_inertia
    gap = lambda t: d0 + v0 * t + 0.5 * acc * t * t  # noqa: E731
    t_ext = [-v0 / acc] if acc != 0.0 else []
    first = _first_closure(gap, t_ext, beta, DURATION)
    assume(first is not None)
    t1, sigma = first
    # a transversal crossing: the closure time is well conditioned (the engine guards against grazes)
    speed = sigma * (v0 + acc * t1)
    assume(speed > 1e-3 * beta)
    res = _run(p, x0, engine, disturbance=dist)
    _check_times(res)
    ev = res.events[0]
    assert ev["type"] == "impact" and ev["side"] == sigma
    assert abs(ev["time"] - t1) <= _time_tol(res, t1, speed), (ev["time"], t1)
    assert abs(ev["relative_velocity"] - sigma * speed) <= 1e-9 * (abs(v0) + abs(acc) * DURATION)


@pytest.mark.parametrize("engine", list(ENGINES))
@SETTINGS
@given(data=st.data())
def test_first_closure_with_damping_is_analytic(engine, data):
    """T_L = 0, viscous friction on both bodies: delta(t) = delta0 + w_m0 E(a_m, t) - N w_l0 E(a_l, t)."""
    p = data.draw(plants(damped=True))
    x0, _, _ = data.draw(starts(p))
    N, beta = p.gear_ratio, p.backlash
    am, al = p.motor_damping / p.motor_inertia, p.load_damping / p.load_inertia
    wm0, wl0 = x0[1], x0[3]

    def E(a, t):
        """(1 - exp(-a t)) / a, by its series where a t is small (a may be subnormal)."""
        z = a * t
        return t * (1.0 - z / 2.0 + z * z / 6.0) if z < 1e-6 else -math.expm1(-z) / a

    gap = lambda t: _gap(p, x0) + wm0 * E(am, t) - N * wl0 * E(al, t)  # noqa: E731
    rate = lambda t: wm0 * math.exp(-am * t) - N * wl0 * math.exp(-al * t)  # noqa: E731
    # delta' = 0 at most once: w_m0 exp(-a_m t) = N w_l0 exp(-a_l t)
    ratio = wm0 / (N * wl0) if wl0 != 0.0 else 0.0
    t_ext = [math.log(ratio) / (am - al)] if ratio > 0.0 and am != al else []
    first = _first_closure(gap, t_ext, beta, DURATION)
    assume(first is not None)
    t1, sigma = first
    assume(sigma * rate(t1) > 1e-3 * beta)
    res = _run(p, x0, engine)
    _check_times(res)
    ev = res.events[0]
    assert ev["type"] == "impact" and ev["side"] == sigma
    assert abs(ev["time"] - t1) <= _time_tol(res, t1, rate(t1)), (ev["time"], t1)
    assert abs(ev["relative_velocity"] - rate(t1)) <= 1e-9 * (abs(wm0) + N * abs(wl0))


@SETTINGS
@given(data=st.data())
def test_sampled_engine_locates_an_event_inside_its_sample(data):
    """At 1 kHz the analytic closure time is off the sample grid: the located time is it, not a grid point."""
    p = data.draw(plants(damped=False))
    x0, sigma, t1 = data.draw(starts(p))
    h = 1.0 / SAMPLE_RATE
    off_grid = abs(t1 / h - round(t1 / h)) * h
    assume(off_grid > 1e-6)
    res = _run(p, x0, "sampled", output_rate=50.0)  # output rows every 20 samples
    t_ev = res.events[0]["time"]
    tol = _time_tol(res, t1, x0[1] - p.gear_ratio * x0[3])
    assume(tol <= 1e-8)  # a well-conditioned closure (almost all): the check below then means something
    assert abs(t_ev - t1) <= tol
    assert abs(t_ev / h - round(t_ev / h)) * h > 1e-6 - tol  # not snapped to the sample grid
    assert abs(t_ev * 50.0 - round(t_ev * 50.0)) / 50.0 > 0.0  # nor to the output grid


DT = 1e-6  # s, the step of the one-sided rate estimates


def _gear_torque(p: PlantParams, dist: DisturbanceConfig, t, x, wdm):
    """T_g = J_l/N omega_m' + B_l/N omega_m + T_L(t) in contact (eq 3) and the size of its terms.

    T_L(t) = A sin(2 pi t / period + phase) written out from the configuration.
    """
    N = p.gear_ratio
    TL = dist.amplitude * math.sin(2 * math.pi / dist.period * t + dist.phase)
    terms = (p.load_inertia / N * wdm, p.load_damping / N * x[1], TL)
    return sum(terms), sum(abs(v) for v in terms)


# ----------------------------------------------------------------------------
# whole runs
# ----------------------------------------------------------------------------
def _analytic_impacts(p: PlantParams, x0, T):
    """The impact sequence of the undamped plant with T_m = T_L = 0 on (0, T].

    Rows (time, type, side, v_rel, energy_lost, bounced); rigid and paper contact
    alike (with no torque at all a contact once made never ends under either rule).
    """
    N, beta = p.gear_ratio, p.backlash
    mu = p.reduced_inertia
    v = x0[1] - N * x0[3]
    if v == 0.0:
        return []
    sigma = 1 if v > 0 else -1
    t = (beta - sigma * _gap(p, x0)) / (sigma * v)
    rows = []
    while t <= T:
        e = p.restitution if abs(v) >= p.stick_velocity else 0.0
        rows.append((t, "impact", sigma, v, 0.5 * mu * (1 - e * e) * v * v, e > 0.0))
        if e == 0.0:
            rows.append((t, "contact", sigma, 0.0, 0.0, False))
            break
        v = -e * v
        if v == 0.0:
            break
        sigma = -sigma
        t += 2.0 * beta / abs(v)
    return rows


@pytest.mark.parametrize("engine", list(ENGINES))
@SETTINGS
@given(data=st.data())
def test_undamped_impact_sequence_energy_and_momentum(engine, data):
    p = data.draw(plants(damped=False, restitution=RESOLVED_RESTITUTION))
    x0, _, _ = data.draw(starts(p))
    res = _run(p, x0, engine)
    t = _check_times(res)
    want = _analytic_impacts(p, x0, DURATION)
    got = res.events
    # an analytic impact within a few ulp of the end of the run may fall either side of it
    if want and len(got) == len(want) - 1 - (want[-1][1] == "contact") and DURATION - want[-1][0] < 1e-9:
        want = want[: len(got)]
    assert [(g["type"], g["side"], g["bounced"]) for g in got] == [w[1:3] + (w[5],) for w in want]
    vscale = abs(x0[1]) + p.gear_ratio * abs(x0[3])
    tol = 0.0
    for g, w in zip(got, want):
        # an impact placed late by dt delays all later ones by dt: the time allowances add up
        tol += _time_tol(res, w[0], w[3]) if w[1] == "impact" else 0.0
        assert abs(g["time"] - w[0]) <= tol, (g, w, tol)
        assert abs(g["relative_velocity"] - w[3]) <= 1e-12 * vscale
        assert abs(g["energy_lost"] - w[4]) <= 1e-12 * (p.reduced_inertia * vscale**2)
    # energy balance over the run: what the rows lose is what the impacts report lost
    ke = kinetic_energy(p, res.data[:, STATE])
    lost = sum(g["energy_lost"] for g in got)
    assert abs((ke[0] - ke[-1]) - lost) <= 1e-12 * ke[0] + 1e-300
    # no external torque: the motor-side momentum J_m omega_m + (J_l/N) omega_l never changes
    L = angular_momentum(p, res.data[:, STATE])
    L_scale = p.motor_inertia * abs(x0[1]) + p.load_inertia / p.gear_ratio * abs(x0[3])
    assert np.max(np.abs(L - L[0])) <= 1e-12 * L_scale
    assert len(t) == len(got)


@pytest.mark.parametrize("engine", list(ENGINES))
@SETTINGS
@given(data=st.data())
def test_kinetic_energy_never_increases_without_input(engine, data):
    """T_m = T_L = 0, B_m, B_l >= 0, any e and contact rule: KE over the output rows is non-increasing."""
    p = data.draw(plants(damped=data.draw(st.booleans())))
    x0, _, _ = data.draw(starts(p, t1=st.floats(0.0123, 0.5)))
    res = _run(p, x0, engine, output_rate=1000.0)
    _check_times(res)
    ke = kinetic_energy(p, res.data[:, STATE])
    rise = np.diff(ke)
    assert np.max(rise) <= 64 * EPS * ke[0], (np.max(rise), ke[0])
    assert np.all(np.array([g["energy_lost"] for g in res.events]) >= 0.0)


@pytest.mark.parametrize("engine", list(ENGINES))
@SETTINGS
@given(data=st.data())
def test_events_lie_on_the_flanks_with_damping_and_a_load_torque(engine, data):
    """Damping and a sine load torque (the modes still linear): every event's own condition holds there.

    impact: the gap is at sigma beta (state rebuilt from the row before with the
    closed form of the mode), the bodies approach, the loss is 1/2 mu (1-e^2) v^2;
    contact: at the time and flank of a plastic impact; separation (rigid): the gear
    torque T_g = J_l/N omega_m' + B_l/N omega_m + T_L (eq 3) is zero there.
    """
    p = data.draw(plants(damped=True))
    x0, _, _ = data.draw(starts(p, t1=st.floats(0.0123, 0.5)))
    N, beta, mu = p.gear_ratio, p.backlash, p.reduced_inertia
    # T_L amplitude: up to what moves the gap by ~ 4 beta over a period
    period = data.draw(st.floats(0.2, 2.0))
    amp = data.draw(st.floats(-1.0, 1.0)) * 8.0 * beta * p.load_inertia / (N * period**2)
    dist = DisturbanceConfig(kind="sine", amplitude=amp, period=period, phase=data.draw(st.floats(0.0, 6.3)))
    res = _run(p, x0, engine, disturbance=dist, output_rate=1000.0)
    t = _check_times(res)
    ev = res.events
    for i, g in enumerate(ev):
        if g["type"] == "contact":
            assert i > 0 and ev[i - 1]["type"] == "impact" and not ev[i - 1]["bounced"]
            assert (ev[i - 1]["time"], ev[i - 1]["side"]) == (g["time"], g["side"])
            continue
        k, mode, x, wdm = _state_at_event(res, g["time"])
        if i > 0 and t[i - 1] >= res.data[k, I_T]:
            continue  # another event between the row and this one: the closed form from the row does not hold
        sigma = g["side"]
        if g["type"] == "impact":
            assert mode == FREE
            assert abs(_gap(p, x) - sigma * beta) <= _gap_tol(p, x, g["time"], engine)
            assert sigma * g["relative_velocity"] >= 0.0
            assert abs(g["relative_velocity"] - (x[1] - N * x[3])) <= 1e-9 * (abs(x[1]) + N * abs(x[3])) + 1e-12
            e = p.restitution if abs(g["relative_velocity"]) >= p.stick_velocity else 0.0
            want = 0.5 * mu * (1 - e * e) * g["relative_velocity"] ** 2
            assert abs(g["energy_lost"] - want) <= 1e-12 * want + 1e-300
            assert g["bounced"] == (e > 0.0)
        elif g["type"] == "separation":
            assert mode == sigma
            # T_g and omega_m at the event and DT later (their rates, for the time resolution)
            tg, tg_scale = _gear_torque(p, dist, g["time"], x, wdm)
            _, _, x2, wdm2 = _state_at_event(res, g["time"], after=DT)
            tg2, _ = _gear_torque(p, dist, g["time"] + DT, x2, wdm2)
            tg_tol = abs(tg2 - tg) / DT * T_RES * (1.0 + g["time"]) + 1e-10 * tg_scale + 1e-15
            torque_exit = abs(tg) <= tg_tol
            if p.contact == "rigid":  # teeth cannot pull: contact ends where T_g reaches zero
                assert torque_exit, (g, tg, tg_tol)
            else:  # paper rule: where omega_m reaches zero, or (the wall having held) where T_g does
                w_tol = abs(x2[1] - x[1]) / DT * T_RES * (1.0 + g["time"]) + 1e-10 * abs(x0[1]) + 1e-13
                assert torque_exit or abs(x[1]) <= w_tol, (g, x, tg, tg_tol)
        else:
            pytest.fail(f"unexpected event {g}")
    # the gap never leaves the play at any output row
    gap = res.data[:, I_TM] - N * res.data[:, I_TL]
    assert np.max(np.abs(gap)) <= beta + 1e-12 * (1.0 + np.max(np.abs(res.data[:, I_TM])))


# ----------------------------------------------------------------------------
# the paper's controller (continuous engine, the paper's setting)
# ----------------------------------------------------------------------------
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    restitution=RESTITUTION,
    contact=st.sampled_from(["rigid", "paper"]),
    gap_frac=st.floats(-0.95, 0.95),
    omega_l=st.floats(-1.0, 1.0),
    vrel=st.floats(-2.0, 2.0),
)
def test_paper_smc_continuous_events_are_consistent(restitution, contact, gap_frac, omega_l, vrel):
    """paper-smc on the continuous engine: times in (0, T] and ordered, impacts approach with the analytic loss.

    The torque is state feedback here, so no closed form of the run: only what every run must satisfy.
    """
    p = paper_table2(restitution=restitution, contact=contact)
    N, beta = p.gear_ratio, p.backlash
    x0 = (beta * gap_frac, N * omega_l + vrel, 0.0, omega_l)
    sc = Scenario(
        "paper-smc-events",
        p,
        ControllerConfig(kind="paper-smc", sample_rate=0.0),
        reference=ReferenceConfig(kind="sine", amplitude=0.5, period=1.0),
        disturbance=DisturbanceConfig(kind="sine", amplitude=0.00035, period=1.0),
        simulation=SimulationConfig(duration=DURATION, output_rate=1000.0, initial_state=x0),
    )
    res = gearplay.simulate(sc)
    _check_times(res)
    mu = p.reduced_inertia
    for g in res.events:
        if g["type"] == "impact":
            v = g["relative_velocity"]
            assert g["side"] * v >= 0.0
            e = p.restitution if abs(v) >= p.stick_velocity else 0.0
            assert abs(g["energy_lost"] - 0.5 * mu * (1 - e * e) * v * v) <= 1e-12 * 0.5 * mu * v * v + 1e-300
            assert g["bounced"] == (e > 0.0)
    gap = res.data[:, I_TM] - N * res.data[:, I_TL]
    assert np.max(np.abs(gap)) <= beta * (1 + 1e-9)
