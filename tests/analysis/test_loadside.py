"""The load-side element: its limits (Tustin's backlash, the rigid follower) and an independent integration."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearplay.analysis.describing import backlash_df, saturation_df
from gearplay.analysis.loadside import LoadSide, _saturated, response

SIDE = LoadSide(beta=0.1, inertia=0.01, damping=0.0, coulomb=0.0, restitution=0.0, motor_inertia=0.02,
                motor_damping=0.0, motor_coulomb=0.0)


@pytest.mark.parametrize("A", [0.12, 0.2, 0.5, 1.0])
def test_a_load_held_by_friction_is_tustins_backlash(A):
    """A Coulomb level so large that the load stops at once in the gap: the element is the hysteresis of Tustin."""
    r = response(dataclasses.replace(SIDE, coulomb=1e4), [complex(A)], 3.0)
    assert r.periodic
    assert r.Y[0] / A == pytest.approx(backlash_df(A, SIDE.beta), abs=1e-6)


def _euler_element(r, n=40000, nper=8):
    """An independent fine-step walk of the frictionless plastic element (motor sin theta, beta = r, first order in the step)."""
    th = np.linspace(0, 2 * np.pi * nper, n * nper + 1)
    dth = th[1] - th[0]
    m, mp, mpp = np.sin(th), np.cos(th), -np.sin(th)
    y = np.empty_like(th)
    y[0], v, state = m[0] - r, mp[0], 0  # theta = 0: the motor's peak speed, the load leaving the forward flank
    for i in range(1, th.size):
        if state == 1 and mpp[i] > 0:
            y[i], v = m[i] - r, mp[i]
            continue
        if state == -1 and mpp[i] < 0:
            y[i], v = m[i] + r, mp[i]
            continue
        state = 0
        yi = y[i - 1] + v * dth
        g = m[i] - yi
        if g >= r:
            y[i], v = m[i] - r, mp[i]
            state = 1 if mpp[i] > 0 else 0
        elif g <= -r:
            y[i], v = m[i] + r, mp[i]
            state = -1 if mpp[i] < 0 else 0
        else:
            y[i] = yi
    last = slice(n * (nper - 1), n * nper)
    return 2 * np.mean(y[last] * np.exp(-1j * th[last])) * 1j  # the sin coefficient's complex form


@pytest.mark.parametrize("r", [0.5, 1.5])
def test_frictionless_plastic_element_against_a_fine_step_walk(r):
    A = SIDE.beta / r
    exact = response(SIDE, [complex(A)], 2.0).Y[0] / A
    assert exact == pytest.approx(_euler_element(r), abs=2e-4)


def test_the_load_leaves_at_the_motors_peak_speed():
    """Plastic, no friction: the load rides while pushed and coasts at the motor's peak speed A omega."""
    A, w = 0.3, 5.0
    r = response(SIDE, [complex(A)], w)
    assert abs(r.v0) == pytest.approx(A * w, rel=1e-9)
    assert r.contact and r.periodic


def test_relative_restitution():
    assert SIDE.relative_restitution == 0.0  # plastic: the load rides
    heavy = dataclasses.replace(SIDE, restitution=0.8, motor_inertia=1e9)
    assert heavy.relative_restitution == pytest.approx(0.8, rel=1e-6)
    # (1 + e) J_m / (J_m + J') - 1
    s = dataclasses.replace(SIDE, restitution=0.86)
    assert s.relative_restitution == pytest.approx(1.86 * 0.02 / 0.03 - 1, rel=1e-12)


def test_saturation_of_the_command_is_its_describing_function():
    V = np.array([0.3 + 0.4j, 0.0])
    assert np.allclose(_saturated(V, 1.0), V)
    U = _saturated(V, 0.2)
    assert U[0] == pytest.approx(saturation_df(abs(V[0]), 0.2) * V[0], rel=1e-5)
    # the clipped sinusoid's third harmonic (in phase with the fundamental cubed)
    assert abs(U[1]) > 0

