"""Scenarios built in code: the loader's checks at the door of every run.

A :class:`~gearplay.model.config.Scenario` from :func:`~gearplay.scenario.load.load_scenario`
has been validated; one built or changed in code (``dataclasses.replace``,
``Scenario(...)``) has not, and a wrong type or an out-of-range value would
otherwise surface deep in an engine as a TypeError, a numba typing error or a
silently wrong run. :func:`checked` gives it the loader's treatment: its raw
data (:func:`~gearplay.scenario.dump.scenario_to_dict` with ``coerce=False``,
values as they are) goes through the same schema and cross-checks, so the
error is the loader's one line naming the dotted field. The ``[uncertainty]``
section is left out (a run does not read it; a study's draws keep their base's
box, which need not fit around the drawn values).

A scenario that passed is marked (a private attribute: ``dataclasses.replace``
makes a new, unmarked object), so a validated scenario is not validated twice.
"""

from __future__ import annotations

from dataclasses import fields, replace

from gearplay.model.config import (
    ActuatorConfig,
    ControllerConfig,
    DisturbanceConfig,
    ReferenceConfig,
    Scenario,
    SensorsConfig,
    SimulationConfig,
    UncertaintyConfig,
)
from gearplay.model.params import CoefficientBounds, PlantParams
from gearplay.scenario.errors import ScenarioError, show

__all__ = ["checked", "mark_checked"]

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
    from pydantic import ValidationError

    from gearplay.scenario.errors import format_error, one_line

    try:
        PlantModel.model_validate(_plant_dict(nom, lambda x: x))
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        err = {**err, "loc": ("controller", "nominal", *err["loc"])}
        from gearplay.scenario.schema import ScenarioModel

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
    from gearplay.scenario.dump import scenario_to_dict
    from gearplay.scenario.load import scenario_from_dict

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
