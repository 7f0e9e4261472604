"""The compiled sampled-data engine (exact per-mode propagation, events inside a sample).

Event machinery (shared with :mod:`gearplay.sim.continuous`):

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
form of :func:`gearplay.model.plant.axis_step`; events are located on that exact
solution (to ~1e-13 s).

How a sample is advanced (docs/performance.md)
----------------------------------------------
*Fast path* (almost every sample): the coefficients of the closed form of
each mode for the step h (exp(-a h) and its integrals, the particular
solution of the sinusoidal load torque) are computed once per run and
corrected to first order for the actual step t_{k+1} - t_k (which differs
from h by the rounding of the time grid); sin/cos(W t) of the load torque
is advanced by a rotation, re-anchored on sin/cos every ``TRIG_ANCHOR``
samples; a sine reference's sin/cos(W_r t_k + phase) is handed to the law
(:func:`gearplay.model.reference.set_sine_memo`) from an anchor every
``REF_TABLE`` samples rotated by a table (:func:`rotation_table`), so the
law evaluates no trigonometric function but its smoothing; a rigorous a-priori bound (:func:`_no_event_s`: sigma delta(tau)
<= sigma delta0 + max(sigma v0, 0) tau + 1/2 M tau^2, M bounding the
relative acceleration from the torque, the damping and the load-torque
rate; the analogous bounds on omega_m and T_g in contact) shows that no
event function can cross zero within the sample. An output row due at the
end of the sample takes its x1d, x3d from the next sample's law call (the
same call, as x and CS have not changed; evaluated separately if the time
or the controller mode differ). A sample then costs a few dozen flops plus
the controller kernels.

*Exact path* (:func:`_sample_general`): every other sample -- the bound
fails (an event may happen), an output time falls strictly inside the
sample, the first and the last sample -- runs the original per-sample
algorithm: :func:`_find_exact` on the closed form, event resets, output
rows at their exact times, with the same bound used only to skip searches
that cannot find anything. Run on every sample
(:func:`_run_sampled_exact`) it reproduces the original engine to
rounding (benchmarks/check_baseline.py: Test 2 to 1.6e-15; Test 1 moves by
the one sample of the reversal tie-break, docs/errata.md E5); the fast path
agrees with it to rounding (paper tests: states 7e-13, event times 2e-15 s
over 100 s; tests/test_bench.py).

Compilation: the per-sample loop :func:`_sampled_core` is compiled without
numba's reference counting (``_nrt=False``), with the controller kernels
(:mod:`gearplay.control.kernels`, whatever they call) and the loop's own
small helpers *inlined* into it (:func:`inline_clone`). Each call of a
separately compiled numba function that takes arrays costs two atomic
reference-count updates per array argument at every level of the call
chain; for the paper controller that alone was ~0.25 us per sample, 10x
the arithmetic. (Numba functions the loop still calls, e.g. the event
search, inherit ``_nrt=False`` if they are first compiled from it; numba
keeps one version per signature, and either version is correct for code
that does not allocate.) Consequences for kernel authors: the controller
kernels called per sample (``supervise``, ``law``, ``post_sample``) must
not allocate arrays (set ``GEARPLAY_ENGINE_PLAIN=1`` to run them as
ordinary calls, slower, if one has to), and ``supervise`` must not write
CS (the discrete state is ``post_sample``'s). Compiled code is cached under a name that
includes a hash of the package's sources (:mod:`gearplay._jit`; numba's
cache only checks the file the function is defined in), so editing a
controller or the plant recompiles the loop instead of silently reusing a
stale one.
"""

from __future__ import annotations

import math
import os
import threading
import types as _pytypes

import numpy as np

from gearplay._jit import JIT, TAG, _bool, _i64, njit, prune_stale_caches
from gearplay.control.kernels import law, post_sample, supervise
from gearplay.model.plant import (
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
    _e1e2,
    contact_gear_torque,
    free_accelerations,
    gear_torque,
    impact,
    load_torque,
    state_at,
)
from gearplay.control.paper_smc import K_KIND, K_LIMIT
from gearplay.model.reference import R_TMEMO, SINE, set_sine_memo
from gearplay.model.trig import sincos

OUT_COLS = 12  # t, theta_m, omega_m, theta_l, omega_l, torque, plant_mode, controller_mode, s, x1d, x3d, T_L
EV_COLS = 6  # t, type, side, v_rel, energy_lost, bounced

STATUS_OK, STATUS_EVENT_BUDGET, STATUS_NONFINITE, STATUS_STEP_BUDGET = 0, 1, 2, 3

G_CLOSE, G_EXIT_TORQUE, G_EXIT_SPEED = 0, 1, 2
# rounding guards of the event functions: a crossing smaller than these is no event
TOL_SPEED = 1e-13  # rad/s
TOL_TORQUE = 1e-15  # N m, relative to 1 + |T_m|

TRIG_ANCHOR = 256  # fast path: sin/cos(W t) recomputed directly every this many samples
REF_TABLE = 256  # reference sine: sin/cos(W t_k) from an anchor every REF_TABLE samples and a table
BOUND_SAFETY = 1e-12  # relative margin of the no-event bound over rounding of the closed form


# ----------------------------------------------------------------------------
# inlining and cache naming
# ----------------------------------------------------------------------------
def _code_names(code):
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, _pytypes.CodeType):
            names |= _code_names(c)
    return names


def _is_dispatcher(obj) -> bool:
    if not JIT:
        return False
    from numba.core.dispatcher import Dispatcher

    return isinstance(obj, Dispatcher)


def _copy_function(py, g, qualname):
    """The Python function ``py`` with globals ``g`` and qualified name ``qualname``."""
    f2 = _pytypes.FunctionType(py.__code__, g, py.__name__, py.__defaults__, py.__closure__)
    f2.__qualname__ = qualname
    f2.__doc__ = py.__doc__
    return f2


def per_kind(build):
    """``build(kind)`` memoized per controller kind, built under a lock (the threads of a batch).

    Building makes dispatchers only (compiling happens at their first call);
    the lock keeps two threads from making, and compiling, two copies.
    """
    built: dict = {}
    lock = threading.Lock()

    def get(kind: int):
        with lock:
            if kind not in built:
                built[kind] = build(kind)
            return built[kind]

    get.__doc__ = build.__doc__
    return get


def inline_clone(fn, _memo=None, inline=True, kind=None):
    """A private copy of the numba function ``fn`` compiled for inlining without reference counting.

    The copy is compiled with ``forceinline=True`` (LLVM ``alwaysinline``)
    and ``_nrt=False``; the numba functions it calls through module globals
    are replaced by such copies too, so the whole call tree is inlined into
    the caller with no reference counting left. Private copies (rather than
    flags inherited by ``fn`` itself) because a numba function keeps one
    compiled version per signature, whoever compiled it first. The copies
    are not cached themselves: they are compiled only when the function that
    calls them is, and cached inside it. ``fn`` itself is untouched. Without
    numba (``GEARPLAY_NOJIT``) returns ``fn``.

    ``inline=False``: the copy itself is an ordinary (not inlined) call, still
    without reference counting, with its callees inlined into it -- for a
    kernel called from many places of a loop that runs it rarely enough: one
    copy of its code instead of one per call site (compile time).

    ``kind``: a controller kind (:data:`gearplay.control.kernels.KIND_CODE`);
    every copied function with a global ``FIXED_KIND`` gets it set to
    ``kind``, so the kernels' dispatch compiles that controller only. The
    memo must then be one per kind (a copy of a caller depends on the kind
    of everything below it).
    """
    if not _is_dispatcher(fn):
        return fn
    memo = {} if _memo is None else _memo
    key = (fn, inline)
    if key in memo:
        return memo[key]
    import numba

    py = fn.py_func
    g = dict(py.__globals__)
    if kind is not None and "FIXED_KIND" in g:
        g["FIXED_KIND"] = kind
    for name in _code_names(py.__code__):
        if _is_dispatcher(g.get(name)):
            g[name] = inline_clone(g[name], memo, kind=kind)
    out = numba.njit(forceinline=inline, _nrt=False, nogil=True)(_copy_function(py, g, py.__qualname__))
    memo[key] = out
    return out


def kernel_clones(py, memo, kind, calls=None):
    """Globals for :func:`kind_copy` of ``py``: each numba function it calls, as an :func:`inline_clone`.

    ``calls`` maps a function to the copy to use instead (e.g. an
    ``inline=False`` clone); ``memo`` and ``kind`` as for :func:`inline_clone`.
    """
    calls = calls or {}
    g = py.__globals__
    return {name: calls.get(g[name]) or inline_clone(g[name], memo, kind=kind)
            for name in _code_names(py.__code__) if _is_dispatcher(g.get(name))}


def kind_copy(fn, kind, overrides, **flags):
    """A cached copy of the module-level function ``fn`` for controller ``kind``.

    ``fn``: the plain Python function (or a dispatcher: its ``py_func``);
    ``overrides``: globals replaced in the copy (the kind-fixed kernels and
    the kind copies of the functions it calls). Compiled by
    :func:`gearplay._jit.njit` with ``flags`` (cached), under the name
    ``<name>_k<kind>``: one cache entry per kind. Without numba returns ``fn``.
    """
    py = getattr(fn, "py_func", fn)
    if not JIT:
        return py
    name = py.__qualname__
    if TAG and name.endswith("_" + TAG):
        name = name[: -len(TAG) - 1]
    return njit(**flags)(_copy_function(py, {**py.__globals__, **overrides}, f"{name}_k{kind}"))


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
        n_ev = _record(EV, n_ev, t, _i64(EV_IMPACT), sigma, vrel, eloss, bounced)
        if bounced:
            return FREE, exitk, n_ev
        m, ek = _enter_after_contact(P, D, t, x, u, sigma)
        if m != FREE:
            n_ev = _record(EV, n_ev, t, _i64(EV_CONTACT), sigma, 0.0, 0.0, _bool(False))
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
        n_ev = _record(EV, n_ev, t, _i64(EV_FLIP), -mode, 0.0, 0.0, _bool(False))
        return -mode, G_EXIT_TORQUE, n_ev
    n_ev = _record(EV, n_ev, t, _i64(EV_SEPARATION), mode, 0.0, 0.0, _bool(False))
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
        return _i64(1 if tg >= 0.0 else -1), _i64(G_EXIT_TORQUE)
    return _i64(FREE), _i64(G_EXIT_TORQUE)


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
# a-priori bound: can an event happen within tau of this state?
# ----------------------------------------------------------------------------
@njit
def _bound_consts(P, D):
    """Constants of :func:`_no_event_s` (reciprocals precomputed: the bound has a margin)."""
    N = P[P_N]
    Jm = P[P_JM]
    Jl = P[P_JL]
    J = Jm + Jl / (N * N)
    B = P[P_BM] + P[P_BL] / (N * N)
    AW = abs(D[1] * D[2])
    return (N, P[P_BETA], P[P_BM], P[P_BL], 1.0 / Jm, 1.0 / Jl, B, 1.0 / J, AW / Jl, AW / (N * J), AW,
            Jl / N, P[P_BL] / N, B / J, 1.0 / N)


@njit
def _no_event_s(mode, exitk, tau, thm, wm, thl, wl, u, TL, K):
    """True if no event function of ``mode`` can cross zero in (0, tau].

    ``K`` = :func:`_bound_consts`. Rigorous for the exact solution (held
    input u, T_L = T0 + A sin(W t + phi), AW = |A W| bounds |dT_L/dt|; all
    dampings >= 0), with a relative margin ``BOUND_SAFETY`` over the
    rounding of the closed form, so every evaluation the exact search would
    make has the "no event" sign:

    backlash: omega_m' = (u - B_m omega_m)/J_m decays in magnitude and
    |omega_l'| <= |omega_l'(0)| + tau AW/J_l, so |relative accel| <= M and
    sigma delta(tau) <= sigma delta0 + max(sigma v0, 0) tau + M tau^2/2;
    contact: |omega_m'| <= |omega_m'(0)| + tau AW/(N J) =: A_max bounds the
    change of omega_m, and |dT_g/dtau| <= J_l/N (a A_max + AW/(N J)) + B_l/N A_max + AW.
    """
    N, beta, Bm, Bl, iJm, iJl, B, iJ, AWl, AWc, AW, JlN, BlN, a, iN = K
    if mode == FREE:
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
    if exitk == G_EXIT_SPEED:
        return mode * wm - tau * amax > BOUND_SAFETY * abs(wm)
    tg1 = JlN * wdm
    tg2 = BlN * wm
    tg = tg1 + tg2 + TL
    G = JlN * (a * amax + AWc) + BlN * amax + AW
    return mode * tg - tau * G > BOUND_SAFETY * (abs(tg1) + abs(tg2) + abs(TL))


# ----------------------------------------------------------------------------
# sampled-data loop: the exact per-sample algorithm
# ----------------------------------------------------------------------------
@njit
def _sample_general(P, D, R, RT, RV, C, CS, x, buf, t, t_end, u, s, cmode, mode, exitk, j, out_dt, OUT, EV, n_ev,
                    max_events, fail):
    """Advance from t to t_end under held input u: events by exact search, output rows at their times.

    Returns (status, j, n_ev, mode, exitk).
    """
    n_out = OUT.shape[0]
    K = _k_bound_consts(P, D)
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
        bkind = _i64(-1)
        bsig = _i64(0)
        if tau > 0.0:
            TL0, _ = load_torque(D, t)
            if not _k_no_event(mode, exitk, tau, x[0], x[1], x[2], x[3], u, TL0, K):
                # backlash: closure on either flank; contact: the exit rule (one call site, so
                # that numba compiles one specialisation of the search, not one per literal kind)
                kind = G_CLOSE if mode == FREE else exitk
                for jf in range(2 if mode == FREE else 1):
                    sig = (1 if jf == 0 else -1) if mode == FREE else mode
                    te = _find_exact(kind, sig, P, D, x, t, u, mode, tau, buf)
                    if te >= 0.0 and (best < 0.0 or te < best):
                        best = te
                        bkind = kind
                        bsig = sig
        if best >= 0.0:
            state_at(P, D, x, t, u, mode, best, buf)
            for i in range(4):
                x[i] = buf[i]
            t = t + best
            mode, exitk, n_ev = _handle_event(bkind, bsig, P, D, t, x, u, mode, exitk, EV, n_ev)
            if n_ev > max_events or not _k_finite(x):
                fail[0] = t
                for i in range(4):
                    fail[1 + i] = x[i]
                return (STATUS_EVENT_BUDGET if n_ev > max_events else STATUS_NONFINITE), j, n_ev, mode, exitk
            continue
        if tau > 0.0:
            state_at(P, D, x, t, u, mode, tau, buf)
            for i in range(4):
                x[i] = buf[i]
            t = stop
        if not _k_finite(x):
            fail[0] = t
            for i in range(4):
                fail[1 + i] = x[i]
            return STATUS_NONFINITE, j, n_ev, mode, exitk
        if is_out:
            TL, _ = load_torque(D, t)
            _, _, rx1d, rx3d = _k_law(C, CS, t, x, cmode, R, RT, RV)
            _k_write_out(OUT, j, t, x, u, mode, cmode, s, rx1d, rx3d, TL)
            j += 1
            continue
        break
    return STATUS_OK, j, n_ev, mode, exitk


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


_PLAIN = os.environ.get("GEARPLAY_ENGINE_PLAIN", "") not in ("", "0")
_memo: dict = {}
if _PLAIN or not JIT:
    (_k_supervise, _k_law, _k_post_sample, _k_saturate, _k_write_out, _k_no_event, _k_bound_consts, _k_finite,
     _k_set_sine_memo, _k_sincos, _k_rotate) = (supervise, law, post_sample, _saturate, _write_out, _no_event_s,
                                                _bound_consts, _finite, set_sine_memo, sincos, rotate)
    _CORE_FLAGS: dict = {}
else:
    _k_supervise = inline_clone(supervise, _memo)
    _k_law = inline_clone(law, _memo)
    _k_post_sample = inline_clone(post_sample, _memo)
    _k_saturate = inline_clone(_saturate, _memo)
    _k_write_out = inline_clone(_write_out, _memo)
    _k_no_event = inline_clone(_no_event_s, _memo)
    _k_bound_consts = inline_clone(_bound_consts, _memo)
    _k_finite = inline_clone(_finite, _memo)
    _k_set_sine_memo = inline_clone(set_sine_memo, _memo)
    _k_sincos = inline_clone(sincos, _memo)
    _k_rotate = inline_clone(rotate, _memo)
    _CORE_FLAGS = {"_nrt": False}


# ----------------------------------------------------------------------------
# sampled-data loop
# ----------------------------------------------------------------------------
def _sampled_core(P, D, R, RT, RV, C, CS, x, buf, rtab, duration, h, out_dt, OUT, EV, max_events, fail, exact):
    """The sampled loop on preallocated ``x`` (state, updated) and ``buf``; see :func:`run_sampled`.

    ``exact``: run every sample through :func:`_sample_general` (the
    reference algorithm the fast path is checked against). ``rtab``:
    :func:`rotation_table` of the reference's W and h.
    """
    N = P[P_N]
    beta = P[P_BETA]
    Jm = P[P_JM]
    Jl = P[P_JL]
    Bm = P[P_BM]
    Bl = P[P_BL]
    J = Jm + Jl / (N * N)
    B = Bm + Bl / (N * N)
    off = D[0]
    amp = D[1]
    W = D[2]
    cph = math.cos(D[3])
    sph = math.sin(D[3])
    K = _k_bound_consts(P, D)
    # per-mode coefficients of the closed form (plant.mode_axis / axis_step) for tau = h
    am = Bm / Jm
    e1m, e2m = _e1e2(am, h)
    exm = 1.0 - am * e1m
    al = Bl / Jl
    e1l, e2l = _e1e2(al, h)
    exl = 1.0 - al * e1l
    c0l = -off / Jl
    csl = -amp * cph / Jl
    ccl = -amp * sph / Jl
    ac = B / J
    e1c, e2c = _e1e2(ac, h)
    exc = 1.0 - ac * e1c
    csc = -amp * cph / (N * J)
    ccc = -amp * sph / (N * J)
    sin_l = (csl != 0.0 or ccl != 0.0) and W != 0.0
    sin_c = (csc != 0.0 or ccc != 0.0) and W != 0.0
    den = al * al + W * W
    Ppl = (al * csl + W * ccl) / den if sin_l else 0.0
    Qpl = (al * ccl - W * csl) / den if sin_l else 0.0
    den = ac * ac + W * W
    Ppc = (ac * csc + W * ccc) / den if sin_c else 0.0
    Qpc = (ac * ccc - W * csc) / den if sin_c else 0.0
    cWh = math.cos(W * h)
    sWh = math.sin(W * h)
    # reciprocals for the fast path (a division per use would cost more than the rest of the step)
    iN = 1.0 / N
    iW = 1.0 / W if W != 0.0 else 0.0
    iJm = 1.0 / Jm
    c0c_off = off / N
    iJ = 1.0 / J

    n_out = OUT.shape[0]
    n_ev = _i64(0)
    j = _i64(0)
    mode = _i64(FREE)
    exitk = _i64(G_EXIT_TORQUE)
    n_samples = int(math.ceil(duration / h - 1e-9))
    u = 0.0
    cmode = _i64(0)
    s = 0.0
    trig_ok = False
    since = 0
    sw0 = 0.0
    cw0 = 1.0
    pend = -1  # output row written by the fast path whose x1d, x3d are still to fill in
    pend_t = 0.0
    pend_cm = _i64(0)
    # a sine reference: sin/cos(W_r t_k + phase) handed to the law (reference.set_sine_memo),
    # rotated from an anchor sincos(W_r (m h) + phase), m = k - k % REF_TABLE, by a table of
    # sin/cos(W_r b h), b < REF_TABLE: one rotation, within the rounding of the argument
    ref_sine = R[0] == SINE and R[2] != 0.0
    Wr = R[2]
    phr = R[3]
    sra = 0.0
    cra = 1.0
    for k in range(n_samples):
        tk = k * h
        t_end = min((k + 1) * h, duration)
        if k == n_samples - 1:
            t_end = duration
        if ref_sine:
            b = k % REF_TABLE
            if b == 0:
                sra, cra = _k_sincos(Wr * tk + phr)
            sr, cr = _k_rotate(sra, cra, rtab, b)
            _k_set_sine_memo(R, tk, sr, cr)
        cmode = _k_supervise(C, CS, tk, x)
        ur, s, x1d, x3d = _k_law(C, CS, tk, x, cmode, R, RT, RV)
        if pend >= 0:
            # the row's law(t_row, x, cmode) is this very call when the times and modes agree
            # (x and CS have not changed since the row); otherwise evaluate it
            if pend_t != tk or pend_cm != cmode:
                _, _, x1d_r, x3d_r = _k_law(C, CS, pend_t, x, pend_cm, R, RT, RV)
                OUT[pend, 9] = x1d_r
                OUT[pend, 10] = x3d_r
            else:
                OUT[pend, 9] = x1d
                OUT[pend, 10] = x3d
            pend = -1
        u = _k_saturate(C, ur)
        _k_post_sample(C, CS, tk, x, u, cmode)
        if k == 0:
            mode, exitk = _initial_mode(P, D, tk, x, u)
        fast = not exact and 0 < k < n_samples - 1
        out_here = False
        t_out = 0.0
        if fast and j < n_out:
            t_out = j * out_dt
            if t_out <= t_end + 1e-12 * (1.0 + t_end):
                if t_out >= t_end - 1e-15 * (1.0 + t_end):
                    out_here = True
                else:
                    fast = False
        if fast:
            if not trig_ok or since >= TRIG_ANCHOR:
                sw0 = math.sin(W * tk)
                cw0 = math.cos(W * tk)
                since = 0
                trig_ok = True
            TL0 = off + amp * (sw0 * cph + cw0 * sph)
            fast = _k_no_event(mode, exitk, h, x[0], x[1], x[2], x[3], u, TL0, K)
        if not fast:
            trig_ok = False
            status, j, n_ev, mode, exitk = _sample_general(P, D, R, RT, RV, C, CS, x, buf, tk, t_end, u, s, cmode,
                                                           mode, exitk, j, out_dt, OUT, EV, n_ev, max_events, fail)
            if status != STATUS_OK:
                return status, j, n_ev
            continue
        # ---- fast path: one full event-free sample with the precomputed coefficients
        sw1 = sw0 * cWh + cw0 * sWh
        cw1 = cw0 * cWh - sw0 * sWh
        # the step is t_end - tk (the difference of two grid times, as on the exact path),
        # which differs from h by rounding of the grid (< 1e-9 h): first-order correction
        # of the coefficients, d e1/dtau = exp(-a tau), d e2/dtau = e1
        dh = (t_end - tk) - h
        if mode == FREE:
            e1 = e1m + dh * exm
            e2 = e2m + dh * e1m
            ex = 1.0 - am * e1
            c0 = u * iJm
            x[0] = x[0] + x[1] * e1 + c0 * e2
            x[1] = x[1] * ex + c0 * e1
            e1 = e1l + dh * exl
            e2 = e2l + dh * e1l
            ex = 1.0 - al * e1
            th = x[2] + x[3] * e1 + c0l * e2
            w = x[3] * ex + c0l * e1
            if sin_l:
                wp0 = Ppl * sw0 + Qpl * cw0
                wp1 = Ppl * sw1 + Qpl * cw1
                w += wp1 - wp0 * ex
                dth = (-Ppl * (cw1 - cw0) + Qpl * (sw1 - sw0)) * iW
                th += dth - wp0 * e1
            elif ccl != 0.0:
                th += ccl * e2
                w += ccl * e1
            x[2] = th
            x[3] = w
        else:
            e1 = e1c + dh * exc
            e2 = e2c + dh * e1c
            ex = 1.0 - ac * e1
            c0 = (u - c0c_off) * iJ
            th = x[0] + x[1] * e1 + c0 * e2
            w = x[1] * ex + c0 * e1
            if sin_c:
                wp0 = Ppc * sw0 + Qpc * cw0
                wp1 = Ppc * sw1 + Qpc * cw1
                w += wp1 - wp0 * ex
                dth = (-Ppc * (cw1 - cw0) + Qpc * (sw1 - sw0)) * iW
                th += dth - wp0 * e1
            elif ccc != 0.0:
                th += ccc * e2
                w += ccc * e1
            x[0] = th
            x[1] = w
            x[2] = (th - mode * beta) * iN
            x[3] = w * iN
        sw0 = sw1
        cw0 = cw1
        since += 1
        if not (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2]) and math.isfinite(x[3])):
            fail[0] = t_end
            for i in range(4):
                fail[1 + i] = x[i]
            return STATUS_NONFINITE, j, n_ev
        if out_here:
            tr = t_out if t_out < t_end else t_end
            # T_L(t_end) from the rotated sin/cos(W t) (saves a sin per row; rounding-level difference)
            TLr = off + amp * (sw0 * cph + cw0 * sph)
            _k_write_out(OUT, j, tr, x, u, mode, cmode, s, 0.0, 0.0, TLr)
            pend = j
            pend_t = tr
            pend_cm = cmode
            j += 1
    return STATUS_OK, j, n_ev


_sampled_core = njit(**_CORE_FLAGS)(_sampled_core)


@njit
def _run_sampled(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, exact):
    """:func:`run_sampled` once compiled (for every controller kind, or one: :func:`_entry`).

    ``exact`` (a run-time bool: one compiled loop for both): every sample on the exact path.
    """
    x = x0.copy()
    buf = np.empty(4)
    res = _sampled_core(P, D, R, RT, RV, C, CS, x, buf, rotation_table(R[2], h), duration, h, out_dt, OUT, EV, max_events, fail, exact)
    R[R_TMEMO] = np.nan  # leave R as packed
    return res


@per_kind
def _entry(kind: int):
    """The compiled sampled loop for controller ``kind`` (built once per kind).

    Each kind gets its own copies of the loop, of the exact path and of the
    entry point, with kind-fixed kernels (:func:`inline_clone` with
    ``kind``, :func:`kind_copy`): a loop contains only the controller it
    runs. With ``GEARPLAY_ENGINE_PLAIN`` or without numba: the one loop that
    dispatches on ``C`` at run time.
    """
    if _PLAIN or not JIT:
        return _run_sampled
    memo: dict = {}
    ks = {"_k_supervise": inline_clone(supervise, memo, kind=kind),
          "_k_law": inline_clone(law, memo, kind=kind),
          "_k_post_sample": inline_clone(post_sample, memo, kind=kind)}
    general = kind_copy(_sample_general, kind, ks)
    core = kind_copy(_sampled_core, kind, {**ks, "_sample_general": general}, **_CORE_FLAGS)
    return kind_copy(_run_sampled, kind, {"_sampled_core": core})


def run_sampled(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail):
    """Sampled-data closed loop, torque held over each sample of length h [s].

    Writes OUT rows at multiples of out_dt and events into EV. Returns
    (status, n_out, n_events). On failure ``fail`` holds (t, x). Runs the
    loop compiled for the controller kind packed in ``C`` (:func:`_entry`).
    """
    return _entry(int(C[K_KIND]))(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, False)


def _run_sampled_exact(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail):
    """:func:`run_sampled` with every sample on the exact path (the check of the fast path)."""
    return _entry(int(C[K_KIND]))(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, True)


if JIT:
    prune_stale_caches()
