"""The shared pieces of the mode tables (gearplay.model.modes, gearplay.model.disturbance) against independent
formulas: the impact map (momentum, Newton restitution, energy balance, sticking), the rigid pair's gear torque
(eq 3 and the motor-side balance, eq 1), the load torque.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay.model.config import DisturbanceConfig
from gearplay.model.disturbance import load_torque, pack_disturbance
from gearplay.model.modes import free_torques, impact, pair_accel, pair_gear_torque
from gearplay.model.params import PlantParams, paper_table2
from gearplay.model.plant import angular_momentum, kinetic_energy, pack_plant

DISTURBANCES = {
    "sine": DisturbanceConfig(kind="sine", amplitude=0.3, period=2.1, phase=0.7, offset=-0.05),
    "constant": DisturbanceConfig(kind="constant", amplitude=0.2, offset=0.1),
    "none": DisturbanceConfig(kind="none"),
}


def _load_torque_params(d: DisturbanceConfig):
    """(T0, A, W, phi) of T_L(t) = T0 + A sin(W t + phi), straight from the config."""
    if d.kind == "none":
        return 0.0, 0.0, 0.0, 0.0
    if d.kind == "constant":
        return d.offset + d.amplitude, 0.0, 0.0, 0.0
    return d.offset, d.amplitude, 2 * math.pi / d.period, d.phase


def test_load_torque_formula():
    d = DISTURBANCES["sine"]
    D = pack_disturbance(d)
    T0, A, W, phi = _load_torque_params(d)
    for t in (0.0, 0.4, 17.0):
        TL, dTL = load_torque(D, t)
        assert TL == pytest.approx(T0 + A * math.sin(W * t + phi), rel=1e-14, abs=1e-16)
        assert dTL == pytest.approx(A * W * math.cos(W * t + phi), rel=1e-14, abs=1e-16)
    TL, dTL = load_torque(pack_disturbance(DISTURBANCES["constant"]), 3.0)
    assert (TL, dTL) == (pytest.approx(0.3), 0.0)
    assert load_torque(pack_disturbance(DISTURBANCES["none"]), 3.0) == (0.0, 0.0)


# ----------------------------------------------------------------------------
# impact map
# ----------------------------------------------------------------------------
def _random_cases(n=300, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = PlantParams(
            motor_inertia=10 ** rng.uniform(-3, 0),
            load_inertia=10 ** rng.uniform(-2, 1),
            motor_damping=0.0,
            load_damping=0.0,
            gear_ratio=10 ** rng.uniform(-0.5, 1.5),
            backlash=10 ** rng.uniform(-3, -0.5),
            restitution=rng.uniform(0, 1) if rng.uniform() < 0.8 else float(rng.choice([0.0, 1.0])),
            stick_velocity=1e-6,
        )
        sigma = int(rng.choice([-1, 1]))
        x = rng.normal(size=4) * np.array([1.0, 3.0, 1.0, 3.0])
        # on the flank, approaching it (sigma v_rel > 0)
        x[2] = (x[0] - sigma * p.backlash) / p.gear_ratio
        vrel = x[1] - p.gear_ratio * x[3]
        if sigma * vrel < 0:
            x[1], x[3] = p.gear_ratio * x[3], x[1] / p.gear_ratio
        yield p, sigma, x


def test_impact_conserves_momentum_and_applies_restitution():
    for p, sigma, x in _random_cases():
        P = pack_plant(p)
        N = p.gear_ratio
        mom0 = angular_momentum(p, x)
        ke0 = kinetic_energy(p, x)
        v0 = x[1] - N * x[3]
        y = x.copy()
        vrel, eloss, bounced = impact(P, y, sigma)
        assert vrel == v0
        scale = abs(p.motor_inertia * x[1]) + abs(p.load_inertia / N * x[3])
        assert abs(angular_momentum(p, y) - mom0) <= 1e-12 * scale
        e = p.restitution if abs(v0) >= p.stick_velocity else 0.0
        v1 = y[1] - N * y[3]
        assert v1 == pytest.approx(-e * v0, rel=1e-12, abs=1e-12 * (abs(x[1]) + N * abs(x[3])))
        assert bounced == (e > 0.0)
        mu = p.reduced_inertia
        assert eloss == pytest.approx(0.5 * mu * (1 - e * e) * v0 * v0, rel=1e-12, abs=1e-300)
        drop = ke0 - kinetic_energy(p, y)
        assert drop == pytest.approx(eloss, rel=1e-9, abs=1e-12 * ke0)
        assert eloss >= 0.0
        # positions: the motor does not jump, the load sits exactly on the flank
        assert y[0] == x[0]
        assert y[2] == (x[0] - sigma * p.backlash) / N


def test_elastic_impact_keeps_energy_and_plastic_impact_joins_speeds():
    p = paper_table2(restitution=1.0)
    x = np.array([0.1, 2.0, 0.0, -0.3])
    y = x.copy()
    _, eloss, bounced = impact(pack_plant(p), y, 1)
    assert bounced and eloss == 0.0
    assert kinetic_energy(p, y) == pytest.approx(kinetic_energy(p, x), rel=1e-13)
    p0 = paper_table2(restitution=0.0)
    y = x.copy()
    _, eloss, bounced = impact(pack_plant(p0), y, 1)
    assert not bounced
    assert y[1] == pytest.approx(p0.gear_ratio * y[3], rel=1e-15)
    # plastic: the loss is everything in the relative motion
    v = x[1] - 4 * x[3]
    assert eloss == pytest.approx(0.5 * p0.reduced_inertia * v * v, rel=1e-13)


def test_stick_rule():
    """Below stick_velocity the impact is plastic whatever the restitution."""
    p = paper_table2(restitution=0.9, stick_velocity=1e-4)
    P = pack_plant(p)
    N = p.gear_ratio
    for vrel, plastic in ((0.99e-4, True), (-0.99e-4, True), (1.01e-4, False), (-1.01e-4, False), (0.0, True)):
        x = np.array([0.5, 0.2 + vrel, (0.5 - np.sign(vrel or 1) * p.backlash) / N, 0.2 / N])
        sigma = 1 if vrel >= 0 else -1
        x[2] = (x[0] - sigma * p.backlash) / N
        y = x.copy()
        v, eloss, bounced = impact(P, y, sigma)
        after = y[1] - N * y[3]
        if plastic:
            assert not bounced
            assert abs(after) <= 1e-15
            assert eloss == pytest.approx(0.5 * p.reduced_inertia * v * v, rel=1e-12, abs=1e-300)
        else:
            assert bounced
            assert after == pytest.approx(-0.9 * v, rel=1e-9)


# ----------------------------------------------------------------------------
# gear torque in contact
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("sigma", [1, -1])
def test_gear_torque_in_contact(sigma):
    """T_g = J_l omega_l' + B_l omega_l + T_L (eq 3) with omega_l' = omega_m' / N, and the motor side
    J_m omega_m' = T_m - T_g / N - B_m omega_m (eq 1)."""
    p = paper_table2()
    P = pack_plant(p)
    D = pack_disturbance(DISTURBANCES["sine"])
    N = p.gear_ratio
    for u, w, t in ((0.21, -0.9, 1.3), (-0.4, 2.0, 7.1), (0.0, 0.0, 0.0)):
        x = np.array([0.4, w, (0.4 - sigma * p.backlash) / N, w / N])
        TL, _ = load_torque(D, t)
        a = pair_accel(P, TL, x, u, 0)
        tg = pair_gear_torque(P, TL, x, u, 0)
        assert tg == pytest.approx(p.load_inertia * a / N + p.load_damping * x[3] + TL, rel=1e-12, abs=1e-15)
        assert p.motor_inertia * a == pytest.approx(u - tg / N - p.motor_damping * w, rel=1e-12, abs=1e-15)


def test_gear_torque_sign_is_free_relative_acceleration():
    """sigma T_g > 0 exactly when the free bodies would push through flank sigma."""
    rng = np.random.default_rng(7)
    p = paper_table2()
    P = pack_plant(p)
    N = p.gear_ratio
    for _ in range(200):
        TL = float(rng.normal() * 0.2)
        u = float(rng.normal() * 0.2)
        w = float(rng.normal())
        x = np.array([0.3, w, (0.3 - p.backlash) / N, w / N])
        tg = pair_gear_torque(P, TL, x, u, 0)
        tm, tl = free_torques(P, TL, x, u)
        rel = tm / p.motor_inertia - N * tl / p.load_inertia
        # T_g (1/(N J_m) + N/J_l) = relative free acceleration
        assert rel == pytest.approx(tg * (1 / (N * p.motor_inertia) + N / p.load_inertia), rel=1e-10, abs=1e-14)
