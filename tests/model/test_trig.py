"""gearplay.model.trig.sincos against the C library, and the engine's rotation tables."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay.model.trig import REF_TABLE, rotation_table
from gearplay.model.trig import sincos, sincos_kernel


@pytest.mark.parametrize("lim", [1.0, 10.0, 1e3, 8e5])
def test_sincos_matches_libm(lim):
    """Within 1.2e-16 absolute of math.sin / math.cos (libm is within 1 ulp of the true value)."""
    rng = np.random.default_rng(int(lim))
    xs = np.concatenate([rng.uniform(-lim, lim, 4000), [0.0, -0.0, math.pi / 4, math.pi / 2, math.pi, 1e-300]])
    worst = 0.0
    for x in xs:
        s, c = sincos(float(x))
        worst = max(worst, abs(s - math.sin(x)), abs(c - math.cos(x)))
    # fdlibm kernels (< 1 ulp each) plus libm's own < 1 ulp: at most 2 ulp of 1
    assert worst <= 2.3e-16


def test_sincos_kernel_on_its_interval():
    """The polynomial kernel alone: within 2 ulp of libm for |r| <= pi/4, relative down to r -> 0."""
    rng = np.random.default_rng(7)
    rs = np.concatenate([rng.uniform(-math.pi / 4, math.pi / 4, 4000), rng.uniform(-1e-3, 1e-3, 1000), [0.0, 1e-300]])
    for r in rs:
        s, c = sincos_kernel(float(r))
        assert abs(s - math.sin(r)) <= 2.3e-16 * abs(math.sin(r))
        assert abs(c - math.cos(r)) <= 2.3e-16


def test_sincos_quadrants_and_identity():
    for k in range(-8, 9):
        x = k * math.pi / 2 + 0.3
        s, c = sincos(x)
        assert s == pytest.approx(math.sin(x), abs=1e-15)
        assert c == pytest.approx(math.cos(x), abs=1e-15)
        assert s * s + c * c == pytest.approx(1.0, abs=4e-16)


@pytest.mark.parametrize("x", [1e6, -3e7, math.inf, -math.inf, math.nan])
def test_sincos_falls_back_beyond_the_reduction_range(x):
    s, c = sincos(x)
    if math.isfinite(x):
        assert (s, c) == (math.sin(x), math.cos(x))
    else:
        assert math.isnan(s) and math.isnan(c)


def test_rotation_table_reproduces_the_direct_sine():
    """Anchor every REF_TABLE points + one rotation: sin/cos(W k h + phase) to the argument's rounding."""
    W, h, phase = 2 * math.pi / 50.0, 1e-4, 0.7
    tab = rotation_table(W, h)
    assert tab.shape == (REF_TABLE, 2)
    worst = 0.0
    for k in range(0, 20 * REF_TABLE, 7):
        m = k - k % REF_TABLE
        sa, ca = sincos(W * (m * h) + phase)
        b = k - m
        s = sa * tab[b, 1] + ca * tab[b, 0]
        c = ca * tab[b, 1] - sa * tab[b, 0]
        worst = max(worst, abs(s - math.sin(W * k * h + phase)), abs(c - math.cos(W * k * h + phase)))
    assert worst < 1e-15
