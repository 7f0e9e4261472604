"""Controller kind ``none``: zero motor torque (the plant left to itself).

For tests of the plant (free flight, bounces, energy) and as the open-loop
reference in comparisons.
"""

from __future__ import annotations

from gearplay._jit import njit
from gearplay.layout import CM


@njit
def supervise(C, CS, t, y):
    return CM


@njit
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    """0 N m; logs nothing (sliding and x1d read 0)."""
    return 0.0


@njit
def post_sample(C, CS, t, y, u, cmode):
    return None


def pack(sc, C, CS) -> None:
    """No parameters."""


def describe(sc) -> list:
    """Nothing to design."""
    return []
