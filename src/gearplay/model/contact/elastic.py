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
    D_AMP,
    D_OFFSET,
    D_W,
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
    P_FCL,
    P_FCM,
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
    BOUND_SAFETY,
    bodies_after,
    body_accelerations,
    body_reset,
    free_body_bound,
    free_torques,
    gap_kept,
    has_friction,
    record,
    resolve_bodies,
    sgn,
    speed_kept,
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
    """Constants of :func:`no_event`: N, beta / N, B_m, B_l, 1 / J_m, 1 / J_l, k, c, |A W| (the bound of
    |dT_L/dt|), each body's largest kinetic friction level and its breakaway level (0: no friction)."""
    fm = max(P[P_FCM], P[P_FSM], 0.0)
    fl = max(P[P_FCL], P[P_FSL], 0.0)
    return (P[P_N], P[P_BETA] / P[P_N], P[P_BM], P[P_BL], 1.0 / P[P_JM], 1.0 / P[P_JL], P[P_KMESH], P[P_CMESH],
            abs(D[D_AMP] * D[D_W]), fm, fl, P[P_FSM], P[P_FSL])


@njit
def _engaged_rates(K, T, TLb, dd0, tau, F, Wm, Wl, stuck_m, stuck_l):
    """(a_m, a_l, V, Delta f) of :func:`no_event`'s engaged bound, given the bounds F, W_m, W_l (a stuck body: 0)."""
    N, bN, Bm, Bl, iJm, iJl, k, c, AW, Fm, Fl, Fsm, Fsl = K
    am = 0.0 if stuck_m else (T + Bm * Wm + Fm + F / N) * iJm
    al = 0.0 if stuck_l else (F + Bl * Wl + Fl + TLb) * iJl
    arel = am / N + al
    V = abs(dd0) + tau * arel
    return am, al, V, tau * (k * V + c * arel)


@njit
def no_event(K, mode, dm, dl, aux, tau, x, u, TL):
    """True if no event function of the mode can cross zero in (0, tau] (the driver's fast path).

    Rigorous for the exact solution with held command u, the lag part q = x[4] decaying (the motor torque
    stays between u and u + q), |T_L(t) - T_L(0)| <= tau |A W|, the friction levels held at most F_m, F_l
    (``bound_consts``), all dampings >= 0; a relative margin ``BOUND_SAFETY`` covers the step's rounding.

    * Free: each moving body's speed changes by at most tau (T + F) / J (damping only slows it), so its
      acceleration is at most a = (T + F + B (|omega_0| + tau (T + F) / J)) / J (0 stuck); the relative
      acceleration of the gap delta = theta_m / N - theta_l is at most M = a_m / N + a_l, and no flank
      is reached if sigma delta_0 + max(sigma v_0, 0) tau + M tau^2 / 2 < beta / N for both sigma; a
      stuck body stays stuck if its applied torque stays below its breakaway level, a moving one keeps
      its direction if |omega_0| > tau a.
    * Engaged on sigma: with the mesh force f = k d + c d' (d the
      deflection) and bounds F of |f|, W_m, W_l of the speeds over tau, the accelerations are at most
      a_m = (T + B_m W_m + F_m + F / N) / J_m, a_l = (F + B_l W_l + F_l + |T_L|) / J_l, |d'| <= V =
      |d'_0| + tau (a_m / N + a_l), |f - f_0| <= Delta f = tau (k V + c (a_m / N + a_l)); the bounds are
      twice the increments that F = f_0, W = |omega_0| give, checked to contain their own image (so they
      hold over tau by continuity; a mesh stiff against the step, omega_n tau of order 1, fails the check).
      No release if d_0 - tau V > 0 and f_0 - Delta f > 0; a stuck body (acceleration 0) stays stuck if
      its applied torque at the start, moved by at most |q| + Delta f / N (motor) or Delta f + tau |A W|
      (load), stays below its breakaway level.
    """
    N, bN, Bm, Bl, iJm, iJl, k, c, AW, Fm, Fl, Fsm, Fsl = K
    wm = x[1]
    wl = x[3]
    q = x[4]
    T = max(abs(u), abs(u + q))
    TLb = abs(TL) + tau * AW
    stuck_m = dm == 0 and Fsm > 0.0
    stuck_l = dl == 0 and Fsl > 0.0
    delta = x[0] / N - x[2]
    v = wm / N - wl
    if mode == FREE:
        ok, am = free_body_bound(dm, wm, T, Fm, Bm, iJm, Fsm, tau)
        if not ok:
            return False
        ok, al = free_body_bound(dl, wl, TLb, Fl, Bl, iJl, Fsl, tau)
        return ok and gap_kept(delta, v, am / N + al, bN, tau, abs(x[0]) / N + abs(x[2]) + bN)
    sg = mode
    d0 = sg * delta - bN
    dd0 = sg * v
    f0 = k * d0 + c * dd0
    if not (d0 > 0.0 and f0 > 0.0):
        return False
    # bounds (F, W_m, W_l) of |f|, |omega_m|, |omega_l| over tau: twice the first increments, checked to contain
    # their own image (then they hold by continuity)
    am, al, V, df = _engaged_rates(K, T, TLb, dd0, tau, f0, abs(wm), abs(wl), stuck_m, stuck_l)
    F, Wm, Wl = f0 + 2.0 * df, abs(wm) + 2.0 * tau * am, abs(wl) + 2.0 * tau * al
    am, al, V, df = _engaged_rates(K, T, TLb, dd0, tau, F, Wm, Wl, stuck_m, stuck_l)
    if not (f0 + df <= F and abs(wm) + tau * am <= Wm and abs(wl) + tau * al <= Wl):
        return False
    if stuck_m:  # its applied torque T - sigma f / N stays below the breakaway level
        if not abs(u + q - sg * f0 / N) + abs(q) + df / N < Fsm * (1.0 - BOUND_SAFETY):
            return False
    elif Fsm > 0.0 and not speed_kept(dm, wm, tau, am):
        return False
    if stuck_l:  # and the load's, sigma f - T_L
        if not abs(sg * f0 - TL) + df + tau * AW < Fsl * (1.0 - BOUND_SAFETY):
            return False
    elif Fsl > 0.0 and not speed_kept(dl, wl, tau, al):
        return False
    scale = abs(x[0]) / N + abs(x[2]) + bN  # the positions behind d: its rounding
    return d0 - tau * V > BOUND_SAFETY * scale and f0 - df > BOUND_SAFETY * (k * scale + c * abs(dd0))
