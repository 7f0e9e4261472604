"""Shared fixtures and scenario factories of the test suite (tests mirror src/gearplay/)."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

# Property tests (tests/model/test_impact_properties.py, tests/sim/test_event_properties.py) run
# the same examples on every run by default (the project's determinism; nothing written to
# .hypothesis/). GEARPLAY_HYPOTHESIS=explore searches afresh each run and keeps failures in the
# example database, to hunt for new counterexamples locally.
settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile("explore" if os.environ.get("GEARPLAY_HYPOTHESIS") == "explore" else "deterministic")

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2


def load_benchmark(name: str):
    """The script ``benchmarks/<name>.py`` as a module (the benchmark scripts are not a package)."""
    import importlib.util

    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "benchmarks", f"{name}.py")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def make_scenario(plant=None, *, controller=None, reference=None, disturbance=None, name="test", **sim) -> Scenario:
    """A Scenario from parts; defaults: Table 2 plant, paper-smc at 10 kHz, sine reference, no load torque.

    Keyword arguments other than the parts go to :class:`SimulationConfig` (``duration``, ``output_rate``,
    ``initial_state``, ...).
    """
    return Scenario(
        name,
        plant or paper_table2(),
        controller or ControllerConfig(),
        reference=reference or ReferenceConfig(),
        disturbance=disturbance or DisturbanceConfig(kind="none"),
        simulation=SimulationConfig(**sim),
    )


@pytest.fixture
def scenario_factory():
    """:func:`make_scenario` as a fixture."""
    return make_scenario


def free_plant_scenario(
    plant,
    initial_state,
    *,
    duration=2.0,
    sample_rate=1000.0,
    output_rate=250.0,
    disturbance=None,
    kind="none",
    name="free-plant",
    **sim,
) -> Scenario:
    """A scenario of the plant left to itself: controller ``kind`` (default ``"none"``: T_m = 0).

    Parameters
    ----------
    plant : PlantParams
        The true plant (and the controller's nominal model).
    initial_state : sequence of 4 floats
        (theta_m [rad], omega_m [rad/s], theta_l [rad], omega_l [rad/s]); its gap
        theta_m - N theta_l must lie in [-beta, beta].
    duration : float
        [s].
    sample_rate : float
        [Hz]; > 0: the sampled engine (the torque is held over each sample of
        1/sample_rate s), 0: the continuous-time engine.
    output_rate : float
        [Hz] of the output rows (default 250 Hz: output rows are off the 1 kHz sample grid
        only at multiples of 4 ms, so an event inside a sample is not next to a row by construction).
    disturbance : DisturbanceConfig or None
        Load torque T_L(t); None: T_L = 0.
    kind : str
        Controller kind; with ``"none"`` the motor torque is zero and every mode of the plant
        is a linear system driven by T_L alone (the analytic statements of the property tests).
    **sim
        Further :class:`SimulationConfig` fields (``max_events``, ``rtol``, ...).

    Returns
    -------
    Scenario
        Sine reference (unused by ``"none"``), the plant's own parameters as the nominal model.
    """
    return make_scenario(
        plant,
        controller=ControllerConfig(kind=kind, sample_rate=sample_rate),
        disturbance=disturbance or DisturbanceConfig(kind="none"),
        name=name,
        duration=duration,
        output_rate=output_rate,
        initial_state=tuple(float(v) for v in initial_state),
        **sim,
    )


@pytest.fixture
def free_plant_factory():
    """:func:`free_plant_scenario` as a fixture."""
    return free_plant_scenario


def propagate(plant, disturbance, x, t0, u, mode, tau, dm=1, dl=1, aux=0):
    """The exact state after tau [s] of mode (mode, dm, dl, aux) from x at t0 under held torque u [N m]:
    one step of the contact model's propagator (:func:`gearplay.sim.propagator.fill_block`), no composition."""
    import math

    import numpy as np

    from gearplay.layout import D_PHASE, D_W
    from gearplay.model.contact import contact_of
    from gearplay.model.disturbance import pack_disturbance
    from gearplay.model.plant import pack_plant
    from gearplay.sim.propagator import fill_block, new_work

    table = contact_of(plant.contact).table()
    P = pack_plant(plant)
    D = pack_disturbance(disturbance)
    A, E, WK = new_work()
    lm = table.linear_mode(P, mode, dm, dl, aux)
    kind = table.mode_matrix(P, lm, A, E[:4], E[4:])
    x5 = np.r_[np.asarray(x, dtype=float), 0.0]
    g = np.zeros(4)
    table.forcing(P, D, x5, u, mode, dm, dl, lm, g)
    B = np.zeros((4, 11))
    fill_block(P, D, kind, A, E[:4], E[4:], 0.0, tau, B, WK)
    return B[:, :4] @ x5[:4] + B[:, 4:8] @ g + B[:, 8] * math.sin(D[D_W] * t0) + B[:, 9] * math.cos(D[D_W] * t0)


def accelerations_at(plant, disturbance, t, x, u, mode, dm=1, dl=1):
    """(omega_m', omega_l') of the contact model's mode at (t, x) under torque u [N m]."""
    import numpy as np

    from gearplay.model.contact import contact_of
    from gearplay.model.disturbance import load_torque, pack_disturbance
    from gearplay.model.plant import pack_plant

    table = contact_of(plant.contact).table()
    TL, _ = load_torque(pack_disturbance(disturbance), t)
    return table.accelerations(pack_plant(plant), TL, np.r_[np.asarray(x, dtype=float), 0.0], u, mode, dm, dl)


def y_record(x):
    """The measurement record ``y`` (layout ``XH_*``) a kernel sees for the exact state ``x`` (4 values):
    the state, then NaN for the estimator's flank and disturbances (nothing estimates them)."""
    import numpy as np

    from gearplay.layout import XH_SIZE

    y = np.full(XH_SIZE, np.nan)
    y[:4] = x
    return y


def log_record():
    """A zeroed ``LOG`` record for a controller law (layout ``LOG_*``)."""
    import numpy as np

    from gearplay.layout import LOG_SIZE

    return np.zeros(LOG_SIZE)
