"""The fast sampled-data path against the exact per-sample path, its no-event bound, and ``gearplay bench``.

No timing assertions: speed is what ``gearplay bench`` reports; these tests
check that the fast path computes the same thing.
"""

import math

import numpy as np
import pytest

from gearplay.apps.bench import _engine_run
from gearplay.apps.bench import test1 as paper_test1
from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.model.disturbance import pack_disturbance
from gearplay.model.plant import pack_plant
from gearplay.layout import (D_AMP, D_OFFSET, D_PHASE, D_W, EV_T, FREE, P_BETA, P_BL, P_BM, P_CMESH, P_FSL, P_FSM, P_JL,
                             P_JM, P_KMESH, P_LAG, P_N)

STEPS = ReferenceConfig(kind="steps", times=(0, 15, 35, 55, 75), values=(1, -2, 0.5, -1.5, -0.75))


def _cases():
    t2 = Scenario("t2", paper_table2(contact="paper"), ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
                  reference=STEPS, simulation=SimulationConfig(duration=40.0))
    bouncy = Scenario("bouncy", paper_table2(contact="rigid", restitution=0.5),
                      ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
                      reference=STEPS, simulation=SimulationConfig(duration=20.0, output_rate=333.0))
    limited = Scenario("limited", paper_table2(contact="paper", restitution=0.3),
                       ControllerConfig(reading="literal", bounds=paper_table4_bounds(), torque_limit=0.5, sample_rate=2000.0),
                       simulation=SimulationConfig(duration=30.0))
    constant = Scenario("constant", paper_table2(contact="rigid", restitution=0.8),
                        ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
                        reference=ReferenceConfig(kind="point-to-point", times=STEPS.times, values=STEPS.values),
                        disturbance=DisturbanceConfig(kind="constant", amplitude=0.0003),
                        simulation=SimulationConfig(duration=20.0))
    return {"test1": (paper_test1(30.0), 1e-9), "test2": (t2, 1e-9), "bouncy": (bouncy, 1e-8), "torque-limit": (limited, 1e-8),
            "constant-load": (constant, 1e-8)}


@pytest.mark.parametrize("name", list(_cases()))
def test_fast_path_agrees_with_the_exact_path(name):
    """Same events in the same order, event times to 1e-9 s, states to rounding (amplified by the bounces)."""
    sc, tol = _cases()[name]
    fast = _engine_run(sc, exact=False)
    exact = _engine_run(sc, exact=True)
    assert len(exact.events_raw) >= 2  # the run exercises the event machinery
    assert fast.data.shape == exact.data.shape
    assert np.array_equal(fast.t, exact.t)
    assert np.array_equal(fast.events_raw[:, 1:3], exact.events_raw[:, 1:3])  # types and sides
    assert np.max(np.abs(fast.events_raw[:, EV_T] - exact.events_raw[:, EV_T])) <= 1e-9
    assert np.max(np.abs(fast.events_raw[:, 3:5] - exact.events_raw[:, 3:5])) <= 1e-6  # v_rel, energy lost
    assert np.max(np.abs(fast.x - exact.x)) <= tol
    assert np.max(np.abs(fast.torque - exact.torque)) <= 1e3 * tol
    assert np.array_equal(fast.plant_mode, exact.plant_mode) and np.array_equal(fast.controller_mode, exact.controller_mode)
    assert np.max(np.abs(fast.data[:, 8:12] - exact.data[:, 8:12])) <= 1e3 * tol  # sliding, x1d, x3d, T_L


def test_fast_path_is_the_default_engine():
    sc = paper_test1(5.0)
    from gearplay.sim.run import simulate

    assert np.array_equal(simulate(sc).data, _engine_run(sc, exact=False).data)


def _exact_crossing(table, P, D, mode, aux, x, u, t, h, n_points=64, dm=1, dl=1, q=0.0):
    """True if an active event function of the contact model is > 0 somewhere in (0, h]: the exact solution
    (:func:`gearplay.sim.propagator.fill_block` from the start, no composition) at n_points and, between
    them, at the maxima of the cubic Hermite of each function's values and slopes. ``dm``, ``dl``: the
    bodies' friction directions (0: stuck); ``q``: the actuator lag's part of the motor torque (P[P_LAG])."""
    from gearplay.sim.propagator import fill_block, new_work
    from gearplay.sim.walk import cubic_crit

    kinds = np.zeros(4, dtype=np.int64)
    sigmas = np.zeros(4, dtype=np.int64)
    n = table.active_events(P, mode, dm, dl, aux, kinds, sigmas)
    lm = table.linear_mode(P, mode, dm, dl, aux)
    A, E, WK = new_work()
    kind = table.mode_matrix(P, lm, A, E[:4], E[4:])
    g = np.zeros(4)
    x5 = np.r_[x, q]
    table.forcing(P, D, x5, u, mode, dm, dl, lm, g)
    block = np.zeros((4, 11))
    lag = P[P_LAG]

    def at(tau):
        fill_block(P, D, kind, A, E[:4], E[4:], lag, tau, block, WK)
        y = block[:, :4] @ x + block[:, 4:8] @ g + block[:, 8] * math.sin(D[D_W] * t) + block[:, 9] * math.cos(D[D_W] * t)
        qt = q * math.exp(-tau / lag) if lag > 0.0 else 0.0
        y = np.r_[y + block[:, 10] * q, qt]
        TL = D[D_OFFSET] + D[D_AMP] * math.sin(D[D_W] * (t + tau) + D[D_PHASE])
        dTL = D[D_AMP] * D[D_W] * math.cos(D[D_W] * (t + tau) + D[D_PHASE])
        am, al = table.accelerations(P, TL, y, u + qt, mode, dm, dl)
        return [table.event_g(kinds[i], sigmas[i], P, TL, dTL, y, am, al, u + qt, mode, dm, dl) for i in range(n)]

    prev = at(0.0)
    if any(gv > 0.0 for gv, _ in prev):
        return True
    taus = np.linspace(0.0, h, n_points + 1)
    for a, b in zip(taus[:-1], taus[1:]):
        cur = at(b)
        if any(gv > 0.0 for gv, _ in cur):
            return True
        for (g0, d0), (g1, d1) in zip(prev, cur):
            for r in cubic_crit(g0, d0, g1, d1, b - a):
                if 0.0 < r < 1.0 and any(gv > 0.0 for gv, _ in at(a + r * (b - a))):
                    return True
        prev = cur
    return False


@pytest.mark.parametrize("contact", ["paper", "rigid"])
def test_no_event_bound_never_hides_an_event(contact):
    """Wherever the a-priori bound of the rigid-teeth models says "no event in (0, h]", the exact solution has none.

    States are drawn close to the flanks (gap margins 1e-14..1e-2 rad, speeds up to 10 rad/s) and,
    in contact, near a speed reversal or a torque sign change, so that both answers of the bound occur.
    """
    from gearplay.model.contact import contact_of

    table = contact_of(contact).table()
    rng = np.random.default_rng(12345)
    P = pack_plant(paper_table2(contact=contact))
    D = pack_disturbance(DisturbanceConfig(amplitude=0.035, period=0.5))  # 100x the paper's T_L, 100x faster
    K = table.bound_consts(P, D)
    N, beta = P[P_N], P[P_BETA]
    skipped = found = 0
    for i in range(600):
        h = 10.0 ** rng.uniform(-5, -2)
        t = rng.uniform(0, 100)
        u = rng.uniform(-0.5, 0.5)
        mode = int(rng.choice([FREE, 1, -1]))
        aux = 0
        x = np.empty(4)
        x[0] = rng.uniform(-10, 10)
        if mode == FREE:
            side = rng.choice([1.0, -1.0])
            gap = side * (beta - 10.0 ** rng.uniform(-14, -2))
            x[1] = rng.normal() * 10.0 ** rng.uniform(-6, 1)
            x[2] = (x[0] - gap) / N
            x[3] = (x[1] - rng.normal() * 10.0 ** rng.uniform(-6, 1)) / N
        else:
            x[1] = mode * 10.0 ** rng.uniform(-9, 0) * rng.choice([1.0, 1.0, -1.0])
            x[2] = (x[0] - mode * beta) / N
            x[3] = x[1] / N
            aux = 1 if (contact == "paper" and rng.uniform() < 0.5) else 0  # paper: leaving on speed or on torque
            if aux == 0:
                # input near the one that makes the gear torque vanish, either side of it
                Jm, Jl, Bm, Bl = P[P_JM], P[P_JL], P[P_BM], P[P_BL]
                J, B = Jm + Jl / N**2, Bm + Bl / N**2
                TL = D[D_OFFSET] + D[D_AMP] * math.sin(D[D_W] * t + D[D_PHASE])
                u0 = B * x[1] + TL / N - J * N / Jl * (Bl / N * x[1] + TL)
                u = u0 + rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-12, -1)
        TL0 = D[D_OFFSET] + D[D_AMP] * math.sin(D[D_W] * t + D[D_PHASE])
        safe = table.no_event(K, mode, 1, 1, aux, h, np.r_[x, 0.0], u, TL0)
        hit = _exact_crossing(table, P, D, mode, aux, x, u, t, h)
        if safe:
            skipped += 1
            assert not hit, (i, mode, aux, x, u, t, h)
        if hit:
            found += 1
    assert skipped > 100 and found > 40  # both outcomes exercised


@pytest.mark.parametrize("contact", ["paper", "rigid"])
def test_rigid_no_event_bound_with_friction_and_a_lag_never_hides_an_event(contact):
    """The rigid-teeth models' bound with friction (both bodies, breakaway 1.5 x Coulomb) and an actuator lag's part:
    wherever it says "no event in (0, h]", the exact solution has none (states as in the test above, plus the
    friction directions, stuck bodies and pairs near breakaway, and lag parts)."""
    from gearplay.model.contact import contact_of

    table = contact_of(contact).table()
    rng = np.random.default_rng(777)
    P = pack_plant(paper_table2(contact=contact, motor_coulomb=0.004, load_coulomb=0.02, motor_static=0.006, load_static=0.03))
    P[P_LAG] = 2e-4
    D = pack_disturbance(DisturbanceConfig(amplitude=0.035, period=0.5))
    K = table.bound_consts(P, D)
    N, beta = P[P_N], P[P_BETA]
    skipped = found = 0
    for i in range(600):
        h = 10.0 ** rng.uniform(-5, -3)
        t = rng.uniform(0, 100)
        u = rng.uniform(-0.5, 0.5)
        mode = int(rng.choice([FREE, 1, -1]))
        aux = 1 if (contact == "paper" and mode != FREE and rng.uniform() < 0.3) else 0
        q = 0.0 if rng.uniform() < 0.3 else rng.uniform(-0.4, 0.4) * 10.0 ** rng.uniform(-4, 0)
        x = np.empty(4)
        x[0] = rng.uniform(-10, 10)
        mag = lambda: 10.0 ** (rng.uniform(-2, 1) if rng.uniform() < 0.85 else rng.uniform(-9, -2))  # noqa: E731
        if mode == FREE:
            dm, dl = (int(v) for v in rng.choice([-1, -1, 0, 1, 1, 1], size=2))
            gap = rng.choice([1.0, -1.0]) * (beta - 10.0 ** rng.uniform(-14, -1.5))
            x[1] = 0.0 if dm == 0 else dm * mag() * (-1.0 if rng.uniform() < 0.1 else 1.0)
            x[2] = (x[0] - gap) / N
            x[3] = 0.0 if dl == 0 else dl * mag() * (-1.0 if rng.uniform() < 0.1 else 1.0) / N
        else:
            dm = int(rng.choice([-1, 0, 1, 1]))
            dl = dm
            x[1] = 0.0 if dm == 0 else dm * mag() * (-1.0 if rng.uniform() < 0.1 else 1.0)
            x[2] = (x[0] - mode * beta) / N
            x[3] = x[1] / N
            if dm == 0 and rng.uniform() < 0.5:  # near the stuck pair's breakaway
                u = mode * rng.uniform(0.0, 0.02)
        TL0 = D[D_OFFSET] + D[D_AMP] * math.sin(D[D_W] * t + D[D_PHASE])
        safe = table.no_event(K, mode, dm, dl, aux, h, np.r_[x, q], u, TL0)
        hit = _exact_crossing(table, P, D, mode, aux, x, u, t, h, dm=dm, dl=dl, q=q)
        if safe:
            skipped += 1
            assert not hit, (i, mode, dm, dl, aux, x, u, q, t, h)
        if hit:
            found += 1
    assert skipped > 100 and found > 40, (skipped, found)  # both outcomes exercised


def test_elastic_no_event_bound_never_hides_an_event():
    """The elastic model's a-priori bound (with friction, stuck bodies and an actuator lag's part): wherever it
    says "no event in (0, h]", the exact solution has none.

    realistic-test1's drive (34 Hz mesh, both frictions, 0.2 ms lag) at 10 kHz, states drawn where the answer is
    close: the gap within 1e-12..1e-2 rad of a flank, engaged with a mesh force of 1e-9..1 N m (either sign of its
    rate), speeds of 1e-9..1 rad/s either side of the friction's direction, stuck bodies with their applied
    torque near the breakaway level, lag parts up to a tenth of the torque limit.
    """
    import gearplay
    from gearplay.model.contact import contact_of
    from gearplay.sim.packing import packed

    sc = gearplay.load_scenario("realistic-test1")
    table = contact_of("elastic").table()
    P, D = packed(sc)[:2]
    assert P[P_LAG] > 0.0 and P[P_FSM] > 0.0 and P[P_FSL] > 0.0
    K = table.bound_consts(P, D)
    N, beta, k, c = P[P_N], P[P_BETA], P[P_KMESH], P[P_CMESH]
    rng = np.random.default_rng(2026)
    skipped = found = 0
    for i in range(600):
        h = 1e-4
        t = rng.uniform(0, 100)
        mode = int(rng.choice([FREE, 1, -1]))
        dm, dl = (int(v) for v in rng.choice([-1, -1, 0, 1, 1, 1], size=2))
        x = np.empty(4)
        x[0] = rng.uniform(-3, 3)
        def speed(d):  # a moving body's speed: mostly typical, some near zero, a tenth against its friction
            if d == 0:
                return 0.0
            mag = 10.0 ** (rng.uniform(-2, 0) if rng.uniform() < 0.85 else rng.uniform(-9, -2))
            return d * mag * (-1.0 if rng.uniform() < 0.1 else 1.0)

        x[1] = speed(dm)
        x[3] = speed(dl) / N
        if mode == FREE:
            gap = rng.choice([1.0, -1.0]) * (beta - 10.0 ** rng.uniform(-12, -1.5))
            x[2] = (x[0] - gap) / N
        else:
            if dl != 0 and dm != 0:  # engaged teeth move together: a small twist rate
                x[3] = x[1] / N - rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-8, -3)
            f = 10.0 ** rng.uniform(-6, -0.5)  # the mesh force k d + c d' (d' set by the speeds above)
            dd = mode * (x[1] / N - x[3])
            d = max((f - c * dd) / k, 10.0 ** rng.uniform(-12, -5))
            x[2] = x[0] / N - mode * (d + beta / N)
        TL0 = D[D_OFFSET] + D[D_AMP] * math.sin(D[D_W] * t + D[D_PHASE])
        lim = sc.controller.torque_limit
        u = rng.uniform(-lim, lim)
        if dm == 0 and rng.uniform() < 0.3:  # near the motor's breakaway
            u = rng.choice([1.0, -1.0]) * P[P_FSM] * (1.0 + rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-6, -1))
        q = 0.0 if rng.uniform() < 0.3 else rng.uniform(-lim, lim) * 10.0 ** rng.uniform(-4, -1)
        safe = table.no_event(K, mode, dm, dl, 0, h, np.r_[x, q], u, TL0)
        hit = _exact_crossing(table, P, D, mode, 0, x, u, t, h, dm=dm, dl=dl, q=q)
        if safe:
            skipped += 1
            assert not hit, (i, mode, dm, dl, x, u, q, t)
        if hit:
            found += 1
    assert skipped > 100 and found > 40, (skipped, found)  # both outcomes exercised


@pytest.mark.slow
def test_bench_quick_completes(tmp_path):
    """``gearplay bench --quick`` runs end to end and writes the table (a smoke test, no timings checked)."""
    from gearplay.apps.cli import main

    out = tmp_path / "results.md"
    assert main(["bench", "--quick", "--out", str(out)]) == 0
    text = out.read_text()
    for method in ("gearplay sampled (fast path)", "gearplay sampled, exact path only", "gearplay continuous",
                   "scipy RK45", "scipy LSODA", "python-control", "Machine:"):
        assert method in text
    assert "| sampled 10 kHz | 16 x 5 s |" in text
    assert "failed: " not in text.split("| gearplay sampled (fast path)")[1].split("\n")[0]
