"""``simulate(scenario) -> Result``: packs a scenario and runs an engine.

Dispatch: the ideal plant (rigid / paper contact, viscous damping only) runs on
the compiled sampled (:mod:`gearplay.sim.sampled`) or continuous
(:mod:`gearplay.sim.continuous`) engine, or with ``engine = "reference"`` on
:mod:`gearplay.sim.scipy_engine`. A realistic plant (``not plant.is_ideal``:
elastic mesh or friction) runs sampled on :mod:`gearplay.sim.realistic_loop`;
with continuous-time control (``sample_rate = 0``, which the compiled
continuous engine cannot do for this plant) or ``engine = "reference"`` it runs
on the scipy engine :mod:`gearplay.sim.scipy_realistic`.
"""

from __future__ import annotations

import numpy as np

from gearplay.model.config import Scenario
from gearplay.results.result import Result, SimulationError
from gearplay.sim.packing import breakpoints_of, check_initial_state, packed


def simulate(scenario: Scenario, *, engine: str | None = None, controller=None, torque_input=None) -> Result:
    """Run one closed-loop simulation.

    Parameters
    ----------
    scenario : Scenario
        From :func:`gearplay.load_scenario`.
    engine : {"compiled", "reference"}, optional
        Overrides ``scenario.simulation.engine``. ``reference`` is the
        independent scipy ``solve_ivp`` path (slow; for cross-checks):
        :mod:`gearplay.sim.scipy_engine` for the ideal plant,
        :mod:`gearplay.sim.scipy_realistic` for a realistic one (which also
        runs every continuous-time control of a realistic plant).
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
    torque_input : array_like, optional
        A motor torque [N m] per control sample k (held over [t_k, t_k+1]), added to the
        controller's command before the torque and rate limits: an excitation (multisine,
        chirp) on top of a controller, or, with ``controller.kind = "none"``, the replay of a
        logged torque. One value per control sample, ``ceil(duration * sample_rate)`` of them;
        sampled control on the compiled engine only.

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
        Naming the field: a scenario built in code that the loader would refuse
        (:func:`gearplay.scenario.load.checked`; a ``ScenarioError``), or one the
        controller's design cannot handle.
    """
    from gearplay.control.spec import ControllerSpec
    from gearplay.scenario.load import checked

    scenario = checked(scenario)  # a scenario built in code gets the loader's checks (once)
    check_initial_state(scenario)
    eng = engine or scenario.simulation.engine
    if torque_input is not None:
        torque_input = checked_torque_input(scenario, torque_input)
        if eng == "reference" or (controller is not None and not isinstance(controller, ControllerSpec)):
            raise ValueError("torque_input: runs on the compiled sampled engine only (simulation.engine = \"compiled\", "
                             "a controller kind or ControllerSpec)")
        return run_compiled(scenario, spec=controller, torque_input=torque_input)
    if scenario.has_chain and (eng == "reference" or (controller is not None and not isinstance(controller, ControllerSpec))):
        raise ValueError("sensors / actuator: the measurement and actuation chain runs on the compiled sampled engine "
                         "only (simulation.engine = \"compiled\", a controller kind or ControllerSpec)")
    if not scenario.plant.is_ideal and (eng == "reference" or not scenario.controller.sample_rate > 0
                                         or (controller is not None and not isinstance(controller, ControllerSpec))):
        # the realistic plant off the compiled sampled loop: the scipy engine of sim/scipy_realistic.py
        from gearplay.control.registry import spec_of
        from gearplay.sim.scipy_realistic import simulate_realistic_reference

        spec = controller if isinstance(controller, ControllerSpec) else spec_of(scenario.controller.kind)
        if controller is None or isinstance(controller, ControllerSpec):
            if spec.sampled_only and not scenario.controller.sample_rate > 0:
                raise ValueError(f"controller.sample_rate: {spec.name} is a sampled-data design, needs sample_rate > 0")
        if isinstance(controller, ControllerSpec):
            from gearplay.sim.scipy_parts import _PackedController

            controller = _PackedController(scenario, controller)
        return simulate_realistic_reference(scenario, controller)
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


def n_control_samples(scenario: Scenario) -> int:
    """The number of control samples of a sampled run, ceil(duration / h) (h = 1 / sample_rate, as the loops count)."""
    return int(np.ceil(scenario.simulation.duration / (1.0 / scenario.controller.sample_rate) - 1e-9))


def checked_torque_input(scenario: Scenario, torque_input) -> np.ndarray:
    """``torque_input`` as a float64 array, one finite value per control sample (ValueError naming it)."""
    if not scenario.controller.sample_rate > 0:
        raise ValueError("torque_input: needs sampled control, controller.sample_rate > 0")
    try:
        u = np.asarray(torque_input, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError("torque_input: must be an array of numbers") from None
    n = n_control_samples(scenario)
    if u.ndim != 1 or u.shape[0] != n:
        raise ValueError(f"torque_input: must hold one torque per control sample, {n} values "
                         f"(duration x sample_rate), got shape {u.shape}")
    if not np.all(np.isfinite(u)):
        raise ValueError(f"torque_input: must be finite (sample {int(np.argmin(np.isfinite(u)))} is not)")
    return np.ascontiguousarray(u)


def run_compiled(scenario: Scenario, exact: bool = False, spec=None, torque_input=None) -> Result:
    """The compiled engine of ``scenario``.

    ``exact``: a sampled run with every sample on the exact path (the check of
    the fast path); ``spec``: the controller (default the registry's spec of
    ``controller.kind``); ``torque_input``: a checked torque per control sample
    (:func:`checked_torque_input`), which runs on the loop of
    :mod:`gearplay.sim.realistic_loop`.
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
    realistic = not scenario.plant.is_ideal or scenario.has_chain or torque_input is not None
    OUTS = None
    if rate > 0 and realistic:
        from gearplay.sim.chain import pack_chain
        from gearplay.sim.realistic_loop import run_realistic

        chain = pack_chain(scenario, spec, n_out, int(np.ceil(sim.duration * rate)) + 1)
        OUTS = chain[-1]
        status, n, n_ev = run_realistic(spec, P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / rate, out_dt, OUT, EV,
                                        sim.max_events, fail, chain, torque_input)
    elif rate > 0:
        status, n, n_ev = run_sampled(spec, P, D, R, RT, RV, C, CS, x0, sim.duration, 1.0 / rate, out_dt, OUT, EV,
                                      sim.max_events, fail, exact)
    elif realistic:
        raise ValueError("controller.sample_rate: the compiled continuous engine runs only the ideal plant; "
                         "continuous control of an elastic mesh / friction runs on sim.scipy_realistic (simulate())")
    else:
        from gearplay.sim.continuous import run_continuous

        status, n, n_ev = run_continuous(
            spec, P, D, R, RT, RV, C, CS, x0, sim.duration, out_dt, OUT, EV, sim.max_events, fail,
            breakpoints_of(scenario), sim.rtol, sim.atol,
        )
    if status != STATUS_OK:
        raise SimulationError.from_status(status, fail, sim.max_events)
    # the events copied out: a view would keep the whole event buffer alive with the result
    sensing = None
    if OUTS is not None and OUTS.shape[0]:
        from gearplay.results.result import SENSING_COLUMNS

        # a run records the columns it has: without [sensors] (an [actuator] alone) the actual motor torque
        names = SENSING_COLUMNS if scenario.senses else ("motor_torque",)
        sensing = {name: OUTS[:n, i].copy() for i, name in enumerate(SENSING_COLUMNS) if name in names}
    return Result.from_arrays(scenario, OUT[:n], EV[: min(n_ev, EV.shape[0])].copy(), sensing=sensing)
