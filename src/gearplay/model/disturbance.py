"""The load torque T_L(t) on the load side (paper section 5: T_L = 0.00035 sin(2 pi t / 50) N m).

``D`` packs T_L(t) = offset + amplitude sin(W t + phase) [N m], W [rad/s]; a constant load torque
is amplitude 0; ``none`` is all zeros. Layout ``D_*``: :mod:`gearplay.layout`.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.layout import D_AMP, D_OFFSET, D_PHASE, D_SIZE, D_W
from gearplay.model.config import DisturbanceConfig
from gearplay.model.trig import sincos

__all__ = ["pack_disturbance", "load_torque"]


def pack_disturbance(d: DisturbanceConfig) -> np.ndarray:
    """D = (offset [N m], amplitude [N m], W [rad/s], phase [rad])."""
    D = np.zeros(D_SIZE)
    if d.kind == "none":
        return D
    D[D_OFFSET] = d.offset
    if d.kind == "sine":
        D[D_AMP] = d.amplitude
        D[D_W] = 2.0 * math.pi / d.period
        D[D_PHASE] = d.phase
    elif d.kind == "constant":
        D[D_OFFSET] = d.offset + d.amplitude
    return D


@njit
def load_torque(D, t):
    """T_L(t) [N m] and its derivative [N m/s]."""
    s, c = sincos(D[D_W] * t + D[D_PHASE])
    return D[D_OFFSET] + D[D_AMP] * s, D[D_AMP] * D[D_W] * c
