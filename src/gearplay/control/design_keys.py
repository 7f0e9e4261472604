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

hybrid-smc, pid
    the design choices of :mod:`gearplay.control.hybrid_smc` and
    :mod:`gearplay.control.pid` (defaults and units in their
    ``DESIGN_DEFAULTS`` and in docs/hybrid-smc.md). ``design_torque`` [N m]
    is the torque the design plans with when ``controller.torque_limit`` is
    not set (the paper's scenarios have no limit).
"""

from __future__ import annotations

DESIGN_KEYS: dict[str, dict[str, type]] = {
    "paper-smc": {"gap_tolerance": float},
    # hybrid-smc: see gearplay.control.hybrid_smc.DESIGN_DEFAULTS and docs/hybrid-smc.md
    "hybrid-smc": {
        "gap_tolerance": float,
        "bandwidth": float,
        "observer_bandwidth": float,
        "gap_bandwidth": float,
        "landing_speed": float,
        "creep_speed": float,
        "torque_margin": float,
        "preview": float,
        "flank_hysteresis": float,
        "coast_tolerance": float,
        "step_profile": bool,
        "design_torque": float,
    },
    # pid: see gearplay.control.pid.DESIGN_DEFAULTS and docs/hybrid-smc.md ("Baseline")
    "pid": {
        "speed_bandwidth": float,
        "position_factor": float,
        "step_profile": bool,
        "torque_margin": float,
        "design_torque": float,
    },
    "none": {},
}

__all__ = ["DESIGN_KEYS"]
