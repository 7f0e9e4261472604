"""Kind-specific design keys accepted in a scenario's ``[controller.design]`` table.

``DESIGN_KEYS[kind]`` maps each key allowed for that controller kind to its
Python type (``float``, ``int``, ``bool``, ``str`` or ``tuple`` for an array of
numbers). :mod:`gearplay.scenario` rejects any other key and stores the
validated values in ``ControllerConfig.options`` as a sorted tuple of
``(key, value)`` pairs; controllers read them with ``ControllerConfig.option``.

This module must stay import-light (no numpy/numba): the scenario loader
imports it.

paper-smc
    ``gap_tolerance`` [rad]: a gap within this distance of a flank counts as
    "on the flank" for the contact condition (default ``1e-9 max(1, beta)``).
"""

from __future__ import annotations

DESIGN_KEYS: dict[str, dict[str, type]] = {
    "paper-smc": {"gap_tolerance": float},
    "hybrid-smc": {},
    "pid": {},
    "none": {},
}

__all__ = ["DESIGN_KEYS"]
