"""The compiled simulation engine: sampled-data (exact) and continuous-time (DOPRI5).

Both loops share the event machinery of :mod:`gearplay.plant`:

* event functions g(tau) are written so that an event is g crossing from
  <= 0 to > 0 (closure: sigma delta - beta; rigid separation: -sigma T_g;
  paper separation: -sigma omega_m);
* candidates are detected from the values and slopes at both ends of a step
  plus the extrema of their cubic Hermite interpolant (a graze inside a step
  is not missed), then located by one-sided bisection, which treats
  g(0) = 0 as "not yet crossed": after a bounce or a separation the solver
  restarts *on* the flank without re-detecting the event it just handled,
  while a genuine re-closure later in the step is still found;
* the state is then reset exactly on the flank (theta_l = (theta_m -
  sigma beta)/N) and integration restarts.

Sampled-data mode: the torque is held over each sample, each mode is linear
with constant input and a sinusoidal load torque, so the step is the closed
form of :func:`gearplay.plant.axis_step`; events are located on that exact
solution (to ~1e-13 s).

Continuous mode (``sample_rate = 0``): Dormand-Prince 5(4) with its
4th-order dense output, steps clipped to the reference's discontinuity
times; plant events are located on the dense output, and so are switches of
the controller's supervisor (the controller's mode is frozen during a step,
so the right-hand side stays smooth and pure).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import njit
from .control.kernels import law, post_sample, supervise
from .plant import (
    CONTACT_PAPER,
    EV_CONTACT,
    EV_FLIP,
    EV_IMPACT,
    EV_SEPARATION,
    FREE,
    P_BETA,
    P_BL,
    P_BM,
    P_CONTACT,
    P_JL,
    P_JM,
    P_N,
    contact_gear_torque,
    free_accelerations,
    gear_torque,
    impact,
    load_torque,
    state_at,
)
from .control.paper_smc import K_LIMIT

OUT_COLS = 12  # t, theta_m, omega_m, theta_l, omega_l, torque, plant_mode, controller_mode, s, x1d, x3d, T_L
EV_COLS = 6  # t, type, side, v_rel, energy_lost, bounced

STATUS_OK, STATUS_EVENT_BUDGET, STATUS_NONFINITE, STATUS_STEP_BUDGET = 0, 1, 2, 3

G_CLOSE, G_EXIT_TORQUE, G_EXIT_SPEED = 0, 1, 2
# rounding guards of the event functions: a crossing smaller than these is no event
TOL_SPEED = 1e-13  # rad/s
TOL_TORQUE = 1e-15  # N m, relative to 1 + |T_m|


# ----------------------------------------------------------------------------
# event functions on the exact (sampled-mode) solution
# ----------------------------------------------------------------------------
@njit
def _g_exact(kind, sigma, P, D, x0, t0, u, mode, tau, buf):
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
def _cubic_crit(g0, d0, g1, d1, h):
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
def _find_exact(kind, sigma, P, D, x0, t0, u, mode, h, buf):
    """First tau in (0, h] where g crosses to > 0, or -1.0 (exact solution)."""
    g0, d0 = _g_exact(kind, sigma, P, D, x0, t0, u, mode, 0.0, buf)
    if g0 > 0.0:
        return 0.0
    g1, d1 = _g_exact(kind, sigma, P, D, x0, t0, u, mode, h, buf)
    hi = -1.0
    if g1 > 0.0:
        hi = h
    r1, r2 = _cubic_crit(g0, d0, g1, d1, h)
    for r in (r1, r2):
        if 0.0 < r < 1.0:
            gr, _ = _g_exact(kind, sigma, P, D, x0, t0, u, mode, r * h, buf)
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
        gm, _ = _g_exact(kind, sigma, P, D, x0, t0, u, mode, mid, buf)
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
        EV[n_ev, 0] = t
        EV[n_ev, 1] = typ
        EV[n_ev, 2] = side
        EV[n_ev, 3] = vrel
        EV[n_ev, 4] = eloss
        EV[n_ev, 5] = 1.0 if bounced else 0.0
    return n_ev + 1


@njit
def _handle_event(kind, sigma, P, D, t, x, u, mode, exitk, EV, n_ev):
    """Apply the reset of an event; returns (mode, exitk, n_ev)."""
    N = P[P_N]
    beta = P[P_BETA]
    if kind == G_CLOSE:
        vrel, eloss, bounced = impact(P, x, sigma)
        n_ev = _record(EV, n_ev, t, EV_IMPACT, sigma, vrel, eloss, bounced)
        if bounced:
            return FREE, exitk, n_ev
        m, ek = _enter_after_contact(P, D, t, x, u, sigma)
        if m != FREE:
            n_ev = _record(EV, n_ev, t, EV_CONTACT, sigma, 0.0, 0.0, False)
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
        n_ev = _record(EV, n_ev, t, EV_FLIP, -mode, 0.0, 0.0, False)
        return -mode, G_EXIT_TORQUE, n_ev
    n_ev = _record(EV, n_ev, t, EV_SEPARATION, mode, 0.0, 0.0, False)
    return FREE, exitk, n_ev


@njit
def _initial_mode(P, D, t, x, u):
    N = P[P_N]
    beta = P[P_BETA]
    delta = x[0] - N * x[2]
    if beta == 0.0:
        x[2] = x[0] / N
        x[3] = x[1] / N
        tg = contact_gear_torque(P, D, t, x, u)
        return (1 if tg >= 0.0 else -1), G_EXIT_TORQUE
    return FREE, G_EXIT_TORQUE


@njit
def _saturate(C, u):
    lim = C[K_LIMIT]
    if u > lim:
        return lim
    if u < -lim:
        return -lim
    return u


@njit
def _write_out(OUT, j, t, x, u, mode, cmode, s, x1d, x3d, TL):
    OUT[j, 0] = t
    OUT[j, 1] = x[0]
    OUT[j, 2] = x[1]
    OUT[j, 3] = x[2]
    OUT[j, 4] = x[3]
    OUT[j, 5] = u
    OUT[j, 6] = mode
    OUT[j, 7] = cmode
    OUT[j, 8] = s
    OUT[j, 9] = x1d
    OUT[j, 10] = x3d
    OUT[j, 11] = TL


@njit
def _finite(x):
    for i in range(4):
        if not math.isfinite(x[i]):
            return False
    return True


# ----------------------------------------------------------------------------
# sampled-data loop
# ----------------------------------------------------------------------------
@njit
def run_sampled(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail):
    """Sampled-data closed loop, torque held over each sample of length h [s].

    Writes OUT rows at multiples of out_dt and events into EV. Returns
    (status, n_out, n_events). On failure ``fail`` holds (t, x).
    """
    x = x0.copy()
    buf = np.empty(4)
    n_out = OUT.shape[0]
    n_ev = 0
    j = 0
    k = 0
    mode = FREE
    exitk = G_EXIT_TORQUE
    n_samples = int(math.ceil(duration / h - 1e-9))
    u = 0.0
    cmode = 0
    s = 0.0
    for k in range(n_samples):
        tk = k * h
        t_end = min((k + 1) * h, duration)
        if k == n_samples - 1:
            t_end = duration
        cmode = supervise(C, CS, tk, x)
        ur, s, x1d, x3d = law(C, CS, tk, x, cmode, R, RT, RV)
        u = _saturate(C, ur)
        post_sample(C, CS, tk, x, u, cmode)
        if k == 0:
            mode, exitk = _initial_mode(P, D, tk, x, u)
        t = tk
        while True:
            t_out = j * out_dt
            is_out = False
            stop = t_end
            if j < n_out and t_out <= t_end + 1e-12 * (1.0 + t_end):
                if t_out > t_end:
                    t_out = t_end
                stop = max(t_out, t)
                is_out = True
            tau = stop - t
            # earliest event in (0, tau]
            best = -1.0
            bkind = -1
            bsig = 0
            if tau > 0.0:
                if mode == FREE:
                    for sig in (1, -1):
                        te = _find_exact(G_CLOSE, sig, P, D, x, t, u, mode, tau, buf)
                        if te >= 0.0 and (best < 0.0 or te < best):
                            best = te
                            bkind = G_CLOSE
                            bsig = sig
                else:
                    te = _find_exact(exitk, mode, P, D, x, t, u, mode, tau, buf)
                    if te >= 0.0:
                        best = te
                        bkind = exitk
                        bsig = mode
            if best >= 0.0:
                state_at(P, D, x, t, u, mode, best, buf)
                x[:] = buf
                t = t + best
                mode, exitk, n_ev = _handle_event(bkind, bsig, P, D, t, x, u, mode, exitk, EV, n_ev)
                if n_ev > max_events or not _finite(x):
                    fail[0] = t
                    fail[1:5] = x
                    return (STATUS_EVENT_BUDGET if n_ev > max_events else STATUS_NONFINITE), j, n_ev
                continue
            if tau > 0.0:
                state_at(P, D, x, t, u, mode, tau, buf)
                x[:] = buf
                t = stop
            if not _finite(x):
                fail[0] = t
                fail[1:5] = x
                return STATUS_NONFINITE, j, n_ev
            if is_out:
                TL, _ = load_torque(D, t)
                _, _, rx1d, rx3d = law(C, CS, t, x, cmode, R, RT, RV)
                _write_out(OUT, j, t, x, u, mode, cmode, s, rx1d, rx3d, TL)
                j += 1
                continue
            break
    return STATUS_OK, j, n_ev
