"""The realistic plant: an elastic mesh that never pulls and bearing friction with sticking.

Rules shared by every engine that runs a plant with ``contact = "elastic"`` or
friction (:mod:`gearplay.sim.realistic_loop`, the scipy reference engine). The
ideal plant (rigid or paper contact, viscous damping only) keeps its own
closed-form engine (:mod:`gearplay.model.plant`), untouched.

State x = (theta_m, omega_m, theta_l, omega_l); input T_m = u [N m]; load
torque T_L(t) [N m].

Elastic mesh (``contact = "elastic"``; Nordin, Galic & Gutman 1997, the
paper's ref. [1]; Modelica ``ElastoBacklash2``)
-----------------------------------------------------------------------------
The load-side deflection beyond the dead zone on flank sigma (+1: the motor
drives the load forward, -1: backwards) is::

    d_sigma = sigma (theta_m / N - theta_l) - beta / N        [rad, load side]

(beta is the motor-side half play of eq 1, so beta/N on the load side). The
mesh torque on the load, k and c on the load side (as a gearbox data sheet
gives the torsional rigidity)::

    T_e = sigma max(0, k d + c d')   if d = d_sigma > 0,   else 0,

and the motor gets -T_e / N (eq 2 with T_g = T_e). The spring-damper never
pulls: the teeth separate when k d + c d' reaches zero, before d does (with
c > 0). The mode variable is ``mode`` = sigma while k d + c d' > 0 and d > 0
(engaged on flank sigma), FREE otherwise. Both are decided by one continuous
function per flank::

    g_sigma = min(k d, k d + c d')   engaged  <=>  g_sigma > 0

(d < 0: g = k d < 0; d > 0: g has the sign of k d + c d'). Engagement
(g_sigma crossing to > 0, at d = 0 with d' > 0) is recorded as an ``impact``
with its relative speed v = omega_m - N omega_l [motor side] and zero energy
lost (the damper dissipates during the contact); release as ``separation``.
Engaged, the plant is linear::

    J_m omega_m' = u - B_m omega_m - f_m - [k (theta_m/N - theta_l) - sigma k beta/N + c (omega_m/N - omega_l)] / N
    J_l omega_l' = k (theta_m/N - theta_l) - sigma k beta/N + c (omega_m/N - omega_l) - B_l omega_l - f_l - T_L

Friction (Brandenburg 1987/89, Marton & Lantos 2009: the paper's refs [4], [5], [24])
-----------------------------------------------------------------------------------
Each body i has a kinetic level F_c,i, a breakaway level F_s,i >= F_c,i and an
optional Stribeck curve::

    F_i(v) = F_c,i + (F_s,i - F_c,i) exp(-(v / v_s)^2)     (v_s = 0: F_i = F_c,i)

Its *direction* dir_i is +1 / -1 while it slips (friction -dir_i F_i(omega_i))
or 0 while it sticks (omega_i = 0, theta_i held). With T_app,i the torque on
body i without its friction (input, viscous damping, mesh, load torque):

* a slipping body whose speed reaches zero sticks if |T_app,i| <= F_s,i, else
  it slips on in the direction of T_app,i (its speed changes sign);
* a sticking body breaks away when |T_app,i| exceeds F_s,i, in the direction
  of T_app,i.

In rigid (or paper) contact the two bodies move as one (eq 6) and stick or
slip together: stuck, the gear torque y on the load and the two friction
torques are statically undetermined, and the pair stays stuck as long as some
distribution satisfies both bodies' balance, both friction limits and a
compressive mesh (sigma y >= 0)::

    y in [N (u - F_s,m), N (u + F_s,m)] and y in [T_L - F_s,l, T_L + F_s,l] and sigma y >= 0.

When no y exists (:func:`pair_break_g` > 0) the pair slips on together if
that motion keeps the mesh compressive, else the teeth separate and each body
is resolved on its own (:func:`resolve_pair`). Without play (beta = 0, rigid
or paper contact) the teeth cannot separate: leaving flank sigma is arriving
on flank -sigma (a ``flank-change`` event), where the pair is resolved again. Slipping in contact, the gear
torque carries the load's friction: T_g = J_l a / N + B_l omega_l + T_L + f_l,
and the ``rigid`` exit rule (sigma T_g crossing zero) uses it. In ``paper``
contact the pair does not stick: it leaves contact when sigma omega_m reaches
zero (the paper's rule), and each body is then resolved on its own.

Every mode (FREE / engaged / pair, each body slipping or stuck) is linear
with a constant input between events (the Stribeck level is held at its value
at the start of each step: exact for Coulomb and static friction,
first order in the step for a Stribeck curve).
"""

from __future__ import annotations

import math

from gearplay._jit import njit
from gearplay.layout import (
    CONTACT_ELASTIC,
    CONTACT_PAPER,
    FREE,
    P_BETA,
    P_BL,
    P_BM,
    P_CMESH,
    P_CONTACT,
    P_FCL,
    P_FCM,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_KMESH,
    P_N,
    P_VSTR,
)

# event kinds of the realistic plant (the event functions of :func:`event_g`)
EK_CLOSE = 0  # rigid / paper: the gap closes on flank sigma (impact)
EK_ENGAGE = 1  # elastic: g_sigma = min(k d, k d + c d') crosses to > 0
EK_RELEASE = 2  # elastic engaged: -g_sigma crosses to > 0
EK_RIGID_EXIT = 3  # rigid pair: -sigma T_g crosses to > 0
EK_PAPER_EXIT = 4  # paper pair: -sigma omega_m crosses to > 0
EK_STOP_M = 5  # a slipping motor's speed crosses zero
EK_STOP_L = 6  # a slipping load's speed crosses zero
EK_STOP_PAIR = 7  # a slipping pair's speed crosses zero
EK_BREAK_M = 8  # a stuck motor: |T_app| - F_s crosses to > 0
EK_BREAK_L = 9  # a stuck load
EK_BREAK_PAIR = 10  # a stuck pair: no admissible gear torque any more
N_EK = 11

TOL_SPEED_R = 1e-13  # rad/s: a speed crossing smaller than this is rounding
TOL_TORQUE_R = 1e-14  # N m (relative to 1 + the torques involved)


@njit
def friction_level(Fc, Fs, vs, v):
    """Kinetic friction level F(v) [N m] (Stribeck curve when vs > 0)."""
    if vs > 0.0 and Fs > Fc:
        r = v / vs
        return Fc + (Fs - Fc) * math.exp(-r * r)
    return Fc


@njit
def friction_levels(P, x):
    """(F_m(omega_m), F_l(omega_l)): the kinetic levels of both bodies at state x."""
    vs = P[P_VSTR]
    return (friction_level(P[P_FCM], P[P_FSM], vs, x[1]),
            friction_level(P[P_FCL], P[P_FSL], vs, x[3]))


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
    """(T_app,m, T_app,l): the torques on each body without its friction (FREE or elastic engaged)."""
    N = P[P_N]
    tm = u - P[P_BM] * x[1]
    tl = -P[P_BL] * x[3] - TL
    if mode != FREE and P[P_CONTACT] == CONTACT_ELASTIC:
        te = mode * mesh_force(P, x, mode)
        tm -= te / N
        tl += te
    return tm, tl


@njit
def pair_inertia(P):
    """(J, B): the coupled drive seen from the motor (eq 5)."""
    N = P[P_N]
    return P[P_JM] + P[P_JL] / (N * N), P[P_BM] + P[P_BL] / (N * N)


@njit
def pair_accel(P, TL, x, u, dp):
    """omega_m' of the slipping pair (direction dp) in rigid contact (eq 6 with friction)."""
    N = P[P_N]
    J, B = pair_inertia(P)
    fm, fl = friction_levels(P, x)
    return (u - B * x[1] - TL / N - dp * (fm + fl / N)) / J


@njit
def pair_gear_torque(P, TL, x, u, dp):
    """T_g on the load while the pair slips in direction dp: J_l a/N + B_l omega_l + T_L + f_l."""
    N = P[P_N]
    _, fl = friction_levels(P, x)
    a = pair_accel(P, TL, x, u, dp)
    return P[P_JL] * a / N + P[P_BL] * x[1] / N + TL + dp * fl


@njit
def accelerations(P, TL, x, u, mode, dm, dl):
    """(omega_m', omega_l') in the current mode; a stuck body (dir 0) does not accelerate."""
    if mode != FREE and P[P_CONTACT] != CONTACT_ELASTIC:
        if dm == 0:
            return 0.0, 0.0
        a = pair_accel(P, TL, x, u, dm)
        return a, a / P[P_N]
    tm, tl = applied_torques(P, TL, x, u, mode)
    fm, fl = friction_levels(P, x)
    am = 0.0 if dm == 0 else (tm - dm * fm) / P[P_JM]
    al = 0.0 if dl == 0 else (tl - dl * fl) / P[P_JL]
    if P[P_FSM] == 0.0:
        am = tm / P[P_JM]
    if P[P_FSL] == 0.0:
        al = tl / P[P_JL]
    return am, al


@njit
def _sgn(v):
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


@njit
def resolve_body(T_app, Fs, w, d):
    """New direction of one body. A stuck body (d = 0) or one at exactly zero speed sticks if
    |T_app| <= F_s and moves in the direction of T_app otherwise; a moving body keeps sign(w)."""
    if Fs == 0.0:
        return 1 if d == 0 else d
    if d != 0 and w != 0.0:
        return _sgn(w)
    if abs(T_app) <= Fs:
        return 0
    return _sgn(T_app)


@njit
def resolve_bodies(P, TL, x, u, mode, dm, dl):
    """Directions of both bodies in FREE or elastic modes (see :func:`resolve_body`);
    a body that sticks gets omega = 0 exactly."""
    tm, tl = applied_torques(P, TL, x, u, mode)
    dm = resolve_body(tm, P[P_FSM], x[1], dm)
    dl = resolve_body(tl, P[P_FSL], x[3], dl)
    if dm == 0:
        x[1] = 0.0
    if dl == 0:
        x[3] = 0.0
    return dm, dl


@njit
def pair_break_g(P, TL, u, sigma):
    """lo - hi of the admissible gear torques of the stuck pair on flank sigma (> 0: it breaks).

    y in [N (u - F_s,m), N (u + F_s,m)] (motor balance), [T_L - F_s,l, T_L + F_s,l]
    (load balance) and sigma y >= 0 (the mesh does not pull).
    """
    N = P[P_N]
    lo = max(N * (u - P[P_FSM]), TL - P[P_FSL])
    hi = min(N * (u + P[P_FSM]), TL + P[P_FSL])
    if sigma > 0:
        lo = max(lo, 0.0)
    else:
        hi = min(hi, 0.0)
    return lo - hi


@njit
def _pair_holds(P, TL, x, u, sigma):
    """(holds, dp): the pair at rest on flank sigma stays there, stuck (dp = 0) or slipping together in
    direction dp; see :func:`resolve_pair`."""
    if pair_break_g(P, TL, u, sigma) <= 0.0:
        return True, 0
    net = u - TL / P[P_N]
    s = _sgn(net)
    if s != 0 and abs(net) > P[P_FSM] + P[P_FSL] / P[P_N]:
        if sigma * pair_gear_torque(P, TL, x, u, s) >= 0.0 and s * pair_accel(P, TL, x, u, s) > 0.0:
            return True, s
    return False, 0


@njit
def resolve_pair(P, TL, x, u, sigma):
    """(mode, dm, dl) of the pair on flank sigma at zero speed (rigid contact).

    Stuck if an admissible gear torque exists (:func:`pair_break_g` <= 0); else
    it slips on together in the direction s of its net torque u - T_L/N if that
    motion breaks both frictions free and keeps the mesh compressive
    (sigma T_g >= 0); else the teeth separate and each body is resolved on its
    own (:func:`resolve_bodies`), provided they do not push into each other;
    if they would, the pair slips together in the direction of its net torque.

    Without play (beta = 0) there is no gap to separate into: teeth that leave
    flank sigma are on flank -sigma at once, and the pair is resolved there
    (the returned mode is then -sigma, a flank change). One of the two flanks
    always holds the pair or carries it slipping together: without the sign
    condition the admissible gear torques are empty only when |u - T_L/N|
    exceeds F_s,m + F_s,l/N, and then the pair slips in the direction of its
    net torque on the flank its gear torque presses.
    """
    N = P[P_N]
    x[1] = 0.0
    x[3] = 0.0
    x[2] = (x[0] - sigma * P[P_BETA]) / N
    held, dp = _pair_holds(P, TL, x, u, sigma)
    if held:
        return sigma, dp, dp
    no_gap = P[P_BETA] == 0.0 and P[P_CONTACT] != CONTACT_ELASTIC
    if no_gap:
        held, dp = _pair_holds(P, TL, x, u, -sigma)
        if held:
            return -sigma, dp, dp
    s = _sgn(u - TL / N)
    dm, dl = resolve_bodies(P, TL, x, u, FREE, 0, 0)
    am, al = accelerations(P, TL, x, u, FREE, dm, dl)
    if no_gap or (P[P_CONTACT] != CONTACT_PAPER and sigma * (am - N * al) > 0.0):
        # no gear torque holds the pair, yet apart the bodies would push into each other: they
        # break away together in the direction of the net torque (the pair's static friction is
        # exceeded, the load's alone would not be); without play they cannot part at all
        x[1] = 0.0
        x[3] = 0.0
        if s != 0:
            return sigma, s, s
        return sigma, 0, 0
    return FREE, dm, dl


@njit
def enter_contact(P, TL, x, u, sigma):
    """(mode, dm, dl) after a plastic impact on flank sigma (the bodies move as one at omega_m).

    rigid: contact iff the coupled motion keeps the mesh compressive (sigma T_g >= 0);
    paper: contact iff sigma omega_m > 0 (section 3.3). At zero common speed: :func:`resolve_pair`.
    """
    w = x[1]
    if w == 0.0 and (P[P_FSM] > 0.0 or P[P_FSL] > 0.0):
        return resolve_pair(P, TL, x, u, sigma)
    s = _sgn(w)
    if s == 0:
        s = sigma
    if P[P_CONTACT] == CONTACT_PAPER:
        if sigma * w > 0.0:
            return sigma, s, s
    if sigma * pair_gear_torque(P, TL, x, u, s) >= 0.0:
        return sigma, s, s
    dm, dl = resolve_bodies(P, TL, x, u, FREE, s, s)
    return FREE, dm, dl


@njit
def event_g(kind, sigma, P, TL, dTL, x, am, al, u, mode, dm, dl):
    """(g, dg/dt) of event function ``kind`` (``EK_*``) at state x in the given mode.

    ``TL``, ``dTL``: the load torque and its rate at that time (the callers have them
    from the propagated sin/cos of the load torque: no trigonometry here); ``am``, ``al``:
    the accelerations there (:func:`accelerations`, once for all the event functions).

    An event is g crossing from <= 0 to > 0; each g carries a rounding guard, so
    that a restart exactly on a switching surface is not an event.
    """
    N = P[P_N]
    if kind == EK_CLOSE:
        tol = 8e-16 * (abs(x[0]) + N * abs(x[2]) + P[P_BETA]) + 1e-300
        return sigma * (x[0] - N * x[2]) - P[P_BETA] - tol, sigma * (x[1] - N * x[3])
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
    if kind == EK_PAPER_EXIT:
        return -sigma * x[1] - TOL_SPEED_R, -sigma * am
    if kind == EK_RIGID_EXIT:
        J, B = pair_inertia(P)
        tg = pair_gear_torque(P, TL, x, u, dm)
        add = (-B * am - dTL / N) / J
        dtg = P[P_JL] * add / N + P[P_BL] * am / N + dTL
        return -sigma * tg - TOL_TORQUE_R * (1.0 + abs(u) + abs(TL)), -sigma * dtg
    if kind == EK_STOP_M or kind == EK_STOP_PAIR:
        return -dm * x[1] - TOL_SPEED_R, -dm * am
    if kind == EK_STOP_L:
        return -dl * x[3] - TOL_SPEED_R, -dl * al
    if kind == EK_BREAK_PAIR:
        g = pair_break_g(P, TL, u, sigma)
        return g - TOL_TORQUE_R * (1.0 + abs(u) + abs(TL)), abs(dTL)
    # a stuck body: |T_app| - F_s
    tm, tl = applied_torques(P, TL, x, u, mode)
    dte = 0.0
    if mode != FREE and P[P_CONTACT] == CONTACT_ELASTIC:
        d, dd = deflection(P, x, mode)
        dte = mode * (P[P_KMESH] * dd + P[P_CMESH] * mode * (am / N - al))
    if kind == EK_BREAK_M:
        dtm = -dte / N - P[P_BM] * am
        s = 1.0 if tm >= 0.0 else -1.0
        return abs(tm) - P[P_FSM] - TOL_TORQUE_R * (1.0 + abs(u)), s * dtm
    dtl = dte - P[P_BL] * al - dTL
    s = 1.0 if tl >= 0.0 else -1.0
    return abs(tl) - P[P_FSL] - TOL_TORQUE_R * (1.0 + abs(TL)), s * dtl


@njit
def active_events(P, mode, dm, dl, kinds, sigmas):
    """Fill ``kinds``/``sigmas`` (length >= 4) with the event functions to watch; returns their count."""
    n = 0
    elastic = P[P_CONTACT] == CONTACT_ELASTIC
    fm = P[P_FSM] > 0.0
    fl = P[P_FSL] > 0.0
    if mode == FREE or elastic:
        if mode == FREE:
            if P[P_BETA] > 0.0 or elastic:
                for sg in (1, -1):
                    kinds[n] = EK_ENGAGE if elastic else EK_CLOSE
                    sigmas[n] = sg
                    n += 1
        else:
            kinds[n] = EK_RELEASE
            sigmas[n] = mode
            n += 1
        if fm:
            kinds[n] = EK_BREAK_M if dm == 0 else EK_STOP_M
            sigmas[n] = mode
            n += 1
        if fl:
            kinds[n] = EK_BREAK_L if dl == 0 else EK_STOP_L
            sigmas[n] = mode
            n += 1
        return n
    # rigid / paper pair on flank mode (a stuck pair, in either model, waits for its breakaway)
    if dm == 0 and (fm or fl):
        kinds[n] = EK_BREAK_PAIR
        sigmas[n] = mode
        return n + 1
    if P[P_CONTACT] == CONTACT_PAPER:
        kinds[n] = EK_PAPER_EXIT
        sigmas[n] = mode
        return n + 1
    kinds[n] = EK_RIGID_EXIT
    sigmas[n] = mode
    n += 1
    if fm or fl:
        kinds[n] = EK_STOP_PAIR
        sigmas[n] = mode
        n += 1
    return n
