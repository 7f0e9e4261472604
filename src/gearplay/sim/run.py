"""``simulate(scenario) -> Result``: packs a scenario and runs an engine."""

from __future__ import annotations

import numpy as np

from gearplay.model.config import Scenario
from gearplay.results.result import Result, SimulationError
from gearplay.sim.packing import breakpoints_of, check_initial_state, packed


def simulate(scenario: Scenario, *, engine: str | None = None) -> Result:
    """Run one closed-loop simulation.

    Parameters
    ----------
    scenario : Scenario
        From :func:`gearplay.load_scenario`.
    engine : {"compiled", "reference"}, optional
        Overrides ``scenario.simulation.engine``. ``reference`` is the
        independent scipy ``solve_ivp`` path (slow; for cross-checks).

    Returns
    -------
    Result
        Time series at ``simulation.output_rate`` and the event list.

    Raises
    ------
    SimulationError
        If the run exceeds its event budget or the state stops being finite
        (the message names the time and the state).
    """
    check_initial_state(scenario)
    eng = engine or scenario.simulation.engine
    if eng == "reference":
        from gearplay.sim.scipy_engine import simulate_reference

        return simulate_reference(scenario)
    return _run_compiled(scenario)


def _run_compiled(scenario: Scenario, exact: bool = False) -> Result:
    """The compiled engine of ``scenario``; ``exact``: a sampled run with every sample on the exact path."""
    from gearplay.sim.sampled import EV_COLS, OUT_COLS, _run_sampled_exact, run_sampled

    sim = scenario.simulation
    P, D, R, RT, RV, C, CS, x0 = packed(scenario)
    out_dt = 1.0 / sim.output_rate
    n_out = int(np.floor(sim.duration * sim.output_rate + 1e-9)) + 1
    # every row < n of OUT and < n_ev of EV is written in full by the engines
    # (tests/test_engine.py::test_engines_write_every_output_cell): np.empty spares the memset of
    # calloc'ed memory that the allocator reuses (~1.5 ms per 9.6 MB: the output of a 100 s run at
    # 1 kHz, and the event buffer of the default 200,000-event budget, in every run)
    OUT = np.empty((n_out, OUT_COLS))
    EV = np.empty((min(sim.max_events + 1, 1 << 20), EV_COLS))
    fail = np.zeros(5)
    rate = scenario.controller.sample_rate
    if rate > 0:
        run = _run_sampled_exact if exact else run_sampled
        status, n, n_ev = run(P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / rate, out_dt, OUT, EV, sim.max_events, fail)
    else:
        from gearplay.sim.continuous import run_continuous

        status, n, n_ev = run_continuous(
            P, D, R, RT, RV, C, CS, x0, sim.duration, out_dt, OUT, EV, sim.max_events, fail,
            breakpoints_of(scenario), sim.rtol, sim.atol,
        )
    if status != 0:
        raise SimulationError.from_status(status, fail, sim.max_events)
    # the events copied out: a view would keep the whole event buffer alive with the result
    return Result.from_arrays(scenario, OUT[:n], EV[: min(n_ev, EV.shape[0])].copy())
