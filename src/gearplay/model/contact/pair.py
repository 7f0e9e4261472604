"""The mode table of the rigid-teeth contact models (``rigid`` and the paper's rule ``paper``).

Both share the gap (two free bodies, :mod:`gearplay.model.modes`) and the rigid pair in contact;
the flanks are hard walls and re-contact is an impact (Newton restitution, plastic below
``stick_velocity``). They differ only in when a pair leaves its flank:

* ``rigid``: teeth cannot pull: contact on flank sigma lasts while sigma T_g >= 0 (the gear torque
  presses the flank), exit event -sigma T_g crossing zero (``EK_RIGID_EXIT``);
* ``paper`` (section 3.3, theta_m read as its derivative; docs/errata.md): contact lasts while
  sigma omega_m > 0 (``EK_PAPER_EXIT``); at omega_m = 0 the pair stays if the free motion would
  push the teeth through the wall (the wall holds), and then leaves only on the torque rule.
  ``aux`` = 1 while the pair leaves on speed, 0 while it leaves on torque. With friction the
  stuck pair does not hold by pushing: its teeth part whenever no gear torque holds them.

Linear modes (each a linear system under held input, :mod:`gearplay.sim.propagator`): 0..3 the
free bodies, 2 (motor stuck) + (load stuck); 4 the slipping pair, 5 the stuck pair.

Events (crossing to > 0): in the gap the closure on either flank, sigma delta - beta (with a
rounding guard of 8e-16 (|theta_m| + N |theta_l| + beta)), and each body's friction events; in
contact the exit rule, and with friction the pair's stop while it slips and its breakaway
(:func:`gearplay.model.modes.pair_break_g`) while it is stuck. Without play (beta = 0) there is no
gap: leaving a flank is a flank change.

The functions take ``paper`` (bool); :mod:`gearplay.model.contact.rigid` and
:mod:`gearplay.model.contact.paper` bind it.
"""

from __future__ import annotations

import math

from gearplay._jit import _bool, _i64, njit
from gearplay.layout import (
    D_AMP,
    D_W,
    EK_BREAK_PAIR,
    EK_CLOSE,
    EK_PAPER_EXIT,
    EK_RIGID_EXIT,
    EK_STOP_PAIR,
    EVT_CONTACT,
    EVT_FLIP,
    EVT_IMPACT,
    EVT_SEPARATION,
    EVT_STICK,
    FREE,
    LK_AXES,
    LK_PAIR,
    P_BETA,
    P_BL,
    P_BM,
    P_FCL,
    P_FCM,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_N,
    P_VSTR,
    D_OFFSET,
)
from gearplay.model.disturbance import load_torque
from gearplay.model.friction import TOL_SPEED_R, TOL_TORQUE_R, body_event_g, body_events, friction_levels
from gearplay.model.modes import (
    BOUND_SAFETY,
    bodies_after,
    body_accelerations,
    body_reset,
    break_gap,
    free_body_bound,
    free_torques,
    gap_kept,
    has_friction,
    impact,
    on_flank,
    pair_accel,
    pair_after,
    pair_break_g,
    pair_gear_torque,
    pair_inertia,
    record,
    resolve_bodies,
    resolve_pair,
    sgn,
    speed_kept,
)

N_LM = 6  # linear modes: free (4: motor stuck x load stuck), pair slipping, pair stuck
LM_PAIR, LM_PAIR_STUCK = 4, 5
TOL_TORQUE = 1e-15  # N m, relative to 1 + |T_m|: a gear torque crossing smaller than this is rounding


@njit
def linear_mode(P, mode, dm, dl, aux):
    """Index of the linear mode of a mode state."""
    if mode != FREE:
        return LM_PAIR_STUCK if (dm == 0 and has_friction(P)) else LM_PAIR
    sm = 1 if (dm == 0 and P[P_FSM] > 0.0) else 0
    sl = 1 if (dl == 0 and P[P_FSL] > 0.0) else 0
    return 2 * sm + sl


@njit
def mode_matrix(P, lm, A, E, b):
    """A (4 x 4), E (the coefficient of T_L) and b (of the motor torque) of linear mode ``lm``:
    x' = A x + g + E T_L(t) + b T_m. Returns how it is propagated (``LK_*``)."""
    N = P[P_N]
    A[:, :] = 0.0
    E[:] = 0.0
    b[:] = 0.0
    if lm >= LM_PAIR:
        if lm == LM_PAIR_STUCK:
            return LK_PAIR
        J, B = pair_inertia(P)
        A[0, 1] = 1.0
        A[1, 1] = -B / J
        A[2, 1] = 1.0 / N
        A[3, 1] = -B / (J * N)
        E[1] = -1.0 / (N * J)
        E[3] = -1.0 / (N * N * J)
        b[1] = 1.0 / J
        b[3] = 1.0 / (J * N)
        return LK_PAIR
    if (lm // 2) % 2 == 0:  # the motor slips
        A[0, 1] = 1.0
        A[1, 1] = -P[P_BM] / P[P_JM]
        b[1] = 1.0 / P[P_JM]
    if lm % 2 == 0:  # the load slips
        A[2, 3] = 1.0
        A[3, 3] = -P[P_BL] / P[P_JL]
        E[3] = -1.0 / P[P_JL]
    return LK_AXES


@njit
def forcing(P, D, x, u, mode, dm, dl, lm, g):
    """The constant forcing g of a step (input, friction held at the speeds of x, the T_L offset)."""
    N = P[P_N]
    fm, fl = friction_levels(P, x)
    off = D[D_OFFSET]
    g[:] = 0.0
    if lm >= LM_PAIR:
        if lm == LM_PAIR_STUCK:
            return
        J, _ = pair_inertia(P)
        a = (u - off / N - dm * (fm + fl / N)) / J
        g[1] = a
        g[3] = a / N
        return
    if (lm // 2) % 2 == 0:
        g[1] = (u - dm * fm) / P[P_JM]
    if lm % 2 == 0:
        g[3] = (-dl * fl - off) / P[P_JL]


@njit
def accelerations(P, TL, x, u, mode, dm, dl):
    """(omega_m', omega_l') in the current mode; a stuck body (or pair) does not accelerate."""
    if mode != FREE:
        if dm == 0 and has_friction(P):
            return 0.0, 0.0
        a = pair_accel(P, TL, x, u, dm)
        return a, a / P[P_N]
    tm, tl = free_torques(P, TL, x, u)
    return body_accelerations(P, x, tm, tl, dm, dl)


@njit
def project(P, x, mode):
    """The state as the mode holds it: in contact the load on the flank."""
    if mode != FREE:
        on_flank(P, x, mode)


@njit
def active_events(P, mode, dm, dl, aux, kinds, sigmas, paper):
    """Fill ``kinds``/``sigmas`` with the event functions to watch; returns their count."""
    n = 0
    if mode == FREE:
        if P[P_BETA] > 0.0:
            for sg in (1, -1):
                kinds[n] = EK_CLOSE
                sigmas[n] = sg
                n += 1
        return body_events(P, FREE, dm, dl, kinds, sigmas, n)
    sigmas[0] = mode
    fr = has_friction(P)
    if dm == 0 and fr:
        kinds[0] = EK_BREAK_PAIR
        return 1
    if paper and aux == 1:
        kinds[0] = EK_PAPER_EXIT
        return 1
    kinds[0] = EK_RIGID_EXIT
    if fr:
        kinds[1] = EK_STOP_PAIR
        sigmas[1] = mode
        return 2
    return 1


@njit
def event_g(kind, sigma, P, TL, dTL, x, am, al, u, mode, dm, dl):
    """(g, dg/dt) of event function ``kind`` at state x (``am``, ``al``: :func:`accelerations` there)."""
    N = P[P_N]
    if kind == EK_CLOSE:
        tol = 8e-16 * (abs(x[0]) + N * abs(x[2]) + P[P_BETA]) + 1e-300
        return sigma * (x[0] - N * x[2]) - P[P_BETA] - tol, sigma * (x[1] - N * x[3])
    if kind == EK_PAPER_EXIT:
        return -sigma * x[1] - TOL_SPEED_R, -sigma * am
    if kind == EK_RIGID_EXIT:
        J, B = pair_inertia(P)
        tg = pair_gear_torque(P, TL, x, u, dm)
        add = (-B * am - dTL / N) / J
        dtg = P[P_JL] * add / N + P[P_BL] * am / N + dTL
        return -sigma * tg - TOL_TORQUE * (1.0 + abs(u)), -sigma * dtg
    if kind == EK_STOP_PAIR:
        return -dm * x[1] - TOL_SPEED_R, -dm * am
    if kind == EK_BREAK_PAIR:
        return pair_break_g(P, TL, u, sigma) - TOL_TORQUE_R * (1.0 + abs(u) + abs(TL)), abs(dTL)
    tm, tl = free_torques(P, TL, x, u)
    return body_event_g(kind, P, x, am, al, dm, dl, u, TL, tm, tl, -P[P_BM] * am, -P[P_BL] * al - dTL)


@njit
def located_g(kind, sigma, P, x):
    """The closure without its rounding guard, sigma delta - beta: the guarded function detects the
    closure, this one places it (the guard's offset, a few ulp of theta_m over a slow relative speed,
    would otherwise delay a soft landing by up to ~1e-8 s). NaN for the other kinds (placed as detected)."""
    if kind == EK_CLOSE:
        return sigma * (x[0] - P[P_N] * x[2]) - P[P_BETA]
    return math.nan


@njit
def enter_contact(P, TL, x, u, sigma, paper):
    """(mode, dm, dl, aux) after a plastic impact on flank sigma (the bodies move as one at omega_m).

    rigid: contact iff the coupled motion keeps the mesh compressive (sigma T_g >= 0); paper:
    contact iff sigma omega_m > 0 (leaving on speed), else as rigid (leaving on torque). At zero
    common speed with friction: :func:`gearplay.model.modes.resolve_pair`.
    """
    w = x[1]
    if w == 0.0 and has_friction(P):
        m, dm, dl = resolve_pair(P, TL, x, u, sigma, not paper)
        return m, dm, dl, 0
    s = sgn(w)
    if s == 0:
        s = sigma
    if paper and sigma * w > 0.0:
        return sigma, s, s, 1
    if sigma * pair_gear_torque(P, TL, x, u, s) >= 0.0:
        return sigma, s, s, 0
    tm, tl = free_torques(P, TL, x, u)
    dm, dl = resolve_bodies(P, x, tm, tl, s, s)
    return FREE, dm, dl, 0


@njit
def _closure(sigma, P, TL, t, x, u, dm, dl, paper, EV, n_ev):
    """The gap closes on flank sigma: the impact map, then contact or a bounce."""
    vrel, eloss, bounced = impact(P, x, sigma)
    n_ev = record(EV, n_ev, t, _i64(EVT_IMPACT), sigma, vrel, eloss, bounced)
    if bounced:
        dm2 = sgn(x[1]) if dm != 0 or x[1] != 0.0 else 0
        dl2 = sgn(x[3]) if dl != 0 or x[3] != 0.0 else 0
        tm, tl = free_torques(P, TL, x, u)
        dm2, dl2, n_ev = bodies_after(P, t, x, tm, tl, dm2, dl2, EV, n_ev)
        return FREE, dm2, dl2, 0, n_ev
    m, dm2, dl2, aux = enter_contact(P, TL, x, u, sigma, paper)
    if m != FREE:
        n_ev = record(EV, n_ev, t, _i64(EVT_CONTACT), sigma, 0.0, 0.0, _bool(False))
        if dm2 == 0 and has_friction(P):
            n_ev = record(EV, n_ev, t, _i64(EVT_STICK), 2, u - TL / P[P_N], 0.0, _bool(False))
    return m, dm2, dl2, aux, n_ev


@njit
def _exit(kind, P, TL, D, t, x, u, mode, dm, dl, paper, EV, n_ev):
    """The pair leaves flank ``mode`` (the exit rule fired): separation, a flank change without play,
    or -- paper rule, at zero motor speed -- the wall holds."""
    N = P[P_N]
    on_flank(P, x, mode)
    fr = has_friction(P)
    if kind == EK_PAPER_EXIT:
        tm, tl = free_torques(P, TL, x, u)
        dmf, dlf = dm, dl
        if fr:
            dmf, dlf = resolve_bodies(P, x, tm, tl, 0, 0)
        am, al = body_accelerations(P, x, tm, tl, dmf, dlf)
        if mode * (am - N * al) > 0.0:  # the free motion would push through the wall: it holds
            if fr:
                m, dm2, dl2, n_ev = pair_after(P, D, t, x, u, mode, dm, _bool(True), EV, n_ev)
                return m, dm2, dl2, 0, n_ev
            return mode, dm, dl, 0, n_ev
    if P[P_BETA] == 0.0:
        n_ev = record(EV, n_ev, t, _i64(EVT_FLIP), -mode, 0.0, 0.0, _bool(False))
        return -mode, dm, dl, 0, n_ev
    n_ev = record(EV, n_ev, t, _i64(EVT_SEPARATION), mode, 0.0, 0.0, _bool(False))
    if fr and x[1] * dm <= 0.0:
        tm, tl = free_torques(P, TL, x, u)
        dm2, dl2, n_ev = bodies_after(P, t, x, tm, tl, 0, 0, EV, n_ev)
        return FREE, dm2, dl2, 0, n_ev
    return FREE, dm, dl, 0, n_ev


@njit
def reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, paper, EV, n_ev):
    """Apply the reset of event ``kind`` at (t, x); returns (mode, dm, dl, aux, n_ev)."""
    TL, _ = load_torque(D, t)
    if kind == EK_CLOSE:
        return _closure(sigma, P, TL, t, x, u, dm, dl, paper, EV, n_ev)
    if kind == EK_STOP_PAIR or kind == EK_BREAK_PAIR:
        m, dm2, dl2, n_ev = pair_after(P, D, t, x, u, mode, dm, not paper, EV, n_ev)
        return m, dm2, dl2, 0, n_ev
    if kind == EK_RIGID_EXIT or kind == EK_PAPER_EXIT:
        return _exit(kind, P, TL, D, t, x, u, mode, dm, dl, paper, EV, n_ev)
    tm, tl = free_torques(P, TL, x, u)
    dm2, dl2, n_ev = body_reset(kind, P, t, x, tm, tl, dm, dl, EV, n_ev)
    return mode, dm2, dl2, aux, n_ev


@njit
def initial(P, D, t, x, u, paper):
    """(mode, dm, dl, aux) at the start of a run: without play in contact on the flank the gear torque
    presses; on a flank at zero relative speed in contact as after a plastic impact; else in the gap."""
    TL, _ = load_torque(D, t)
    N = P[P_N]
    fr = has_friction(P)
    dm = sgn(x[1])
    dl = sgn(x[3])
    if P[P_BETA] == 0.0:
        on_flank(P, x, 1)
        sg = 1 if pair_gear_torque(P, TL, x, u, dm) >= 0.0 else -1
        if fr and x[1] == 0.0:
            m, dm, dl = resolve_pair(P, TL, x, u, sg, not paper)  # never FREE without play
            return m, dm, dl, 0
        return sg, dm, dm, 0
    for sg in (1, -1):
        tol = 8e-16 * (abs(x[0]) + N * abs(x[2]) + P[P_BETA])
        if sg * (x[0] - N * x[2]) - P[P_BETA] >= -tol and x[1] - N * x[3] == 0.0:
            on_flank(P, x, sg)
            return enter_contact(P, TL, x, u, sg, paper)
    if fr:
        tm, tl = free_torques(P, TL, x, u)
        dm, dl = resolve_bodies(P, x, tm, tl, dm, dl)
    return FREE, dm, dl, 0


@njit
def sample_start(P, D, t, x, u, mode, dm, dl, aux, paper, EV, n_ev):
    """A new held torque: a stuck body (or pair) may break away at once."""
    if not has_friction(P):
        return mode, dm, dl, aux, n_ev
    TL, _ = load_torque(D, t)
    if mode != FREE:
        if dm == 0 and pair_break_g(P, TL, u, mode) > 0.0:
            m, dm2, dl2, n_ev = pair_after(P, D, t, x, u, mode, 0, not paper, EV, n_ev)
            return m, dm2, dl2, 0, n_ev
        return mode, dm, dl, aux, n_ev
    if dm == 0 or dl == 0:
        tm, tl = free_torques(P, TL, x, u)
        dm, dl, n_ev = bodies_after(P, t, x, tm, tl, dm, dl, EV, n_ev)
    return mode, dm, dl, aux, n_ev


# ----------------------------------------------------------------------------
# a-priori bound: can an event happen within tau? (the fast path of the ideal plant)
# ----------------------------------------------------------------------------
@njit
def bound_consts(P, D):
    """Constants of :func:`no_event` (reciprocals precomputed: the bound has a margin)."""
    N = P[P_N]
    Jm = P[P_JM]
    Jl = P[P_JL]
    J = Jm + Jl / (N * N)
    B = P[P_BM] + P[P_BL] / (N * N)
    AW = abs(D[D_AMP] * D[D_W])
    # (the friction's: the held kinetic levels without a Stribeck curve, each body's largest level, breakaway)
    return (N, P[P_BETA], P[P_BM], P[P_BL], 1.0 / Jm, 1.0 / Jl, B, 1.0 / J, AW / Jl, AW / (N * J), AW,
            Jl / N, P[P_BL] / N, B / J, 1.0 / N, 1.0 if has_friction(P) else 0.0,
            P[P_FCM], P[P_FCL], max(P[P_FCM], P[P_FSM], 0.0), max(P[P_FCL], P[P_FSL], 0.0), P[P_FSM], P[P_FSL],
            1.0 if P[P_VSTR] > 0.0 else 0.0)


@njit
def no_event(K, mode, dm, dl, aux, tau, x, u, TL, paper):
    """True if no event function of the mode can cross zero in (0, tau] (with friction or a lag part:
    :func:`_no_event_general`).

    Rigorous for the exact solution (held input u, T_L = T0 + A sin(W t + phi), AW = |A W| bounds
    |dT_L/dt|; all dampings >= 0), with a relative margin ``BOUND_SAFETY`` over the rounding of
    the step. Gap: omega_m' = (u - B_m omega_m)/J_m decays in magnitude and |omega_l'| <=
    |omega_l'(0)| + tau AW/J_l, so |relative accel| <= M and sigma delta(tau) <= sigma delta0 +
    max(sigma v0, 0) tau + M tau^2/2; contact: |omega_m'| <= |omega_m'(0)| + tau AW/(N J) =: A_max
    bounds the change of omega_m, and |dT_g/dtau| <= J_l/N (a A_max + AW/(N J)) + B_l/N A_max + AW.
    """
    N, beta, Bm, Bl, iJm, iJl, B, iJ, AWl, AWc, AW, JlN, BlN, a, iN, fr = K[:16]
    if fr > 0.0 or x[4] != 0.0:
        return _no_event_general(K, mode, dm, dl, aux, tau, x, u, TL, paper)
    thm = x[0]
    wm = x[1]
    thl = x[2]
    wl = x[3]
    if mode == FREE:
        if beta == 0.0:
            return True
        wdm = (u - Bm * wm) * iJm
        wdl = (-Bl * wl - TL) * iJl
        M = abs(wdm) + N * (abs(wdl) + tau * AWl)
        d = thm - N * thl
        v = wm - N * wl
        q = 0.5 * M * tau * tau
        lim = beta - BOUND_SAFETY * (abs(thm) + N * abs(thl) + beta)
        return d + max(v, 0.0) * tau + q < lim and -d + max(-v, 0.0) * tau + q < lim
    wdm = (u - B * wm - TL * iN) * iJ
    amax = abs(wdm) + tau * AWc
    if paper and aux == 1:
        return speed_kept(mode, wm, tau, amax)
    tg1 = JlN * wdm
    tg2 = BlN * wm
    tg = tg1 + tg2 + TL
    G = JlN * (a * amax + AWc) + BlN * amax + AW
    return mode * tg - tau * G > BOUND_SAFETY * (abs(tg1) + abs(tg2) + abs(TL)) + TOL_TORQUE * (1.0 + abs(u))


@njit
def _no_event_general(K, mode, dm, dl, aux, tau, x, u, TL, paper):
    """:func:`no_event` with friction and / or an actuator lag's part q = x[4] (the motor torque stays between u
    and u + q); False with a Stribeck curve (the exit rule reads the friction level at the current speed).

    Gap: each moving body's acceleration is at most a = (T + F + B (|omega_0| + tau (T + F) / J)) / J (T the
    torque bound, F its largest friction level; 0 stuck), the relative one M = a_m + N a_l, and the closure is
    ruled out as without friction; a moving body keeps its direction if |omega_0| > tau a, a stuck one stays
    stuck below its breakaway level. Contact, slipping pair: a_0 the pair's acceleration with the held friction,
    |a(t)| <= A = |a_0| + |q| / J + tau AW / (N J), and T_g = J_l a / N + B_l omega_m / N + T_L + d f_l moves by at
    most J_l / N (|q| / J + tau (B A / J + AW / (N J))) + tau (B_l A / N + AW); the exit and the stop are ruled out
    if sigma T_g and d omega_m keep clear of them. Stuck pair: its break function moves by at most 2 (tau AW + N |q|).
    """
    N, beta, Bm, Bl, iJm, iJl, B, iJ, AWl, AWc, AW, JlN, BlN, a, iN, fr, Fcm, Fcl, Fm, Fl, Fsm, Fsl, vstr = K
    if vstr > 0.0:
        return False
    wm = x[1]
    wl = x[3]
    q = x[4]
    ue = u + q
    T = max(abs(u), abs(ue))
    if mode == FREE:
        if beta == 0.0:
            return True
        ok, am = free_body_bound(dm, wm, T, Fm, Bm, iJm, Fsm, tau)
        if not ok:
            return False
        ok, al = free_body_bound(dl, wl, abs(TL) + tau * AW, Fl, Bl, iJl, Fsl, tau)
        return ok and gap_kept(x[0] - N * x[2], wm - N * wl, am + N * al, beta, tau, abs(x[0]) + N * abs(x[2]) + beta)
    if dm == 0 and fr > 0.0:  # the stuck pair: only its breakaway (its two limits each move by at most
        # max(N |q|, tau AW))
        g = break_gap(N, Fsm, Fsl, TL, ue, mode)
        return g + 2.0 * (tau * AW + N * abs(q)) < -BOUND_SAFETY * (1.0 + N * abs(ue) + abs(TL))
    # the pair's acceleration with the held friction levels (friction_levels without a Stribeck curve: Coulomb)
    a0 = (ue - B * wm - TL * iN - dm * (Fcm + Fcl * iN)) * iJ
    amax = abs(a0) + abs(q) * iJ + tau * AWc
    if fr > 0.0 and not speed_kept(dm, wm, tau, amax):
        return False
    if paper and aux == 1:
        return speed_kept(mode, wm, tau, amax)
    tg1 = JlN * a0
    tg2 = BlN * wm
    tg = tg1 + tg2 + TL + dm * Fcl
    dtg = JlN * (abs(q) * iJ + tau * (a * amax + AWc)) + tau * (BlN * amax + AW)
    return mode * tg - dtg > BOUND_SAFETY * (abs(tg1) + abs(tg2) + abs(TL) + Fcl) + TOL_TORQUE * (1.0 + abs(ue))
