"""The sampled-data driver: one compiled loop for every plant, controller and measurement chain.

Per control sample k (t_k = k h), with the chain of :mod:`gearplay.sim.chain`:

1. with ``[sensors]``: the encoder readings (quantised, noisy, delayed) go to the controller's
   estimator, whose estimate ``XH`` is what the controller's kernels see (else the exact state);
2. the controller: ``supervise`` and ``law`` at t_k, plus the torque input of the run
   (``simulate(..., torque_input=)``), the torque limit, the rate limit; ``post_sample``;
3. the plant over [t_k, t_k+1] under the held command (and the actuator lag's decaying part,
   x[4]): the contact model's mode table (:mod:`gearplay.model.contact`) propagated exactly
   (:mod:`gearplay.sim.propagator`):

   * *fast path*: the whole sample in one step of the cached Phi(h), when the contact model's
     a-priori bound (``no_event``) shows that no event function can cross zero in it (the ideal
     plant and the elastic mesh with friction and an actuator lag: almost every sample);
   * otherwise :func:`gearplay.sim.walk.advance`: the whole sample in one step if no event
     function is positive at its end and none grazes inside, else the exact walk on the dyadic
     grid to the first event, whose reset (:func:`gearplay.sim.walk.handle`) the contact model
     applies;
   * output rows at their exact times (the law evaluated there for x1d; x3d is the scenario's
     reference).

The controller's kernels always see the record ``XH`` (layout ``XH_*``): the estimate with
``[sensors]``, else the exact state with NaN in the estimator's slots. The law logs into ``LOG``
(``LOG_*``): the sliding column and x1d, and the spec's own signals (``SIG``, one row per output row,
the values of the sample's law call, held like the torque).

The loop is compiled once per (controller, contact model) with the controller's kernels and the
fast path inlined (:mod:`gearplay.sim.codegen`); the walk, the resets and the tables are compiled
once per contact model, shared by every controller and cached on disk.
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
    LOG_EXTRA,
    LOG_S,
    LOG_SIZE,
    LOG_X1D,
    N_ACTIVE,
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
    P_LAG,
    R_KIND,
    R_PHASE,
    R_TMEMO,
    R_W,
    RESETS_PER_SAMPLE,
    SN_DELAY,
    SN_ON,
    SN_RATE,
    ST_EVENTS,
    ST_FAST,
    ST_SAMPLES,
    ST_SIZE,
    STATUS_ESTIMATE,
    STATUS_EVENT_BUDGET,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_STALLED,
    XH_DM,
    XH_MODE,
    XH_SIZE,
    XH_TL,
)
from gearplay.model.modes import has_friction
from gearplay.model.reference import SINE, load_reference, set_sine_memo
from gearplay.model.trig import REF_TABLE, rotate, rotation_table, sincos
from gearplay.sim.chain import measure, rate_limited, write_chain
from gearplay._jit import JIT
from gearplay.sim.codegen import (I64, PLAIN, LoopEntry, contact_bundle, contact_slug, entry_memo,
                                  estimator_kernel, kernel_clones, spec_kernels, spec_slug, specialize)
from gearplay.sim.propagator import fast_step, fill_rotations, new_tables, new_work
from gearplay.sim.walk import FULL, W_G, W_SCN, W_XN, WV_ROWS

TRIG_ANCHOR = 256  # sin/cos(W t) recomputed directly every this many samples

# bound per (controller, contact model) by gearplay.sim.codegen (placeholders: the module-level loop is never compiled)
_k_supervise = _k_law = _k_post_sample = _k_estimate = None
_c_linear_mode = _c_forcing = _c_no_event = _c_project = _c_sample_start = None


@njit
def saturate(C_limit, u):
    if u > C_limit:
        return C_limit
    if u < -C_limit:
        return -C_limit
    return u


@njit
def finite(x):
    for i in range(4):
        if not math.isfinite(x[i]):
            return False
    return True


@njit
def sync_state(XH, x):
    """The kernels' record without [sensors]: the exact state (the estimator's slots stay NaN)."""
    for i in range(4):
        XH[i] = x[i]


@njit
def blank_estimates(XH):
    """NaN in the estimator's slots of XH (nothing estimates the flank or the disturbances)."""
    XH[XH_MODE] = math.nan
    XH[XH_TL] = math.nan
    XH[XH_DM] = math.nan


@njit
def call_law(C, CS, t, y, cmode, R, RT, RV, LOG):
    """(u, s, x1d): the law's torque and its logged sliding variable and motor reference (LOG cleared first)."""
    for i in range(LOG_SIZE):
        LOG[i] = 0.0
    u = _k_law(C, CS, t, y, cmode, R, RT, RV, LOG)
    return u, LOG[LOG_S], LOG[LOG_X1D]


@njit
def reference_x3d(R, RT, RV, t):
    """The scenario's load reference x3d(t) [rad] (the result's column, whatever the controller tracks)."""
    return load_reference(R, RT, RV, t, False)[0]


@njit
def write_signals(SIG, j, LOG):
    """Row j of the spec's own signals: LOG[LOG_EXTRA:] of the sample's law call."""
    for i in range(SIG.shape[1]):
        SIG[j, i] = LOG[LOG_EXTRA + i]


@njit
def write_out(OUT, j, t, x, u, mode, cmode, s, x1d, x3d, TL):
    """Output row j (columns ``OUT_*``); torque_zoh (the command from t on) is filled by the next sample."""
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
    OUT[j, OUT_TZOH] = u


@njit
def _fail(fail, t, x):
    fail[FAIL_T] = t
    for i in range(4):
        fail[FAIL_X + i] = x[i]


@njit
def _fast(P, D, TAB, READY, ROT, TAU, A, E, WK, WV, K, x, sc, u, mode, dm, dl, aux, h, TL0, ensure):
    """The whole sample in one step of the cached Phi(h) if the contact model's bound allows; True if taken."""
    lm = _c_linear_mode(P, mode, dm, dl, aux)
    if not _c_no_event(K, mode, dm, dl, aux, h, x, u, TL0):
        return False
    if READY[lm, 0] == 0:
        ensure(P, D, TAB, READY, TAU, lm, 0, A, E, WK)
    g = WV[W_G]
    _c_forcing(P, D, x, u, mode, dm, dl, lm, g)
    xn = WV[W_XN]
    scn = WV[W_SCN]
    fast_step(TAB, ROT, READY[lm, 0] - 1, lm, x, g, sc, xn, scn)
    for i in range(5):
        x[i] = xn[i]
    sc[0] = scn[0]
    sc[1] = scn[1]
    _c_project(P, x, mode)
    return True


@njit
def _anchor_trig(sc, W, tk, trig):
    """sin/cos(W t_k) into sc every ``TRIG_ANCHOR`` samples (else carried over from the last sample's end,
    rotated exactly); returns the next count."""
    if trig == 0:
        sc[0] = math.sin(W * tk)
        sc[1] = math.cos(W * tk)
    trig += 1
    return 0 if trig == TRIG_ANCHOR else trig


@njit
def _next_stop(j, n_out, out_dt, tk, t_end, h, pos, last):
    """(is_row, t_row, target): whether output row j falls in this sample, its time, and the position the
    plant is advanced to next (the row's, or the sample's end ``last``; a row within 1e-15 (1 + t) s of the
    sample's end is at its end)."""
    target = last
    is_row = False
    t_row = 0.0
    if j < n_out:
        t_row = j * out_dt
        if t_row <= t_end + 1e-12 * (1.0 + t_end):
            is_row = True
            if t_row < t_end - 1e-15 * (1.0 + t_end):
                target = min(max(_i64(round((t_row - tk) / h * FULL)), pos), last)
    return is_row, t_row, target


@njit
def _command(ur, u, limit, rate, lagged, x):
    """The held command from the law's (plus the torque input): torque limit, then rate limit; with a lag the
    motor torque stays continuous (its lag part x[4] takes up the command's jump)."""
    un = rate_limited(saturate(limit, ur), u, rate)
    if lagged:
        x[4] = u + x[4] - un
    return un


@njit
def _sine_memo(R, rtab, tk, rb, sra, cra):
    """Hand the law sin/cos(W_r t_k + phase) of a sine reference: a rotation by row rb of ``rtab`` from the
    anchor (sra, cra), re-anchored when rb = 0; returns the anchor."""
    if rb == 0:
        sra, cra = sincos(R[R_W] * tk + R[R_PHASE])
    sr, cr = rotate(sra, cra, rtab, rb)
    set_sine_memo(R, tk, sr, cr)
    return sra, cra


@njit
def _pending_refs(C, CS, R, RT, RV, OUT, pend, pend_t, pend_cm, xc, tk, cmode, x1d, LOGR):
    """x1d, x3d of a row written at the end of the last sample: this sample's law call when the time and the
    mode agree (the state and CS have not changed since), else the law evaluated at the row; x3d with the
    sample's sine memo."""
    if pend_t != tk or pend_cm != cmode:
        _, _, x1d = call_law(C, CS, pend_t, xc, pend_cm, R, RT, RV, LOGR)
    OUT[pend, OUT_X1D] = x1d
    OUT[pend, OUT_X3D] = reference_x3d(R, RT, RV, pend_t)


@njit
def _row(C, CS, R, RT, RV, OUT, j, tr, x, xc, u, mode, cmode, s, DK, sc, later, sensed, LOGR):
    """Output row j at tr: T_L from the propagated sin/cos; x1d from the law now or (``later``) next sample."""
    TL = DK[0] + DK[1] * sc[0] + DK[2] * sc[1]
    if later:
        write_out(OUT, j, tr, x, u, mode, cmode, s, 0.0, 0.0, TL)
        return
    x3d = reference_x3d(R, RT, RV, tr)
    if not sensed:
        sync_state(xc, x)
    _, _, rx1d = call_law(C, CS, tr, xc, cmode, R, RT, RV, LOGR)
    write_out(OUT, j, tr, x, u, mode, cmode, s, rx1d, x3d, TL)


def _driver_core(P, D, R, RT, RV, C, CS, x, duration, h, out_dt, OUT, EV, max_events, fail, TAB, READY, ROT, TAU,
                 A, E, WK, WV, WI, sc, DK, K, rtab, SN, ES, UH, YR, NS, XH, OUTS, UIN, ST, limit, exact, LOG, LOGR,
                 SIG, advance, handle, ensure, initial):
    """The sampled loop; see :func:`run_driver`. Returns (status, n_out, n_ev).

    ``advance``, ``handle``, ``ensure``, ``initial`` are the contact model's walk, event handling,
    tabulation of a mode's Phi(h) and first mode decision (:mod:`gearplay.sim.walk`, the table's own),
    passed by address (:class:`gearplay.sim.codegen.Pointer`): compiled once per contact model, not
    again into every loop. The table's ``sample_start`` (every sample of a plant with friction) and
    the estimator (every sample with ``[sensors]``) stay inlined: through their addresses they cost
    7 % of the ideal hybrid-smc run and 5-8 % of realistic-test1's.

    An output row at the end of a sample takes T_L from the propagated sin/cos and, without
    ``[sensors]``, x1d and x3d from the next sample's law call (same t, state, CS and mode); a sine
    reference's sin/cos(W_r t_k + phase) are handed to the law by a table rotation from an anchor
    every ``REF_TABLE`` samples (``rtab``; :func:`gearplay.model.reference.set_sine_memo`).
    """
    n_out, n_uh, n_uin = OUT.shape[0], UH.shape[0], UIN.shape[0]
    n_ev, j, n_fast = _i64(0), _i64(0), 0
    mode, dm, dl, aux = _i64(FREE), _i64(0), _i64(0), _i64(0)  # the mode state (gearplay.model.modes)
    n_samples = int(math.ceil(duration / h - 1e-9))
    unit = h / FULL
    W = D[D_W]
    pend_z = -1  # a row at the end of a sample whose torque_zoh (the next command) is still to fill in
    pend, pend_t, pend_cm = -1, 0.0, _i64(0)  # ... whose x1d, x3d are still to fill in (from the next law call)
    u = 0.0
    sensed, lagged, fr = SN[SN_ON] > 0.0, P[P_LAG] > 0.0, has_friction(P)
    rate, delay = SN[SN_RATE], int(SN[SN_DELAY])
    chain_out, noisy = OUTS.shape[0] > 0, NS.shape[0] > 0
    ref_sine = R[R_KIND] == SINE and R[R_W] != 0.0
    sra, cra, rb, trig = 0.0, 1.0, 0, 0  # the sine's sin/cos; k mod REF_TABLE, k mod TRIG_ANCHOR
    ym, yl = math.nan, math.nan
    xc = XH  # what the kernels see
    if not sensed:
        blank_estimates(XH)
    for k in range(n_samples):
        tk = k * h
        t_end = duration if k == n_samples - 1 else min((k + 1) * h, duration)
        if ref_sine:
            sra, cra = _sine_memo(R, rtab, tk, rb, sra, cra)
        rb = rb + 1 if rb + 1 < REF_TABLE else 0
        if sensed:
            ym, yl = measure(SN, x, NS, k, noisy, YR, delay)
            _k_estimate(C, SN, ES, UH, k, tk, ym, yl, XH)
            if not finite(XH):  # the estimator failed, not the plant
                _fail(fail, tk, x)
                return STATUS_ESTIMATE, j, n_ev
        else:
            sync_state(XH, x)
        cmode = _k_supervise(C, CS, tk, xc)
        ur, s, x1d = call_law(C, CS, tk, xc, cmode, R, RT, RV, LOG)
        if pend >= 0:
            _pending_refs(C, CS, R, RT, RV, OUT, pend, pend_t, pend_cm, xc, tk, cmode, x1d, LOGR)
            pend = -1
        u = _command(ur + (UIN[k] if n_uin > 0 else 0.0), u, limit, rate, lagged, x)
        if sensed:
            UH[k & (n_uh - 1)] = u  # k mod len(UH), a power of two (chain.ring_size)
        if pend_z >= 0:
            OUT[pend_z, OUT_TZOH] = u
            pend_z = -1
        _k_post_sample(C, CS, tk, xc, u, cmode, LOG)  # LOG: this sample's own law call's record
        if k == 0:
            mode, dm, dl, aux = initial(P, D, tk, x, u + x[4])
        elif fr:
            mode, dm, dl, aux, n_ev = _c_sample_start(P, D, tk, x, u + x[4], mode, dm, dl, aux, EV, n_ev)
        trig = _anchor_trig(sc, W, tk, trig)
        last = FULL if t_end - tk >= h * (1.0 - 1e-9) else _i64(round((t_end - tk) / h * FULL))  # the grid's rounding
        pos = _i64(0)
        resets = 0
        fast_ok = 0 < k < n_samples - 1 and not exact
        while True:
            is_row, t_row, target = _next_stop(j, n_out, out_dt, tk, t_end, h, pos, last)
            fast_here = fast_ok and not (is_row and target < last)
            hit = False
            if fast_here and pos == 0 and _fast(P, D, TAB, READY, ROT, TAU, A, E, WK, WV, K, x, sc, u,
                                                               mode, dm, dl, aux, h,
                                                               DK[0] + DK[1] * sc[0] + DK[2] * sc[1], ensure):
                pos = target
                n_fast += 1
            elif pos < target or pos == 0:
                pos, hit = advance(P, D, DK, TAB, READY, ROT, TAU, A, E, WK, WV, WI, x, sc, tk, unit, pos, target,
                                   u, mode, dm, dl, aux, fast_here, ST)
                _c_project(P, x, mode)
            if not finite(x):
                _fail(fail, tk + pos * unit, x)
                return STATUS_NONFINITE, j, n_ev
            if hit:
                te = tk + pos * unit
                ST[ST_EVENTS] += 1
                mode, dm, dl, aux, n_ev = handle(P, D, DK, WV, WI, te, x, sc, u, mode, dm, dl, aux, EV, n_ev)
                resets += 1  # recorded or not: a rule that keeps resetting without progress stalls the run
                if n_ev > max_events or resets > RESETS_PER_SAMPLE:
                    _fail(fail, te, x)
                    return (STATUS_EVENT_BUDGET if n_ev > max_events else STATUS_STALLED), j, n_ev
                continue
            if is_row:
                tr = t_row if t_row < t_end else t_end
                later = target == last and not sensed and k < n_samples - 1  # x1d, x3d from the next law call
                _row(C, CS, R, RT, RV, OUT, j, tr, x, xc, u, mode, cmode, s, DK, sc, later, sensed, LOGR)
                write_signals(SIG, j, LOG)
                if later:
                    pend = j
                    pend_t = tr
                    pend_cm = cmode
                if chain_out:
                    write_chain(OUTS, j, ym, yl, XH, sensed, u + x[4])
                if target == last:
                    pend_z = j
                j += 1
                continue
            break
    ST[ST_SAMPLES] = n_samples
    ST[ST_FAST] = n_fast
    if pend_z >= 0:
        if not sensed:
            sync_state(xc, x)
        ur, _, _ = call_law(C, CS, duration, xc, _k_supervise(C, CS, duration, xc), R, RT, RV, LOGR)
        OUT[pend_z, OUT_TZOH] = saturate(limit, ur)
    R[R_TMEMO] = math.nan  # leave R as packed
    return STATUS_OK, j, n_ev


def _run_driver(core, bound_consts, n_lm, ptrs, P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events,
                fail, SN, ES, UH, YR, NS, OUTS, UIN, ST, limit, exact, SIG):
    """The work arrays of one run (in Python), then one call of the compiled ``core``.

    Not compiled itself: numba links the whole code of a callee into its caller and optimises and
    generates it again, so a compiled wrapper around the core doubled the loop's LLVM time
    (docs/performance.md).
    """
    x = np.zeros(5)  # the state and, in x[4], the actuator lag's part of the motor torque
    x[:4] = x0[:4]
    TAB, READY, ROT, TAU = new_tables(h, n_lm)
    fill_rotations(D, ROT, TAU, P[P_LAG])
    A, E, WK = new_work()
    DK = np.array([D[D_OFFSET], D[D_AMP] * math.cos(D[D_PHASE]), D[D_AMP] * math.sin(D[D_PHASE]), D[D_W]])
    WV = np.zeros((WV_ROWS, 5))
    WI = np.zeros((2, N_ACTIVE), dtype=np.int64)
    K = bound_consts(P, D)
    sc, XH = np.zeros(2), np.zeros(XH_SIZE)
    advance, handle, ensure, initial = ptrs
    fns = (advance.typed(P, D, DK, TAB, READY, ROT, TAU, A, E, WK, WV, WI, x, sc, 0.0, 0.0, I64, I64, 0.0, I64, I64,
                         I64, I64, False, ST),
           handle.typed(P, D, DK, WV, WI, 0.0, x, sc, 0.0, I64, I64, I64, I64, EV, I64),
           ensure.typed(P, D, TAB, READY, TAU, I64, I64, A, E, WK),
           initial.typed(P, D, 0.0, x, 0.0))
    return core(P, D, R, RT, RV, C, CS, x, duration, h, out_dt, OUT, EV, max_events, fail, TAB, READY, ROT,
                TAU, A, E, WK, WV, WI, sc, DK, K, rotation_table(R[R_W], h), SN, ES, UH, YR, NS,
                XH, OUTS, UIN, ST, limit, exact, np.zeros(LOG_SIZE), np.zeros(LOG_SIZE), SIG, *fns)


def run_driver(spec, contact, P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events, fail, chain,
               uin=None, limit=math.inf, exact=False, SIG=None):
    """Sampled-data closed loop, torque held over each sample of length h [s].

    Parameters
    ----------
    spec : ControllerSpec
        The controller; ``C``, ``CS`` are packed for it.
    contact : ContactModel
        The plant's contact model (:mod:`gearplay.model.contact`).
    P, D, R, RT, RV, C, CS, x0 : ndarray
        The packed scenario (:func:`gearplay.sim.packing.packed`; layouts in :mod:`gearplay.layout`).
    duration, h, out_dt : float
        Run length, sample period and output period [s].
    OUT, EV : ndarray
        Output rows (``OUT_*`` columns) at multiples of ``out_dt`` and events (``EV_*``), written in place.
    max_events : int
    fail : ndarray
        On failure holds the time and state (``FAIL_T``, ``FAIL_X``).
    chain : tuple
        (SN, ES, UH, YR, NS, OUTS) of :func:`gearplay.sim.chain.pack_chain`.
    uin : ndarray, optional
        A torque input per sample [N m] added to the controller's command before the limits.
    limit : float
        The torque limit [N m].
    exact : bool
        Every sample through the walk (no one-step fast path): the check of the fast path.
    SIG : ndarray, optional
        (n_out, len(spec.signals)): the spec's own logged signals, written in place.

    Returns
    -------
    (status, n_out, n_events, stats) : (int, int, int, ndarray)
        ``status`` is one of ``STATUS_*``; ``stats`` the counters ``ST_*``.
    """
    uin = np.zeros(0) if uin is None else np.ascontiguousarray(uin, dtype=np.float64)
    ST = np.zeros(ST_SIZE, dtype=np.int64)
    SIG = np.zeros((OUT.shape[0], 0)) if SIG is None else SIG
    status, n, n_ev = driver_entry(spec, contact)(P, D, R, RT, RV, C, CS, x0, duration, h, out_dt, OUT, EV, max_events,
                                                   fail, *chain, uin, ST, float(limit), bool(exact), SIG)
    return status, n, n_ev, ST


@entry_memo
def driver_entry(spec, contact):
    """The sampled driver (:mod:`gearplay.sim.driver`) compiled for controller ``spec`` and ``contact``.

    The loop's own copy inlines the spec's kernels, the chain's kernels and the contact model's
    per-sample parts; the contact model's walk, resets and tables are the shared
    :func:`contact_bundle`.
    """
    bundle = contact_bundle(contact)
    memo: dict = {}
    subs = {**spec_kernels(spec, memo), **estimator_kernel(spec, memo), **bundle}
    slug = f"{spec_slug(spec)}_{contact_slug(contact)}"
    flags = {} if (PLAIN or not JIT) else {"_nrt": False}
    core = specialize(_driver_core, slug, kernel_clones(_driver_core, memo, subs=subs), **flags)
    ptrs = tuple(bundle["_p_" + n] for n in ("advance", "handle", "ensure", "initial"))
    return LoopEntry(core, _run_driver, bundle["_c_bound_consts"], bundle["_c_N_LM"], ptrs)
