"""The claims of the paper's section 5, each with its criterion text and its evaluator.

A :class:`Claim` carries the statement (``text``, where it comes from:
``source``), the numeric ``criterion`` the report quotes, and the function
that measures it on a run (``evaluate``: :class:`Evidence` -> :class:`Finding`).
:data:`CLAIMS` is the registry, in the report's order; :func:`evaluate_claims`
runs the claims of one test on one run. The ``claim_*`` functions are the
measurements behind the evaluators, pure functions of a Result and its
metrics (``gearplay.results.measures.metrics``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from gearplay.apps.paper.criteria import (
    APPROACH_FRACTION,
    CHATTER_RATIO,
    LAYER,
    LAYER_MIN,
    MODE_MISMATCH,
    MOTOR_SKIP,
    NOT_MEASURABLE,
    NOT_REPRODUCED,
    REFOLLOW_LIMIT,
    REPRODUCED,
    S_FRACTION,
    S_TOL,
    SOFT_SPEED,
    STEP_BAND,
    T1_APPROACH,
    T1_RECONTACT,
    T2_FIRST_GAP,
    T2_GAP,
    TORQUE_LIMIT,
    TRACK_FRACTION,
    TRANSIENT,
    VALUE_TOL,
    WINDOW,
    Finding,
)
from gearplay.apps.paper.measure import first_closure, flank_changes, motion_reversals, reversals_without_change, sliding_check
from gearplay.textio import fmt_num

__all__ = ["Claim", "Evidence", "CLAIMS", "CLAIM_BY_ID", "SMC_ONLY", "evaluate_claims", "fmt_list"]


def fmt_list(xs, nd=3, n=6) -> str:
    """Up to ``n`` numbers with ``nd`` significant digits, then how many there are in all ("none" if empty)."""
    xs = list(xs)
    if not xs:
        return "none"
    s = ", ".join(fmt_num(x, nd) for x in xs[:n])
    return s + (f", … ({len(xs)} in all)" if len(xs) > n else "")


def claim_load_tracks_sine(result, m) -> Finding:
    """T1-1: max |theta_l - x3d| for t >= 5 s <= TRACK_FRACTION x amplitude [rad]."""
    A = abs(result.scenario.reference.amplitude)
    lim = TRACK_FRACTION * A
    v = m["load_tracking"]["max_abs_after_5s"]
    if v is None:
        return Finding(NOT_MEASURABLE, "run shorter than 5 s")
    rms = m["load_tracking"]["rms_after_5s"]
    return Finding(REPRODUCED if v <= lim else NOT_REPRODUCED,
                   f"max |θ_l − x3d| (t ≥ 5 s) = {fmt_num(v, 3)} rad (limit {fmt_num(lim, 3)}), RMS {fmt_num(rms, 3)} rad", v)


def claim_motor_tracks_sine(result, revs) -> Finding:
    """T1-3: max |theta_m - x1d| for t >= 5 s <= TRACK_FRACTION x N x amplitude, MOTOR_SKIP s after each reversal left out."""
    sc = result.scenario
    lim = TRACK_FRACTION * sc.plant.gear_ratio * abs(sc.reference.amplitude)
    t = result.t
    w = t >= TRANSIENT
    for r in revs:
        w &= ~((t >= r) & (t <= r + MOTOR_SKIP))
    if not w.any():
        return Finding(NOT_MEASURABLE, "no samples after 5 s outside the reversals")
    v = float(np.max(np.abs(result.theta_m[w] - result.x1d[w])))
    return Finding(REPRODUCED if v <= lim else NOT_REPRODUCED,
                   f"max |θ_m − x1d| (t ≥ 5 s, {MOTOR_SKIP:g} s after reversals left out) = {fmt_num(v, 3)} rad (limit {fmt_num(lim, 3)})", v)


def _flank_name(side: int) -> str:
    return "+β" if side > 0 else ("−β" if side < 0 else "nearer")


def claim_start_in_backlash(result) -> Finding:
    """T1-2: the plant starts in BM, beta from the flank it closes first, and reaches contact.

    The start is described by delta(0) and its distance to both flanks
    (:func:`~gearplay.apps.paper.measure.first_closure`).
    """
    fc = first_closure(result)
    beta = result.scenario.plant.backlash
    ok_start = fc["starts_in_backlash"] and abs(fc["gap"] - beta) <= 1e-9 * max(1.0, beta)
    start = (f"starts in {'BM' if fc['starts_in_backlash'] else 'CM'}, δ(0) = {fmt_num(fc['delta0'], 3)} rad: "
             f"{fmt_num(fc['to_plus'], 3)} rad to the +β flank, {fmt_num(fc['to_minus'], 3)} rad to the −β flank; ")
    if fc["first_contact"] is not None:
        txt = start + f"first contact at t = {fc['first_contact']:.4g} s on the {_flank_name(fc['side'])} flank"
    else:
        txt = start + "no contact in the run"
    if fc["arrival"] is not None and (fc["first_contact"] is None or fc["first_contact"] - fc["arrival"] > 1e-6):
        txt += f" (first arrival at t = {fc['arrival']:.4g} s, {fmt_num(fc['arrival_speed'], 3)} rad/s, not held)"
    return Finding(REPRODUCED if ok_start and fc["first_contact"] is not None else NOT_REPRODUCED, txt,
                   fc["first_contact"], fc)


def claim_peak_torque(m) -> Finding:
    """T1-8: max |T_m| <= TORQUE_LIMIT [N m]."""
    pk = m["motor_torque"]["peak_abs"]
    return Finding(REPRODUCED if pk <= TORQUE_LIMIT else NOT_REPRODUCED, f"max |T_m| = {fmt_num(pk, 3)} N m (limit {TORQUE_LIMIT:g})", pk)


def _plant_changes(result, revs) -> dict:
    """:func:`~gearplay.apps.paper.measure.flank_changes` plus ``revs``, ``short`` (fewer flank changes than
    reversals of x3d) and ``stuck`` (left a flank more than WINDOW before the end and no contact since)."""
    pc = flank_changes(result)
    op = pc["open"]
    pc["revs"] = list(revs)
    pc["short"] = len(pc["changes"]) < len(revs)
    pc["stuck"] = op is not None and float(result.t[-1]) - op["departure"] > WINDOW
    return pc


def _shortfall(result, pc) -> str:
    """Why the flank changes fall short: fewer than the reversals (and which reversals), or stuck in BM."""
    parts = []
    if pc["short"]:
        n = len(pc["changes"])
        txt = (f"{n} flank change(s)" if n else "no flank change") + f" for {len(pc['revs'])} reversal(s) of x3d"
        miss = reversals_without_change(result, pc["revs"], pc["changes"])
        fc = first_closure(result)
        if fc["first_contact"] is None:
            txt += " (no contact in the run" + (", impacts only)" if fc["arrival"] is not None else ")")
        elif miss:
            txt += (f"; none within {WINDOW:g} s of t = " + ", ".join(f"{t_r:g} s{note}" for t_r, note in miss[:3])
                    + (", …" if len(miss) > 3 else ""))
        parts.append(txt)
    if pc["stuck"]:
        o = pc["open"]
        parts.append(f"left the {_flank_name(o['old_side'])} flank at t = {o['departure']:.3f} s, no contact since")
    return "; ".join(parts)


def _nothing(pc) -> bool:
    """No reversal, no flank change and no unfinished one: nothing to measure."""
    return not pc["changes"] and not pc["revs"] and not pc["stuck"]


def claim_traverses(result, revs) -> Finding:
    """T1-5: the plant goes CM -> 2 beta in BM -> held CM on the other flank.

    Measured on the plant's flank changes (:func:`~gearplay.apps.paper.measure.flank_changes`):
    every one ends in a held contact on the other flank within WINDOW of
    leaving the old one, none is left unfinished, and there are at least as
    many as reversals of x3d (each reversal needs the gear torque, hence
    the flank, to change).
    """
    pc = _plant_changes(result, revs)
    ch = pc["changes"]
    if _nothing(pc):
        return Finding(NOT_MEASURABLE, "no reversal and no flank change in the run")
    slow = [c for c in ch if c["duration"] > WINDOW]
    n_ok = len(ch) - len(slow)
    txt = (f"{n_ok}/{len(ch)} flank changes CM → 2β in BM → CM within {WINDOW:g} s ({len(revs)} reversal(s) of x3d)" if ch
           else "no traversal")
    if pc["lift_offs"]:
        txt += f"; {pc['lift_offs']} lift-off(s) back onto the same flank"
    bad = [f"t = {c['departure']:.3f} → {c['arrival']:.3f} s ({c['duration']:.3g} s in BM)" for c in slow]
    sf = _shortfall(result, pc)
    txt += ("; " + "; ".join(bad[:3]) if bad else "") + ("; " + sf if sf else "")
    ok = not slow and not pc["short"] and not pc["stuck"]
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, float(n_ok), {"flank_changes": ch})


def claim_gap_duration(result, revs, target: float) -> Finding:
    """T1-6 / T2-4: every backlash interval of a flank change (departure -> contact on the other flank)
    within +/-VALUE_TOL of the paper's ``target`` [s]; at least as many flank changes as reversals."""
    pc = _plant_changes(result, revs)
    if _nothing(pc):
        return Finding(NOT_MEASURABLE, "no reversal and no flank change in the run")
    d = [c["duration"] for c in pc["changes"]]
    lo, hi = target * (1 - VALUE_TOL), target * (1 + VALUE_TOL)
    ok = bool(d) and all(lo <= x <= hi for x in d) and not pc["short"] and not pc["stuck"]
    txt = (f"BM durations {fmt_list(d, 4)} s" if d else "no backlash interval to measure") + f" (paper {target:g} s, accepted {lo:.3g}–{hi:.3g})"
    sf = _shortfall(result, pc)
    txt += "; " + sf if sf else ""
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, max(d) if d else None, {"flank_changes": pc["changes"]})


def _impacts_after_first_closure(result) -> list[float]:
    """|v_rel| [rad/s] of every impact after the instant of the first arrival, in time order."""
    fc = first_closure(result)
    t0 = fc["arrival"]
    if t0 is None:
        return []
    return [abs(e["relative_velocity"]) for e in result.events if e["type"] == "impact" and e["time"] > t0 + 1e-9]


def claim_soft_landing(result, revs, include_first: bool = False) -> Finding:
    """T1-7 / T2-5: every impact after the first closure (with ``include_first`` the first closure too) at
    relative speed <= SOFT_SPEED [rad/s]; at least as many flank changes as reversals."""
    pc = _plant_changes(result, revs)
    ch = pc["changes"]
    speeds = _impacts_after_first_closure(result)
    appr = [c["approach_time"] for c in ch if c["approach_time"] is not None]
    missing = 0
    if include_first:
        fc = first_closure(result)
        if fc["arrival"] is not None:
            speeds.insert(0, fc["arrival_speed"])
        elif fc["starts_in_backlash"]:
            missing += 1
    if not speeds and not missing and not pc["short"] and not pc["stuck"]:
        return Finding(NOT_MEASURABLE, "no re-contact to look at in the run")
    ok = not missing and not pc["short"] and not pc["stuck"] and all(v <= SOFT_SPEED for v in speeds)
    txt = f"impact speeds {fmt_list(speeds)} rad/s (limit {SOFT_SPEED:g})" if speeds else "no re-contact"
    if appr:
        txt += f"; final approach {fmt_list(appr, 2)} s (paper {T1_APPROACH:g} s)"
    if missing:
        txt += "; the first gap never closed"
    sf = _shortfall(result, pc)
    txt += "; " + sf if sf else ""
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, max(speeds) if speeds else None)


def claim_refollow(result, revs) -> Finding:
    """T1-4: after each flank change the load re-follows x3d in less than REFOLLOW_LIMIT.

    Re-follow time of a flank change: from the departure until the plant is
    in contact on the new flank and |theta_l - x3d| <= TRACK_FRACTION x
    amplitude holds to the end of its window (WINDOW after the departure,
    or the next departure). When the error never leaves the band the time
    is the re-contact time; ``detail`` counts those flank changes
    (``never_lost_tracking``) so that the report can say when the claim is
    met because the load never lost tracking.
    """
    pc = _plant_changes(result, revs)
    ch = pc["changes"]
    if _nothing(pc):
        return Finding(NOT_MEASURABLE, "no reversal and no flank change in the run")
    band = TRACK_FRACTION * abs(result.scenario.reference.amplitude)
    t, err = result.t, np.abs(result.theta_l - result.x3d)
    t_end = float(t[-1])
    deps = [c["departure"] for c in ch] + ([pc["open"]["departure"]] if pc["open"] is not None else [])
    times, never = [], 0
    for i, c in enumerate(ch):
        t_stop = min(c["departure"] + WINDOW, deps[i + 1] if i + 1 < len(deps) else t_end, t_end)
        w = (t >= c["departure"]) & (t <= t_stop)
        tw, ew = t[w], err[w]
        if c["arrival"] > t_stop or ew.size == 0 or ew[-1] > band:
            times.append(None)
            continue
        out = np.flatnonzero(ew > band)
        never += out.size == 0
        t_in = float(tw[out[-1] + 1]) if out.size else c["departure"]
        times.append(max(c["arrival"], t_in) - c["departure"])
    ok = bool(times) and all(v is not None and v < REFOLLOW_LIMIT for v in times) and not pc["short"] and not pc["stuck"]
    txt = (f"re-follow times {fmt_list(times, 3)} s after leaving the flank" if times else "nothing to re-follow") + \
        f" (limit {REFOLLOW_LIMIT:g} s; band {band:.3g} rad)"
    if never:
        txt += f"; |θ_l − x3d| stayed within the band through {never} of {len(ch)} flank change(s)"
    sf = _shortfall(result, pc)
    txt += "; " + sf if sf else ""
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, max((v for v in times if v is not None), default=None),
                   {"never_lost_tracking": never, "flank_changes": len(ch)})


def claim_sliding_zero(result) -> Finding:
    """T1-9 / T2-6: |s_cm| <= S_TOL for >= S_FRACTION of the CM-law time after 5 s, |s_bm| <= S_TOL at the end of every BM-law episode."""
    c = sliding_check(result)
    fr, ends = c["cm_fraction"], c["bm_end"]
    ok_cm = fr is not None and fr >= S_FRACTION
    ok_bm = all(v <= S_TOL for v in ends)
    txt = ("CM law not active after 5 s" if fr is None else f"|s_cm| ≤ {S_TOL:g} for {100 * fr:.1f} % of the CM-law time after 5 s (median |s_cm| {fmt_num(c['cm_median'], 3)})")
    txt += f"; |s_bm| at the end of the {len(ends)} BM-law episode(s): {fmt_list(ends)} rad/s"
    return Finding(REPRODUCED if ok_cm and ok_bm else NOT_REPRODUCED, txt, fr, c)


def claim_modes(result, m, revs) -> Finding:
    """T1-10 / T2-7: controller law = plant mode for all but MODE_MISMATCH of the run, and 1 + reversals BM intervals."""
    pm, cm = result.plant_mode, result.controller_mode
    mis = float(np.mean((cm == 1) != (pm == 0)))
    n_bm = len(m["backlash_intervals"])
    n_exp = 1 + len(revs) if int(pm[0]) == 0 else len(revs)
    ok = mis <= MODE_MISMATCH and n_bm == n_exp
    txt = f"controller law ≠ plant mode for {100 * mis:.2f} % of the run; {n_bm} BM interval(s) (expected {n_exp})"
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, mis, {"n_bm": n_bm, "n_expected": n_exp})


def claim_chattering(m_atan, m_sign, res_atan) -> Finding:
    """T1-11 / T2-8: torque total variation with atan <= CHATTER_RATIO x with sign(.), both at 10 kHz (not measurable outside the layer)."""
    gamma = res_atan.scenario.controller.gamma
    tv_a, tv_s = m_atan["motor_torque"]["total_variation"], m_sign["motor_torque"]["total_variation"]
    inside = float(np.mean(np.abs(gamma * res_atan.sliding) < LAYER))
    txt = f"torque total variation atan {fmt_num(tv_a, 3)} vs sign {fmt_num(tv_s, 3)} N m (10 kHz); |γs| < {LAYER:g} for {100 * inside:.2f} % of the samples"
    if inside < LAYER_MIN:
        return Finding(NOT_MEASURABLE, txt, None, {"min_abs_s": float(np.min(np.abs(res_atan.sliding))), "inside": inside})
    ratio = tv_a / tv_s if tv_s > 0 else math.inf
    return Finding(REPRODUCED if ratio <= CHATTER_RATIO else NOT_REPRODUCED, txt + f"; ratio {ratio:.3g}", ratio, {"inside": inside})


def claim_steps_settle(m) -> Finding:
    """T2-1: every level settles into its STEP_BAND band before the next step."""
    st = m.get("steps") or []
    if not st:
        return Finding(NOT_MEASURABLE, "no level in the run")
    settled = [s["settling_time_2pct"] is not None for s in st]
    sse = max(s["steady_state_error"] for s in st)
    txt = (f"{sum(settled)}/{len(st)} levels settle into the {100 * STEP_BAND:g} % band; settling times "
           f"{fmt_list([s['settling_time_2pct'] for s in st])} s; worst final error {fmt_num(sse, 3)} rad")
    return Finding(REPRODUCED if all(settled) else NOT_REPRODUCED, txt, sse)


def claim_motor_steps(result, m) -> Finding:
    """T2-2: |theta_m - x1d| at the end of each level <= STEP_BAND x N |step| [rad]."""
    st = m.get("steps") or []
    if not st:
        return Finding(NOT_MEASURABLE, "no level in the run")
    N = result.scenario.plant.gear_ratio
    t = result.t
    errs, lims = [], []
    for s in st:
        k = max(int(np.searchsorted(t, s["end"] + 1e-12, side="right")) - 1, 0)
        errs.append(float(abs(result.theta_m[k] - result.x1d[k])))
        lims.append(STEP_BAND * N * abs(s["step_size"]))
    ok = all(e <= lim for e, lim in zip(errs, lims))
    return Finding(REPRODUCED if ok else NOT_REPRODUCED,
                   f"|θ_m − x1d| at the end of each level {fmt_list(errs)} rad (limits {fmt_list(lims)})", max(errs))


def claim_first_gap(result, limit: float) -> Finding:
    """T2-3: the first backlash interval (t = 0 -> first contact) < ``limit`` [s]."""
    fc = first_closure(result)
    if not fc["starts_in_backlash"]:
        return Finding(NOT_MEASURABLE, "the run starts in contact")
    d = fc["duration"]
    txt = (f"first BM interval {d:.4g} s" if d is not None else "the first gap never closes") + f" (paper < {limit:g} s)"
    if fc["arrival"] is not None and (fc["first_contact"] is None or fc["first_contact"] - fc["arrival"] > 1e-6):
        txt += f"; first arrival at t = {fc['arrival']:.4g} s not held"
    return Finding(REPRODUCED if d is not None and d < limit else NOT_REPRODUCED, txt, d, fc)


def claim_robust(corners, nominal_ok: bool) -> Finding:
    """T1-12 / T2-9: the test's tracking criterion at every corner (and at the nominal plant)."""
    if not corners:
        return Finding(NOT_MEASURABLE, "corners not run")
    n_ok = sum(c["track_ok"] for c in corners)
    worst = max(corners, key=lambda c: c["track_value"] if c["track_value"] is not None else math.inf)
    txt = f"tracking criterion met at {n_ok}/{len(corners)} corners; worst {worst['label']}: {worst['track_text']}"
    return Finding(REPRODUCED if n_ok == len(corners) and nominal_ok else NOT_REPRODUCED, txt, float(n_ok))


# ----------------------------------------------------------------------------
# claim catalogue: (id, test, source, claim, criterion)


# ----------------------------------------------------------------------------
# the registry
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Evidence:
    """Everything a claim may be measured on, for one run of one test.

    Attributes
    ----------
    result, metrics
        The run (:class:`~gearplay.results.result.Result`) and its
        ``gearplay.results.measures.metrics``.
    reversals : list of float
        :func:`~gearplay.apps.paper.measure.motion_reversals` of the run [s].
    sampled, sign : (Result, metrics) or None
        The 10 kHz runs with atan and with sign(.) smoothing (None: not run).
    corners : list of dict or None
        The corner summaries (``runs.run_corners``; None: not run).
    nominal_ok : bool
        Whether the nominal plant meets the test's tracking criterion.
    smc : bool
        False for a controller other than the paper's SMC.
    """

    result: object
    metrics: dict
    reversals: list
    sampled: tuple | None = None
    sign: tuple | None = None
    corners: list | None = None
    nominal_ok: bool = True
    smc: bool = True


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper, its criterion, and the function that measures it.

    Attributes
    ----------
    id, test, source, text, criterion : str
        ``T1-4``; ``test1``; where in the paper (``Fig. 4``); the statement;
        the numeric criterion used here (quoted in the report).
    evaluate : callable
        :class:`Evidence` -> :class:`~gearplay.apps.paper.criteria.Finding`.
    smc_only : bool
        A claim about the paper's SMC internals (sliding variables, laws,
        smoothing, corners): not evaluated for other controllers.
    """

    id: str
    test: str
    source: str
    text: str
    criterion: str
    evaluate: Callable[[Evidence], Finding] = field(repr=False, compare=False)
    smc_only: bool = False


def _chattering(ev: Evidence) -> Finding:
    if ev.sampled is None or ev.sign is None:
        return Finding(NOT_MEASURABLE, "atan/sign runs skipped (--quick)")
    return claim_chattering(ev.sampled[1], ev.sign[1], ev.sampled[0])


def _robust(ev: Evidence) -> Finding:
    if ev.corners is None:
        return Finding(NOT_MEASURABLE, "corners skipped (--quick)")
    return claim_robust(ev.corners, ev.nominal_ok)


A_TXT = f"{100 * TRACK_FRACTION:g} % of the amplitude"
CLAIMS = (
    Claim("T1-1", "test1", "Fig. 2", "accurate tracking of the load angle θ_l to x3d",
          f"max |θ_l − x3d| for t ≥ 5 s ≤ {A_TXT} (0.1 rad)",
          lambda ev: claim_load_tracks_sine(ev.result, ev.metrics)),
    Claim("T1-2", "test1", "Figs. 2–3", "the system starts in BM with gap β = 0.1 rad; the control brings it to CM",
          "plant in BM at t = 0 with β to the flank it closes first (from rest δ(0) = 0: β to either flank), and a contact event in the run",
          lambda ev: claim_start_in_backlash(ev.result)),
    Claim("T1-3", "test1", "Fig. 3", "the motor angle θ_m follows x1d",
          f"max |θ_m − x1d| for t ≥ 5 s ≤ {A_TXT} × N (0.4 rad), leaving out {MOTOR_SKIP:g} s after each reversal",
          lambda ev: claim_motor_tracks_sine(ev.result, ev.reversals)),
    Claim("T1-4", "test1", "Fig. 4", "after each reversal the load re-follows x3d in less than 0.6 s",
          f"at every flank change of the plant: time from leaving one flank until it is in contact on the other and |θ_l − x3d| ≤ {A_TXT} holds to {WINDOW:g} s after leaving (or the next departure) < {REFOLLOW_LIMIT:g} s; at least one flank change per reversal of x3d",
          lambda ev: claim_refollow(ev.result, ev.reversals)),
    Claim("T1-5", "test1", "Figs. 4, 7", "at each reversal the system traverses 2β (0.2 rad) in BM to return to CM",
          f"every flank change of the plant (leaving one flank → held contact on the other) completes within {WINDOW:g} s, none is left unfinished, and there is at least one per reversal of x3d",
          lambda ev: claim_traverses(ev.result, ev.reversals)),
    Claim("T1-6", "test1", "Fig. 4 (zoom)", "re-contact takes 0.242 s (E17)",
          f"the backlash interval of every flank change (leaving one flank → contact on the other) within ±{100 * VALUE_TOL:g} % of 0.242 s; at least one flank change per reversal of x3d",
          lambda ev: claim_gap_duration(ev.result, ev.reversals, T1_RECONTACT)),
    Claim("T1-7", "test1", "Fig. 4 (zoom), section 4", "plus 0.002 s of asymptotic approach: soft landing, no impact on the load",
          f"relative speed ≤ {SOFT_SPEED:g} rad/s (motor side) at every impact after the first closure; at least one flank change per reversal of x3d; the final approach (gap within {100 * APPROACH_FRACTION:g} % of 2β of the flank) is reported",
          lambda ev: claim_soft_landing(ev.result, ev.reversals)),
    Claim("T1-8", "test1", "Fig. 8", "the motor torque does not exceed 0.4 N m", "max |T_m| ≤ 0.4 N m",
          lambda ev: claim_peak_torque(ev.metrics)),
    Claim("T1-9", "test1", "Fig. 6", "the sliding variables s_bm and s_cm are regulated to zero",
          f"|s_cm| ≤ {S_TOL:g} rad/s for ≥ {100 * S_FRACTION:g} % of the CM-law time after 5 s and |s_bm| ≤ {S_TOL:g} rad/s at the end of every BM-law episode",
          lambda ev: claim_sliding_zero(ev.result), smc_only=True),
    Claim("T1-10", "test1", "Fig. 7", "the controller switches between the BM and CM laws with the plant (BM at the start and at each reversal)",
          f"controller law ≠ plant mode for ≤ {100 * MODE_MISMATCH:g} % of the run, and 1 + (number of reversals) BM intervals",
          lambda ev: claim_modes(ev.result, ev.metrics, ev.reversals), smc_only=True),
    Claim("T1-11", "test1", "abstract, eq 39", "the atan smoothing suppresses the chattering of SMC",
          f"torque total variation with atan ≤ {CHATTER_RATIO:g} × that with sign(·), both at 10 kHz; not measurable if s spends < {100 * LAYER_MIN:g} % of the samples in |γs| < {LAYER:g}",
          _chattering, smc_only=True),
    Claim("T1-12", "test1", "abstract, section 5", "robust to the uncertainty of J_m, J_l, B_m, B_l",
          "T1-1 holds at all 16 corners J_m, J_l, B_m, B_l × (1 ± 0.2), controller model at Table 2",
          _robust, smc_only=True),
    Claim("T2-1", "test2", "Fig. 9", "the load tracks each level of the piecewise-constant x3d",
          f"every level settles into its {100 * STEP_BAND:g} % band before the next step",
          lambda ev: claim_steps_settle(ev.metrics)),
    Claim("T2-2", "test2", "Figs. 10–11", "the motor angle tracks x1d",
          f"|θ_m − x1d| at the end of each level ≤ {100 * STEP_BAND:g} % of N·|step|",
          lambda ev: claim_motor_steps(ev.result, ev.metrics)),
    Claim("T2-3", "test2", "Fig. 10", "the first gap (β) is closed, BM → CM, in less than 0.042 s",
          "first backlash interval (t = 0 → first contact) < 0.042 s",
          lambda ev: claim_first_gap(ev.result, T2_FIRST_GAP)),
    Claim("T2-4", "test2", "Fig. 10", "each 2β gap is closed in 0.086 s",
          f"the backlash interval of every flank change within ±{100 * VALUE_TOL:g} % of 0.086 s; at least one flank change per step that reverses the motion",
          lambda ev: claim_gap_duration(ev.result, ev.reversals, T2_GAP)),
    Claim("T2-5", "test2", "section 4 (design aim)", "re-contact is asymptotic (soft landing, no impact)",
          f"relative speed ≤ {SOFT_SPEED:g} rad/s at the first closure and at every impact after it; at least one flank change per reversing step",
          lambda ev: claim_soft_landing(ev.result, ev.reversals, include_first=True)),
    Claim("T2-6", "test2", "Fig. 12", "the sliding variables s_bm and s_cm are regulated to zero", "as T1-9",
          lambda ev: claim_sliding_zero(ev.result), smc_only=True),
    Claim("T2-7", "test2", "Fig. 13", "the controller switches between the BM and CM laws with the plant", "as T1-10",
          lambda ev: claim_modes(ev.result, ev.metrics, ev.reversals), smc_only=True),
    Claim("T2-8", "test2", "abstract, eq 39", "the atan smoothing suppresses chattering", "as T1-11",
          _chattering, smc_only=True),
    Claim("T2-9", "test2", "abstract, section 5", "robust to the uncertainty of J_m, J_l, B_m, B_l",
          "T2-1 holds at all 16 corners, controller model at Table 2",
          _robust, smc_only=True),
)
CLAIM_BY_ID = {c.id: c for c in CLAIMS}
SMC_ONLY = frozenset(c.id for c in CLAIMS if c.smc_only)
_NOT_SMC = "claim about the paper's SMC (sliding variables, laws, smoothing); not evaluated for this controller"


def evaluate_claims(test: str, result, m, *, sampled=None, sign=None, corners=None, nominal_ok=True, smc=True) -> dict:
    """Every claim of ``test`` measured on one run.

    Parameters
    ----------
    test : str
        ``test1`` or ``test2``.
    result, m
        The run and its metrics.
    sampled, sign : (Result, metrics), optional
        The 10 kHz atan and sign runs (None: chattering not measured).
    corners : list of dict, optional
        Corner summaries (None: not run).
    nominal_ok : bool
        The nominal plant meets the tracking criterion (robustness needs it).
    smc : bool
        False for other controllers: the claims about the paper's SMC
        internals are then not measurable.

    Returns
    -------
    dict
        {claim id: Finding}, in the order of :data:`CLAIMS`.
    """
    ev = Evidence(result, m, motion_reversals(result), sampled, sign, corners, nominal_ok, smc)
    return {c.id: (Finding(NOT_MEASURABLE, _NOT_SMC) if c.smc_only and not smc else c.evaluate(ev))
            for c in CLAIMS if c.test == test}
