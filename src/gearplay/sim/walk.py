"""Inside one sample: the exact walk of a linear mode to its first event, on a dyadic time grid.

Used by the sampled driver (:mod:`gearplay.sim.driver`) whenever a sample cannot be taken in one
step. Positions inside a sample are integers in units of h / 2^62, so every step is a product of
tabulated ones (:mod:`gearplay.sim.propagator`) and the event location is exact in time to
~1e-23 s:

* the sample is walked in pieces of h / 8; after each piece the active event functions of the
  contact model (``active_events``, ``event_g``) are evaluated; a crossing (some g > 0) is located
  by dyadic bisection down to 1e-15 (1 + t) s (:func:`bisect`);
* a graze inside a piece -- the cubic Hermite interpolant of g's values and slopes at its ends
  rising above 0 (:func:`graze`) -- re-walks that piece in pieces of 1/16 of it;
* the tables of a linear mode are filled lazily, all levels at once when the walk first needs them.

The contact model's functions are module globals ``_c_*``, bound per contact model by
:func:`gearplay.sim.codegen.contact_kernels`; this module's functions are compiled once per contact
model (shared by every controller's loop, cached on disk).
"""

from __future__ import annotations

import math

from gearplay._jit import _i64, njit, out_of_line
from gearplay.layout import P_LAG, ST_BISECTIONS, ST_STEPS
from gearplay.sim.propagator import LEVELS, UNIT_LEVEL, fill_block, step

FULL = 1 << UNIT_LEVEL  # a whole sample in position units
PIECE_LEVEL = 3  # the exact walk's pieces: h / 8
GRAZE_EXTRA = 4  # a suspected graze is re-walked in pieces 2^-4 of the piece

# the contact model's mode table: bound per model (gearplay.sim.codegen.contact_kernels)
_c_linear_mode = _c_mode_matrix = _c_forcing = _c_accelerations = _c_active_events = _c_event_g = _c_reset = None
_c_located_g = None


@njit
def cubic_crit(g0, d0, g1, d1, h):
    """Critical points (in (0,1)) of the cubic Hermite through (0,g0,d0 h), (1,g1,d1 h)."""
    m0 = d0 * h
    m1 = d1 * h
    c2 = 3.0 * (g1 - g0) - 2.0 * m0 - m1
    c3 = 2.0 * (g0 - g1) + m0 + m1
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
def graze(g0, d0, g1, d1, tau):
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
def any_graze(G0, D0, G1, D1, n, tau):
    for i in range(n):
        if graze(G0[i], D0[i], G1[i], D1[i], tau):
            return True
    return False


@njit
def eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, G, DG):
    """Values and slopes of the active event functions at state x, where (sin W t, cos W t) = sc;
    True if any is > 0. ``DK`` = (offset, amp cos(phase), amp sin(phase), W) of the load torque;
    the motor torque is u + x[4] (the held command and the actuator lag's part, 0 without a lag)."""
    TL = DK[0] + DK[1] * sc[0] + DK[2] * sc[1]
    dTL = DK[3] * (DK[1] * sc[1] - DK[2] * sc[0])
    ue = u + x[4]
    am, al = _c_accelerations(P, TL, x, ue, mode, dm, dl)
    hit = False
    for i in range(n):
        G[i], DG[i] = _c_event_g(kinds[i], sigmas[i], P, TL, dTL, x, am, al, ue, mode, dm, dl)
        if G[i] > 0.0:
            hit = True
    return hit


@out_of_line
@njit
def ensure(P, D, TAB, READY, TAU, lm, lev, A, E, WK):
    """Tabulate linear mode lm for step TAU[lev] (once); A, E, WK: :func:`gearplay.sim.propagator.new_work`."""
    if READY[lm, lev] > 0:
        return
    kind = _c_mode_matrix(P, lm, A, E[:4], E[4:])
    fill_block(P, D, kind, A, E[:4], E[4:], P[P_LAG], TAU[lev], TAB[lm, lev], WK)
    READY[lm, lev] = 1 + kind


@njit
def _copy(a, b):
    """b[:n] = a[:n], n the shorter length (states are 5 long, sin/cos pairs 2, work rows 5)."""
    for i in range(min(a.shape[0], b.shape[0])):
        b[i] = a[i]


@njit
def bisect(P, DK, TAB, ROT, lm, lev, g, xa, sa, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas, n, G, DG, xb, sb,
           ST):
    """The first crossing in the piece [pos, pos + 2^(62 - lev)] units.

    (xa, sa): the state at its start (every g <= 0, overwritten); (x, sc): at its end, where some
    g > 0. Dyadic bisection down to 1e-15 (1 + t) s (at most one unit, h / 2^62); on return
    (x, sc) is the state at the first grid point found with some g > 0, whose position is returned.
    """
    lo = pos
    hi = pos + (_i64(1) << (UNIT_LEVEL - lev))
    tol = 1e-15 * (1.0 + abs(t0)) / unit
    for m in range(lev + 1, LEVELS):
        if hi - lo <= tol:
            break
        ST[ST_BISECTIONS] += 1
        step(TAB, ROT, lm, m, xa, g, sa, xb, sb)
        mid = lo + (_i64(1) << (UNIT_LEVEL - m))
        if eval_all(P, DK, sb, xb, u, mode, dm, dl, kinds, sigmas, n, G, DG):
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


# rows of the float work matrix WV (n_rows x 5) and of the int work matrix WI (2 x N_ACTIVE)
(W_G, W_XN, W_XA, W_XB, W_XS, W_XP, W_SCN, W_SA, W_SB, W_SS, W_SP, W_G0, W_D0, W_G1, W_D1) = range(15)
WV_ROWS = 15
WI_KIND, WI_SIGMA = 0, 1


@njit
def advance(P, D, DK, TAB, READY, ROT, TAU, A, E, WK, WV, WI, x, sc, t0, unit, pos, target, u, mode, dm, dl, aux,
            fast_ok, ST):
    """Advance (x, sc) from position ``pos`` to ``target`` (units of h / 2^62 after t0) in the current mode.

    Stops at the first event: returns (pos, hit); with hit, (x, sc) is the state at the event.
    ``fast_ok``: the whole sample may be taken in one step if no event function is positive at its
    end and none grazes inside (the cubic Hermite test); else the exact walk.
    """
    g = WV[W_G]
    xn = WV[W_XN]
    scn = WV[W_SCN]
    G0 = WV[W_G0]
    D0 = WV[W_D0]
    G1 = WV[W_G1]
    D1 = WV[W_D1]
    kinds = WI[WI_KIND]
    sigmas = WI[WI_SIGMA]
    lm = _c_linear_mode(P, mode, dm, dl, aux)
    _c_forcing(P, D, x, u, mode, dm, dl, lm, g)
    n = _c_active_events(P, mode, dm, dl, aux, kinds, sigmas)
    if eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, G0, D0):
        return pos, True
    if fast_ok and pos == 0 and target == FULL:
        if READY[lm, 0] == 0:  # (ensure is an out-of-line call: test before calling)
            ensure(P, D, TAB, READY, TAU, lm, _i64(0), A, E, WK)
        ST[ST_STEPS] += 1
        step(TAB, ROT, lm, 0, x, g, sc, xn, scn)
        if not eval_all(P, DK, scn, xn, u, mode, dm, dl, kinds, sigmas, n, G1, D1):
            if not any_graze(G0, D0, G1, D1, n, TAU[0]):
                _copy(xn, x)
                _copy(scn, sc)
                return target, False
    if READY[lm, UNIT_LEVEL] == 0:
        for lev in range(LEVELS):  # the walk and its bisection use every level
            ensure(P, D, TAB, READY, TAU, lm, lev, A, E, WK)
    while pos < target:
        rem = target - pos
        lev = PIECE_LEVEL
        while (_i64(1) << (UNIT_LEVEL - lev)) > rem:
            lev += 1
        size = _i64(1) << (UNIT_LEVEL - lev)
        ST[ST_STEPS] += 1
        step(TAB, ROT, lm, lev, x, g, sc, xn, scn)
        if eval_all(P, DK, scn, xn, u, mode, dm, dl, kinds, sigmas, n, G1, D1):
            return _crossing(P, DK, TAB, ROT, lm, lev, WV, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas, n,
                             ST), True
        if lev < UNIT_LEVEL and any_graze(G0, D0, G1, D1, n, TAU[lev]):
            _copy(xn, WV[W_XB])  # the piece's end: _fine walks it again
            _copy(scn, WV[W_SB])
            hit, p2 = _fine(P, DK, TAB, ROT, TAU, lm, lev, WV, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas,
                            n, ST)
            if hit:
                return p2, True
            _copy(WV[W_XB], xn)
            _copy(WV[W_SB], scn)
            eval_all(P, DK, scn, xn, u, mode, dm, dl, kinds, sigmas, n, G1, D1)
        _copy(xn, x)
        _copy(scn, sc)
        pos += size
        for i in range(n):
            G0[i] = G1[i]
            D0[i] = D1[i]
    return pos, False


@njit
def _crossing(P, DK, TAB, ROT, lm, lev, WV, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas, n, ST):
    """A crossing within the piece from (x, sc) at ``pos`` to (WV[W_XN], WV[W_SCN]): located by
    :func:`bisect`, then placed by the contact model's unguarded function (:func:`_relocate`)."""
    _copy(x, WV[W_XP])
    _copy(sc, WV[W_SP])
    _copy(x, WV[W_XA])
    _copy(sc, WV[W_SA])
    _copy(WV[W_XN], x)
    _copy(WV[W_SCN], sc)
    hi = bisect(P, DK, TAB, ROT, lm, lev, WV[W_G], WV[W_XA], WV[W_SA], x, sc, t0, unit, pos, u, mode, dm, dl, kinds,
                sigmas, n, WV[W_G1], WV[W_D1], WV[W_XB], WV[W_SB], ST)
    return _relocate(P, DK, TAB, ROT, lm, lev, WV, x, sc, pos, hi, u, mode, dm, dl, kinds, sigmas, n)


@njit
def _relocate(P, DK, TAB, ROT, lm, lev, WV, x, sc, pos, hi, u, mode, dm, dl, kinds, sigmas, n):
    """Move the detected event at ``hi`` back to the first grid point where its unguarded function
    (the contact model's ``located_g``) is > 0, searching the piece from its start (WV[W_XP] at pos)."""
    eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, WV[W_G1], WV[W_D1])
    best = 0
    for i in range(n):
        if WV[W_G1][i] > WV[W_G1][best]:
            best = i
    kind = kinds[best]
    sig = sigmas[best]
    if not _c_located_g(kind, sig, P, WV[W_XP]) <= 0.0:  # no relocation (NaN), or beyond already at the start
        return hi
    xa = WV[W_XA]
    sa = WV[W_SA]
    xb = WV[W_XB]
    sb = WV[W_SB]
    _copy(WV[W_XP], xa)
    _copy(WV[W_SP], sa)
    lo = pos
    for m in range(lev + 1, LEVELS):
        mid = lo + (_i64(1) << (UNIT_LEVEL - m))
        if mid >= hi:
            continue
        step(TAB, ROT, lm, m, xa, WV[W_G], sa, xb, sb)
        if _c_located_g(kind, sig, P, xb) > 0.0:
            hi = mid
            _copy(xb, x)
            _copy(sb, sc)
        else:
            lo = mid
            _copy(xb, xa)
            _copy(sb, sa)
    return hi


@njit
def _fine(P, DK, TAB, ROT, TAU, lm, lev, WV, x, sc, t0, unit, pos, u, mode, dm, dl, kinds, sigmas, n, ST):
    """Re-walk a piece finer (a graze between its ends): (hit, position of the crossing)."""
    sub = min(lev + GRAZE_EXTRA, UNIT_LEVEL)
    xs = WV[W_XS]
    ss = WV[W_SS]
    g = WV[W_G]
    _copy(x, xs)
    _copy(sc, ss)
    p2 = pos
    ssize = _i64(1) << (UNIT_LEVEL - sub)
    for _ in range(1 << (sub - lev)):
        ST[ST_STEPS] += 1
        step(TAB, ROT, lm, sub, xs, g, ss, WV[W_XN], WV[W_SCN])
        if eval_all(P, DK, WV[W_SCN], WV[W_XN], u, mode, dm, dl, kinds, sigmas, n, WV[W_G1], WV[W_D1]):
            _copy(xs, x)
            _copy(ss, sc)
            return True, _crossing(P, DK, TAB, ROT, lm, sub, WV, x, sc, t0, unit, p2, u, mode, dm, dl, kinds, sigmas,
                                   n, ST)
        _copy(WV[W_XN], xs)
        _copy(WV[W_SCN], ss)
        p2 += ssize
    return False, pos


@njit
def handle(P, D, DK, WV, WI, t, x, sc, u, mode, dm, dl, aux, EV, n_ev):
    """The event at (t, x): the active event function furthest above zero resets the mode
    (the contact model's ``reset``); returns (mode, dm, dl, aux, n_ev)."""
    kinds = WI[WI_KIND]
    sigmas = WI[WI_SIGMA]
    n = _c_active_events(P, mode, dm, dl, aux, kinds, sigmas)
    G0 = WV[W_G0]
    eval_all(P, DK, sc, x, u, mode, dm, dl, kinds, sigmas, n, G0, WV[W_D0])
    best = 0
    for i in range(n):
        if G0[i] > G0[best]:
            best = i
    return _c_reset(kinds[best], sigmas[best], P, D, t, x, u + x[4], mode, dm, dl, aux, EV, n_ev)
