"""The stuck rigid pair with friction: held exactly while its gear-torque interval is not empty, breaking
away at exactly F_s on each body and in each direction, then slipping together or separating (issue 18).

On flank +1 (the motor drives the load forward) at rest with torque u, load torque T_L, the admissible
gear torques are (model/realistic.py)::

    y in [N (u - F_s,m), N (u + F_s,m)] and [T_L - F_s,l, T_L + F_s,l] and y >= 0

so with T_L = 0 the pair holds for -F_s,m <= u <= F_s,m + F_s,l / N: above, it slips on together
(u exceeds both frictions); below, the teeth part and the motor breaks away backwards alone. With u = 0
and T_L < 0 (pulling the load ahead), the load breaks away alone when -T_L exceeds F_s,l.
Both the compiled sampled engine and the independent scipy engine are checked.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearplay
from gearplay.sim.run import n_control_samples

N, BETA, FSM, FSL = 4.0, 0.05, 0.03, 0.1
RATE = 1000.0  # Hz
RAMP = 0.2137  # N m/s (no threshold falls on the sample grid)


def _scenario(disturbance=None, duration=1.0):
    over = {"plant.contact": "rigid", "plant.backlash": BETA, "plant.gear_ratio": N, "plant.motor_coulomb": FSM * 0.8,
            "plant.motor_static": FSM, "plant.load_coulomb": FSL * 0.8, "plant.load_static": FSL,
            "controller.kind": "none", "controller.sample_rate": RATE, "simulation.duration": duration,
            "simulation.output_rate": RATE, "simulation.initial_state": [BETA, 0.0, 0.0, 0.0],
            "disturbance.kind": "none", "reference.kind": "sine"}
    over.update(disturbance or {})
    return gearplay.load_scenario("physical-test1", over)


class _Ramp:
    """u(t) = slope t, a plain-Python controller for the scipy engine (held per sample there too)."""

    def __init__(self, slope):
        self.slope = slope

    def mode(self, t, x):
        return 0

    def torque(self, t, x, mode):
        return self.slope * t, 0.0, 0.0, 0.0


def _run(sc, slope, engine):
    if engine == "compiled":
        k = np.arange(n_control_samples(sc))
        return gearplay.simulate(sc, torque_input=slope * k / RATE)
    return gearplay.simulate(sc, controller=_Ramp(slope))


def _first_sample_above(level):
    """The first sample k whose held torque RAMP k / RATE exceeds ``level``."""
    k = math.floor(level / RAMP * RATE)
    while RAMP * k / RATE <= level:
        k += 1
    return k


def _first(res, typ, side=None):
    ev = [e for e in res.events if e["type"] == typ and (side is None or e["side"] == side)]
    return ev[0]["time"] if ev else None


@pytest.fixture(params=["compiled", "reference"])
def engine(request):
    return request.param


def test_forward_the_pair_holds_until_both_frictions_then_slips_together(engine):
    res = _run(_scenario(), RAMP, engine)
    threshold = FSM + FSL / N  # u at which the admissible interval empties
    k_star = _first_sample_above(threshold)
    t_slip = _first(res, "slip", 2)
    assert t_slip == pytest.approx(k_star / RATE, abs=1e-12), t_slip
    held = res.t < t_slip
    assert np.all(res.omega_m[held] == 0.0) and np.all(res.theta_m[held] == BETA)
    moved = res.t > t_slip + 0.01
    assert np.all(res.omega_m[moved] > 0.0) and np.all(res.omega_l[moved] > 0.0)
    np.testing.assert_allclose((res.theta_m - N * res.theta_l)[moved], BETA, atol=1e-12)  # on the flank, together
    assert _first(res, "separation") is None


def test_backward_the_motor_breaks_away_alone_at_its_own_friction(engine):
    res = _run(_scenario(), -RAMP, engine)
    k_star = _first_sample_above(FSM)  # -u exceeds F_s,m
    t_sep = _first(res, "separation", 1)
    assert t_sep == pytest.approx(k_star / RATE, abs=1e-12), t_sep
    assert _first(res, "slip", 1) == pytest.approx(t_sep, abs=1e-12)  # the motor slips, the load stays stuck
    t_hit = _first(res, "impact")  # the motor crosses the play and meets the other flank
    after = (res.t > t_sep + 0.01) & (res.t < t_hit)
    assert t_hit > t_sep + 0.1 and np.all(res.omega_m[after] < 0.0)
    assert np.all(res.omega_l[res.t < t_hit] == 0.0) and np.all(res.theta_l[res.t < t_hit] == 0.0)


@pytest.mark.parametrize("rel", [0.5, 0.9])
def test_the_load_breaks_away_alone_when_the_load_torque_exceeds_its_friction(engine, rel):
    """T_L = -A sin(2 pi t / P) pulls the load ahead of the motor: it leaves at -T_L = F_s,l exactly."""
    amp, period = FSL / rel * 1.0, 4.0
    res = _run(_scenario({"disturbance.kind": "sine", "disturbance.amplitude": -amp,
                          "disturbance.period": period}), 0.0, engine)
    t_star = period / (2 * math.pi) * math.asin(FSL / amp)
    t_sep = _first(res, "separation", 1)
    assert t_sep == pytest.approx(t_star, abs=1e-9), (t_sep, t_star)
    assert _first(res, "slip", -1) == pytest.approx(t_sep, abs=1e-12)  # the load broke away, the motor did not
    t_hit = _first(res, "impact") or np.inf  # the load crosses the play and drags the motor on the other flank
    assert np.all(res.omega_m[res.t < t_hit] == 0.0)
    assert np.all(res.omega_l[(res.t > t_sep + 0.01) & (res.t < t_hit)] > 0.0)


@pytest.mark.parametrize("engine,key", [
    ("compiled", "plant.load_coulomb"), ("compiled", "plant.motor_coulomb"), ("reference", "plant.load_coulomb"),
    pytest.param("reference", "plant.motor_coulomb", marks=pytest.mark.slow)])  # the scipy path: 4.5 s a run
def test_without_play_the_pair_never_passes_through_itself(engine, key):
    """beta = 0 with friction: leaving a flank is a flank change (the issue's case: the gap grew to 1.57 rad).

    1 s: the step profile's braking changes the flank at 0.845 s. (Until the rest band decided before the
    small-need test, docs/hybrid-smc.md item 7, the first sample's flank choice changed it at once.)"""
    sc = gearplay.load_scenario("physical-test2", {"simulation.duration": 1.0, "plant.backlash": 0.0, key: 0.02})
    res = gearplay.simulate(sc, engine=None if engine == "compiled" else "reference")
    assert np.all(res.theta_m - sc.plant.gear_ratio * res.theta_l == 0.0)
    assert np.all(res.plant_mode != 0)
    assert _first(res, "separation") is None and _first(res, "flank-change") is not None
