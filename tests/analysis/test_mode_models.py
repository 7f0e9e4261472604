"""gearplay.analysis.plant: the linear models per mode against closed forms."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import gearplay
from gearplay.analysis.plant import contact_model, gap_model, modal_table, mode_models, with_actuator
from gearplay.model.mesh import reduced_load_inertia


@pytest.fixture(scope="module")
def elastic():
    return gearplay.load_scenario("elastic-test1").plant


def test_contact_resonance_is_the_closed_form_to_1e_9(elastic):
    """Issue 22's target: the model's contact resonance equals sqrt(k / mu_l) (docs/realistic-plant.md) to 1e-9."""
    mt = modal_table(elastic)
    mu = reduced_load_inertia(elastic.motor_inertia, elastic.load_inertia, elastic.gear_ratio)
    closed = math.sqrt(elastic.mesh_stiffness / mu) / (2 * math.pi)
    assert mt.resonance_hz == pytest.approx(closed, rel=1e-9)
    assert mt.resonance_closed_hz == pytest.approx(closed, rel=1e-15)
    assert mt.resonance_hz == pytest.approx(34.1, abs=0.05)  # docs/realistic-plant.md: f_n = 34.1 Hz
    # the anti-resonance of T_m -> omega_m: the load alone on the mesh, sqrt(k / J_l)
    assert mt.antiresonance_hz == pytest.approx(math.sqrt(elastic.mesh_stiffness / elastic.load_inertia) / (2 * math.pi), rel=1e-9)
    assert mt.inertia_ratio == pytest.approx(elastic.load_inertia / (elastic.gear_ratio**2 * elastic.motor_inertia), rel=1e-15)
    # omega_r = omega_a sqrt(1 + R)
    assert mt.resonance_hz == pytest.approx(mt.antiresonance_hz * math.sqrt(1 + mt.inertia_ratio), rel=1e-9)


def test_without_bearing_damping_the_pole_pair_is_the_mesh(elastic):
    """B_m = B_l = 0: the complex poles are exactly the mesh's, |p| = sqrt(k/mu), zeta = c / (2 sqrt(k mu))."""
    p = dataclasses.replace(elastic, motor_damping=0.0, load_damping=0.0)
    mt = modal_table(p)
    mu = reduced_load_inertia(p.motor_inertia, p.load_inertia, p.gear_ratio)
    pair = [q for q in mt.poles if abs(q["im"]) > 0]
    assert len(pair) == 2
    assert pair[0]["wn_hz"] == pytest.approx(math.sqrt(p.mesh_stiffness / mu) / (2 * math.pi), rel=1e-9)
    assert mt.resonance_zeta == pytest.approx(p.mesh_damping / (2 * math.sqrt(p.mesh_stiffness * mu)), rel=1e-9)


def test_rigid_contact_is_one_body_and_the_gap_two():
    p = gearplay.load_scenario("physical-test1").plant
    c, g = contact_model(p), gap_model(p)
    assert list(c.input_labels) == ["T_m", "T_L"]
    assert list(c.output_labels) == ["theta_m", "omega_m", "theta_l", "omega_l", "T_e"]
    for w in (0.1, 3.0, 300.0):
        s = 1j * w
        np.testing.assert_allclose(c(s)[1, 0], 1 / (p.J * s + p.B), rtol=1e-12)  # omega_m / T_m (eq 5)
        np.testing.assert_allclose(c(s)[3, 0], 1 / (p.gear_ratio * (p.J * s + p.B)), rtol=1e-12)
        np.testing.assert_allclose(g(s)[1, 0], 1 / (p.motor_inertia * s + p.motor_damping), rtol=1e-12)
        assert g(s)[3, 0] == 0  # the load is not driven in the gap
        # the load torque (resisting, the engine's sign) on the free load
        np.testing.assert_allclose(g(s)[3, 1], -1 / (p.load_inertia * s + p.load_damping), rtol=1e-12)
        # the contact torque on the load: T_e = J_l omega_l' + B_l omega_l + T_L
        te = (p.load_inertia * s + p.load_damping) * c(s)[3, 0]
        np.testing.assert_allclose(c(s)[4, 0], te, rtol=1e-12)


def test_a_stiff_mesh_tends_to_the_rigid_pair(elastic):
    rigid = contact_model(dataclasses.replace(elastic, contact="rigid", mesh_stiffness=0.0, mesh_damping=0.0))
    stiff = contact_model(dataclasses.replace(elastic, mesh_stiffness=1e9, mesh_damping=0.0))
    s = 1j * 2 * math.pi * 2.0
    np.testing.assert_allclose(stiff(s)[1, 0], rigid(s)[1, 0], rtol=1e-6)
    np.testing.assert_allclose(stiff(s)[4, 0], rigid(s)[4, 0], rtol=1e-5)


def test_actuator_lag_is_a_first_order_in_series(elastic):
    sys = contact_model(elastic)
    lagged = with_actuator(sys, 2e-4)
    s = 1j * 2 * math.pi * 50.0
    np.testing.assert_allclose(lagged(s)[1, 0], sys(s)[1, 0] / (1 + 2e-4 * s), rtol=1e-10)
    assert with_actuator(sys, None) is sys
    assert set(mode_models(gearplay.load_scenario("elastic-test1"))) == {"contact", "gap"}
