"""Scenario files: TOML text -> validated :class:`~gearplay.model.config.Scenario` and back.

:func:`load_scenario` reads a built-in name or a path, applies dotted
overrides and validates every key (pydantic schema, ranges in
docs/scenario.md); a bad file raises :class:`ScenarioError`, one line naming
the field. Import-light: no numpy or numba is imported here.

Modules: :mod:`~gearplay.scenario.errors` (the error and its messages),
:mod:`~gearplay.scenario.schema` (the pydantic models),
:mod:`~gearplay.scenario.overrides` (dotted overrides),
:mod:`~gearplay.scenario.plant_keys` (``[plant]`` -> PlantParams, the mesh keys' forms),
:mod:`~gearplay.scenario.load` (loading, built-ins),
:mod:`~gearplay.scenario.dump` (back to data and TOML).
"""

from gearplay.scenario.dump import scenario_to_dict, scenario_to_toml, toml_dumps
from gearplay.scenario.errors import ScenarioError
from gearplay.scenario.load import builtin_path, builtin_scenarios, load_scenario, scenario_from_dict
from gearplay.scenario.overrides import apply_overrides, parse_override, parse_overrides
from gearplay.scenario.schema import UNCERTAIN_FIELDS

__all__ = [
    "ScenarioError", "load_scenario", "builtin_scenarios", "builtin_path", "parse_override", "parse_overrides",
    "apply_overrides", "scenario_from_dict", "scenario_to_dict", "scenario_to_toml", "toml_dumps", "UNCERTAIN_FIELDS",
]
