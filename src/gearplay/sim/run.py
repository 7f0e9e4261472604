"""``simulate(scenario) -> Result``: packs a scenario and runs an engine.

Every plant (its contact model, :mod:`gearplay.model.contact`) runs on one compiled engine per
kind of control: the sampled-data driver :mod:`gearplay.sim.driver` (``controller.sample_rate
> 0``, with the measurement and actuation chain) or the DOPRI5 stepper :mod:`gearplay.sim.dopri5`
(``sample_rate = 0``, the paper's continuous-time setting). ``simulation.engine = "reference"``
(or a plain-Python controller) runs the independent scipy engines instead:
:mod:`gearplay.sim.scipy_engine` for the ideal plant, :mod:`gearplay.sim.scipy_realistic` for an
elastic mesh or friction. ``Result.engine`` and ``Result.stats`` say which ran and what it did.
"""

from __future__ import annotations

import math
import time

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
    plain = controller is not None and not isinstance(controller, ControllerSpec)  # the Controller protocol
    if scenario.has_chain and (eng == "reference" or plain):
        raise ValueError("sensors / actuator: the measurement and actuation chain runs on the compiled sampled engine "
                         "only (simulation.engine = \"compiled\", a controller kind or ControllerSpec)")
    if eng == "reference" or plain:
        return _reference(scenario, controller)
    return run_compiled(scenario, spec=controller)


def _reference(scenario: Scenario, controller):
    """The independent scipy engines: :mod:`gearplay.sim.scipy_engine` (ideal plant) or
    :mod:`gearplay.sim.scipy_realistic` (elastic mesh, friction); ``controller``: None (the scenario's
    kind), a ControllerSpec (its kernels run from Python) or a plain-Python Controller."""
    from gearplay.control.registry import spec_of
    from gearplay.control.spec import ControllerSpec
    from gearplay.model.contact import BUILTIN

    if scenario.plant.contact not in BUILTIN:
        raise ValueError(f"simulation.engine: the reference engines model the built-in contact models only "
                         f"({', '.join(BUILTIN)}); plant.contact = {scenario.plant.contact!r} runs on \"compiled\"")
    if controller is None or isinstance(controller, ControllerSpec):
        spec = controller or spec_of(scenario.controller.kind)
        if spec.sampled_only and not scenario.controller.sample_rate > 0:
            raise ValueError(f"controller.sample_rate: {spec.name} is a sampled-data design, needs sample_rate > 0")
        if controller is not None:
            from gearplay.sim.scipy_parts import _PackedController

            controller = _PackedController(scenario, controller)
    if not scenario.plant.is_ideal:
        from gearplay.sim.scipy_realistic import simulate_realistic_reference

        return simulate_realistic_reference(scenario, controller)
    from gearplay.sim.scipy_engine import simulate_reference

    return simulate_reference(scenario, controller) if controller is not None else simulate_reference(scenario)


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
    (:func:`checked_torque_input`), added to the controller's command before the limits.
    """
    from gearplay.control.registry import spec_of
    from gearplay.layout import EV_COLS, FAIL_SIZE, OUT_COLS, STATUS_OK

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
    OUTS = None
    SIG = np.zeros((n_out, len(spec.signals)))  # the spec's own logged signals
    t0 = time.perf_counter()
    if rate > 0:
        from gearplay.model.contact import contact_of
        from gearplay.sim.chain import pack_chain
        from gearplay.sim.driver import run_driver

        chain = pack_chain(scenario, spec, n_out, int(np.ceil(sim.duration * rate)) + 1)
        OUTS = chain[-1]
        limit = math.inf if scenario.controller.torque_limit is None else scenario.controller.torque_limit
        status, n, n_ev, stats = run_driver(spec, contact_of(scenario.plant.contact), P, D, R, RT, RV, C, CS, x0,
                                            sim.duration, 1.0 / rate, out_dt, OUT, EV, sim.max_events, fail, chain,
                                            torque_input, limit, exact, SIG)
    else:
        from gearplay.model.contact import contact_of
        from gearplay.sim.dopri5 import run_dopri5

        limit = math.inf if scenario.controller.torque_limit is None else scenario.controller.torque_limit
        status, n, n_ev, stats = run_dopri5(spec, contact_of(scenario.plant.contact), P, D, R, RT, RV, C, CS, x0,
                                            sim.duration, out_dt, OUT, EV, sim.max_events, fail,
                                            breakpoints_of(scenario), sim.rtol, sim.atol, limit, SIG)
    if status != STATUS_OK:
        raise SimulationError.from_status(status, fail, sim.max_events)
    # the events copied out: a view would keep the whole event buffer alive with the result
    sensing = None
    if OUTS is not None and OUTS.shape[0]:
        from gearplay.results.result import SENSING_COLUMNS

        # a run records the columns it has: without [sensors] (an [actuator] alone) the actual motor torque
        names = SENSING_COLUMNS if scenario.senses else ("motor_torque",)
        sensing = {name: OUTS[:n, i].copy() for i, name in enumerate(SENSING_COLUMNS) if name in names}
    from gearplay.layout import ST_NAMES

    info = {"wall_s": time.perf_counter() - t0, **{name: int(v) for name, v in zip(ST_NAMES, stats)}}
    signals = {name: SIG[:n, i].copy() for i, name in enumerate(spec.signals)} or None
    return Result.from_arrays(scenario, OUT[:n], EV[: min(n_ev, EV.shape[0])].copy(), sensing=sensing,
                              engine="driver" if rate > 0 else "dopri5", stats=info, signals=signals)
