"""Exact propagation of a linear mode over a step: the tables [Phi Gamma S q] on dyadic steps.

Every linear mode of a contact model (:mod:`gearplay.model.contact`) is::

    x' = A x + g + E T_L(t) + b q(t),   T_L = off + amp (cos(phi) sin(W t) + sin(phi) cos(W t)),

g the constant forcing of the step (input, friction, preload, the T_L offset), q the actuator lag's
part of the motor torque (``[actuator] lag`` tau_a: q' = -q / tau_a; 0 without a lag). Over a step
tau from t::

    x(t + tau) = Phi x + Gamma g + S (sin W t, cos W t) + c q(t)

and one table row block ``TAB[lm, lev]`` (4 x NZ: columns x (4), g (4), sin, cos, q) holds
[Phi Gamma S c] for the step tau_lev = h / 2^lev of the sample period h. How a row block is made
depends on the mode (``LK_*``, returned by the contact model's ``mode_matrix``):

* ``LK_AXES`` -- two free axes, each theta' = omega, omega' = -a omega + (forcing), in closed form
  with E1 = (1 - exp(-a tau))/a, E2 = (tau - E1)/a (series for a tau < 1e-3, exact at a = 0) and
  the sinusoid's particular solution omega_p = P_p sin W t + Q_p cos W t,
  P_p = (a c_s + W c_c)/(a^2 + W^2), Q_p = (a c_c - W c_s)/(a^2 + W^2); a stuck axis stays;
* ``LK_PAIR`` -- the rigid pair: one such axis on the motor side, the load following it (its rows
  of A and E are the motor's over N): x_l(tau) - x_l0 = (x_m(tau) - x_m0 - tau g_m)/N + tau g_l;
* ``LK_COUPLED`` -- (the engaged elastic mesh) the top rows of expm(M tau) of the augmented system
  z = (x, g, sin W t, cos W t), z' = M z, M = [[A, I, E amp cos(phi), E amp sin(phi)], [0, 0, 0],
  [0, 0, Omega]], Omega = [[0, W], [-W, 0]] (Van Loan 1978): scaling and squaring of a Taylor
  series (norm <= 1/2 before squaring, terms down to 1e-18 relative).

The closed forms keep a stiff axis (B / J up to 1e15 1/s) exact, where scaling and squaring would
lose the slow parts. The lag column c = int_0^tau exp(A (tau - s)) b exp(-s / tau_a) ds is the top
right column of expm([[A, b], [0, -1/tau_a]] tau), computed on its own, so that a lag far below the
step cannot spoil Phi; below tau / 40 it is tau_a Phi (I + tau_a A)^-1 b (exp(-tau / tau_a) < 5e-18
left out), exact in the limit of the ideal actuator. ``ROT[:, 2]`` = exp(-tau / tau_a) decays q.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.layout import D_AMP, D_PHASE, D_W, LK_AXES, LK_COUPLED, LK_PAIR, P_N

LEVELS = 63  # dyadic levels 0..62: h / 2^62 ~ 2e-23 s at 10 kHz; positions in a sample are int64 units of h / 2^62
UNIT_LEVEL = LEVELS - 1
NZ = 11  # columns of a row block: x (4), g (4), sin, cos, q (the actuator's lag)
COL_G, COL_S, COL_C, COL_Q = 4, 8, 9, 10

__all__ = ["LEVELS", "UNIT_LEVEL", "NZ", "new_tables", "fill_rotations", "new_work", "fill_block", "step", "fast_step",
           "e1e2"]


@njit
def e1e2(a, tau):
    """E1 = (1 - exp(-a tau))/a and E2 = int_0^tau E1 (exact limits at a -> 0)."""
    z = a * tau
    if abs(z) < 1e-3:
        e2 = tau * tau * 0.5 * (1.0 - z / 3.0 + z * z / 12.0 - z * z * z / 60.0)
        e1 = tau * (1.0 - z * 0.5 + z * z / 6.0 - z * z * z / 24.0)
        return e1, e2
    e1 = -math.expm1(-z) / a
    return e1, (tau - e1) / a


@njit
def _axis(blk, r_th, r_w, c_th, c_w, a, e, D, tau, stuck):
    """Rows r_th (theta) and r_w (omega) of an axis theta' = omega + g_th, omega' = -a omega + g_w + e T_L
    whose state columns are c_th, c_w (the slaved load of the pair reads the motor's)."""
    if stuck:
        blk[r_th, c_th] = 1.0
        blk[r_w, c_w] = 1.0
        blk[r_th, COL_G + r_th] = tau
        blk[r_w, COL_G + r_w] = tau
        return
    e1, e2 = e1e2(a, tau)
    ex = 1.0 - a * e1  # exp(-a tau)
    blk[r_th, c_th] = 1.0
    blk[r_th, c_w] = e1
    blk[r_w, c_w] = ex
    blk[r_th, COL_G + r_th] = tau
    blk[r_th, COL_G + r_w] = e2
    blk[r_w, COL_G + r_w] = e1
    amp = D[D_AMP]
    if e == 0.0 or amp == 0.0:
        return
    W = D[D_W]
    cs = e * amp * math.cos(D[D_PHASE])  # forcing c_s sin(W t) + c_c cos(W t), absolute t
    cc = e * amp * math.sin(D[D_PHASE])
    if W == 0.0:  # sin(0 t) = 0, cos(0 t) = 1: a constant
        blk[r_th, COL_C] = cc * e2
        blk[r_w, COL_C] = cc * e1
        return
    den = a * a + W * W
    Pp = (a * cs + W * cc) / den
    Qp = (a * cc - W * cs) / den
    sw = math.sin(W * tau)
    half = math.sin(0.5 * W * tau)
    cm1 = -2.0 * half * half  # cos(W tau) - 1
    cw = 1.0 + cm1
    blk[r_w, COL_S] = Pp * cw - Qp * sw - Pp * ex
    blk[r_w, COL_C] = Pp * sw + Qp * cw - Qp * ex
    blk[r_th, COL_S] = (Pp * sw + Qp * cm1) / W - Pp * e1
    blk[r_th, COL_C] = (-Pp * cm1 + Qp * sw) / W - Qp * e1


@njit
def _expm(M, out, t1, t2):
    """expm(M) into ``out`` (n x n): Taylor on M / 2^s (||M / 2^s||_1 <= 1/2), then s squarings."""
    n = M.shape[0]
    nrm = 0.0
    for j in range(n):
        cs = 0.0
        for i in range(n):
            cs += abs(M[i, j])
        nrm = max(nrm, cs)
    s = 0
    while nrm > 0.5:
        nrm *= 0.5
        s += 1
    sc = 0.5 ** s
    for i in range(n):
        for j in range(n):
            out[i, j] = 1.0 if i == j else 0.0
            t1[i, j] = out[i, j]
    for kk in range(1, 40):
        for i in range(n):
            for j in range(n):
                acc = 0.0
                for m in range(n):
                    acc += t1[i, m] * M[m, j]
                t2[i, j] = acc * sc / kk
        big = 0.0
        tot = 0.0
        for i in range(n):
            for j in range(n):
                t1[i, j] = t2[i, j]
                out[i, j] += t2[i, j]
                big = max(big, abs(t2[i, j]))
                tot = max(tot, abs(out[i, j]))
        if big <= 1e-18 * tot:
            break
    for _ in range(s):
        for i in range(n):
            for j in range(n):
                acc = 0.0
                for m in range(n):
                    acc += out[i, m] * out[m, j]
                t2[i, j] = acc
        for i in range(n):
            for j in range(n):
                out[i, j] = t2[i, j]


@njit
def _coupled(blk, A, E, D, tau, WK):
    """Rows 0..3, columns 0..9 of expm of the augmented system (no lag)."""
    M = WK[0]
    M[:, :] = 0.0
    W = D[D_W]
    ca = D[D_AMP] * math.cos(D[D_PHASE])
    sa = D[D_AMP] * math.sin(D[D_PHASE])
    for i in range(4):
        for j in range(4):
            M[i, j] = A[i, j] * tau
        M[i, 4 + i] = tau
        M[i, COL_S] = E[i] * ca * tau
        M[i, COL_C] = E[i] * sa * tau
    M[COL_S, COL_C] = W * tau
    M[COL_C, COL_S] = -W * tau
    X = WK[1]
    _expm(M[:10, :10], X[:10, :10], WK[2][:10, :10], WK[3][:10, :10])
    for i in range(4):
        for j in range(10):
            blk[i, j] = X[i, j]


@njit
def _lag_column(blk, A, b, lag, tau, WK):
    """Column q: c = int_0^tau exp(A (tau - s)) b exp(-s/lag) ds = lag (Phi - exp(-tau/lag) I) (I + lag A)^-1 b.

    A lag far below the step (tau / lag > 40, lag ||A|| < 1/2): that formula with exp(-tau/lag) < 5e-18
    left blk and (I + lag A)^-1 b summed as a Neumann series (Phi: the block's first columns);
    otherwise the top-right column of expm([[A, b], [0, -1/lag]] tau), whose two scales are then alike.
    """
    nA = 0.0
    for j in range(4):
        cs = 0.0
        for i in range(4):
            cs += abs(A[i, j])
        nA = max(nA, cs)
    if tau > 40.0 * lag and lag * nA < 0.5:
        v = WK[2][0, :4]
        w = WK[2][1, :4]
        for i in range(4):
            v[i] = b[i]
            w[i] = b[i]
        for _ in range(60):  # w = sum_k (-lag A)^k b
            big = 0.0
            for i in range(4):
                acc = 0.0
                for m in range(4):
                    acc -= lag * A[i, m] * v[m]
                WK[2][2, i] = acc
            for i in range(4):
                v[i] = WK[2][2, i]
                w[i] += v[i]
                big = max(big, abs(v[i]))
            if big <= 1e-17 * max(abs(w[0]), abs(w[1]), abs(w[2]), abs(w[3]), 1e-300):
                break
        for i in range(4):
            blk[i, COL_Q] = lag * (blk[i, 0] * w[0] + blk[i, 1] * w[1] + blk[i, 2] * w[2] + blk[i, 3] * w[3])
        return
    M = WK[0]
    M[:5, :5] = 0.0
    for i in range(4):
        for j in range(4):
            M[i, j] = A[i, j] * tau
        M[i, 4] = b[i] * tau
    M[4, 4] = -tau / lag
    X = WK[1]
    _expm(M[:5, :5], X[:5, :5], WK[2][:5, :5], WK[3][:5, :5])
    for i in range(4):
        blk[i, COL_Q] = X[i, 4]


@njit
def fill_block(P, D, kind, A, E, b, lag, tau, blk, WK):
    """The row block [Phi Gamma S c] (4 x NZ) of a linear mode (``A, E, b``: its ``mode_matrix``) over tau."""
    blk[:, :] = 0.0
    if kind == LK_AXES:
        _axis(blk, 0, 1, 0, 1, -A[1, 1], E[1], D, tau, A[0, 1] == 0.0)
        _axis(blk, 2, 3, 2, 3, -A[3, 3], E[3], D, tau, A[2, 3] == 0.0)
    elif kind == LK_PAIR:
        _axis(blk, 0, 1, 0, 1, -A[1, 1], E[1], D, tau, A[0, 1] == 0.0)
        iN = 1.0 / P[P_N]
        for j in range(COL_Q):  # the load follows the motor: x_l(tau) = x_l0 + (x_m(tau) - x_m0) / N
            blk[2, j] = blk[0, j] * iN
            blk[3, j] = blk[1, j] * iN
        blk[2, 0] -= iN
        blk[3, 1] -= iN
        blk[2, 2] += 1.0
        blk[3, 3] += 1.0
        # ... except for the forcing of its own rows: g_l enters x_l' directly, g_m only through x_m
        blk[2, COL_G] -= tau * iN
        blk[3, COL_G + 1] -= tau * iN
        blk[2, COL_G + 2] += tau
        blk[3, COL_G + 3] += tau
    else:
        _coupled(blk, A, E, D, tau, WK)
    if lag > 0.0:
        _lag_column(blk, A, b, lag, tau, WK)


@njit
def new_tables(h, n_lm):
    """Empty lazy tables for sample period h and ``n_lm`` linear modes: (TAB, READY, ROT, TAU).

    ``READY[lm, lev]`` is 0 until block (lm, lev) is filled, then 1 + its ``LK_*`` kind
    (:func:`fast_step` reads it)."""
    TAB = np.zeros((n_lm, LEVELS, 4, NZ))
    READY = np.zeros((n_lm, LEVELS), dtype=np.int8)  # 0: not yet, else 1 + the mode's LK_* kind
    ROT = np.zeros((LEVELS, 3))
    TAU = np.zeros(LEVELS)
    for j in range(LEVELS):
        TAU[j] = h * 0.5 ** j
    return TAB, READY, ROT, TAU


@njit
def fill_rotations(D, ROT, TAU, lag):
    """cos / sin(W tau_j) and the lag's decay exp(-tau_j / lag) (1 without a lag) of every level."""
    for j in range(TAU.shape[0]):
        ROT[j, 0] = math.cos(D[D_W] * TAU[j])
        ROT[j, 1] = math.sin(D[D_W] * TAU[j])
        ROT[j, 2] = math.exp(-TAU[j] / lag) if lag > 0.0 else 1.0


@njit
def new_work():
    """Work arrays of :func:`fill_block`: A (4 x 4), E and b (4 each, in one array of 8), NZ x NZ matrices."""
    return np.zeros((4, 4)), np.zeros(8), np.zeros((4, NZ, NZ))


@njit
def step(TAB, ROT, lm, lev, x, g, sc, out, out_sc):
    """One step of level ``lev``: x -> out, (sin W t, cos W t) = sc -> out_sc; x[4] = q (the lag) decays."""
    r = TAB[lm, lev]
    for i in range(4):
        out[i] = (r[i, 0] * x[0] + r[i, 1] * x[1] + r[i, 2] * x[2] + r[i, 3] * x[3]
                  + r[i, 4] * g[0] + r[i, 5] * g[1] + r[i, 6] * g[2] + r[i, 7] * g[3] + r[i, 8] * sc[0]
                  + r[i, 9] * sc[1] + r[i, 10] * x[4])
    out[4] = x[4] * ROT[lev, 2]
    c = ROT[lev, 0]
    s = ROT[lev, 1]
    out_sc[0] = sc[0] * c + sc[1] * s
    out_sc[1] = sc[1] * c - sc[0] * s


@njit
def fast_step(TAB, ROT, kind, lm, x, g, sc, out, out_sc):
    """:func:`step` of level 0 using the block's structure: a free axis reads only its own columns, the
    slaved pair's load follows the motor; a coupled mode is the full product."""
    if kind == LK_COUPLED:
        step(TAB, ROT, lm, 0, x, g, sc, out, out_sc)
        return
    r = TAB[lm, 0]
    for i in range(2):
        out[i] = (r[i, 0] * x[0] + r[i, 1] * x[1] + r[i, 4] * g[0] + r[i, 5] * g[1] + r[i, 8] * sc[0]
                  + r[i, 9] * sc[1] + r[i, 10] * x[4])
    if kind == LK_AXES:
        for i in range(2, 4):
            out[i] = (r[i, 2] * x[2] + r[i, 3] * x[3] + r[i, 6] * g[2] + r[i, 7] * g[3] + r[i, 8] * sc[0]
                      + r[i, 9] * sc[1] + r[i, 10] * x[4])
    else:
        out[2] = r[2, 2] * x[2] + r[2, 0] * x[0] + r[2, 1] * x[1] + r[2, 4] * g[0] + r[2, 5] * g[1] + r[2, 8] * sc[0] + r[2, 9] * sc[1] + r[2, 10] * x[4]
        out[3] = r[3, 3] * x[3] + r[3, 1] * x[1] + r[3, 5] * g[1] + r[3, 8] * sc[0] + r[3, 9] * sc[1] + r[3, 10] * x[4]
    out[4] = x[4] * ROT[0, 2]
    c = ROT[0, 0]
    s = ROT[0, 1]
    out_sc[0] = sc[0] * c + sc[1] * s
    out_sc[1] = sc[1] * c - sc[0] * s
