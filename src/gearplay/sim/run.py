"""``simulate(scenario) -> Result``: packs a scenario and runs an engine."""

from __future__ import annotations

import numpy as np

from gearplay.model.config import Scenario
from gearplay.results.result import Result, SimulationError
from gearplay.sim.packing import breakpoints_of, check_initial_state, packed


def simulate(scenario: Scenario, *, engine: str | None = None, controller=None) -> Result:
    """Run one closed-loop simulation.

    Parameters
    ----------
    scenario : Scenario
        From :func:`gearplay.load_scenario`.
    engine : {"compiled", "reference"}, optional
        Overrides ``scenario.simulation.engine``. ``reference`` is the
        independent scipy ``solve_ivp`` path (slow; for cross-checks).
    controller : ControllerSpec or object, optional
        Runs this controller instead of the scenario's ``controller.kind``
        (the rest of ``[controller]`` -- sample rate, torque limit, nominal
        model, bounds -- still applies):

        * a :class:`~gearplay.control.spec.ControllerSpec` with numba kernels
          runs on the compiled engines at full speed (its loop is compiled
          once per process);
        * a plain-Python object with ``mode(t, x)`` and ``torque(t, x, mode)``
          (the :class:`~gearplay.control.packing.Controller` protocol) runs on
          the scipy engine.

    Returns
    -------
    Result
        Time series at ``simulation.output_rate`` and the event list.

    Raises
    ------
    SimulationError
        If the run exceeds its event budget or the state stops being finite
        (the message names the time and the state).
    ValueError
        Naming the field, for a scenario the controller's design cannot handle.
    """
    from gearplay.control.spec import ControllerSpec

    check_initial_state(scenario)
    eng = engine or scenario.simulation.engine
    if controller is not None and not isinstance(controller, ControllerSpec):
        from gearplay.sim.scipy_engine import simulate_reference

        return simulate_reference(scenario, controller)
    if eng == "reference":
        from gearplay.sim.scipy_engine import simulate_reference

        if controller is not None:
            from gearplay.sim.scipy_parts import _PackedController

            return simulate_reference(scenario, _PackedController(scenario, controller))
        return simulate_reference(scenario)
    return run_compiled(scenario, spec=controller)


def run_compiled(scenario: Scenario, exact: bool = False, spec=None) -> Result:
    """The compiled engine of ``scenario``.

    ``exact``: a sampled run with every sample on the exact path (the check of
    the fast path); ``spec``: the controller (default the registry's spec of
    ``controller.kind``).
    """
    from gearplay.control.registry import spec_of
    from gearplay.layout import EV_COLS, FAIL_SIZE, OUT_COLS, STATUS_OK
    from gearplay.sim.sampled import run_sampled

    sim = scenario.simulation
    spec = spec or spec_of(scenario.controller.kind)
    if spec.sampled_only and not scenario.controller.sample_rate > 0:
        raise ValueError(f"controller.sample_rate: {spec.name} is a sampled-data design, needs sample_rate > 0")
    P, D, R, RT, RV, C, CS, x0 = packed(scenario, spec)
    out_dt = 1.0 / sim.output_rate
    n_out = int(np.floor(sim.duration * sim.output_rate + 1e-9)) + 1
    # every row < n of OUT and < n_ev of EV is written in full by the engines
    # (tests/sim/test_sampled.py::test_engines_write_every_output_cell): np.empty spares the memset of
    # calloc'ed memory that the allocator reuses (the output of a 100 s run at 1 kHz and the event
    # buffer of the default 200,000-event budget are 9.6 MB each)
    OUT = np.empty((n_out, OUT_COLS))
    EV = np.empty((min(sim.max_events + 1, 1 << 20), EV_COLS))
    fail = np.zeros(FAIL_SIZE)
    rate = scenario.controller.sample_rate
    realistic = not scenario.plant.is_ideal
    if rate > 0 and realistic:
        from gearplay.sim.realistic_loop import run_realistic

        status, n, n_ev = run_realistic(spec, P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / rate, out_dt, OUT, EV,
                                        sim.max_events, fail)
    elif rate > 0:
        status, n, n_ev = run_sampled(spec, P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / rate, out_dt, OUT, EV,
                                      sim.max_events, fail, exact)
    else:
        from gearplay.sim.continuous import run_continuous

        status, n, n_ev = run_continuous(
            spec, P, D, R, RT, RV, C, CS, x0, sim.duration, out_dt, OUT, EV, sim.max_events, fail,
            breakpoints_of(scenario), sim.rtol, sim.atol,
        )
    if status != STATUS_OK:
        raise SimulationError.from_status(status, fail, sim.max_events)
    # the events copied out: a view would keep the whole event buffer alive with the result
    return Result.from_arrays(scenario, OUT[:n], EV[: min(n_ev, EV.shape[0])].copy())
