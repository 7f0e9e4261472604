"""Packing a :class:`~gearplay.model.config.Scenario` into the flat arrays the engines read.

Below every engine: the sampled and continuous loops and the scipy engine all
start from :func:`packed`. The layout of each array is in
:mod:`gearplay.sim.layout`.
"""

from __future__ import annotations

import numpy as np

from gearplay.model.config import Scenario


def packed(sc: Scenario, spec=None):
    """(P, D, R, RT, RV, C, CS, x0): plant, load torque, reference (+ level times / values), controller, state.

    ``spec``: the controller (default the registry's spec of ``sc.controller.kind``).
    """
    from gearplay.control.packing import pack_controller
    from gearplay.model.disturbance import pack_disturbance
    from gearplay.model.plant import pack_plant
    from gearplay.model.reference import pack

    from gearplay.layout import P_LAG

    P = pack_plant(sc.plant)
    if sc.actuator is not None and sc.actuator.lag is not None:
        P[P_LAG] = sc.actuator.lag  # the actuator is part of the true system (gearplay.sim.chain)
    D = pack_disturbance(sc.disturbance)
    R, RT, RV = pack(sc.reference, sc.simulation.initial_state[2])
    C, CS = pack_controller(sc, spec)
    x0 = np.asarray(sc.simulation.initial_state, dtype=np.float64)
    return P, D, R, RT, RV, C, CS, x0


def check_initial_state(sc: Scenario) -> None:
    """Raise ValueError naming ``simulation.initial_state`` if its gap lies outside +/-beta."""
    x0 = sc.simulation.initial_state
    delta = x0[0] - sc.plant.gear_ratio * x0[2]
    if abs(delta) > sc.plant.backlash * (1 + 1e-12) + 1e-15:
        raise ValueError(
            f"simulation.initial_state: gap theta_m - N theta_l = {delta:g} rad lies outside +/-beta = {sc.plant.backlash:g}"
        )



def breakpoints_of(sc: Scenario) -> np.ndarray:
    """Times in [0, duration] where the reference has a kink or a jump (the continuous engine stops there)."""
    from gearplay.model.reference import breakpoints

    return breakpoints(sc.reference, sc.simulation.duration)
