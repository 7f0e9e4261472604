"""The model-free pieces: play operator, reversals, flank levels, Savitzky-Golay derivatives, the initial estimates."""

from __future__ import annotations

import numpy as np
import pytest

from gearplay.identify.signals import erode, gap_levels, play, smooth, turning_points


def test_play_operator_is_a_backlash():
    """The play of half width b: the output follows x - b going up, x + b going down, and holds in between."""
    x = np.concatenate([np.linspace(0, 1, 101), np.linspace(1, 0, 101)[1:]])
    y = play(x, 0.1, 0.0)
    np.testing.assert_allclose(y[:101], np.maximum(0.0, x[:101] - 0.1), atol=1e-15)
    down, xd = y[101:], x[101:]
    np.testing.assert_allclose(down[xd >= 0.8], 0.9, atol=1e-15)  # held while x crosses the play 2 b
    np.testing.assert_allclose(down[xd <= 0.8], xd[xd <= 0.8] + 0.1, atol=1e-12)


def test_turning_points_of_a_sine():
    t = np.linspace(0, 3, 30001)
    x = np.sin(2 * np.pi * t)  # extrema at 0.25 + k/2
    idx = turning_points(x, 0.1)
    np.testing.assert_allclose(t[idx], [0.25, 0.75, 1.25, 1.75, 2.25, 2.75], atol=1e-4)
    assert turning_points(np.linspace(0, 1, 100), 0.01).size == 0


def test_gap_levels_find_both_flanks():
    rng = np.random.default_rng(0)
    d = np.concatenate([np.full(4000, 0.1), np.full(4000, -0.1), rng.uniform(-0.1, 0.1, 1000)]) + 0.02
    lo, hi = gap_levels(d, 1e-4)
    assert lo == pytest.approx(-0.08, abs=1e-4) and hi == pytest.approx(0.12, abs=1e-4)


def test_savitzky_golay_derivatives_of_a_cubic_are_exact():
    h = 1e-3
    t = np.arange(500) * h
    y = 2 + 3 * t - t ** 2 + 0.5 * t ** 3
    np.testing.assert_allclose(smooth(y, h, 0.02, 1), 3 - 2 * t + 1.5 * t ** 2, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(smooth(y, h, 0.02, 2), -2 + 3 * t, rtol=1e-7, atol=1e-7)


def test_erode_shortens_runs():
    m = np.zeros(20, dtype=bool)
    m[5:15] = True
    e = erode(m, 2)
    assert np.nonzero(e)[0].tolist() == list(range(7, 13))
