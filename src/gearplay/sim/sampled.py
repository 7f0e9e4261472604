"""The compiled sampled-data engine: exact per-mode propagation, events located inside a sample.

The plant (eqs 1-6 of the paper with the contact rules of :mod:`gearplay.model.plant`) is driven
by the controller's torque held over each sample, u(t) = u_k on (t_k, t_k+1]. In each mode the
plant is linear with constant input and a sinusoidal load torque, so a sample is the closed form
of :func:`gearplay.model.plant.axis_step`; events (closure of the gap, separation) are located on
that exact solution to ~1e-13 s by :mod:`gearplay.sim.events`.

How a sample is advanced
------------------------
*Fast path* (almost every sample): the closed form's coefficients for the step h are computed
once per run (:func:`_coefficients`) and corrected to first order for the actual step
t_k+1 - t_k (the rounding of the time grid); sin/cos of the load torque are advanced by a
rotation, re-anchored every ``TRIG_ANCHOR`` samples; a sine reference's sin/cos(W_r t_k + phase)
are handed to the law (:func:`gearplay.model.reference.set_sine_memo`) from an anchor every
``REF_TABLE`` samples rotated by a table (:func:`gearplay.sim.events.rotation_table`). A
rigorous a-priori bound (:func:`_no_event_s`)::

    sigma delta(tau) <= sigma delta0 + max(sigma v0, 0) tau + M tau^2 / 2

(M bounds the relative acceleration from the torque, the damping and the load-torque rate; the
analogous bounds on omega_m and T_g in contact) shows that no event function can cross zero
within the sample. An output row due at the end of the sample takes x1d, x3d (and torque_zoh,
the next command) from the next sample's law call.

*Exact path* (:func:`_sample_general`): every other sample -- the bound fails (an event may
happen), an output time falls strictly inside the sample, the first and the last sample --
runs :func:`gearplay.sim.events.find_exact` on the closed form, the event resets, and output
rows at their exact times. Run on every sample (``exact=True``) it reproduces the original
engine to rounding (benchmarks/check_baseline.py, docs/errata.md E5); the fast path agrees with
it to rounding (tests/apps/test_bench.py). Measured costs: docs/performance.md.

Compilation: the loop is compiled once per controller spec with the spec's kernels and the
loop's small helpers inlined and without reference counting (:mod:`gearplay.sim.codegen`):
kernels must not allocate arrays, and ``supervise`` must not write CS.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from gearplay._jit import JIT, _i64, njit, prune_stale_caches
from gearplay.layout import (
    D_AMP,
    D_OFFSET,
    D_PHASE,
    D_W,
    FAIL_T,
    FAIL_X,
    FREE,
    OUT_T,
    OUT_TZOH,
    OUT_X1D,
    OUT_X3D,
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
)
from gearplay.model.plant import _e1e2, load_torque, state_at
from gearplay.model.reference import SINE, set_sine_memo
from gearplay.model.trig import sincos
from gearplay.sim.codegen import PLAIN, inline_clone, per_spec, spec_copy, spec_kernels
from gearplay.sim.events import (
    G_CLOSE,
    G_EXIT_SPEED,
    G_EXIT_TORQUE,
    REF_TABLE,
    find_exact,
    finite,
    handle_event,
    initial_mode,
    rotate,
    rotation_table,
    saturate,
    write_out,
)

TRIG_ANCHOR = 256  # fast path: sin/cos(W t) recomputed directly every this many samples
BOUND_SAFETY = 1e-12  # relative margin of the no-event bound over rounding of the closed form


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
    AW = abs(D[D_AMP] * D[D_W])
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
                    te = find_exact(kind, sig, P, D, x, t, u, mode, tau, buf)
                    if te >= 0.0 and (best < 0.0 or te < best):
                        best = te
                        bkind = kind
                        bsig = sig
        if best >= 0.0:
            state_at(P, D, x, t, u, mode, best, buf)
            for i in range(4):
                x[i] = buf[i]
            t = t + best
            mode, exitk, n_ev = handle_event(bkind, bsig, P, D, t, x, u, mode, exitk, EV, n_ev)
            if n_ev > max_events or not _k_finite(x):
                fail[FAIL_T] = t
                for i in range(4):
                    fail[FAIL_X + i] = x[i]
                return (STATUS_EVENT_BUDGET if n_ev > max_events else STATUS_NONFINITE), j, n_ev, mode, exitk
            continue
        if tau > 0.0:
            state_at(P, D, x, t, u, mode, tau, buf)
            for i in range(4):
                x[i] = buf[i]
            t = stop
        if not _k_finite(x):
            fail[FAIL_T] = t
            for i in range(4):
                fail[FAIL_X + i] = x[i]
            return STATUS_NONFINITE, j, n_ev, mode, exitk
        if is_out:
            TL, _ = load_torque(D, t)
            _, _, rx1d, rx3d = _k_law(C, CS, t, x, cmode, R, RT, RV)
            _k_write_out(OUT, j, t, x, u, mode, cmode, s, rx1d, rx3d, TL)
            j += 1
            continue
        break
    return STATUS_OK, j, n_ev, mode, exitk


# ----------------------------------------------------------------------------
# fast path: the closed form of one event-free sample, coefficients precomputed
# ----------------------------------------------------------------------------
# the per-mode coefficients of the closed form (plant.mode_axis / axis_step) for tau = h, and the
# load torque's constants: T_L = off + amp sin(W t + phase), cph/sph = cos/sin(phase)
FastCoefficients = namedtuple("FastCoefficients", (
    "off", "amp", "W", "cph", "sph", "cWh", "sWh", "iW",
    "am", "e1m", "e2m", "exm", "iJm",  # motor in backlash
    "al", "e1l", "e2l", "exl", "c0l", "ccl", "sin_l", "Ppl", "Qpl",  # load in backlash
    "ac", "e1c", "e2c", "exc", "c0c_off", "iJ", "ccc", "sin_c", "Ppc", "Qpc", "beta", "iN",  # coupled, in contact
))


@njit
def _coefficients(P, D, h):
    """:class:`FastCoefficients` of a sample of length h [s]: exp(-a h) and its integrals per mode,
    the particular solution of the sinusoidal load torque, and reciprocals (a division per use
    would cost more than the rest of the step)."""
    N = P[P_N]
    beta = P[P_BETA]
    Jm = P[P_JM]
    Jl = P[P_JL]
    Bm = P[P_BM]
    Bl = P[P_BL]
    J = Jm + Jl / (N * N)
    B = Bm + Bl / (N * N)
    off = D[D_OFFSET]
    amp = D[D_AMP]
    W = D[D_W]
    cph = math.cos(D[D_PHASE])
    sph = math.sin(D[D_PHASE])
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
    iW = 1.0 / W if W != 0.0 else 0.0
    return FastCoefficients(off, amp, W, cph, sph, cWh, sWh, iW,
                            am, e1m, e2m, exm, 1.0 / Jm,
                            al, e1l, e2l, exl, c0l, ccl, sin_l, Ppl, Qpl,
                            ac, e1c, e2c, exc, off / N, 1.0 / J, ccc, sin_c, Ppc, Qpc, beta, 1.0 / N)


@njit
def _free_step(x, u, dh, sw0, cw0, sw1, cw1, cf):
    """Advance x over one sample in backlash (both bodies free) under torque u [N m].

    The step is h + dh (dh: the rounding of the time grid): the coefficients are
    corrected to first order, d e1/dtau = exp(-a tau), d e2/dtau = e1. (sw, cw):
    sin/cos(W t) at the start (0) and end (1) of the sample.
    """
    e1 = cf.e1m + dh * cf.exm
    e2 = cf.e2m + dh * cf.e1m
    ex = 1.0 - cf.am * e1
    c0 = u * cf.iJm
    x[0] = x[0] + x[1] * e1 + c0 * e2
    x[1] = x[1] * ex + c0 * e1
    e1 = cf.e1l + dh * cf.exl
    e2 = cf.e2l + dh * cf.e1l
    ex = 1.0 - cf.al * e1
    th = x[2] + x[3] * e1 + cf.c0l * e2
    w = x[3] * ex + cf.c0l * e1
    if cf.sin_l:
        wp0 = cf.Ppl * sw0 + cf.Qpl * cw0
        wp1 = cf.Ppl * sw1 + cf.Qpl * cw1
        w += wp1 - wp0 * ex
        dth = (-cf.Ppl * (cw1 - cw0) + cf.Qpl * (sw1 - sw0)) * cf.iW
        th += dth - wp0 * e1
    elif cf.ccl != 0.0:
        th += cf.ccl * e2
        w += cf.ccl * e1
    x[2] = th
    x[3] = w


@njit
def _contact_step(x, u, mode, dh, sw0, cw0, sw1, cw1, cf):
    """Advance x over one sample in contact on flank ``mode`` (the rigidly coupled drive); see :func:`_free_step`."""
    e1 = cf.e1c + dh * cf.exc
    e2 = cf.e2c + dh * cf.e1c
    ex = 1.0 - cf.ac * e1
    c0 = (u - cf.c0c_off) * cf.iJ
    th = x[0] + x[1] * e1 + c0 * e2
    w = x[1] * ex + c0 * e1
    if cf.sin_c:
        wp0 = cf.Ppc * sw0 + cf.Qpc * cw0
        wp1 = cf.Ppc * sw1 + cf.Qpc * cw1
        w += wp1 - wp0 * ex
        dth = (-cf.Ppc * (cw1 - cw0) + cf.Qpc * (sw1 - sw0)) * cf.iW
        th += dth - wp0 * e1
    elif cf.ccc != 0.0:
        th += cf.ccc * e2
        w += cf.ccc * e1
    x[0] = th
    x[1] = w
    x[2] = (th - mode * cf.beta) * cf.iN
    x[3] = w * cf.iN


@njit
def _row_due(fast, j, n_out, out_dt, t_end):
    """(fast, out_here, t_out): a row due at the sample's end keeps the fast path (written after
    it); a row strictly inside the sample needs the exact path."""
    out_here = False
    t_out = 0.0
    if fast and j < n_out:
        t_out = j * out_dt
        if t_out <= t_end + 1e-12 * (1.0 + t_end):
            if t_out >= t_end - 1e-15 * (1.0 + t_end):
                out_here = True
            else:
                fast = False
    return fast, out_here, t_out


# the loop's own helpers, inlined into it without reference counting (gearplay.sim.codegen)
_memo: dict = {}
if PLAIN or not JIT:
    (_k_saturate, _k_write_out, _k_no_event, _k_bound_consts, _k_finite, _k_set_sine_memo, _k_sincos, _k_rotate,
     _k_coefficients, _k_free_step, _k_contact_step, _k_row_due) = (
        saturate, write_out, _no_event_s, _bound_consts, finite, set_sine_memo, sincos, rotate, _coefficients,
        _free_step, _contact_step, _row_due)
    _CORE_FLAGS: dict = {}
else:
    (_k_saturate, _k_write_out, _k_no_event, _k_bound_consts, _k_finite, _k_set_sine_memo, _k_sincos, _k_rotate,
     _k_coefficients, _k_free_step, _k_contact_step, _k_row_due) = (
        inline_clone(f, _memo, inline=f is not _coefficients)  # _coefficients: once per run, an ordinary call
        for f in (saturate, write_out, _no_event_s, _bound_consts, finite, set_sine_memo, sincos, rotate, _coefficients,
                  _free_step, _contact_step, _row_due))
    _CORE_FLAGS = {"_nrt": False}
# the controller's kernels: bound per spec by _entry (placeholders; the module-level loop is never compiled)
_k_supervise = _k_law = _k_post_sample = None


# ----------------------------------------------------------------------------
# sampled-data loop
# ----------------------------------------------------------------------------
def _sampled_core(P, D, R, RT, RV, C, CS, x, buf, rtab, duration, h, out_dt, OUT, EV, max_events, fail, exact):
    """The sampled loop on preallocated ``x`` (state, updated) and ``buf``; see :func:`run_sampled`.

    Per sample k: controller (supervise, law at t_k), actuator limit, the
    controller's state update (post_sample), then the plant over [t_k, t_k+1]
    under the held torque: fast path (:func:`_coefficients`) or
    :func:`_sample_general` (every sample if ``exact``). ``rtab``:
    :func:`rotation_table` of the reference's W and h.
    """
    cf = _k_coefficients(P, D, h)
    off, amp, W, cph, sph, cWh, sWh = cf.off, cf.amp, cf.W, cf.cph, cf.sph, cf.cWh, cf.sWh
    K = _k_bound_consts(P, D)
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
    pend_z = -1  # output row at the end of a sample whose torque_zoh (the next command) is still to fill in
    pend_t = 0.0
    pend_cm = _i64(0)
    # a sine reference: sin/cos(W_r t_k + phase) handed to the law (reference.set_sine_memo),
    # rotated from an anchor sincos(W_r (m h) + phase), m = k - k % REF_TABLE, by a table of
    # sin/cos(W_r b h), b < REF_TABLE: one rotation, within the rounding of the argument
    ref_sine = R[R_KIND] == SINE and R[R_W] != 0.0
    Wr = R[R_W]
    phr = R[R_PHASE]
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
                OUT[pend, OUT_X1D] = x1d_r
                OUT[pend, OUT_X3D] = x3d_r
            else:
                OUT[pend, OUT_X1D] = x1d
                OUT[pend, OUT_X3D] = x3d
            pend = -1
        u = _k_saturate(C, ur)
        if pend_z >= 0:
            OUT[pend_z, OUT_TZOH] = u
            pend_z = -1
        _k_post_sample(C, CS, tk, x, u, cmode)
        if k == 0:
            mode, exitk = initial_mode(P, D, tk, x, u)
        fast, out_here, t_out = _k_row_due(not exact and 0 < k < n_samples - 1, j, n_out, out_dt, t_end)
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
            j0 = j
            status, j, n_ev, mode, exitk = _sample_general(P, D, R, RT, RV, C, CS, x, buf, tk, t_end, u, s, cmode,
                                                           mode, exitk, j, out_dt, OUT, EV, n_ev, max_events, fail)
            if status != STATUS_OK:
                return status, j, n_ev
            if j > j0 and OUT[j - 1, OUT_T] >= t_end - 1e-15 * (1.0 + t_end):
                pend_z = j - 1
            continue
        # ---- fast path: one event-free sample with the precomputed coefficients, over t_end - tk (the
        # difference of two grid times, as on the exact path: h + dh, dh the rounding of the grid)
        sw1 = sw0 * cWh + cw0 * sWh
        cw1 = cw0 * cWh - sw0 * sWh
        dh = (t_end - tk) - h
        if mode == FREE:
            _k_free_step(x, u, dh, sw0, cw0, sw1, cw1, cf)
        else:
            _k_contact_step(x, u, mode, dh, sw0, cw0, sw1, cw1, cf)
        sw0 = sw1
        cw0 = cw1
        since += 1
        if not (math.isfinite(x[0]) and math.isfinite(x[1]) and math.isfinite(x[2]) and math.isfinite(x[3])):
            fail[FAIL_T] = t_end
            for i in range(4):
                fail[FAIL_X + i] = x[i]
            return STATUS_NONFINITE, j, n_ev
        if out_here:
            tr = t_out if t_out < t_end else t_end
            # T_L(t_end) from the rotated sin/cos(W t) (saves a sin per row; rounding-level difference)
            TLr = off + amp * (sw0 * cph + cw0 * sph)
            _k_write_out(OUT, j, tr, x, u, mode, cmode, s, 0.0, 0.0, TLr)
            pend = j
            pend_z = j
            pend_t = tr
            pend_cm = cmode
            j += 1
    if pend_z >= 0:
        # the last row: the command the controller computes at the end of the run
        ur, _, _, _ = _k_law(C, CS, duration, x, _k_supervise(C, CS, duration, x), R, RT, RV)
        OUT[pend_z, OUT_TZOH] = _k_saturate(C, ur)
    return STATUS_OK, j, n_ev


def _run_sampled(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, exact):
    """:func:`run_sampled` once compiled for one spec (:func:`_entry`).

    ``exact`` (a run-time bool: one compiled loop for both): every sample on the exact path.
    """
    x = x0.copy()
    buf = np.empty(4)
    res = _sampled_core(P, D, R, RT, RV, C, CS, x, buf, rotation_table(R[R_W], h), duration, h, out_dt, OUT, EV,
                        max_events, fail, exact)
    R[R_TMEMO] = np.nan  # leave R as packed
    return res


@per_spec
def _entry(spec):
    """The compiled sampled loop for controller ``spec`` (built once per spec).

    Each spec gets its own copies of the loop, of the exact path and of the
    entry point, with the spec's kernels inlined (:func:`gearplay.sim.codegen.spec_kernels`):
    a loop contains only the controller it runs.
    """
    memo: dict = {}
    ks = spec_kernels(spec, memo)
    general = spec_copy(_sample_general, spec, ks)
    core = spec_copy(_sampled_core, spec, {**ks, "_sample_general": general}, **_CORE_FLAGS)
    return spec_copy(_run_sampled, spec, {"_sampled_core": core})


def run_sampled(spec, P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, exact=False):
    """Sampled-data closed loop, torque held over each sample of length h [s].

    Parameters
    ----------
    spec : ControllerSpec
        The controller (:mod:`gearplay.control.registry`); ``C``, ``CS`` are packed for it.
    P, D, R, RT, RV, C, CS, x0 : ndarray
        The packed scenario (:func:`gearplay.sim.packing.packed`; layouts in :mod:`gearplay.layout`).
    duration, h, out_dt : float
        Run length, sample period and output period [s].
    OUT, EV : ndarray
        Output rows (``OUT_*`` columns) at multiples of ``out_dt`` and events (``EV_*``), written in place.
    max_events : int
    fail : ndarray
        On failure holds the time and state (``FAIL_T``, ``FAIL_X``).
    exact : bool
        Run every sample on the exact path (the check of the fast path).

    Returns
    -------
    (status, n_out, n_events) : (int, int, int)
        ``status`` is one of ``STATUS_*`` (:mod:`gearplay.layout`).
    """
    return _entry(spec)(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, exact)


if JIT:
    prune_stale_caches()
