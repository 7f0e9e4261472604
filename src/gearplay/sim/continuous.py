"""Continuous-time closed loop (``controller.sample_rate = 0``): compiled DOPRI5.

The controller is evaluated inside the right-hand side, as in the paper's
MATLAB simulation. Integration is Dormand-Prince 5(4) with the standard
error control and Hairer's 4th-order dense output (contd5). Within one step
the plant mode and the controller's supervisor decision are frozen, so the
right-hand side is smooth; then, on the dense output of the accepted step:

* plant events (closure of the gap, separation by the active exit rule) are
  detected from their values at ``N_PROBE + 1`` points of the step and
  located by one-sided bisection (which, as in the sampled engine, treats
  g = 0 at the start of the step as "not yet crossed");
* a change of the supervisor's decision is located the same way (bisection
  on the predicate) and the step is cut there;
* steps end exactly at the reference's discontinuity times
  (:func:`gearplay.model.reference.breakpoints`), the last stage of such a step
  being evaluated just before the jump.

The event resets are those of :mod:`gearplay.sim.sampled` (shared code).
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import _i64, njit
from gearplay.layout import (
    D_AMP,
    D_OFFSET,
    D_PHASE,
    D_W,
    FAIL_T,
    FAIL_X,
    FREE,
    OUT_CMODE,
    OUT_PMODE,
    OUT_T,
    OUT_THM,
    P_BETA,
    P_BL,
    P_BM,
    P_JL,
    P_JM,
    P_N,
    R_KIND,
    R_PHASE,
    R_TMEMO,
    R_W,
    STATUS_EVENT_BUDGET,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_STEP_BUDGET,
)
from gearplay.model.plant import contact_gear_torque, load_torque
from gearplay.model.reference import SINE, set_sine_memo
from gearplay.model.trig import sincos, sincos_kernel
from gearplay.sim.codegen import inline_clone, kernel_clones, per_spec, spec_copy, spec_kernels
from gearplay.sim.events import (
    G_CLOSE,
    G_EXIT_SPEED,
    REF_TABLE,
    TOL_SPEED,
    TOL_TORQUE,
    cubic_crit,
    finite,
    handle_event,
    initial_mode,
    rotate,
    rotation_table,
    saturate,
    write_out,
)

N_PROBE = 6
MAX_STEPS = 20_000_000

# Dormand-Prince 5(4) tableau
C2, C3, C4, C5 = 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0
A21 = 1.0 / 5.0
A31, A32 = 3.0 / 40.0, 9.0 / 40.0
A41, A42, A43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
A51, A52, A53, A54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
A61, A62, A63, A64, A65 = 9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0
A71, A73, A74, A75, A76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
E1, E3, E4, E5, E6, E7 = 71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0
D1 = -12715105075.0 / 11282082432.0
D3 = 87487479700.0 / 32700410799.0
D4 = -10690763975.0 / 1880347072.0
D5 = 701980252875.0 / 199316789632.0
D6 = -1453857185.0 / 822651844.0
D7 = 69997945.0 / 29380423.0
# the tableau as flat tuples for the stage loop: A[s][j] = _DP_A[7 s + j], c_s = _DP_C[s]
_DP_A = (
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    A21, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    A31, A32, 0.0, 0.0, 0.0, 0.0, 0.0,
    A41, A42, A43, 0.0, 0.0, 0.0, 0.0,
    A51, A52, A53, A54, 0.0, 0.0, 0.0,
    A61, A62, A63, A64, A65, 0.0, 0.0,
    A71, 0.0, A73, A74, A75, A76, 0.0,
)
_DP_C = (0.0, C2, C3, C4, C5, 1.0, 1.0)

# the controller's kernels: bound per spec by _entry (placeholders; the module-level functions are never compiled)
_k_supervise = _k_law = None


@njit
def _torque(C, CS, t, x, cmode, R, RT, RV):
    ur, s, x1d, x3d = _k_law(C, CS, t, x, cmode, R, RT, RV)
    return saturate(C, ur), s, x1d, x3d


@njit
def _rhs(P, D, C, CS, R, RT, RV, t, x, mode, cmode, out, TL):
    """dx/dt of the closed loop in plant mode ``mode`` with frozen ``cmode`` and load torque TL(t) [N m]."""
    u, _, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV)
    N = P[P_N]
    out[0] = x[1]
    if mode == FREE:
        out[1] = (u - P[P_BM] * x[1]) / P[P_JM]
        out[2] = x[3]
        out[3] = (-P[P_BL] * x[3] - TL) / P[P_JL]
    else:
        J = P[P_JM] + P[P_JL] / (N * N)
        B = P[P_BM] + P[P_BL] / (N * N)
        wd = (u - B * x[1] - TL / N) / J
        out[1] = wd
        out[2] = x[1] / N
        out[3] = wd / N


@njit
def _rotated(s0, c0, W, phase, t, ts):
    """sin/cos(W ts + phase) from (s0, c0) = sin/cos(W t + phase); see :func:`_stage_sines`."""
    d = W * (ts - t)
    if abs(d) <= 0.78:
        sd, cd = sincos_kernel(d)
        return s0 * cd + c0 * sd, c0 * cd - s0 * sd
    return sincos(W * ts + phase)


@njit
def _stage_sines(R, D, t, ts, ref_sine, sr0, cr0, sl0, cl0):
    """T_L(ts) [N m] from sin/cos at t rotated by ts - t; hands a sine reference its sin/cos(ts) too.

    ``(sr0, cr0)``, ``(sl0, cl0)``: sin/cos(W t + phase) of the reference
    (``ref_sine``) and of the load torque at the step's start t. A stage at
    ts = t + c h needs them at ts: one rotation by W (ts - t), its sin/cos
    from the polynomial kernel (:func:`gearplay.model.trig.sincos_kernel`, no
    argument reduction) while |W (ts - t)| <= pi/4, else directly. The
    same values to the rounding of the argument, two sincos fewer per stage.
    """
    if ref_sine:
        sr, cr = _rotated(sr0, cr0, R[R_W], R[R_PHASE], t, ts)
        set_sine_memo(R, ts, sr, cr)
    if D[D_AMP] == 0.0:
        return D[D_OFFSET]
    sl, _ = _rotated(sl0, cl0, D[D_W], D[D_PHASE], t, ts)
    return D[D_OFFSET] + D[D_AMP] * sl


@njit
def _project(P, x, mode):
    if mode != FREE:
        N = P[P_N]
        x[2] = (x[0] - mode * P[P_BETA]) / N
        x[3] = x[1] / N


@njit
def _dense(r1, r2, r3, r4, r5, th, out):
    th1 = 1.0 - th
    for i in range(4):
        out[i] = r1[i] + th * (r2[i] + th1 * (r3[i] + th * (r4[i] + th1 * r5[i])))


@njit
def _g_state(kind, sigma, P, D, C, CS, R, RT, RV, t, x, mode, cmode):
    """Event function g (event = crossing to > 0) evaluated from a state."""
    N = P[P_N]
    if kind == G_CLOSE:
        tol = 8e-16 * (abs(x[0]) + N * abs(x[2]) + P[P_BETA]) + 1e-300
        return sigma * (x[0] - N * x[2]) - P[P_BETA] - tol
    if kind == G_EXIT_SPEED:
        return -sigma * x[1] - TOL_SPEED
    u, _, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV)
    return -sigma * contact_gear_torque(P, D, t, x, u) - TOL_TORQUE * (1.0 + abs(u))


@njit
def _plant_crossing(kind0, sig0, kind1, sig1, P, D, C, CS, R, RT, RV, t, x, mode, cmode):
    """(kind, sigma) of the first of the watched event functions that is > 0 at (t, x), else (-1, 0)."""
    if kind0 >= 0 and _g_state(kind0, sig0, P, D, C, CS, R, RT, RV, t, x, mode, cmode) > 0.0:
        return kind0, sig0
    if kind1 >= 0 and _g_state(kind1, sig1, P, D, C, CS, R, RT, RV, t, x, mode, cmode) > 0.0:
        return kind1, sig1
    return _i64(-1), _i64(0)


@njit
def _set_fail(fail, t, x):
    fail[FAIL_T] = t
    for i in range(4):
        fail[FAIL_X + i] = x[i]


@njit
def _event_fn(j, mode, exitk):
    """(kind, sigma) of the j-th event function watched in ``mode`` (j = 0, 1)."""
    if mode == FREE:
        return G_CLOSE, (1 if j == 0 else -1)
    if j == 0:
        return exitk, mode
    return -1, 0


@njit
def _bisect(kind, sig, th_hi, P, D, C, CS, R, RT, RV, t, h, mode, cmode, r1, r2, r3, r4, r5, yt):
    """One-sided bisection on the dense output over [0, th_hi] (fractions of the step h).

    ``kind >= 0``: the first crossing of event function ``kind`` to > 0; ``kind = -1``: the
    first change of the supervisor's decision from ``cmode``. Returns (lo, hi), hi the
    first point found on the far side.
    """
    lo = 0.0
    hi = th_hi
    for _ in range(200):
        if (hi - lo) * h <= 1e-13 * (1.0 + t):
            break
        mid = 0.5 * (lo + hi)
        _dense(r1, r2, r3, r4, r5, mid, yt)
        _project(P, yt, mode)
        if kind < 0:
            crossed = _k_supervise(C, CS, t + mid * h, yt) != cmode
        else:
            crossed = _g_state(kind, sig, P, D, C, CS, R, RT, RV, t + mid * h, yt, mode, cmode) > 0.0
        if crossed:
            hi = mid
        else:
            lo = mid
    return lo, hi


@njit
def _stages(P, D, C, CS, R, RT, RV, t, h, t_eval_max, x, y1, yt, K, mode, cmode, ref_sine, sr0, cr0, sl0, cl0):
    """DOPRI5 stages 2..7 into the rows of K (the 7th at the 5th-order solution y1).

    One call site of the right-hand side, so the law is compiled into the loop once.
    """
    for st in range(1, 7):
        dst = y1 if st == 6 else yt
        for i in range(4):
            acc = 0.0
            for jj in range(st):
                acc += _DP_A[7 * st + jj] * K[jj, i]
            dst[i] = x[i] + h * acc
        ts = min(t + _DP_C[st] * h, t_eval_max)
        TLs = _stage_sines(R, D, t, ts, ref_sine, sr0, cr0, sl0, cl0)
        _rhs(P, D, C, CS, R, RT, RV, ts, dst, mode, cmode, K[st], TLs)


@njit
def _error_norm(x, y1, k1, k3, k4, k5, k6, k7, h, rtol, atol):
    """The RMS of the embedded 4th-order error estimate, scaled by atol + rtol max(|x|, |y1|)."""
    err = 0.0
    for i in range(4):
        ei = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
        sc = atol + rtol * max(abs(x[i]), abs(y1[i]))
        err += (ei / sc) ** 2
    return math.sqrt(err / 4.0)


@njit
def _dense_coefficients(x, y1, k1, k3, k4, k5, k6, k7, h, r1, r2, r3, r4, r5):
    """Hairer's contd5 coefficients of the accepted step (read by :func:`_dense`)."""
    for i in range(4):
        r1[i] = x[i]
        r2[i] = y1[i] - x[i]
        r3[i] = h * k1[i] - r2[i]
        r4[i] = r2[i] - h * k7[i] - r3[i]
        r5[i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])


@njit
def _probe(P, D, C, CS, R, RT, RV, t, h, t_eval_max, x, y1, yt, k1, k7, r1, r2, r3, r4, r5, mode, exitk, cmode):
    """Where inside the accepted step a plant event or a supervisor switch happens first.

    The plant's (up to two) event functions at the start of the step, then the
    event functions and the supervisor at the same N_PROBE points of the dense
    output: the earliest plant crossing (event function 0 first at a tie), the
    supervisor up to and including it; one dense evaluation per point serves
    both. In backlash also the extrema of the gap (a brief visit of a band
    near a flank between two probes would otherwise be missed).

    Returns (th_hi, sup_hi, ev_kind, ev_sig): the first probe (fraction of h)
    past a plant event and past a supervisor switch (-1: none), the event.
    """
    th_hi = -1.0
    kind0, sig0 = _event_fn(0, mode, exitk)
    kind1, sig1 = _event_fn(1, mode, exitk)
    ev_kind, ev_sig = _plant_crossing(kind0, sig0, kind1, sig1, P, D, C, CS, R, RT, RV, t, x, mode, cmode)
    if ev_kind >= 0:
        th_hi = 0.0
    sup_hi = -1.0
    for ip in range(1, N_PROBE + 1):
        th = ip / N_PROBE
        plant = th_hi < 0.0  # plant events: every point up to the first crossing
        sup = sup_hi < 0.0 and (th_hi < 0.0 or th <= th_hi)  # supervisor: up to the plant event
        if not (plant or sup):
            break
        _dense(r1, r2, r3, r4, r5, th, yt)
        _project(P, yt, mode)
        tp = min(t + th * h, t_eval_max)
        if plant:
            ev_kind, ev_sig = _plant_crossing(kind0, sig0, kind1, sig1, P, D, C, CS, R, RT, RV, tp, yt, mode, cmode)
            if ev_kind >= 0:
                th_hi = th
        if sup and _k_supervise(C, CS, tp, yt) != cmode:
            sup_hi = th
    if mode == FREE:
        N = P[P_N]
        c1, c2 = cubic_crit(x[0] - N * x[2], k1[0] - N * k1[2], y1[0] - N * y1[2], k7[0] - N * k7[2], h)
        for th in (c1, c2):
            if 0.0 < th < 1.0 and (sup_hi < 0.0 or th < sup_hi) and (th_hi < 0.0 or th <= th_hi):
                _dense(r1, r2, r3, r4, r5, th, yt)
                if _k_supervise(C, CS, min(t + th * h, t_eval_max), yt) != cmode:
                    sup_hi = th
    return th_hi, sup_hi, ev_kind, ev_sig


@njit
def _step_limit(t, h, duration, bps, ib):
    """The next step must not pass the next breakpoint of the reference (or the end).

    Returns (ib, t_lim, hit_lim, h): the index of the next breakpoint after t, the
    limit, whether the step was cut to reach it exactly, the step.
    """
    nb = bps.shape[0]
    while ib < nb and bps[ib] <= t + 1e-13 * (1.0 + t):
        ib += 1
    t_lim = duration
    if ib < nb and bps[ib] < t_lim:
        t_lim = bps[ib]
    hit_lim = False
    if t + h >= t_lim:
        h = t_lim - t
        hit_lim = True
    return ib, t_lim, hit_lim, h


@njit
def _rows_inside(P, OUT, j, out_dt, t, t_new, h, r1, r2, r3, r4, r5, yt, mode, cmode):
    """Output rows due in (t, t_new] from the dense output; returns the next row index."""
    n_out = OUT.shape[0]
    while j < n_out and j * out_dt <= t_new + 1e-12 * (1.0 + t_new):
        to = min(j * out_dt, t_new)
        _dense(r1, r2, r3, r4, r5, (to - t) / h, yt)
        _project(P, yt, mode)
        _write_row_state(OUT, j, to, yt, mode, cmode)
        j += 1
    return j


@njit
def _cut(th_hi, sup_hi, ev_kind, ev_sig, P, D, C, CS, R, RT, RV, t, h, mode, cmode, r1, r2, r3, r4, r5, yt):
    """Where the accepted step ends (fraction of h; -1: at its end) and whether a plant event ends it.

    The plant event found by :func:`_probe` is refined by bisection; the
    supervisor may change its decision between the last probe and the event
    (e.g. the gap enters the contact band a few ns before the teeth meet); the
    earlier of the two cuts the step.
    """
    th_cut = -1.0
    is_plant = False
    if th_hi > 0.0:
        # refine plant event
        lo, hi = _bisect(ev_kind, ev_sig, th_hi, P, D, C, CS, R, RT, RV, t, h, mode, cmode, r1, r2, r3, r4, r5, yt)
        th_cut = hi
        is_plant = True
        # the supervisor may change its decision between the last probe and the event
        # (e.g. the gap enters the contact band a few ns before the teeth meet)
        if sup_hi < 0.0 or sup_hi > lo:
            _dense(r1, r2, r3, r4, r5, lo, yt)
            _project(P, yt, mode)
            if lo > 0.0 and _k_supervise(C, CS, t + lo * h, yt) != cmode:
                sup_hi = lo
    elif th_hi == 0.0:
        th_cut = 0.0
        is_plant = True
    if sup_hi > 0.0 and (th_cut < 0.0 or sup_hi <= th_cut):
        lo, hi = _bisect(_i64(-1), _i64(0), sup_hi, P, D, C, CS, R, RT, RV, t, h, mode, cmode, r1, r2, r3, r4, r5, yt)
        if th_cut < 0.0 or hi < th_cut:
            th_cut = hi
            is_plant = False
    return th_cut, is_plant


@njit
def _anchor_sines(R, D, t, ref_sine, sr0, cr0, sl0, cl0):
    """sin/cos(W t + phase) of a sine reference and of the load torque at the step's start t."""
    if ref_sine:
        sr0, cr0 = sincos(R[R_W] * t + R[R_PHASE])
    if D[D_AMP] != 0.0:
        sl0, cl0 = sincos(D[D_W] * t + D[D_PHASE])
    return sr0, cr0, sl0, cl0


def _continuous_core(P, D, R, RT, RV, C, CS, x, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol,
                     y1, yt, k1, k2, k3, k4, k5, k6, k7, r1, r2, r3, r4, r5, K):
    """The DOPRI5 loop on preallocated work arrays (no allocation: compiled without NRT).

    ``K`` is the (7, 4) array whose rows are k1..k7.
    """
    n_out = OUT.shape[0]
    n_ev = _i64(0)
    j = _i64(0)
    t = 0.0
    cmode = _k_supervise(C, CS, t, x)
    u0, _, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV)
    mode, exitk = initial_mode(P, D, t, x, u0)
    cmode = _k_supervise(C, CS, t, x)
    h = min(1e-4, duration)
    ib = 0
    steps = 0
    need_k1 = True
    # sin/cos of the reference and of the load torque at the step's start (rotated to the stages)
    ref_sine = R[R_KIND] == SINE and R[R_W] != 0.0
    t_anc = math.nan
    sr0 = 0.0
    cr0 = 1.0
    sl0 = 0.0
    cl0 = 1.0
    while True:
        # outputs due now
        while j < n_out and j * out_dt <= t + 1e-12 * (1.0 + t):
            _write_row_state(OUT, j, j * out_dt if j * out_dt <= t else t, x, mode, cmode)
            j += 1
        if t >= duration * (1.0 - 1e-15) or j >= n_out and t >= duration - 1e-12:
            break
        steps += 1
        if steps > MAX_STEPS:
            _set_fail(fail, t, x)
            return STATUS_STEP_BUDGET, j, n_ev
        ib, t_lim, hit_lim, h = _step_limit(t, h, duration, bps, ib)
        if h <= 1e-14 * (1.0 + t):
            if hit_lim:
                t = t_lim
                cmode = _k_supervise(C, CS, t, x)
                need_k1 = True
                continue
            _set_fail(fail, t, x)
            return STATUS_STEP_BUDGET, j, n_ev
        t_eval_max = t + h
        if hit_lim:
            t_eval_max = t_lim - 1e-13 * (1.0 + t_lim)
        if t != t_anc:
            t_anc = t
            sr0, cr0, sl0, cl0 = _anchor_sines(R, D, t, ref_sine, sr0, cr0, sl0, cl0)
        if need_k1:
            TLs = _stage_sines(R, D, t, t, ref_sine, sr0, cr0, sl0, cl0)
            _rhs(P, D, C, CS, R, RT, RV, t, x, mode, cmode, k1, TLs)
            need_k1 = False
        _stages(P, D, C, CS, R, RT, RV, t, h, t_eval_max, x, y1, yt, K, mode, cmode, ref_sine, sr0, cr0, sl0, cl0)
        err = _error_norm(x, y1, k1, k3, k4, k5, k6, k7, h, rtol, atol)
        if not math.isfinite(err):
            h *= 0.1
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-0.2))
            hit_lim = False
            continue
        # accepted: dense output coefficients, then the events inside the step
        _dense_coefficients(x, y1, k1, k3, k4, k5, k6, k7, h, r1, r2, r3, r4, r5)
        th_hi, sup_hi, ev_kind, ev_sig = _probe(P, D, C, CS, R, RT, RV, t, h, t_eval_max, x, y1, yt, k1, k7,
                                                r1, r2, r3, r4, r5, mode, exitk, cmode)
        th_cut, is_plant = _cut(th_hi, sup_hi, ev_kind, ev_sig, P, D, C, CS, R, RT, RV, t, h, mode, cmode, r1, r2, r3,
                                r4, r5, yt)
        t_new = t + h
        if th_cut >= 0.0:
            t_new = t + th_cut * h
        j = _rows_inside(P, OUT, j, out_dt, t, t_new, h, r1, r2, r3, r4, r5, yt, mode, cmode)
        if th_cut >= 0.0:
            _dense(r1, r2, r3, r4, r5, th_cut, x)
            _project(P, x, mode)
            t = t_new
            if is_plant:
                u, _, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV)
                mode, exitk, n_ev = handle_event(ev_kind, ev_sig, P, D, t, x, u, mode, exitk, EV, n_ev)
                if n_ev > max_events:
                    _set_fail(fail, t, x)
                    return STATUS_EVENT_BUDGET, j, n_ev
            cmode = _k_supervise(C, CS, t, x)
            need_k1 = True
        else:
            for i in range(4):
                x[i] = y1[i]
            _project(P, x, mode)
            t = t_lim if hit_lim else t_new
            if hit_lim:
                cmode = _k_supervise(C, CS, t, x)
                need_k1 = True
            else:
                for i in range(4):
                    k1[i] = k7[i]
                if mode != FREE:
                    need_k1 = True
            fac = 0.9 * err ** (-0.2) if err > 0.0 else 5.0
            h *= min(5.0, max(0.2, fac))
        if not finite(x):
            _set_fail(fail, t, x)
            return STATUS_NONFINITE, j, n_ev
    return STATUS_OK, j, n_ev


@njit
def _write_row_state(OUT, j, t, x, mode, cmode):
    """Row j's time, state and modes; :func:`_fill_rows` adds the rest."""
    OUT[j, OUT_T] = t
    for i in range(4):
        OUT[j, OUT_THM + i] = x[i]
    OUT[j, OUT_PMODE] = mode
    OUT[j, OUT_CMODE] = cmode


def _fill_rows(P, D, R, RT, RV, C, CS, OUT, n, x, out_dt, rtab_r, rtab_l):
    """Torque, sliding variable, references and T_L of rows 0..n-1 from their (t, state, cmode).

    The law is a pure function of them in continuous mode (CS stays at its
    initial value), so evaluating it after the integration gives the values
    it would give inside. Rows on the output grid (t = j out_dt, all but
    rows cut short at the end) take the sines of a sine reference and of the
    load torque from a rotation (:func:`gearplay.sim.sampled.rotation_table`,
    ``rtab_r``/``rtab_l``) instead of evaluating them: the same values to
    the rounding of their argument.
    """
    ref_sine = R[R_KIND] == SINE and R[R_W] != 0.0
    load_sine = D[D_AMP] != 0.0 and D[D_W] != 0.0
    blk = -1
    sra = 0.0
    cra = 1.0
    sla = 0.0
    cla = 1.0
    for jj in range(n):
        t = OUT[jj, OUT_T]
        for i in range(4):
            x[i] = OUT[jj, OUT_THM + i]
        on_grid = t == jj * out_dt
        b = jj % REF_TABLE
        if on_grid and jj // REF_TABLE != blk:
            blk = jj // REF_TABLE
            ta = (jj - b) * out_dt
            sra, cra = sincos(R[R_W] * ta + R[R_PHASE])
            sla, cla = sincos(D[D_W] * ta + D[D_PHASE])
        if on_grid and ref_sine:
            sr, cr = rotate(sra, cra, rtab_r, b)
            set_sine_memo(R, t, sr, cr)
        u, s, x1d, x3d = _torque(C, CS, t, x, int(OUT[jj, OUT_CMODE]), R, RT, RV)
        if on_grid and load_sine:
            sl, _ = rotate(sla, cla, rtab_l, b)
            TL = D[D_OFFSET] + D[D_AMP] * sl
        else:
            TL, _ = load_torque(D, t)
        write_out(OUT, jj, t, x, u, int(OUT[jj, OUT_PMODE]), int(OUT[jj, OUT_CMODE]), s, x1d, x3d, TL)
    R[R_TMEMO] = math.nan


# bound per spec by _entry
_core = _fill = None


def _run_continuous(P, D, R, RT, RV, C, CS, x0, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol):
    """:func:`run_continuous` once compiled (for every controller kind, or one: :func:`_entry`)."""
    x = x0.copy()
    w = np.empty((14, 4))
    status, n, n_ev = _core(P, D, R, RT, RV, C, CS, x, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol,
                            w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7], w[8], w[9], w[10], w[11], w[12], w[13],
                            w[2:9])
    _fill(P, D, R, RT, RV, C, CS, OUT, n, w[0], out_dt, rotation_table(R[R_W], out_dt), rotation_table(D[D_W], out_dt))
    return status, n, n_ev


@per_spec
def _entry(spec):
    """The compiled continuous loop for controller ``spec`` (built once per spec).

    Every kernel the loop calls is a private inlined copy without reference
    counting (:func:`gearplay.sim.codegen.inline_clone`; the per-call cost of
    the control law drops ~10x), with the spec's kernels bound in (so the loop
    compiles no other controller). The right-hand side has one call site (the
    stage loop); the kernels called at event handling and in the bisection
    (rare) are ordinary calls, with the law inlined into each once: inlined
    at each of their call sites they made the first compile much longer.
    """
    memo: dict = {}
    ks = spec_kernels(spec, memo)
    ks = {k: v for k, v in ks.items() if k != "_k_post_sample"}
    calls = {fn: inline_clone(fn, memo, inline=False, subs=ks) for fn in (_torque, _bisect)}
    # _cut calls the bisection: the ordinary-call copy, bound like the controller's kernels
    core_subs = {**ks, "_bisect": calls[_bisect]}
    # the once-per-step helpers are ordinary calls too: a smaller loop for LLVM (first compile), ~ns per step
    for fn in (_probe, _cut, _rows_inside, _dense_coefficients, _error_norm, _step_limit):
        calls[fn] = inline_clone(fn, memo, inline=False, subs=core_subs)
    core = spec_copy(_continuous_core, spec, kernel_clones(_continuous_core, memo, calls, subs=core_subs), _nrt=False)
    fill = spec_copy(_fill_rows, spec, kernel_clones(_fill_rows, memo, subs=ks), _nrt=False)
    return spec_copy(_run_continuous, spec, {"_core": core, "_fill": fill})


def run_continuous(spec, P, D, R, RT, RV, C, CS, x0, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol):
    """Continuous-time closed loop; same outputs and statuses as :func:`gearplay.sim.sampled.run_sampled`.

    ``bps``: the reference's breakpoints (steps end there); ``rtol``, ``atol``:
    DOPRI5 error control. Runs the loop compiled for ``spec`` (:func:`_entry`).
    """
    return _entry(spec)(P, D, R, RT, RV, C, CS, x0, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol)
