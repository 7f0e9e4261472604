"""Harmonic balance on loops with known answers."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from gearplay.analysis.balance import curve_intersections, solve_balance
from gearplay.analysis.describing import coulomb_df, dead_zone_df

W = np.logspace(-2, 2, 3000)


def third_order(K):
    return lambda w: K / ((1j * w) * (1j * w + 1) * (1j * w + 2))


def test_relay_on_a_third_order_loop():
    """G = K / (s (s+1) (s+2)) with a relay of level M: omega = sqrt(2), A = 4 M |G(j sqrt 2)| / pi = 2 K M / (3 pi), stable."""
    K, M = 3.0, 0.5
    cr = solve_balance(third_order(K), lambda A: coulomb_df(A, M), W, np.logspace(-4, 2, 2000), 0.0, "x")
    assert len(cr) == 1
    c = cr[0]
    assert c.omega == pytest.approx(math.sqrt(2), rel=1e-9)
    assert c.amplitude == pytest.approx(2 * K * M / (3 * math.pi), rel=1e-9)
    assert c.stable


def test_dead_zone_cycle_is_unstable_and_marks_the_quasi_linear_threshold():
    """G = K / (s (s+1)^2), K = 4 (unstable in linear closed loop): -1/N_dz from -inf to -1 crosses G at omega = 1
    where |G| = K / 2, so N_dz(A) = 2 / K; the cycle is unstable (amplitude larger: more gain: grows)."""
    K, d = 4.0, 0.1
    G = lambda w: K / ((1j * w) * (1j * w + 1) ** 2)  # noqa: E731
    cr = solve_balance(G, lambda A: dead_zone_df(A, d), W, d * (1 + np.logspace(-8, 3, 3000)), d, "x")
    assert len(cr) == 1
    c = cr[0]
    assert c.omega == pytest.approx(1.0, rel=1e-9)
    assert dead_zone_df(c.amplitude, d) == pytest.approx(2 / K, rel=1e-8)
    assert not c.stable
    # the same verdict from the quasi-linear loop: gain N(A +- dA) G, poles of 1 + n G
    sys = ct.tf([K], [1, 2, 1, 0])
    for fac, unstable in ((1.01, True), (0.99, False)):
        n = dead_zone_df(c.amplitude * fac, d)
        poles = ct.feedback(n * sys, 1).poles()
        assert (np.max(poles.real) > 0) == unstable


def test_curve_intersections_of_two_segments():
    g = np.array([0 + 0j, 2 + 2j])
    q = np.array([0 + 2j, 2 + 0j])
    (i, j), = curve_intersections(g, q)
    assert i == pytest.approx(0.5) and j == pytest.approx(0.5)
    assert curve_intersections(g, g + 1) == []
