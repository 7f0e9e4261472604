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
from gearplay.model.contact import uses_mesh
from gearplay.control.registry import CONTROLLERS, spec_of
from gearplay.layout import (
    C_SIZE,
    CS_SIZE,
    K_BETA,
    K_BLD,
    K_BM,
    K_CMESH,
    K_DA1,
    K_DA2,
    K_DAC,
    K_DB,
    K_DBB,
    K_DBC,
    K_DC,
    K_GAPTOL,
    K_H,
    K_JL,
    K_JM,
    K_KIND,
    K_KMESH,
    K_LIMIT,
    K_N,
)


def kind_code(spec) -> int:
    """``C[K_KIND]`` of a spec: its position in the registry, -1 for a spec that is not registered."""
    names = list(CONTROLLERS)
    return names.index(spec.name) if CONTROLLERS.get(spec.name) is spec else -1


class Controller(Protocol):
    """A controller the reference engine can run (plain Python).

    ``mode(t, x)`` returns the active law (0 contact, 1 backlash);
    ``torque(t, x, mode)`` returns T_m [N m] before the actuator limit, or a
    tuple (T_m, sliding variable, x1d) whose extra items are logged (the
    result's ``sliding`` and ``x1d`` columns; a fourth item is ignored: the
    result's x3d is the scenario's reference). Both must be pure functions
    of their arguments: the solver calls them at trial points.
    """

    def mode(self, t: float, x: np.ndarray) -> int: ...

    def torque(self, t: float, x: np.ndarray, mode: int) -> tuple: ...


def pack_nominal(sc: Scenario, C: np.ndarray) -> None:
    """The shared block of the nominal model and the uncertainty bounds (layout ``K_JM`` ... ``K_CMESH``).

    The controller's model (``[controller.nominal]``, else the plant): J_m, J_l, B_m, B_l, the mesh
    stiffness and damping of a contact model with a mesh (0 for rigid teeth); the bounds of
    :func:`gearplay.model.config.resolved_bounds`; ``gap_tolerance`` (the design key, default
    1e-9 max(1, beta)).
    """
    nom = sc.nominal
    b = resolved_bounds(sc)
    C[K_JM] = nom.motor_inertia
    C[K_JL] = nom.load_inertia
    C[K_BM] = nom.motor_damping
    C[K_BLD] = nom.load_damping
    C[K_DAC], C[K_DBC], C[K_DC] = b.da_c, b.db_c, b.d_c
    C[K_DA1], C[K_DA2], C[K_DBB], C[K_DB] = b.da_1, b.da_2, b.db_b, b.d_b
    C[K_GAPTOL] = float(sc.controller.option("gap_tolerance", 1e-9 * max(1.0, nom.backlash)))
    if uses_mesh(nom.contact):
        C[K_KMESH], C[K_CMESH] = nom.mesh_stiffness, nom.mesh_damping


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
        The header every kind reads (``K_KIND``, ``K_LIMIT``, ``K_N``, ``K_BETA``, ``K_H``), the shared
        nominal block if the spec asks for it (:func:`pack_nominal`) and the kind's own block, filled
        by ``spec``'s pack (:mod:`gearplay.layout`).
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
    C = np.zeros(C_SIZE)
    CS = np.zeros(CS_SIZE)
    C[K_KIND] = kind_code(spec)
    C[K_LIMIT] = math.inf if c.torque_limit is None else c.torque_limit
    C[K_N] = nom.gear_ratio
    C[K_BETA] = nom.backlash
    C[K_H] = 1.0 / c.sample_rate if c.sample_rate > 0 else 0.0
    if spec.nominal:
        pack_nominal(sc, C)
    spec.part("pack")(sc, C, CS)
    return C, CS
