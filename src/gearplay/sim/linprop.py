"""Exact propagation of the realistic plant's linear modes: matrix exponentials on dyadic steps.

Every mode of :mod:`gearplay.model.realistic` (FREE, elastic engaged, rigid
pair; each body slipping or stuck) is linear with a constant forcing g
(input, friction, preload) and a sinusoidal load torque::

    x' = A x + g + E T_L(t),   T_L = off + amp (cos(phi) sin(W t) + sin(phi) cos(W t))

With the augmented state z = (x, g, sin W t, cos W t) this is z' = M z,
M = [[A, I, E amp cos(phi), E amp sin(phi)], [0, 0, 0], [0, 0, Omega]],
Omega = [[0, W], [-W, 0]], and over a step tau (Van Loan 1978)::

    x(t + tau) = Phi x + Gamma g + S (sin W t, cos W t),   [Phi Gamma S] = top rows of expm(M tau)

(E amp off is added to g). With an actuator lag tau_a ([actuator] lag, ``P_LAG``)
the motor torque is T_m(t) = u + q(t), q' = -q / tau_a (u the held command): q
is an 11th augmented component, coupled into x through the input column b
of the mode (b_1 = 1/J_m free or engaged, b = (0, 1/J, 0, 1/(J N)) for the
rigid pair, 0 for a stuck motor); the loop keeps q in x[4] and a step decays
it exactly (``ROT[:, 2]`` = exp(-tau_j / tau_a)). Without a lag that column
and row are zero, so the other blocks are bit-identical to the 10 x 10 ones.
The blocks are tabulated lazily for the dyadic
steps tau_j = h / 2^j, j = 0 .. LEVELS - 1, of the sample period h: a sample
is one step of level 0, a bisection halves the step (one product per
halving), and any other time in a sample is reached through the binary
expansion of tau / h. expm itself: scaling and squaring of a Taylor series
(norm <= 1/2 before squaring, terms down to 1e-18 relative), 10 x 10.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.layout import (
    CONTACT_ELASTIC,
    D_AMP,
    D_OFFSET,
    D_PHASE,
    D_W,
    FREE,
    P_BETA,
    P_BL,
    P_BM,
    P_CMESH,
    P_CONTACT,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_KMESH,
    P_LAG,
    P_N,
)
from gearplay.model.realistic import friction_levels, pair_inertia

LEVELS = 63  # dyadic levels 0..62: h / 2^62 ~ 2e-23 s at 10 kHz; positions in a sample are int64 units of h / 2^62
UNIT_LEVEL = LEVELS - 1
N_LM = 12  # linear modes: 3 types (free, engaged, pair) x motor stuck x load stuck
NZ = 11  # augmented state: x (4), g (4), sin, cos, q (the actuator's lag)
T_FREE, T_ENGAGED, T_PAIR = 0, 1, 2


@njit
def linear_mode(P, mode, dm, dl):
    """Index of the linear mode: type * 4 + 2 (motor stuck) + (load stuck)."""
    if mode == FREE:
        typ = T_FREE
    elif P[P_CONTACT] == CONTACT_ELASTIC:
        typ = T_ENGAGED
    else:
        typ = T_PAIR
        sm = 1 if (dm == 0 and (P[P_FSM] > 0.0 or P[P_FSL] > 0.0)) else 0
        return typ * 4 + 3 * sm
    sm = 1 if (dm == 0 and P[P_FSM] > 0.0) else 0
    sl = 1 if (dl == 0 and P[P_FSL] > 0.0) else 0
    return typ * 4 + 2 * sm + sl


@njit
def input_column(P, lm, b):
    """b (4): the coefficient of the motor torque in x' of linear mode ``lm``."""
    b[:] = 0.0
    typ = lm // 4
    sm = (lm // 2) % 2 == 1
    if sm:
        return
    if typ == T_PAIR:
        J, _ = pair_inertia(P)
        b[1] = 1.0 / J
        b[3] = 1.0 / (J * P[P_N])
        return
    b[1] = 1.0 / P[P_JM]


@njit
def mode_matrix(P, lm, A, E):
    """A (4 x 4) and E (4, the coefficient of T_L) of linear mode ``lm``."""
    N = P[P_N]
    Jm = P[P_JM]
    Jl = P[P_JL]
    typ = lm // 4
    sm = (lm // 2) % 2 == 1
    sl = lm % 2 == 1
    A[:, :] = 0.0
    E[:] = 0.0
    if typ == T_PAIR:
        if sm:
            return
        J, B = pair_inertia(P)
        A[0, 1] = 1.0
        A[1, 1] = -B / J
        A[2, 1] = 1.0 / N
        A[3, 1] = -B / (J * N)
        E[1] = -1.0 / (N * J)
        E[3] = -1.0 / (N * N * J)
        return
    k = P[P_KMESH] if typ == T_ENGAGED else 0.0
    c = P[P_CMESH] if typ == T_ENGAGED else 0.0
    if not sm:
        A[0, 1] = 1.0
        A[1, 0] = -k / (N * N * Jm)
        A[1, 1] = (-P[P_BM] - c / (N * N)) / Jm
        A[1, 2] = k / (N * Jm)
        A[1, 3] = c / (N * Jm)
    if not sl:
        A[2, 3] = 1.0
        A[3, 0] = k / (N * Jl)
        A[3, 1] = c / (N * Jl)
        A[3, 2] = -k / Jl
        A[3, 3] = (-P[P_BL] - c) / Jl
        E[3] = -1.0 / Jl


@njit
def forcing(P, D, x, u, mode, dm, dl, lm, g):
    """The constant forcing g of the step (input, friction held at the speeds of x, preload, T_L offset)."""
    N = P[P_N]
    typ = lm // 4
    sm = (lm // 2) % 2 == 1
    sl = lm % 2 == 1
    fm, fl = friction_levels(P, x)
    off = D[D_OFFSET]
    g[:] = 0.0
    if typ == T_PAIR:
        if sm:
            return
        J, _ = pair_inertia(P)
        a = (u - off / N - dm * (fm + fl / N)) / J
        g[1] = a
        g[3] = a / N
        return
    pre = mode * P[P_KMESH] * P[P_BETA] / N if typ == T_ENGAGED else 0.0  # sigma k beta / N
    if not sm:
        g[1] = (u - dm * fm + pre / N) / P[P_JM]
    if not sl:
        g[3] = (-pre - dl * fl - off) / P[P_JL]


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
        # t1 <- t1 (M sc) / kk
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
def new_tables(h):
    """Empty lazy tables for sample period h: (TAB, READY, ROT, TAU)."""
    TAB = np.zeros((N_LM, LEVELS, 4, NZ))
    READY = np.zeros((N_LM, LEVELS), dtype=np.bool_)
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
    """Work arrays of :func:`ensure`: A (4 x 4), E (4 and the input column b, 4), then NZ x NZ matrices (M, expm, scratch x 2)."""
    return np.zeros((4, 4)), np.zeros(8), np.zeros((4, NZ, NZ))


@njit
def ensure(P, D, TAB, READY, TAU, lm, lev, A, E, WK):
    """Tabulate [Phi Gamma S] of linear mode lm for step TAU[lev] (once); A, E, WK: :func:`new_work`."""
    if READY[lm, lev]:
        return
    mode_matrix(P, lm, A, E[:4])
    lag = P[P_LAG]
    if lag > 0.0:
        input_column(P, lm, E[4:])
    M = WK[0]
    M[:, :] = 0.0
    tau = TAU[lev]
    W = D[D_W]
    ca = D[D_AMP] * math.cos(D[D_PHASE])
    sa = D[D_AMP] * math.sin(D[D_PHASE])
    for i in range(4):
        for j in range(4):
            M[i, j] = A[i, j] * tau
        M[i, 4 + i] = tau
        M[i, 8] = E[i] * ca * tau
        M[i, 9] = E[i] * sa * tau
        if lag > 0.0:
            M[i, 10] = E[4 + i] * tau
    if lag > 0.0:
        M[10, 10] = -tau / lag
    M[8, 9] = W * tau
    M[9, 8] = -W * tau
    out = WK[1]
    _expm(M, out, WK[2], WK[3])
    for i in range(4):
        for j in range(NZ):
            TAB[lm, lev, i, j] = out[i, j]
    READY[lm, lev] = True


@njit
def step(TAB, ROT, lm, lev, x, g, sc, out, out_sc):
    """One step of level ``lev``: x -> out, (sin W t, cos W t) = sc -> out_sc; x[4] = q (the lag) decays."""
    for i in range(4):
        r = TAB[lm, lev, i]
        out[i] = (r[0] * x[0] + r[1] * x[1] + r[2] * x[2] + r[3] * x[3]
                  + r[4] * g[0] + r[5] * g[1] + r[6] * g[2] + r[7] * g[3] + r[8] * sc[0] + r[9] * sc[1]
                  + r[10] * x[4])
    out[4] = x[4] * ROT[lev, 2]
    c = ROT[lev, 0]
    s = ROT[lev, 1]
    out_sc[0] = sc[0] * c + sc[1] * s
    out_sc[1] = sc[1] * c - sc[0] * s
