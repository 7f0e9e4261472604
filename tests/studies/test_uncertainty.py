"""[uncertainty]: generic distributions (schema-discovered fields and ranges), the named box, the draw rule."""

import math

import numpy as np
import pytest

from gearplay.model.config import Distribution
from gearplay.scenario import ScenarioError, load_scenario, scenario_to_toml
from gearplay.scenario.schema import NAMED_BOXES, UNCERTAIN_FIELDS, uncertain_fields
from gearplay.studies.study import _box, _draw_values
from gearplay.studies.uncertainty import apply_values, box, distributions, draw_values, keep_nominal


def test_fields_and_ranges_come_from_the_schema():
    f = uncertain_fields()
    assert {k.split(".", 1)[1] for k in f if k.startswith("plant.")} == set(UNCERTAIN_FIELDS)
    assert f["plant.restitution"] == {"ge": 0, "le": 1} and f["plant.backlash"] == {"ge": 0.0, "le": 10.0}
    assert "disturbance.amplitude" in f and "disturbance.kind" not in f
    assert not any(k.startswith(("controller.", "reference.", "simulation.")) for k in f)


def test_rel_draws_are_bit_identical_to_the_first_study():
    sc = load_scenario("physical-test1")
    ds = distributions(sc)
    for i in range(50):
        new = draw_values(sc, ds, 7, i)
        old = _draw_values(_box(sc), sc.plant, 7, i)
        assert list(new) == [f"plant.{k}" for k in old] and list(new.values()) == list(old.values())


def test_the_paper_table4_box_by_name():
    sc = load_scenario("physical-test1", {"uncertainty.rel": None, "uncertainty.box": "paper-table4"})
    assert dict(sc.uncertainty.rel) == NAMED_BOXES["paper-table4"]
    assert sc.uncertainty == load_scenario("physical-test1").uncertainty  # physical-test1 lists that same box
    # explicit rel entries win over the box's
    sc2 = load_scenario("physical-test1", {"uncertainty.box": "paper-table4", "uncertainty.rel": {"motor_inertia": 0.1}})
    assert dict(sc2.uncertainty.rel)["motor_inertia"] == 0.1 and len(sc2.uncertainty.rel) == 4


def test_distributions_of_plant_and_disturbance_fields():
    sc = load_scenario("physical-test1", {
        "uncertainty.plant.backlash": {"dist": "uniform", "low": 0.08, "high": 0.2},
        "uncertainty.disturbance.amplitude": {"dist": "normal", "std": 1e-4, "low": 0.0},
    })
    assert sc.uncertainty.dists == (Distribution("disturbance.amplitude", "normal", low=0.0, std=1e-4),
                                    Distribution("plant.backlash", "uniform", low=0.08, high=0.2))
    keys = [d.key for d in distributions(sc)]
    assert keys == sorted(keys) and len(keys) == 6
    b = dict((k, (lo, hi)) for k, lo, hi in box(sc))
    assert b["plant.backlash"] == (0.08, 0.2)
    assert b["disturbance.amplitude"] == (pytest.approx(0.00035 - 3e-4), pytest.approx(0.00035 + 3e-4))  # mean +/- 3 std
    vals = [draw_values(sc, distributions(sc), 0, i) for i in range(400)]
    bl = np.array([v["plant.backlash"] for v in vals])
    amp = np.array([v["disturbance.amplitude"] for v in vals])
    assert bl.min() >= 0.08 and bl.max() <= 0.2 and abs(bl.mean() - 0.14) < 0.01
    assert amp.min() >= 0.0 and abs(amp.mean() - 0.00035) < 2e-5 and abs(amp.std() - 1e-4) < 1.5e-5
    run = apply_values(keep_nominal(sc), vals[3], seed=11)
    assert run.plant.backlash == vals[3]["plant.backlash"] and run.disturbance.amplitude == vals[3]["disturbance.amplitude"]
    assert run.controller.nominal == sc.plant and run.simulation.seed == 11
    # written back and loaded again: the same scenario
    import tomllib

    from gearplay.scenario import scenario_from_dict

    assert scenario_from_dict(tomllib.loads(scenario_to_toml(sc))) == sc


@pytest.mark.parametrize("overrides, message", [
    ({"uncertainty.rel.restitution": 0.5, "plant.restitution": 0.9},
     "uncertainty.rel.restitution: uniform 0.9 * (1 +/- 0.5) = [0.45, 1.35] leaves the physical range [0, 1] of plant.restitution"),
    ({"uncertainty.plant.backlash": {"low": -0.1, "high": 0.2}},
     "uncertainty.plant.backlash: uniform [-0.1, 0.2] leaves the physical range [0, 10] of plant.backlash"),
    ({"uncertainty.plant.restitution": {"dist": "normal", "std": 0.1, "high": 1.5}},
     "uncertainty.plant.restitution.high: 1.5 leaves the physical range [0, 1] of plant.restitution"),
    ({"uncertainty.plant.colour": {"rel": 0.1}}, "uncertainty.plant.colour: not a numeric field of [plant]"),
    ({"uncertainty.plant.contact": {"rel": 0.1}}, "uncertainty.plant.contact: not a numeric field of [plant]"),
    ({"uncertainty.controller": {"gamma": {"rel": 0.1}}}, "uncertainty.controller: unknown key"),
    ({"uncertainty.plant.backlash": {"dist": "normal"}}, "uncertainty.plant.backlash: a normal distribution needs std"),
    ({"uncertainty.plant.backlash": {}}, "uncertainty.plant.backlash: a uniform distribution needs rel, or both low and high"),
    ({"uncertainty.plant.backlash": {"dist": "triangle"}}, "uncertainty.plant.backlash.dist: must be one of"),
    ({"uncertainty.plant.motor_inertia": {"rel": 0.1}}, "uncertainty.plant.motor_inertia: plant.motor_inertia is also in [uncertainty.rel]"),
    ({"uncertainty.box": "table9"}, "uncertainty.box: must be one of"),
])
def test_bad_distributions_are_one_line(overrides, message):
    with pytest.raises(ScenarioError) as exc:
        load_scenario("physical-test1", overrides)
    assert str(exc.value).startswith(message) and "\n" not in str(exc.value)


def test_truncated_normal_at_a_physical_bound():
    sc = load_scenario("physical-test1", {"uncertainty.plant.restitution": {"dist": "normal", "std": 0.5}})
    v = np.array([draw_values(sc, distributions(sc), 1, i)["plant.restitution"] for i in range(300)])
    assert v.min() >= 0.0 and v.max() <= 1.0 and math.isclose(v.min(), 0.0, abs_tol=0.02)
