"""The elastic mesh converges to the rigid contact with the equivalent restitution (issue 11).

With the damping ratio held fixed, as the mesh stiffness grows (four decades, 1e3 .. 1e7 N m/rad:
contact frequencies 15 Hz .. 1.5 kHz) the trajectories, the
energy lost in the contact and the event sequence of a free impact approach those of
``contact = "rigid"`` with the effective coefficient of restitution of the force-clamped mesh
(:func:`gearplay.model.mesh.restitution_of_damping_ratio`), the error falling at each decade.
"""

from __future__ import annotations

import numpy as np
import pytest

from gearplay.model.mesh import damping_ratio, reduced_load_inertia, restitution_of_damping_ratio
from gearplay.model.params import paper_table2
from gearplay.model.plant import kinetic_energy
from gearplay.sim.run import simulate
from tests.conftest import free_plant_scenario

ZETA = 0.2
X0 = (0.0, 0.5, 0.0, 0.0)  # the motor runs into the resting load's flank (+beta) at ~0.2 s


def _elastic(k):
    p = paper_table2()
    mu = reduced_load_inertia(p.motor_inertia, p.load_inertia, p.gear_ratio)
    c = 2.0 * ZETA * np.sqrt(k * mu)
    assert damping_ratio(k, c, mu) == pytest.approx(ZETA)
    return p.replace(contact="elastic", mesh_stiffness=k, mesh_damping=c)


def _run(plant):
    return simulate(free_plant_scenario(plant, X0, duration=1.0, sample_rate=1000.0, output_rate=250.0))


@pytest.fixture(scope="module")
def runs():
    e = restitution_of_damping_ratio(ZETA)
    rigid = _run(paper_table2(restitution=e))
    return rigid, [(k, _run(_elastic(k))) for k in (1e3, 1e4, 1e5, 1e6, 1e7)]


def test_trajectories_converge_decade_by_decade(runs):
    """Angles at every output row and the whole state after the contacts: error ~ 1/sqrt(k).

    (The speeds jump at a rigid impact and ramp over the elastic contact: inside that window their
    difference is of the size of the jump whatever k, so they are compared after it.)
    """
    rigid, elastic = runs
    angles = [float(np.max(np.abs(r.x[:, [0, 2]] - rigid.x[:, [0, 2]]))) for _, r in elastic]
    final = [float(np.max(np.abs(r.x[-1] - rigid.x[-1]))) for _, r in elastic]
    for errs in (angles, final):
        assert all(b < a / 2.0 for a, b in zip(errs, errs[1:])), errs
    assert angles[-1] < 1e-4 and final[-1] < 1e-4, (angles, final)


def test_energy_lost_converges(runs):
    rigid, elastic = runs
    p = paper_table2()
    lost_rigid = sum(e["energy_lost"] for e in rigid.events)
    assert lost_rigid > 0
    # the elastic contact dissipates in its damper: compare the kinetic energy at the end
    ke_rigid = float(kinetic_energy(p, rigid.x[-1]))
    errs = [abs(float(kinetic_energy(p, r.x[-1])) - ke_rigid) / lost_rigid for _, r in elastic]
    assert all(b < a for a, b in zip(errs, errs[1:])), errs
    assert errs[-1] < 1e-2, errs


def test_event_sequence_converges(runs):
    """The same sequence (each rigid impact = an engagement, its contact and its release), the
    impact times converging (the first is the same free flight), the contacts ever shorter."""
    rigid, elastic = runs
    t_rigid = rigid.event_times("impact")
    assert [e["type"] for e in rigid.events] == ["impact"] * len(t_rigid) and len(t_rigid) == 2
    time_errs, durations = [], []
    for _, r in elastic:
        assert [e["type"] for e in r.events] == ["impact", "contact", "separation"] * len(t_rigid)
        t_el = r.event_times("impact")
        assert t_el[0] == pytest.approx(t_rigid[0], abs=1e-12)
        time_errs.append(float(np.max(np.abs(t_el - t_rigid))))
        durations.append(float(np.max(r.event_times("separation") - t_el)))
    # ~ 1/sqrt(k): sqrt(10) per decade
    for errs in (time_errs, durations):
        assert all(b < a / 2.5 for a, b in zip(errs, errs[1:])), errs
    assert durations[-1] < 1e-3 and time_errs[-1] < 1e-3
