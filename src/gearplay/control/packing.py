"""Packing a scenario's controller for the engines, and the plain-Python controller protocol.

:func:`pack_controller` fills the shared header of ``C`` (:mod:`gearplay.layout`:
``K_*``) for every kind and hands the kind's block to its spec's ``pack``
(:mod:`gearplay.control.registry`). A plain-Python controller for the scipy
engine follows :class:`Controller`.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from gearplay.model.config import Scenario, resolved_bounds
from gearplay.control.gains import design_gains
from gearplay.control.paper_smc import store_nominal
from gearplay.control.registry import CONTROLLERS, spec_of
from gearplay.layout import (
    C_SIZE,
    CS_SIZE,
    K_BETA,
    K_BL,
    K_BLD,
    K_BM,
    K_DA1,
    K_DA2,
    K_DAC,
    K_DB,
    K_DBB,
    K_DBC,
    K_DC,
    K_GAINS,
    K_GAMMA,
    K_GAPTOL,
    K_JL,
    K_CMESH,
    K_JM,
    K_KMESH,
    K_SENSED,
    K_KIND,
    K_LBM,
    K_LCM,
    K_LIMIT,
    K_N,
    K_RATE,
    K_READING,
    K_SMOOTH,
)

SMOOTH_CODE = {"atan": 0, "sign": 1, "sat": 2, "tanh": 3}


def kind_code(spec) -> int:
    """``C[K_KIND]`` of a spec: its position in the registry, -1 for a user spec."""
    names = list(CONTROLLERS)
    return names.index(spec.name) if CONTROLLERS.get(spec.name) is spec else -1


class Controller(Protocol):
    """A controller the reference engine can run (plain Python).

    ``mode(t, x)`` returns the active law (0 contact, 1 backlash);
    ``torque(t, x, mode)`` returns (T_m [N m] before the actuator limit,
    sliding variable, x1d, x3d). Both must be pure functions of their
    arguments: the solver calls them at trial points.
    """

    def mode(self, t: float, x: np.ndarray) -> int: ...

    def torque(self, t: float, x: np.ndarray, mode: int) -> tuple: ...


def pack_controller(sc: Scenario, spec=None):
    """(C, CS): the packed controller parameters and its initial discrete state.

    Parameters
    ----------
    sc : Scenario
    spec : ControllerSpec, optional
        The controller; default the registry's spec of ``sc.controller.kind``.

    Returns
    -------
    C : ndarray, shape (C_SIZE,)
        The shared header ``K_*`` (limit, rate, nominal plant, bounds, ...) and
        the kind's block, filled by ``spec``'s pack (:mod:`gearplay.layout`).
    CS : ndarray, shape (CS_SIZE,)
        The kind's initial discrete state.

    Raises
    ------
    ValueError
        Naming the field, if the design cannot handle the scenario.
    """
    spec = spec or spec_of(sc.controller.kind)
    c = sc.controller
    nom = sc.nominal
    b = resolved_bounds(sc)
    C = np.zeros(C_SIZE)
    CS = np.zeros(CS_SIZE)
    C[K_KIND] = kind_code(spec)
    C[K_RATE] = c.sample_rate
    C[K_LIMIT] = math.inf if c.torque_limit is None else c.torque_limit
    C[K_SMOOTH] = SMOOTH_CODE[c.smoothing]
    C[K_GAMMA] = c.gamma
    C[K_BL] = c.boundary_layer
    C[K_LCM] = c.lambda_cm
    C[K_LBM] = c.lambda_bm
    C[K_READING] = 1.0 if c.reading == "literal" else 0.0
    C[K_GAINS] = 1.0 if c.gains == "rigorous" else 0.0
    C[K_JM] = nom.motor_inertia
    C[K_JL] = nom.load_inertia
    C[K_BM] = nom.motor_damping
    C[K_BLD] = nom.load_damping
    C[K_N] = nom.gear_ratio
    C[K_BETA] = nom.backlash
    C[K_DAC], C[K_DBC], C[K_DC] = b.da_c, b.db_c, b.d_c
    C[K_DA1], C[K_DA2], C[K_DBB], C[K_DB] = b.da_1, b.da_2, b.db_b, b.d_b
    C[K_GAPTOL] = float(c.option("gap_tolerance", 1e-9 * max(1.0, nom.backlash)))
    if nom.contact == "elastic":
        C[K_KMESH], C[K_CMESH] = nom.mesh_stiffness, nom.mesh_damping
    C[K_SENSED] = 1.0 if sc.senses else 0.0
    store_nominal(C)
    if c.gains == "rigorous":
        g = design_gains(nom, b)
        if g.rho_c >= 1 or g.rho_b >= 1:
            raise ValueError(
                "controller.gains: 'rigorous' needs |Delta b|/b_n < 1 in both modes "
                f"(got {g.rho_c:.3g}, {g.rho_b:.3g})"
            )
    spec.part("pack")(sc, C, CS)
    return C, CS
