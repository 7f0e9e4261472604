"""Describing functions: closed forms against the numerical Fourier integral and python-control."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from gearplay.analysis.describing import (backlash_df, backlash_output, coulomb_df, dead_zone_df, fourier_df, mesh_df,
                                          saturation_df)

TH = 2 * math.pi * np.arange(8192) / 8192


@pytest.mark.parametrize("A", [0.1000001, 0.105, 0.2, 0.5, 3.0, 100.0])
def test_dead_zone_against_the_fourier_integral(A):
    d = 0.1
    x = A * np.sin(TH)
    y = np.where(np.abs(x) > d, x - d * np.sign(x), 0.0)
    assert dead_zone_df(A, d) == pytest.approx(fourier_df(y, A).real, abs=1e-6)
    assert abs(fourier_df(y, A).imag) < 1e-12  # memoryless and odd: real


def test_dead_zone_limits():
    assert dead_zone_df(0.05, 0.1) == 0.0 and dead_zone_df(0.1, 0.1) == 0.0
    assert dead_zone_df(1e6, 0.1) == pytest.approx(1.0, abs=2e-7)  # 1 - 4 delta / (pi A) for large A
    assert dead_zone_df(1e3, 0.1) == pytest.approx(1 - 4 * 0.1 / (math.pi * 1e3), rel=1e-9)


@pytest.mark.parametrize("A", [0.11, 0.2, 0.5, 1.0, 10.0])
def test_backlash_against_fourier_and_python_control(A):
    b = 0.1
    N = backlash_df(A, b)
    assert N == pytest.approx(fourier_df(backlash_output(A, b, 8192), A), abs=1e-6)
    # python-control's friction_backlash_nonlinearity takes the total play 2 b
    assert N == pytest.approx(ct.describing_function(ct.friction_backlash_nonlinearity(2 * b), A), abs=1e-12)
    assert N.imag < 0  # a phase lag


def test_backlash_in_the_play_is_zero():
    assert backlash_df(0.05, 0.1) == 0 and backlash_df(np.array([0.05, 0.2]), 0.1)[0] == 0


@pytest.mark.parametrize("V", [1e-3, 0.3, 7.0])
def test_coulomb_is_a_relay(V):
    F = 0.02
    assert coulomb_df(V, F) == pytest.approx(fourier_df(F * np.sign(np.sin(TH)), V).real, rel=1e-3)
    assert coulomb_df(V, F) == pytest.approx(ct.describing_function(ct.relay_hysteresis_nonlinearity(F, 0.0), V), rel=1e-9)


@pytest.mark.parametrize("A", [0.05, 0.1, 0.3, 2.0])
def test_saturation_against_python_control(A):
    assert saturation_df(A, 0.1) == pytest.approx(ct.describing_function(ct.saturation_nonlinearity(0.1), A), abs=1e-12)


def test_mesh_damper_has_the_dead_zone_factor():
    """T_e = k dz(x) + c x' 1(|x| > delta): the fundamental is (k + j omega c) N_dz(A)."""
    k, c, d, A, w = 5000.0, 2.3, 0.025, 0.04, 30.0
    x, xd = A * np.sin(TH), A * w * np.cos(TH)
    eng = np.abs(x) > d
    y = np.where(eng, k * (x - d * np.sign(x)) + c * xd, 0.0)
    assert mesh_df(A, w, k, c, d) == pytest.approx(fourier_df(y, A), rel=1e-5)
