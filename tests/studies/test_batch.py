"""gearplay.studies.batch: many runs, bit-identical to single runs, independent of the workers."""

from dataclasses import replace

import numpy as np
import pytest

from gearplay.studies.batch import RunError, failures, simulate_batch
from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig
from gearplay.results.measures import metrics
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.sim.run import simulate


def _t1(duration=3.0, **sim):
    """Paper Test 1 (paper contact rule, literal reading): an impact at 0.32 s, then contact."""
    return Scenario(
        "t1",
        paper_table2(contact="paper"),
        ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
        simulation=SimulationConfig(duration=duration, **sim),
    )


def _family(n=5):
    base = _t1()
    return [replace(base, plant=base.plant.replace(motor_inertia=0.02 * (0.9 + 0.05 * i))) for i in range(n)]


def test_batch_metrics_are_those_of_single_runs():
    scs = _family()
    single = [metrics(simulate(s)) for s in scs]
    assert len({m["load_tracking"]["rms"] for m in single}) == len(scs)  # the runs really differ
    assert simulate_batch(scs, workers=2) == single


@pytest.mark.parametrize("workers", [1, 3])
def test_results_do_not_depend_on_the_worker_count(workers):
    scs = _family()
    assert simulate_batch(scs, workers=workers) == simulate_batch(scs, workers=2)


def test_process_backend_gives_the_same_results():
    scs = _family(3)
    assert simulate_batch(scs, workers=2, backend="process") == simulate_batch(scs, workers=1)


def test_keep_trajectories_returns_the_results_bit_for_bit():
    scs = _family(3)
    out = simulate_batch(scs, workers=2, keep_trajectories=True)
    for s, r in zip(scs, out):
        ref = simulate(s)
        assert r.scenario == s
        assert np.array_equal(r.data, ref.data)
        assert np.array_equal(r.events_raw, ref.events_raw)


def test_custom_metrics_fn():
    scs = _family(3)
    out = simulate_batch(scs, workers=2, metrics_fn=lambda r: (float(r.theta_l[-1]), len(r.events)))
    assert out == [(float(simulate(s).theta_l[-1]), len(simulate(s).events)) for s in scs]


def test_failed_runs_are_reported_per_run():
    ok = _t1()
    budget = _t1(max_events=1)  # the impact and the contact at 0.32 s exceed a budget of one event
    outside = _t1(initial_state=(0.5, 0.0, 0.0, 0.0))  # gap 0.5 rad > beta = 0.1 rad
    out = simulate_batch([ok, budget, ok, outside], workers=2)
    assert out[0] == out[2] == metrics(simulate(ok))
    assert isinstance(out[1], RunError) and out[1].index == 1 and out[1].kind == "SimulationError" and out[1].diverged
    assert "event budget" in out[1].message
    assert isinstance(out[3], RunError) and out[3].index == 3 and out[3].kind == "ScenarioError" and not out[3].diverged
    assert failures(out) == [out[1], out[3]]


def test_arguments():
    assert simulate_batch([]) == []
    with pytest.raises(ValueError, match="workers"):
        simulate_batch([_t1()], workers=0)
    with pytest.raises(ValueError, match="backend"):
        simulate_batch([_t1()], backend="gpu")


@pytest.mark.parametrize("exc", [KeyboardInterrupt, RuntimeError])
def test_an_interrupt_drops_the_runs_not_started(exc):
    """Ctrl-C (or any error outside the runs) ends the batch: queued chunks are cancelled, workers stop."""
    import threading

    calls = []
    lock = threading.Lock()

    def metrics_fn(res):
        with lock:
            calls.append(1)
            if len(calls) == 3:
                raise exc("stop")
        return 0.0

    scs = [_t1(duration=0.05)] * 40
    with pytest.raises(exc):
        simulate_batch(scs, workers=2, metrics_fn=metrics_fn)
    import time

    time.sleep(1.0)  # the other worker may finish the run it has in progress
    n = len(calls)
    assert 3 <= n <= 4  # of 40: the failing run and at most the one the other worker had in progress
    time.sleep(0.5)
    assert len(calls) == n  # and nothing after it
