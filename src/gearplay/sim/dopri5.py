"""Continuous-time closed loop (``controller.sample_rate = 0``): compiled DOPRI5 over the mode table.

The controller is evaluated inside the right-hand side, as in the paper's MATLAB simulation::

    x' = (omega_m, omega_m', omega_l, omega_l'),   (omega_m', omega_l') = accelerations(t, x, sat(law(t, x)))

in the current mode of the contact model (:mod:`gearplay.model.contact`: its ``accelerations``,
friction included, a stuck body or pair not moving, the Stribeck level evaluated at every stage).
Integration is Dormand-Prince 5(4) with the standard error control and Hairer's 4th-order dense
output (contd5). Within one step the plant mode and the controller's supervisor decision are frozen,
so the right-hand side is smooth; then, on the dense output of the accepted step:

* the contact model's active event functions (``active_events``, ``event_g``, upward crossings of
  zero) are evaluated at ``N_PROBE + 1`` points of the step, and where the cubic Hermite of a
  function's values and slopes between two points rises above zero (a graze), at its maximum; the
  first crossing is located by bisection and the contact model's ``reset`` applied there;
* a change of the supervisor's decision is located the same way (bisection on the predicate) and
  the step is cut there;
* steps end exactly at the reference's discontinuity times
  (:func:`gearplay.model.reference.breakpoints`), the last stage of such a step being evaluated
  just before the jump.

Output rows come from the dense output; their torque, sliding variable and references are
evaluated after the integration (the law is a pure function of (t, x, cmode) in continuous time).
Compiled once per (controller, contact model) with the law and the mode table inlined
(:mod:`gearplay.sim.codegen`).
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
    LOG_EXTRA,
    LOG_S,
    LOG_SIZE,
    LOG_X1D,
    N_ACTIVE,
    OUT_CMODE,
    OUT_PMODE,
    OUT_T,
    OUT_THM,
    R_KIND,
    R_PHASE,
    R_TMEMO,
    R_W,
    ST_BISECTIONS,
    ST_EVENTS,
    ST_REJECTED,
    ST_RHS,
    ST_SIZE,
    ST_STEPS,
    STATUS_EVENT_BUDGET,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_STEP_BUDGET,
    XH_SIZE,
)
from gearplay.model.disturbance import load_torque
from gearplay.model.reference import SINE, load_reference, set_sine_memo
from gearplay.model.trig import REF_TABLE, rotate, rotation_table, sincos, sincos_kernel
from gearplay._jit import JIT
from gearplay.sim.codegen import (I64, PLAIN, LoopEntry, contact_bundle, contact_slug, entry_memo, inline_clone,
                                  kernel_clones, spec_kernels, spec_slug, specialize)
from gearplay.sim.driver import finite, saturate, write_out
from gearplay.sim.walk import cubic_crit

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

# rows of the work matrix WV (WV_ROWS x WV_COLS); the states handed to the kernels (V_Y1, V_YT, and x) are
# records of layout XH_* (the estimator's slots NaN); V_LOG is the law's LOG record
(V_Y1, V_YT, V_K1, V_K2, V_K3, V_K4, V_K5, V_K6, V_K7, V_R1, V_R2, V_R3, V_R4, V_R5, V_G0, V_D0, V_G1, V_D1, V_G2,
 V_D2, V_LOG) = range(21)
WV_ROWS = 21
WV_COLS = max(XH_SIZE, LOG_SIZE, N_ACTIVE, 4)

# bound per (controller, contact model) by gearplay.sim.codegen
_k_supervise = _k_law = None
_c_accelerations = _c_active_events = _c_event_g = _c_project = None


@njit
def _torque(C, CS, t, x, cmode, R, RT, RV, limit, LOG):
    """(u, s, x1d): the limited torque of the law at (t, x) and its logged sliding variable and x1d."""
    for i in range(LOG_SIZE):
        LOG[i] = 0.0
    ur = _k_law(C, CS, t, x, cmode, R, RT, RV, LOG)
    return saturate(limit, ur), LOG[LOG_S], LOG[LOG_X1D]


@njit
def _rhs(P, C, CS, R, RT, RV, t, x, mode, dm, dl, cmode, out, TL, limit, LOG):
    """dx/dt of the closed loop in the frozen plant mode and supervisor decision, load torque TL(t) [N m]."""
    u, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV, limit, LOG)
    am, al = _c_accelerations(P, TL, x, u, mode, dm, dl)
    out[0] = x[1]
    out[1] = am
    out[2] = x[3]
    out[3] = al


@njit
def _rotated(s0, c0, W, phase, t, ts):
    """sin/cos(W ts + phase) from (s0, c0) = sin/cos(W t + phase): one rotation by W (ts - t), its sin/cos from the
    polynomial kernel while |W (ts - t)| <= pi/4 (no argument reduction), else directly."""
    d = W * (ts - t)
    if abs(d) <= 0.78:
        sd, cd = sincos_kernel(d)
        return s0 * cd + c0 * sd, c0 * cd - s0 * sd
    return sincos(W * ts + phase)


@njit
def _stage_sines(R, D, t, ts, ref_sine, sr0, cr0, sl0, cl0):
    """T_L(ts) [N m] from sin/cos at t rotated by ts - t; hands a sine reference its sin/cos(ts) too."""
    if ref_sine:
        sr, cr = _rotated(sr0, cr0, R[R_W], R[R_PHASE], t, ts)
        set_sine_memo(R, ts, sr, cr)
    if D[D_AMP] == 0.0:
        return D[D_OFFSET]
    sl, _ = _rotated(sl0, cl0, D[D_W], D[D_PHASE], t, ts)
    return D[D_OFFSET] + D[D_AMP] * sl


@njit
def _dense(WV, th, out):
    th1 = 1.0 - th
    for i in range(4):
        out[i] = WV[V_R1, i] + th * (WV[V_R2, i] + th1 * (WV[V_R3, i] + th * (WV[V_R4, i] + th1 * WV[V_R5, i])))


@njit
def _events_at(P, D, C, CS, R, RT, RV, t, x, mode, dm, dl, cmode, kinds, sigmas, n, G, DG, limit, LOG):
    """Values and slopes of the n active event functions at (t, x); True if any is > 0."""
    TL, dTL = load_torque(D, t)
    u, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV, limit, LOG)
    am, al = _c_accelerations(P, TL, x, u, mode, dm, dl)
    hit = False
    for i in range(n):
        G[i], DG[i] = _c_event_g(kinds[i], sigmas[i], P, TL, dTL, x, am, al, u, mode, dm, dl)
        if G[i] > 0.0:
            hit = True
    return hit


@njit
def _set_fail(fail, t, x):
    fail[FAIL_T] = t
    for i in range(4):
        fail[FAIL_X + i] = x[i]


@njit
def _bisect(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, plant, th_hi, t, h, mode, dm, dl, cmode, limit, ST):
    """One-sided bisection on the dense output over [0, th_hi] (fractions of the step h).

    ``plant``: the first point where some active event function is > 0; else the first change of the
    supervisor's decision from ``cmode``. Returns (lo, hi), hi the first point found on the far side.
    """
    lo = 0.0
    hi = th_hi
    yt = WV[V_YT]
    for _ in range(200):
        if (hi - lo) * h <= 1e-13 * (1.0 + t):
            break
        ST[ST_BISECTIONS] += 1
        mid = 0.5 * (lo + hi)
        _dense(WV, mid, yt)
        _c_project(P, yt, mode)
        if plant:
            crossed = _events_at(P, D, C, CS, R, RT, RV, t + mid * h, yt, mode, dm, dl, cmode, kinds, sigmas, n,
                                 WV[V_G1], WV[V_D1], limit, WV[V_LOG])
        else:
            crossed = _k_supervise(C, CS, t + mid * h, yt) != cmode
        if crossed:
            hi = mid
        else:
            lo = mid
    return lo, hi


@njit
def _probe(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, t, h, t_eval_max, x, mode, dm, dl, cmode, limit):
    """Where inside the accepted step a plant event or a supervisor switch happens first.

    The event functions at the step's start, then the event functions and the supervisor at the
    same N_PROBE points of the dense output (one dense evaluation serves both); between two
    points, where the cubic Hermite of a function's values and slopes peaks inside, its value
    there (a graze). Returns (th_hi, sup_hi): the first point (fraction of h) past a plant event
    and past a supervisor switch (-1: none).
    """
    G0 = WV[V_G0]
    D0 = WV[V_D0]
    G1 = WV[V_G1]
    D1 = WV[V_D1]
    yt = WV[V_YT]
    th_hi = -1.0
    if _events_at(P, D, C, CS, R, RT, RV, t, x, mode, dm, dl, cmode, kinds, sigmas, n, G0, D0, limit, WV[V_LOG]):
        th_hi = 0.0
    sup_hi = -1.0
    th_prev = 0.0
    for ip in range(1, N_PROBE + 1):
        th = ip / N_PROBE
        plant = th_hi < 0.0
        sup = sup_hi < 0.0 and (th_hi < 0.0 or th <= th_hi)
        if not (plant or sup):
            break
        _dense(WV, th, yt)
        _c_project(P, yt, mode)
        tp = min(t + th * h, t_eval_max)
        if plant:
            if _events_at(P, D, C, CS, R, RT, RV, tp, yt, mode, dm, dl, cmode, kinds, sigmas, n, G1, D1, limit,
                          WV[V_LOG]):
                th_hi = th
            else:
                dt = (th - th_prev) * h
                for i in range(n):
                    r1, r2 = cubic_crit(G0[i], D0[i], G1[i], D1[i], dt)
                    for r in (r1, r2):
                        if 0.0 < r < 1.0 and th_hi < 0.0:
                            tg = th_prev + r * (th - th_prev)
                            _dense(WV, tg, yt)
                            _c_project(P, yt, mode)
                            if _events_at(P, D, C, CS, R, RT, RV, min(t + tg * h, t_eval_max), yt, mode, dm, dl,
                                          cmode, kinds, sigmas, n, WV[V_G2], WV[V_D2], limit, WV[V_LOG]):
                                th_hi = tg
                    if th_hi >= 0.0:
                        break
                if th_hi < 0.0:
                    _dense(WV, th, yt)
                    _c_project(P, yt, mode)
                for i in range(n):
                    G0[i] = G1[i]
                    D0[i] = D1[i]
        if sup and _k_supervise(C, CS, tp, yt) != cmode and (th_hi < 0.0 or th <= th_hi):
            sup_hi = th
        th_prev = th
    return th_hi, sup_hi


@njit
def _cut(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, th_hi, sup_hi, t, h, mode, dm, dl, cmode, limit, ST):
    """Where the accepted step ends (fraction of h; -1: at its end) and whether a plant event ends it."""
    th_cut = -1.0
    is_plant = False
    yt = WV[V_YT]
    if th_hi > 0.0:
        lo, hi = _bisect(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, True, th_hi, t, h, mode, dm, dl, cmode, limit,
                         ST)
        th_cut = hi
        is_plant = True
        # the supervisor may change its decision between the last probe and the event
        if sup_hi < 0.0 or sup_hi > lo:
            _dense(WV, lo, yt)
            _c_project(P, yt, mode)
            if lo > 0.0 and _k_supervise(C, CS, t + lo * h, yt) != cmode:
                sup_hi = lo
    elif th_hi == 0.0:
        th_cut = 0.0
        is_plant = True
    if sup_hi > 0.0 and (th_cut < 0.0 or sup_hi <= th_cut):
        lo, hi = _bisect(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, False, sup_hi, t, h, mode, dm, dl, cmode, limit,
                         ST)
        if th_cut < 0.0 or hi < th_cut:
            th_cut = hi
            is_plant = False
    return th_cut, is_plant


@njit
def _step_limit(t, h, duration, bps, ib):
    """The next step must not pass the next breakpoint of the reference (or the end): (ib, t_lim, hit_lim, h)."""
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
def _write_row_state(OUT, j, t, x, mode, cmode):
    """Row j's time, state and modes; :func:`_fill_rows` adds the rest."""
    OUT[j, OUT_T] = t
    for i in range(4):
        OUT[j, OUT_THM + i] = x[i]
    OUT[j, OUT_PMODE] = mode
    OUT[j, OUT_CMODE] = cmode


@njit
def _rows_inside(P, OUT, WV, j, out_dt, t, t_new, h, mode, cmode):
    """Output rows due in (t, t_new] from the dense output; returns the next row index."""
    n_out = OUT.shape[0]
    yt = WV[V_YT]
    while j < n_out and j * out_dt <= t_new + 1e-12 * (1.0 + t_new):
        to = min(j * out_dt, t_new)
        _dense(WV, (to - t) / h, yt)
        _c_project(P, yt, mode)
        _write_row_state(OUT, j, to, yt, mode, cmode)
        j += 1
    return j


@njit
def _stages(P, D, C, CS, R, RT, RV, WV, t, h, t_eval_max, x, mode, dm, dl, cmode, ref_sine, sr0, cr0, sl0, cl0, limit):
    """DOPRI5 stages 2..7 into rows V_K2..V_K7 (the 7th at the 5th-order solution y1)."""
    for st in range(1, 7):
        dst = WV[V_Y1] if st == 6 else WV[V_YT]
        for i in range(4):
            acc = 0.0
            for jj in range(st):
                acc += _DP_A[7 * st + jj] * WV[V_K1 + jj, i]
            dst[i] = x[i] + h * acc
        ts = min(t + _DP_C[st] * h, t_eval_max)
        TLs = _stage_sines(R, D, t, ts, ref_sine, sr0, cr0, sl0, cl0)
        _rhs(P, C, CS, R, RT, RV, ts, dst, mode, dm, dl, cmode, WV[V_K1 + st], TLs, limit, WV[V_LOG])


@njit
def _accept(WV, x, h, rtol, atol):
    """(err, ...) the RMS of the embedded 4th-order error estimate, scaled by atol + rtol max(|x|, |y1|);
    the dense-output coefficients (Hairer's contd5) filled."""
    err = 0.0
    for i in range(4):
        k1, k3, k4, k5, k6, k7 = (WV[V_K1, i], WV[V_K3, i], WV[V_K4, i], WV[V_K5, i], WV[V_K6, i], WV[V_K7, i])
        y1 = WV[V_Y1, i]
        ei = h * (E1 * k1 + E3 * k3 + E4 * k4 + E5 * k5 + E6 * k6 + E7 * k7)
        sc = atol + rtol * max(abs(x[i]), abs(y1))
        err += (ei / sc) ** 2
        WV[V_R1, i] = x[i]
        WV[V_R2, i] = y1 - x[i]
        WV[V_R3, i] = h * k1 - WV[V_R2, i]
        WV[V_R4, i] = WV[V_R2, i] - h * k7 - WV[V_R3, i]
        WV[V_R5, i] = h * (D1 * k1 + D3 * k3 + D4 * k4 + D5 * k5 + D6 * k6 + D7 * k7)
    return math.sqrt(err / 4.0)


def _dopri5_core(P, D, R, RT, RV, C, CS, x, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol, WV, WI, ST,
                 limit, initial, reset):
    """The DOPRI5 loop on preallocated work arrays (no allocation: compiled without NRT). Returns (status, n, n_ev).

    ``initial`` and ``reset`` are the contact model's mode decision and event reset, passed by address
    (:class:`gearplay.sim.codegen.Pointer`: compiled once per contact model, not into every loop)."""
    n_out = OUT.shape[0]
    n_ev = _i64(0)
    j = _i64(0)
    t = 0.0
    kinds = WI[0]
    sigmas = WI[1]
    cmode = _k_supervise(C, CS, t, x)
    u0, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV, limit, WV[V_LOG])
    mode, dm, dl, aux = initial(P, D, t, x, u0)
    cmode = _k_supervise(C, CS, t, x)
    h = min(1e-4, duration)
    ib = 0
    steps = 0
    need_k1 = True
    ref_sine = R[R_KIND] == SINE and R[R_W] != 0.0
    t_anc = math.nan
    sr0 = 0.0
    cr0 = 1.0
    sl0 = 0.0
    cl0 = 1.0
    while True:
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
            if ref_sine:
                sr0, cr0 = sincos(R[R_W] * t + R[R_PHASE])
            if D[D_AMP] != 0.0:
                sl0, cl0 = sincos(D[D_W] * t + D[D_PHASE])
        if need_k1:
            TLs = _stage_sines(R, D, t, t, ref_sine, sr0, cr0, sl0, cl0)
            _rhs(P, C, CS, R, RT, RV, t, x, mode, dm, dl, cmode, WV[V_K1], TLs, limit, WV[V_LOG])
            ST[ST_RHS] += 1
            need_k1 = False
        _stages(P, D, C, CS, R, RT, RV, WV, t, h, t_eval_max, x, mode, dm, dl, cmode, ref_sine, sr0, cr0, sl0, cl0,
                limit)
        ST[ST_RHS] += 6
        err = _accept(WV, x, h, rtol, atol)
        if not math.isfinite(err):
            h *= 0.1
            ST[ST_REJECTED] += 1
            continue
        if err > 1.0:
            h *= max(0.2, 0.9 * err ** (-0.2))
            ST[ST_REJECTED] += 1
            continue
        ST[ST_STEPS] += 1
        n = _c_active_events(P, mode, dm, dl, aux, kinds, sigmas)
        th_hi, sup_hi = _probe(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, t, h, t_eval_max, x, mode, dm, dl, cmode,
                               limit)
        th_cut, is_plant = _cut(P, D, C, CS, R, RT, RV, WV, kinds, sigmas, n, th_hi, sup_hi, t, h, mode, dm, dl, cmode,
                                limit, ST)
        t_new = t + h
        if th_cut >= 0.0:
            t_new = t + th_cut * h
        j = _rows_inside(P, OUT, WV, j, out_dt, t, t_new, h, mode, cmode)
        if th_cut >= 0.0:
            _dense(WV, th_cut, x)
            _c_project(P, x, mode)
            t = t_new
            if is_plant:
                ST[ST_EVENTS] += 1
                G = WV[V_G1]
                _events_at(P, D, C, CS, R, RT, RV, t, x, mode, dm, dl, cmode, kinds, sigmas, n, G, WV[V_D1], limit,
                           WV[V_LOG])
                best = 0
                for i in range(n):
                    if G[i] > G[best]:
                        best = i
                u, _, _ = _torque(C, CS, t, x, cmode, R, RT, RV, limit, WV[V_LOG])
                mode, dm, dl, aux, n_ev = reset(kinds[best], sigmas[best], P, D, t, x, u, mode, dm, dl, aux, EV, n_ev)
                if n_ev > max_events:
                    _set_fail(fail, t, x)
                    return STATUS_EVENT_BUDGET, j, n_ev
            cmode = _k_supervise(C, CS, t, x)
            need_k1 = True
        else:
            for i in range(4):
                x[i] = WV[V_Y1, i]
            _c_project(P, x, mode)
            t = t_lim if hit_lim else t_new
            if hit_lim:
                cmode = _k_supervise(C, CS, t, x)
                need_k1 = True
            else:
                for i in range(4):
                    WV[V_K1, i] = WV[V_K7, i]
                if mode != 0:
                    need_k1 = True
            fac = 0.9 * err ** (-0.2) if err > 0.0 else 5.0
            h *= min(5.0, max(0.2, fac))
        if not finite(x):
            _set_fail(fail, t, x)
            return STATUS_NONFINITE, j, n_ev
    return STATUS_OK, j, n_ev


def _fill_rows(P, D, R, RT, RV, C, CS, OUT, n, x, out_dt, rtab_r, rtab_l, limit, LOG, SIG):
    """Torque, sliding variable, references and T_L of rows 0..n-1 from their (t, state, cmode).

    The law is a pure function of them in continuous mode (CS stays at its initial value), so
    evaluating it after the integration gives the values it would give inside. Rows on the output
    grid take the sines of a sine reference and of the load torque from a rotation
    (:func:`gearplay.model.trig.rotation_table`): the same values to the rounding of their argument.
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
        u, s, x1d = _torque(C, CS, t, x, int(OUT[jj, OUT_CMODE]), R, RT, RV, limit, LOG)
        x3d = load_reference(R, RT, RV, t, False)[0]
        for i in range(SIG.shape[1]):
            SIG[jj, i] = LOG[LOG_EXTRA + i]
        if on_grid and load_sine:
            sl, _ = rotate(sla, cla, rtab_l, b)
            TL = D[D_OFFSET] + D[D_AMP] * sl
        else:
            TL, _ = load_torque(D, t)
        write_out(OUT, jj, t, x, u, int(OUT[jj, OUT_PMODE]), int(OUT[jj, OUT_CMODE]), s, x1d, x3d, TL)
    R[R_TMEMO] = math.nan


def _run_dopri5(core, fill, ptrs, P, D, R, RT, RV, C, CS, x0, duration, out_dt, OUT, EV, max_events, fail, bps, rtol,
                atol, ST, limit, SIG):
    """The work arrays of one run (in Python), the compiled ``core``, then the compiled ``fill`` of the rows.

    Not compiled itself, for the reason given at :func:`gearplay.sim.driver._run_driver`.
    """
    x = np.full(XH_SIZE, np.nan)  # the state as the kernels' record XH (no estimator: NaN in its slots)
    x[:4] = x0[:4]
    WV = np.zeros((WV_ROWS, WV_COLS))
    WV[V_Y1, 4:XH_SIZE] = np.nan
    WV[V_YT, 4:XH_SIZE] = np.nan
    WI = np.zeros((2, N_ACTIVE), dtype=np.int64)
    initial, reset = ptrs
    status, n, n_ev = core(P, D, R, RT, RV, C, CS, x, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol, WV,
                           WI, ST, limit, initial.typed(P, D, 0.0, x, 0.0),
                           reset.typed(I64, I64, P, D, 0.0, x, 0.0, I64, I64, I64, I64, EV, I64))
    fill(P, D, R, RT, RV, C, CS, OUT, n, np.full(XH_SIZE, np.nan), out_dt, rotation_table(R[R_W], out_dt),
         rotation_table(D[D_W], out_dt), limit, np.zeros(LOG_SIZE), SIG)
    return status, n, n_ev


def run_dopri5(spec, contact, P, D, R, RT, RV, C, CS, x0, duration, out_dt, OUT, EV, max_events, fail, bps, rtol, atol,
               limit=math.inf, SIG=None):
    """Continuous-time closed loop; arguments and outputs as :func:`gearplay.sim.driver.run_driver`.

    ``bps``: the reference's breakpoints (steps end there); ``rtol``, ``atol``: DOPRI5 error control;
    ``SIG``: (n_out, len(spec.signals)), the spec's own signals at the rows, written in place.
    Returns (status, n_out, n_events, stats).
    """
    ST = np.zeros(ST_SIZE, dtype=np.int64)
    SIG = np.zeros((OUT.shape[0], 0)) if SIG is None else SIG
    status, n, n_ev = dopri5_entry(spec, contact)(P, D, R, RT, RV, C, CS, x0, duration, out_dt, OUT, EV, max_events,
                                                  fail, bps, rtol, atol, ST, float(limit), SIG)
    return status, n, n_ev, ST


@entry_memo
def dopri5_entry(spec, contact):
    """The continuous-time loop (:mod:`gearplay.sim.dopri5`) compiled for controller ``spec`` and ``contact``.

    The right-hand side has one call site (the stage loop), with the law and the contact model's
    accelerations inlined into it; the once-per-step helpers (probe, cut, bisection, rows, error) are
    ordinary calls without reference counting, the law inlined into each once.
    """
    bundle = contact_bundle(contact)
    memo: dict = {}
    ks = {k: v for k, v in spec_kernels(spec, memo).items() if k != "_k_post_sample"}
    plant = {k: bundle[k] for k in ("_c_accelerations", "_c_active_events", "_c_event_g", "_c_project")}
    ptrs = (bundle["_p_initial"], bundle["_p_reset"])
    subs = {**ks, **plant}
    slug = f"{spec_slug(spec)}_{contact_slug(contact)}"
    if PLAIN or not JIT:
        core = specialize(_dopri5_core, slug, kernel_clones(_dopri5_core, memo, subs=subs))
        fill = specialize(_fill_rows, slug, kernel_clones(_fill_rows, memo, subs=subs))
        return LoopEntry(core, _run_dopri5, fill, ptrs)
    calls = {fn: inline_clone(fn, memo, inline=False, subs=subs) for fn in (_torque, _bisect)}
    core_subs = {**subs, "_bisect": calls[_bisect]}
    for fn in (_probe, _cut, _rows_inside, _accept, _step_limit):
        calls[fn] = inline_clone(fn, memo, inline=False, subs=core_subs)
    core = specialize(_dopri5_core, slug, kernel_clones(_dopri5_core, memo, calls, subs=core_subs),
                      _nrt=False)
    fill = specialize(_fill_rows, slug, kernel_clones(_fill_rows, memo, subs=subs), _nrt=False)
    return LoopEntry(core, _run_dopri5, fill, ptrs)
