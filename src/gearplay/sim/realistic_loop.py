"""The sampled-data loop of the realistic plant (elastic mesh, friction with sticking): exact per mode.

Used for every sampled run whose plant is not the ideal one
(``not plant.is_ideal``, :class:`gearplay.model.params.PlantParams`); the ideal plant keeps
:mod:`gearplay.sim.sampled`, untouched. Per sample k the controller runs as
there (supervise, law, limit, post_sample at t_k), then the plant is advanced
over [t_k, t_k+1] under the held torque:

* each mode is linear, so a step is the matrix exponential of
  :mod:`gearplay.sim.linprop` (exact, tabulated for the dyadic steps h / 2^j);
* positions inside a sample are integers in units of h / 2^62, so every step
  is a sum of tabulated ones and the bisection is exact in time to ~1e-23 s;
* *fast path*: one step of the whole sample, accepted if no active event
  function (:func:`gearplay.model.realistic.active_events`) is positive at its
  end and the cubic Hermite interpolant of its values and slopes stays <= 0
  (no graze inside); otherwise the sample is walked in pieces of h / 8 with
  the same test, a suspected graze re-walked in pieces of 1/16 of that, and
  the first crossing bisected on the dyadic grid;
* the event resets of :mod:`gearplay.model.realistic` (engagement, release,
  rigid impact, stick, breakaway) are applied at the located time, output
  rows are written at their times (``law`` evaluated there for x1d, x3d).
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import JIT, _bool, _i64, njit
from gearplay.layout import (
    CONTACT_ELASTIC,
    D_AMP,
    D_OFFSET,
    D_PHASE,
    D_W,
    EVT_CONTACT,
    EVT_FLIP,
    EVT_IMPACT,
    EVT_SEPARATION,
    EVT_SLIP,
    EVT_STICK,
    FAIL_T,
    FAIL_X,
    FREE,
    OUT_TZOH,
    P_BETA,
    P_CONTACT,
    P_FSL,
    P_FSM,
    P_LAG,
    P_N,
    SN_DELAY,
    SN_LOADENC,
    SN_ON,
    SN_QL,
    SN_QM,
    SN_RATE,
    SO_MODE,
    SO_THL,
    SO_THM,
    SO_TM,
    SO_WL,
    SO_WM,
    SO_YL,
    SO_YM,
    STATUS_EVENT_BUDGET,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_STALLED,
    STATUS_ESTIMATE,
    RESETS_PER_SAMPLE,
    XH_MODE,
    XH_SIZE,
    XH_THL,
    XH_THM,
    XH_WL,
    XH_WM,
)
from gearplay.model.plant import contact_gear_torque, impact, load_torque
from gearplay.model.realistic import (
    EK_BREAK_L,
    EK_BREAK_M,
    EK_BREAK_PAIR,
    EK_CLOSE,
    EK_ENGAGE,
    EK_RELEASE,
    EK_STOP_L,
    EK_STOP_M,
    EK_STOP_PAIR,
    accelerations,
    active_events,
    applied_torques,
    enter_contact,
    event_g,
    g_engage,
    pair_break_g,
    resolve_bodies,
    resolve_body,
    resolve_pair,
)
from gearplay.sim.codegen import PLAIN, estimator_kernel, inline_clone, kernel_clones, per_spec, spec_copy, spec_kernels
from gearplay.sim.events import _record, cubic_crit, finite, saturate, write_out
from gearplay.sim.linprop import LEVELS, UNIT_LEVEL, ensure, fill_rotations, forcing, linear_mode, new_tables, new_work, step

FULL = 1 << UNIT_LEVEL  # a whole sample in position units
PIECE_LEVEL = 3  # the exact walk's pieces: h / 8
GRAZE_EXTRA = 4  # a suspected graze is re-walked in pieces 2^-4 of the piece
N_ACTIVE = 4
TRIG_ANCHOR = 256  # sin/cos(W t) recomputed directly every this many samples


@njit
def _sgn(v):
    return 1 if v > 0.0 else (-1 if v < 0.0 else 0)


@njit
def _graze(g0, d0, g1, d1, tau):
    """True if the cubic Hermite through (g0, d0) and (g1, d1) over tau rises above 0 inside."""
    r1, r2 = cubic_crit(g0, d0, g1, d1, tau)
    m0 = d0 * tau
    m1 = d1 * tau
    c2 = 3.0 * (g1 - g0) - 2.0 * m0 - m1
    c3 = 2.0 * (g0 - g1) + m0 + m1
    for r in (r1, r2):
        if 0.0 < r < 1.0:
            if g0 + r * (m0 + r * (c2 + r * c3)) > 0.0:
                return True
    return False


@njit
def _eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, G, DG):
    """Values and slopes of the active event functions at state x, where (sin W t, cos W t) = sc;
    True if any is > 0. ``DK`` = (offset, amp cos(phase), amp sin(phase), W) of the load torque;
    the motor torque is u + x[4] (the held command and the actuator lag's part, 0 without a lag)."""
    TL = DK[0] + DK[1] * sc[0] + DK[2] * sc[1]
    dTL = DK[3] * (DK[1] * sc[1] - DK[2] * sc[0])
    ue = u + x[4]
    am, al = accelerations(P, TL, x, ue, mode, dm, dl)
    hit = False
    for i in range(n):
        G[i], DG[i] = event_g(kinds[i], sigmas[i], P, TL, dTL, x, am, al, ue, mode, dm, dl)
        if G[i] > 0.0:
            hit = True
    return hit


@njit
def _any_graze(G0, D0, G1, D1, n, tau):
    for i in range(n):
        if _graze(G0[i], D0[i], G1[i], D1[i], tau):
            return True
    return False


@njit
def _bisect(P, DK, TAB, ROT, lm, lev, g, xa, sa, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas, n, G, DG, xb, sb):
    """The first crossing in the piece [pos, pos + 2^(62 - lev)] units.

    (xa, sa): the state at its start (every g <= 0, overwritten); (x, sc): at its end, where some
    g > 0. Dyadic bisection down to 1e-15 (1 + t) s (at most one unit, h / 2^62); on return
    (x, sc) is the state at the first grid point found with some g > 0, whose position is returned.
    """
    lo = pos
    hi = pos + (_i64(1) << (UNIT_LEVEL - lev))
    # down to 1e-15 (1 + t) s: below the resolution of the time itself
    tol = 1e-15 * (1.0 + abs(t0)) / unit
    for m in range(lev + 1, LEVELS):
        if hi - lo <= tol:
            break
        step(TAB, ROT, lm, m, xa, g, sa, xb, sb)
        mid = lo + (_i64(1) << (UNIT_LEVEL - m))
        if _eval_all(P, DK, sb, xb, u, mode, dm, dl, kinds, sigmas, n, G, DG):
            hi = mid
            for i in range(5):
                x[i] = xb[i]
            sc[0] = sb[0]
            sc[1] = sb[1]
        else:
            lo = mid
            for i in range(5):
                xa[i] = xb[i]
            sa[0] = sb[0]
            sa[1] = sb[1]
    return hi


@njit
def _copy(a, b):
    for i in range(a.shape[0]):
        b[i] = a[i]


@njit
def _advance(P, D, DK, TAB, READY, ROT, TAU, A, E, WK, x, sc, g, xn, xa, xb, xs, scn, sa, sb, ss, G0, D0, G1, D1,
             kinds, sigmas, t0, unit, pos, target, u, mode, dm, dl, fast_ok):
    """Advance (x, sc) from position ``pos`` to ``target`` (units of h / 2^62 after t0) in the current mode.

    Stops at the first event: returns (pos, hit); with hit, (x, sc) is the state at the event.
    ``xn .. ss``: work states and sin/cos; ``G0, D0, G1, D1``: g and slopes at both ends.
    """
    lm = linear_mode(P, mode, dm, dl)
    forcing(P, D, x, u, mode, dm, dl, lm, g)
    n = active_events(P, mode, dm, dl, kinds, sigmas)
    if _eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, G0, D0):
        return pos, True
    if fast_ok and pos == 0 and target == FULL:
        if not READY[lm, 0]:
            ensure(P, D, TAB, READY, TAU, lm, 0, A, E, WK)
        step(TAB, ROT, lm, 0, x, g, sc, xn, scn)
        if not _eval_all(P, DK, scn, xn, u, mode, dm, dl, kinds, sigmas, n, G1, D1):
            if not _any_graze(G0, D0, G1, D1, n, TAU[0]):
                _copy(xn, x)
                _copy(scn, sc)
                return target, False
    if pos < target and not READY[lm, UNIT_LEVEL]:
        for lev in range(LEVELS):  # the exact walk and its bisection use every level
            ensure(P, D, TAB, READY, TAU, lm, lev, A, E, WK)
    while pos < target:
        rem = target - pos
        lev = PIECE_LEVEL
        while (_i64(1) << (UNIT_LEVEL - lev)) > rem:
            lev += 1
        size = _i64(1) << (UNIT_LEVEL - lev)
        step(TAB, ROT, lm, lev, x, g, sc, xn, scn)
        if _eval_all(P, DK, scn, xn, u, mode, dm, dl, kinds, sigmas, n, G1, D1):
            _copy(x, xa)
            _copy(sc, sa)
            _copy(xn, x)
            _copy(scn, sc)
            return _bisect(P, DK, TAB, ROT, lm, lev, g, xa, sa, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas,
                           n, G1, D1, xb, sb), True
        if lev < UNIT_LEVEL and _any_graze(G0, D0, G1, D1, n, TAU[lev]):
            # re-walk the piece finer: a graze between its ends
            sub = min(lev + GRAZE_EXTRA, UNIT_LEVEL)
            _copy(x, xs)
            _copy(sc, ss)
            p2 = pos
            ssize = _i64(1) << (UNIT_LEVEL - sub)
            for _ in range(1 << (sub - lev)):
                step(TAB, ROT, lm, sub, xs, g, ss, xb, sb)
                if _eval_all(P, DK, sb, xb, u, mode, dm, dl, kinds, sigmas, n, G1, D1):
                    _copy(xs, xa)
                    _copy(ss, sa)
                    _copy(xb, x)
                    _copy(sb, sc)
                    return _bisect(P, DK, TAB, ROT, lm, sub, g, xa, sa, x, sc, t0, unit, p2, u, mode, dm, dl, kinds,
                                   sigmas, n, G1, D1, xs, ss), True
                _copy(xb, xs)
                _copy(sb, ss)
                p2 += ssize
            _eval_all(P, DK, scn, xn, u, mode, dm, dl, kinds, sigmas, n, G1, D1)
        _copy(xn, x)
        _copy(scn, sc)
        pos += size
        for i in range(n):
            G0[i] = G1[i]
            D0[i] = D1[i]
    return pos, False


@njit
def _stick_record(EV, n_ev, t, side, torque, before, after):
    """Record a stick (direction -> 0) or a breakaway (0 -> direction)."""
    if before != 0 and after == 0:
        return _record(EV, n_ev, t, _i64(EVT_STICK), side, torque, 0.0, _bool(False))
    if before == 0 and after != 0:
        return _record(EV, n_ev, t, _i64(EVT_SLIP), side, torque, 0.0, _bool(False))
    return n_ev


@njit
def _bodies_after(P, D, t, x, u, mode, dm, dl, EV, n_ev):
    """Resolve both bodies (FREE / elastic), recording sticks and breakaways."""
    TL, _ = load_torque(D, t)
    tm, tl = applied_torques(P, TL, x, u, mode)
    dm2, dl2 = resolve_bodies(P, TL, x, u, mode, dm, dl)
    if P[P_FSM] > 0.0:
        n_ev = _stick_record(EV, n_ev, t, 1, tm, dm, dm2)
    if P[P_FSL] > 0.0:
        n_ev = _stick_record(EV, n_ev, t, -1, tl, dl, dl2)
    return dm2, dl2, n_ev


@njit
def _pair_after(P, D, t, x, u, sigma, dp, EV, n_ev):
    """Resolve the pair on flank sigma at zero speed, recording what happens."""
    TL, _ = load_torque(D, t)
    mode, dm, dl = resolve_pair(P, TL, x, u, sigma)
    if mode == -sigma:  # no play: the pair left flank sigma for flank -sigma (model.realistic.resolve_pair)
        n_ev = _record(EV, n_ev, t, _i64(EVT_FLIP), mode, 0.0, 0.0, _bool(False))
        return mode, dm, dl, _stick_record(EV, n_ev, t, 2, u - TL / P[P_N], dp, dm)
    if mode == FREE:
        n_ev = _record(EV, n_ev, t, _i64(EVT_SEPARATION), sigma, 0.0, 0.0, _bool(False))
        tm, tl = applied_torques(P, TL, x, u, FREE)  # the teeth parted: each body that moves broke away
        n_ev = _stick_record(EV, n_ev, t, 1, tm, 0, dm)
        n_ev = _stick_record(EV, n_ev, t, -1, tl, 0, dl)
        return mode, dm, dl, n_ev
    n_ev = _stick_record(EV, n_ev, t, 2, u - TL / P[P_N], dp, dm)
    return mode, dm, dl, n_ev


@njit
def _handle(kind, sigma, P, D, t, x, u, mode, dm, dl, EV, n_ev):
    """Apply the reset of event ``kind`` (``EK_*``) at (t, x); returns (mode, dm, dl, n_ev)."""
    TL, _ = load_torque(D, t)
    N = P[P_N]
    fr = P[P_FSM] > 0.0 or P[P_FSL] > 0.0
    if kind == EK_ENGAGE:
        n_ev = _record(EV, n_ev, t, _i64(EVT_IMPACT), sigma, x[1] - N * x[3], 0.0, _bool(False))
        n_ev = _record(EV, n_ev, t, _i64(EVT_CONTACT), sigma, 0.0, 0.0, _bool(False))
        return sigma, dm, dl, n_ev
    if kind == EK_RELEASE:
        n_ev = _record(EV, n_ev, t, _i64(EVT_SEPARATION), mode, 0.0, 0.0, _bool(False))
        return FREE, dm, dl, n_ev
    if kind == EK_CLOSE:
        vrel, eloss, bounced = impact(P, x, sigma)
        n_ev = _record(EV, n_ev, t, _i64(EVT_IMPACT), sigma, vrel, eloss, bounced)
        if bounced:
            dm2 = _sgn(x[1]) if dm != 0 or x[1] != 0.0 else 0
            dl2 = _sgn(x[3]) if dl != 0 or x[3] != 0.0 else 0
            dm2, dl2, n_ev = _bodies_after(P, D, t, x, u, FREE, dm2, dl2, EV, n_ev)
            return FREE, dm2, dl2, n_ev
        m, dm2, dl2 = enter_contact(P, TL, x, u, sigma)
        if m != FREE:
            n_ev = _record(EV, n_ev, t, _i64(EVT_CONTACT), sigma, 0.0, 0.0, _bool(False))
            if dm2 == 0:
                n_ev = _record(EV, n_ev, t, _i64(EVT_STICK), 2, u - TL / N, 0.0, _bool(False))
        return m, dm2, dl2, n_ev
    if kind == EK_STOP_M or kind == EK_BREAK_M or kind == EK_STOP_L or kind == EK_BREAK_L:
        motor = kind == EK_STOP_M or kind == EK_BREAK_M
        tm, tl = applied_torques(P, TL, x, u, mode)
        if motor:
            x[1] = 0.0
            dm2 = resolve_body(tm, P[P_FSM], 0.0, 0)
            n_ev = _stick_record(EV, n_ev, t, 1, tm, dm, dm2)
            if dm2 == 0:
                x[1] = 0.0
            return mode, dm2, dl, n_ev
        x[3] = 0.0
        dl2 = resolve_body(tl, P[P_FSL], 0.0, 0)
        n_ev = _stick_record(EV, n_ev, t, -1, tl, dl, dl2)
        return mode, dm, dl2, n_ev
    if kind == EK_STOP_PAIR or kind == EK_BREAK_PAIR:
        return _pair_after(P, D, t, x, u, mode, dm, EV, n_ev)
    # the pair leaves the flank (rigid exit on torque, paper exit on speed)
    x[2] = (x[0] - mode * P[P_BETA]) / N
    x[3] = x[1] / N
    if P[P_BETA] == 0.0:
        n_ev = _record(EV, n_ev, t, _i64(EVT_FLIP), -mode, 0.0, 0.0, _bool(False))
        return -mode, dm, dl, n_ev
    n_ev = _record(EV, n_ev, t, _i64(EVT_SEPARATION), mode, 0.0, 0.0, _bool(False))
    if fr and x[1] * dm <= 0.0:
        dm2, dl2, n_ev = _bodies_after(P, D, t, x, u, FREE, 0, 0, EV, n_ev)
        return FREE, dm2, dl2, n_ev
    return FREE, dm, dl, n_ev


@njit
def _initial(P, D, t, x, u):
    """(mode, dm, dl) at the start of a run."""
    TL, _ = load_torque(D, t)
    N = P[P_N]
    fr = P[P_FSM] > 0.0 or P[P_FSL] > 0.0
    dm = _sgn(x[1])
    dl = _sgn(x[3])
    if P[P_CONTACT] == CONTACT_ELASTIC:
        mode = FREE
        for sg in (1, -1):
            if g_engage(P, x, sg) > 0.0:
                mode = sg
        if fr:
            dm, dl = resolve_bodies(P, TL, x, u, mode, dm, dl)
        return mode, dm, dl
    if P[P_BETA] == 0.0:
        x[2] = x[0] / N
        x[3] = x[1] / N
        sg = 1 if contact_gear_torque(P, D, t, x, u) >= 0.0 else -1
        if fr and x[1] == 0.0:
            return resolve_pair(P, TL, x, u, sg)  # never FREE without play
        return sg, dm, dm
    for sg in (1, -1):  # on a flank at zero relative speed: the teeth are in contact already
        tol = 8e-16 * (abs(x[0]) + N * abs(x[2]) + P[P_BETA])
        if sg * (x[0] - N * x[2]) - P[P_BETA] >= -tol and x[1] - N * x[3] == 0.0:
            x[2] = (x[0] - sg * P[P_BETA]) / N
            x[3] = x[1] / N
            return enter_contact(P, TL, x, u, sg)
    if fr:
        dm, dl = resolve_bodies(P, TL, x, u, FREE, dm, dl)
    return FREE, dm, dl


@njit
def _sample_start(P, D, t, x, u, mode, dm, dl, EV, n_ev):
    """A new held torque: a stuck body (or pair) may break away at once."""
    if P[P_FSM] == 0.0 and P[P_FSL] == 0.0:
        return mode, dm, dl, n_ev
    TL, _ = load_torque(D, t)
    if mode != FREE and P[P_CONTACT] != CONTACT_ELASTIC:
        if dm == 0 and pair_break_g(P, TL, u, mode) > 0.0:
            return _pair_after(P, D, t, x, u, mode, 0, EV, n_ev)
        return mode, dm, dl, n_ev
    if dm == 0 or dl == 0:
        dm, dl, n_ev = _bodies_after(P, D, t, x, u, mode, dm, dl, EV, n_ev)
    return mode, dm, dl, n_ev


@njit
def _fail(fail, t, x):
    fail[FAIL_T] = t
    for i in range(4):
        fail[FAIL_X + i] = x[i]


# the controller's kernels: bound per spec by _entry (placeholders; the module-level loop is never compiled)
_k_supervise = _k_law = _k_post_sample = _k_estimate = None


@njit
def _read(theta, noise, q):
    """An encoder reading: floor((theta + noise) / q) q (q = 0: the angle itself)."""
    v = theta + noise
    if q > 0.0:
        return math.floor(v / q) * q
    return v


@njit
def _measure(SN, x, NS, k, noisy, YR, delay):
    """Store the readings of sample k in the ring YR; return those of sample k - delay (k < delay: 0)."""
    n_yr = YR.shape[0]
    slot = k % n_yr
    YR[slot, 0] = _read(x[0], NS[k, 0] if noisy else 0.0, SN[SN_QM])
    YR[slot, 1] = _read(x[2], NS[k, 1] if noisy else 0.0, SN[SN_QL]) if SN[SN_LOADENC] > 0.0 else math.nan
    used = (k - delay if k >= delay else 0) % n_yr
    return YR[used, 0], YR[used, 1]


@njit
def _rate_limited(un, u, rate):
    """The command un moved at most ``rate`` [N m per sample] from the last one, u."""
    if un > u + rate:
        return u + rate
    if un < u - rate:
        return u - rate
    return un


def _realistic_core(P, D, R, RT, RV, C, CS, x, duration, h, out_dt, OUT, EV, max_events, fail, TAB, READY, ROT, TAU,
                    A, E, WK, g, xn, xa, xb, xs, scn, sa, sb, ss, G0, D0, G1, D1, kinds, sigmas, sc, DK,
                    SN, ES, UH, YR, NS, XH, OUTS, UIN):
    """The sampled loop on the realistic plant; see :func:`run_realistic`. Returns (status, n_out, n_ev).

    ``UIN``: a torque input [N m] per sample added to the law's command before the limits (empty: none).

    The measurement and actuation chain (``SN``; :mod:`gearplay.sim.chain`): with ``SN_ON`` the
    kernels get the estimate ``XH`` of the spec's estimator, fed the readings of sample
    k - delay (ring ``YR``) and the past commands (ring ``UH``); ``NS``: the angle noise per sample;
    the command is rate limited (``SN_RATE``); the actuator lag lives in x[4]. ``OUTS``: the
    chain's output columns (no rows: not written).
    """
    n_out = OUT.shape[0]
    n_ev = _i64(0)
    j = _i64(0)
    mode = _i64(FREE)
    dm = _i64(0)
    dl = _i64(0)
    n_samples = int(math.ceil(duration / h - 1e-9))
    unit = h / FULL
    W = D[D_W]
    pend_z = -1
    u = 0.0
    sensed = SN[SN_ON] > 0.0
    lagged = P[P_LAG] > 0.0
    rate = SN[SN_RATE]
    chain_out = OUTS.shape[0] > 0
    n_uh = UH.shape[0]
    delay = int(SN[SN_DELAY])
    noisy = NS.shape[0] > 0
    n_uin = UIN.shape[0]
    ym = math.nan
    yl = math.nan
    xc = x
    if sensed:
        xc = XH
    for k in range(n_samples):
        tk = k * h
        t_end = min((k + 1) * h, duration)
        if k == n_samples - 1:
            t_end = duration
        if sensed:
            ym, yl = _measure(SN, x, NS, k, noisy, YR, delay)
            _k_estimate(C, SN, ES, UH, k, tk, ym, yl, XH)
            if not finite(XH):  # the estimator failed, not the plant
                _fail(fail, tk, x)
                return STATUS_ESTIMATE, j, n_ev
        cmode = _k_supervise(C, CS, tk, xc)
        ur, s, x1d, x3d = _k_law(C, CS, tk, xc, cmode, R, RT, RV)
        if n_uin > 0:
            ur += UIN[k]
        un = _rate_limited(saturate(C, ur), u, rate)
        if lagged:
            x[4] = u + x[4] - un  # T_m is continuous: the lag's part takes up the command's jump
        u = un
        UH[k % n_uh] = u
        if pend_z >= 0:
            OUT[pend_z, OUT_TZOH] = u
            pend_z = -1
        _k_post_sample(C, CS, tk, xc, u, cmode)
        if k == 0:
            mode, dm, dl = _initial(P, D, tk, x, u + x[4])
        else:
            mode, dm, dl, n_ev = _sample_start(P, D, tk, x, u + x[4], mode, dm, dl, EV, n_ev)
        if k % TRIG_ANCHOR == 0:
            sc[0] = math.sin(W * tk)  # else: carried over from the last sample's end (rotated exactly)
            sc[1] = math.cos(W * tk)
        last = FULL if t_end - tk >= h * (1.0 - 1e-9) else _i64(round((t_end - tk) / h * FULL))  # the grid's rounding
        pos = _i64(0)
        resets = 0
        fast_ok = 0 < k < n_samples - 1
        while True:
            target = last
            is_row = False
            t_row = 0.0
            if j < n_out:
                t_row = j * out_dt
                if t_row <= t_end + 1e-12 * (1.0 + t_end):
                    is_row = True
                    if t_row < t_end:
                        target = min(max(_i64(round((t_row - tk) / h * FULL)), pos), last)
            fast_here = fast_ok and not (is_row and target < last)
            hit = False
            if pos < target or pos == 0:
                pos, hit = _advance(P, D, DK, TAB, READY, ROT, TAU, A, E, WK, x, sc, g, xn, xa, xb, xs, scn, sa, sb, ss,
                                    G0, D0, G1, D1, kinds, sigmas, tk, unit, pos, target, u, mode, dm, dl, fast_here)
            if not finite(x):
                _fail(fail, tk + pos * unit, x)
                return STATUS_NONFINITE, j, n_ev
            if hit:
                te = tk + pos * unit
                n = active_events(P, mode, dm, dl, kinds, sigmas)
                _eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, G0, D0)
                best = 0
                for i in range(n):
                    if G0[i] > G0[best]:
                        best = i
                mode, dm, dl, n_ev = _handle(kinds[best], sigmas[best], P, D, te, x, u + x[4], mode, dm, dl, EV, n_ev)
                resets += 1  # recorded or not: a rule that keeps resetting without progress stalls the run
                if n_ev > max_events or resets > RESETS_PER_SAMPLE:
                    _fail(fail, te, x)
                    return (STATUS_EVENT_BUDGET if n_ev > max_events else STATUS_STALLED), j, n_ev
                continue
            if is_row:
                tr = t_row if t_row < t_end else t_end
                TL, _ = load_torque(D, tr)
                _, _, rx1d, rx3d = _k_law(C, CS, tr, xc, cmode, R, RT, RV)
                write_out(OUT, j, tr, x, u, mode, cmode, s, rx1d, rx3d, TL)
                if chain_out:
                    _write_chain(OUTS, j, ym, yl, XH, sensed, u + x[4])
                if target == last:
                    pend_z = j
                j += 1
                continue
            break
    if pend_z >= 0:
        ur, _, _, _ = _k_law(C, CS, duration, xc, _k_supervise(C, CS, duration, xc), R, RT, RV)
        OUT[pend_z, OUT_TZOH] = saturate(C, ur)
    return STATUS_OK, j, n_ev


@njit
def _write_chain(OUTS, j, ym, yl, XH, sensed, tm):
    """Row j of the chain's columns (layout SO_*): readings, estimate, the actual motor torque."""
    OUTS[j, SO_YM] = ym
    OUTS[j, SO_YL] = yl
    nan = math.nan
    OUTS[j, SO_THM] = XH[XH_THM] if sensed else nan
    OUTS[j, SO_WM] = XH[XH_WM] if sensed else nan
    OUTS[j, SO_THL] = XH[XH_THL] if sensed else nan
    OUTS[j, SO_WL] = XH[XH_WL] if sensed else nan
    OUTS[j, SO_MODE] = XH[XH_MODE] if sensed else nan
    OUTS[j, SO_TM] = tm


def _run_realistic(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, SN, ES, UH, YR, NS,
                   OUTS, UIN):
    x = np.zeros(5)  # the state and, in x[4], the actuator lag's part of the motor torque
    for i in range(4):
        x[i] = x0[i]
    TAB, READY, ROT, TAU = new_tables(h)
    fill_rotations(D, ROT, TAU, P[P_LAG])
    A, E, WK = new_work()
    DK = np.array([D[D_OFFSET], D[D_AMP] * math.cos(D[D_PHASE]), D[D_AMP] * math.sin(D[D_PHASE]), D[D_W]])
    z4 = np.zeros((8, 5))
    z2 = np.zeros((5, 2))
    zg = np.zeros((4, N_ACTIVE))
    ki = np.zeros((2, N_ACTIVE), dtype=np.int64)
    XH = np.zeros(XH_SIZE)
    return _realistic_core(P, D, R, RT, RV, C, CS, x, duration, h, out_dt, OUT, EV, max_events, fail, TAB, READY,
                           ROT, TAU, A, E, WK, z4[0], z4[1], z4[2], z4[3], z4[4], z2[0], z2[1], z2[2], z2[3],
                           zg[0], zg[1], zg[2], zg[3], ki[0], ki[1], z2[4], DK, SN, ES, UH, YR, NS, XH, OUTS, UIN)


# called rarely (events, a new mode's tables) or from many places: ordinary calls, still without
# reference counting, their own callees inlined; everything else is inlined into the loop
_OUT_OF_LINE = (ensure, _handle, _bisect, _initial, _sample_start)


@per_spec
def _entry(spec):
    """The compiled realistic loop for controller ``spec`` (built once per spec).

    As :func:`gearplay.sim.sampled._entry`: the spec's kernels and the loop's helpers are inlined
    without reference counting (:mod:`gearplay.sim.codegen`), except :data:`_OUT_OF_LINE`.
    """
    memo: dict = {}
    ks = {**spec_kernels(spec, memo), **estimator_kernel(spec, memo)}
    if PLAIN or not JIT:
        core = spec_copy(_realistic_core, spec, ks)
    else:
        for f in _OUT_OF_LINE:
            memo[(f, True)] = inline_clone(f, memo, inline=False, subs=ks)
        core = spec_copy(_realistic_core, spec, kernel_clones(_realistic_core, memo, subs=ks), _nrt=False)
    return spec_copy(_run_realistic, spec, {"_realistic_core": core})


def run_realistic(spec, P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, chain, uin=None):
    """Sampled-data closed loop on the realistic plant (arguments as :func:`gearplay.sim.sampled.run_sampled`).

    ``chain``: the packed measurement and actuation chain, (SN, ES, UH, YR, NS, OUTS) of
    :func:`gearplay.sim.chain.pack_chain`; ``uin``: a torque input per sample [N m] added to the
    controller's command before the limits (None: none).

    Returns
    -------
    (status, n_out, n_events) : (int, int, int)
    """
    uin = np.zeros(0) if uin is None else np.ascontiguousarray(uin, dtype=np.float64)
    return _entry(spec)(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, *chain, uin)
