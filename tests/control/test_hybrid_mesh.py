"""hybrid-smc on an elastic mesh (issue 20, section 3): the mesh-aware contact law.

The rigid contact law closes a load-position loop through the mesh; the load's share of the twist
speed feeds back positively and, on ``elastic-drive-n10``, makes the 50 Hz mesh mode unstable (the
torque chatter of docs/robustness.md). The design predicts this from the nominal model
(:func:`rigid_law_mesh_damping`), checked here against the eigenvalues of the linear closed loop,
and then tracks the rigid-body motion with active damping of the mesh mode (:func:`mesh_terms`).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearplay
from gearplay.control.hybrid_design import MESH_DAMPING, design_hybrid, rigid_law_mesh_damping
from gearplay.results.measures import flatten_metrics


def _mesh_mode_damping(sc, w, g):
    """Damping ratio of the fastest (mesh) eigenpair of the linear loop: the two-mass plant in contact
    (mesh k, c; offsets left out) under the contact law inside its boundary layer,
    u = J N (-(lambda + 2K) dl - 2 K lambda el) + B omega_m - g (omega_m - N omega_l),
    with el, dl the load's (w = 0) or the rigid body's (w = N^2 J_m / (N^2 J_m + J_l)) errors."""
    d, p = design_hybrid(sc), sc.nominal
    N, Jm, Jl = p.gear_ratio, p.motor_inertia, p.load_inertia
    lam = K = d.bandwidth
    J, B = Jm + Jl / N**2, p.motor_damping + p.load_damping / N**2
    c_el = np.array([w / N, 0, 1 - w, 0])
    c_dl = np.array([0, w / N, 0, 1 - w])
    ku = J * N * (-(lam + 2 * K) * c_dl - 2 * K * lam * c_el) + np.array([0, B, 0, 0]) - g * np.array([0, 1, 0, -N])
    ts = p.mesh_stiffness * np.array([1 / N, 0, -1, 0]) + p.mesh_damping * np.array([0, 1 / N, 0, -1])
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[1] = (ku - p.motor_damping * np.array([0, 1, 0, 0]) - ts / N) / Jm
    A[3] = (ts - p.load_damping * np.array([0, 0, 0, 1])) / Jl
    ev = np.linalg.eigvals(A)
    top = ev[np.argmax(abs(ev))]
    return -top.real / abs(top)


@pytest.mark.parametrize("name", ["elastic-drive-n10", "elastic-test1"])
def test_rigid_law_damping_is_the_eigenvalue_one(name):
    sc = gearplay.load_scenario(name)
    zn, zeff = rigid_law_mesh_damping(design_hybrid(sc), sc.nominal)
    assert zn == pytest.approx(0.05, rel=1e-4)
    assert zeff == pytest.approx(_mesh_mode_damping(sc, 0.0, 0.0), abs=5e-3)


def test_the_design_switches_the_mesh_aware_law_on_where_the_rigid_law_is_unstable():
    n10 = gearplay.load_scenario("elastic-drive-n10")
    d = design_hybrid(n10)
    assert rigid_law_mesh_damping(d, n10.nominal)[1] < 0 < _mesh_mode_damping(n10, d.mesh_weight, d.mesh_damping_gain)
    assert d.mesh_weight == pytest.approx(0.5 / 1.3) and d.mesh_damping_gain > 0
    # rigid-body tracking alone leaves the mode its own damping; with g_v it gets about the target
    assert _mesh_mode_damping(n10, d.mesh_weight, 0.0) == pytest.approx(0.05, abs=1e-3)
    assert _mesh_mode_damping(n10, d.mesh_weight, d.mesh_damping_gain) == pytest.approx(MESH_DAMPING, abs=0.06)
    # the Table 2 mesh stays stable under the rigid law: that design is unchanged (no mesh terms)
    t1 = design_hybrid(gearplay.load_scenario("elastic-test1"))
    assert (t1.mesh_weight, t1.mesh_damping_gain) == (0.0, 0.0)
    # rigid teeth: nothing to do; the key forces the law on or off
    assert design_hybrid(gearplay.load_scenario("physical-test1")).mesh_weight == 0.0
    on = design_hybrid(gearplay.load_scenario("elastic-test1", overrides={"controller.design.mesh_damping": 0.3}))
    off = design_hybrid(gearplay.load_scenario("elastic-drive-n10", overrides={"controller.design.mesh_damping": 0.0}))
    assert on.mesh_weight > 0 and on.mesh_damping_gain == pytest.approx(2 * 0.25 * math.sqrt(5000 / 0.108866) * 0.02, rel=1e-4)
    assert (off.mesh_weight, off.mesh_damping_gain) == (0.0, 0.0)
    # the mesh-aware law's dead band: four times the need's jump at a landing, J_l (lambda + K) w v_land / N
    p = n10.nominal
    jump = p.load_inertia * 2 * d.bandwidth * d.mesh_weight * d.landing_speed / p.gear_ratio
    assert jump == pytest.approx(0.01316, rel=1e-3) and d.flank_hysteresis == pytest.approx(4 * jump, rel=1e-12)
    assert off.flank_hysteresis == design_hybrid(gearplay.load_scenario("drive-n10")).flank_hysteresis == 0.0175  # rigid law
    given = design_hybrid(gearplay.load_scenario("elastic-drive-n10", overrides={"controller.design.flank_hysteresis": 0.01}))
    assert given.flank_hysteresis == 0.01


def _n10(**design):
    ov = {f"controller.design.{k}": v for k, v in design.items()}
    return flatten_metrics(gearplay.metrics(gearplay.simulate(gearplay.load_scenario("elastic-drive-n10", overrides=ov))))


def test_elastic_drive_n10_tracks_without_the_mesh_limit_cycle():
    rigid, aware = _n10(mesh_damping=0.0), _n10()
    # the rigid law's limit cycle (measured: 596 impacts, hf 0.31 N m; rms 1.2e-4 rad since the motor's
    # friction is identified, 1.4e-2 before)
    assert rigid["n_impacts"] > 500 and rigid["motor_torque.hf_rms"] > 0.25
    assert aware["load_tracking.rms_after_5s"] <= 5e-5  # measured 1.2e-5
    assert aware["load_tracking.max_abs_after_5s"] <= 5e-4  # 1.0e-4
    assert aware["max_impact_velocity"] <= 0.05  # the target; 0.011
    assert aware["n_impacts"] < rigid["n_impacts"] / 20  # 9
    assert aware["motor_torque.hf_rms"] <= 0.05  # the target (2.5 % of the limit); 0.034
    m = gearplay.metrics(gearplay.simulate(gearplay.load_scenario("elastic-drive-n10")))
    for step in m["steps"]:
        assert step["overshoot_pct"] <= 2.0 and step["steady_state_error"] <= 1e-3
        # settled (2 %) within 1.5 s of the end of the 3 s move
        assert step["settling_time_2pct"] is not None and step["settling_time_2pct"] <= 3.0 + 1.5
