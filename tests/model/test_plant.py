"""Physics kernels of gearplay.model.plant against independent formulas.

* closed-form mode propagation (axis_step / state_at) vs. the matrix
  exponential of the augmented linear system (state, constant input and a
  sinusoid generator);
* the impact map: momentum, Newton restitution, energy balance, sticking;
* the gear torque in contact vs. eq 3 and the motor-side balance (eq 1).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import mpmath


def expm(M):
    """exp(M) to 30 digits (mpmath), rounded to float: a reference whose own error is far below the 1e-12
    the tests ask for (scipy's expm is accurate to ~1e-12 relative only, and its last digits depend on the CPU)."""
    with mpmath.workdps(30):
        E = mpmath.expm(mpmath.matrix(np.asarray(M, dtype=float).tolist()))
        return np.array([[float(E[i, j]) for j in range(E.cols)] for i in range(E.rows)])

from gearplay.model.config import DisturbanceConfig
from gearplay.model.params import PlantParams, paper_table2
from gearplay.model.plant import angular_momentum, axis_step, contact_gear_torque, free_accelerations, gear_torque, impact, kinetic_energy, load_torque, pack_disturbance, pack_plant, state_at
from gearplay.layout import FREE

TAUS = (1e-6, 1e-4, 1e-2, 0.3, 1.0, 10.0)


def _plants():
    base = paper_table2()
    return {
        "damped": base,
        "undamped": base.replace(motor_damping=0.0, load_damping=0.0),  # the a = 0 limit
        "tiny-damping": base.replace(motor_damping=1e-7, load_damping=3e-9),  # series branch of E1/E2
        "strong-damping": base.replace(motor_damping=0.5, load_damping=2.0),
    }


DISTURBANCES = {
    "sine": DisturbanceConfig(kind="sine", amplitude=0.3, period=2.1, phase=0.7, offset=-0.05),
    "slow-sine": DisturbanceConfig(kind="sine", amplitude=0.00035, period=50.0, phase=0.0),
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


def _augmented_free(p: PlantParams, d, u):
    """z = (theta_m, omega_m, theta_l, omega_l, 1, sin(Wt+phi), cos(Wt+phi)); z' = M z (eq 14)."""
    T0, A, W, _ = _load_torque_params(d)
    M = np.zeros((7, 7))
    M[0, 1] = 1.0
    M[1, 1] = -p.motor_damping / p.motor_inertia
    M[1, 4] = u / p.motor_inertia
    M[2, 3] = 1.0
    M[3, 3] = -p.load_damping / p.load_inertia
    M[3, 4] = -T0 / p.load_inertia
    M[3, 5] = -A / p.load_inertia
    M[5, 6] = W
    M[6, 5] = -W
    return M


def _augmented_contact(p: PlantParams, d, u):
    """z = (theta_m, omega_m, 1, sin, cos); J omega_m' = u - B omega_m - T_L/N (eq 6)."""
    T0, A, W, _ = _load_torque_params(d)
    N = p.gear_ratio
    M = np.zeros((5, 5))
    M[0, 1] = 1.0
    M[1, 1] = -p.B / p.J
    M[1, 2] = (u - T0 / N) / p.J
    M[1, 3] = -A / (N * p.J)
    M[3, 4] = W
    M[4, 3] = -W
    return M


def _close(a, b, rtol=1e-12, scale=None):
    """Component-wise rtol; components far below the vector's (or ``scale``'s) size get atol."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if scale is None:
        scale = np.max(np.abs(b))
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * 1e-2 * scale)


def _acc_scale(M, z, rows):
    """100 x the size of the terms summed into the accelerations.

    Their cancellation, and sin/cos of arguments W t ~ 300 rad (rounded to
    ~1e-13), set the rounding of an acceleration: it is checked to 1e-12
    relative to the terms, not to itself.
    """
    return 100.0 * max(float(np.abs(M[r]) @ np.abs(z)) for r in rows)


@pytest.mark.parametrize("dname", list(DISTURBANCES))
@pytest.mark.parametrize("pname", list(_plants()))
@pytest.mark.parametrize("mode", [FREE, 1, -1])
def test_state_at_matches_matrix_exponential(pname, dname, mode):
    p = _plants()[pname]
    d = DISTURBANCES[dname]
    P = pack_plant(p)
    D = pack_disturbance(d)
    _, _, W, phi = _load_torque_params(d)
    N, beta = p.gear_ratio, p.backlash
    u = 0.037
    for t0 in (0.0, 3.7, 101.3):
        if mode == FREE:
            x0 = np.array([0.31, -1.7, 0.05, 0.42])
            M = _augmented_free(p, d, u)
            z0 = np.array([*x0, 1.0, math.sin(W * t0 + phi), math.cos(W * t0 + phi)])
        else:
            th0, w0 = -0.8, 2.3
            x0 = np.array([th0, w0, (th0 - mode * beta) / N, w0 / N])
            M = _augmented_contact(p, d, u)
            z0 = np.array([th0, w0, 1.0, math.sin(W * t0 + phi), math.cos(W * t0 + phi)])
        for tau in TAUS:
            out = np.empty(4)
            wdm, wdl = state_at(P, D, x0, t0, u, mode, tau, out)
            z = expm(M * tau) @ z0
            dz = M @ z
            if mode == FREE:
                _close(out, z[:4])
                _close([wdm, wdl], [dz[1], dz[3]], scale=_acc_scale(M, z, (1, 3)))
            else:
                _close(out[:2], z[:2])
                # the load follows the motor exactly on flank `mode`
                assert out[2] == (out[0] - mode * beta) / N
                assert out[3] == out[1] / N
                _close([wdm, wdl], [dz[1], dz[1] / N], scale=_acc_scale(M, z, (1,)))


@pytest.mark.parametrize("a", [0.0, 1e-9, 0.999e-3, 1.001e-3, 0.37, 25.0])
@pytest.mark.parametrize("W", [0.0, 0.1256, 3.0])
def test_axis_step_vs_expm(a, W):
    """theta' = w, w' = -a w + c0 + cs sin(W t) + cc cos(W t), across the series switch at a tau = 1e-3."""
    c0, cs, cc = 0.7, -0.4, 0.25
    if W == 0.0:
        cs = 0.0  # sin(0 t) = 0; cos(0 t) = 1 acts as a constant
    th0, w0 = 0.2, -1.1
    for t0 in (0.0, 2.5):
        for tau in (1e-6, 1e-3, 1.0, 1.0 / max(a, 1e-3), 10.0):
            M = np.zeros((5, 5))
            M[0, 1] = 1.0
            M[1, 1] = -a
            M[1, 2] = c0
            M[1, 3] = cs
            M[1, 4] = cc
            M[3, 4] = W
            M[4, 3] = -W
            z0 = np.array([th0, w0, 1.0, math.sin(W * t0), math.cos(W * t0)])
            z = expm(M * tau) @ z0
            th, w, wd = axis_step(th0, w0, a, c0, cs, cc, W, t0, tau)
            _close([th, w], [z[0], z[1]])
            _close([wd], [(M @ z)[1]], scale=_acc_scale(M, z, (1,)))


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
    p = paper_table2()
    d = DISTURBANCES["sine"]
    P = pack_plant(p)
    D = pack_disturbance(d)
    T0, A, W, phi = _load_torque_params(d)
    N = p.gear_ratio
    u = 0.21
    th0, w0, t0 = 0.4, -0.9, 1.3
    x0 = np.array([th0, w0, (th0 - sigma * p.backlash) / N, w0 / N])
    h = 1e-4
    for tau in (0.0, 0.05, 2.0):
        out = np.empty(4)
        wdm, wdl = state_at(P, D, x0, t0, u, sigma, tau, out)
        t = t0 + tau
        TL = T0 + A * math.sin(W * t + phi)
        # eq 3 with the load acceleration taken by central differences of the closed form
        xp, xm = np.empty(4), np.empty(4)
        state_at(P, D, x0, t0, u, sigma, tau + h, xp)
        state_at(P, D, x0, t0, u, sigma, tau - h if tau > 0 else 0.0, xm)
        wdl_fd = (xp[3] - xm[3]) / ((tau + h) - (tau - h if tau > 0 else 0.0))
        tg_eq3 = p.load_inertia * wdl + p.load_damping * out[3] + TL
        tg = gear_torque(P, D, t, out[1], wdm)
        assert tg == pytest.approx(tg_eq3, rel=1e-12, abs=1e-15)
        assert wdl == pytest.approx(wdl_fd, rel=1e-5 if tau > 0 else 1e-2)
        # the motor side (eq 1 with T_i = T_g / N): J_m domega_m/dt = T_m - T_g/N - B_m omega_m
        assert p.motor_inertia * wdm == pytest.approx(u - tg / N - p.motor_damping * out[1], rel=1e-12, abs=1e-15)
        # the rigid-motion helper agrees
        assert contact_gear_torque(P, D, t, out, u) == pytest.approx(tg, rel=1e-12, abs=1e-15)


def test_gear_torque_sign_is_free_relative_acceleration():
    """sigma T_g > 0 exactly when the free bodies would push through flank sigma."""
    rng = np.random.default_rng(7)
    p = paper_table2()
    P = pack_plant(p)
    N = p.gear_ratio
    for _ in range(200):
        D = pack_disturbance(DisturbanceConfig(kind="constant", amplitude=float(rng.normal() * 0.2), offset=0.0))
        u = float(rng.normal() * 0.2)
        w = float(rng.normal())
        x = np.array([0.3, w, (0.3 - p.backlash) / N, w / N])
        tg = contact_gear_torque(P, D, 0.0, x, u)
        am, al = free_accelerations(P, D, 0.0, x, u)
        rel = am - N * al
        # T_g (1/(N J_m) + N/J_l) = relative free acceleration
        assert rel == pytest.approx(tg * (1 / (N * p.motor_inertia) + N / p.load_inertia), rel=1e-10, abs=1e-14)
