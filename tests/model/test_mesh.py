"""The mesh conversions of :mod:`gearplay.model.mesh` against their definitions and a direct integration.

Round trips (k, c) <-> (f_n, zeta) and zeta <-> e, the limits of the effective
restitution e = exp(-2 zeta g(zeta)) (zeta -> 0, zeta = 1, large zeta, the
unclamped Kelvin-Voigt value), and e against one impact of two free bodies
integrated by scipy's solve_ivp with the force-clamped spring-damper.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from gearplay.model import mesh
from gearplay.model.params import PlantParams, paper_table2

EPS = 2.0**-52


def _log_uniform(lo_exp: float, hi_exp: float):
    return st.floats(lo_exp, hi_exp).map(lambda x: 10.0**x)


INERTIA = _log_uniform(-4, 2)
RATIO = _log_uniform(-1, 2)
STIFF = _log_uniform(0, 10)
ZETA = _log_uniform(-6, 3)


# ----------------------------------------------------------------------------
# definitions and round trips
# ----------------------------------------------------------------------------
@given(INERTIA, INERTIA, RATIO)
def test_reduced_inertia_is_n2_times_the_motor_side_one(jm, jl, n):
    p = PlantParams(jm, jl, 0.0, 0.0, n, 0.1)
    mu = mesh.reduced_load_inertia(jm, jl, n)
    assert mu == pytest.approx(p.reduced_inertia * n * n, rel=8 * EPS)
    assert mu < min(jl, jm * n * n) * (1 + 4 * EPS)  # a reduced mass is below both


@given(STIFF, ZETA, INERTIA)
@example(1.0, 0.0, 1.0)
def test_stiffness_damping_round_trip(k, zeta, mu):
    c = 2 * zeta * math.sqrt(k * mu)
    f = mesh.natural_frequency(k, mu)
    z = mesh.damping_ratio(k, c, mu)
    assert f == pytest.approx(math.sqrt(k / mu) / (2 * math.pi), rel=4 * EPS)
    assert z == pytest.approx(zeta, rel=8 * EPS)
    k2, c2 = mesh.stiffness_damping(f, z, mu)
    assert k2 == pytest.approx(k, rel=16 * EPS) and c2 == pytest.approx(c, rel=16 * EPS, abs=0.0)


@given(_log_uniform(-2, 5), ZETA, INERTIA)
def test_frequency_ratio_round_trip(f, zeta, mu):
    k, c = mesh.stiffness_damping(f, zeta, mu)
    assert mesh.natural_frequency(k, mu) == pytest.approx(f, rel=16 * EPS)
    assert mesh.damping_ratio(k, c, mu) == pytest.approx(zeta, rel=16 * EPS)


@settings(max_examples=300)
@given(ZETA)
@example(1.0)
@example(1.0 - 1e-5)
@example(1.0 + 1e-5)
@example(1e-6)
def test_restitution_round_trip_from_zeta(zeta):
    e = mesh.restitution_of_damping_ratio(zeta)
    assert 0 < e < 1
    # the condition of zeta(e): d zeta / zeta = d(ln e) / ln e, and ln e is known to ~EPS / e absolute
    tol = 8 * EPS / (e * abs(math.log(e))) + 8 * EPS
    assert mesh.damping_ratio_for_restitution(e) == pytest.approx(zeta, rel=tol)


@settings(max_examples=300)
@given(st.floats(1e-12, 1.0))
@example(1.0)
@example(math.exp(-2.0))
def test_restitution_round_trip_from_e(e):
    zeta = mesh.damping_ratio_for_restitution(e)
    assert zeta >= 0
    assert mesh.restitution_of_damping_ratio(zeta) == pytest.approx(e, rel=64 * EPS)


@given(ZETA, st.floats(1.0001, 10.0))
def test_restitution_falls_with_damping(zeta, factor):
    assert mesh.restitution_of_damping_ratio(zeta * factor) < mesh.restitution_of_damping_ratio(zeta)


def test_restitution_is_continuous_through_critical_damping():
    zs = np.unique(np.concatenate([1 + np.linspace(-3e-5, 3e-5, 601), [1 - 1e-5, 1 + 1e-5]]))  # both branch switches
    es = np.array([mesh.restitution_of_damping_ratio(float(z)) for z in zs])
    assert np.all(np.diff(es) < 0)
    # slope de/dzeta at zeta = 1: e = exp(-2 zeta g), g(1) = 1, g'(1) = -1/3 -> de/dz = -e (2 - 2/3)
    slope = np.diff(es) / np.diff(zs)
    assert np.allclose(slope, -math.exp(-2) * 4 / 3, rtol=1e-4)


# ----------------------------------------------------------------------------
# limits
# ----------------------------------------------------------------------------
def test_restitution_limits():
    assert mesh.restitution_of_damping_ratio(0.0) == 1.0
    assert mesh.restitution_of_damping_ratio(1.0) == pytest.approx(math.exp(-2.0), rel=4 * EPS)
    for z in (1e2, 1e4, 1e6):  # e ~ (1 - ln(2 zeta) / zeta^2) / (4 zeta^2) (arccosh zeta ~ ln 2 zeta)
        x = mesh.restitution_of_damping_ratio(z) * 4 * z * z
        assert x < 1 and x == pytest.approx(1 - math.log(2 * z) / z**2, abs=1 / z**2)
    assert mesh.restitution_of_damping_ratio(math.inf) == 0.0
    assert mesh.damping_ratio_for_restitution(1.0) == 0.0


@pytest.mark.parametrize("zeta", [1e-1, 1e-2, 1e-3, 1e-4, 1e-6])
def test_small_damping_approaches_the_unclamped_model(zeta):
    e = mesh.restitution_of_damping_ratio(zeta)
    e_kv = mesh.unclamped_restitution(zeta)
    assert e_kv == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=4 * EPS)
    assert e > e_kv  # the clamped mesh lets go early: it dissipates less
    # ln e / ln e_KV = 2 arccos(zeta) / pi = 1 - 2 zeta / pi + O(zeta^3); ln of e ~ 1 is good to EPS / zeta
    assert math.log(e) / math.log(e_kv) == pytest.approx(1 - 2 * zeta / math.pi, abs=zeta**3 + 4 * EPS / zeta)
    assert (1 - e) / (math.pi * zeta) == pytest.approx(1.0, abs=3 * zeta)


@given(st.floats(1e-6, 0.999))
def test_clamped_restitution_exceeds_the_unclamped_one(zeta):
    assert mesh.restitution_of_damping_ratio(zeta) > mesh.unclamped_restitution(zeta)


def test_unclamped_model_does_not_separate_when_overdamped():
    assert mesh.unclamped_restitution(1.0) == 0.0 and mesh.unclamped_restitution(3.0) == 0.0
    assert mesh.restitution_of_damping_ratio(3.0) > 0.0


def test_contact_duration_limits():
    k, mu = 5000.0, 0.01
    half_period = math.pi / math.sqrt(k / mu)
    assert mesh.contact_duration(k, 0.0, mu) == pytest.approx(half_period, rel=4 * EPS)
    c = 2 * 1.0 * math.sqrt(k * mu)  # critical: t* = 2 / omega_n
    assert mesh.contact_duration(k, c, mu) == pytest.approx(2 / math.sqrt(k / mu), rel=8 * EPS)


# ----------------------------------------------------------------------------
# against a direct integration of one impact
# ----------------------------------------------------------------------------
def _one_impact(jm, jl, n, beta, k, c, v, u):
    """Two free bodies meeting at load-side relative speed v (load at speed u): the separation speed.

    Motor theta_m, load theta_l; d = theta_m / N - theta_l - beta / N (flank +1);
    T = max(0, k d + c d') while d > 0, else 0 on the load, -T / N on the motor.
    Phase 1 ends at the force zero (terminal event), phase 2 (free flight, the
    same clamped right-hand side) when d is back at 0; returns (-d'/v at d = 0,
    duration of phase 1). Use beta = 0 (the flank at the origin): the contact
    lasts ~1/omega_n, and positions ~beta would drown its deflections ~v/omega_n
    in rounding.
    """

    def defl(y):
        return y[0] / n - y[2] - beta / n, y[1] / n - y[3]

    def rhs(t, y):
        d, dd = defl(y)
        torque = max(0.0, k * d + c * dd) if d > 0 else 0.0
        return [y[1], -torque / n / jm, y[3], torque / jl]

    def force_zero(t, y):
        d, dd = defl(y)
        return k * d + c * dd

    force_zero.terminal, force_zero.direction = True, -1

    def back_at_zero(t, y):
        return defl(y)[0]

    back_at_zero.terminal, back_at_zero.direction = True, -1

    mu = mesh.reduced_load_inertia(jm, jl, n)
    wn = math.sqrt(k / mu)
    y0 = [beta, n * (u + v), 0.0, u]
    opts = dict(method="DOP853", rtol=1e-12, atol=1e-14 * max(1.0, abs(u) + v) / wn)
    s1 = solve_ivp(rhs, (0.0, 50.0 / wn), y0, events=force_zero, **opts)
    assert s1.status == 1 and len(s1.t_events[0]) == 1, s1.message
    t1 = s1.t_events[0][0]
    y1 = s1.y_events[0][0]
    if c == 0:  # the force is k d: it vanishes with the deflection, the teeth part at once
        assert abs(defl(y1)[0]) < 1e-12 * v / wn
        return -defl(y1)[1] / v, t1
    assert defl(y1)[0] > 0  # the force vanishes before the deflection does
    s2 = solve_ivp(rhs, (t1, t1 + 1e3 / wn), y1, events=back_at_zero, **opts)
    assert s2.status == 1, s2.message
    _, dd_sep = defl(s2.y_events[0][0])
    return -dd_sep / v, t1


@settings(max_examples=40, deadline=None)
@given(jm=INERTIA, jl=INERTIA, n=RATIO, k=_log_uniform(1, 8), zeta=_log_uniform(-3, 0.7),
       v=_log_uniform(-3, 1), w=st.floats(-5.0, 5.0))
@example(jm=0.02, jl=0.165, n=4.0, k=5000.0, zeta=0.05, v=0.02, w=0.0)  # the issue's Table 2 mesh
@example(jm=0.02, jl=0.165, n=4.0, k=5000.0, zeta=1.0, v=0.02, w=-1.0)
@example(jm=0.02, jl=0.165, n=4.0, k=5000.0, zeta=4.0, v=0.02, w=3.0)
def test_restitution_matches_a_direct_integration(jm, jl, n, k, zeta, v, w):
    """The load moves at w v: a frame offset (speeds >> v would only cost digits of d' = omega_m/N - omega_l)."""
    mu = mesh.reduced_load_inertia(jm, jl, n)
    c = 2 * zeta * math.sqrt(k * mu)
    e_num, t_contact = _one_impact(jm, jl, n, 0.0, k, c, v, w * v)
    assert e_num == pytest.approx(mesh.restitution_of_damping_ratio(zeta), abs=1e-6)
    assert t_contact == pytest.approx(mesh.contact_duration(k, c, mu), rel=1e-6)


def test_undamped_impact_is_elastic():
    e_num, t_contact = _one_impact(0.02, 0.165, 4.0, 0.0, 5000.0, 0.0, 0.02, 0.0)
    assert e_num == pytest.approx(1.0, abs=1e-6)
    assert t_contact == pytest.approx(mesh.contact_duration(5000.0, 0.0, mesh.reduced_load_inertia(0.02, 0.165, 4.0)),
                                      rel=1e-6)


# ----------------------------------------------------------------------------
# a plant's mesh
# ----------------------------------------------------------------------------
def test_mesh_properties_of_the_issue_drive():
    p0 = paper_table2()
    mu = mesh.reduced_load_inertia(p0.motor_inertia, p0.load_inertia, p0.gear_ratio)
    k, c = 5000.0, 2 * 0.05 * math.sqrt(5000.0 * mu)
    props = mesh.mesh_properties(p0.replace(contact="elastic", mesh_stiffness=k, mesh_damping=c))
    assert props.reduced_inertia == mu == pytest.approx(0.165 * 16 * 0.02 / (0.165 + 16 * 0.02), rel=4 * EPS)
    assert props.frequency_hz == pytest.approx(math.sqrt(k / mu) / (2 * math.pi), rel=4 * EPS)
    assert props.damping_ratio == pytest.approx(0.05, rel=8 * EPS)
    assert props.restitution == pytest.approx(math.exp(-0.1 * math.acos(0.05) / math.sqrt(1 - 0.05**2)), rel=8 * EPS)
    assert props.period_s == pytest.approx(1 / props.frequency_hz, rel=2 * EPS)
    assert 0 < props.contact_s < props.period_s / 2
    with pytest.raises(AttributeError):
        props.frequency_hz = 1.0  # frozen


def test_mesh_properties_need_an_elastic_mesh():
    with pytest.raises(ValueError, match=r"^plant\.mesh_stiffness: no elastic mesh"):
        mesh.mesh_properties(paper_table2())


@pytest.mark.parametrize("call, field", [
    (lambda: mesh.reduced_load_inertia(-1.0, 1.0, 1.0), "motor_inertia"),
    (lambda: mesh.natural_frequency(-1.0, 1.0), "mesh_stiffness"),
    (lambda: mesh.damping_ratio(1.0, math.nan, 1.0), "mesh_damping"),
    (lambda: mesh.stiffness_damping(0.0, 0.1, 1.0), "mesh_frequency"),
    (lambda: mesh.stiffness_damping(10.0, -0.1, 1.0), "mesh_damping_ratio"),
    (lambda: mesh.restitution_of_damping_ratio(-1e-9), "mesh_damping_ratio"),
    (lambda: mesh.damping_ratio_for_restitution(0.0), "restitution"),
    (lambda: mesh.damping_ratio_for_restitution(1.5), "restitution"),
])
def test_bad_arguments_name_the_quantity(call, field):
    with pytest.raises(ValueError, match=rf"^{field}: "):
        call()
