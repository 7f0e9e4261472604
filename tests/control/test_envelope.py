"""The operating envelope of issue 20 (benchmarks/envelope.py): a regression guard.

The sweep itself is the benchmark script; here it runs in full (``-m slow``, about 20 s warm) and
every point where hybrid-smc met every target in the committed ``benchmarks/envelope.json`` must
still meet them. The short corner tests of the default set are in tests/control/test_hybrid_design.py
(20 kHz, a 2^14-count motor encoder, one count of noise) and tests/control/test_hybrid_mesh.py.
"""

from __future__ import annotations

import json
import os

import pytest
from conftest import load_benchmark

envelope = load_benchmark("envelope")


@pytest.mark.parametrize("reference", ["sine", "steps"])
def test_every_axis_has_a_figure_and_the_committed_sweep_covers_it(reference):
    _, _, keys, out, prefix = envelope._mode(reference)
    with open(out) as fh:
        data = json.load(fh)
    assert set(data) == set(envelope.AXES)
    for axis, (_, _, points) in envelope.AXES.items():
        assert os.path.exists(os.path.join(envelope.FIG, f"{prefix}_{axis}.png"))
        for label, _ in envelope.CONTROLLERS:
            rows = data[axis][label]
            assert [r["value"] for r in rows] == [v for v, _, _ in points]
            assert all(set(r["targets"]) == set(keys) for r in rows)


def test_settling_is_counted_from_the_profiles_rest():
    m = {"steps": [{"settling_time_2pct": 2.0}, {"settling_time_2pct": 4.5}, {"settling_time_2pct": 1.0}]}
    assert envelope._settling_after_rest(m, [1.0, 2.5, 0.0]) == 2.0
    m["steps"][2]["settling_time_2pct"] = None  # a level that never settled
    assert envelope._settling_after_rest(m, [1.0, 2.5, 0.0]) == float("inf")


def test_the_shaped_steps_rest_when_the_profile_says():
    """realistic-test2's five steps come to rest 1.5-3 s after their start (the 3 rad step the longest)."""
    from gearplay.control.profile import rest_to_rest
    from gearplay.control.hybrid_design import design_hybrid

    sc = envelope._scenario(envelope.BASE, {}, False, "steps")
    rest = envelope._rest_times(sc)
    d = design_hybrid(sc)
    assert len(rest) == 5 and rest[1] == max(rest) and 1.0 < min(rest) and max(rest) < 3.5
    x0 = 0.0
    afric = d.coast_friction + d.coast_push_accel  # the coast's deceleration (docs/hybrid-smc.md items 2 and 26)
    assert d.coast_push_accel > 0.0
    for x1, r in zip(sc.reference.values, rest):
        assert rest_to_rest(x0, x1, r, d.a_ref, d.coast_time, d.coast_damping, afric) == (x1, 0.0, 0.0)
        assert rest_to_rest(x0, x1, r - 2e-3, d.a_ref, d.coast_time, d.coast_damping, afric)[1] != 0.0
        x0 = x1


@pytest.mark.slow
@pytest.mark.parametrize("reference", ["sine", "steps"])
def test_no_point_that_passed_fails_now(reference):
    with open(envelope._mode(reference)[3]) as fh:
        committed = json.load(fh)
    now = envelope.run(out_path=None, reference=reference)
    regressions = [(axis, old["value"]) for axis in committed
                   for old, new in zip(committed[axis]["hybrid-smc"], now[axis]["hybrid-smc"])
                   if envelope.passes(old) and not envelope.passes(new)]
    assert not regressions, regressions


def test_the_perturbed_runs_count_every_run_of_a_point(monkeypatch):
    """``--perturb N``: each point in 1 + N runs whose initial load angle moves by PERTURB_STEP x k; a point counts as
    inside only if every run is. One point of the 2^12-count motor encoder (3 s of the sine), 2 runs."""
    monkeypatch.setattr(envelope, "AXES", {"motor_counts": ("motor encoder", "bits", envelope.AXES["motor_counts"][2][:1])})
    monkeypatch.setattr(envelope, "DURATION", 3.0)
    seen = []
    import gearplay

    orig = gearplay.simulate_batch

    def spy(jobs, workers=None, **kw):
        seen.extend(sc.simulation.initial_state for sc in jobs)
        return orig(jobs, workers=workers, **kw)

    monkeypatch.setattr(gearplay, "simulate_batch", spy)
    data = envelope.perturbed(1, "sine")
    assert seen == [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, envelope.PERTURB_STEP, 0.0)]
    (p,) = data["motor_counts"]
    assert p["value"] == 12 and p["runs"] == 2 and 0 <= p["beyond"] <= 2
    assert set(p["worst"]) == set(envelope.KEYS) and all(v >= 0.0 for v in p["worst"].values())
    # the table lists a point with a run beyond, and counts the points with every run inside
    p["beyond"] = 1
    assert "| motor encoder | 12 | 1 of 2 |" in envelope.perturbed_table(data, "sine")
    p["beyond"] = 0
    assert envelope.perturbed_table(data, "sine").endswith("1 of 1 points have every run inside every target.")
