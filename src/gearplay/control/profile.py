"""The rest-to-rest reference profile that hybrid-smc (and pid) track instead of a raw step or move.

A step of height D (or a point-to-point move whose planned coast is long against it) is replaced by
accelerate / coast / decelerate: acceleration +-a [rad/s^2, load side] for t_1 = v_p / a, a coast of
t_c [s] (one planned crossing of the play: the flank change happens while the load needs no torque)
at the deceleration a_c = (B_l / J_l) v_p + F_c,l / J_l the load's own damping and Coulomb friction
give it, then deceleration -a to rest at the target. The peak speed v_p solves

    D = v_p^2 / (2 a) + v_p t_c - a_c t_c^2 / 2 + v_c^2 / (2 a),   v_c = v_p - a_c t_c

(docs/hybrid-smc.md, item 5 of the module docstring of :mod:`gearplay.control.hybrid_smc`). The
parameters live in the shared step-profile block ``C[PR_*]`` of :mod:`gearplay.layout`, filled by
each kind that shapes its reference. The metrics still compare the load with the raw reference.
"""

from __future__ import annotations

import math

from gearplay._jit import _bool, njit
from gearplay.layout import PR_AREF, PR_CDAMP, PR_CFRIC, PR_PROFILE, PR_TC, R_KIND, R_NLEVELS, R_TRANSITION, R_X3D0
from gearplay.model.reference import P2P, STEPS, _level_index, load_reference


@njit
def rest_to_rest(x0, x1, tau, a, tc, cdamp, afric):
    """Accelerate / coast / decelerate from rest at x0 to rest at x1 (tau since start).

    Acceleration +-a [rad/s^2]; the coast phase lasts tc [s] with the constant
    deceleration a_c = cdamp v_p + afric of the load's own damping at the peak
    speed v_p and its Coulomb friction (afric = F_c,l / J_l), so that a load
    left to itself follows the coast. The peak speed solves
    D = v_p^2 / 2a + v_p tc - a_c tc^2 / 2 + v_c^2 / 2a, v_c = v_p - a_c tc;
    a step too short to coast against friction (v_c < 0) is planned without it.
    Returns (x, v, a).
    """
    d = x1 - x0
    if tau <= 0.0 or d == 0.0:
        return (x0 if tau <= 0.0 else x1), 0.0, 0.0
    D = abs(d)
    sg = 1.0 if d > 0.0 else -1.0
    eps = cdamp * tc
    if eps > 0.5:
        eps = 0.5
    A = (1.0 + (1.0 - eps) * (1.0 - eps)) / (2.0 * a)
    Bq = tc * (1.0 - 0.5 * eps)
    af = 0.0
    if afric > 0.0 and tc > 0.0:
        Bf = Bq - (1.0 - eps) * afric * tc / a
        Cf = 0.5 * afric * tc * tc * (afric / a - 1.0) - D
        vf = (-Bf + math.sqrt(Bf * Bf - 4.0 * A * Cf)) / (2.0 * A)
        if vf * (1.0 - eps) - afric * tc >= 0.0:
            af = afric
    if af > 0.0:
        vp = vf
    else:
        vp = (-Bq + math.sqrt(Bq * Bq + 4.0 * A * D)) / (2.0 * A)
    t1 = vp / a
    vc = vp * (1.0 - eps) - af * tc
    ac = (eps * vp / tc if tc > 0.0 else 0.0) + af
    t3 = vc / a
    p1 = 0.5 * vp * t1
    if tau < t1:
        return x0 + sg * 0.5 * a * tau * tau, sg * a * tau, sg * a
    tau2 = tau - t1
    if tau2 < tc:
        return x0 + sg * (p1 + vp * tau2 - 0.5 * ac * tau2 * tau2), sg * (vp - ac * tau2), -sg * ac
    p2 = p1 + vp * tc - 0.5 * ac * tc * tc
    tau3 = tau2 - tc
    if tau3 < t3:
        return x0 + sg * (p2 + vc * tau3 - 0.5 * a * tau3 * tau3), sg * (vc - a * tau3), -sg * a
    return x1, 0.0, 0.0


@njit
def shaped_reference(C, R, RT, RV, t):
    """The load reference the controller tracks: (x3r, v3r, a3r, raw x3d)."""
    x, v, a, side = load_reference(R, RT, RV, t, _bool(False))
    if not _profiled(C, R):
        return x, v, a, x
    n = int(R[R_NLEVELS])
    i = _level_index(t, RT, n)
    prev = R[R_X3D0] if i == 0 else RV[i - 1]
    t0 = 0.0 if i == 0 else RT[i]
    acc = C[PR_AREF]
    if int(R[R_KIND]) == P2P:
        # in the move's own transition T where the torque allows: without friction the profile
        # lasts T for a = 4 D / (T^2 - t_c^2)
        T = R[R_TRANSITION]
        tc = C[PR_TC]
        D = abs(RV[i] - prev)
        if T > tc and D > 0.0:
            acc = min(acc, 4.0 * D / (T * T - tc * tc))
    xr, vr, ar = rest_to_rest(prev, RV[i], t - t0, acc, C[PR_TC], C[PR_CDAMP], C[PR_CFRIC])
    return xr, vr, ar, x


@njit
def _profiled(C, R):
    """True if the reference is shaped into rest-to-rest profiles: steps with ``step_profile`` on,
    point-to-point moves too where the design says so (PR_PROFILE = 2)."""
    kind = int(R[R_KIND])
    prof = C[PR_PROFILE]
    return prof != 0.0 and (kind == STEPS or (kind == P2P and prof == 2.0))
