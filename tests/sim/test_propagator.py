"""The propagator (gearplay.sim.propagator) against the exact matrix exponential, for every linear mode of every
contact model, and the mode table's two descriptions of the dynamics against each other.

* ``fill_block`` ([Phi Gamma S c] of a step) vs exp(M tau) of the augmented system z = (x, g, sin, cos), built
  from the contact model's ``mode_matrix`` and evaluated to 30 digits (mpmath): the closed forms of the free
  axes and the slaved pair, and the coupled (expm) modes, over steps 1e-6 .. 10 s, dampings 0 .. stiff;
* the lag column vs exp([[A, b], [0, -1/tau_a]] tau), down to a lag 1e30 x below the step (the ideal actuator);
* ``A x + g + E T_L`` (the linear form the tables integrate) equals the contact model's ``accelerations``.
"""

from __future__ import annotations

import math

import mpmath
import numpy as np
import pytest

from gearplay.layout import D_AMP, D_OFFSET, D_PHASE, D_W, FREE, LK_AXES, LK_COUPLED, LK_PAIR
from gearplay.model.config import DisturbanceConfig
from gearplay.model.contact import CONTACTS
from gearplay.model.disturbance import load_torque, pack_disturbance
from gearplay.model.params import paper_table2
from gearplay.model.plant import pack_plant
from gearplay.sim.propagator import fill_block, new_work

TAUS = (1e-6, 1e-4, 1e-2, 0.3, 1.0, 10.0)


def _mp_expm(M):
    with mpmath.workdps(30):
        E = mpmath.expm(mpmath.matrix(np.asarray(M, dtype=float).tolist()))
        return np.array([[float(E[i, j]) for j in range(E.cols)] for i in range(E.rows)])


def _plants():
    base = paper_table2()
    el = dict(contact="elastic", mesh_stiffness=3000.0, mesh_damping=2.0)
    return {
        "damped": base,
        "undamped": base.replace(motor_damping=0.0, load_damping=0.0),
        "tiny-damping": base.replace(motor_damping=1e-7, load_damping=3e-9),
        "strong-damping": base.replace(motor_damping=0.5, load_damping=2.0),
        "friction": base.replace(motor_coulomb=0.01, load_coulomb=0.02),
        "elastic": base.replace(**el),
        "elastic-friction": base.replace(motor_coulomb=0.01, load_coulomb=0.02, **el),
    }


DISTURBANCES = {
    "sine": DisturbanceConfig(kind="sine", amplitude=0.3, period=2.1, phase=0.7, offset=-0.05),
    "slow-sine": DisturbanceConfig(kind="sine", amplitude=0.00035, period=50.0, phase=0.0),
    "constant": DisturbanceConfig(kind="constant", amplitude=0.2, offset=0.1),
}


def _cases():
    for pname, p in _plants().items():
        for cname in ("rigid", "paper", "elastic"):
            if (cname == "elastic") != (p.contact == "elastic"):
                continue
            plant = p.replace(contact=cname) if cname != "elastic" else p
            for lm in range(CONTACTS[cname].table().N_LM):
                yield pytest.param(plant, cname, lm, id=f"{pname}-{cname}-lm{lm}")


def _augmented(A, E, D, tau):
    """M tau of z = (x, g, sin W t, cos W t): x' = A x + g + E (amp cos(phi) sin + amp sin(phi) cos)."""
    M = np.zeros((10, 10))
    ca = D[D_AMP] * math.cos(D[D_PHASE])
    sa = D[D_AMP] * math.sin(D[D_PHASE])
    M[:4, :4] = A
    M[:4, 4:8] = np.eye(4)
    M[:4, 8] = E * ca
    M[:4, 9] = E * sa
    M[8, 9] = D[D_W]
    M[9, 8] = -D[D_W]
    return M * tau


@pytest.mark.parametrize("dname", list(DISTURBANCES))
@pytest.mark.parametrize("plant, cname, lm", list(_cases()))
def test_block_is_the_matrix_exponential(plant, cname, lm, dname):
    table = CONTACTS[cname].table()
    P = pack_plant(plant)
    D = pack_disturbance(DISTURBANCES[dname])
    A, E, WK = new_work()
    kind = table.mode_matrix(P, lm, A, E[:4], E[4:])
    assert kind in (LK_AXES, LK_PAIR, LK_COUPLED)
    blk = np.zeros((4, 11))
    for tau in TAUS:
        fill_block(P, D, kind, A, E[:4], E[4:], 0.0, tau, blk, WK)
        ref = _mp_expm(_augmented(A, E[:4], D, tau))[:4, :10]
        scale = np.abs(ref).max()
        # closed forms to rounding; scaling and squaring loses ~2^s eps (s squarings: ||M tau|| / 2^s <= 1/2)
        s_sq = max(0.0, math.log2(max(np.abs(_augmented(A, E[:4], D, tau)).sum(axis=0).max(), 1e-300) / 0.5))
        rtol = 1e-12 if kind != LK_COUPLED else max(1e-12, 4 * 2.0 ** s_sq * 2.2e-16)
        np.testing.assert_allclose(blk[:, :10], ref, rtol=rtol, atol=rtol * scale)
        assert np.all(blk[:, 10] == 0.0)  # no lag


@pytest.mark.parametrize("lag_over_tau", [1e-30, 1e-12, 1e-3, 0.1, 1.0, 10.0])
@pytest.mark.parametrize("cname, lm", [("rigid", 0), ("rigid", 4), ("elastic", 4)])
def test_lag_column(cname, lm, lag_over_tau):
    """c = int_0^tau exp(A (tau - s)) b exp(-s/lag) ds; for a lag far below the step, c -> Phi(tau) lag b -> 0."""
    p = _plants()["elastic" if cname == "elastic" else "damped"]
    table = CONTACTS[cname].table()
    P = pack_plant(p)
    D = pack_disturbance(DISTURBANCES["sine"])
    A, E, WK = new_work()
    kind = table.mode_matrix(P, lm, A, E[:4], E[4:])
    blk = np.zeros((4, 11))
    tau = 1e-4
    lag = lag_over_tau * tau
    fill_block(P, D, kind, A, E[:4], E[4:], lag, tau, blk, WK)
    b = E[4:]
    if lag_over_tau >= 1e-3:
        M = np.zeros((5, 5))
        M[:4, :4] = A * tau
        M[:4, 4] = b * tau
        M[4, 4] = -tau / lag
        ref = _mp_expm(M)[:4, 4]
        np.testing.assert_allclose(blk[:, 10], ref, rtol=1e-10, atol=1e-14 * np.abs(ref).max())
    else:  # the ideal actuator: lag Phi (I + lag A)^-1 b, exp(-tau/lag) negligible
        ref = lag * blk[:, :4] @ np.linalg.solve(np.eye(4) + lag * A, b)
        np.testing.assert_allclose(blk[:, 10], ref, rtol=1e-13, atol=1e-300)
    # the other columns do not see the lag
    plain = np.zeros((4, 11))
    fill_block(P, D, kind, A, E[:4], E[4:], 0.0, tau, plain, WK)
    assert np.array_equal(blk[:, :10], plain[:, :10])


@pytest.mark.parametrize("plant, cname, lm", list(_cases()))
def test_linear_form_is_the_accelerations(plant, cname, lm):
    """A x + g + E T_L(t) of the linear mode equals (omega_m, omega_m', omega_l, omega_l') from ``accelerations``."""
    table = CONTACTS[cname].table()
    P = pack_plant(plant)
    D = pack_disturbance(DISTURBANCES["sine"])
    A, E, WK = new_work()
    table.mode_matrix(P, lm, A, E[:4], E[4:])
    rng = np.random.default_rng(lm + 17)
    for mode in (FREE, 1, -1):
        for dm in (1, -1, 0):
            for dl in (1, -1, 0):
                if table.linear_mode(P, mode, dm, dl, 0) != lm:
                    continue
                for _ in range(5):
                    x = np.r_[rng.normal(size=4), 0.0]
                    pair = mode != FREE and cname != "elastic"
                    fr = plant.motor_coulomb > 0 or plant.load_coulomb > 0
                    if pair:  # the load on the flank, moving with the motor (stuck together: at rest)
                        if dm == 0 and fr:
                            x[1] = 0.0
                        x[2] = (x[0] - mode * plant.backlash) / plant.gear_ratio
                        x[3] = x[1] / plant.gear_ratio
                    else:  # a stuck body is at rest
                        if dm == 0 and plant.motor_coulomb > 0:
                            x[1] = 0.0
                        if dl == 0 and plant.load_coulomb > 0:
                            x[3] = 0.0
                    u, t = float(rng.normal()), float(rng.uniform(0, 10))
                    g = np.zeros(4)
                    table.forcing(P, D, x, u, mode, dm, dl, lm, g)
                    TL, _ = load_torque(D, t)
                    xdot = A @ x[:4] + g + E[:4] * (TL - D[D_OFFSET])  # the offset of T_L is part of g
                    am, al = table.accelerations(P, TL, x, u, mode, dm, dl)
                    want = np.array([x[1], am, x[3], al])
                    np.testing.assert_allclose(xdot, want, rtol=1e-12, atol=1e-12)
