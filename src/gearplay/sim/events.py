"""Event machinery shared by the sampled and the continuous engine.

Event functions g(tau) are written so that an event is g crossing from
<= 0 to > 0:

=============  ==========================================  ====================
event          g                                           where
=============  ==========================================  ====================
closure        sigma delta - beta, delta = theta_m - N theta_l   backlash, both flanks
rigid exit     -sigma T_g (the gear torque, eq 6)          contact, ``rigid``
paper exit     -sigma omega_m (section 3.3)                contact, ``paper``
=============  ==========================================  ====================

Candidates are detected from the values and slopes at both ends of a step
plus the extrema of their cubic Hermite interpolant (a graze inside a step is
not missed), then located by one-sided bisection, which treats g(0) = 0 as
"not yet crossed": after a bounce or a separation the solver restarts *on*
the flank without re-detecting the event it just handled, while a genuine
re-closure later in the step is still found. The resets (:func:`handle_event`)
put the state exactly on the flank (theta_l = (theta_m - sigma beta)/N) and
apply the impact map of :func:`gearplay.model.plant.impact` (momentum kept,
relative speed -e times, energy loss (1 - e^2)/2 mu v_rel^2).
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import _bool, _i64, njit
from gearplay.layout import (
    CONTACT_PAPER,
    EV_BOUNCED,
    EV_ELOSS,
    EV_SIDE,
    EV_T,
    EV_TYPE,
    EV_VREL,
    EVT_CONTACT,
    EVT_FLIP,
    EVT_IMPACT,
    EVT_SEPARATION,
    FREE,
    K_LIMIT,
    OUT_CMODE,
    OUT_PMODE,
    OUT_S,
    OUT_T,
    OUT_THL,
    OUT_THM,
    OUT_TL,
    OUT_TORQUE,
    OUT_TZOH,
    OUT_WL,
    OUT_WM,
    OUT_X1D,
    OUT_X3D,
    P_BETA,
    P_BL,
    P_BM,
    P_CONTACT,
    P_JL,
    P_JM,
    P_N,
)
from gearplay.model.plant import contact_gear_torque, free_accelerations, gear_torque, impact, load_torque, state_at
from gearplay.model.trig import sincos

G_CLOSE, G_EXIT_TORQUE, G_EXIT_SPEED = 0, 1, 2  # event functions: closure, exit on torque, exit on speed
# rounding guards of the event functions: a crossing smaller than these is no event
TOL_SPEED = 1e-13  # rad/s
TOL_TORQUE = 1e-15  # N m, relative to 1 + |T_m|
REF_TABLE = 256  # sines of a grid: from an anchor every REF_TABLE points and a table (rotation_table)


# ----------------------------------------------------------------------------
# event functions on the exact (sampled-mode) solution
# ----------------------------------------------------------------------------
@njit
def g_exact(kind, sigma, P, D, x0, t0, u, mode, tau, buf):
    """(g, dg/dtau) of event function ``kind`` at t0 + tau."""
    wdm, wdl = state_at(P, D, x0, t0, u, mode, tau, buf)
    t = t0 + tau
    if kind == G_CLOSE:
        # a penetration below the rounding level of theta_m - N theta_l is no event
        N = P[P_N]
        tol = 8e-16 * (abs(buf[0]) + N * abs(buf[2]) + P[P_BETA]) + 1e-300
        return sigma * (buf[0] - N * buf[2]) - P[P_BETA] - tol, sigma * (buf[1] - N * buf[3])
    if kind == G_EXIT_SPEED:
        return -sigma * buf[1] - TOL_SPEED, -sigma * wdm
    # rigid separation: -sigma T_g ; derivative by the chain rule
    N = P[P_N]
    J = P[P_JM] + P[P_JL] / (N * N)
    B = P[P_BM] + P[P_BL] / (N * N)
    TL, dTL = load_torque(D, t)
    wddm = (-B * wdm - dTL / N) / J
    tg = gear_torque(P, D, t, buf[1], wdm)
    dtg = P[P_JL] / N * wddm + P[P_BL] / N * wdm + dTL
    return -sigma * tg - TOL_TORQUE * (1.0 + abs(u)), -sigma * dtg


@njit
def cubic_crit(g0, d0, g1, d1, h):
    """Critical points (in (0,1)) of the cubic Hermite through (0,g0,d0 h), (1,g1,d1 h)."""
    # p(s) = g0 + m0 s + c2 s^2 + c3 s^3
    m0 = d0 * h
    m1 = d1 * h
    c2 = 3.0 * (g1 - g0) - 2.0 * m0 - m1
    c3 = 2.0 * (g0 - g1) + m0 + m1
    # p'(s) = m0 + 2 c2 s + 3 c3 s^2
    r1 = -1.0
    r2 = -1.0
    A = 3.0 * c3
    Bq = 2.0 * c2
    Cq = m0
    if abs(A) < 1e-300:
        if abs(Bq) > 1e-300:
            r1 = -Cq / Bq
    else:
        disc = Bq * Bq - 4.0 * A * Cq
        if disc >= 0.0:
            sq = math.sqrt(disc)
            q = -0.5 * (Bq + (sq if Bq >= 0.0 else -sq))
            r1 = q / A
            if q != 0.0:
                r2 = Cq / q
    if r1 > r2:
        r1, r2 = r2, r1
    return r1, r2


@njit
def find_exact(kind, sigma, P, D, x0, t0, u, mode, h, buf):
    """First tau in (0, h] where g crosses to > 0, or -1.0 (exact solution)."""
    g0, d0 = g_exact(kind, sigma, P, D, x0, t0, u, mode, 0.0, buf)
    if g0 > 0.0:
        return 0.0
    g1, d1 = g_exact(kind, sigma, P, D, x0, t0, u, mode, h, buf)
    hi = -1.0
    if g1 > 0.0:
        hi = h
    r1, r2 = cubic_crit(g0, d0, g1, d1, h)
    for r in (r1, r2):
        if 0.0 < r < 1.0:
            gr, _ = g_exact(kind, sigma, P, D, x0, t0, u, mode, r * h, buf)
            if gr > 0.0:
                if hi < 0.0 or r * h < hi:
                    hi = r * h
                break
    if hi < 0.0:
        return -1.0
    lo = 0.0
    for _ in range(200):
        if hi - lo <= 1e-14 * (1.0 + t0):
            break
        mid = 0.5 * (lo + hi)
        gm, _ = g_exact(kind, sigma, P, D, x0, t0, u, mode, mid, buf)
        if gm > 0.0:
            hi = mid
        else:
            lo = mid
    if kind == G_CLOSE:
        return _unguarded_closure(sigma, P, D, x0, t0, u, mode, hi, buf)
    return hi


@njit
def _gap_excess(sigma, P, D, x0, t0, u, mode, tau, buf):
    """sigma delta - beta at t0 + tau, without the rounding guard, and its rate."""
    state_at(P, D, x0, t0, u, mode, tau, buf)
    N = P[P_N]
    return sigma * (buf[0] - N * buf[2]) - P[P_BETA], sigma * (buf[1] - N * buf[3])


@njit
def _unguarded_closure(sigma, P, D, x0, t0, u, mode, hi, buf):
    """Move a closure detected by the guarded function back to where the gap reaches the flank.

    The guard (a penetration of a few ulp of theta_m) decides *whether* the
    teeth met; locating the impact there would hand the energy of that
    overshoot back at every bounce (bounces would never come to rest), so the
    impact is placed at the zero of the unguarded gap, found by bisection on
    [hi - w, hi] with w grown until the gap is open at its left end. If the
    gap is not open anywhere back to the start of the step (a restart on the
    flank at rounding level), ``hi`` is kept.
    """
    g_hi, v = _gap_excess(sigma, P, D, x0, t0, u, mode, hi, buf)
    if g_hi <= 0.0:
        return hi
    w = 4.0 * g_hi / max(abs(v), 1e-300)
    lo = hi
    for _ in range(60):
        lo = hi - w
        if lo <= 0.0:
            lo = 0.0
        g_lo, _ = _gap_excess(sigma, P, D, x0, t0, u, mode, lo, buf)
        if g_lo <= 0.0:
            break
        if lo == 0.0:
            return hi
        w *= 4.0
    for _ in range(200):
        if hi - lo <= 1e-14 * (1.0 + t0):
            break
        mid = 0.5 * (lo + hi)
        gm, _ = _gap_excess(sigma, P, D, x0, t0, u, mode, mid, buf)
        if gm > 0.0:
            hi = mid
        else:
            lo = mid
    return hi


# ----------------------------------------------------------------------------
# mode logic shared by both loops
# ----------------------------------------------------------------------------
@njit
def _enter_after_contact(P, D, t, x, u, sigma):
    """Mode after the bodies meet at zero relative speed on flank sigma.

    Returns (mode, exit_kind). rigid: contact iff sigma T_g >= 0. paper:
    contact iff sigma omega_m > 0 (exit on speed), or if the free motion
    would push through the wall (exit on torque, the wall holds).
    """
    if P[P_CONTACT] == CONTACT_PAPER:
        if sigma * x[1] > 0.0:
            return sigma, G_EXIT_SPEED
    tg = contact_gear_torque(P, D, t, x, u)
    if sigma * tg >= 0.0:
        return sigma, G_EXIT_TORQUE
    return FREE, G_EXIT_TORQUE


@njit
def _record(EV, n_ev, t, typ, side, vrel, eloss, bounced):
    if n_ev < EV.shape[0]:
        EV[n_ev, EV_T] = t
        EV[n_ev, EV_TYPE] = typ
        EV[n_ev, EV_SIDE] = side
        EV[n_ev, EV_VREL] = vrel
        EV[n_ev, EV_ELOSS] = eloss
        EV[n_ev, EV_BOUNCED] = 1.0 if bounced else 0.0
    return n_ev + 1


@njit
def handle_event(kind, sigma, P, D, t, x, u, mode, exitk, EV, n_ev):
    """Apply the reset of an event; returns (mode, exitk, n_ev)."""
    N = P[P_N]
    beta = P[P_BETA]
    if kind == G_CLOSE:
        vrel, eloss, bounced = impact(P, x, sigma)
        n_ev = _record(EV, n_ev, t, _i64(EVT_IMPACT), sigma, vrel, eloss, bounced)
        if bounced:
            return FREE, exitk, n_ev
        m, ek = _enter_after_contact(P, D, t, x, u, sigma)
        if m != FREE:
            n_ev = _record(EV, n_ev, t, _i64(EVT_CONTACT), sigma, 0.0, 0.0, _bool(False))
        return m, ek, n_ev
    # separation from flank sigma = mode
    x[2] = (x[0] - mode * beta) / N
    x[3] = x[1] / N
    if kind == G_EXIT_SPEED:
        wdm, wdl = free_accelerations(P, D, t, x, u)
        if mode * (wdm - N * wdl) > 0.0:
            # the free motion would push through the wall: the wall holds
            return mode, G_EXIT_TORQUE, n_ev
    if beta == 0.0:
        n_ev = _record(EV, n_ev, t, _i64(EVT_FLIP), -mode, 0.0, 0.0, _bool(False))
        return -mode, G_EXIT_TORQUE, n_ev
    n_ev = _record(EV, n_ev, t, _i64(EVT_SEPARATION), mode, 0.0, 0.0, _bool(False))
    return FREE, exitk, n_ev


@njit
def initial_mode(P, D, t, x, u):
    N = P[P_N]
    beta = P[P_BETA]
    if beta == 0.0:
        x[2] = x[0] / N
        x[3] = x[1] / N
        tg = contact_gear_torque(P, D, t, x, u)
        return _i64(1 if tg >= 0.0 else -1), _i64(G_EXIT_TORQUE)
    return _i64(FREE), _i64(G_EXIT_TORQUE)


@njit
def saturate(C, u):
    lim = C[K_LIMIT]
    if u > lim:
        return lim
    if u < -lim:
        return -lim
    return u


@njit
def write_out(OUT, j, t, x, u, mode, cmode, s, x1d, x3d, TL):
    OUT[j, OUT_T] = t
    OUT[j, OUT_THM] = x[0]
    OUT[j, OUT_WM] = x[1]
    OUT[j, OUT_THL] = x[2]
    OUT[j, OUT_WL] = x[3]
    OUT[j, OUT_TORQUE] = u
    OUT[j, OUT_PMODE] = mode
    OUT[j, OUT_CMODE] = cmode
    OUT[j, OUT_S] = s
    OUT[j, OUT_X1D] = x1d
    OUT[j, OUT_X3D] = x3d
    OUT[j, OUT_TL] = TL
    OUT[j, OUT_TZOH] = u  # the held torque; a row at the end of a sample gets the next command (sampled loop)


@njit
def finite(x):
    for i in range(4):
        if not math.isfinite(x[i]):
            return False
    return True


@njit
def rotation_table(W, h):
    """sin and cos (columns 0, 1) of W b h for b < REF_TABLE [W in rad/s, h in s].

    With an anchor sincos(W m h + phase) every REF_TABLE points of a grid t = k h,
    one rotation by row k - m gives sin/cos(W k h + phase) without evaluating them:
    within the rounding of the argument (3e-15 for arguments up to 10 rad).
    """
    tab = np.zeros((REF_TABLE, 2))
    for b in range(REF_TABLE):
        sb, cb = sincos(W * (b * h))
        tab[b, 0] = sb
        tab[b, 1] = cb
    return tab


@njit
def rotate(sa, ca, tab, b):
    """sin/cos(a + W b h) from (sa, ca) = sin/cos(a) and row b of :func:`rotation_table`."""
    return sa * tab[b, 1] + ca * tab[b, 0], ca * tab[b, 1] - sa * tab[b, 0]
