"""Shared fixtures and scenario factories of the test suite (tests mirror src/gearplay/)."""

from __future__ import annotations

import pytest

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2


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
