"""The friction law of both bodies: Coulomb and breakaway levels, a Stribeck curve, sticking.

Brandenburg 1987/89, Marton & Lantos 2009 (the paper's refs [4], [5], [24]). Each body i (motor,
load) has a kinetic level F_c,i, a breakaway level F_s,i >= F_c,i and an optional Stribeck curve::

    F_i(v) = F_c,i + (F_s,i - F_c,i) exp(-(v / v_s)^2)     (v_s = 0: F_i = F_c,i)

Its *direction* d_i is +1 / -1 while it slips (friction torque -d_i F_i(omega_i)) or 0 while it
sticks (omega_i = 0, theta_i held). With T_app,i the torque on body i without its friction (input,
viscous damping, mesh, load torque):

* a slipping body whose speed reaches zero sticks if |T_app,i| <= F_s,i, else it slips on in the
  direction of T_app,i (its speed changes sign);
* a sticking body breaks away when |T_app,i| exceeds F_s,i, in the direction of T_app,i.

Event functions (crossing to > 0, with a rounding guard): a slipping body's stop -d_i omega_i, a
stuck body's breakaway |T_app,i| - F_s,i. Within a step the Stribeck level is held at its value at
the step's start in the sampled driver (exact for Coulomb and static friction), evaluated
continuously by the DOPRI5 stepper. A rigid pair sticks and slips as one:
:func:`gearplay.model.modes.resolve_pair`.
"""

from __future__ import annotations

import math

from gearplay._jit import njit
from gearplay.layout import EK_BREAK_L, EK_BREAK_M, EK_STOP_L, EK_STOP_M, P_FCL, P_FCM, P_FSL, P_FSM, P_VSTR

__all__ = ["friction_level", "friction_levels", "resolve_body", "body_events", "body_event_g", "TOL_SPEED_R",
           "TOL_TORQUE_R"]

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
def body_events(P, mode, dm, dl, kinds, sigmas, n):
    """Append each body's friction event (its stop while slipping, its breakaway while stuck); returns n."""
    if P[P_FSM] > 0.0:
        kinds[n] = EK_BREAK_M if dm == 0 else EK_STOP_M
        sigmas[n] = mode
        n += 1
    if P[P_FSL] > 0.0:
        kinds[n] = EK_BREAK_L if dl == 0 else EK_STOP_L
        sigmas[n] = mode
        n += 1
    return n


@njit
def body_event_g(kind, P, x, am, al, dm, dl, u, TL, tm, tl, dtm, dtl):
    """(g, dg/dt) of a body's friction event; tm, tl: the applied torques, dtm, dtl: their rates."""
    if kind == EK_STOP_M:
        return -dm * x[1] - TOL_SPEED_R, -dm * am
    if kind == EK_STOP_L:
        return -dl * x[3] - TOL_SPEED_R, -dl * al
    if kind == EK_BREAK_M:
        s = 1.0 if tm >= 0.0 else -1.0
        return abs(tm) - P[P_FSM] - TOL_TORQUE_R * (1.0 + abs(u)), s * dtm
    s = 1.0 if tl >= 0.0 else -1.0
    return abs(tl) - P[P_FSL] - TOL_TORQUE_R * (1.0 + abs(TL)), s * dtl
