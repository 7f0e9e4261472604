"""Scenario files: TOML -> validated :class:`~gearplay.model.config.Scenario`.

A scenario file has the sections ``[plant]``, ``[controller]`` (with the
optional sub-tables ``[controller.nominal]``, ``[controller.bounds]`` and
``[controller.design]``), ``[reference]``, ``[disturbance]``,
``[simulation]`` and ``[uncertainty]`` (with ``[uncertainty.rel]``), plus the
optional top-level strings ``name`` and ``description``. Field names, units and
defaults are those of the dataclasses in :mod:`gearplay.model.config` and
:mod:`gearplay.model.params`; only the six physical ``[plant]`` keys are required.

Special forms
-------------
* ``[plant]`` with ``contact = "elastic"``: the mesh as ``mesh_stiffness`` /
  ``mesh_damping`` or as ``mesh_frequency`` / ``mesh_damping_ratio``
  (converted, :mod:`gearplay.scenario.plant_keys`).
* ``[controller.nominal]`` (the controller's model): any of the six physical
  keys it omits is taken from ``[plant]``; without the table the controller
  uses the plant itself (``ControllerConfig.nominal = None``).
* ``[controller.bounds]``: all seven :class:`~gearplay.model.params.CoefficientBounds`
  fields, or ``bounds = "paper-table4"`` under ``[controller]``; without it the
  bounds follow from ``coeff_rel`` and ``load_torque_max``.
* ``[controller.design]``: kind-specific keys, listed per controller kind in
  :func:`gearplay.control.registry.design_keys`; stored as
  ``ControllerConfig.options`` (sorted ``(key, value)`` pairs).
* ``[uncertainty]``: ``[uncertainty.rel]`` (plant field -> relative half-width
  in [0, 1)), ``box = "paper-table4"`` (a named box), and
  ``[uncertainty.<section>.<field>]`` distributions of any numeric true-system
  field (:mod:`gearplay.scenario.uncertain`; physical ranges from the schema).

Every problem is reported as one :class:`ScenarioError` line naming the dotted
field, e.g. ``plant.motor_inertia: must be > 0 (got -0.02)``.

Overrides use dotted keys (``{"plant.backlash": 0.05}``) and are applied to
the raw TOML data before validation, so they are checked like file content.
"""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import fields, replace
from importlib import resources
from pathlib import Path



from pydantic import ValidationError

from gearplay.model.config import (
    ControllerConfig,
    DisturbanceConfig,
    ReferenceConfig,
    Scenario,
    SimulationConfig,
    SensorsConfig,
    ActuatorConfig,
    UncertaintyConfig,
)
from gearplay.model.params import CoefficientBounds, PlantParams
from gearplay.scenario.errors import ScenarioError, dotted, format_error, one_line, show
from gearplay.scenario.overrides import apply_overrides, expand_bounds_string
from gearplay.scenario.plant_keys import build_plant, drop_replaced_forms
from gearplay.scenario.schema import MAX_CONTROL_SAMPLES, MAX_SAMPLES, MIN_SAMPLE_RATE, UNCERTAIN_SECTIONS, ReferenceModel, ScenarioModel
from gearplay.scenario.uncertain import build_distributions
from gearplay.textio import fmt_num

__all__ = ["load_scenario", "scenario_from_dict", "builtin_scenarios", "builtin_path", "checked", "mark_checked"]


# ----------------------------------------------------------------------------
# validation beyond the schema
# ----------------------------------------------------------------------------
def _typed_design_value(loc: str, value, typ):
    def is_num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if typ is float:
        if not is_num(value):
            raise ScenarioError(f"{loc}: must be a number (got {show(value)})")
        if not math.isfinite(value):
            raise ScenarioError(f"{loc}: must be finite (got {show(value)})")
        return float(value)
    if typ is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ScenarioError(f"{loc}: must be an integer (got {show(value)})")
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{loc}: must be true or false (got {show(value)})")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{loc}: must be a string (got {show(value)})")
        return value
    if typ in (tuple, list):
        if not isinstance(value, (list, tuple)):
            raise ScenarioError(f"{loc}: must be an array (got {show(value)})")
        for i, x in enumerate(value):
            if not is_num(x):
                raise ScenarioError(f"{loc}[{i}]: must be a number (got {show(x)})")
            if not math.isfinite(x):
                raise ScenarioError(f"{loc}[{i}]: must be finite (got {show(x)})")
        return tuple(float(x) for x in value)
    if not isinstance(value, typ):
        raise ScenarioError(f"{loc}: must be of type {getattr(typ, '__name__', typ)} (got {show(value)})")
    return value


def _design_options(kind: str, design: dict) -> tuple:
    if not design:
        return ()
    from gearplay.control.registry import CONTROLLERS

    spec = CONTROLLERS.get(kind)
    allowed = spec.key_types() if spec else {}
    out = []
    for key, value in design.items():
        loc = dotted(("controller", "design", key))
        if key not in allowed:
            names = ", ".join(sorted(allowed)) or "none"
            raise ScenarioError(f"{loc}: unknown design key for controller kind {kind!r} (allowed: {names})")
        typed = _typed_design_value(loc, value, allowed[key])
        try:
            spec.check_design(key, typed)  # the key's physical range (the registry)
        except ValueError as exc:
            raise ScenarioError(str(exc)) from None
        out.append((key, typed))
    return tuple(sorted(out))


def _switch_kind(data: dict, overrides: dict | None) -> dict:
    """``data`` for an override that changes ``controller.kind``: the file's top-level ``[controller]`` keys
    and ``[controller.design]`` keys the new kind does not read are left out (they were written for the
    file's kind), as ``gearplay compare`` does; keys set by the overrides themselves are still checked."""
    new = (overrides or {}).get("controller.kind")
    ctrl = data.get("controller") if isinstance(data, dict) else None
    if not isinstance(new, str) or not isinstance(ctrl, dict) or ctrl.get("kind", "paper-smc") == new:
        return data
    from gearplay.control.registry import CONTROLLERS, load_plugins
    from gearplay.control.spec import CONTROLLER_KEYS

    load_plugins()
    spec = CONTROLLERS.get(new)
    if spec is None:  # the unknown kind is named by the schema
        return data
    ctrl = {k: v for k, v in ctrl.items() if not (k in CONTROLLER_KEYS and k not in spec.uses)}
    if isinstance(ctrl.get("design"), dict):
        allowed = spec.key_types()
        ctrl["design"] = {k: v for k, v in ctrl["design"].items() if k in allowed}
    return {**data, "controller": ctrl}


def _nonfinite(v) -> bool:
    """True where ``v`` (a number, a sequence, or a model/dataclass of them) holds a NaN or an infinity."""
    if isinstance(v, float):
        return not math.isfinite(v)
    if isinstance(v, (tuple, list)):
        return any(_nonfinite(e) for e in v)
    fields = getattr(type(v), "model_fields", None) or getattr(v, "__dataclass_fields__", None)
    return bool(fields) and any(_nonfinite(getattr(v, f, None)) for f in fields)


def _check_used_keys(c, strict: bool = True) -> None:
    """A top-level [controller] key the kind does not read (``ControllerSpec.uses``) must keep its default:
    ``gamma`` is paper-smc's, ``bounds`` means nothing to ``none``.

    ``strict=False`` (a scenario built in code, e.g. a loaded one with its kind replaced): a key left
    over from another kind is ignored (the run leaves it out), unless its value is not finite."""
    from gearplay.control.registry import spec_of
    from gearplay.control.spec import CONTROLLER_KEYS

    spec = spec_of(c.kind)
    default = type(c)()
    fields_set = getattr(c, "model_fields_set", CONTROLLER_KEYS)  # a code-built ControllerConfig: every field
    for key in CONTROLLER_KEYS:
        v, d = getattr(c, key), getattr(default, key)
        if key in fields_set and key not in spec.uses and not (v == d or (v is None and d is None)):
            if not strict and not _nonfinite(v):
                continue
            readers = [k for k, s in _kinds_reading(key)]
            who = f" (read by {', '.join(readers)})" if readers else ""
            raise ScenarioError(f"controller.{key}: not used by controller kind {c.kind!r}{who}; leave it out")


def _kinds_reading(key: str):
    from gearplay.control.registry import CONTROLLERS

    return [(name, s) for name, s in CONTROLLERS.items() if key in s.uses]


def _check_levels(ref: ReferenceModel) -> None:
    t, v = ref.times, ref.values
    kind = ref.kind
    if not t:
        raise ScenarioError(f"reference.times: a {kind!r} reference needs at least one time (got [])")
    if t[0] != 0:
        raise ScenarioError(f"reference.times: must start at 0 (got {fmt_num(t[0])})")
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            raise ScenarioError(
                f"reference.times: must be strictly increasing (times[{i}] = {fmt_num(t[i])} "
                f"after times[{i - 1}] = {fmt_num(t[i - 1])})"
            )
    if len(v) != len(t):
        raise ScenarioError(f"reference.values: must have one value per time ({len(v)} values for {len(t)} times)")
    if kind == "point-to-point":
        if not ref.transition > 0:
            raise ScenarioError(f"reference.transition: must be > 0 for a point-to-point reference (got {fmt_num(ref.transition)})")
        gaps = [t[i] - t[i - 1] for i in range(1, len(t))]
        if gaps and ref.transition > min(gaps):
            raise ScenarioError(
                f"reference.transition: must not exceed the shortest interval between times "
                f"({fmt_num(min(gaps))} s; got {fmt_num(ref.transition)})"
            )


def _check_count(field: str, rate_name: str, duration: float, rate: float, limit: int) -> None:
    """The number of samples ``duration x rate`` must not exceed ``limit`` (else a run would hang or run out of memory)."""
    n = float(duration) * float(rate)
    if n > limit:
        raise ScenarioError(
            f"{field}: duration x {rate_name} = {fmt_num(n, 3)} samples exceeds the limit of {fmt_num(float(limit), 3)}"
        )


def _build(m: ScenarioModel, default_name: str) -> Scenario:
    plant = build_plant(m.plant)  # the mesh keys' forms converted (gearplay.scenario.plant_keys)

    c = m.controller
    _check_used_keys(c)
    nominal = None
    if c.nominal is not None:
        given = {k: v for k, v in c.nominal.model_dump().items() if v is not None}
        nominal = plant.replace(**given)
    bounds = CoefficientBounds(**c.bounds.model_dump()) if c.bounds is not None else None
    options = _design_options(c.kind, c.design)
    controller = ControllerConfig(
        **c.model_dump(exclude={"nominal", "bounds", "design"}), nominal=nominal, bounds=bounds, options=options
    )

    if 0 < c.sample_rate < MIN_SAMPLE_RATE:
        raise ScenarioError(
            f"controller.sample_rate: must be 0 (continuous-time control) or >= {fmt_num(MIN_SAMPLE_RATE)} Hz "
            f"(got {show(c.sample_rate)})"
        )

    r = m.reference  # the schema bounds period (> 0) for every kind
    if r.kind != "sine":
        _check_levels(r)
    reference = ReferenceConfig(**r.model_dump(exclude={"times", "values"}), times=tuple(r.times), values=tuple(r.values))

    d = m.disturbance
    disturbance = DisturbanceConfig(**d.model_dump())

    s = m.simulation
    if len(s.initial_state) != 4:
        raise ScenarioError(
            f"simulation.initial_state: must have 4 entries (theta_m, omega_m, theta_l, omega_l), got {len(s.initial_state)}"
        )
    _check_count("simulation.output_rate", "output_rate", s.duration, s.output_rate, MAX_SAMPLES)
    _check_count("controller.sample_rate", "sample_rate", s.duration, controller.sample_rate, MAX_CONTROL_SAMPLES)
    gap = s.initial_state[0] - plant.gear_ratio * s.initial_state[2]
    if abs(gap) > plant.backlash * (1 + 1e-12) + 1e-15:
        raise ScenarioError(
            f"simulation.initial_state: gap theta_m - N theta_l = {fmt_num(gap)} rad lies outside "
            f"+/-backlash = +/-{fmt_num(plant.backlash)} rad"
        )
    simulation = SimulationConfig(**s.model_dump(exclude={"initial_state"}), initial_state=tuple(s.initial_state))

    sensors = actuator = None
    if m.sensors is not None:
        if not controller.sample_rate > 0:
            raise ScenarioError("sensors: measured (encoder) feedback needs sampled control, controller.sample_rate > 0")
        sensors = SensorsConfig(**m.sensors.model_dump())
    if m.actuator is not None:
        if not controller.sample_rate > 0 and (m.actuator.lag is not None or m.actuator.rate_limit is not None):
            raise ScenarioError("actuator: the current-loop lag and rate limit need sampled control, "
                                "controller.sample_rate > 0")
        actuator = ActuatorConfig(**m.actuator.model_dump())
    sc = Scenario(
        name=m.name if m.name is not None else default_name,
        sensors=sensors,
        actuator=actuator,
        plant=plant,
        controller=controller,
        reference=reference,
        disturbance=disturbance,
        simulation=simulation,
        description=m.description,
    )
    u = m.uncertainty  # the distributions vary around the built sections' values
    rel, dists = build_distributions(u, {sec: getattr(sc, sec) for sec in UNCERTAIN_SECTIONS})
    return sc.replace(uncertainty=UncertaintyConfig(rel=rel, draws=u.draws, dists=dists))


def scenario_from_dict(data: dict, overrides: dict | None = None, *, name: str = "scenario") -> Scenario:
    """Validate raw scenario data (as parsed from TOML) into a :class:`Scenario`.

    ``name`` is used when the data has no top-level ``name``.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"<root>: must be a table (got {show(data)})")
    raw = apply_overrides(_switch_kind(drop_replaced_forms(data, overrides), overrides), overrides)
    ctrl = raw.get("controller")
    if isinstance(ctrl, dict):
        expand_bounds_string(ctrl)
    try:
        model = ScenarioModel.model_validate(raw)
    except ValidationError as exc:
        # name the most telling problem first: a wrong key or value before a missing one
        errs = sorted(exc.errors(include_url=False), key=lambda e: e.get("type") == "missing")
        more = f" (and {len(errs) - 1} more problem{'s' if len(errs) > 2 else ''})" if len(errs) > 1 else ""
        raise ScenarioError(one_line(format_error(errs[0], ScenarioModel) + more)) from None
    try:
        return mark_checked(_build(model, name))
    except ScenarioError:
        raise
    except ValueError as exc:  # dataclass validation (should be caught by the schema)
        raise ScenarioError(one_line(str(exc))) from None


# ----------------------------------------------------------------------------
# scenarios built in code: the loader's checks at the door of every run
# ----------------------------------------------------------------------------
# A Scenario from load_scenario has been validated; one built or changed in code (dataclasses.replace,
# Scenario(...)) has not, and a wrong type or an out-of-range value would otherwise surface deep in an
# engine as a TypeError, a numba typing error or a silently wrong run. checked() gives it the loader's
# treatment: its raw data (scenario_to_dict with coerce=False, values as they are) goes through the same
# schema and cross-checks, so the error is the loader's one line naming the dotted field. The
# [uncertainty] section is left out (a run does not read it; a study's draws keep their base's box, which
# need not fit around the drawn values). A scenario that passed is marked (a private attribute:
# dataclasses.replace makes a new, unmarked object), so a validated scenario is not validated twice.
_MARK = "_gearplay_checked"

#: section -> (its class, may it be None)
_SECTIONS = {
    "plant": (PlantParams, False),
    "controller": (ControllerConfig, False),
    "reference": (ReferenceConfig, False),
    "disturbance": (DisturbanceConfig, False),
    "simulation": (SimulationConfig, False),
    "uncertainty": (UncertaintyConfig, False),
    "sensors": (SensorsConfig, True),
    "actuator": (ActuatorConfig, True),
}


def mark_checked(sc: Scenario) -> Scenario:
    """Mark ``sc`` as validated (the loader's output); returns it."""
    object.__setattr__(sc, _MARK, True)
    return sc


def _check_types(sc) -> None:
    if not isinstance(sc, Scenario):
        raise ScenarioError(f"scenario: must be a gearplay Scenario (got {show(sc)})")
    if not isinstance(sc.name, str):
        raise ScenarioError(f"name: must be a string (got {show(sc.name)})")
    for sec, (cls, optional) in _SECTIONS.items():
        v = getattr(sc, sec)
        if v is None and optional:
            continue
        if not isinstance(v, cls):
            raise ScenarioError(f"{sec}: must be a {cls.__name__}{' or None' if optional else ''} (got {show(v)})")
    c = sc.controller
    if c.nominal is not None and not isinstance(c.nominal, PlantParams):
        raise ScenarioError(f"controller.nominal: must be a PlantParams or None (got {show(c.nominal)})")
    if c.bounds is not None and not isinstance(c.bounds, CoefficientBounds):
        raise ScenarioError(f"controller.bounds: must be a CoefficientBounds or None (got {show(c.bounds)})")
    try:
        opts = dict(c.options)
    except (TypeError, ValueError):
        raise ScenarioError(f"controller.options: must be (key, value) pairs (got {show(c.options)})") from None
    for key in opts:
        if not isinstance(key, str):
            raise ScenarioError(f"controller.design: keys must be strings (got {show(key)})")
    for sec in ("reference", "simulation"):
        obj = getattr(sc, sec)
        for f in fields(obj):
            v = getattr(obj, f.name)
            if f.name in ("times", "values", "initial_state") and not isinstance(v, (tuple, list)):
                raise ScenarioError(f"{sec}.{f.name}: must be an array of numbers (got {show(v)})")


def _check_nominal(nom: PlantParams) -> None:
    """The controller's model: every [plant] key in its range (it may differ from the plant beyond the six
    physical keys a file can give, e.g. the friction a study keeps nominal while it draws the plant's)."""
    from gearplay.scenario.dump import _plant_dict
    from gearplay.scenario.schema import PlantModel

    try:
        PlantModel.model_validate(_plant_dict(nom, lambda x: x))
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        err = {**err, "loc": ("controller", "nominal", *err["loc"])}
        raise ScenarioError(one_line(format_error(err, ScenarioModel))) from None


def checked(sc: Scenario) -> Scenario:
    """``sc`` validated like a loaded file; raises :class:`ScenarioError` (one line naming the field).

    Returns the scenario to run: ``sc`` itself when it is marked (loaded, or checked before);
    else the schema's normalised copy (floats for ints, tuples for lists) with ``sc``'s own
    controller model, marked.
    """
    if getattr(sc, _MARK, False):
        return sc
    _check_types(sc)
    try:
        _check_used_keys(sc.controller, strict=False)  # the dump below leaves out what the kind does not read
    except ScenarioError:
        raise
    except (ValueError, TypeError, AttributeError):
        pass  # an unknown kind or a malformed controller: the schema below names it
    from gearplay.scenario.dump import scenario_to_dict

    try:
        raw = scenario_to_dict(sc, coerce=False)
    except ScenarioError:
        raise
    except (TypeError, ValueError, AttributeError) as exc:
        raise ScenarioError(f"scenario: cannot be read as scenario data ({' '.join(str(exc).split())})") from None
    # the [uncertainty] box is a study's business, not the run's: a drawn scenario keeps its base's box, which
    # need not fit around the drawn values (studies check the box on the base scenario)
    raw.pop("uncertainty", None)
    out = scenario_from_dict(raw, name=sc.name).replace(uncertainty=sc.uncertainty)
    nom = sc.controller.nominal
    if nom is not None:
        _check_nominal(nom)
        out = out.replace(controller=replace(out.controller, nominal=nom))
    mark_checked(out)
    mark_checked(sc)
    return out


# ----------------------------------------------------------------------------
# files and built-ins
# ----------------------------------------------------------------------------
def _builtin_dir():
    return resources.files("gearplay").joinpath("scenarios")


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``gearplay/scenarios/`` (sorted)."""
    return sorted(p.name[:-5] for p in _builtin_dir().iterdir() if p.name.endswith(".toml"))


def builtin_path(name: str):
    """The resource path of a built-in scenario (a Traversable)."""
    if name not in builtin_scenarios():
        raise ScenarioError(f"{name}: no such built-in scenario (built-ins: {', '.join(builtin_scenarios())})")
    return _builtin_dir().joinpath(name + ".toml")


def _parse_toml(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(one_line(f"{where}: invalid TOML: {exc}")) from None


def load_scenario(name_or_path, overrides: dict | None = None) -> Scenario:
    """Load a built-in scenario (by name) or a TOML file (by path).

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A name from :func:`builtin_scenarios` (e.g. ``"paper-test1"``) or the
        path of a TOML file.
    overrides : dict, optional
        Dotted keys -> values, applied before validation, e.g.
        ``{"plant.backlash": 0.05, "simulation.duration": 20}``.

    Returns
    -------
    Scenario
        Frozen and validated: every key known, every number inside its
        physical range (docs/scenario.md), units SI.

    Raises
    ------
    ScenarioError
        One line naming the offending dotted field (or the file).
    """
    if isinstance(name_or_path, str) and name_or_path in builtin_scenarios():
        text = builtin_path(name_or_path).read_text(encoding="utf-8")
        return scenario_from_dict(_parse_toml(text, name_or_path), overrides, name=name_or_path)
    path = Path(os.fspath(name_or_path))
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(
            f"{path}: no such file or built-in scenario (built-ins: {', '.join(builtin_scenarios())})"
        ) from None
    except IsADirectoryError:
        raise ScenarioError(f"{path}: is a directory, not a scenario file") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return scenario_from_dict(_parse_toml(text, str(path)), overrides, name=path.stem)
