"""Scenario files: TOML text -> validated :class:`~gearplay.model.config.Scenario` and back.

:func:`load_scenario` reads a built-in name or a path, applies dotted
overrides and validates every key (pydantic schema); a bad file raises
:class:`ScenarioError`, one line naming the field. Import-light: no numpy or
numba is imported here.
"""

from gearplay.scenario.load import (  # noqa: F401
    UNCERTAIN_FIELDS,
    ScenarioError,
    apply_overrides,
    builtin_path,
    builtin_scenarios,
    load_scenario,
    parse_override,
    parse_overrides,
    scenario_from_dict,
    scenario_to_dict,
    scenario_to_toml,
    toml_dumps,
)

__all__ = [
    "ScenarioError", "load_scenario", "builtin_scenarios", "builtin_path", "parse_override", "parse_overrides",
    "apply_overrides", "scenario_from_dict", "scenario_to_dict", "scenario_to_toml", "toml_dumps", "UNCERTAIN_FIELDS",
]
