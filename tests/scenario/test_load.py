"""Scenario files: schema, overrides, built-ins, rejections, TOML round trip."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import pytest

from gearplay.model.config import (
    ControllerConfig,
    DisturbanceConfig,
    ReferenceConfig,
    Scenario,
    SimulationConfig,
    UncertaintyConfig,
)
from gearplay.control.registry import design_keys

DESIGN_KEYS = design_keys()
from gearplay.model.params import CoefficientBounds, PlantParams, paper_table2, paper_table4_bounds
from gearplay.scenario import (
    ScenarioError,
    apply_overrides,
    builtin_scenarios,
    load_scenario,
    parse_override,
    parse_overrides,
    scenario_from_dict,
    scenario_to_dict,
    scenario_to_toml,
    toml_dumps,
)

PLANT = {
    "motor_inertia": 0.02,
    "load_inertia": 0.165,
    "motor_damping": 0.002,
    "load_damping": 0.007,
    "gear_ratio": 4.0,
    "backlash": 0.1,
}


def minimal(**sections) -> dict:
    d = {"plant": dict(PLANT)}
    d.update(sections)
    return d


def write(tmp_path, text, name="sc.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# ----------------------------------------------------------------------------
# built-ins
# ----------------------------------------------------------------------------
def test_builtins_listed():
    names = builtin_scenarios()
    assert "paper-test1" in names and "paper-test2" in names
    assert names == sorted(names)


@pytest.mark.parametrize("name", ["paper-test1", "paper-test2"])
def test_builtin_matches_paper_section5(name):
    sc = load_scenario(name)
    assert sc.name == name
    # Table 2 plant, rigid contact, plastic impact
    assert sc.plant == paper_table2(contact="rigid", restitution=0.0)
    p = sc.plant
    assert (p.backlash, p.gear_ratio, p.motor_inertia, p.load_inertia, p.motor_damping, p.load_damping) == (
        0.1, 4.0, 0.02, 0.165, 0.002, 0.007,
    )
    c = sc.controller
    assert c.kind == "paper-smc"
    assert c.sample_rate == 10000.0
    assert c.smoothing == "atan" and c.gamma == 100.0
    assert c.lambda_cm == 25.0 and c.lambda_bm == 25.0
    assert c.reading == "corrected" and c.gains == "paper"
    assert c.bounds == paper_table4_bounds()
    assert c.nominal is None and sc.nominal == sc.plant
    assert c.torque_limit is None
    d = sc.disturbance
    assert (d.kind, d.amplitude, d.period) == ("sine", 0.00035, 50.0)
    s = sc.simulation
    assert (s.duration, s.output_rate, s.initial_state) == (100.0, 1000.0, (0.0, 0.0, 0.0, 0.0))
    assert isinstance(sc.description, str) and "\n" not in sc.description.strip()


def test_paper_test1_reference():
    sc = load_scenario("paper-test1")
    r = sc.reference
    assert (r.kind, r.amplitude, r.period, r.phase, r.offset) == ("sine", 2.0, 50.0, 0.0, 0.0)
    assert "5.1" in sc.description


def test_paper_test2_reference():
    sc = load_scenario("paper-test2")
    r = sc.reference
    assert r.kind == "steps"
    assert r.times == (0.0, 15.0, 35.0, 55.0, 75.0)
    assert r.values == (1.0, -2.0, 0.5, -1.5, -0.75)
    assert "5.3" in sc.description


# ----------------------------------------------------------------------------
# schema mirrors the dataclasses
# ----------------------------------------------------------------------------
def test_schema_fields_are_the_dataclass_fields():
    from gearplay.scenario import schema as S

    names = lambda dc: {f.name for f in dataclasses.fields(dc)}  # noqa: E731
    assert set(S.PlantModel.model_fields) == names(PlantParams) | {alt for _, alt in S.MESH_FORMS}
    assert set(S.NominalModel.model_fields) == set(S.PHYSICAL_KEYS)
    assert set(S.BoundsModel.model_fields) == names(CoefficientBounds)
    assert set(S.ControllerModel.model_fields) == (names(ControllerConfig) - {"options"}) | {"design"}
    assert set(S.ReferenceModel.model_fields) == names(ReferenceConfig)
    assert set(S.DisturbanceModel.model_fields) == names(DisturbanceConfig)
    assert set(S.SimulationModel.model_fields) == names(SimulationConfig)
    # [uncertainty]: rel and draws as stored; box expands into rel; one table of distributions per
    # true-system section, stored together as UncertaintyConfig.dists
    assert set(S.UncertaintyModel.model_fields) == (names(UncertaintyConfig) - {"dists"}) | {"box", *S.UNCERTAIN_SECTIONS}
    assert set(S.ScenarioModel.model_fields) == names(Scenario)


def test_plant_defaults_are_the_dataclass_defaults():
    from gearplay.scenario import schema as S

    for f in dataclasses.fields(PlantParams):
        if f.default is not dataclasses.MISSING:
            assert S.PlantModel.model_fields[f.name].default == f.default, f.name
            assert type(S.PlantModel.model_fields[f.name].default) is type(f.default), f.name


def test_defaults_are_the_dataclass_defaults():
    sc = scenario_from_dict(minimal(), name="m")
    assert sc == Scenario(name="m", plant=PlantParams(**PLANT))
    assert sc.controller == ControllerConfig()
    assert sc.reference == ReferenceConfig()
    assert sc.simulation == SimulationConfig()
    assert sc.uncertainty == UncertaintyConfig()


def test_integers_accepted_for_floats(tmp_path):
    p = write(
        tmp_path,
        "[plant]\nmotor_inertia = 1\nload_inertia = 2\nmotor_damping = 0\nload_damping = 0\n"
        "gear_ratio = 3\nbacklash = 0\n[controller]\nsample_rate = 1000\n",
    )
    sc = load_scenario(p)
    assert sc.name == "sc"  # file stem when no name is given
    assert isinstance(sc.plant.motor_inertia, float) and sc.plant.gear_ratio == 3.0
    assert isinstance(sc.controller.sample_rate, float)


# ----------------------------------------------------------------------------
# overrides
# ----------------------------------------------------------------------------
def test_overrides_applied():
    sc = load_scenario(
        "paper-test1",
        {"plant.backlash": 0.05, "simulation.duration": 2, "controller.kind": "pid", "name": "x"},
    )
    assert sc.plant.backlash == 0.05
    assert sc.simulation.duration == 2.0
    assert sc.controller.kind == "pid"
    assert sc.name == "x"
    # the rest is untouched
    assert sc.controller.bounds == paper_table4_bounds()
    assert sc.reference == load_scenario("paper-test1").reference


def test_override_into_bounds_string_expands_table4():
    sc = load_scenario("paper-test1", {"controller.bounds.d_c": 0.01})
    assert sc.controller.bounds == dataclasses.replace(paper_table4_bounds(), d_c=0.01)


def test_override_none_removes_key():
    sc = load_scenario("paper-test1", {"controller.bounds": None})
    assert sc.controller.bounds is None
    sc = load_scenario("paper-test1", {"controller.torque_limit": 0.5})
    assert sc.controller.torque_limit == 0.5


def test_override_sequence_values_and_tables():
    sc = load_scenario(
        "paper-test2",
        {"simulation.initial_state": (0.05, 0.0, 0.0, 0.0), "reference.times": [0, 5], "reference.values": [1, 2]},
    )
    assert sc.simulation.initial_state == (0.05, 0.0, 0.0, 0.0)
    assert sc.reference.times == (0.0, 5.0) and sc.reference.values == (1.0, 2.0)


def test_apply_overrides_does_not_mutate_input():
    raw = minimal()
    out = apply_overrides(raw, {"plant.backlash": 0.2, "controller.nominal.backlash": 0.1})
    assert raw["plant"]["backlash"] == 0.1 and "controller" not in raw
    assert out["plant"]["backlash"] == 0.2 and out["controller"] == {"nominal": {"backlash": 0.1}}


@pytest.mark.parametrize(
    "overrides, field",
    [
        ({"plant.bogus": 1.0}, "plant.bogus"),
        ({"bogus.key": 1.0}, "bogus"),
        ({"controller.nominal.bogus": 1.0}, "controller.nominal.bogus"),
        ({"plant.backlash.x": 1.0}, "plant.backlash"),
        ({"plant..backlash": 1.0}, "plant..backlash"),
        ({"controller.design.bandwidth": 20}, "controller.design.bandwidth"),
    ],
)
def test_unknown_override_keys_rejected(overrides, field):
    with pytest.raises(ScenarioError) as ei:
        load_scenario("paper-test1", overrides)
    msg = str(ei.value)
    assert field in msg and "\n" not in msg


def test_unknown_key_lists_allowed():
    with pytest.raises(ScenarioError, match=r"^plant\.bogus: unknown key \(allowed: .*motor_inertia"):
        load_scenario("paper-test1", {"plant.bogus": 1})


@pytest.mark.parametrize(
    "text, expected",
    [
        ("plant.backlash=0.05", ("plant.backlash", 0.05)),
        ("controller.kind=pid", ("controller.kind", "pid")),
        ("controller.kind='pid'", ("controller.kind", "pid")),
        (" simulation.max_events = 10 ", ("simulation.max_events", 10)),
        ("reference.times=[0, 15]", ("reference.times", [0, 15])),
        ("controller.reading=literal", ("controller.reading", "literal")),
        ("x.flag=true", ("x.flag", True)),
        ("description=a=b", ("description", "a=b")),
        ("plant.backlash=nan", ("plant.backlash", "nan")),
    ],
)
def test_parse_override(text, expected):
    k, v = parse_override(text)
    if expected[1] == "nan":
        assert k == expected[0] and math.isnan(v)
    else:
        assert (k, v) == expected


@pytest.mark.parametrize("text", ["plant.backlash", "=3", "plant. x=1", "a..b=1", ""])
def test_parse_override_malformed(text):
    with pytest.raises(ScenarioError) as ei:
        parse_override(text)
    assert "--set" in str(ei.value)


def test_parse_overrides_later_wins():
    assert parse_overrides(["a.b=1", "a.b=2", "c=x"]) == {"a.b": 2, "c": "x"}


# ----------------------------------------------------------------------------
# nominal model
# ----------------------------------------------------------------------------
def test_nominal_absent_follows_plant():
    sc = load_scenario("paper-test1", {"plant.motor_inertia": 0.03})
    assert sc.controller.nominal is None
    assert sc.nominal.motor_inertia == 0.03


def test_partial_nominal_defaults_to_plant(tmp_path):
    p = write(
        tmp_path,
        "[plant]\n" + "".join(f"{k} = {v}\n" for k, v in PLANT.items()) + "restitution = 0.3\ncontact = 'paper'\n"
        "[controller.nominal]\nbacklash = 0.05\nload_inertia = 0.2\n",
    )
    sc = load_scenario(p)
    n = sc.controller.nominal
    assert n.backlash == 0.05 and n.load_inertia == 0.2
    assert n.motor_inertia == 0.02 and n.gear_ratio == 4.0 and n.load_damping == 0.007
    # non-physical fields come from the plant
    assert n.restitution == 0.3 and n.contact == "paper"
    # changing the plant retunes what the nominal table leaves out
    sc2 = load_scenario(p, {"plant.motor_inertia": 0.04, "plant.backlash": 0.2})
    assert sc2.controller.nominal.motor_inertia == 0.04
    assert sc2.controller.nominal.backlash == 0.05
    assert sc2.plant.backlash == 0.2


def test_empty_nominal_table_is_plant_copy():
    sc = scenario_from_dict(minimal(controller={"nominal": {}}))
    assert sc.controller.nominal == sc.plant


# ----------------------------------------------------------------------------
# design keys, bounds, uncertainty
# ----------------------------------------------------------------------------
_SAMPLE = {float: 0.25, int: 3, bool: True, str: "x", tuple: [1.0, 2.0], list: [1.0, 2.0]}


@pytest.mark.parametrize("kind", sorted(DESIGN_KEYS))
def test_design_keys_accepted_and_sorted(kind):
    keys = DESIGN_KEYS[kind]
    design = {k: _SAMPLE[t] for k, t in keys.items() if t in _SAMPLE}
    if "position_factor" in design:
        design["position_factor"] = 2.5  # its range is (1, 1e6]
    sc = scenario_from_dict(minimal(controller={"kind": kind, "design": design}))
    assert [k for k, _ in sc.controller.options] == sorted(design)
    for k, v in sc.controller.options:
        assert v == (tuple(design[k]) if isinstance(design[k], list) else design[k])
    with pytest.raises(ScenarioError, match=rf"^controller\.design\.not_a_key: unknown design key for controller kind '{kind}'"):
        scenario_from_dict(minimal(controller={"kind": kind, "design": {"not_a_key": 1.0}}))


@pytest.mark.parametrize(
    "kind, key, value, expected",
    [
        ("pid", "position_factor", 0.25, "controller.design.position_factor: must be in (1, 1e+06] (got 0.25)"),
        ("hybrid-smc", "torque_margin", 5e-324, "controller.design.torque_margin: must be in [0.001, 1] (got 5e-324)"),
        ("hybrid-smc", "gap_bandwidth", 1e-300, "controller.design.gap_bandwidth: must be in [1e-06, 1e+09]"),
        ("paper-smc", "gap_tolerance", -1.0, "controller.design.gap_tolerance: must be in [0, 10] (got -1.0)"),
        ("hybrid-smc", "design_torque", 1e300, "controller.design.design_torque: must be in [1e-09, 1e+06]"),
    ],
)
def test_design_key_ranges_checked_at_load(kind, key, value, expected):
    with pytest.raises(ScenarioError) as ei:
        scenario_from_dict(minimal(controller={"kind": kind, "design": {key: value}}))
    assert str(ei.value).startswith(expected), str(ei.value)


def test_paper_smc_gap_tolerance():
    sc = load_scenario("paper-test1", {"controller.design.gap_tolerance": 1e-6})
    assert sc.controller.options == (("gap_tolerance", 1e-6),)
    assert sc.controller.option("gap_tolerance") == 1e-6
    with pytest.raises(ScenarioError, match=r"^controller\.design\.gap_tolerance: must be a number \(got 'big'\)"):
        load_scenario("paper-test1", {"controller.design.gap_tolerance": "big"})
    with pytest.raises(ScenarioError, match=r"^controller\.design\.gap_tolerance: must be finite"):
        load_scenario("paper-test1", {"controller.design.gap_tolerance": math.nan})


def test_bounds_table_and_string(tmp_path):
    b = {"da_c": 0.1, "db_c": 1.0, "d_c": 0.0, "da_1": 0.2, "da_2": 0.3, "db_b": 2.0, "d_b": 0.01}
    sc = scenario_from_dict(minimal(controller={"bounds": b}))
    assert sc.controller.bounds == CoefficientBounds(**b)
    sc = scenario_from_dict(minimal(controller={"bounds": "paper-table4"}))
    assert sc.controller.bounds == paper_table4_bounds()
    assert scenario_from_dict(minimal()).controller.bounds is None


def test_uncertainty_rel():
    sc = scenario_from_dict(minimal(uncertainty={"draws": 10, "rel": {"load_inertia": 0.3, "motor_inertia": 0.2}}))
    assert sc.uncertainty == UncertaintyConfig(rel=(("load_inertia", 0.3), ("motor_inertia", 0.2)), draws=10)


# ----------------------------------------------------------------------------
# rejections: one line naming the dotted field
# ----------------------------------------------------------------------------
REJECT = [
    # (overrides on paper-test1, start of the expected message)
    ({"plant.motor_inertia": -0.02}, "plant.motor_inertia: must be >= 1e-09 (got -0.02)"),
    ({"plant.load_inertia": 0.0}, "plant.load_inertia: must be >= 1e-09 (got 0.0)"),
    ({"plant.gear_ratio": 0}, "plant.gear_ratio: must be >= 0.001 (got 0)"),
    ({"plant.backlash": -0.1}, "plant.backlash: must be >= 0"),
    ({"plant.motor_damping": -1e-3}, "plant.motor_damping: must be >= 0"),
    ({"plant.load_damping": -1.0}, "plant.load_damping: must be >= 0"),
    ({"plant.restitution": 1.5}, "plant.restitution: must be <= 1"),
    ({"plant.restitution": -0.1}, "plant.restitution: must be >= 0"),
    ({"plant.stick_velocity": -1.0}, "plant.stick_velocity: must be >= 0"),
    ({"plant.contact": "soft"}, "plant.contact: must be one of 'rigid', 'paper' or 'elastic' (got 'soft')"),
    ({"plant.backlash": "abc"}, "plant.backlash: must be a number (got 'abc')"),
    ({"plant.backlash": True}, "plant.backlash: must be a number (got True)"),
    ({"plant.backlash": math.nan}, "plant.backlash: must be finite"),
    ({"plant.motor_inertia": math.inf}, "plant.motor_inertia: must be finite"),
    ({"plant.backlash": None}, "plant.backlash: required but missing"),
    ({"controller.kind": "lqr"}, "controller.kind: must be one of"),
    ({"controller.kind": 3}, "controller.kind: must be a string"),
    ({"controller.sample_rate": -1.0}, "controller.sample_rate: must be >= 0"),
    ({"controller.torque_limit": 0.0}, "controller.torque_limit: must be >= 1e-09"),
    ({"controller.torque_limit": -2.0}, "controller.torque_limit: must be >= 1e-09"),
    ({"controller.torque_limit": 1e-300}, "controller.torque_limit: must be >= 1e-09 (got 1e-300)"),
    ({"controller.sample_rate": 1e-300}, "controller.sample_rate: must be 0 (continuous-time control) or >= 1 Hz (got 1e-300)"),
    ({"controller.sample_rate": 1e300}, "controller.sample_rate: must be <= 1e+07 (got 1e+300)"),
    ({"plant.motor_damping": 1e300}, "plant.motor_damping: must be <= 1e+06 (got 1e+300)"),
    ({"plant.gear_ratio": 1e-300}, "plant.gear_ratio: must be >= 0.001"),
    ({"plant.backlash": 11.0}, "plant.backlash: must be <= 10"),
    ({"reference.amplitude": 1e300}, "reference.amplitude: must be <= 1e+06"),
    ({"simulation.initial_state": [0, 1e300, 0, 0]}, "simulation.initial_state[1]: must be <= 1e+06"),
    ({"simulation.max_events": 10**30}, "simulation.max_events: must be <= 1000000000"),
    ({"simulation.rtol": 1e-300}, "simulation.rtol: must be >= 1e-14"),
    ({"controller.smoothing": "erf"}, "controller.smoothing: must be one of"),
    ({"controller.reading": "loose"}, "controller.reading: must be one of"),
    ({"controller.gains": "other"}, "controller.gains: must be one of"),
    ({"controller.gamma": 0.0}, "controller.gamma: must be >= 1e-06"),
    ({"controller.lambda_cm": -25.0}, "controller.lambda_cm: must be >= 1e-06"),
    ({"controller.coeff_rel": 1.0}, "controller.coeff_rel: must be < 1"),
    ({"controller.coeff_rel": -0.1}, "controller.coeff_rel: must be >= 0"),
    ({"controller.load_torque_max": -1e-3}, "controller.load_torque_max: must be >= 0"),
    ({"controller.bounds": "table5"}, "controller.bounds: must be a table of the seven bounds or the string 'paper-table4'"),
    ({"controller.bounds": {"da_c": 1.0}}, "controller.bounds.db_c: required but missing"),
    ({"controller.bounds.db_b": -1.0}, "controller.bounds.db_b: must be >= 0"),
    ({"controller.nominal.motor_inertia": -1.0}, "controller.nominal.motor_inertia: must be >= 1e-09"),
    ({"controller.nominal.restitution": 0.5}, "controller.nominal.restitution: unknown key"),
    ({"controller.design": 3}, "controller.design: must be a table"),
    ({"reference.kind": "ramp"}, "reference.kind: must be one of"),
    ({"reference.period": 0.0}, "reference.period: must be >= 1e-06 (got 0.0)"),
    ({"reference.kind": "steps", "reference.period": -1.0}, "reference.period: must be >= 1e-06"),
    ({"reference.amplitude": math.inf}, "reference.amplitude: must be finite"),
    ({"reference.kind": "steps", "reference.times": [], "reference.values": []}, "reference.times: a 'steps' reference needs"),
    ({"reference.kind": "steps", "reference.times": [1, 2], "reference.values": [1, 2]}, "reference.times: must start at 0 (got 1)"),
    (
        {"reference.kind": "steps", "reference.times": [0, 15, 10], "reference.values": [1, 2, 3]},
        "reference.times: must be strictly increasing (times[2] = 10 after times[1] = 15)",
    ),
    ({"reference.kind": "steps", "reference.times": [0, 5, 5], "reference.values": [1, 2, 3]}, "reference.times: must be strictly increasing"),
    ({"reference.kind": "steps", "reference.times": [0, 5], "reference.values": [1, 2, 3]}, "reference.values: must have one value per time (3 values for 2 times)"),
    ({"reference.kind": "steps", "reference.times": [0, "a"], "reference.values": [1, 2]}, "reference.times[1]: must be a number (got 'a')"),
    ({"reference.kind": "steps", "reference.times": [0, 5], "reference.values": [1, math.nan]}, "reference.values[1]: must be finite"),
    (
        {"reference.kind": "point-to-point", "reference.times": [0, 5, 6], "reference.values": [1, 2, 3], "reference.transition": 2.0},
        "reference.transition: must not exceed the shortest interval",
    ),
    (
        {"reference.kind": "point-to-point", "reference.times": [0, 5], "reference.values": [1, 2], "reference.transition": 0.0},
        "reference.transition: must be > 0 for a point-to-point reference",
    ),
    ({"reference.transition": -1.0}, "reference.transition: must be >= 0"),
    ({"disturbance.kind": "noise"}, "disturbance.kind: must be one of"),
    ({"disturbance.period": -50.0}, "disturbance.period: must be >= 1e-06 (got -50.0)"),
    ({"disturbance.amplitude": math.nan}, "disturbance.amplitude: must be finite"),
    ({"simulation.duration": 0.0}, "simulation.duration: must be >= 1e-06 (got 0.0)"),
    ({"simulation.duration": -5}, "simulation.duration: must be >= 1e-06 (got -5)"),
    ({"simulation.output_rate": 0}, "simulation.output_rate: must be >= 0.001"),
    ({"simulation.output_rate": 1e6}, "simulation.output_rate: duration x output_rate = 1e+08 samples exceeds the limit of 2e+07"),
    (
        {"controller.sample_rate": 1e7},
        "controller.sample_rate: duration x sample_rate = 1e+09 samples exceeds the limit of 1e+08",
    ),
    ({"simulation.duration": 1e5, "simulation.output_rate": 1.0, "controller.sample_rate": 1e4}, "controller.sample_rate: duration x sample_rate = 1e+09"),
    ({"simulation.engine": "fast"}, "simulation.engine: must be one of"),
    ({"simulation.rtol": 0.0}, "simulation.rtol: must be >= 1e-14"),
    ({"simulation.max_events": 1.5}, "simulation.max_events: must be an integer (got 1.5)"),
    ({"simulation.max_events": 0}, "simulation.max_events: must be >= 1"),
    ({"simulation.seed": -1}, "simulation.seed: must be >= 0"),
    ({"simulation.initial_state": [0, 0, 0]}, "simulation.initial_state: must have 4 entries"),
    ({"simulation.initial_state": [0, math.nan, 0, 0]}, "simulation.initial_state[1]: must be finite"),
    ({"simulation.initial_state": 0.0}, "simulation.initial_state: must be an array"),
    (
        {"simulation.initial_state": [0.6, 0.0, 0.1, 0.0]},
        "simulation.initial_state: gap theta_m - N theta_l = 0.2 rad lies outside +/-backlash = +/-0.1 rad",
    ),
    ({"simulation.initial_state": [-0.2, 0, 0, 0]}, "simulation.initial_state: gap theta_m - N theta_l = -0.2 rad"),
    ({"uncertainty.draws": 0}, "uncertainty.draws: must be >= 1"),
    ({"uncertainty.rel.motor_inertia": 1.0}, "uncertainty.rel.motor_inertia: must be < 1"),
    ({"uncertainty.rel.motor_inertia": math.nan}, "uncertainty.rel.motor_inertia: must be finite"),
    ({"uncertainty.rel.colour": 0.1}, "uncertainty.rel.colour: not a numeric plant field"),
    ({"name": 5}, "name: must be a string"),
    ({"description": ["a"]}, "description: must be a string"),
    ({"plant": 3}, "plant: must be a table"),
]


@pytest.mark.parametrize("overrides, expected", REJECT, ids=[next(iter(o)) for o, _ in REJECT])
def test_rejections(overrides, expected):
    with pytest.raises(ScenarioError) as ei:
        load_scenario("paper-test1", overrides)
    msg = str(ei.value)
    assert msg.startswith(expected), msg
    assert "\n" not in msg
    assert isinstance(ei.value, ValueError)


def test_initial_state_on_the_flank_is_accepted():
    sc = load_scenario("paper-test1", {"simulation.initial_state": [0.5, 0.0, 0.1, 0.0]})
    assert sc.simulation.initial_state[0] == 0.5
    with pytest.raises(ScenarioError, match="simulation.initial_state"):
        load_scenario("paper-test1", {"simulation.initial_state": [0.5 + 1e-6, 0.0, 0.1, 0.0]})
    sc = load_scenario("paper-test1", {"simulation.initial_state": [0.1, 0.0, 0.0, 0.0]})
    assert sc.simulation.initial_state[0] == 0.1


def test_several_problems_reported_on_one_line():
    with pytest.raises(ScenarioError) as ei:
        load_scenario("paper-test1", {"plant.backlash": -1.0, "plant.gear_ratio": -1.0})
    msg = str(ei.value)
    assert "\n" not in msg and "(and 1 more problem)" in msg


def test_missing_plant_table(tmp_path):
    p = write(tmp_path, "[controller]\nkind = 'pid'\n")
    with pytest.raises(ScenarioError, match=r"^plant: required but missing$"):
        load_scenario(p)


def test_unknown_toml_key_and_section(tmp_path):
    base = "[plant]\n" + "".join(f"{k} = {v}\n" for k, v in PLANT.items())
    with pytest.raises(ScenarioError, match=r"^plant\.inertia: unknown key"):
        load_scenario(write(tmp_path, base + "inertia = 1.0\n"))
    with pytest.raises(ScenarioError, match=r"^solver: unknown key"):
        load_scenario(write(tmp_path, base + "[solver]\nx = 1\n"))
    with pytest.raises(ScenarioError, match=r"^controller\.design\.bandwidth: unknown design key for controller kind 'paper-smc'"):
        load_scenario(write(tmp_path, base + "[controller.design]\nbandwidth = 20\n"))


def test_malformed_toml_names_line(tmp_path):
    p = write(tmp_path, "[plant]\nbacklash = 0.1\nmotor_inertia = = 2\n")
    with pytest.raises(ScenarioError) as ei:
        load_scenario(p)
    msg = str(ei.value)
    assert "invalid TOML" in msg and "line 3" in msg and str(p) in msg and "\n" not in msg


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(ScenarioError, match="no such file or built-in scenario"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="no such file or built-in scenario"):
        load_scenario("paper-test9")
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)


# ----------------------------------------------------------------------------
# TOML round trip
# ----------------------------------------------------------------------------
def _rich_scenario() -> Scenario:
    plant = paper_table2(contact="paper", restitution=0.4, stick_velocity=1e-5)
    return Scenario(
        name="rich one",
        plant=plant,
        controller=ControllerConfig(
            kind="paper-smc",
            sample_rate=0.0,
            torque_limit=0.7,
            smoothing="sat",
            gamma=55.5,
            boundary_layer=0.003,
            lambda_cm=12.0,
            lambda_bm=30.0,
            reading="literal",
            gains="rigorous",
            nominal=plant.replace(backlash=0.09, load_inertia=0.2),
            bounds=CoefficientBounds(0.1, 2.0, 0.003, 0.04, 0.05, 6.0, 1e-7),
            coeff_rel=0.3,
            load_torque_max=0.001,
            options=(("gap_tolerance", 1e-12),),
        ),
        reference=ReferenceConfig(
            kind="point-to-point", amplitude=1.0, period=7.0, phase=0.3, offset=-0.1,
            times=(0.0, 2.5, 7.0), values=(0.3, -1.0 / 3.0, 2.0), transition=0.5,
        ),
        disturbance=DisturbanceConfig(kind="constant", amplitude=-1e-4, period=3.0, phase=1.0, offset=2e-5),
        simulation=SimulationConfig(
            duration=12.5, output_rate=250.0, initial_state=(0.05, -0.1, 0.0, 0.2), engine="reference",
            rtol=1e-7, atol=1e-10, max_events=1234, seed=42,
        ),
        uncertainty=UncertaintyConfig(rel=(("backlash", 0.1), ("motor_inertia", 0.25)), draws=17),
        description='quotes " and \\ backslash, tab\t, newline\n, unicode \u03b2 \u00e9, control \x01 and del \x7f',
    )


@pytest.mark.parametrize("which", ["rich", *builtin_scenarios()])
def test_toml_round_trip(tmp_path, which):
    sc = _rich_scenario() if which == "rich" else load_scenario(which)
    text = scenario_to_toml(sc)
    data = tomllib.loads(text)  # valid TOML
    p = tmp_path / "resolved.toml"
    p.write_text(text)
    back = load_scenario(p)
    assert back == sc
    # writing again gives the same text (stable)
    assert scenario_to_toml(back) == text
    # fully resolved: every schema field that is not None is written
    for f in dataclasses.fields(SimulationConfig):
        assert f.name in data["simulation"]
    for f in dataclasses.fields(ReferenceConfig):
        assert f.name in data["reference"]
    # (the mesh keys only with elastic contact, a static friction level only when given: docs/scenario.md)
    omitted = {"mesh_stiffness", "mesh_damping"} if sc.plant.contact != "elastic" else set()
    omitted |= {k for k in ("motor_static", "load_static") if getattr(sc.plant, k) is None}
    assert set(data["plant"]) == {f.name for f in dataclasses.fields(PlantParams)} - omitted
    assert scenario_from_dict(scenario_to_dict(sc)) == sc


def test_round_trip_after_overrides(tmp_path):
    sc = load_scenario("paper-test1", {"controller.nominal.backlash": 0.05, "uncertainty.rel.load_damping": 0.5})
    p = tmp_path / "x.toml"
    p.write_text(scenario_to_toml(sc))
    assert load_scenario(p) == sc


def test_toml_writer_values():
    d = {"a": 1, "b": 1e-11, "c": -0.0, "d": True, "e": "x\"y", "f": [1.5, 2], "g": {"h": {"i": 1}}, "we ird": 2,
         "j": {"k": []}, "l": 1e300}
    assert tomllib.loads(toml_dumps(d)) == d
    with pytest.raises(ValueError, match=r"^g\.x\[1\]: cannot write a non-finite float"):
        toml_dumps({"g": {"x": [1.0, math.nan]}})
    assert tomllib.loads(toml_dumps({"t": (1, 2.5)})) == {"t": [1, 2.5]}


def test_resolved_toml_notes_are_comments_at_the_top():
    text = scenario_to_toml(load_scenario("paper-test1"))
    head = text.split("\n\n", 1)[0].splitlines()
    assert all(line.startswith("# ") for line in head)
    assert any("controller.torque_limit not set" in line for line in head)
    assert any("Table 4" in line for line in head)
    assert "#" not in text.split("\n\n", 1)[1]


@pytest.mark.parametrize("text, where", [
    ('"" = 1\n', '"": unknown key'),
    ('[plant]\n"" = 1\n', 'plant."": unknown key'),
    ('[plant]\n"a b" = 1\n', 'plant."a b": unknown key'),
    ('[controller.design]\n"" = 1\n', 'controller.design."": unknown design key'),
])
def test_a_key_that_is_not_bare_is_shown_quoted(text, where):
    """An empty or spaced key is named in the message, quoted as TOML writes it (issue 18)."""
    from gearplay.scenario.load import scenario_from_dict
    import tomllib

    data = tomllib.loads(text)
    base = {"backlash": 0.1, "gear_ratio": 4.0, "motor_inertia": 0.02, "load_inertia": 0.1, "motor_damping": 0.0,
            "load_damping": 0.0}
    data.setdefault("plant", {}).update(base)
    with pytest.raises(ScenarioError) as exc:
        scenario_from_dict(data)
    assert str(exc.value).startswith(where), str(exc.value)
