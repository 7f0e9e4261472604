"""gearplay.sim.continuous: pieces of the compiled DOPRI5 loop against direct evaluation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay.sim.dopri5 import _stage_sines
from gearplay.model.disturbance import load_torque
from gearplay.model.reference import SINE
from gearplay.layout import D_AMP, D_PHASE, D_W, R_AMP, R_CMEMO, R_KIND, R_PHASE, R_SIZE, R_SMEMO, R_TMEMO, R_W


@pytest.mark.parametrize("W", [2 * math.pi / 50, 2 * math.pi / 0.01, 0.0])
def test_stage_sines_equal_direct_evaluation(W):
    """The rotated sines of a stage (reference and load torque) equal sincos at the stage time.

    Both the kernel branch (|W (ts - t)| <= 0.78) and the direct fallback (large W h).
    """
    R = np.zeros(R_SIZE)
    R[R_KIND], R[R_AMP], R[R_W], R[R_PHASE] = SINE, 2.0, W, 0.3
    R[R_TMEMO] = np.nan
    D = np.array([1e-4, 3.5e-4, 0.7 * W, -0.2])
    rng = np.random.default_rng(3)
    for t in rng.uniform(0.0, 100.0, 200):
        for h in (1e-5, 1e-3, 0.02, 0.5):
            sr0, cr0 = math.sin(W * t + 0.3), math.cos(W * t + 0.3)
            sl0, cl0 = math.sin(D[D_W] * t + D[D_PHASE]), math.cos(D[D_W] * t + D[D_PHASE])
            for c in (0.0, 0.2, 0.3, 0.8, 8 / 9, 1.0):
                ts = t + c * h
                TL = _stage_sines(R, D, t, ts, W != 0.0, sr0, cr0, sl0, cl0)
                assert abs(TL - load_torque(D, ts)[0]) <= 1e-18 + 4e-16 * abs(D[D_AMP]) * (1 + abs(D[D_W] * ts))
                if W != 0.0:
                    assert R[R_TMEMO] == ts
                    arg = W * ts + 0.3
                    assert abs(R[R_SMEMO] - math.sin(arg)) <= 4e-16 * (1 + abs(arg))
                    assert abs(R[R_CMEMO] - math.cos(arg)) <= 4e-16 * (1 + abs(arg))
                else:
                    assert np.isnan(R[R_TMEMO])  # a constant "sine" needs no memo


def test_stage_sines_without_load_sine():
    R = np.zeros(R_SIZE)
    R[R_TMEMO] = np.nan
    D = np.array([2e-4, 0.0, 1.0, 0.0])
    assert _stage_sines(R, D, 1.0, 1.5, False, 0.0, 1.0, 0.0, 1.0) == 2e-4
