"""The paper's controller (section 4): control laws, gains, supervisor."""

import math

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, ReferenceConfig, Scenario
from gearplay.control.gains import design_gains
from gearplay.control.packing import pack_controller
from gearplay.control.paper_smc import paper_law, supervise
from gearplay.control.paper_smc import smooth_sign
from gearplay.layout import BM, CM
from gearplay.model.params import paper_table2, paper_table4_bounds, paper_uncertainty_assumptions, relative_bounds
from gearplay.model.reference import pack
from conftest import y_record


def law(C, CS, t, x, cmode, R, RT, RV):
    """(u, s, x1d, x3d) of the paper's law (eqs 21, 32) at the exact state x (the kernel ``law`` logs s, x1d)."""
    return paper_law(C, t, y_record(x), cmode, R, RT, RV)

PLANT = paper_table2()


def packed(**ctrl):
    ref = ctrl.pop("reference", ReferenceConfig())
    sc = Scenario("t", PLANT, ControllerConfig(bounds=ctrl.pop("bounds", paper_table4_bounds()), **ctrl), reference=ref)
    C, CS = pack_controller(sc)
    R, RT, RV = pack(sc.reference)
    return C, CS, R, RT, RV


# -- derived coefficients (eqs 5, 7, 14) against Table 4's nominal column -----------------
def test_table4_nominal_coefficients():
    p = paper_table2()
    assert p.J == pytest.approx(0.0303125, rel=1e-12)
    assert p.B == pytest.approx(0.0024375, rel=1e-12)
    assert abs(p.a_c) == pytest.approx(0.0804123, abs=1e-7)  # Table 4 truncates 0.08041237
    assert p.b_c == pytest.approx(32.9896, abs=1e-4)  # Table 4 truncates 32.98969
    assert abs(p.a_1) == pytest.approx(0.1, rel=1e-12)
    assert abs(p.a_2) == pytest.approx(0.04242, abs=5e-6)
    assert p.b_b == pytest.approx(50.0, rel=1e-12)
    assert p.a_c < 0 and p.a_1 < 0 and p.a_2 < 0  # eqs 7/14 define them negative (E1)


# -- gains (eqs 27, 38, section 5) ------------------------------------------------------------
def test_gains_from_table4_reproduce_section5_digits():
    g = design_gains(PLANT, paper_table4_bounds())
    assert (g.c_x2, g.c_0) == (0.0403, 0.00412)
    assert (g.b_x2, g.b_x4, g.b_0, g.N) == (0.05, 0.02121, 0.00303, 4.0)
    assert g.describe() == "k_c = 0.0403*|x2| + 0.00412; k_b = 0.05*|x2| + N*(0.02121*|x4| + 0.00303)"
    assert g.k_c(2.0) == pytest.approx(0.0403 * 2 + 0.00412)
    assert g.k_b(-1.0, 0.5) == pytest.approx(0.05 + 4 * (0.02121 * 0.5 + 0.00303))


def test_relative_bounds_regenerate_table4_except_da_c():
    b = relative_bounds(PLANT, **paper_uncertainty_assumptions())
    t4 = paper_table4_bounds()
    # to the printed digits
    assert f"{b.db_c:.3g}" == "16.5"
    assert f"{b.d_c:.3g}" == f"{t4.d_c:.3g}"
    assert f"{b.d_b:.3g}" == f"{t4.d_b:.3g}"
    assert f"{b.da_1:.3g}" == "0.05"
    assert f"{b.da_2:.4g}" == "0.02121"
    assert b.db_b == pytest.approx(25.0)
    # E9: 50 % of 0.0804123 is 0.0402, Table 4 prints 0.0403
    assert f"{b.da_c:.3g}" == "0.0402"


def test_rigorous_gain_includes_delta_b_u():
    g = design_gains(PLANT, paper_table4_bounds())
    assert g.rho_c == pytest.approx(16.5 / PLANT.b_c)
    assert g.rho_b == pytest.approx(0.5)
    k = g.rigorous_gain_b(1.0, 0.25, u_bn=-3.0)
    assert k == pytest.approx((g.k_b(1.0, 0.25) + 0.5 * 3.0) / 0.5)
    # it dominates the perturbation bound including |Delta b u| for u = (u_n - k)/b_n
    u_n = 2.0
    kr = g.rigorous_gain_c(0.3, u_n)
    u = (abs(u_n) + kr) / PLANT.b_c
    assert kr >= g.k_c(0.3) + 16.5 * u - 1e-12


# -- smoothing (eq 39) --------------------------------------------------------------------------
@pytest.mark.parametrize("s", [-2.0, -0.01, 0.0, 0.003, 1.5])
def test_smoothing_functions(s):
    assert smooth_sign(0, s, 100.0, 0.1) == pytest.approx(2 / math.pi * math.atan(100 * s))
    assert smooth_sign(1, s, 100.0, 0.1) == np.sign(s)
    assert smooth_sign(2, s, 100.0, 0.1) == pytest.approx(max(-1, min(1, s / 0.1)))
    assert smooth_sign(3, s, 100.0, 0.1) == pytest.approx(math.tanh(100 * s))


# -- control laws against hand-computed values --------------------------------------------------
def hand_contact(x, t, reading):
    N, beta, lam, gam = 4.0, 0.1, 25.0, 100.0
    W = 2 * math.pi / 50
    x3d, v3d, a3d = 2 * math.sin(W * t), 2 * W * math.cos(W * t), -2 * W * W * math.sin(W * t)
    side = np.sign(v3d) if v3d != 0 else np.sign(a3d)
    x1d, v1d, a1d = N * x3d + beta * side, N * v3d, N * a3d
    a_cn = -0.0024375 / 0.0303125
    if reading == "literal":
        a_cn = -a_cn
    b_cn = 1 / 0.0303125
    e, de = x[0] - x1d, x[1] - v1d
    s = de + lam * e
    u_cn = -a_cn * x[1] + a1d - lam * de
    k = 0.0403 * abs(x[1]) + 0.00412
    return (u_cn - k * 2 / math.pi * math.atan(gam * s)) / b_cn, s


def hand_backlash(x, t, reading):
    N, beta, lam, gam = 4.0, 0.1, 25.0, 100.0
    W = 2 * math.pi / 50
    v3d = 2 * W * math.cos(W * t)
    side = np.sign(v3d)
    a1n, a2n = -0.1, -0.007 / 0.165
    if reading == "literal":
        a1n, a2n = -a1n, -a2n
    e = x[0] - N * x[2] - beta * side
    de = x[1] - N * x[3]
    s = de + lam * e
    u_bn = -a1n * x[1] + N * a2n * x[3] - lam * (e if reading == "literal" else de)
    k = 0.05 * abs(x[1]) + N * (0.02121 * abs(x[3]) + 0.00303)
    return (u_bn - k * 2 / math.pi * math.atan(gam * s)) / 50.0, s


STATES = [
    (np.array([0.3, 0.9, 0.05, 0.2]), 3.0),
    (np.array([-1.2, -0.4, -0.32, -0.1]), 30.0),
    (np.array([7.9, 0.01, 1.97, 0.0]), 12.4),
]


@pytest.mark.parametrize("reading", ["corrected", "literal"])
@pytest.mark.parametrize("x,t", STATES)
def test_contact_law_matches_hand_computation(reading, x, t):
    C, CS, R, RT, RV = packed(reading=reading)
    u, s, x1d, x3d = law(C, CS, t, x, CM, R, RT, RV)
    u_h, s_h = hand_contact(x, t, reading)
    assert s == pytest.approx(s_h, rel=1e-12, abs=1e-14)
    assert u == pytest.approx(u_h, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("reading", ["corrected", "literal"])
@pytest.mark.parametrize("x,t", STATES)
def test_backlash_law_matches_hand_computation(reading, x, t):
    C, CS, R, RT, RV = packed(reading=reading)
    u, s, _, _ = law(C, CS, t, x, BM, R, RT, RV)
    u_h, s_h = hand_backlash(x, t, reading)
    assert s == pytest.approx(s_h, rel=1e-12, abs=1e-14)
    assert u == pytest.approx(u_h, rel=1e-12, abs=1e-15)


def test_corrected_backlash_law_cancels_lambda_de():
    """With the corrected eq 33, s_dot = -k phi(s) on the nominal plant (no d)."""
    C, CS, R, RT, RV = packed(reading="corrected")
    x = np.array([0.02, 0.7, 0.0, 0.1])
    u, s, _, _ = law(C, CS, 1.0, x, BM, R, RT, RV)
    p = PLANT
    e_dd = (u - p.motor_damping * x[1]) / p.motor_inertia - 4 * (-p.load_damping * x[3]) / p.load_inertia
    s_dot = e_dd + 25.0 * (x[1] - 4 * x[3])
    k = 0.05 * 0.7 + 4 * (0.02121 * 0.1 + 0.00303)
    assert s_dot == pytest.approx(-k * 2 / math.pi * math.atan(100 * s), rel=1e-10)


def test_steps_reference_sign_readings():
    ref = ReferenceConfig(kind="steps", times=(0, 15, 35, 55, 75), values=(1, -2, 0.5, -1.5, -0.75))
    for reading, expected in (("corrected", +1), ("literal", -1)):
        C, CS, R, RT, RV = packed(reading=reading, reference=ref)
        _, _, x1d, x3d = law(C, CS, 80.0, np.zeros(4), CM, R, RT, RV)
        assert x3d == -0.75
        assert x1d == pytest.approx(4 * -0.75 + 0.1 * expected)  # E6


# -- supervisor (section 3.3) --------------------------------------------------------------------
@pytest.mark.parametrize(
    "x,corrected,literal",
    [
        # on the +beta flank, motor moving forward, positive angle
        ((0.5, 1.0, 0.1, 0.25), CM, CM),
        # on the +beta flank, motor moving forward, negative angle: literal E4 says backlash
        ((-0.3, 1.0, -0.1, 0.25), CM, BM),
        # on the +beta flank, motor moving backward: leaving the flank
        ((0.5, -1.0, 0.1, -0.25), BM, CM),
        # on the -beta flank, motor moving backward
        ((-0.5, -1.0, -0.1, -0.25), CM, CM),
        # in the middle of the gap
        ((0.0, 1.0, 0.0, 0.0), BM, BM),
        # just off the flank (1e-6 rad)
        ((0.5 - 1e-6, 1.0, 0.1, 0.25), BM, BM),
    ],
)
def test_supervisor_decisions(x, corrected, literal):
    x = np.array(x)
    for reading, expected in (("corrected", corrected), ("literal", literal)):
        C, CS, *_ = packed(reading=reading)
        assert supervise(C, CS, 0.0, y_record(x)) == expected, reading
