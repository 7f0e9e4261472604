"""``simulate(scenario) -> Result``: packs a scenario and runs an engine."""

from __future__ import annotations

import numpy as np

from .config import Scenario
from .result import Result, SimulationError


def _packed(sc: Scenario):
    from .control import pack_controller
    from .plant import pack_disturbance, pack_plant
    from .reference import pack

    P = pack_plant(sc.plant)
    D = pack_disturbance(sc.disturbance)
    R, RT, RV = pack(sc.reference, sc.simulation.initial_state[2])
    C, CS = pack_controller(sc)
    x0 = np.asarray(sc.simulation.initial_state, dtype=np.float64)
    return P, D, R, RT, RV, C, CS, x0


def _check_initial_state(sc: Scenario) -> None:
    x0 = sc.simulation.initial_state
    delta = x0[0] - sc.plant.gear_ratio * x0[2]
    if abs(delta) > sc.plant.backlash * (1 + 1e-12) + 1e-15:
        raise ValueError(
            f"simulation.initial_state: gap theta_m - N theta_l = {delta:g} rad lies outside +/-beta = {sc.plant.backlash:g}"
        )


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
    _check_initial_state(scenario)
    eng = engine or scenario.simulation.engine
    if eng == "reference":
        from .reference_engine import simulate_reference

        return simulate_reference(scenario)
    return _run_compiled(scenario)


def _run_compiled(scenario: Scenario, exact: bool = False) -> Result:
    """The compiled engine of ``scenario``; ``exact``: a sampled run with every sample on the exact path."""
    from .engine import EV_COLS, OUT_COLS, _run_sampled_exact, run_sampled

    sim = scenario.simulation
    P, D, R, RT, RV, C, CS, x0 = _packed(scenario)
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
        from .continuous import run_continuous

        status, n, n_ev = run_continuous(
            P, D, R, RT, RV, C, CS, x0, sim.duration, out_dt, OUT, EV, sim.max_events, fail,
            _breakpoints(scenario), sim.rtol, sim.atol,
        )
    if status != 0:
        raise SimulationError.from_status(status, fail, sim.max_events)
    # the events copied out: a view would keep the whole event buffer alive with the result
    return Result.from_arrays(scenario, OUT[:n], EV[: min(n_ev, EV.shape[0])].copy())


def _breakpoints(sc: Scenario) -> np.ndarray:
    from .reference import breakpoints

    return breakpoints(sc.reference, sc.simulation.duration)


# `gearplay.simulate` is both this module and the function above; the package binds the function,
# and making the module callable keeps `import gearplay.simulate; gearplay.simulate(...)` working too.
def _make_module_callable() -> None:
    import sys
    import types

    class _CallableModule(types.ModuleType):
        def __call__(self, *args, **kwargs):
            return simulate(*args, **kwargs)

    sys.modules[__name__].__class__ = _CallableModule


_make_module_callable()
