"""hybrid-smc on a frictionless load with measured feedback: the flank decision of docs/hybrid-smc.md item 24.

The envelope's zero-friction point (realistic-test1's sine, the drive's Coulomb friction set to 0 in plant and
model) had hf_rms 0.071 N m against the 0.01 target: its need sits inside the flank dead band for seconds, and
the observer's scatter, the ring of the mesh mode after each landing and a need at the band's edge changed the
wanted flank 700 times after 5 s. The decision now reads a low-passed T_L_hat held over a landing's ring, keeps
the flank it wanted at the last sample inside a band of 2 T_h, and the point is inside every target. With
realistic-test2's steps the resting load's corrections are crossings; they accelerate with a quarter of the torque
limit (item 28), and that point is inside every target too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import load_benchmark

import gearplay
from gearplay.control.hybrid_design import design_hybrid, mesh_mode
from gearplay.control.hybrid_plans import FREE_BAND, FREE_FILTER_SHARE, RING_DECAYS, free_decision
from gearplay.control.hybrid_smc import describe
from gearplay.results.measures import flatten_metrics

envelope = load_benchmark("envelope")


def _frictionless(reference="sine", **extra):
    _, ov, keep = envelope.AXES["friction"][2][0]  # Coulomb friction 0 % of the torque limit
    assert not keep and all(v == 0.0 for v in ov.values())
    return envelope._scenario(envelope.BASE, {**ov, **extra}, keep, reference)


def test_free_decision_is_on_only_with_measured_feedback_and_friction_within_the_dead_band():
    mode = (0.1, 200.0, 0.05)  # (mu, omega_n, zeta_n)
    assert free_decision(False, 0.0, 1e-3, 0.4, mode) == (0.0, 0.0, 1e-3)  # exact state
    assert free_decision(True, 2e-3, 1e-3, 0.4, mode) == (0.0, 0.0, 1e-3)  # friction beyond the band
    tau, ring, t_h = free_decision(True, 1e-3, 1e-3, 0.4, mode)  # at the band: on
    assert tau == FREE_FILTER_SHARE * 0.4 and ring == RING_DECAYS / (0.05 * 200.0) and t_h == FREE_BAND * 1e-3
    assert free_decision(True, 0.0, 1e-3, 0.4, mode, given=True)[2] == 1e-3  # the design key's T_h stays
    assert free_decision(True, 0.0, 1e-3, 0.4, None)[1] == 0.0  # rigid teeth: no ring to hold
    assert free_decision(True, 0.0, 1e-3, 0.4, (0.1, 200.0, 0.0))[1] == 0.4  # undamped: one planned crossing
    assert free_decision(True, 0.0, 1e-3, 0.4, (0.1, 200.0, 1e-3))[1] == 0.4


def test_the_logged_flank_has_a_slot_of_its_own():
    from gearplay.control.hybrid_slots import LOG_FLANK
    from gearplay.control.registry import CONTROLLERS
    from gearplay.layout import LOG_EXTRA, LOG_SIZE

    spec = CONTROLLERS["hybrid-smc"]
    assert spec.post_reads_log and LOG_FLANK < LOG_SIZE and LOG_EXTRA + len(spec.signals) <= LOG_FLANK


def test_the_design_turns_it_on_for_the_frictionless_drive_only():
    sc = _frictionless()
    d = design_hybrid(sc)
    base = design_hybrid(gearplay.load_scenario(envelope.BASE))
    assert base.free_decision == (0.0, 0.0)  # the built-in's friction (0.02 N m) is far beyond T_h
    _, wn, zeta = mesh_mode(sc.nominal)
    assert d.free_decision == (FREE_FILTER_SHARE * d.crossing_time, RING_DECAYS / (zeta * wn))
    assert d.flank_hysteresis == pytest.approx(FREE_BAND * base.flank_hysteresis, rel=1e-12)
    assert "frictionless load" in describe(sc)[0] and "frictionless" not in describe(gearplay.load_scenario(envelope.BASE))[0]
    given = design_hybrid(_frictionless(**{"controller.design.flank_hysteresis": 3e-3}))
    assert given.flank_hysteresis == 3e-3 and given.free_decision[0] > 0
    exact = gearplay.load_scenario("elastic-test1", overrides={"plant.load_coulomb": 0.0, "plant.load_static": 0.0})
    assert design_hybrid(exact).free_decision == (0.0, 0.0)


def test_a_frictionless_sine_meets_every_target():
    """hf_rms 0.071 N m on the tree before (709 changes of the wanted flank after 5 s); now 0.0075 N m, and
    0.0073-0.0085 over the envelope's eight perturbed runs."""
    sc = _frictionless()
    f = flatten_metrics(gearplay.metrics(gearplay.simulate(sc)))
    for key, target in envelope.targets(sc).items():
        assert math.isfinite(f[key]) and f[key] <= target, key
    assert f["motor_torque.hf_rms"] <= 0.9e-2


def test_frictionless_steps_meet_every_target_with_gentle_crossings_at_rest():
    """The envelope's zero friction with realistic-test2's steps: hf_rms 0.0142 N m on the tree before item 28 (8 of 8
    perturbed runs beyond 0.01, worst 0.0176), where each correction of the resting load crossed the gap with the full
    torque limit (0.4 N m for 70 ms, then -0.15 N m of braking: 180 crossings in 100 s); now 0.0081 N m (at most
    0.0086 in the 8 perturbed runs). Between the steps' rests the motor torque exceeded half the limit in 15.7 % of
    the samples; now in 0.23 % (a crossing reversed under way still turns the motor round with the full torque)."""
    sc = _frictionless("steps")
    res = gearplay.simulate(sc)
    m = gearplay.metrics(res)
    f = flatten_metrics(m)
    rest = envelope._rest_times(sc)
    f["settling_after_rest"] = envelope._settling_after_rest(m, rest)
    for key, target in envelope.targets(sc, "steps").items():
        if target is not None:
            assert math.isfinite(f[key]) and f[key] <= target, (key, f[key])
    assert f["motor_torque.hf_rms"] <= 0.9e-2
    lim = sc.controller.torque_limit
    t, u = res.t, res.sensing["motor_torque"]
    times = list(sc.reference.times) + [sc.simulation.duration]
    resting = np.zeros(t.shape, dtype=bool)
    for k, t0 in enumerate(sc.reference.times):
        resting |= (t > t0 + rest[k] + 0.5) & (t < times[k + 1] - 1.0)  # the reference at rest, well after it stopped
    assert resting.mean() > 0.5 and (abs(u[resting]) > 0.5 * lim).mean() < 0.01  # 0.157 before item 28; 0.0023 now
