"""Kind-specific design keys accepted in a scenario's ``[controller.design]`` table.

``DESIGN_KEYS[kind]`` maps each key allowed for that controller kind to its
Python type (``float``, ``int``, ``bool``, ``str`` or ``tuple`` for an array of
numbers), read from the registry (:mod:`gearplay.control.registry`, where each
key also has its default, unit and meaning). :mod:`gearplay.scenario` rejects
any other key and stores the validated values in ``ControllerConfig.options``
as a sorted tuple of ``(key, value)`` pairs; controllers read them with
``ControllerConfig.option``.

Import-light (no numpy/numba): the scenario loader imports it.
"""

from __future__ import annotations

from gearplay.control.registry import design_keys

DESIGN_KEYS: dict[str, dict[str, type]] = design_keys()

__all__ = ["DESIGN_KEYS"]
