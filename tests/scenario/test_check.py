"""Scenarios built in code get the loader's checks at simulate() (issue 18)."""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import gearplay
from gearplay.model.config import ActuatorConfig, SensorsConfig
from gearplay.scenario.load import checked
from gearplay.scenario.errors import ScenarioError

BASE = gearplay.load_scenario("physical-test1", {"simulation.duration": 0.05})


def _with(section, **changes):
    return dataclasses.replace(BASE, **{section: dataclasses.replace(getattr(BASE, section), **changes)})


def test_a_loaded_scenario_passes_as_it_is():
    assert checked(BASE) is BASE


@pytest.mark.parametrize("sc, message", [
    (_with("simulation", duration="5"), "simulation.duration: must be a number"),
    (_with("simulation", output_rate=0.0), "simulation.output_rate: must be >= "),
    (_with("simulation", initial_state=(0.0, 0.0)), "simulation.initial_state: must have 4 entries"),
    (_with("simulation", max_events=2.5), "simulation.max_events: must be an integer"),
    (_with("controller", kind="foo"), "controller.kind: must be one of"),
    (_with("controller", gamma=math.nan), "controller.gamma: not used by controller kind 'hybrid-smc'"),
    (_with("controller", kind="paper-smc", gamma=math.nan), "controller.gamma: must be finite"),
    (_with("controller", sample_rate=0.5), "controller.sample_rate: must be 0"),
    (_with("controller", options=(("no_such_key", 1.0),)), "controller.design.no_such_key: unknown design key"),
    (_with("controller", options=5), "controller.options: must be (key, value) pairs"),
    (_with("reference", times=3.0), "reference.times: must be an array"),
    (dataclasses.replace(BASE, actuator=ActuatorConfig(rate_limit=-1.0)), "actuator.rate_limit: must be > 0"),
    (dataclasses.replace(BASE, sensors=SensorsConfig(motor_counts=2)), "sensors.motor_counts: must be 0"),
    (dataclasses.replace(BASE, plant=None), "plant: must be a PlantParams"),
    (dataclasses.replace(BASE, name=3), "name: must be a string"),
    ("physical-test1", "scenario: must be a gearplay Scenario"),
])
def test_code_built_scenarios_get_the_loaders_one_line(sc, message):
    with pytest.raises(ScenarioError) as exc:
        gearplay.simulate(sc)
    assert str(exc.value).startswith(message), str(exc.value)
    assert "\n" not in str(exc.value)


def test_the_rate_limit_that_gave_0_7_N_m_against_a_0_4_limit_is_refused():
    """The issue's case: rate_limit = -1 silently gave 0.7 N m against a 0.4 N m torque limit."""
    sc = dataclasses.replace(gearplay.load_scenario("realistic-test1", {"simulation.duration": 0.05}),
                             actuator=ActuatorConfig(lag=None, rate_limit=-1.0))
    with pytest.raises(ScenarioError, match=r"^actuator\.rate_limit: must be > 0"):
        gearplay.simulate(sc)


def test_a_valid_code_built_scenario_runs_bit_identically_and_is_checked_once():
    sc = _with("simulation", duration=0.05, output_rate=1000)  # an int where the file has a float
    out = checked(sc)
    assert out == sc and isinstance(out.simulation.output_rate, float)
    assert checked(sc) is sc  # marked: not validated twice
    a, b = gearplay.simulate(sc), gearplay.simulate(BASE)
    assert (a.theta_l == b.theta_l).all()


def test_the_controllers_model_may_differ_from_the_plant_beyond_the_file_keys():
    """A study keeps the nominal friction while it draws the plant's: that model must survive the check."""
    sc = gearplay.load_scenario("realistic-test1", {"simulation.duration": 0.05})
    nominal = sc.plant
    drawn = dataclasses.replace(sc, plant=sc.plant.replace(load_coulomb=sc.plant.load_coulomb * 1.2),
                                controller=dataclasses.replace(sc.controller, nominal=nominal))
    assert checked(drawn).controller.nominal is nominal


_VALUES = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
                    st.lists(st.floats(-1e3, 1e3), max_size=5).map(tuple))
_FIELDS = [(sec, f.name) for sec in ("controller", "reference", "disturbance", "simulation")
           for f in dataclasses.fields(getattr(BASE, sec)) if f.name not in ("nominal", "bounds")]


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(_FIELDS), _VALUES)
def test_any_value_in_any_field_is_accepted_or_one_line(field, value):
    sec, name = field
    sc = _with(sec, **{name: value})
    try:
        out = checked(sc)
    except ScenarioError as exc:
        msg = str(exc)
        assert "\n" not in msg and (msg.startswith(f"{sec}.") or msg.startswith("controller.")), msg
        return
    assert out.simulation.duration > 0
