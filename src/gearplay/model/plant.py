"""The plant's parameters packed for the engines, and its conserved quantities.

State x = (theta_m, omega_m, theta_l, omega_l) [rad, rad/s, rad, rad/s]. The dynamics of each mode
(the gap, the rigid pair, the engaged mesh), its events and resets are the contact model's mode
table (:mod:`gearplay.model.contact`, over the shared pieces of :mod:`gearplay.model.modes` and
:mod:`gearplay.model.friction`); the load torque is :mod:`gearplay.model.disturbance`.

Kinetic energy and the motor-side angular momentum (conserved by an impact)::

    E = 1/2 J_m omega_m^2 + 1/2 J_l omega_l^2,    L = J_m omega_m + (J_l / N^2) N omega_l
"""

from __future__ import annotations

import numpy as np

from gearplay.layout import (
    P_BETA,
    P_BL,
    P_BM,
    P_CMESH,
    P_CONTACT,
    P_E,
    P_FCL,
    P_FCM,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_KMESH,
    P_N,
    P_SIZE,
    P_VSTICK,
    P_VSTR,
)
from gearplay.model.params import PlantParams

__all__ = ["pack_plant", "kinetic_energy", "angular_momentum"]


def pack_plant(p: PlantParams) -> np.ndarray:
    """P (layout ``P_*``): the plant's parameters; ``P_CONTACT`` the contact model's position in the registry."""
    from gearplay.model.contact import CONTACTS

    P = np.zeros(P_SIZE)
    P[P_JM] = p.motor_inertia
    P[P_JL] = p.load_inertia
    P[P_BM] = p.motor_damping
    P[P_BL] = p.load_damping
    P[P_N] = p.gear_ratio
    P[P_BETA] = p.backlash
    P[P_E] = p.restitution
    P[P_CONTACT] = list(CONTACTS).index(p.contact) if p.contact in CONTACTS else -1
    P[P_VSTICK] = p.stick_velocity
    P[P_KMESH] = p.mesh_stiffness
    P[P_CMESH] = p.mesh_damping
    P[P_FCM] = p.motor_coulomb
    P[P_FCL] = p.load_coulomb
    P[P_FSM] = p.motor_breakaway
    P[P_FSL] = p.load_breakaway
    P[P_VSTR] = p.stribeck_velocity
    return P


def kinetic_energy(p: PlantParams, x) -> float:
    """1/2 J_m omega_m^2 + 1/2 J_l omega_l^2 [J]."""
    x = np.asarray(x)
    return 0.5 * p.motor_inertia * x[..., 1] ** 2 + 0.5 * p.load_inertia * x[..., 3] ** 2


def angular_momentum(p: PlantParams, x) -> float:
    """Motor-side momentum J_m omega_m + (J_l/N^2) N omega_l [kg m^2 rad/s]."""
    x = np.asarray(x)
    return p.motor_inertia * x[..., 1] + p.load_inertia / p.gear_ratio * x[..., 3]
