"""A hybrid sliding-mode controller that works on the physical (rigid-contact) plant.

The paper's structure is kept: one sliding-mode law per mode (contact /
backlash), a supervisor that picks the law from the measured gap, and a
smooth (boundary-layer) switching term whose gain is the paper's bound
(eqs 27, 38). What is changed, and why (docs/hybrid-smc.md has the numbers):

1. **Reaching with a proportional term** (constant-plus-proportional rate
   reaching law, Gao & Hung 1993, IEEE Trans. Ind. Electron. 40(1) 45-55)::

       s_dot = -K s - k sat(s / phi)

   The paper's reaching term is only ``k phi(s)`` with k ~ 0.04 rad/s^2 (the
   uncertainty bound), so a position error is removed in ~100 s. With K the
   error dynamics in contact are (d/dt + lambda)(d/dt + K) e = 0; we place
   both poles at the contact bandwidth ``omega_b`` (lambda = K = omega_b).
   The surface is s = de + lambda e throughout (eq 33's lambda e read as
   lambda de, as in the "corrected" reading of paper_smc).

2. **Disturbance observer and motor-parameter estimator** (Ohnishi's DOB,
   Ohnishi, Shibata & Murakami 1996, IEEE/ASME Trans. Mechatronics 1(1)
   56-67; recursive least squares, e.g. Astrom & Wittenmark, Adaptive
   Control, 2nd ed., ch. 2): a load-side lumped disturbance T_L_hat (T_L plus
   the load's model errors) is estimated from the measured speeds and the
   *applied* (saturated) torque, first order at ``observer_bandwidth``, from
   the rigid body in contact and from the free load in backlash; the motor's
   inertia, damping and Coulomb friction errors (theta_J, theta_B, theta_F)
   are identified by RLS on the free motor during every crossing, which
   splits the contact-mode estimate into its motor and load parts: the
   motor's friction (F_c,m + theta_F) sat(omega_m / v_land) is taken out of
   the rigid body's balance and added to the torques the pair model computes,
   so that T_L_hat means the same in both modes (a friction fitted as a
   damping is right only at the speeds it was fitted at, and the need read in
   contact then disagrees with the one read in free motion: the drive hunts
   between the flanks, :func:`_motor_friction`). Only sample intervals without an
   impact are used; if the teeth part under a contact-law torque the
   estimate is moved to the value that torque balances. The switching gain
   k only has to cover what the observer misses.

3. **Contact flank from the torque the load needs** (instead of
   sign(xdot_3d), paper eq 31 / section 5.1). The gear torque the load needs
   to follow the contact law is::

       T_need = J_l a3l + B_l omega_l + T_L_hat,   a3l = a3r - lambda de_l - K s_l

   (the discontinuous switching term left out). Teeth cannot pull, so the
   load must sit on the flank sign(T_need). A large need (|.| >= T_s, the
   need whose coasting over one crossing moves the load by
   ``coast_tolerance``, widened by the bounds) decides at once; a small one
   lets the need ``preview`` seconds ahead (the planned crossing time)
   decide, so that the crossing happens while the load coasts at almost no
   error; inside a dead band T_h (hysteresis) the current flank is kept (widened by the
   load's Coulomb friction F_c,l once the reference is at rest, the load too and within
   the rest band of it (REST_BAND beta / N, at most 5/8 of ``rest_tolerance``): friction then holds the load on either flank, and a need
   must exceed that band before it decides the flank; a load that has stood still
   (N |omega_l| <= v_land) for REST_DWELL / omega_b is held so within the hold band (HOLD_BAND beta / N, at most
   7/8 of ``rest_tolerance``),
   the in-position window of a positioning servo); a
   crossing under way is not reversed unless the need now is large and
   opposite. With measured feedback, at a turn of the reference the need is read with the load's
   Coulomb friction turned (-2 F_c,l sign(omega_l,last)): once the reference has turned and the load is
   slow (docs/hybrid-smc.md item 15), and already while the reference turns within half a planned
   crossing, so that the crossing is centred on the turn (item 17). While the reference rests and the
   load stands on its friction (measured feedback), a step that begins within two planned crossings
   chooses the flank: its driving one, with the need J_l (a_ref + F_c,l / J_l) of its start (the need
   read at rest is the friction's reaction to whatever the law pushes with, item 18). A frictionless load (measured
   feedback, nominal F_c,l <= T_h) decides with T_L_hat low-passed and held over a landing's mesh ring, inside a band
   of 2 T_h that keeps the flank wanted at the last sample (item 24); at a resting reference its crossings accelerate
   with a quarter of the torque limit (item 28). In contact the torque is clamped so that the predicted gear
   torque stays at least a small margin on the wanted flank: the law never
   tears the teeth apart by itself. With a load encoder its push into the flank
   rises by at most T_lim h / t_r per sample (t_r = ``contact_ramp``; from the landing
   sample on, where the estimate may close the gap a count early), so that teeth
   parted by less than the encoders resolve close at about
   (1/2) 6^(2/3) g^(2/3) (T_lim / (t_r J_m))^(1/3) (docs/hybrid-smc.md item 13); the
   dead band T_h then also covers the need's scatter from the readings (item 12).
   Contact = gap on a flank *and* zero relative speed.

4. **Soft landing in backlash mode**: the sliding variable of the backlash
   law is a *nonlinear* surface in the gap phase plane, the braking curve of
   a proximate time-optimal servo (PTOS, Workman, Kosut & Franklin 1987 /
   Franklin, Powell & Workman, Digital Control of Dynamic Systems, 3rd ed.,
   section 14.4)::

       s_bm = v_a - v*(d),  v*(d) = v_land + sqrt(2 a_b d + c^2) - c,  c = a_b/K_g

   with d = beta - sigma delta the distance to the target flank and v_a =
   sigma (omega_m - N omega_l) the approach speed. Far from the flank the
   law saturates (time-optimal acceleration under the torque limit), then
   it rides the braking curve at the deceleration a_b, which is a fraction
   ``torque_margin`` of what the torque limit surely gives on the worst-case
   motor inertia of the bounds (J_m <= 1/(b_bn - |Delta b_b|)), and it lands
   at v_land. v_land is **momentum matched**: the plastic impact gives both
   bodies the common speed (J_m w_m + J_l/N^2 N w_l)/(J_m + J_l/N^2), so the
   approach speed that leaves the load at the speed the contact law wants
   (v3r - lambda e_l) is chosen, clipped to [creep_speed, landing_speed]. On
   the sample in which the teeth meet the contact law already acts, so the
   torque after the impact pushes instead of braking. With measured feedback and steps, a motor within
   ``at_flank`` (two observer margins) of its flank is at it: no heading away from it is read there, and
   while the reference and the load rest in place (both needs inside the dead band) a motor that has
   crept that close is parked with u = 0 (docs/hybrid-smc.md item 20). There too, a landing whose reported
   distance is at the observer's floor (2 v_land h: the teeth may still be a margin apart) while the load needs
   that flank by more than FLOOR_NEEDS dead bands lands at FLOOR_LANDING v_land at least (item 21). The free
   load's own deceleration that the motor follows here (and the contact clamp) reads T_L_hat only within
   FREE_LOAD_BOUNDS (F_c,l + |T_L| bound): beyond, the estimate holds a model error of the push itself
   (:func:`~gearplay.control.hybrid_torques.free_load_torque`, item 22).

5. **Torque-consistent references**: a step reference is replaced by the
   rest-to-rest profile accelerate / coast / decelerate whose acceleration
   a_ref = torque_margin T_lim (b_cn - |Delta b_c|) / N the torque limit
   surely gives on the worst-case rigid inertia, and whose coast phase (free
   motion, the load's own damping) lasts one planned gap crossing: the flank
   change from driving to braking happens while the load needs no torque.
   A point-to-point move whose planned coast is at least a tenth of its
   transition T gets the same profile, with the acceleration that fits it in T
   (4 D / (T^2 - t_coast^2), at most a_ref); shorter coasts leave the quintic
   as it is. During a profile's coast and deceleration the braking flank is
   kept (item 3), and with measured feedback a step's coast keeps a push p_h on it
   (:func:`~gearplay.control.hybrid_plans.coast_push`, item 26). With measured feedback the first step of a drive that starts at rest waits for the planned
   crossing from the initial gap to its driving flank (:func:`~gearplay.control.hybrid_design.plan_start_delay`,
   item 19). A sine is used as it is, except for a start from rest: a catch-up that keeps
   the driving flank (:mod:`gearplay.control.profile`, docs/hybrid-smc.md item 14). The
   metrics still compare the load with the raw reference.

Everything is computed from the nominal model, the uncertainty bounds and
the sample rate by :func:`design_hybrid`; the user-facing design choices are
read from ``[controller.design]`` (keys in :data:`DESIGN_DEFAULTS`).

Gains: lambda = K = omega_b = 1 / t_c (t_c the planned crossing time of the
play 2 beta, :func:`crossing_time`): a reversal of the needed torque costs
one crossing during which the load is not controlled, and a faster contact
loop hunts between the flanks; K_b = 2 pi f_s / 20, K_g = K_b / 4,
observer L = 2 pi f_s / 50 (docs/hybrid-smc.md, "Design procedure").

Packed layout (:mod:`gearplay.layout`): parameters in the kind's block ``C[H_*]`` and the shared
step-profile block ``C[PR_*]``, discrete state in ``CS[S_*]``. The supervisor's flag ``controller_mode`` is 0 when the teeth
are in contact (contact law, unless a flank change was just commanded, in
which case the backlash law runs for that one sample), 1 otherwise (backlash
law). Sampled-data only: the observers live in ``post_sample``.
"""

from __future__ import annotations

import math

from gearplay._jit import njit
from gearplay.control.hybrid_ahead import _friction_turns, _reference
from gearplay.control.hybrid_torques import _clamp_torque, _clip, _free_decision, _friction_shape, _motor_friction, _rest_crossing, free_load_torque, sat
from gearplay.control.profile import start_catch_up
from gearplay.control.hybrid_design import REPORT_FLOOR, design_hybrid
from gearplay.control.hybrid_flank import _needs_ahead, _resting, _sensed_steps, _toward_target, _wanted_flank
from gearplay.layout import PR_CFRIC, PR_H, BM, CM, K_BETA, K_BLD, K_BM, K_DA1, K_DA2, K_DAC, K_DB, K_DC, K_CMESH, K_GAPTOL, K_JL, K_JM, K_KMESH, K_N, LOG_S, LOG_X1D, XH_DM, XH_MODE, XH_TL

from gearplay.control.hybrid_slots import (  # noqa: F401 - the slots, for the kernels and their users
    H_WB, H_PHIC, H_KB, H_KG, H_AB, H_VMAX, H_VMIN, H_PHIB, H_ALPHA, H_TH, H_TS, H_TP, H_AACC, H_JLO, H_JHI,
    H_PJ, H_PB, H_RLS, H_MARGIN, H_TLIM, H_TLMAX, H_MW, H_GAD, H_FCM, H_RAMP, H_REST, H_HOLD, H_ATF, H_NF, H_RING, S_TL, S_DM, S_WM, S_WL, S_U,
    S_ON, S_INIT, S_LAST, S_VR, S_DPREV, S_TJ, S_TB, S_P11, S_P12, S_P22, S_HEAD, S_GAP, S_TF, S_P13, S_P23,
    S_P33, S_SUT, S_SUE, S_SUED, S_SUUP, S_RT, S_LDIR, S_TLD, S_TLAND, S_SIGP, LOG_FLANK, pack_hybrid,
)


# ----------------------------------------------------------------------------
# kernels
# ----------------------------------------------------------------------------
@njit
def gap_side(C, x):
    """+1 / -1 if the teeth are in contact on the +beta / -beta flank, else 0.

    Contact = the measured gap sits on the flank (within ``gap_tolerance``)
    *and* the relative speed omega_m - N omega_l is zero (to rounding): a motor
    that merely reaches the flank at zero speed without touching is not
    counted as driving the load. With an elastic mesh in the nominal model
    (``K_KMESH`` > 0) the teeth are never at zero relative speed: contact is
    then where the nominal mesh force k d + c d' is positive on a flank, d the
    load-side deflection (:mod:`gearplay.model.realistic`).
    """
    m = x[XH_MODE]
    if not math.isnan(m):
        # measured feedback: the observer's flank (gearplay.control.observer)
        return 1 if m > 0.5 else (-1 if m < -0.5 else 0)
    N = C[K_N]
    beta = C[K_BETA]
    tol = C[K_GAPTOL]
    if C[K_KMESH] > 0.0:
        # an elastic mesh (nominal k, c): engaged where its force k d + c d' is positive on a flank
        for sg in (1, -1):
            d = sg * (x[0] / N - x[2]) - beta / N
            if d > -tol / N and C[K_KMESH] * d + C[K_CMESH] * sg * (x[1] / N - x[3]) > 0.0:
                return sg
        return 0
    delta = x[0] - N * x[2]
    if abs(x[1] - N * x[3]) > 1e-9 * (1.0 + abs(x[1])):
        return 0
    if abs(delta - beta) <= tol:
        return 1
    if abs(delta + beta) <= tol:
        return -1
    return 0


@njit
def hybrid_supervise(C, CS, t, x):
    if gap_side(C, x) != 0:
        return CM
    return BM


#: The rest and hold bands (C[H_REST], C[H_HOLD], motor side: hybrid_plans.rest_bands): a load at rest within
#: the rest band of a resting reference (REST_BAND beta / N, at most 5/8 of ``rest_tolerance``: 1.25e-3 rad on
#: the Table 2 drive) lets its friction hold it on either flank; a load that has stood still for
#: REST_DWELL / omega_b (about 0.14 s on the Table 2 drive) within the hold band (HOLD_BAND beta / N, at most 7/8
#: of ``rest_tolerance``: 1.75e-3 rad there) is in position: the law holds it where it is instead of breaking it
#: loose again for the rest (docs/hybrid-smc.md item 7). A load still arriving is not held (it has not stood still).
REST_DWELL = 0.5

#: Sensed steps (docs/hybrid-smc.md item 21): a landing whose reported distance is at the observer's floor while
#: the load needs the wanted flank by more than FLOOR_NEEDS dead bands T_h lands at FLOOR_LANDING v_land at least.
FLOOR_NEEDS = 10.0
FLOOR_LANDING = 0.5


@njit
def _in_position(C, CS, t, x, el, v3r, N):
    """True where the law holds the load where it stands: the reference at rest, the load still for
    REST_DWELL / omega_b, between the rest band and the hold band off (C[H_REST] < N |e_l| <= C[H_HOLD]; inside
    the rest band :func:`~gearplay.control.hybrid_flank._wanted_flank` holds it, on the reference), and the teeth on the flank that would push it
    back (its friction held it against that push; a load on the other flank is corrected: the crossing
    that needs is the one the next move back needs too)."""
    if v3r != 0.0 or CS[S_RT] < 0.0 or (t - CS[S_RT]) * C[H_WB] < REST_DWELL or CS[S_LAST] * el >= 0.0:
        return False
    return abs(x[3]) * N <= C[H_VMAX] and C[H_REST] < abs(el) * N <= C[H_HOLD]


@njit
def hybrid_law(C, CS, t, x, cmode, R, RT, RV, LOG):
    """Torque of the hybrid SMC; returns (u [N m], s, x1d, x3d); logs the wanted flank (LOG[LOG_FLANK])."""
    N = C[K_N]
    beta = C[K_BETA]
    # motor inertia / damping: nominal + the estimates from the backlash phases
    Jm = C[K_JM] + CS[S_TJ]
    Bm = C[K_BM] + CS[S_TB]
    Jl = C[K_JL]
    Bl = C[K_BLD]
    J = Jm + Jl / (N * N)
    B = Bm + Bl / (N * N)
    TL = CS[S_TL]  # load-side lumped disturbance (T_L + load model errors)
    x3r, v3r, a3r, x3d = _reference(C, CS, R, RT, RV, t)
    if _in_position(C, CS, t, x, x[2] - x3r, v3r, N):
        x3r = x[2]  # in position: held where it stands (no push toward the reference, none off the flank)
    lam = K = C[H_WB]
    # contact law in load coordinates (motor side = N x load side)
    el = x[2] - x3r
    dl = x[3] - v3r
    on = 0.0
    if cmode == CM:
        on = float(gap_side(C, x))
    w = C[H_MW]
    last = CS[S_LAST]
    if w > 0.0 and on != 0.0 and not (CS[S_HEAD] == 1.0 and on == -last):
        # elastic mesh in contact: track the rigid-body motion theta_l + w (q - on beta / N), not the load
        # (hybrid_design.mesh_terms); once a flank change is under way (teeth still engaged) the load
        # alone, as in free motion
        el += w * (x[0] / N - x[2] - on * beta / N)
        dl += w * (x[1] / N - x[3])
    sl = dl + lam * el
    kc = C[K_DAC] * abs(x[1]) + C[K_DC]  # eq 27 gain [rad/s^2, motor side]
    # boundary layer phi = kc / K: inside it the switching term adds at most K s
    usw = kc * sat(N * sl * K / kc)
    a3l = a3r - lam * dl - K * sl  # continuous part of the wanted load acceleration
    a3s = a3l - usw / N
    # the torque the load needs (the discontinuous robustness term left out: it
    # must not decide which flank the load sits on); a frictionless load's with its filtered T_L_hat (item 24)
    need = Jl * a3l + Bl * x[3] + (CS[S_TLD] if C[H_NF] > 0.0 else TL)
    # flank choice (hysteresis + preview)
    tp = C[H_TP]
    need, need_p, mv = _needs_ahead(C, CS, R, RT, RV, t, x, tp, need, a3r, v3r, Jl, N)
    if _friction_turns(C, CS, R, RT, RV, t, x, v3r, tp, N):
        turn = -2.0 * Jl * C[PR_CFRIC] * CS[S_LDIR]
        need += turn
        need_p += turn
    need, need_p, toward = _toward_target(C, R, x, x[2] - x3r, need, need_p, Jl, N, v3r, mv)
    sig, th = _wanted_flank(C, CS, R, RT, RV, t, tp, x, el, need, need_p, v3r, a3r, on, w, last, Jl, N)
    if toward != 0.0:
        sig = toward  # sensed steps or moves at rest, beyond the rest band: only the push toward the target (items 23, 29)
    LOG[LOG_FLANK] = sig  # the decision, which post_sample commits with C[H_NF] > 0 (item 24)
    x1d = N * x3r + sig * beta
    delta = x[0] - N * x[2]
    d = beta - sig * delta
    if d < 0.0:
        d = 0.0
    va = sig * (x[1] - N * x[3])
    # hand over to the contact law on the sample in which the teeth meet, so
    # that the torque after the (plastic) impact pushes instead of braking
    landing = on == 0.0 and va > 0.0 and d <= va * C[PR_H] and sig * need >= 0.0
    if on == sig or landing:
        # --- contact-mode law -------------------------------------------------
        fm = _motor_friction(C, CS, x, x[1])
        u = J * N * a3s + B * x[1] + fm + TL / N
        if on == sig and C[H_GAD] > 0.0:
            u -= C[H_GAD] * (x[1] - N * x[3])  # active damping of the mesh mode (0: rigid nominal model)
        # torque at which the predicted gear torque is sig * margin (u0: the
        # motor decelerates like the free load); never pull the teeth apart
        u0 = _clamp_torque(C, x[1], Jm, Bm, TL, sig, fm)
        if sig * (u - u0) < 0.0:
            u = u0
        if C[H_RAMP] > 0.0 and sig * (u - CS[S_U]) > C[H_RAMP]:
            # with a load encoder: the push into the flank rises at a limited rate, so that teeth parted by
            # less than the encoders resolve close softly (docs/hybrid-smc.md item 13) -- on the landing
            # sample too: there the estimate puts the teeth together, the true gap may still be a count open
            u = CS[S_U] + sig * C[H_RAMP]
        return _clip(u, C[H_TLIM]), N * sl, x1d, x3d
    # --- backlash-mode law: soft landing on flank sig -----------------------
    if (_sensed_steps(C) and d <= C[H_ATF] and abs(va) <= 0.5 * C[H_VMAX] and _resting(C, x, el, v3r, N)
            and abs(need) <= th and abs(need_p) <= th):
        # parked (sensed steps; docs/hybrid-smc.md item 20): the reference and the load rest, in place, the
        # load needing nothing, and the motor has crept to within the observer's margin of its flank; no torque
        # (creeping on, it sticks and slips on its own friction, and the reading's scatter turns it around)
        return 0.0, 0.0, x1d, x3d
    m1 = Jm
    m2 = Jl / (N * N)
    # post-impact load speed wanted: on the sliding surface (v3r - lambda e),
    # or the reference speed if that correction lies inside the dead band
    v3des = v3r - lam * el
    if Jl * lam * lam * abs(el) <= th:
        v3des = v3r
    vl = sig * (m1 + m2) / m1 * N * (v3des - x[3])
    if vl < C[H_VMIN]:
        vl = C[H_VMIN]
    if vl > C[H_VMAX]:
        vl = C[H_VMAX]
    if (_sensed_steps(C) and d <= REPORT_FLOOR * C[H_VMAX] * C[PR_H] * (1.0 + 1e-9) and sig * need > FLOOR_NEEDS * th
            and vl < FLOOR_LANDING * C[H_VMAX]):
        # sensed steps (docs/hybrid-smc.md item 21): the reported distance is at the observer's floor (2 v_land h)
        # with the teeth still up to a margin apart, and the load needs the flank now; not the creep speed of a
        # matched landing for a load that lags its profile (the motor would hover there while the braking is due)
        vl = FLOOR_LANDING * C[H_VMAX]
    ab = C[H_AB]
    cc = ab / C[H_KG]
    r = math.sqrt(2.0 * ab * d + cc * cc)
    vs = vl + r - cc
    sb = va - vs
    kb = C[K_DA1] * abs(x[1]) + N * (C[K_DA2] * abs(x[3]) + C[K_DB])  # eq 38 gain
    arel = -(ab / r) * va - C[H_KB] * sb - kb * sat(sb * C[H_KB] / kb)
    wdl = -(Bl * x[3] + free_load_torque(C, TL)) / Jl  # the free load's own deceleration (item 22)
    u = Jm * (sig * arel + N * wdl) + Bm * x[1] + _motor_friction(C, CS, x, x[1]) + CS[S_DM]
    return _clip(_rest_crossing(C, u, sig, va, v3r, mv), C[H_TLIM]), sb, x1d, x3d  # a frictionless load's cap (item 28)


@njit
def _left_flank(C, CS, u, on, fm):
    """True if the torque ``u`` applied over the last sample, in contact on flank ``on``, lay beyond
    the contact law's clamp by more than the contact margin again: only the backlash law gives such
    a torque, i.e. a change of flank was commanded. The clamp is evaluated at the sample's start
    speed (``CS[S_WM]``)."""
    N = C[K_N]
    Jm = C[K_JM] + CS[S_TJ]
    J = Jm + C[K_JL] / (N * N)
    mt = C[H_MARGIN] * N * J / C[K_JL]
    return on * (u - _clamp_torque(C, CS[S_WM], Jm, C[K_BM] + CS[S_TB], CS[S_TL], on, fm)) < -2.0 * mt


@njit
def _near_flank(C, x, reach):
    """True if the gap at x is within ``reach`` [rad] of a flank."""
    N = C[K_N]
    beta = C[K_BETA]
    delta = x[0] - N * x[2]
    return beta - abs(delta) <= reach


@njit
def _rls_update(C, CS, y, wd, wbar, fs, Jm, Bm, a):
    """Recursive least squares of (theta_J, theta_B, theta_F) from y = theta_J w' + theta_B w +
    theta_F f(w) (f: :func:`_friction_shape`), and the motor-side observer d_m from the residual (free
    motion, far from both flanks).

    The estimates are clamped to the motor inertias the bounds allow, to B_m + theta_B >= 0 and to
    0 <= F_c,m + theta_F <= 2 F_c,m (a model without friction identifies none: P33 = 0).
    """
    p11 = CS[S_P11]
    p12 = CS[S_P12]
    p22 = CS[S_P22]
    p13 = CS[S_P13]
    p23 = CS[S_P23]
    p33 = CS[S_P33]
    q1 = p11 * wd + p12 * wbar + p13 * fs
    q2 = p12 * wd + p22 * wbar + p23 * fs
    q3 = p13 * wd + p23 * wbar + p33 * fs
    den = C[H_RLS] + wd * q1 + wbar * q2 + fs * q3
    k1 = q1 / den
    k2 = q2 / den
    k3 = q3 / den
    err = y - CS[S_TJ] * wd - CS[S_TB] * wbar - CS[S_TF] * fs
    tj = CS[S_TJ] + k1 * err
    tb = CS[S_TB] + k2 * err
    tf = CS[S_TF] + k3 * err
    CS[S_P11] = p11 - k1 * q1
    CS[S_P12] = p12 - k1 * q2
    CS[S_P22] = p22 - k2 * q2
    CS[S_P13] = p13 - k1 * q3
    CS[S_P23] = p23 - k2 * q3
    CS[S_P33] = p33 - k3 * q3
    if Jm + tj < C[H_JLO]:
        tj = C[H_JLO] - Jm
    elif Jm + tj > C[H_JHI]:
        tj = C[H_JHI] - Jm
    if Bm + tb < 0.0:
        tb = -Bm
    fc = C[H_FCM]
    if tf < -fc:
        tf = -fc
    elif tf > fc:
        tf = fc
    CS[S_TJ] = tj
    CS[S_TB] = tb
    CS[S_TF] = tf
    res = y - tj * wd - tb * wbar - tf * fs
    CS[S_DM] += a * (res - CS[S_DM])


@njit
def _parted_correction(C, CS, w0, u0, pon, N, Jm, Jl, Bm, Bl, fm):
    """The teeth parted (flank ``pon``) although the last torque was a contact-law torque.

    At or beyond the clamp the true gear torque went negative, so T_L lies
    beyond the value T* at which that torque balances the free load. Move the
    estimate there (plus the clamp margin), else a stale estimate makes the
    contact law tear the teeth apart again on every sample and no clean
    interval ever corrects it.
    """
    Jme = Jm + CS[S_TJ]
    Bme = Bm + CS[S_TB]
    TL = CS[S_TL]
    mT = C[H_MARGIN] * (Jme + Jl / (N * N)) / Jme
    uc = _clamp_torque(C, w0, Jme, Bme, TL, pon, fm)
    if pon * (u0 - uc) >= -1e-12 * (1.0 + abs(u0)):
        tstar = w0 * (Bme * Jl - Jme * Bl) / (N * Jme) - (u0 - fm) * Jl / (N * Jme)
        tnew = tstar - pon * mT
        if pon * (tnew - TL) < 0.0:
            CS[S_TL] = tnew


@njit
def hybrid_post_sample(C, CS, t, x, u, cmode, LOG):
    """Observer / estimator update over the last sample and the flank memory.

    The interval [t - h, t] is used only if the bodies were in one mode at
    both ends (contact on the same flank, or free and far enough from both
    flanks that no impact can have happened in between): an impact inside the
    interval would look like an impulsive disturbance.

    * free motion: recursive least squares of the motor's inertia, damping and
      Coulomb friction errors (theta_J, theta_B, theta_F) from
      y = u - B_mn w - J_mn w' - F_c,m f(w) = theta_J w' + theta_B w + theta_F f(w)
      (the motor is alone: no disturbance acts on it; f = sat(w / v_land)); the
      residual feeds the motor-side observer d_m; the load-side observer
      estimates T_L + load model errors from the free load, -J_ln w_l' - B_ln w_l;
    * contact: the same load-side quantity from the rigid body, with the
      motor's part of the model removed by the estimates:
      N (u - (B_n + theta_B) w - (J_n + theta_J) w' - (F_c,m + theta_F) f(w)).
    """
    on = float(gap_side(C, x))
    if not math.isnan(x[XH_MODE]):
        # measured feedback: the observer estimates the disturbances
        CS[S_TL] = x[XH_TL]
        CS[S_DM] = x[XH_DM]
        if C[H_NF] > 0.0:
            _free_decision(C, CS, t, on, LOG[LOG_FLANK])
    elif CS[S_INIT] == 1.0:
        N = C[K_N]
        Jm = C[K_JM]
        Jl = C[K_JL]
        Bm = C[K_BM]
        Bl = C[K_BLD]
        h = C[PR_H]
        a = C[H_ALPHA]
        w0 = CS[S_WM]
        wl0 = CS[S_WL]
        u0 = CS[S_U]
        pon = CS[S_ON]
        wbar = 0.5 * (w0 + x[1])
        wd = (x[1] - w0) / h
        if on != 0.0 and on == pon:
            Je = Jm + CS[S_TJ] + Jl / (N * N)
            Be = Bm + CS[S_TB] + Bl / (N * N)
            if C[H_MW] > 0.0:
                # elastic mesh: the rigid-body balance with each body's own speed and acceleration (the
                # mesh force is internal; the motor's alone would carry the mesh mode into T_L_hat)
                wlbar = 0.5 * (wl0 + x[3])
                wld = (x[3] - wl0) / h
                meas = N * (u0 - (Bm + CS[S_TB]) * wbar - (Jm + CS[S_TJ]) * wd) - Bl * wlbar - Jl * wld
            else:
                meas = N * (u0 - Be * wbar - Je * wd)
            meas -= N * _motor_friction(C, CS, x, wbar)
            if CS[S_HEAD] == 0.0:
                # (elastic mesh: not while a commanded flank change still has the teeth engaged; the
                # full-torque kick that breaks the motor away is no measurement of the load)
                CS[S_TL] += a * (meas - CS[S_TL])
        elif on == 0.0 and pon == 0.0:
            Jme = Jm + CS[S_TJ]
            Bme = Bm + CS[S_TB]
            wlbar = 0.5 * (wl0 + x[3])
            v0 = CS[S_VR]
            v1 = x[1] - N * x[3]
            # reach of the gap over one sample (both end speeds, full torque):
            # farther from both flanks no impact can have happened
            reach = 2.0 * (max(abs(v0), abs(v1)) * h + C[H_AACC] * h * h)
            far = not _near_flank(C, x, reach) and CS[S_DPREV] > reach
            clean = far
            if not far:
                # near a flank: an impact at time tau inside the sample (speed
                # v_imp) shows as (tau - h/2) v_imp in the trapezoid rule of the
                # gap and as -v_imp in the relative-speed balance
                d1 = x[0] - N * x[2]
                trap = abs(d1 - CS[S_GAP] - 0.5 * (v0 + v1) * h)
                tol_p = 1e-12 + 1e-15 * (abs(x[0]) + N * abs(x[2]))
                arel = (u0 - Bme * wbar) / Jme + N * Bl * wlbar / Jl
                tol_v = h * (2.0 * N * C[H_TLMAX] / Jl + 0.1 * abs(arel)) + 1e-12
                clean = trap <= tol_p and abs(v1 - v0 - arel * h) <= tol_v
            if clean:
                meas = -Jl * (x[3] - wl0) / h - Bl * wlbar
                CS[S_TL] += a * (meas - CS[S_TL])
            if far:
                fs = _friction_shape(C, x, wbar)
                _rls_update(C, CS, u0 - Bm * wbar - Jm * wd - C[H_FCM] * fs, wd, wbar, fs, Jm, Bm, a)
        elif on == 0.0 and pon != 0.0:
            CS[S_DM] = 0.0
            _parted_correction(C, CS, w0, u0, pon, N, Jm, Jl, Bm, Bl, _motor_friction(C, CS, x, w0))
    # reference flank: the contact flank, or in free motion the flank the motor
    # is heading for (once its relative speed exceeds half the landing speed)
    vr = x[1] - C[K_N] * x[3]
    if on != 0.0:
        CS[S_LAST] = on
        CS[S_HEAD] = 0.0
        if C[H_MW] > 0.0:
            if _left_flank(C, CS, u, on, _motor_friction(C, CS, x, CS[S_WM])):
                CS[S_LAST] = -on  # elastic mesh, still engaged: a flank change was commanded, the crossing is under way
                CS[S_HEAD] = 1.0
    elif abs(vr) > 0.5 * C[H_VMAX] and not (_sensed_steps(C) and vr * CS[S_LAST] < 0.0
                                            and C[K_BETA] - CS[S_LAST] * (x[0] - C[K_N] * x[2]) <= C[H_ATF]):
        # (sensed steps: a motor still within C[H_ATF] of the flank it landed on is at that flank: its
        # creep and stick-slip there are no heading for the other one; docs/hybrid-smc.md item 20. Without
        # them (C[H_ATF] = 0) nothing changes, also where the estimated gap reaches the flank or beyond it)
        CS[S_LAST] = 1.0 if vr > 0.0 else -1.0
        CS[S_HEAD] = 1.0
    if CS[S_SUT] != -2.0:
        start_catch_up(C, CS, t, x, on, S_ON, S_SUT, S_SUE, S_SUED, S_SUUP)
    if abs(x[3]) * C[K_N] > C[H_VMAX]:
        CS[S_RT] = -1.0
        CS[S_LDIR] = 1.0 if x[3] > 0.0 else -1.0
    elif CS[S_RT] < 0.0:
        CS[S_RT] = t
    CS[S_WM] = x[1]
    CS[S_WL] = x[3]
    CS[S_U] = u
    CS[S_ON] = on
    CS[S_VR] = vr
    CS[S_GAP] = x[0] - C[K_N] * x[2]
    CS[S_DPREV] = C[K_BETA] - abs(CS[S_GAP])
    CS[S_INIT] = 1.0


# ----------------------------------------------------------------------------
# the spec's parts (gearplay.control.registry): the common kernel signature
# ----------------------------------------------------------------------------
pack = pack_hybrid


def describe(sc) -> list:
    """The design's numbers in one line (``gearplay compare``)."""
    d = design_hybrid(sc)
    return [
        f"omega_b = lambda = K = {d.bandwidth:.4g} 1/s (1 / planned crossing time {d.crossing_time:.4g} s); "
        f"landing: a_b = {d.a_b:.4g} rad/s^2, K_b = {d.gap_bandwidth:.4g} 1/s, K_g = {d.curve_slope:.4g} 1/s, "
        f"v_land <= {d.landing_speed:.3g} rad/s (creep {d.creep_speed:.3g}); observer L = {d.observer_bandwidth:.4g} 1/s; "
        f"flank hysteresis T_h = {d.flank_hysteresis:.3g} N m, small need T_s = {d.small_need:.3g} N m, preview {d.preview:.4g} s; "
        f"step profile a_ref = {d.a_ref:.4g} rad/s^2" + ("" if d.step_profile else " (off)")
        + (f"; frictionless load: T_L_hat filter {d.free_decision[0]:.3g} s, held {d.free_decision[1]:.3g} s "
           "from a landing" if d.free_decision[0] > 0 else "")
    ]


supervise = hybrid_supervise
post_sample = hybrid_post_sample


@njit
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    """:func:`hybrid_law`; logs the active sliding variable and the motor reference."""
    u, s, x1d, _ = hybrid_law(C, CS, t, y, cmode, R, RT, RV, LOG)
    LOG[LOG_S] = s
    LOG[LOG_X1D] = x1d
    return u
