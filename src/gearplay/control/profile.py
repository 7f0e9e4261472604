"""The rest-to-rest reference profile that hybrid-smc (and pid) track instead of a raw step or move.

A step of height D (or a point-to-point move whose planned coast is long against it) is replaced by
accelerate / coast / decelerate: acceleration +-a [rad/s^2, load side] for t_1 = v_p / a, a coast of
t_c [s] (one planned crossing of the play: the flank change happens while the load needs no torque)
at the deceleration a_c = (B_l / J_l) v_p + F_c,l / J_l the load's own damping and Coulomb friction
give it (for a step, plus ``C[PR_CPUSH]`` = N p_h / J_l where hybrid-smc keeps a push p_h on the braking flank
through the coast: measured feedback, :func:`gearplay.control.hybrid_plans.coast_push`), then deceleration
-a to rest at the target. The peak speed v_p solves

    D = v_p^2 / (2 a) + v_p t_c - a_c t_c^2 / 2 + v_c^2 / (2 a),   v_c = v_p - a_c t_c

(docs/hybrid-smc.md, item 5 of the module docstring of :mod:`gearplay.control.hybrid_smc`). The
parameters live in the shared step-profile block ``C[PR_*]`` of :mod:`gearplay.layout`, filled by
each kind that shapes its reference. The first level's profile starts ``C[PR_D0]`` after t = 0
(hybrid-smc with measured feedback: the planned crossing from the initial gap to the first step's
driving flank, :func:`gearplay.control.hybrid_design.plan_start_delay`; 0 otherwise). The metrics
still compare the load with the raw reference.

**Start-up catch-up** (:func:`plan_catch_up`, :func:`catch_up`). A reference that starts moving at
speed V while the drive rests (the sine of Test 1) is ahead of the load by E = V t_c, at the speed
difference Edot ~ V, when the motor has crossed the play and the teeth meet (t_c). Tracked as it is,
the contact law overtakes the reference and must then brake the load back onto it faster than the
load's friction does: with the gear torque near zero, or across the play. From t_c on the
reference is offset instead, by -sgn(V) e(tau) (tau = t - t_c), a lag e that starts at (E, Edot) and
ends at (0, 0):

    e'' = -a   for tau < t_1 = (Edot + u_p) / a        (the load catches up at the acceleration a)
    e'' = +d   for tau - t_1 < u_p / d                  (then falls back onto the reference at d)
    u_p^2 (1 / (2 a) + 1 / (2 d)) = E + Edot^2 / (2 a)

with d below the deceleration the load's own friction and damping give it, (F_c,l + B_l V) / J_l,
so that the gear torque stays on the driving flank throughout (no coast at zero torque, no
crossing to brake).
"""

from __future__ import annotations

import math

from gearplay._jit import _bool, njit
from gearplay.layout import (PR_AREF, PR_CDAMP, PR_CFRIC, PR_CPUSH, PR_D0, PR_PROFILE, PR_SUA, PR_SUD, PR_SUTMAX, PR_SUV0, PR_SUX0, PR_TC,
                             R_KIND, R_NLEVELS, R_TRANSITION, R_X3D0)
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
    tau = t - t0
    if i == 0:
        tau -= C[PR_D0]  # the first level waits for the crossing to its driving flank
    afric = C[PR_CFRIC]
    if int(R[R_KIND]) == STEPS:
        afric += C[PR_CPUSH]  # a step's coast keeps hybrid-smc's push on the braking flank (a move's: none)
    xr, vr, ar = rest_to_rest(prev, RV[i], tau, acc, C[PR_TC], C[PR_CDAMP], afric)
    return xr, vr, ar, x


@njit
def _profiled(C, R):
    """True if the reference is shaped into rest-to-rest profiles: steps with ``step_profile`` on,
    point-to-point moves too where the design says so (PR_PROFILE = 2)."""
    kind = int(R[R_KIND])
    prof = C[PR_PROFILE]
    return prof != 0.0 and (kind == STEPS or (kind == P2P and prof == 2.0))


@njit
def plan_catch_up(E, Ed, a, d):
    """Overspeed u_p [rad/s] of the catch-up from the lag E [rad] at the speed difference Ed [rad/s]
    (both along the reference's motion), or 0 if the load is not behind it (module docstring)."""
    if not (a > 0.0 and d > 0.0):
        return 0.0
    tot = E + Ed * Ed / (2.0 * a)
    if tot <= 0.0:
        return 0.0
    up = math.sqrt(tot / (0.5 / a + 0.5 / d))
    if Ed < -up or E < 0.0:
        return 0.0
    return up


@njit
def catch_up(tau, E, Ed, up, a, d):
    """(e, e', e'', active): the catch-up's lag at tau [s] since it began (:func:`plan_catch_up`)."""
    t1 = (Ed + up) / a
    if tau < t1:
        return E + Ed * tau - 0.5 * a * tau * tau, Ed - a * tau, -a, True
    tau2 = tau - t1
    if tau2 >= up / d:
        return 0.0, 0.0, 0.0, False
    e1 = E + (Ed * Ed - up * up) / (2.0 * a)
    return e1 - up * tau2 + 0.5 * d * tau2 * tau2, d * tau2 - up, d, True


@njit
def caught_up(C, CS, t, x3r, v3r, a3r, k_t, k_e, k_ed, k_up):
    """(x3r, v3r, a3r) offset by the start-up catch-up begun at ``CS[k_t]`` >= 0 (module docstring)."""
    e, ed, edd, active = catch_up(t - CS[k_t], CS[k_e], CS[k_ed], CS[k_up], C[PR_SUA], C[PR_SUD])
    if not active:
        return x3r, v3r, a3r
    sg = 1.0 if C[PR_SUV0] > 0.0 else -1.0
    return x3r - sg * e, v3r - sg * ed, a3r - sg * edd


@njit
def start_catch_up(C, CS, t, x, on, k_on, k_t, k_e, k_ed, k_up):
    """Begin the catch-up at the first contact on the driving flank (``on`` now and ``CS[k_on]`` one sample
    before), from the lag and speed difference there; mark it over (``CS[k_t] = -2``) when it ends, or if
    no contact came before ``C[PR_SUTMAX]``. ``CS[k_t]`` = -1: waiting."""
    tc = CS[k_t]
    if tc >= 0.0:
        if not catch_up(t - tc, CS[k_e], CS[k_ed], CS[k_up], C[PR_SUA], C[PR_SUD])[3]:
            CS[k_t] = -2.0
        return
    if tc != -1.0:
        return
    v0 = C[PR_SUV0]
    sg = 1.0 if v0 > 0.0 else -1.0
    if t > C[PR_SUTMAX]:
        CS[k_t] = -2.0
    elif on == sg and CS[k_on] == sg:
        E = sg * (C[PR_SUX0] + v0 * t - x[2])  # the sine is x0 + V t to within 1e-4 rad until PR_SUTMAX
        Ed = sg * (v0 - x[3])
        up = plan_catch_up(E, Ed, C[PR_SUA], C[PR_SUD])
        if up > 0.0:
            CS[k_t] = t
            CS[k_e] = E
            CS[k_ed] = Ed
            CS[k_up] = up
        else:
            CS[k_t] = -2.0
