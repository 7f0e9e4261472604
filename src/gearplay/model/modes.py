"""What every contact model shares: the mode state, the two free bodies, the rigid pair, the impact map.

State x = (theta_m, omega_m, theta_l, omega_l) [rad, rad/s, rad, rad/s]; input T_m = u [N m];
load torque T_L(t) [N m] (:mod:`gearplay.model.disturbance`). Gap delta = theta_m - N theta_l
[rad, motor side]; the flanks are at delta = +beta (the motor drives the load forward) and -beta.

Mode state (one encoding for every contact model and engine): four ints (mode, dm, dl, aux), mode
FREE = 0 in the gap or sigma = +1 / -1 in contact with (or engaged on) flank sigma; dm, dl the
bodies' friction directions (:mod:`gearplay.model.friction`; a rigid pair's direction in both); aux
a contact model's own flag. Event kinds ``EK_*`` and the linear-mode kinds ``LK_*``:
:mod:`gearplay.layout`.

Free bodies (backlash mode, eq 14 with the sign typo of eqs 11/12 corrected; docs/errata.md)::

    J_m domega_m/dt = u - B_m omega_m - d_m F_m,     J_l domega_l/dt = -B_l omega_l - T_L - d_l F_l

Rigid pair on flank sigma (contact mode, eqs 5-6; theta_l = (theta_m - sigma beta)/N)::

    J = J_m + J_l / N^2,  B = B_m + B_l / N^2,  J domega_m/dt = u - B omega_m - T_L / N - d (F_m + F_l / N)

with the gear torque on the load (eq 3, with the load's friction) T_g = J_l a / N + B_l omega_l + T_L
+ d F_l. Stuck (d = 0), the gear torque y and the two friction torques are statically undetermined:
the pair stays stuck as long as some y satisfies both bodies' balance, both friction limits and a
compressive mesh::

    y in [N (u - F_s,m), N (u + F_s,m)] and y in [T_L - F_s,l, T_L + F_s,l] and sigma y >= 0

(:func:`pair_break_g`, :func:`resolve_pair`).

Impact (re-contact at relative speed v = omega_m - N omega_l)::

    mu = J_m (J_l/N^2) / J,  v' = -e v  (Newton restitution),  J_m omega_m + (J_l/N^2)(N omega_l) kept,
    energy lost = 1/2 mu (1 - e^2) v^2;  below ``stick_velocity`` the impact is plastic (e = 0).
"""

from __future__ import annotations

from gearplay._jit import _bool, _i64, njit
from gearplay.layout import (
    EK_BREAK_M,
    EK_STOP_M,
    EV_BOUNCED,
    EV_ELOSS,
    EV_SIDE,
    EV_T,
    EV_TYPE,
    EV_VREL,
    EVT_FLIP,
    EVT_SEPARATION,
    EVT_SLIP,
    EVT_STICK,
    FREE,
    P_BETA,
    P_BL,
    P_BM,
    P_E,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_N,
    P_VSTICK,
)
from gearplay.model.disturbance import load_torque
from gearplay.model.friction import TOL_SPEED_R, friction_levels, resolve_body

__all__ = ["sgn", "record", "stick_record", "free_torques", "body_accelerations", "resolve_bodies", "pair_inertia",
           "pair_accel", "pair_gear_torque", "pair_break_g", "break_gap", "resolve_pair", "impact", "has_friction",
           "body_reset", "bodies_after", "pair_after", "on_flank", "BOUND_SAFETY", "speed_kept", "free_body_bound",
           "gap_kept"]


@njit
def sgn(v):
    """-1, 0, +1 as an int."""
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


@njit
def has_friction(P):
    return P[P_FSM] > 0.0 or P[P_FSL] > 0.0


@njit
def record(EV, n_ev, t, typ, side, vrel, eloss, bounced):
    """Append one event row (``EV_*`` columns) if there is room; returns the new count."""
    if n_ev < EV.shape[0]:
        EV[n_ev, EV_T] = t
        EV[n_ev, EV_TYPE] = typ
        EV[n_ev, EV_SIDE] = side
        EV[n_ev, EV_VREL] = vrel
        EV[n_ev, EV_ELOSS] = eloss
        EV[n_ev, EV_BOUNCED] = 1.0 if bounced else 0.0
    return n_ev + 1


@njit
def stick_record(EV, n_ev, t, side, torque, before, after):
    """Record a stick (direction -> 0) or a breakaway (0 -> direction) of ``side`` (1 motor, -1 load, 2 pair)."""
    if before != 0 and after == 0:
        return record(EV, n_ev, t, _i64(EVT_STICK), side, torque, 0.0, _bool(False))
    if before == 0 and after != 0:
        return record(EV, n_ev, t, _i64(EVT_SLIP), side, torque, 0.0, _bool(False))
    return n_ev


# ----------------------------------------------------------------------------
# the free bodies
# ----------------------------------------------------------------------------
@njit
def free_torques(P, TL, x, u):
    """(T_app,m, T_app,l) of the free bodies: u - B_m omega_m and -B_l omega_l - T_L (no friction)."""
    return u - P[P_BM] * x[1], -P[P_BL] * x[3] - TL


@njit
def body_accelerations(P, x, tm, tl, dm, dl):
    """(omega_m', omega_l') of two bodies under applied torques tm, tl and their friction; stuck: 0."""
    fm, fl = friction_levels(P, x)
    am = 0.0 if dm == 0 else (tm - dm * fm) / P[P_JM]
    al = 0.0 if dl == 0 else (tl - dl * fl) / P[P_JL]
    if P[P_FSM] == 0.0:
        am = tm / P[P_JM]
    if P[P_FSL] == 0.0:
        al = tl / P[P_JL]
    return am, al


@njit
def resolve_bodies(P, x, tm, tl, dm, dl):
    """Directions of both bodies (:func:`gearplay.model.friction.resolve_body`); a stuck body gets omega = 0."""
    dm = resolve_body(tm, P[P_FSM], x[1], dm)
    dl = resolve_body(tl, P[P_FSL], x[3], dl)
    if dm == 0:
        x[1] = 0.0
    if dl == 0:
        x[3] = 0.0
    return dm, dl


@njit
def body_reset(kind, P, t, x, tm, tl, dm, dl, EV, n_ev):
    """The reset of a body's friction event (stop or breakaway) under applied torques tm, tl:
    (dm, dl, n_ev), the body at rest resolved anew (:func:`gearplay.model.friction.resolve_body`)."""
    if kind == EK_STOP_M or kind == EK_BREAK_M:
        x[1] = 0.0
        dm2 = resolve_body(tm, P[P_FSM], 0.0, 0)
        return dm2, dl, stick_record(EV, n_ev, t, 1, tm, dm, dm2)
    x[3] = 0.0
    dl2 = resolve_body(tl, P[P_FSL], 0.0, 0)
    return dm, dl2, stick_record(EV, n_ev, t, -1, tl, dl, dl2)


@njit
def bodies_after(P, t, x, tm, tl, dm, dl, EV, n_ev):
    """Resolve both bodies under applied torques tm, tl, recording sticks and breakaways."""
    dm2, dl2 = resolve_bodies(P, x, tm, tl, dm, dl)
    if P[P_FSM] > 0.0:
        n_ev = stick_record(EV, n_ev, t, 1, tm, dm, dm2)
    if P[P_FSL] > 0.0:
        n_ev = stick_record(EV, n_ev, t, -1, tl, dl, dl2)
    return dm2, dl2, n_ev


# ----------------------------------------------------------------------------
# the rigid pair
# ----------------------------------------------------------------------------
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
def pair_break_g(P, TL, u, sigma):
    """lo - hi of the admissible gear torques of the stuck pair on flank sigma (> 0: it breaks).

    y in [N (u - F_s,m), N (u + F_s,m)] (motor balance), [T_L - F_s,l, T_L + F_s,l]
    (load balance) and sigma y >= 0 (the mesh does not pull).
    """
    return break_gap(P[P_N], P[P_FSM], P[P_FSL], TL, u, sigma)


@njit
def break_gap(N, Fsm, Fsl, TL, u, sigma):
    """:func:`pair_break_g` from the gear ratio and the breakaway levels (the no-event bound's constants)."""
    lo = max(N * (u - Fsm), TL - Fsl)
    hi = min(N * (u + Fsm), TL + Fsl)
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
    s = sgn(net)
    if s != 0 and abs(net) > P[P_FSM] + P[P_FSL] / P[P_N]:
        if sigma * pair_gear_torque(P, TL, x, u, s) >= 0.0 and s * pair_accel(P, TL, x, u, s) > 0.0:
            return True, s
    return False, 0


@njit
def resolve_pair(P, TL, x, u, sigma, pushes):
    """(mode, dm, dl) of the pair on flank sigma at zero speed (rigid or paper contact).

    Stuck if an admissible gear torque exists (:func:`pair_break_g` <= 0); else it slips on
    together in the direction s of its net torque u - T_L/N if that motion breaks both frictions
    free and keeps the mesh compressive (sigma T_g >= 0); else the teeth separate and each body is
    resolved on its own (:func:`resolve_bodies`), provided they do not push into each other; if
    they would (and ``pushes``: the rigid model; the paper rule lets the teeth part whenever no gear
    torque holds them), the pair slips together in the direction of its net torque.

    Without play (beta = 0) there is no gap to separate into: teeth that leave flank sigma are on
    flank -sigma at once, and the pair is resolved there (the returned mode is then -sigma, a
    flank change). One of the two flanks always holds the pair or carries it slipping together:
    without the sign condition the admissible gear torques are empty only when |u - T_L/N|
    exceeds F_s,m + F_s,l/N, and then the pair slips in the direction of its net torque on the
    flank its gear torque presses.
    """
    N = P[P_N]
    x[1] = 0.0
    x[3] = 0.0
    x[2] = (x[0] - sigma * P[P_BETA]) / N
    held, dp = _pair_holds(P, TL, x, u, sigma)
    if held:
        return sigma, dp, dp
    no_gap = P[P_BETA] == 0.0
    if no_gap:
        held, dp = _pair_holds(P, TL, x, u, -sigma)
        if held:
            return -sigma, dp, dp
    s = sgn(u - TL / N)
    tm, tl = free_torques(P, TL, x, u)
    dm, dl = resolve_bodies(P, x, tm, tl, 0, 0)
    am, al = body_accelerations(P, x, tm, tl, dm, dl)
    if no_gap or (pushes and sigma * (am - N * al) > 0.0):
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
def pair_after(P, D, t, x, u, sigma, dp, pushes, EV, n_ev):
    """Resolve the pair on flank sigma at zero speed (:func:`resolve_pair`), recording what happens;
    returns (mode, dm, dl, n_ev)."""
    TL, _ = load_torque(D, t)
    mode, dm, dl = resolve_pair(P, TL, x, u, sigma, pushes)
    if mode == -sigma:  # no play: the pair left flank sigma for flank -sigma
        n_ev = record(EV, n_ev, t, _i64(EVT_FLIP), mode, 0.0, 0.0, _bool(False))
        return mode, dm, dl, stick_record(EV, n_ev, t, 2, u - TL / P[P_N], dp, dm)
    if mode == FREE:
        n_ev = record(EV, n_ev, t, _i64(EVT_SEPARATION), sigma, 0.0, 0.0, _bool(False))
        tm, tl = free_torques(P, TL, x, u)  # the teeth parted: each body that moves broke away
        n_ev = stick_record(EV, n_ev, t, 1, tm, 0, dm)
        n_ev = stick_record(EV, n_ev, t, -1, tl, 0, dl)
        return mode, dm, dl, n_ev
    n_ev = stick_record(EV, n_ev, t, 2, u - TL / P[P_N], dp, dm)
    return mode, dm, dl, n_ev


@njit
def on_flank(P, x, sigma):
    """Put the load exactly where the rigid pair on flank sigma holds it: theta_l = (theta_m - sigma beta)/N,
    omega_l = omega_m / N."""
    N = P[P_N]
    x[2] = (x[0] - sigma * P[P_BETA]) / N
    x[3] = x[1] / N


@njit
def impact(P, x, sigma):
    """Apply the impact map in place at flank sigma; returns (v_rel, energy_lost, bounced)."""
    N = P[P_N]
    m1 = P[P_JM]
    m2 = P[P_JL] / (N * N)
    v1 = x[1]
    v2 = N * x[3]
    vrel = v1 - v2
    mu = m1 * m2 / (m1 + m2)
    e = P[P_E]
    if e == 0.0 or abs(vrel) < P[P_VSTICK]:
        e = 0.0
    dv1 = (1.0 + e) * mu * vrel / m1
    dv2 = (1.0 + e) * mu * vrel / m2
    if e == 0.0:
        v = (m1 * v1 + m2 * v2) / (m1 + m2)
        x[1] = v
        x[3] = v / N
    else:
        x[1] = v1 - dv1
        x[3] = (v2 + dv2) / N
    x[2] = (x[0] - sigma * P[P_BETA]) / N
    return vrel, 0.5 * mu * (1.0 - e * e) * vrel * vrel, e > 0.0


# ----------------------------------------------------------------------------
# pieces of the contact models' a-priori bounds (``no_event``): can an event happen within tau?
# ----------------------------------------------------------------------------
#: relative margin of the no-event bounds over the rounding of a step
BOUND_SAFETY = 1e-12


@njit
def speed_kept(d, w, tau, a):
    """A moving body (direction d) keeps its direction over tau if |omega'| <= a: its stop event stays < 0."""
    return d * w - tau * a > BOUND_SAFETY * abs(w) + TOL_SPEED_R


@njit
def free_body_bound(d, w, T, F, B, iJ, Fs, tau):
    """(ok, a) of one free body over tau: a bounds |omega'| and ok says its friction event cannot fire.

    T bounds the applied torque without friction and damping, F the friction level, Fs its breakaway
    (0: no friction), d its direction (0: stuck). Stuck: a = 0, ok while T stays below F_s. Moving: the speed
    changes by at most tau (T + F) / J (damping only slows it), so a = (T + F + B (|omega_0| + tau (T + F) / J)) / J,
    and ok if it keeps its direction (:func:`speed_kept`).
    """
    if d == 0 and Fs > 0.0:
        return T < Fs * (1.0 - BOUND_SAFETY), 0.0
    f = T + F
    a = (f + B * (abs(w) + tau * f * iJ)) * iJ
    return (Fs <= 0.0 or speed_kept(d, w, tau, a)), a


@njit
def gap_kept(delta, v, M, half, tau, scale):
    """True if a gap delta (relative speed v, |relative acceleration| <= M) stays strictly within +-half over tau:
    sigma delta(t) <= sigma delta_0 + max(sigma v_0, 0) tau + M tau^2 / 2 on both sides (``scale``: the size of
    the positions behind delta, for the rounding margin)."""
    reach = 0.5 * M * tau * tau
    lim = half - BOUND_SAFETY * scale
    return delta + max(v, 0.0) * tau + reach < lim and -delta + max(-v, 0.0) * tau + reach < lim
