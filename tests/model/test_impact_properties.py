"""Property tests (hypothesis) of the impact map :func:`gearplay.model.plant.impact`.

The tooth impact is a collision of two bodies seen from the motor side
(plant module docstring): motor inertia m1 = J_m at speed v1 = omega_m, load
inertia reduced through the gear m2 = J_l / N^2 at the geared speed
v2 = N omega_l. With Newton's restitution e and rigid teeth::

    m1 v1' + m2 v2' = m1 v1 + m2 v2                  (angular momentum, motor side)
    v1' - v2'       = -e (v1 - v2)                   (restitution)
    mu              = m1 m2 / (m1 + m2)              (reduced inertia)
    KE - KE'        = 1/2 mu (1 - e^2) (v1 - v2)^2   (energy lost, >= 0)

so e = 1 keeps the energy and e = 0 leaves both bodies at the common speed
(m1 v1 + m2 v2) / (m1 + m2). Below ``stick_velocity`` the impact is plastic
(e = 0) whatever ``restitution`` says. Kinetic energy and momentum are
those of the physical bodies: KE = 1/2 J_m omega_m^2 + 1/2 J_l omega_l^2 =
1/2 m1 v1^2 + 1/2 m2 v2^2 (:func:`kinetic_energy`, :func:`angular_momentum`).

Every expected value below is computed from these formulas, not from the
kernel. Tolerances are rounding bounds: a few units in the last place
(``EPS``) of the sizes of the terms summed.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from gearplay.model.params import PlantParams
from gearplay.model.modes import impact
from gearplay.model.plant import angular_momentum, kinetic_energy, pack_plant

EPS = np.finfo(float).eps
TINY = 1e-290  # J: energies of speeds ~1e-150 rad/s are subnormal, where relative rounding bounds fail
SETTINGS = settings(max_examples=300, deadline=None)


def _log_uniform(lo_exp: float, hi_exp: float):
    """10**z, z uniform in [lo_exp, hi_exp] (hypothesis also tries the end points)."""
    return st.floats(lo_exp, hi_exp, allow_nan=False).map(lambda z: 10.0**z)


RESTITUTION = st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0, allow_nan=False))
SPEED = st.floats(-50.0, 50.0, allow_nan=False, allow_subnormal=False)  # rad/s


@st.composite
def plants(draw, restitution=RESTITUTION, stick_velocity=st.just(1e-6)):
    """Random physical plants: inertias over 4-5 decades, gear ratios 0.1..100, e in [0, 1]."""
    return PlantParams(
        motor_inertia=draw(_log_uniform(-4, 1)),
        load_inertia=draw(_log_uniform(-3, 2)),
        motor_damping=draw(st.floats(0.0, 1.0)),  # irrelevant to the impact: it must not matter
        load_damping=draw(st.floats(0.0, 1.0)),
        gear_ratio=draw(_log_uniform(-1, 2)),
        backlash=draw(_log_uniform(-4, 0)),
        restitution=draw(restitution),
        contact=draw(st.sampled_from(["rigid", "paper"])),
        stick_velocity=draw(stick_velocity),
    )


@st.composite
def impacts(draw, restitution=RESTITUTION):
    """(plant, state on the flank sigma, sigma): the bodies approach flank sigma (sigma v_rel >= 0)."""
    p = draw(plants(restitution))
    wm = draw(SPEED)
    wl = draw(SPEED) / p.gear_ratio
    vrel = wm - p.gear_ratio * wl
    sigma = draw(st.sampled_from([-1, 1])) if vrel == 0.0 else (1 if vrel > 0 else -1)
    theta_m = draw(st.floats(-10.0, 10.0))
    x = np.array([theta_m, wm, (theta_m - sigma * p.backlash) / p.gear_ratio, wl])
    return p, x, sigma


def _bodies(p: PlantParams, x):
    """(m1, m2, v1, v2): motor-side inertias [kg m^2] and speeds [rad/s] of the two bodies."""
    N = p.gear_ratio
    return p.motor_inertia, p.load_inertia / (N * N), x[1], N * x[3]


def _effective_e(p: PlantParams, vrel: float) -> float:
    """Restitution actually applied: 0 below the sticking speed."""
    return p.restitution if abs(vrel) >= p.stick_velocity else 0.0


def _apply(p: PlantParams, x, sigma):
    y = np.array(x, dtype=float)
    vrel, eloss, bounced = impact(pack_plant(p), y, sigma)
    return y, vrel, eloss, bounced


@SETTINGS
@given(impacts())
def test_momentum_is_conserved(case):
    p, x, sigma = case
    m1, m2, v1, v2 = _bodies(p, x)
    y, vrel, _, _ = _apply(p, x, sigma)
    # the size of every term the kernel sums (the speed change (1+e) mu |v_rel| / m on each body)
    scale = m1 * abs(v1) + m2 * abs(v2) + 2.0 * m1 * m2 / (m1 + m2) * abs(v1 - v2)
    assert abs(angular_momentum(p, y) - angular_momentum(p, x)) <= 8 * EPS * scale
    # the same in the physical (load-side) form J_m omega_m N + J_l omega_l: the gear ratio carries it
    N = p.gear_ratio
    before = p.motor_inertia * x[1] * N + p.load_inertia * x[3]
    after = p.motor_inertia * y[1] * N + p.load_inertia * y[3]
    assert abs(after - before) <= 16 * EPS * N * scale


@SETTINGS
@given(impacts())
def test_relative_speed_is_reversed_times_e(case):
    p, x, sigma = case
    N = p.gear_ratio
    m1, m2, v1, v2 = _bodies(p, x)
    y, vrel, _, bounced = _apply(p, x, sigma)
    assert vrel == v1 - v2  # the reported speed is the one before the impact
    e = _effective_e(p, vrel)
    after = y[1] - N * y[3]
    assert abs(after - (-e * vrel)) <= 8 * EPS * (abs(v1) + abs(v2) + 2 * abs(vrel))
    assert bounced == (e > 0.0)
    # after the impact the bodies no longer approach the flank
    assert sigma * after <= 8 * EPS * (abs(v1) + abs(v2) + 2 * abs(vrel))


@SETTINGS
@given(impacts())
@example((PlantParams(1.0, 1.0, 0.0, 0.0, 1.0, 0.1, restitution=1.0), np.array([0.1, 1.0, 0.0, -1.0]), 1))
def test_energy_never_increases_and_the_loss_is_analytic(case):
    p, x, sigma = case
    m1, m2, v1, v2 = _bodies(p, x)
    mu = m1 * m2 / (m1 + m2)
    ke0 = float(kinetic_energy(p, x))
    y, vrel, eloss, _ = _apply(p, x, sigma)
    e = _effective_e(p, vrel)
    analytic = 0.5 * (1.0 - e * e) * mu * vrel * vrel
    assert eloss >= 0.0
    assert abs(eloss - analytic) <= 8 * EPS * analytic + TINY
    # the kinetic energy of the bodies drops by exactly that (to the rounding of KE itself)
    ke1 = float(kinetic_energy(p, y))
    assert ke1 <= ke0 + 16 * EPS * ke0 + TINY
    assert abs((ke0 - ke1) - eloss) <= 32 * EPS * (ke0 + mu * vrel * vrel) + TINY


@SETTINGS
@given(impacts(restitution=st.just(1.0)))
def test_elastic_impact_keeps_the_energy(case):
    p, x, sigma = case
    y, vrel, eloss, _ = _apply(p, x, sigma)
    assume(abs(vrel) >= p.stick_velocity)
    ke0 = float(kinetic_energy(p, x))
    assert eloss == 0.0
    assert abs(float(kinetic_energy(p, y)) - ke0) <= 32 * EPS * (ke0 + p.reduced_inertia * vrel * vrel) + TINY


@SETTINGS
@given(impacts(restitution=st.just(0.0)))
def test_plastic_impact_joins_the_speeds(case):
    p, x, sigma = case
    N = p.gear_ratio
    m1, m2, v1, v2 = _bodies(p, x)
    y, _, _, bounced = _apply(p, x, sigma)
    assert not bounced
    common = (m1 * v1 + m2 * v2) / (m1 + m2)
    scale = abs(v1) + abs(v2)
    assert abs(y[1] - common) <= 4 * EPS * scale
    assert abs(N * y[3] - common) <= 4 * EPS * scale
    assert abs(y[1] - N * y[3]) <= 8 * EPS * scale
    # a second plastic impact changes nothing: the map is a projection
    z, vrel2, eloss2, _ = _apply(p, y, sigma)
    assert abs(vrel2) <= 8 * EPS * scale
    assert eloss2 <= 0.5 * p.reduced_inertia * (8 * EPS * scale) ** 2 + TINY
    np.testing.assert_allclose(z[[1, 3]], y[[1, 3]], rtol=4 * EPS, atol=4 * EPS * scale)


@SETTINGS
@given(impacts(), st.floats(0.0, 1.0))
def test_below_the_sticking_speed_every_impact_is_plastic(case, frac):
    """|v_rel| < stick_velocity: e is taken as 0, so the speeds are joined, whatever ``restitution``."""
    p, x, sigma = case
    N = p.gear_ratio
    vstick = 1e-3
    p = p.replace(stick_velocity=vstick)
    vrel = sigma * frac * vstick * (1 - 1e-9)  # strictly below the threshold
    x = x.copy()
    x[1] = N * x[3] + vrel
    y, v, eloss, bounced = _apply(p, x, sigma)
    assert abs(v) < vstick
    assert not bounced
    m1, m2, v1, v2 = _bodies(p, x)
    mu = m1 * m2 / (m1 + m2)
    assert abs(eloss - 0.5 * mu * v * v) <= 8 * EPS * 0.5 * mu * v * v + TINY
    assert abs(y[1] - N * y[3]) <= 8 * EPS * (abs(v1) + abs(v2))


@SETTINGS
@given(impacts())
def test_speeds_after_match_the_two_body_collision(case):
    """v1' = v1 - (1+e) m2/(m1+m2) v_rel, v2' = v2 + (1+e) m1/(m1+m2) v_rel (textbook form)."""
    p, x, sigma = case
    m1, m2, v1, v2 = _bodies(p, x)
    y, vrel, _, _ = _apply(p, x, sigma)
    e = _effective_e(p, vrel)
    w1 = v1 - (1 + e) * m2 / (m1 + m2) * vrel
    w2 = v2 + (1 + e) * m1 / (m1 + m2) * vrel
    scale = abs(v1) + abs(v2) + 2 * abs(vrel)
    assert abs(y[1] - w1) <= 8 * EPS * scale
    assert abs(p.gear_ratio * y[3] - w2) <= 8 * EPS * scale


@SETTINGS
@given(impacts())
def test_positions_motor_stays_load_on_the_flank(case):
    """The impact is instantaneous: theta_m does not jump; the load is put exactly on flank sigma."""
    p, x, sigma = case
    y, _, _, _ = _apply(p, x, sigma)
    assert y[0] == x[0]
    assert y[2] == (x[0] - sigma * p.backlash) / p.gear_ratio
    gap = y[0] - p.gear_ratio * y[2]
    assert abs(gap - sigma * p.backlash) <= 4 * EPS * (abs(x[0]) + p.backlash)


@SETTINGS
@given(impacts())
def test_mirror_symmetry_is_exact(case):
    """x -> -x and sigma -> -sigma mirror the result bit for bit (negation is exact in floating point)."""
    p, x, sigma = case
    y, vrel, eloss, bounced = _apply(p, x, sigma)
    ym, vrelm, elossm, bouncedm = _apply(p, -x, -sigma)
    assert np.array_equal(ym, -y)
    assert (vrelm, elossm, bouncedm) == (-vrel, eloss, bounced)


@SETTINGS
@given(impacts(), st.floats(-20.0, 20.0))
def test_common_motion_does_not_change_the_impact(case, c):
    """Adding a common (geared) speed c to both bodies adds c to both after; v_rel and the loss are unchanged.

    (Galilean invariance of the collision: only the relative speed enters, eq. for v1', v2' above.)
    """
    p, x, sigma = case
    N = p.gear_ratio
    y, vrel, eloss, _ = _apply(p, x, sigma)
    xs = x.copy()
    xs[1] += c
    xs[3] += c / N
    vs = xs[1] - N * xs[3]
    # keep the same side of the sticking threshold (the shift rounds v_rel by ~ulp(c))
    assume(abs(abs(vs) - p.stick_velocity) > 1e-9 and abs(abs(vrel) - p.stick_velocity) > 1e-9)
    assume(sigma * vs >= 0.0)
    ys, vrels, elosss, _ = _apply(p, xs, sigma)
    scale = abs(x[1]) + N * abs(x[3]) + abs(c)
    assert abs(vrels - vrel) <= 8 * EPS * scale
    assert abs(ys[1] - c - y[1]) <= 16 * EPS * scale
    assert abs(N * ys[3] - c - N * y[3]) <= 16 * EPS * scale
    mu = p.reduced_inertia
    assert abs(elosss - eloss) <= mu * (abs(vrel) + 8 * EPS * scale) * 8 * EPS * scale * 2 + 8 * EPS * eloss + TINY


@SETTINGS
@given(plants(), st.floats(-50, 50), st.floats(-50, 50))
def test_damping_and_contact_model_do_not_enter_the_impact(p, v1, v2):
    """The impact is instantaneous: viscous friction and the contact-exit rule play no part in it."""
    N = p.gear_ratio
    vrel = v1 - v2
    sigma = 1 if vrel >= 0 else -1
    x = np.array([0.3, v1, (0.3 - sigma * p.backlash) / N, v2 / N])
    y, *rest = _apply(p, x, sigma)
    other = p.replace(motor_damping=0.0, load_damping=0.0, contact="rigid" if p.contact == "paper" else "paper")
    y2, *rest2 = _apply(other, x, sigma)
    assert np.array_equal(y, y2) and rest == rest2
    assert math.isfinite(rest[1])
