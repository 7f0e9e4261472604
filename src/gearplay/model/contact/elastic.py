"""The ``elastic`` contact model: a compliant mesh that never pulls (Nordin, Galic & Gutman 1997, the paper's
ref. [1]; Modelica ``ElastoBacklash2``).

The load-side deflection beyond the dead zone on flank sigma (+1: the motor drives the load
forward, -1: backwards) is::

    d_sigma = sigma (theta_m / N - theta_l) - beta / N        [rad, load side]

(beta is the motor-side half play of eq 1, so beta/N on the load side). The mesh torque on the load,
k and c on the load side (as a gearbox data sheet gives the torsional rigidity)::

    T_e = sigma max(0, k d + c d')   if d = d_sigma > 0,   else 0,

and the motor gets -T_e / N (eq 2 with T_g = T_e). The spring-damper never pulls: the teeth separate
when k d + c d' reaches zero, before d does (with c > 0). The mode is sigma while k d + c d' > 0 and
d > 0 (engaged on flank sigma), FREE otherwise. Both are decided by one continuous function per
flank::

    g_sigma = min(k d, k d + c d')   engaged  <=>  g_sigma > 0

(d < 0: g = k d < 0; d > 0: g has the sign of k d + c d'). Engagement (g_sigma crossing to > 0, at
d = 0 with d' > 0) is recorded as an ``impact`` with its relative speed v = omega_m - N omega_l
[motor side] and zero energy lost (the damper dissipates during the contact); release as
``separation``. Engaged, the plant is linear (each body with its friction,
:mod:`gearplay.model.friction`)::

    J_m omega_m' = u - B_m omega_m - f_m - [k (theta_m/N - theta_l) - sigma k beta/N + c (omega_m/N - omega_l)] / N
    J_l omega_l' = k (theta_m/N - theta_l) - sigma k beta/N + c (omega_m/N - omega_l) - B_l omega_l - f_l - T_L

Linear modes: 0..3 free, 4..7 engaged, each + 2 (motor stuck) + (load stuck); the engaged ones are
coupled (propagated by a matrix exponential). Converges to the rigid model as k grows
(docs/realistic-plant.md).
"""

from __future__ import annotations

import math

from gearplay._jit import _bool, _i64, njit
from gearplay.layout import (
    D_OFFSET,
    EK_ENGAGE,
    EK_RELEASE,
    EVT_CONTACT,
    EVT_IMPACT,
    EVT_SEPARATION,
    FREE,
    LK_AXES,
    LK_COUPLED,
    P_BETA,
    P_BL,
    P_BM,
    P_CMESH,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_KMESH,
    P_N,
)
from gearplay.model.disturbance import load_torque
from gearplay.model.friction import body_event_g, body_events, friction_levels
from gearplay.model.modes import (
    bodies_after,
    body_accelerations,
    body_reset,
    free_torques,
    has_friction,
    record,
    resolve_bodies,
    sgn,
)

N_LM = 8  # free (4: motor stuck x load stuck), engaged (4)


@njit
def deflection(P, x, sigma):
    """(d, d'): load-side deflection beyond the dead zone on flank sigma and its rate."""
    N = P[P_N]
    d = sigma * (x[0] / N - x[2]) - P[P_BETA] / N
    dd = sigma * (x[1] / N - x[3])
    return d, dd


@njit
def mesh_force(P, x, sigma):
    """k d + c d' on flank sigma (unclamped) [N m]."""
    d, dd = deflection(P, x, sigma)
    return P[P_KMESH] * d + P[P_CMESH] * dd


@njit
def g_engage(P, x, sigma):
    """min(k d, k d + c d'): > 0 iff the mesh is engaged on flank sigma."""
    d, dd = deflection(P, x, sigma)
    kd = P[P_KMESH] * d
    f = kd + P[P_CMESH] * dd
    return min(kd, f)


@njit
def applied_torques(P, TL, x, u, mode):
    """(T_app,m, T_app,l): the torques on each body without its friction (FREE or engaged)."""
    tm, tl = free_torques(P, TL, x, u)
    if mode != FREE:
        te = mode * mesh_force(P, x, mode)
        tm -= te / P[P_N]
        tl += te
    return tm, tl


@njit
def linear_mode(P, mode, dm, dl, aux):
    sm = 1 if (dm == 0 and P[P_FSM] > 0.0) else 0
    sl = 1 if (dl == 0 and P[P_FSL] > 0.0) else 0
    return (0 if mode == FREE else 4) + 2 * sm + sl


@njit
def mode_matrix(P, lm, A, E, b):
    """A, E, b of linear mode ``lm`` (see :func:`gearplay.model.contact.pair.mode_matrix`)."""
    N = P[P_N]
    Jm = P[P_JM]
    Jl = P[P_JL]
    engaged = lm >= 4
    sm = (lm // 2) % 2 == 1
    sl = lm % 2 == 1
    A[:, :] = 0.0
    E[:] = 0.0
    b[:] = 0.0
    k = P[P_KMESH] if engaged else 0.0
    c = P[P_CMESH] if engaged else 0.0
    if not sm:
        A[0, 1] = 1.0
        A[1, 0] = -k / (N * N * Jm)
        A[1, 1] = (-P[P_BM] - c / (N * N)) / Jm
        A[1, 2] = k / (N * Jm)
        A[1, 3] = c / (N * Jm)
        b[1] = 1.0 / Jm
    if not sl:
        A[2, 3] = 1.0
        A[3, 0] = k / (N * Jl)
        A[3, 1] = c / (N * Jl)
        A[3, 2] = -k / Jl
        A[3, 3] = (-P[P_BL] - c) / Jl
        E[3] = -1.0 / Jl
    return LK_COUPLED if engaged else LK_AXES


@njit
def forcing(P, D, x, u, mode, dm, dl, lm, g):
    """The constant forcing g of a step (input, friction held at the speeds of x, preload, T_L offset)."""
    N = P[P_N]
    fm, fl = friction_levels(P, x)
    g[:] = 0.0
    pre = mode * P[P_KMESH] * P[P_BETA] / N if lm >= 4 else 0.0  # sigma k beta / N
    if (lm // 2) % 2 == 0:
        g[1] = (u - dm * fm + pre / N) / P[P_JM]
    if lm % 2 == 0:
        g[3] = (-pre - dl * fl - D[D_OFFSET]) / P[P_JL]


@njit
def accelerations(P, TL, x, u, mode, dm, dl):
    tm, tl = applied_torques(P, TL, x, u, mode)
    return body_accelerations(P, x, tm, tl, dm, dl)


@njit
def project(P, x, mode):
    return None


@njit
def active_events(P, mode, dm, dl, aux, kinds, sigmas):
    n = 0
    if mode == FREE:
        for sg in (1, -1):
            kinds[n] = EK_ENGAGE
            sigmas[n] = sg
            n += 1
    else:
        kinds[n] = EK_RELEASE
        sigmas[n] = mode
        n += 1
    return body_events(P, mode, dm, dl, kinds, sigmas, n)


@njit
def event_g(kind, sigma, P, TL, dTL, x, am, al, u, mode, dm, dl):
    """(g, dg/dt) of event function ``kind``: engagement / release (with a rounding guard) or a body's friction."""
    N = P[P_N]
    if kind == EK_ENGAGE or kind == EK_RELEASE:
        k = P[P_KMESH]
        c = P[P_CMESH]
        d, dd = deflection(P, x, sigma)
        ddd = sigma * (am / N - al)
        kd = k * d
        f = kd + c * dd
        tol = 4e-16 * (abs(k * x[0] / N) + abs(k * x[2]) + k * P[P_BETA] / N + abs(c * dd)) + 1e-300
        if f < kd:
            g, dg = f, k * dd + c * ddd
        else:
            g, dg = kd, k * dd
        if kind == EK_RELEASE:
            return -g - tol, -dg
        return g - tol, dg
    tm, tl = applied_torques(P, TL, x, u, mode)
    dte = 0.0
    if mode != FREE:
        d, dd = deflection(P, x, mode)
        dte = mode * (P[P_KMESH] * dd + P[P_CMESH] * mode * (am / N - al))
    return body_event_g(kind, P, x, am, al, dm, dl, u, TL, tm, tl, -dte / N - P[P_BM] * am,
                        dte - P[P_BL] * al - dTL)


@njit
def located_g(kind, sigma, P, x):
    """No relocation: events are placed where their guarded functions cross (see the rigid model's)."""
    return math.nan


@njit
def reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    TL, _ = load_torque(D, t)
    if kind == EK_ENGAGE:
        n_ev = record(EV, n_ev, t, _i64(EVT_IMPACT), sigma, x[1] - P[P_N] * x[3], 0.0, _bool(False))
        n_ev = record(EV, n_ev, t, _i64(EVT_CONTACT), sigma, 0.0, 0.0, _bool(False))
        return sigma, dm, dl, aux, n_ev
    if kind == EK_RELEASE:
        n_ev = record(EV, n_ev, t, _i64(EVT_SEPARATION), mode, 0.0, 0.0, _bool(False))
        return FREE, dm, dl, aux, n_ev
    tm, tl = applied_torques(P, TL, x, u, mode)
    dm2, dl2, n_ev = body_reset(kind, P, t, x, tm, tl, dm, dl, EV, n_ev)
    return mode, dm2, dl2, aux, n_ev


@njit
def initial(P, D, t, x, u):
    TL, _ = load_torque(D, t)
    dm = sgn(x[1])
    dl = sgn(x[3])
    mode = FREE
    for sg in (1, -1):
        if g_engage(P, x, sg) > 0.0:
            mode = sg
    if has_friction(P):
        tm, tl = applied_torques(P, TL, x, u, mode)
        dm, dl = resolve_bodies(P, x, tm, tl, dm, dl)
    return mode, dm, dl, 0


@njit
def sample_start(P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    if not has_friction(P) or (dm != 0 and dl != 0):
        return mode, dm, dl, aux, n_ev
    TL, _ = load_torque(D, t)
    tm, tl = applied_torques(P, TL, x, u, mode)
    dm, dl, n_ev = bodies_after(P, t, x, tm, tl, dm, dl, EV, n_ev)
    return mode, dm, dl, aux, n_ev


@njit
def bound_consts(P, D):
    return (0.0,)


@njit
def no_event(K, mode, dm, dl, aux, tau, x, u, TL):
    """No a-priori bound: the driver checks the event functions at the ends of the step instead."""
    return False
