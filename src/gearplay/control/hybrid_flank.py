"""How hybrid-smc chooses the flank the load should sit on (the kernels of :func:`gearplay.control.hybrid_smc.hybrid_law`).

* :func:`_wanted_flank`: the need, its preview, the hysteresis, a crossing under way, a profile's braking phases
  (docs/hybrid-smc.md, module docstring of :mod:`gearplay.control.hybrid_smc`, item 3);
* :func:`_needs_ahead`, :func:`_preview_need`: the need t_p ahead and a move from rest ahead; with exact state the
  preview is evaluated only where the decision reads it;
* :func:`_toward_target`: a resting load pushed only toward its target (items 23, 29);
* :func:`_sensed_steps`, :func:`_resting`: where the rest rules act.

The slots: :mod:`gearplay.control.hybrid_slots`.
"""

from __future__ import annotations

import math

from gearplay._jit import njit
from gearplay.control.hybrid_ahead import _move_ahead, _reference
from gearplay.control.hybrid_slots import H_ATF, H_REST, H_TH, H_TLMAX, H_TS, H_VMAX, S_HEAD, S_SIGP
from gearplay.control.profile import _profiled
from gearplay.layout import K_BLD, K_DA2, PR_AREF, PR_CFRIC, R_KIND, XH_MODE
from gearplay.model.reference import P2P


@njit
def _needs_ahead(C, CS, R, RT, RV, t, x, tp, need, a3r, v3r, Jl, N):
    """(need, need_p, mv): the need, the need t_p ahead and a move from rest ahead (:func:`_move_ahead`, item 18:
    then both needs are its driving need J_l (a_ref + F_c,l / J_l) on its flank mv). Without a preview (t_p = 0)
    need_p = need; with exact state need_p is NaN, left to :func:`_wanted_flank` (no rest rule reads it there, and
    the decision reads it only near a change of flank: :func:`_preview_need`)."""
    if tp > 0.0 and math.isnan(x[XH_MODE]):
        return need, math.nan, 0.0
    if tp > 0.0:
        need_p, vp = _ahead(C, CS, R, RT, RV, t, tp, need, a3r, v3r, Jl)
        mv = _move_ahead(C, CS, R, RT, RV, t, x, v3r, vp, tp, N)
        if mv != 0.0:  # a move from rest ahead: its driving flank (item 18)
            need = need_p = mv * Jl * (C[PR_AREF] + C[PR_CFRIC])
        return need, need_p, mv
    return need, need, 0.0


@njit
def _preview_need(C, CS, R, RT, RV, t, tp, need_p, need, a3r, v3r, Jl):
    """The need t_p ahead [N m]: ``need_p`` as the law computed it, or, where that is NaN (exact state: the law
    leaves the preview to the decision), :func:`_ahead`'s, as the law computes it. Pure: the reference is read,
    never written."""
    if not math.isnan(need_p):
        return need_p
    return _ahead(C, CS, R, RT, RV, t, tp, need, a3r, v3r, Jl)[0]


@njit
def _ahead(C, CS, R, RT, RV, t, tp, need, a3r, v3r, Jl):
    """(need_p, v_r(t + t_p)): the need t_p ahead, need + J_l (a_r(t + t_p) - a3r) + B_l (v_r(t + t_p) - v3r) [N m],
    and the reference speed there [rad/s]."""
    _, vp, ap, _ = _reference(C, CS, R, RT, RV, t + tp)
    return need + Jl * (ap - a3r) + C[K_BLD] * (vp - v3r), vp


@njit
def _sensed_steps(C):
    """True with measured feedback and a step reference (C[H_ATF] > 0: hybrid_design.at_flank), where items 20, 21
    and 23 of docs/hybrid-smc.md act; everywhere else they change nothing."""
    return C[H_ATF] > 0.0


@njit
def _resting(C, x, el, v3r, N):
    """The reference at rest (a step's or a move's end) and the load too, stopped in the rest band of it."""
    return v3r == 0.0 and abs(x[3]) * N <= C[H_VMAX] and abs(el) * N <= C[H_REST]


@njit
def _toward_target(C, R, x, el, need, need_p, Jl, N, v3r, mv):
    """(need, need_p, s) at a resting step reference: a part that points away from the target set to 0, and the
    flank s the load must be pushed from (0: no such flank, the law's own choice stands). Only with measured feedback
    and steps (:func:`_sensed_steps`) or point-to-point moves shaped like steps (item 29: ``_profiled``; ``R`` the
    reference record, ``x`` the estimate),
    the reference at rest (v3r = 0) and no move ahead (``mv`` = 0, item 18).

    docs/hybrid-smc.md item 23. Where the load's nominal Coulomb friction F_c,l = J_l a_f exceeds the bounds'
    |T_L| bound, friction holds a resting load anywhere: beyond the rest band (N |e_l| > C[H_REST]) the one
    correction is a push toward the target, on flank s = -sign(e_l), and a need of the other sign is the
    disturbance estimate's transient (a stuck load breaking loose: static -> Coulomb, the mesh unloading), as is
    a heading for the other flank (the creep of a motor at its flank). The caller takes s as the wanted flank;
    the need's other part is set to 0 (no floor landing, no parking on it). s = 0 where the load arrives faster
    than its friction stops it short of the target (s omega_l > 0 and J_l omega_l^2 >= 2 F_c,l |e_l|: braking
    may be due).
    """
    fc = Jl * C[PR_CFRIC]
    moves = int(R[R_KIND]) == P2P and _profiled(C, R) and not math.isnan(x[XH_MODE])  # a sensed, profiled move (item 29)
    if not (moves or _sensed_steps(C)) or v3r != 0.0 or mv != 0.0 or fc <= C[H_TLMAX] or abs(el) * N <= C[H_REST]:
        return need, need_p, 0.0
    s = -1.0 if el > 0.0 else 1.0
    wl = x[3]
    if s * wl > 0.0 and Jl * wl * wl >= 2.0 * fc * abs(el):
        return need, need_p, 0.0
    if s * need < 0.0:
        need = 0.0
    if s * need_p < 0.0:
        need_p = 0.0
    return need, need_p, s


@njit
def _wanted_flank(C, CS, R, RT, RV, t, tp, x, el, need, need_p, v3r, a3r, on, w, last, Jl, N):
    """(sig, T_h): the flank (+-1) the load should sit on -- need, preview, hysteresis, the crossing
    under way, a step profile's braking phases (module docstring, item 3) -- and the dead band used."""
    th = C[H_TH]
    prev = CS[S_SIGP]  # a frictionless load: the flank wanted at the last sample (item 24); 0 everywhere else
    if _resting(C, x, el, v3r, N):
        # the reference at rest (a step's or a move's end) and the load too, stopped near it: its Coulomb
        # friction holds it on either flank, so a need within that band is no reason to change flanks
        th += Jl * C[PR_CFRIC]
    # "small need": the coasting tolerance, widened by what the bounds say the
    # need of a coasting load may be off by (|Delta a_2| J_l |omega_l|)
    ts = C[H_TS] + 2.0 * Jl * C[K_DA2] * abs(x[3])
    if ts < th:
        ts = th  # at rest a need decides the flank only beyond the widened dead band
    # wanted flank: a large need now decides; a small one lets the preview
    # decide (cross while the load needs almost nothing); inside the dead band
    # |need|, |need_p| <= T_h the reference flank is kept (hysteresis).
    # While the motor is on its way to a flank (heading known), that flank is
    # kept unless the need now is large and opposite, or now and ahead agree
    # that the other flank is wanted: a crossing is not reversed half-way.
    # (an elastic mesh stays engaged for a few samples after a flank change was commanded: the teeth
    # are still on flank -last, the crossing is under way)
    # (need_p NaN: exact state, the preview need is evaluated only where it is read, :func:`_preview_need`)
    if CS[S_HEAD] == 1.0 and (on == 0.0 or (w > 0.0 and on == -last)):
        q = last * need
        if q <= -ts:
            sig = -last
        else:
            if q < -th or (prev == -last and not q > th):
                need_p = _preview_need(C, CS, R, RT, RV, t, tp, need_p, need, a3r, v3r, Jl)
            if q < -th and last * need_p < -th:
                sig = -last
            elif prev == -last and not (q > th or last * need_p > th):
                sig = -last  # a reversal wanted at the last sample stands until the need is back beyond the band
            else:
                sig = last
    elif abs(need) >= ts:
        sig = 1.0 if need > 0.0 else -1.0
    else:
        need_p = _preview_need(C, CS, R, RT, RV, t, tp, need_p, need, a3r, v3r, Jl)
        if abs(need_p) > th:
            sig = 1.0 if need_p > 0.0 else -1.0
        elif abs(need) > th:
            sig = 1.0 if need > 0.0 else -1.0
        elif prev != 0.0:
            sig = prev  # inside the dead band: the flank wanted at the last sample (a Schmitt trigger, item 24)
        elif last != 0.0:
            sig = last
        else:
            sig = 1.0 if need_p >= 0.0 else -1.0
    if _profiled(C, R) and v3r * a3r < 0.0:
        # a step profile's coast or deceleration: it planned the crossing to the braking flank here; a
        # load that lags is caught up after the move, not by crossing back (two more crossings)
        sig = 1.0 if a3r > 0.0 else -1.0
    return sig, th
