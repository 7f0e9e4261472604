"""The [plant] keys of issue 11: elastic mesh (both forms), friction; defaults, conversion, rejections, round trip."""

from __future__ import annotations

import dataclasses
import math
import tomllib

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gearplay.model import mesh
from gearplay.model.params import PlantParams
from gearplay.scenario import ScenarioError, load_scenario, scenario_from_dict, scenario_to_dict, scenario_to_toml

PLANT = {"motor_inertia": 0.02, "load_inertia": 0.165, "motor_damping": 0.002, "load_damping": 0.007,
         "gear_ratio": 4.0, "backlash": 0.1}
MU = mesh.reduced_load_inertia(0.02, 0.165, 4.0)
EPS = 2.0**-52


def plant(**keys) -> dict:
    return {"plant": {**PLANT, **keys}}


def elastic(**keys) -> dict:
    return plant(contact="elastic", **keys)


def _round_trip(sc, tmp_path):
    text = scenario_to_toml(sc)
    tomllib.loads(text)
    p = tmp_path / "back.toml"
    p.write_text(text)
    back = load_scenario(p)
    assert back == sc and back.plant == sc.plant
    assert scenario_to_toml(back) == text
    assert scenario_from_dict(scenario_to_dict(sc)) == sc
    return text


# ----------------------------------------------------------------------------
# defaults: a scenario without the new keys is what it was
# ----------------------------------------------------------------------------
def test_defaults_are_the_ideal_plant():
    p = scenario_from_dict(plant()).plant
    assert p == PlantParams(**PLANT)
    assert (p.mesh_stiffness, p.mesh_damping, p.motor_coulomb, p.load_coulomb, p.stribeck_velocity) == (0.0,) * 5
    assert p.motor_static is None and p.load_static is None and p.is_ideal


def test_ideal_scenarios_write_no_new_keys_they_do_not_need(tmp_path):
    text = _round_trip(load_scenario("physical-test1"), tmp_path)
    data = tomllib.loads(text)["plant"]
    assert not {"mesh_stiffness", "mesh_damping", "mesh_frequency", "mesh_damping_ratio", "motor_static",
                "load_static"} & set(data)
    assert data["motor_coulomb"] == data["load_coulomb"] == data["stribeck_velocity"] == 0.0
    assert "derived from mesh_stiffness" not in text


# ----------------------------------------------------------------------------
# the elastic mesh, both forms
# ----------------------------------------------------------------------------
def test_elastic_stiffness_damping_as_given():
    p = scenario_from_dict(elastic(mesh_stiffness=5000, mesh_damping=2.5)).plant
    assert (p.contact, p.mesh_stiffness, p.mesh_damping) == ("elastic", 5000.0, 2.5)
    assert type(p.mesh_stiffness) is float


def test_frequency_and_ratio_are_converted():
    p = scenario_from_dict(elastic(mesh_frequency=200, mesh_damping_ratio=0.05)).plant
    k, c = mesh.stiffness_damping(200.0, 0.05, MU)
    assert p.mesh_stiffness == k and p.mesh_damping == pytest.approx(c, rel=4 * EPS)
    m = mesh.mesh_properties(p)
    assert m.frequency_hz == pytest.approx(200.0, rel=4 * EPS) and m.damping_ratio == pytest.approx(0.05, rel=8 * EPS)


@pytest.mark.parametrize("keys", [
    {"mesh_stiffness": 5000, "mesh_damping_ratio": 0.05},
    {"mesh_frequency": 50, "mesh_damping": 1.0},
    {"mesh_frequency": 50},
])
def test_forms_may_be_mixed(keys):
    p = scenario_from_dict(elastic(**keys)).plant
    k = keys.get("mesh_stiffness") or mesh.stiffness_damping(keys["mesh_frequency"], 0.0, MU)[0]
    assert p.mesh_stiffness == pytest.approx(k, rel=4 * EPS)
    if "mesh_damping_ratio" in keys:
        assert mesh.damping_ratio(p.mesh_stiffness, p.mesh_damping, MU) == pytest.approx(0.05, rel=8 * EPS)
    else:
        assert p.mesh_damping == keys.get("mesh_damping", 0.0)


def test_an_override_of_one_form_replaces_the_other_form_of_the_file():
    base = elastic(mesh_stiffness=5000, mesh_damping_ratio=0.05)
    p = scenario_from_dict(base, {"plant.mesh_frequency": 100}).plant
    assert p.mesh_stiffness == mesh.stiffness_damping(100.0, 0.0, MU)[0]
    assert mesh.damping_ratio(p.mesh_stiffness, p.mesh_damping, MU) == pytest.approx(0.05, rel=8 * EPS)  # zeta held
    p = scenario_from_dict(base, {"plant.mesh_damping": 1.0}).plant
    assert (p.mesh_stiffness, p.mesh_damping) == (5000.0, 1.0)
    # both forms in the overrides: still an error
    with pytest.raises(ScenarioError, match=r"^plant\.mesh_frequency: give plant\.mesh_stiffness or"):
        scenario_from_dict(base, {"plant.mesh_frequency": 100, "plant.mesh_stiffness": 10})
    # deleting a key is not setting the other form
    with pytest.raises(ScenarioError, match=r'^plant\.mesh_stiffness: required with contact = "elastic"'):
        scenario_from_dict(base, {"plant.mesh_frequency": None, "plant.mesh_stiffness": None})


@settings(max_examples=200, deadline=None)
@given(k=st.one_of(st.sampled_from([5e-324, 1e-300, 1e12]), st.floats(5e-324, 1e12)),
       zeta=st.one_of(st.just(0.0), st.floats(0.0, 1e3)), jm=st.floats(1e-9, 1e6), jl=st.floats(1e-9, 1e6),
       n=st.floats(1e-3, 1e4))
def test_any_accepted_mesh_loads_and_shows(k, zeta, jm, jl, n):
    """Over the whole documented ranges: loads or names a field, and a loaded mesh is written with finite numbers."""
    data = {"plant": dict(PLANT, motor_inertia=jm, load_inertia=jl, gear_ratio=n, contact="elastic",
                          mesh_stiffness=k, mesh_damping_ratio=zeta)}
    try:
        sc = scenario_from_dict(data)
    except ScenarioError as exc:
        assert str(exc).startswith("plant.mesh_damping_ratio: "), exc  # c above 1e9
        return
    text = scenario_to_toml(sc)
    m = mesh.mesh_properties(sc.plant)
    assert all(math.isfinite(x) for x in dataclasses.astuple(m)) and 0 < m.restitution <= 1
    assert scenario_from_dict(tomllib.loads(text)) == sc


def test_the_studies_sweep_path_accepts_the_other_form():
    sc = scenario_from_dict(elastic(mesh_stiffness=5000, mesh_damping=1.0))
    p = scenario_from_dict(scenario_to_dict(sc), {"plant.mesh_frequency": 80}).plant
    assert p.mesh_stiffness == mesh.stiffness_damping(80.0, 0.0, MU)[0] and p.mesh_damping == 1.0


@settings(max_examples=60, deadline=None)
@given(f=st.floats(1e-2, 1e4), zeta=st.floats(0.0, 20.0), coulomb=st.floats(0.0, 10.0), extra=st.floats(0.0, 1.0),
       vs=st.floats(0.0, 100.0), static=st.booleans())
def test_elastic_with_friction_round_trips_bit_for_bit(tmp_path_factory, f, zeta, coulomb, extra, vs, static):
    keys = dict(mesh_frequency=f, mesh_damping_ratio=zeta, load_coulomb=coulomb, motor_coulomb=coulomb / 5)
    if static:
        keys["load_static"] = coulomb * (1 + extra)
    if vs > 0 and coulomb > 0:
        keys["stribeck_velocity"] = vs
    sc = scenario_from_dict(elastic(**keys))
    text = _round_trip(sc, tmp_path_factory.mktemp("rt"))
    data = tomllib.loads(text)["plant"]
    assert "mesh_frequency" not in data and data["mesh_stiffness"] == sc.plant.mesh_stiffness
    assert ("load_static" in data) == static and "motor_static" not in data


# ----------------------------------------------------------------------------
# gearplay show: the derived numbers as comments after [plant]
# ----------------------------------------------------------------------------
def test_show_comments_hold_the_derived_numbers(tmp_path):
    sc = scenario_from_dict(elastic(mesh_stiffness=5000, mesh_damping_ratio=0.05, load_coulomb=0.02))
    text = _round_trip(sc, tmp_path)
    m = mesh.mesh_properties(sc.plant)
    plant_part = text.split("[plant]\n", 1)[1].split("\n[controller]", 1)[0]
    comments = [ln for ln in plant_part.splitlines() if ln.startswith("#")]
    assert len(comments) == 6
    assert f"f_n  = {m.frequency_hz:.6g} Hz" in plant_part and "zeta = 0.05 " in plant_part
    assert f"e    = {m.restitution:.6g} " in plant_part and m.restitution == pytest.approx(0.858758, abs=1e-6)
    assert f"1/f_n = {m.period_s:.6g} s" in plant_part
    assert "plant.load_static not set" in text.split("\n\n", 1)[0]


# ----------------------------------------------------------------------------
# friction
# ----------------------------------------------------------------------------
def test_friction_keys_with_any_contact():
    for contact in ("rigid", "paper", "elastic"):
        extra = {"mesh_stiffness": 100.0} if contact == "elastic" else {}
        p = scenario_from_dict(plant(contact=contact, motor_coulomb=0.004, load_coulomb=0.02, load_static=0.03,
                                     stribeck_velocity=0.01, **extra)).plant
        assert (p.motor_coulomb, p.load_coulomb, p.motor_static, p.load_static) == (0.004, 0.02, None, 0.03)
        assert p.motor_breakaway == 0.004 and p.load_breakaway == 0.03 and p.has_friction and not p.is_ideal


# ----------------------------------------------------------------------------
# rejections: one line naming the field
# ----------------------------------------------------------------------------
REJECT = [
    (elastic(mesh_stiffness=-1.0), "plant.mesh_stiffness: must be >= 0 (got -1.0)"),
    (elastic(mesh_stiffness=1e13), "plant.mesh_stiffness: must be <= 1e+12"),
    (elastic(mesh_stiffness=10, mesh_damping=-0.5), "plant.mesh_damping: must be >= 0 (got -0.5)"),
    (elastic(mesh_stiffness=10, mesh_damping=2e9), "plant.mesh_damping: must be <= 1e+09"),
    (elastic(mesh_frequency=0.0), "plant.mesh_frequency: must be > 0"),
    (elastic(mesh_frequency=10, mesh_damping_ratio=-0.1), "plant.mesh_damping_ratio: must be >= 0"),
    (elastic(), 'plant.mesh_stiffness: required with contact = "elastic" (or give plant.mesh_frequency)'),
    (elastic(mesh_damping=1.0), 'plant.mesh_stiffness: required with contact = "elastic"'),
    (elastic(mesh_stiffness=0.0), 'plant.mesh_stiffness: must be > 0 with contact = "elastic", got 0.0'),
    (elastic(mesh_stiffness=0.0, mesh_damping_ratio=0.1), 'plant.mesh_stiffness: must be > 0 with contact = "elastic"'),
    (elastic(mesh_stiffness=10, mesh_frequency=10),
     "plant.mesh_frequency: give plant.mesh_stiffness or plant.mesh_frequency, not both"),
    (elastic(mesh_stiffness=10, mesh_damping=1, mesh_damping_ratio=0.1),
     "plant.mesh_damping_ratio: give plant.mesh_damping or plant.mesh_damping_ratio, not both"),
    (elastic(mesh_frequency=1e6), "plant.mesh_frequency: 1e+06 Hz gives mesh_stiffness = "),  # 4e12 > 1e12
    (elastic(mesh_frequency=1e-300), "plant.mesh_frequency: 1e-300 Hz gives mesh_stiffness = 0 N m/rad (must be > 0)"),
    (elastic(mesh_stiffness=1e12, mesh_damping_ratio=1000.0, motor_inertia=10, load_inertia=100),
     "plant.mesh_damping_ratio: 1000 gives mesh_damping = "),
    (plant(mesh_stiffness=5000), 'plant.mesh_stiffness: only used with contact = "elastic" (contact is "rigid")'),
    (plant(mesh_stiffness=0.0), 'plant.mesh_stiffness: only used with contact = "elastic"'),
    (plant(contact="paper", mesh_damping=1.0), 'plant.mesh_damping: only used with contact = "elastic" (contact is "paper")'),
    (plant(mesh_frequency=100), 'plant.mesh_frequency: only used with contact = "elastic"'),
    (plant(mesh_damping_ratio=0.05), 'plant.mesh_damping_ratio: only used with contact = "elastic"'),
    (plant(load_coulomb=0.02, load_static=0.01), "plant.load_static: breakaway friction 0.01 N m is below load_coulomb = 0.02 N m"),
    (plant(motor_static=0.001, motor_coulomb=0.004), "plant.motor_static: breakaway friction 0.001 N m is below"),
    (plant(motor_coulomb=-0.004), "plant.motor_coulomb: must be >= 0 (got -0.004)"),
    (plant(load_coulomb=math.nan), "plant.load_coulomb: must be finite (got nan)"),
    (plant(motor_static=math.nan), "plant.motor_static: must be finite (got nan)"),
    (plant(load_static=math.inf), "plant.load_static: must be finite (got inf)"),
    (plant(load_coulomb=2e6), "plant.load_coulomb: must be <= 1e+06"),
    (plant(stribeck_velocity=-1.0), "plant.stribeck_velocity: must be >= 0"),
    (plant(stribeck_velocity=math.nan, load_coulomb=0.1), "plant.stribeck_velocity: must be finite"),
    (plant(stribeck_velocity=0.1), "plant.stribeck_velocity: a Stribeck curve needs Coulomb or static friction"),
    (plant(load_coulomb=True), "plant.load_coulomb: must be a number (got True)"),
    (plant(load_static="high"), "plant.load_static: must be a number (got 'high')"),
]


@pytest.mark.parametrize("data, expected", REJECT, ids=[e for _, e in REJECT])
def test_rejections_name_the_field(data, expected):
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(data)
    msg = str(info.value)
    assert msg.startswith(expected), msg
    assert "\n" not in msg


def test_plant_params_messages_name_the_field():
    base = dict(PLANT, contact="elastic", mesh_stiffness=10.0)
    for changes, field in [({"mesh_damping": -1.0}, "mesh_damping"), ({"load_static": -1.0}, "load_static"),
                           ({"motor_coulomb": math.nan}, "motor_coulomb"), ({"stribeck_velocity": -1.0}, "stribeck_velocity")]:
        with pytest.raises(ValueError, match=rf"^plant\.{field}: "):
            PlantParams(**{**base, **changes})
    assert dataclasses.replace(PlantParams(**base), mesh_damping=0.5).mesh_damping == 0.5


@pytest.mark.parametrize("field, value", [("gear_ratio", "1e3"), ("mesh_damping", "rigid"), ("backlash", {"x": 1.0}),
                                          ("motor_inertia", None), ("restitution", True), ("load_static", [0.1]),
                                          ("contact", 3.0)])
def test_plant_params_built_in_code_with_a_wrong_type_name_the_field(field, value):
    """Fuzz campaign, issue 18: dataclasses.replace(plant, gear_ratio="1e3") raised TypeError ('>' not supported
    between str and int) out of __post_init__; it is the one-line ValueError naming the field."""
    base = PlantParams(**PLANT)
    with pytest.raises(ValueError, match=rf"^plant\.{field}: must be a (number|string), got ") as info:
        dataclasses.replace(base, **{field: value})
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("value", ["1", None, {"x": 1.0}, False])
def test_coefficient_bounds_built_in_code_with_a_wrong_type_name_the_field(value):
    from gearplay.model.params import paper_table4_bounds

    with pytest.raises(ValueError, match=r"^controller\.bounds\.da_1: must be a number, got "):
        dataclasses.replace(paper_table4_bounds(), da_1=value)
