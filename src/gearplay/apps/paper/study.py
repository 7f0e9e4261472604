"""``gearplay paper --out DIR``: an honest reproduction of the paper's section 5.

Runs Test 1 (x3d = 2 sin(2 pi t / 50)) and Test 2 (piecewise-constant x3d) of
Mohammed, Al-Samarraie & Jaber (2022) with the Table 2 plant, the Table 3
controller (lambda = 25, gamma = 100, atan smoothing), the Table 4 bounds and
T_L = 0.00035 sin(2 pi t / 50), from rest, for 100 s, in continuous time
(``ControllerConfig(sample_rate=0)``, the paper's MATLAB setting), for four
variants: plant contact model ``paper`` / ``rigid`` x controller reading
``literal`` / ``corrected`` (docs/errata.md). Then checks every quantitative
or checkable statement of section 5 against the simulation (the *claims
table*), with numeric criteria defined below, plus three checks of its
own: 10 kHz sampled vs continuous control, atan vs sign smoothing (the
chattering claim) and the 16 corners of a +/-20 % box on J_m, J_l, B_m, B_l
(the robustness claim).

Criteria (module constants, quoted in the report)
-------------------------------------------------
* tracking (sine): max |theta_l - x3d| for t >= 5 s <= ``TRACK_FRACTION`` x
  amplitude; motor: max |theta_m - x1d| <= ``TRACK_FRACTION`` x N x amplitude
  outside the ``MOTOR_SKIP`` s after each reversal;
* tracking (steps): every level settles into its 2 % band
  (``metrics.step_metrics``); motor error at the end of each level <= 2 %
  of N |step|;
* a value the paper quotes ("takes 0.242 s", "0.086 s") is reproduced
  within +/-``VALUE_TOL`` (relative); a bound ("less than 0.6 s",
  "< 0.042 s", "not exceeding 0.4 N m") as a bound;
* soft landing: relative speed at every re-contact <= ``SOFT_SPEED`` rad/s
  (motor side); the final approach time is the time the gap spends within
  ``APPROACH_FRACTION`` of the traversed gap from the flank before arrival;
* sliding variables "go to zero": |s_cm| <= ``S_TOL`` for at least
  ``S_FRACTION`` of the contact-law time after 5 s, and |s_bm| <= ``S_TOL``
  at the end of every backlash-law episode;
* chattering suppressed: torque total variation with atan <=
  ``CHATTER_RATIO`` x that with sign, both sampled at 10 kHz (the sign law
  has no classical solution in continuous time); not measurable when s
  spends less than ``LAYER_MIN`` of the samples in |gamma s| < ``LAYER``
  (there atan and sign give the same torque);
* robustness: the test's tracking criterion at all 16 corners, the
  controller's model kept at Table 2.

The measurement functions (``traversal``, ``first_closure``,
``sliding_check``, ``claim_*``) are pure functions of a
:class:`~gearplay.results.result.Result` (and its metrics) so that they can be
tested on crafted results.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import shutil
import sys
import time
import uuid
from dataclasses import dataclass, field

import numpy as np

from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SimulationConfig, resolved_bounds
from gearplay.model.params import paper_table2, paper_table4_bounds

__all__ = [
    "main",
    "TESTS",
    "VARIANTS",
    "Finding",
    "CLAIMS",
    "scenario",
    "traversal",
    "first_closure",
    "motion_reversals",
    "sliding_check",
    "evaluate_claims",
]

# ----------------------------------------------------------------------------
# set-up
# ----------------------------------------------------------------------------
TESTS = {
    "test1": ReferenceConfig(),
    "test2": ReferenceConfig(kind="steps", times=(0.0, 15.0, 35.0, 55.0, 75.0), values=(1.0, -2.0, 0.5, -1.5, -0.75)),
}
CONTACTS = ("paper", "rigid")
READINGS = ("literal", "corrected")
VARIANTS = tuple(f"{c}-{r}" for c in CONTACTS for r in READINGS)
PAPER_DURATION = 100.0
SAMPLED_RATE = 10000.0  # [Hz] the sampled-data check and the chattering comparison
CORNER_REL = 0.2  # +/-20 % on J_m, J_l, B_m, B_l
CORNER_FIELDS = ("motor_inertia", "load_inertia", "motor_damping", "load_damping")
CORNER_SYMBOLS = ("J_m", "J_l", "B_m", "B_l")

# criteria
TRACK_FRACTION = 0.05
MOTOR_SKIP = 1.0  # [s] left out after each reversal for the motor-tracking check
STEP_BAND = 0.02
VALUE_TOL = 0.10
SOFT_SPEED = 0.01  # [rad/s]
APPROACH_FRACTION = 0.01
REFOLLOW_LIMIT = 0.6  # [s]
TORQUE_LIMIT = 0.4  # [N m]
S_TOL = 0.05  # [rad/s]
S_FRACTION = 0.9
MODE_MISMATCH = 0.01
CHATTER_RATIO = 0.5
LAYER = 10.0  # |gamma s| below which atan(gamma s) 2/pi differs from sign(s) by > 6 %
LAYER_MIN = 0.01  # share of the samples inside the layer below which the atan/sign comparison is not measurable
PRE = 0.05  # [s] before a reversal: the flank the plant is on
WINDOW = 5.0  # [s] after a reversal: re-contact and re-follow are looked for up to here
TRANSIENT = 5.0  # [s] = gearplay.results.measures.TRANSIENT

# the paper's numbers
T1_RECONTACT = 0.242  # [s] section 5.1 (E17)
T1_APPROACH = 0.002  # [s]
T2_FIRST_GAP = 0.042  # [s] section 5.3 ("less than")
T2_GAP = 0.086  # [s]

REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE = "reproduced", "not reproduced", "not measurable"
VERDICTS = (REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE)


def scenario(test: str, variant: str, duration: float = PAPER_DURATION, *, smoothing: str = "atan",
             sample_rate: float = 0.0, plant=None, nominal=None) -> Scenario:
    """The scenario of one run: ``test`` in TESTS, ``variant`` = ``<contact>-<reading>``.

    ``plant`` replaces the true plant (corners); ``nominal`` is the
    controller's model (None = the plant itself).
    """
    contact, reading = variant.split("-")
    true = plant if plant is not None else paper_table2(contact=contact)
    ctrl = ControllerConfig(sample_rate=sample_rate, reading=reading, smoothing=smoothing,
                            bounds=paper_table4_bounds(), nominal=nominal)
    return Scenario(f"paper-{test}-{variant}", true, controller=ctrl, reference=TESTS[test],
                    simulation=SimulationConfig(duration=float(duration)))


# ----------------------------------------------------------------------------
# measurements on a Result
# ----------------------------------------------------------------------------
def _sgn(v: float) -> int:
    return 1 if v > 0 else (-1 if v < 0 else 0)


def _runs(mask: np.ndarray, t: np.ndarray) -> list[tuple[float, float]]:
    """(start, end) times of the runs of True samples (end = last True sample + 1 step)."""
    if not mask.any():
        return []
    m = mask.astype(np.int8)
    d = np.diff(np.concatenate(([0], m, [0])))
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    dt = float(t[1] - t[0]) if t.size > 1 else 0.0
    return [(float(t[a]), float(t[b - 1]) + dt) for a, b in zip(starts, ends)]


def motion_reversals(result) -> list[float]:
    """Times at which the reference motion reverses its direction [s].

    Sine: the zeros of xdot_3d (``gearplay.model.reference.breakpoints``). Steps:
    the step times whose direction differs from the previous step's (the
    first step counted from the initial load angle).
    """
    from gearplay.model.reference import breakpoints

    ref = result.scenario.reference
    t_end = float(result.t[-1])
    if ref.kind == "sine":
        return [float(x) for x in breakpoints(ref, t_end)]
    out, prev, last_dir = [], float(result.scenario.simulation.initial_state[2]), 0
    for i, v in enumerate(ref.values):
        ts = float(ref.times[i]) if i < len(ref.times) else t_end
        d = _sgn(float(v) - prev)
        if d != 0:
            if last_dir != 0 and d != last_dir and 0 < ts < t_end:
                out.append(ts)
            last_dir = d
        prev = float(v)
    return out


def _windows(result, revs):
    t_end = float(result.t[-1])
    return [min(r + WINDOW, revs[i + 1] if i + 1 < len(revs) else t_end, t_end) for i, r in enumerate(revs)]


def _approach_time(result, t0: float, ta: float, flank: float, gap_size: float):
    """Time before the arrival ``ta`` spent within APPROACH_FRACTION x gap_size of ``flank``."""
    t = result.t
    thr = APPROACH_FRACTION * gap_size
    w = (t > t0) & (t < ta)
    if not w.any() or thr <= 0:
        return None
    tw = t[w]
    d = np.abs(result.gap[w] - flank)
    out = np.flatnonzero(d > thr)
    if out.size == 0:
        return float(ta - t0)
    k = int(out[-1])
    t1, d1 = (tw[k + 1], d[k + 1]) if k + 1 < tw.size else (ta, 0.0)
    frac = (d[k] - thr) / (d[k] - d1) if d[k] != d1 else 1.0
    return float(ta - (tw[k] + frac * (t1 - tw[k])))


def traversal(result, t_r: float, t_stop: float) -> dict:
    """The plant's move to the opposite flank after a reversal at ``t_r``.

    ``old_side`` is the flank last touched (impact or contact) before
    t_r - PRE; the *arrival* is the first impact or contact on the other
    flank in (t_r - PRE, t_stop]; it is ``held`` if a contact event on that
    flank happens at the same instant; the *departure* is the last event on
    the old flank before the arrival. ``duration`` = arrival - departure
    (the backlash interval), ``impact_speed`` = |v_rel| of the impact at the
    arrival (0 for a grazing contact), ``approach_time`` = time within
    APPROACH_FRACTION x 2 beta of the new flank before the arrival.
    ``ok`` (CM -> BM -> CM on the opposite flank) needs the plant in contact
    at t_r - PRE and a held arrival.
    """
    t = result.t
    beta = result.scenario.plant.backlash
    ev = result.events
    k = max(int(np.searchsorted(t, t_r - PRE, side="right")) - 1, 0)
    out = {"t_r": float(t_r), "in_contact_before": int(result.plant_mode[k]) != 0, "old_side": 0,
           "departure": None, "arrival": None, "held": False, "duration": None, "impact_speed": None,
           "approach_time": None, "ok": False, "status": ""}
    old = 0
    for e in ev:
        if e["time"] > t_r - PRE:
            break
        if e["type"] in ("impact", "contact"):
            old = e["side"]
    out["old_side"] = old
    N = result.scenario.plant.gear_ratio
    k2 = min(int(np.searchsorted(t, t_r, side="right")), t.size - 1)
    out["reference_flank_changes"] = _sgn(result.x1d[k] - N * result.x3d[k]) != _sgn(result.x1d[k2] - N * result.x3d[k2])
    if old == 0:
        out["status"] = "not on a flank before the reversal"
        return out
    arr = next((e for e in ev if t_r - PRE < e["time"] <= t_stop and e["type"] in ("impact", "contact") and e["side"] == -old), None)
    dep = [e for e in ev if e["side"] == old and e["time"] < (arr["time"] if arr else t_stop)]
    out["departure"] = float(dep[-1]["time"]) if dep else float(t[0])
    if arr is None:
        out["status"] = f"no arrival on the opposite flank by t = {t_stop:.3f} s"
        if not out["reference_flank_changes"]:
            out["status"] += " — x1d keeps the old flank" + (" (sign(x3d), E6)" if result.scenario.controller.reading == "literal" else "")
        return out
    ta = float(arr["time"])
    same = [e for e in ev if abs(e["time"] - ta) <= 1e-9 and e["side"] == -old]
    out["arrival"] = ta
    out["held"] = any(e["type"] == "contact" for e in same)
    out["impact_speed"] = max((abs(e["relative_velocity"]) for e in same if e["type"] == "impact"), default=0.0)
    out["duration"] = ta - out["departure"]
    out["approach_time"] = _approach_time(result, out["departure"], ta, -old * beta, 2 * beta)
    out["ok"] = out["in_contact_before"] and out["held"]
    if not out["in_contact_before"]:
        out["status"] = f"already in backlash before the reversal (left the flank at t = {out['departure']:.3f} s)"
    elif not out["held"]:
        out["status"] = f"impact at t = {ta:.3f} s not held (the plant stays in backlash)"
    else:
        out["status"] = "ok"
    if not out["ok"] and not out["reference_flank_changes"]:
        out["status"] += " — x1d keeps the old flank (sign(x3d), E6)" if result.scenario.controller.reading == "literal" else " — x1d keeps the old flank"
    return out


def first_closure(result) -> dict:
    """The first closing of the gap from a start in backlash.

    ``arrival``: first impact/contact event; ``first_contact``: first
    *contact* event (the plant in contact mode); ``duration`` = first_contact
    - t0; ``gap``: distance from delta(0) to the flank the reference asks
    for at t0; ``approach_time`` before the first contact.
    """
    t = result.t
    beta = result.scenario.plant.backlash
    N = result.scenario.plant.gear_ratio
    ev = result.events
    side0 = _sgn(result.x1d[0] - N * result.x3d[0])
    out = {"starts_in_backlash": int(result.plant_mode[0]) == 0, "gap": float(abs(side0 * beta - result.gap[0])),
           "side": side0, "arrival": None, "arrival_speed": None, "first_contact": None, "duration": None,
           "approach_time": None}
    arr = next((e for e in ev if e["type"] in ("impact", "contact")), None)
    if arr is not None:
        out["arrival"] = float(arr["time"])
        out["arrival_speed"] = max((abs(e["relative_velocity"]) for e in ev if e["type"] == "impact" and abs(e["time"] - arr["time"]) <= 1e-9), default=0.0)
    con = next((e for e in ev if e["type"] == "contact"), None)
    if con is not None:
        tc = float(con["time"])
        out["first_contact"] = tc
        out["duration"] = tc - float(t[0])
        out["approach_time"] = _approach_time(result, float(t[0]), tc, con["side"] * beta, out["gap"] or beta)
    return out


def sliding_check(result, s_tol: float = S_TOL) -> dict:
    """How well the active sliding variable is regulated to zero.

    ``cm_fraction``: share of the contact-law samples with t >= 5 s where
    |s_cm| <= s_tol (None: the law never runs after 5 s); ``bm_end``: |s_bm|
    at the last sample of every backlash-law episode (list); ``cm_median``:
    median |s_cm| over those samples.
    """
    t, s, cm = result.t, result.sliding, result.controller_mode
    late = (t >= TRANSIENT) & (cm == 0)
    out = {"cm_fraction": None, "cm_median": None, "bm_end": [], "bm_episodes": 0}
    if late.any():
        out["cm_fraction"] = float(np.mean(np.abs(s[late]) <= s_tol))
        out["cm_median"] = float(np.median(np.abs(s[late])))
    bm = (cm == 1).astype(np.int8)
    d = np.diff(np.concatenate(([0], bm, [0])))
    ends = np.flatnonzero(d == -1) - 1
    out["bm_end"] = [float(abs(s[k])) for k in ends]
    out["bm_episodes"] = int(ends.size)
    return out


# ----------------------------------------------------------------------------
# claims
# ----------------------------------------------------------------------------
@dataclass
class Finding:
    """One claim measured on one run."""

    verdict: str
    measured: str
    value: float | None = None
    detail: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")


def _fmt(x, nd=3):
    if x is None:
        return "n/a"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return f"{x:.{nd}g}"


def _list(xs, nd=3, n=6):
    xs = list(xs)
    if not xs:
        return "none"
    s = ", ".join(_fmt(x, nd) for x in xs[:n])
    return s + (f", … ({len(xs)} in all)" if len(xs) > n else "")


def claim_load_tracks_sine(result, m) -> Finding:
    A = abs(result.scenario.reference.amplitude)
    lim = TRACK_FRACTION * A
    v = m["load_tracking"]["max_abs_after_5s"]
    if v is None:
        return Finding(NOT_MEASURABLE, "run shorter than 5 s")
    rms = m["load_tracking"]["rms_after_5s"]
    return Finding(REPRODUCED if v <= lim else NOT_REPRODUCED,
                   f"max |θ_l − x3d| (t ≥ 5 s) = {_fmt(v)} rad (limit {_fmt(lim)}), RMS {_fmt(rms)} rad", v)


def claim_motor_tracks_sine(result, revs) -> Finding:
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
                   f"max |θ_m − x1d| (t ≥ 5 s, {MOTOR_SKIP:g} s after reversals left out) = {_fmt(v)} rad (limit {_fmt(lim)})", v)


def claim_start_in_backlash(result) -> Finding:
    fc = first_closure(result)
    beta = result.scenario.plant.backlash
    ok_start = fc["starts_in_backlash"] and abs(fc["gap"] - beta) <= 1e-9 * max(1.0, beta)
    txt = (f"starts in {'BM' if fc['starts_in_backlash'] else 'CM'}, {_fmt(fc['gap'])} rad from the flank; "
           + (f"first contact at t = {fc['first_contact']:.4g} s" if fc["first_contact"] is not None else "no contact in the run"))
    if fc["arrival"] is not None and (fc["first_contact"] is None or fc["first_contact"] - fc["arrival"] > 1e-6):
        txt += f" (first arrival at t = {fc['arrival']:.4g} s, {_fmt(fc['arrival_speed'])} rad/s, not held)"
    return Finding(REPRODUCED if ok_start and fc["first_contact"] is not None else NOT_REPRODUCED, txt,
                   fc["first_contact"], fc)


def claim_peak_torque(m) -> Finding:
    pk = m["motor_torque"]["peak_abs"]
    return Finding(REPRODUCED if pk <= TORQUE_LIMIT else NOT_REPRODUCED, f"max |T_m| = {_fmt(pk)} N m (limit {TORQUE_LIMIT:g})", pk)


def _travs(result, revs):
    return [traversal(result, r, w) for r, w in zip(revs, _windows(result, revs))]


def claim_traverses(result, revs) -> Finding:
    if not revs:
        return Finding(NOT_MEASURABLE, "no reversal in the run")
    tr = _travs(result, revs)
    n_ok = sum(x["ok"] for x in tr)
    bad = [f"t = {x['t_r']:g} s: {x['status']}" for x in tr if not x["ok"]]
    txt = f"{n_ok}/{len(tr)} reversals CM → 2β in BM → CM" + ("; " + "; ".join(bad[:3]) if bad else "")
    return Finding(REPRODUCED if n_ok == len(tr) else NOT_REPRODUCED, txt, float(n_ok), {"traversals": tr})


def claim_gap_duration(result, revs, target: float) -> Finding:
    if not revs:
        return Finding(NOT_MEASURABLE, "no reversal in the run")
    tr = _travs(result, revs)
    d = [x["duration"] for x in tr if x["ok"]]
    lo, hi = target * (1 - VALUE_TOL), target * (1 + VALUE_TOL)
    ok = len(d) == len(tr) and all(lo <= x <= hi for x in d)
    txt = (f"BM durations {_list(d, 4)} s" if d else "no CM → BM → CM traversal") + f" (paper {target:g} s, accepted {lo:.3g}–{hi:.3g})"
    if len(d) < len(tr):
        bad = [f"t = {x['t_r']:g} s: {x['status']}" for x in tr if not x["ok"]]
        txt += f"; {len(tr) - len(d)} of {len(tr)} reversals without CM → BM → CM (" + "; ".join(bad[:2]) + (", …" if len(bad) > 2 else "") + ")"
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, max(d) if d else None, {"traversals": tr})


def claim_soft_landing(result, revs, include_first: bool = False) -> Finding:
    tr = _travs(result, revs) if revs else []
    speeds = [x["impact_speed"] for x in tr if x["arrival"] is not None]
    appr = [x["approach_time"] for x in tr if x["arrival"] is not None]
    missing = sum(x["arrival"] is None for x in tr)
    if include_first:
        fc = first_closure(result)
        if fc["arrival"] is not None:
            speeds.insert(0, fc["arrival_speed"])
        elif fc["starts_in_backlash"]:
            missing += 1
    if not speeds and not missing:
        return Finding(NOT_MEASURABLE, "no re-contact to look at in the run")
    ok = not missing and all(v <= SOFT_SPEED for v in speeds)
    txt = f"re-contact speeds {_list(speeds)} rad/s (limit {SOFT_SPEED:g})" if speeds else "no re-contact"
    if appr:
        txt += f"; final approach {_list(appr, 2)} s (paper {T1_APPROACH:g} s)"
    if missing:
        txt += f"; {missing} gap(s) never closed"
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, max(speeds) if speeds else None)


def claim_refollow(result, revs) -> Finding:
    if not revs:
        return Finding(NOT_MEASURABLE, "no reversal in the run")
    band = TRACK_FRACTION * abs(result.scenario.reference.amplitude)
    t, err = result.t, np.abs(result.theta_l - result.x3d)
    times = []
    for x, t_stop in zip(_travs(result, revs), _windows(result, revs)):
        if not x["held"]:
            times.append(None)
            continue
        w = (t >= x["t_r"]) & (t <= t_stop)
        tw, ew = t[w], err[w]
        if ew.size == 0 or ew[-1] > band:
            times.append(None)
            continue
        out = np.flatnonzero(ew > band)
        t_in = float(tw[out[-1] + 1]) if out.size else x["t_r"]
        times.append(max(x["arrival"], t_in) - x["t_r"])
    ok = all(v is not None and v < REFOLLOW_LIMIT for v in times)
    txt = f"re-follow times {_list(times, 3)} s (limit {REFOLLOW_LIMIT:g} s; band {band:.3g} rad)"
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, max((v for v in times if v is not None), default=None))


def claim_sliding_zero(result) -> Finding:
    c = sliding_check(result)
    fr, ends = c["cm_fraction"], c["bm_end"]
    ok_cm = fr is not None and fr >= S_FRACTION
    ok_bm = all(v <= S_TOL for v in ends)
    txt = ("CM law not active after 5 s" if fr is None else f"|s_cm| ≤ {S_TOL:g} for {100 * fr:.1f} % of the CM-law time after 5 s (median |s_cm| {_fmt(c['cm_median'])})")
    txt += f"; |s_bm| at the end of the {len(ends)} BM-law episode(s): {_list(ends)} rad/s"
    return Finding(REPRODUCED if ok_cm and ok_bm else NOT_REPRODUCED, txt, fr, c)


def claim_modes(result, m, revs) -> Finding:
    pm, cm = result.plant_mode, result.controller_mode
    mis = float(np.mean((cm == 1) != (pm == 0)))
    n_bm = len(m["backlash_intervals"])
    n_exp = 1 + len(revs) if int(pm[0]) == 0 else len(revs)
    ok = mis <= MODE_MISMATCH and n_bm == n_exp
    txt = f"controller law ≠ plant mode for {100 * mis:.2f} % of the run; {n_bm} BM interval(s) (expected {n_exp})"
    return Finding(REPRODUCED if ok else NOT_REPRODUCED, txt, mis, {"n_bm": n_bm, "n_expected": n_exp})


def claim_chattering(m_atan, m_sign, res_atan) -> Finding:
    gamma = res_atan.scenario.controller.gamma
    tv_a, tv_s = m_atan["motor_torque"]["total_variation"], m_sign["motor_torque"]["total_variation"]
    inside = float(np.mean(np.abs(gamma * res_atan.sliding) < LAYER))
    txt = f"torque total variation atan {_fmt(tv_a)} vs sign {_fmt(tv_s)} N m (10 kHz); |γs| < {LAYER:g} for {100 * inside:.2f} % of the samples"
    if inside < LAYER_MIN:
        return Finding(NOT_MEASURABLE, txt, None, {"min_abs_s": float(np.min(np.abs(res_atan.sliding))), "inside": inside})
    ratio = tv_a / tv_s if tv_s > 0 else math.inf
    return Finding(REPRODUCED if ratio <= CHATTER_RATIO else NOT_REPRODUCED, txt + f"; ratio {ratio:.3g}", ratio, {"inside": inside})


def claim_steps_settle(m) -> Finding:
    st = m.get("steps") or []
    if not st:
        return Finding(NOT_MEASURABLE, "no level in the run")
    settled = [s["settling_time_2pct"] is not None for s in st]
    sse = max(s["steady_state_error"] for s in st)
    txt = (f"{sum(settled)}/{len(st)} levels settle into the {100 * STEP_BAND:g} % band; settling times "
           f"{_list([s['settling_time_2pct'] for s in st])} s; worst final error {_fmt(sse)} rad")
    return Finding(REPRODUCED if all(settled) else NOT_REPRODUCED, txt, sse)


def claim_motor_steps(result, m) -> Finding:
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
                   f"|θ_m − x1d| at the end of each level {_list(errs)} rad (limits {_list(lims)})", max(errs))


def claim_first_gap(result, limit: float) -> Finding:
    fc = first_closure(result)
    if not fc["starts_in_backlash"]:
        return Finding(NOT_MEASURABLE, "the run starts in contact")
    d = fc["duration"]
    txt = (f"first BM interval {d:.4g} s" if d is not None else "the first gap never closes") + f" (paper < {limit:g} s)"
    if fc["arrival"] is not None and (fc["first_contact"] is None or fc["first_contact"] - fc["arrival"] > 1e-6):
        txt += f"; first arrival at t = {fc['arrival']:.4g} s not held"
    return Finding(REPRODUCED if d is not None and d < limit else NOT_REPRODUCED, txt, d, fc)


def claim_robust(corners, nominal_ok: bool) -> Finding:
    if not corners:
        return Finding(NOT_MEASURABLE, "corners not run")
    n_ok = sum(c["track_ok"] for c in corners)
    worst = max(corners, key=lambda c: c["track_value"] if c["track_value"] is not None else math.inf)
    txt = f"tracking criterion met at {n_ok}/{len(corners)} corners; worst {worst['label']}: {worst['track_text']}"
    return Finding(REPRODUCED if n_ok == len(corners) and nominal_ok else NOT_REPRODUCED, txt, float(n_ok))


# ----------------------------------------------------------------------------
# claim catalogue: (id, test, source, claim, criterion)
# ----------------------------------------------------------------------------
@dataclass(frozen=True)
class Claim:
    id: str
    test: str
    source: str
    text: str
    criterion: str


A_TXT = f"{100 * TRACK_FRACTION:g} % of the amplitude"
CLAIMS = (
    Claim("T1-1", "test1", "Fig. 2", "accurate tracking of the load angle θ_l to x3d",
          f"max |θ_l − x3d| for t ≥ 5 s ≤ {A_TXT} (0.1 rad)"),
    Claim("T1-2", "test1", "Figs. 2–3", "the system starts in BM with gap β = 0.1 rad; the control brings it to CM",
          "plant in BM at t = 0 with β to the reference flank, and a contact event in the run"),
    Claim("T1-3", "test1", "Fig. 3", "the motor angle θ_m follows x1d",
          f"max |θ_m − x1d| for t ≥ 5 s ≤ {A_TXT} × N (0.4 rad), leaving out {MOTOR_SKIP:g} s after each reversal"),
    Claim("T1-4", "test1", "Fig. 4", "after each reversal the load re-follows x3d in less than 0.6 s",
          f"time from the reversal of x1d until the plant is back in contact and |θ_l − x3d| ≤ {A_TXT} holds to {WINDOW:g} s after (or the next reversal): < {REFOLLOW_LIMIT:g} s at every reversal"),
    Claim("T1-5", "test1", "Figs. 4, 7", "at each reversal the system traverses 2β (0.2 rad) in BM to return to CM",
          f"at every reversal: in contact {PRE:g} s before it, then a held contact on the opposite flank within {WINDOW:g} s"),
    Claim("T1-6", "test1", "Fig. 4 (zoom)", "re-contact takes 0.242 s (E17)",
          f"every backlash interval of a reversal (departure from one flank → contact on the other) within ±{100 * VALUE_TOL:g} % of 0.242 s"),
    Claim("T1-7", "test1", "Fig. 4 (zoom), section 4", "plus 0.002 s of asymptotic approach: soft landing, no impact on the load",
          f"relative speed ≤ {SOFT_SPEED:g} rad/s (motor side) at every re-contact; the final approach (gap within {100 * APPROACH_FRACTION:g} % of 2β of the flank) is reported"),
    Claim("T1-8", "test1", "Fig. 8", "the motor torque does not exceed 0.4 N m", "max |T_m| ≤ 0.4 N m"),
    Claim("T1-9", "test1", "Fig. 6", "the sliding variables s_bm and s_cm are regulated to zero",
          f"|s_cm| ≤ {S_TOL:g} rad/s for ≥ {100 * S_FRACTION:g} % of the CM-law time after 5 s and |s_bm| ≤ {S_TOL:g} rad/s at the end of every BM-law episode"),
    Claim("T1-10", "test1", "Fig. 7", "the controller switches between the BM and CM laws with the plant (BM at the start and at each reversal)",
          f"controller law ≠ plant mode for ≤ {100 * MODE_MISMATCH:g} % of the run, and 1 + (number of reversals) BM intervals"),
    Claim("T1-11", "test1", "abstract, eq 39", "the atan smoothing suppresses the chattering of SMC",
          f"torque total variation with atan ≤ {CHATTER_RATIO:g} × that with sign(·), both at 10 kHz; not measurable if s spends < {100 * LAYER_MIN:g} % of the samples in |γs| < {LAYER:g}"),
    Claim("T1-12", "test1", "abstract, section 5", "robust to the uncertainty of J_m, J_l, B_m, B_l",
          "T1-1 holds at all 16 corners J_m, J_l, B_m, B_l × (1 ± 0.2), controller model at Table 2"),
    Claim("T2-1", "test2", "Fig. 9", "the load tracks each level of the piecewise-constant x3d",
          f"every level settles into its {100 * STEP_BAND:g} % band before the next step"),
    Claim("T2-2", "test2", "Figs. 10–11", "the motor angle tracks x1d",
          f"|θ_m − x1d| at the end of each level ≤ {100 * STEP_BAND:g} % of N·|step|"),
    Claim("T2-3", "test2", "Fig. 10", "the first gap (β) is closed, BM → CM, in less than 0.042 s",
          "first backlash interval (t = 0 → first contact) < 0.042 s"),
    Claim("T2-4", "test2", "Fig. 10", "each 2β gap is closed in 0.086 s",
          f"backlash interval of every step that reverses the motion within ±{100 * VALUE_TOL:g} % of 0.086 s"),
    Claim("T2-5", "test2", "section 4 (design aim)", "re-contact is asymptotic (soft landing, no impact)",
          f"relative speed ≤ {SOFT_SPEED:g} rad/s at the first closure and every re-contact"),
    Claim("T2-6", "test2", "Fig. 12", "the sliding variables s_bm and s_cm are regulated to zero", "as T1-9"),
    Claim("T2-7", "test2", "Fig. 13", "the controller switches between the BM and CM laws with the plant", "as T1-10"),
    Claim("T2-8", "test2", "abstract, eq 39", "the atan smoothing suppresses chattering", "as T1-11"),
    Claim("T2-9", "test2", "abstract, section 5", "robust to the uncertainty of J_m, J_l, B_m, B_l",
          "T2-1 holds at all 16 corners, controller model at Table 2"),
)
SMC_ONLY = {"T1-9", "T1-10", "T1-11", "T1-12", "T2-6", "T2-7", "T2-8", "T2-9"}


def evaluate_claims(test: str, result, m, *, sampled=None, sign=None, corners=None, nominal_ok=True, smc=True) -> dict:
    """{claim id: Finding} for one run of ``test``.

    ``sampled``/``sign``: (Result, metrics) of the 10 kHz atan and sign runs
    (None: chattering not measured); ``corners``: corner summaries (None:
    not run); ``smc``: False for other controllers (the claims about the
    paper's SMC internals are then not measurable).
    """
    revs = motion_reversals(result)
    out = {}
    if test == "test1":
        out["T1-1"] = claim_load_tracks_sine(result, m)
        out["T1-2"] = claim_start_in_backlash(result)
        out["T1-3"] = claim_motor_tracks_sine(result, revs)
        out["T1-4"] = claim_refollow(result, revs)
        out["T1-5"] = claim_traverses(result, revs)
        out["T1-6"] = claim_gap_duration(result, revs, T1_RECONTACT)
        out["T1-7"] = claim_soft_landing(result, revs)
        out["T1-8"] = claim_peak_torque(m)
        ids = ("T1-9", "T1-10", "T1-11", "T1-12")
    else:
        out["T2-1"] = claim_steps_settle(m)
        out["T2-2"] = claim_motor_steps(result, m)
        out["T2-3"] = claim_first_gap(result, T2_FIRST_GAP)
        out["T2-4"] = claim_gap_duration(result, revs, T2_GAP)
        out["T2-5"] = claim_soft_landing(result, revs, include_first=True)
        ids = ("T2-6", "T2-7", "T2-8", "T2-9")
    if not smc:
        for i in ids:
            out[i] = Finding(NOT_MEASURABLE, "claim about the paper's SMC (sliding variables, laws, smoothing); not evaluated for this controller")
        return out
    out[ids[0]] = claim_sliding_zero(result)
    out[ids[1]] = claim_modes(result, m, revs)
    if sampled is not None and sign is not None:
        out[ids[2]] = claim_chattering(sampled[1], sign[1], sampled[0])
    else:
        out[ids[2]] = Finding(NOT_MEASURABLE, "atan/sign runs skipped (--quick)")
    out[ids[3]] = claim_robust(corners, nominal_ok) if corners is not None else Finding(NOT_MEASURABLE, "corners skipped (--quick)")
    return out


# ----------------------------------------------------------------------------
# diagnosis: why a claim is not reproduced, from the run itself
# ----------------------------------------------------------------------------
def diagnose(result, m) -> dict:
    """Quantities that explain a run's behaviour (all measured on ``result``).

    ``bm_reach``: s_bm(0), the switching gain k_b at t = 0 and |s0|/k_b;
    ``cm_reach``: median |s_cm| and k_c over the contact-law samples;
    ``bm_law_in_contact``: runs (>= 0.5 s) where the plant is in contact but
    the backlash law runs; ``gap_left``: distance to the reference flank at
    the end; ``early_separations``: separations more than 0.5 s from any
    reversal; ``unheld_impacts``; ``peak``: time, law and dominant term of
    the torque peak; ``osc``: the undamped oscillator of the literal eq 33.
    """
    sc = result.scenario
    c = sc.controller
    b = resolved_bounds(sc)
    nom = sc.nominal
    N, beta = sc.plant.gear_ratio, sc.plant.backlash
    t, s, cm, pm = result.t, result.sliding, result.controller_mode, result.plant_mode
    x2, x4 = result.omega_m, result.omega_l
    revs = motion_reversals(result)
    d = {"reading": c.reading, "contact": sc.plant.contact, "t_end": float(t[-1]), "revs": revs, "kind": sc.reference.kind,
         "lambda_bm": c.lambda_bm, "beta": beta,
         "backlash_fraction": m["backlash_fraction"], "max_impact": m["max_impact_velocity"],
         "n_impacts": m["n_impacts"], "first": first_closure(result)}
    if int(cm[0]) == 1:
        k0 = b.da_1 * abs(x2[0]) + N * (b.da_2 * abs(x4[0]) + b.d_b)
        d["bm_reach"] = {"s0": float(s[0]), "k": float(k0), "t_est": abs(float(s[0])) / k0 if k0 > 0 else math.inf}
    side_end = _sgn(result.x1d[-1] - N * result.x3d[-1])
    d["gap_left"] = float(abs(side_end * beta - result.gap[-1])) if int(pm[-1]) == 0 else 0.0
    cml = cm == 0
    if cml.any():
        kc = b.da_c * np.abs(x2[cml]) + b.d_c
        ms = float(np.median(np.abs(s[cml])))
        mk = float(np.median(kc))
        d["cm_reach"] = {"s": ms, "k": mk, "t_est": ms / mk if mk > 0 else math.inf, "lam": c.lambda_cm,
                         "model_error": 2 * abs(nom.a_c) if c.reading == "literal" else 0.0,
                         "omega": float(np.median(np.abs(x2[cml])))}
    runs = [r for r in _runs((pm != 0) & (cm == 1), t) if r[1] - r[0] >= 0.5]
    if runs:
        k = int(np.searchsorted(t, runs[0][0]))
        d["bm_law_in_contact"] = {"first": runs[0][0], "total": sum(e - a for a, e in runs),
                                  "flank": int(pm[k]), "theta_m": float(result.theta_m[k])}
    runs = [r for r in _runs((pm == 0) & (cm == 0), t) if r[1] - r[0] >= 0.5]
    if runs:
        d["cm_law_in_backlash"] = {"first": runs[0][0], "total": sum(e - a for a, e in runs)}
    ev = result.events
    seps = [e["time"] for e in ev if e["type"] == "separation" and all(abs(e["time"] - r) > 0.5 for r in revs)]
    d["early_separations"] = seps
    imp = [e for e in ev if e["type"] == "impact"]
    held = {round(e["time"], 9) for e in ev if e["type"] == "contact"}
    d["unheld_impacts"] = sum(round(e["time"], 9) not in held for e in imp)
    i = int(np.argmax(np.abs(result.torque)))
    law = "BM" if int(cm[i]) == 1 else "CM"
    if law == "CM":
        v1d = float(np.gradient(result.x1d, t)[i]) if t.size > 1 else 0.0
        de = float(x2[i]) - v1d
        term = -c.lambda_cm * de * nom.J
        before = [float(t[i]) - e["time"] for e in result.events if e["type"] == "contact" and 0 <= float(t[i]) - e["time"] <= 0.01]
        d["peak"] = {"t": float(t[i]), "T": float(result.torque[i]), "law": law, "de": de, "term": term,
                     "after_contact": min(before) if before else None}
    else:
        e_bm = float(result.gap[i]) - beta * side_end
        de = float(x2[i] - N * x4[i])
        term = -c.lambda_bm * (e_bm if c.reading == "literal" else de) * nom.motor_inertia
        d["peak"] = {"t": float(t[i]), "T": float(result.torque[i]), "law": law, "de": de, "term": term}
    lam = c.lambda_bm
    d["osc"] = {"omega": math.sqrt(lam), "quarter": math.pi / (2 * math.sqrt(lam)),
                "v_beta": math.sqrt(lam) * beta, "v_2beta": 2 * math.sqrt(lam) * beta}
    return d


def _why_bm_stuck(d):
    """The corrected BM law's reaching phase (only the switching term closes the gap)."""
    r = d.get("bm_reach")
    fc = d["first"]
    if r is None or d["reading"] != "corrected":
        return None
    if fc["first_contact"] is not None and (d["backlash_fraction"] or 0) < 0.5:
        return None
    txt = (f"BM reaching phase |s_bm(0)|/k_b = {abs(r['s0']):.3g}/{r['k']:.3g} ≈ {r['t_est']:.0f} s: the corrected eq 33 (E7) "
           "leaves only −k_b φ(s_bm) to close the gap and the Table 4 gains are small (E8)")
    if fc["first_contact"] is None:
        txt += f"; {d['gap_left']:.3g} rad of the gap still open at t = {d['t_end']:.0f} s"
    else:
        txt += f"; first contact at t = {fc['first_contact']:.3g} s"
    if d.get("kind") == "sine":
        s_rev = d["lambda_bm"] * 2 * d["beta"]
        return txt + f" (the paper's 0.242 s re-contact from |s_bm| = λ_bm·2β = {s_rev:.3g} rad/s would need k_b ≈ {s_rev / T1_RECONTACT:.3g} rad/s²)"
    return txt + f" (the paper's < 0.042 s first closure would need k_b ≈ |s_bm(0)|/0.042 s ≈ {abs(r['s0']) / T2_FIRST_GAP:.3g} rad/s²)"


def _why_bm_law_in_contact(d):
    r = d.get("bm_law_in_contact")
    if r is None:
        return None
    fl = "+β" if r["flank"] > 0 else "−β"
    who = "literal supervisor (E4): " if d["reading"] == "literal" and r["flank"] > 0 else ""
    cond = " with θ_m ≤ 0" if who else ""
    return f"{who}BM law while in contact on the {fl} flank{cond}, from t ≈ {r['first']:.1f} s ({r['total']:.1f} s in all)"


def _why_cm_slow(d):
    r = d.get("cm_reach")
    if r is None or r["s"] <= 10 * S_TOL:
        return None
    txt = (f"CM reaching phase |s_cm|/k_c ≈ {r['s']:.3g}/{r['k']:.3g} ≈ {r['t_est']:.0f} s (medians over the CM-law time), "
           f"so e_cm ≈ s_cm/λ_cm ≈ {r['s'] / r['lam']:.3g} rad persists")
    err = r["model_error"] * r["omega"]
    if err >= 0.5 * r["k"] > 0:
        txt += f"; the literal a_cn > 0 (E1) adds 2|a_cn||ω_m| ≈ {err:.3g} rad/s² of uncancelled friction"
    return txt


def _why_impacts(d):
    if d["max_impact"] <= SOFT_SPEED:
        return None
    o = d["osc"]
    if d["reading"] == "literal":
        return (f"literal eq 33 (E7): the BM loop ë = −λe − kφ(s) is an undamped oscillator (√λ = {o['omega']:.3g} rad/s): "
                f"gap crossed in π/(2√λ) = {o['quarter']:.3g} s, landing at √λ|e0| = {o['v_beta']:.3g} (β) / {o['v_2beta']:.3g} (2β) rad/s; "
                f"measured up to {d['max_impact']:.3g} rad/s")
    return f"{d['n_impacts']} impacts, up to {d['max_impact']:.3g} rad/s"


def _why_rigid(d):
    if d["contact"] != "rigid" or not (d["early_separations"] or d["unheld_impacts"]):
        return None
    parts = []
    if d["early_separations"]:
        parts.append(f"{len(d['early_separations'])} separation(s) away from reversals (first at t = {d['early_separations'][0]:.3g} s: "
                     "the gear torque changes sign)")
    if d["unheld_impacts"]:
        parts.append(f"{d['unheld_impacts']} impact(s) not held")
    return f"rigid plant (E4b): {' and '.join(parts)}; {100 * (d['backlash_fraction'] or 0):.0f} % of the run in BM"


def _why_peak(d):
    p = d["peak"]
    txt = f"peak at t = {p['t']:.4g} s under the {p['law']} law"
    if p["law"] == "CM":
        txt += f": ė_cm = ω_m − ẋ1d = {p['de']:.3g} rad/s gives −λ_cm ė_cm/b_cn = {p['term']:.3g} N m"
        if p.get("after_contact") is not None:
            txt += f", {1000 * p['after_contact']:.0f} ms after a contact (the plastic impact leaves the motor slower than ẋ1d)"
    else:
        txt += f" (λ_bm term {p['term']:.3g} N m)"
    return txt


def _gap_bound(D, t, J_m):
    """Least |T_m| that moves the free motor by D in time t from rest to rest (bang-bang, damping neglected)."""
    return 4 * D * J_m / t**2


_WHY = {
    "T1-1": (_why_bm_stuck, _why_bm_law_in_contact, _why_cm_slow, _why_rigid),
    "T1-2": (_why_bm_stuck, _why_rigid),
    "T1-3": (_why_bm_stuck, _why_bm_law_in_contact, _why_cm_slow, _why_rigid),
    "T1-4": (_why_bm_stuck, _why_bm_law_in_contact, _why_rigid, _why_cm_slow),
    "T1-5": (_why_bm_stuck, _why_rigid, _why_bm_law_in_contact, _why_cm_slow),
    "T1-6": (_why_bm_stuck, _why_impacts, _why_rigid),
    "T1-7": (_why_bm_stuck, _why_impacts),
    "T1-8": (_why_peak,),
    "T1-9": (_why_bm_stuck, _why_cm_slow, _why_impacts),
    "T1-10": (_why_bm_law_in_contact, _why_rigid, _why_bm_stuck, _why_cm_slow),
    "T2-1": (_why_bm_stuck, _why_bm_law_in_contact, _why_cm_slow, _why_rigid),
    "T2-2": (_why_bm_stuck, _why_bm_law_in_contact, _why_cm_slow, _why_rigid),
    "T2-3": (_why_bm_stuck, _why_impacts, _why_rigid),
    "T2-4": (_why_bm_stuck, _why_impacts, _why_cm_slow, _why_rigid),
    "T2-5": (_why_bm_stuck, _why_impacts),
    "T2-6": (_why_bm_stuck, _why_cm_slow, _why_impacts),
    "T2-7": (_why_bm_law_in_contact, _why_rigid, _why_bm_stuck, _why_cm_slow),
}


def explain(cid: str, f: Finding, d: dict | None, J_m: float = 0.02, beta: float = 0.1) -> str:
    """A short explanation grounded in the run's diagnosis ``d`` (None: only the finding)."""
    if d is None:
        return ""
    parts = []
    if f.verdict == NOT_REPRODUCED:
        for fn in _WHY.get(cid, ()):
            txt = fn(d)
            if txt:
                parts.append(txt)
            if len(parts) == 2:
                break
    elif f.verdict == REPRODUCED and cid == "T1-8" and f.value is not None and f.value < 0.01:
        why = _why_bm_stuck(d) or _why_cm_slow(d)
        parts.append("trivially: the controller barely acts" + (f" — {why}" if why else ""))
    if cid in ("T1-6", "T2-3", "T2-4") and f.verdict == NOT_REPRODUCED:
        D, tq = {"T1-6": (2 * beta, T1_RECONTACT), "T2-3": (beta, T2_FIRST_GAP), "T2-4": (2 * beta, T2_GAP)}[cid]
        parts.append(f"for scale: crossing {D:g} rad in {tq:g} s from rest to rest needs |T_m| ≥ 4·D·J_m/t² = "
                     f"{_gap_bound(D, tq, J_m):.3g} N m (free motor, damping neglected)")
    if cid in ("T1-11", "T2-8") and f.verdict == NOT_MEASURABLE and "min_abs_s" in f.detail:
        where = ("never enters" if f.detail["inside"] == 0 else f"spends only {100 * f.detail['inside']:.2g} % of the samples in")
        parts.append(f"s {where} the smoothing layer (min |s| = {f.detail['min_abs_s']:.3g} rad/s, γ = 100), so "
                     "2/π·atan(γs) ≈ sign(s) and both runs apply the same torque: there is no sliding motion to chatter")
    if cid in ("T1-11", "T2-8") and f.verdict == NOT_REPRODUCED:
        parts.append(f"atan and sign differ only where |γs| < {LAYER:g} ({100 * f.detail['inside']:.1f} % of the samples); "
                     "elsewhere |s| ≫ 1/γ and 2/π·atan(γs) ≈ sign(s)")
    if cid in ("T1-12", "T2-9") and f.verdict == NOT_REPRODUCED and d.get("nominal_fails"):
        parts.append("the nominal plant already fails the tracking criterion")
    if cid == "T1-7" and f.verdict == NOT_REPRODUCED and d["max_impact"] > SOFT_SPEED:
        parts.append("a final approach of ≈ 0.002 s alone says nothing: at ~1 rad/s the last 0.002 rad also take ≈ 0.002 s")
    return "; ".join(parts)


# ----------------------------------------------------------------------------
# runs
# ----------------------------------------------------------------------------
def _simulate(sc):
    from gearplay.results.measures import metrics
    from gearplay.sim.run import simulate

    t0 = time.perf_counter()
    r = simulate(sc)
    return r, metrics(r), time.perf_counter() - t0


def corner_plants(contact: str):
    """(label, signs, plant) for the 16 corners J_m, J_l, B_m, B_l x (1 +/- CORNER_REL)."""
    base = paper_table2(contact=contact)
    for signs in itertools.product((-1, 1), repeat=len(CORNER_FIELDS)):
        ch = {f: getattr(base, f) * (1 + s * CORNER_REL) for f, s in zip(CORNER_FIELDS, signs)}
        label = " ".join(f"{sym}{'+' if s > 0 else '−'}" for sym, s in zip(CORNER_SYMBOLS, signs))
        yield label, signs, base.replace(**ch)


def corner_coefficients() -> list[dict]:
    """Max over the corners of |coefficient - nominal| / Table 4 bound, per coefficient."""
    nom = paper_table2()
    b = paper_table4_bounds()
    amp = DisturbanceConfig().amplitude  # the T_L amplitude of the runs
    rows = {"a_c": ("da_c", lambda p: p.a_c), "b_c": ("db_c", lambda p: p.b_c), "a_1": ("da_1", lambda p: p.a_1),
            "a_2": ("da_2", lambda p: p.a_2), "b_b": ("db_b", lambda p: p.b_b)}
    out = []
    plants = [p for _, _, p in corner_plants("rigid")]
    for name, (key, fn) in rows.items():
        dev = max(abs(fn(p) - fn(nom)) for p in plants)
        out.append({"coefficient": name, "nominal": fn(nom), "max_dev": dev, "bound": getattr(b, key), "ratio": dev / getattr(b, key)})
    d_c = max(amp / (p.J * p.gear_ratio) for p in plants)
    d_b = max(amp / p.load_inertia for p in plants)
    out.append({"coefficient": "d (CM)", "nominal": amp / (nom.J * nom.gear_ratio), "max_dev": d_c, "bound": b.d_c, "ratio": d_c / b.d_c})
    out.append({"coefficient": "d (BM)", "nominal": amp / nom.load_inertia, "max_dev": d_b, "bound": b.d_b, "ratio": d_b / b.d_b})
    return out


def run_corners(test: str, variant: str, duration: float) -> list[dict]:
    from gearplay.results.result import SimulationError

    out = []
    contact = variant.split("-")[0]
    for label, signs, plant in corner_plants(contact):
        sc = scenario(test, variant, duration, plant=plant, nominal=paper_table2())
        row = {"label": label, "signs": list(signs)}
        try:
            r, m, _ = _simulate(sc)
        except SimulationError as e:
            row.update(track_ok=False, track_value=None, track_text=f"run failed: {e}", error=str(e))
            out.append(row)
            continue
        f = claim_load_tracks_sine(r, m) if test == "test1" else claim_steps_settle(m)
        unsettled = sum(s["settling_time_2pct"] is None for s in m.get("steps") or [])
        row.update(track_ok=f.verdict == REPRODUCED, track_value=f.value, track_text=f.measured,
                   max_abs_after_5s=m["load_tracking"]["max_abs_after_5s"], rms_after_5s=m["load_tracking"]["rms_after_5s"],
                   peak_torque=m["motor_torque"]["peak_abs"], max_impact_velocity=m["max_impact_velocity"],
                   time_in_backlash=m["time_in_backlash"], unsettled_levels=unsettled)
        out.append(row)
    return out


CORNER_METRICS = (("max_abs_after_5s", "max |θ_l − x3d| (t ≥ 5 s) [rad]"), ("unsettled_levels", "levels not settled"),
                  ("peak_torque", "max |T_m| [N m]"), ("max_impact_velocity", "max impact speed [rad/s]"),
                  ("time_in_backlash", "time in BM [s]"))


def worst_corners(corners: list[dict]) -> dict:
    """{metric: {"label", "value"}}: the corner with the largest value of each metric."""
    out = {}
    for key, _ in CORNER_METRICS:
        vals = [(c[key], c["label"]) for c in corners if c.get(key) is not None]
        if vals:
            v, lab = max(vals)
            out[key] = {"label": "all corners" if len(vals) > 1 and all(x == v for x, _ in vals) else lab, "value": v}
    return out


def run_comparison(duration: float):
    """({test: {kind: (Result, metrics)}}, note) from gearplay.studies.comparison, or (None, why not)."""
    try:
        from gearplay.studies.comparison import compare
    except Exception as e:  # noqa: BLE001 - any failure to import means "not available"
        return None, f"not available in this build (gearplay.studies.comparison: {type(e).__name__}: {e})"
    from gearplay.results.measures import metrics

    out = {}
    for test, ref in TESTS.items():
        sc = Scenario(f"paper-{test}-compare", paper_table2(contact="rigid"),
                      controller=ControllerConfig(sample_rate=SAMPLED_RATE, torque_limit=TORQUE_LIMIT, bounds=paper_table4_bounds()),
                      reference=ref, simulation=SimulationConfig(duration=float(duration)))
        try:
            res = compare(sc, ["hybrid-smc", "pid"])
            out[test] = {k: (r, metrics(r)) for k, r in res.items()}
        except Exception as e:  # noqa: BLE001 - reported, never faked
            return None, f"not available in this build (compare raised {type(e).__name__}: {e})"
    return out, "rigid plant, 10 kHz, |T_m| ≤ 0.4 N m"


# ----------------------------------------------------------------------------
# figures (the paper's Figures 2-14)
# ----------------------------------------------------------------------------
REF = {"color": "k", "ls": "--", "lw": 1.0}
C0, C1, C2, C3 = ({"color": f"C{i}", "lw": 1.1} for i in range(4))


def _load_speed_reference(result) -> np.ndarray:
    from gearplay.model.reference import load_reference, pack

    sc = result.scenario
    R, RT, RV = pack(sc.reference, sc.simulation.initial_state[2])
    lit = sc.controller.reading == "literal"
    return np.array([load_reference(R, RT, RV, float(x), lit)[1] for x in result.t])


def _zoom(result, revs):
    t_end = float(result.t[-1])
    if revs and revs[0] + 0.7 <= t_end:
        return (revs[0] - 0.1, revs[0] + 0.7)
    return (0.0, min(0.8, t_end)) if t_end > 0 else None


def _range(t, ys, z):
    w = (t >= z[0]) & (t <= z[1])
    vals = np.concatenate([y[w] for y in ys]) if w.any() else np.array([])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    pad = 0.1 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 0.1)
    return (lo - pad, hi + pad)


def make_figures(test: str, result, d: str, tag: str) -> list[tuple[str, str]]:
    """Write the paper's figures for one run into directory ``d``; returns [(file, caption)]."""
    from gearplay.results.plot import timeseries_figure

    t = result.t
    N, beta = result.scenario.plant.gear_ratio, result.scenario.plant.backlash
    revs = motion_reversals(result)
    z = _zoom(result, revs)
    side = np.sign(result.x1d - N * result.x3d)
    flank = N * result.theta_l + beta * side
    s, cm = result.sliding, result.controller_mode
    s_cm = np.where(cm == 0, s, np.nan)
    s_bm = np.where(cm == 1, s, np.nan)
    plant_cm = (result.plant_mode != 0).astype(float)
    law_cm = (cm == 0).astype(float)
    out = []

    def fig(name, series, ylabel, caption, **kw):
        timeseries_figure(series, os.path.join(d, name), xlabel="t [s]", ylabel=ylabel, title=f"{caption} — {tag}", **kw)
        out.append((name, caption))

    motor = [(t, result.x1d, r"$x_{1d}$ ($x_d$)", REF), (t, result.theta_m, r"$\theta_m = x_1$", C0)]
    flank_s = (t, flank, r"flank $N\theta_l + \beta\,\mathrm{sgn}$", {"color": "C3", "ls": ":", "lw": 1.2})
    modes = [(t, plant_cm, "plant (1 = CM, 0 = BM)", {"color": "C0", "lw": 2.0}),
             (t, law_cm, "controller law (1 = CM, 0 = BM)", {"color": "C3", "lw": 1.0, "ls": "--"})]
    sliding = [(t, s_cm, r"$s_{cm}$ (CM law)", C0), (t, s_bm, r"$s_{bm}$ (BM law)", C1)]
    torque = [(t, result.torque, r"$T_m$", C2)]
    if test == "test1":
        fig("fig02_load_angle.png", [(t, result.x3d, r"$x_{3d}$", REF), (t, result.theta_l, r"$\theta_l = x_3$", C0)],
            "load angle [rad]", "Fig. 2: desired position x3d and load position θ_l")
        fig("fig03_motor_angle.png", motor, "motor angle [rad]", "Fig. 3: motor angle θ_m and reference x1d", zoom=z)
        fig("fig04_positions.png", motor + [(t, result.x3d, r"$x_{3d}$", {"color": "0.4", "ls": "-.", "lw": 1.0}),
                                            (t, result.theta_l, r"$\theta_l = x_3$", C1), flank_s],
            "angle [rad]", "Fig. 4: x_d = x1d, θ_m, x3d, θ_l (zoom: motor side at the first reversal)", zoom=z,
            zoom_ylim=_range(t, [result.x1d, result.theta_m, flank], z) if z else None)
        fig("fig05_load_speed.png", [(t, _load_speed_reference(result), r"$\dot x_{3d}$", REF), (t, result.omega_l, r"$\omega_l = x_4$", C0)],
            "load speed [rad/s]", "Fig. 5: desired speed ẋ3d and load speed ω_l")
        fig("fig06_sliding.png", sliding, "sliding variable [rad/s]", "Fig. 6: sliding variables s_cm, s_bm", zoom=z)
        fig("fig07_modes.png", modes, "mode", "Fig. 7: BM/CM of the plant and of the controller", step=True, ylim=(-0.15, 1.3))
        fig("fig08_torque.png", torque, "motor torque [N m]", "Fig. 8: control action T_m", zoom=z)
    else:
        fig("fig09_load_angle.png", [(t, result.x3d, r"$x_{3d}$", REF), (t, result.theta_l, r"$\theta_l = x_3$", C0)],
            "load angle [rad]", "Fig. 9: desired position x3d and load position θ_l")
        fig("fig10_positions.png", motor + [(t, result.theta_l, r"$\theta_l = x_3$", C1), flank_s], "angle [rad]",
            "Fig. 10: x_d = x1d, θ_m, θ_l (zoom: motor side at the first reversing step)", zoom=z,
            zoom_ylim=_range(t, [result.theta_m, flank], z) if z else None)
        fig("fig11_motor_angle.png", motor, "motor angle [rad]", "Fig. 11: motor angle θ_m and reference x_d = x1d")
        fig("fig12_sliding.png", sliding, "sliding variable [rad/s]", "Fig. 12: sliding variables s_cm, s_bm", zoom=z)
        fig("fig13_modes.png", modes, "mode", "Fig. 13: BM/CM of the plant and of the controller", step=True, ylim=(-0.15, 1.3))
        fig("fig14_torque.png", torque, "motor torque [N m]", "Fig. 14: control action T_m", zoom=z)
    return out


# ----------------------------------------------------------------------------
# the whole study
# ----------------------------------------------------------------------------
CLAIM_BY_ID = {c.id: c for c in CLAIMS}
WHY_SUMMARY = (_why_bm_stuck, _why_bm_law_in_contact, _why_cm_slow, _why_impacts, _why_rigid)


@dataclass
class Study:
    duration: float
    quick: bool
    runs: dict = field(default_factory=dict)  # (test, variant) -> (Result, metrics, seconds)
    sampled: dict = field(default_factory=dict)  # (test, variant) -> (Result, metrics, seconds) at 10 kHz, atan
    sign: dict = field(default_factory=dict)  # (test, variant) -> (Result, metrics, seconds) at 10 kHz, sign
    corners: dict = field(default_factory=dict)  # (test, variant) -> [corner rows]
    comparison: dict | None = None  # test -> {kind: (Result, metrics)}
    comparison_note: str = ""
    diag: dict = field(default_factory=dict)
    claims: list = field(default_factory=list)
    seconds: float = 0.0


def run_study(duration: float = PAPER_DURATION, quick: bool = False, log=print) -> Study:
    """All simulations and the claims table (no files written)."""
    t0 = time.perf_counter()
    st = Study(duration, quick)
    for test in TESTS:
        for v in VARIANTS:
            st.runs[test, v] = _simulate(scenario(test, v, duration))
            if not quick:
                st.sampled[test, v] = _simulate(scenario(test, v, duration, sample_rate=SAMPLED_RATE))
                st.sign[test, v] = _simulate(scenario(test, v, duration, sample_rate=SAMPLED_RATE, smoothing="sign"))
                st.corners[test, v] = run_corners(test, v, duration)
        log(f"  {test}: {len(VARIANTS)} variants simulated")
    if quick:
        st.comparison, st.comparison_note = None, "skipped (--quick)"
    else:
        st.comparison, st.comparison_note = run_comparison(duration)
    plant = paper_table2()
    for test in TESTS:
        for v in VARIANTS:
            r, m, _ = st.runs[test, v]
            d = diagnose(r, m)
            track = claim_load_tracks_sine(r, m) if test == "test1" else claim_steps_settle(m)
            d["nominal_fails"] = track.verdict != REPRODUCED
            st.diag[test, v] = d
            found = evaluate_claims(test, r, m, sampled=st.sampled.get((test, v)), sign=st.sign.get((test, v)),
                                    corners=st.corners.get((test, v)), nominal_ok=not d["nominal_fails"])
            for cid, f in found.items():
                st.claims.append(_row(cid, "paper-smc", v, f, explain(cid, f, d, plant.motor_inertia, plant.backlash)))
        for kind, (r, m) in (st.comparison or {}).get(test, {}).items():
            for cid, f in evaluate_claims(test, r, m, smc=False).items():
                st.claims.append(_row(cid, kind, "rigid (10 kHz, |T_m| ≤ 0.4)", f, ""))
    order = {c.id: i for i, c in enumerate(CLAIMS)}
    st.claims.sort(key=lambda row: order[row["id"]])  # stable: variants stay in run order
    st.seconds = time.perf_counter() - t0
    return st


def _row(cid, controller, variant, f: Finding, why: str) -> dict:
    c = CLAIM_BY_ID[cid]
    return {"id": cid, "test": c.test, "source": c.source, "claim": c.text, "criterion": c.criterion,
            "controller": controller, "variant": variant, "measured": f.measured, "verdict": f.verdict,
            "value": _json_num(f.value), "explanation": why}


def _json_num(x):
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _settings(st: Study) -> dict:
    from dataclasses import asdict

    sc = scenario("test1", VARIANTS[0], st.duration)
    return {
        "duration": st.duration, "quick": st.quick, "plant_table2": asdict(paper_table2()),
        "bounds_table4": asdict(paper_table4_bounds()),
        "controller": {"lambda_cm": sc.controller.lambda_cm, "lambda_bm": sc.controller.lambda_bm, "gamma": sc.controller.gamma,
                       "smoothing": sc.controller.smoothing, "gains": sc.controller.gains, "sample_rate": 0.0},
        "disturbance": asdict(sc.disturbance), "simulation": asdict(sc.simulation),
        "references": {k: asdict(v) for k, v in TESTS.items()}, "variants": list(VARIANTS),
        "criteria": {"track_fraction": TRACK_FRACTION, "layer": LAYER, "layer_min": LAYER_MIN, "motor_skip_s": MOTOR_SKIP, "step_band": STEP_BAND,
                     "value_tol": VALUE_TOL, "soft_speed": SOFT_SPEED, "approach_fraction": APPROACH_FRACTION,
                     "refollow_limit_s": REFOLLOW_LIMIT, "torque_limit": TORQUE_LIMIT, "s_tol": S_TOL,
                     "s_fraction": S_FRACTION, "mode_mismatch": MODE_MISMATCH, "chatter_ratio": CHATTER_RATIO,
                     "window_s": WINDOW, "corner_rel": CORNER_REL, "sampled_rate": SAMPLED_RATE},
    }


def _sampled_rows(st: Study) -> list[dict]:
    rows = []
    for (test, v), (rs, ms, secs) in st.sampled.items():
        r, m, secs_c = st.runs[test, v]
        n = min(r.t.size, rs.t.size)
        rows.append({"test": test, "variant": v, "max_dtheta_l": float(np.max(np.abs(r.theta_l[:n] - rs.theta_l[:n]))),
                     "max_dtheta_m": float(np.max(np.abs(r.theta_m[:n] - rs.theta_m[:n]))),
                     "max_err_cont": m["load_tracking"]["max_abs_after_5s"], "max_err_sampled": ms["load_tracking"]["max_abs_after_5s"],
                     "peak_cont": m["motor_torque"]["peak_abs"], "peak_sampled": ms["motor_torque"]["peak_abs"],
                     "impacts_cont": m["n_impacts"], "impacts_sampled": ms["n_impacts"],
                     "vmax_cont": m["max_impact_velocity"], "vmax_sampled": ms["max_impact_velocity"],
                     "seconds_cont": secs_c, "seconds_sampled": secs})
    return rows


def _brief(m: dict) -> dict:
    """Metrics without the per-interval and per-impact lists (their counts stay)."""
    out = {k: v for k, v in m.items() if k not in ("backlash_intervals", "impacts")}
    out["n_backlash_intervals"] = len(m["backlash_intervals"])
    return out


def study_json(st: Study) -> dict:
    out = {"settings": _settings(st), "runs": {}, "checks": {}, "claims": st.claims, "wall_time_s": st.seconds}
    for (test, v), (_, m, secs) in st.runs.items():
        out["runs"].setdefault(test, {})[v] = dict(m, wall_time_s=secs)
    ch = out["checks"]
    ch["sampled_10kHz"] = {f"{r['test']}/{r['variant']}": r for r in _sampled_rows(st)}
    ch["sign_10kHz"] = {f"{t}/{v}": _brief(m) for (t, v), (_, m, _s) in st.sign.items()}
    ch["corners"] = {f"{t}/{v}": {"corners": c, "worst": worst_corners(c)} for (t, v), c in st.corners.items()}
    ch["corner_coefficients"] = corner_coefficients()
    ch["comparison"] = {"available": st.comparison is not None, "note": st.comparison_note,
                        "runs": {f"{t}/{k}": _brief(m) for t, kinds in (st.comparison or {}).items() for k, (_, m) in kinds.items()}}
    return out


# ----------------------------------------------------------------------------
# report
# ----------------------------------------------------------------------------
def _count(rows, **match):
    sel = [r for r in rows if all(r[k] == v for k, v in match.items())]
    return {v: sum(r["verdict"] == v for r in sel) for v in VERDICTS}


def build_report(st: Study, figures: dict, root: str):
    """The report :class:`~gearplay.apps.paper.report.Document`; ``figures``: (test, variant) -> [(file, caption)]."""
    from gearplay import __version__
    from gearplay.apps.paper.report import Document

    doc = Document("gearplay paper: reproduction of section 5 of Mohammed, Al-Samarraie & Jaber (2022)")
    doc.paragraph(f"Generated by `gearplay paper` (gearplay {__version__}) in {st.seconds:.1f} s: Tests 1 and 2 over "
                  f"{st.duration:g} s" + (" (shortened with --duration; the paper runs 100 s)" if st.duration != PAPER_DURATION else "")
                  + (", **--quick**: no 10 kHz, sign or corner runs" if st.quick else "") + ". "
                  "Paper: A. M. Mohammed, S. A. Al-Samarraie, A. A. Jaber, \"Design of a Robust Controller for a Gearbox "
                  "Connected Two-Mass System Based on a Hybrid Model\", FME Transactions 50 (2022), doi 10.5937/fme2201079M. "
                  "Erratum IDs (E1…E21) refer to `docs/errata.md`.")

    doc.heading("Summary", 2)
    rows = []
    for v in VARIANTS:
        for test in TESTS:
            c = _count(st.claims, controller="paper-smc", variant=v, test=test)
            rows.append([v, test, c[REPRODUCED], c[NOT_REPRODUCED], c[NOT_MEASURABLE]])
    for test, kinds in (st.comparison or {}).items():
        for k in kinds:
            c = _count(st.claims, controller=k, test=test)
            rows.append([f"{k} (rigid)", test, c[REPRODUCED], c[NOT_REPRODUCED], c[NOT_MEASURABLE]])
    doc.table(["variant", "test", REPRODUCED, NOT_REPRODUCED, NOT_MEASURABLE], rows)
    doc.paragraph("What the runs show, per variant (measured in these runs):")
    items = []
    for v in VARIANTS:
        for test in TESTS:
            d = st.diag[test, v]
            whys = [w for w in (fn(d) for fn in WHY_SUMMARY) if w]
            fc = d["first"]
            head = (f"**{test} / {v}**: first contact "
                    + (f"at t = {fc['first_contact']:.4g} s" if fc["first_contact"] is not None else "never")
                    + f", {d['n_impacts']} impact(s) up to {d['max_impact']:.3g} rad/s, {100 * (d['backlash_fraction'] or 0):.0f} % of the run in BM")
            items.append(head + (": " + "; ".join(whys) if whys else ""))
    doc.bullets(items)

    doc.heading("Set-up", 2)
    p = paper_table2()
    b = paper_table4_bounds()
    doc.bullets([
        f"Plant (Table 2): β = {p.backlash:g} rad, N = {p.gear_ratio:g}, J_m = {p.motor_inertia:g} kg m², J_l = {p.load_inertia:g} kg m², "
        f"B_m = {p.motor_damping:g}, B_l = {p.load_damping:g} N m s/rad, plastic impacts (e = 0); contact model `paper` "
        "(section 3.3 read as the plant's rule, the coupling may pull, E4b) or `rigid` (teeth cannot pull).",
        "Controller (Table 3): λ_cm = λ_bm = 25, γ = 100, atan smoothing (eq 39), gains as printed in section 5 (`gains = \"paper\"`, E8) with "
        f"the Table 4 bounds |Δa_c| < {b.da_c:g}, |Δb_c| < {b.db_c:g}, |d| < {b.d_c:g}; |Δa_1| < {b.da_1:g}, |Δa_2| < {b.da_2:g}, "
        f"|Δb_b| < {b.db_b:g}, |d| < {b.d_b:g} (E9, E10). Continuous-time control (`sample_rate = 0`, the paper's MATLAB setting).",
        "Readings: `literal` = Table 4's positive a's (E1), the supervisor with θ_m > 0 (E4), x1d with sign(ẋ3d) / sign(x3d) (E5, E6), "
        "eq 33 with −λ_bm e_bm (E7); `corrected` = signed a's, θ̇_m > 0, sign of the motion direction, −λ_bm ė_bm.",
        "Test 1: x3d = 2 sin(2πt/50); Test 2: x3d = 1, −2, 0.5, −1.5, −0.75 rad switching at 15, 35, 55, 75 s. "
        "T_L = 0.00035 sin(2πt/50) N m; zero initial state; output every 1 ms; DOPRI5 rtol 1e-9, atol 1e-11, mode events located exactly.",
        "Checks: the same runs with the controller sampled at 10 kHz (zero-order hold); atan vs sign(·) at 10 kHz; the true plant at the 16 corners "
        f"J_m, J_l, B_m, B_l × (1 ± {CORNER_REL:g}) with the controller's model at Table 2.",
    ])

    doc.heading("Criteria", 2)
    doc.paragraph("Every quantitative or checkable statement of section 5 (and the section 4 design aim of a soft landing), with the "
                  "numeric criterion used here. Values the paper quotes are compared at ±10 %, bounds as bounds. A reversal is a zero "
                  "of ẋ3d (Test 1) or a step that reverses the direction of motion (Test 2, all four steps).")
    doc.table(["ID", "source", "claim", "criterion"], [[c.id, c.source, c.text, c.criterion] for c in CLAIMS])

    for test, title in (("test1", "Claims table: Test 1 (sine)"), ("test2", "Claims table: Test 2 (steps)")):
        doc.heading(title, 2)
        doc.table(["ID", "claim", "controller", "variant", "measured", "verdict", "explanation"],
                  [[r["id"], f"{r['claim']} ({r['source']})", r["controller"], r["variant"], r["measured"], r["verdict"], r["explanation"]]
                   for r in st.claims if r["test"] == test])

    doc.heading("Controllers for the physical plant (gearplay.studies.comparison)", 2)
    if st.comparison is None:
        doc.paragraph(f"`hybrid-smc` / `pid` rows: {st.comparison_note}.")
    else:
        doc.paragraph(f"The `hybrid-smc` and `pid` rows of the claims tables come from `gearplay.studies.comparison` ({st.comparison_note}). "
                      "Claims about the paper's SMC internals (sliding variables, law switching, smoothing, corners) are not evaluated for them.")

    doc.heading("Robustness: 16 corners", 2)
    if not st.corners:
        doc.paragraph("Skipped (--quick).")
    else:
        doc.paragraph(f"±{100 * CORNER_REL:g} % on J_m, J_l, B_m, B_l is the largest equal box whose model coefficients stay inside Table 4's "
                      "bounds (b = 1/J within [0.83, 1.25] b_n, a = B/J within [0.67, 1.5] a_n). Largest deviation over the corners, "
                      "relative to the Table 4 bound (the disturbance rows: the T_L amplitude mapped through each corner's inertias):")
        cc = corner_coefficients()
        doc.table(["coefficient", "nominal", "max deviation", "Table 4 bound", "ratio"],
                  [[c["coefficient"], c["nominal"], c["max_dev"], c["bound"], f"{c['ratio']:.5f}"] for c in cc])
        edge = [c["coefficient"] for c in cc if c["ratio"] > 0.999]
        if edge:
            doc.paragraph(f"{', '.join(edge)} reach the bound at the corners (B/J = 1.2/0.8 = 1.5 × nominal); a ratio slightly "
                          "above 1 comes from Table 4's rounding of 50 % of the nominal value (e.g. 0.5 × 0.0424242 printed as 0.02121).")
        rows = []
        for (test, v), cs in st.corners.items():
            w = worst_corners(cs)
            n_ok = sum(c["track_ok"] for c in cs)
            cells = [f"{_fmt(w[k]['value'])} ({w[k]['label']})" if k in w else "n/a"
                     for k, _ in CORNER_METRICS if not (test == "test1" and k == "unsettled_levels")]
            if test == "test1":
                cells.insert(1, "–")
            rows.append([test, v, f"{n_ok}/{len(cs)}"] + cells)
        doc.paragraph("Worst corner per metric (value and corner; + = ×1.2, − = ×0.8). All variants are run, including those "
                      "that do not track at the nominal plant, so that the table shows how far each one is from the criterion.")
        doc.table(["test", "variant", "tracking met"] + [lab for _, lab in CORNER_METRICS], rows)

    doc.heading("Chattering: atan vs sign (10 kHz)", 2)
    if not st.sign:
        doc.paragraph("Skipped (--quick).")
    else:
        doc.paragraph("The same run with sign(·) in place of 2/π·atan(γs), both sampled at 10 kHz (the discontinuous law has no "
                      "classical solution in continuous time). Chattering index: the torque's total variation Σ|ΔT_m| over the 1 ms samples.")
        rows = []
        for (test, v), (rs, ms, _) in st.sign.items():
            ra, ma, _ = st.sampled[test, v]
            tv_a, tv_s = ma["motor_torque"]["total_variation"], ms["motor_torque"]["total_variation"]
            inside = float(np.mean(np.abs(ra.scenario.controller.gamma * ra.sliding) < LAYER))
            rows.append([test, v, tv_a, tv_s, tv_a / tv_s if tv_s else None, f"{100 * inside:.2f} %"])
        doc.table(["test", "variant", "TV atan [N m]", "TV sign [N m]", "ratio", f"samples with |γs| < {LAYER:g}"], rows)

    doc.heading("Continuous vs sampled control (10 kHz)", 2)
    if not st.sampled:
        doc.paragraph("Skipped (--quick).")
    else:
        doc.paragraph("Every variant rerun with the controller sampled at 10 kHz (zero-order hold). Differences on the common 1 ms output grid.")
        doc.table(["test", "variant", "max |Δθ_l| [rad]", "max |Δθ_m| [rad]", "max err t≥5 s cont / 10 kHz [rad]",
                   "peak |T_m| cont / 10 kHz [N m]", "impacts cont / 10 kHz", "max impact speed cont / 10 kHz [rad/s]"],
                  [[r["test"], r["variant"], r["max_dtheta_l"], r["max_dtheta_m"],
                    f"{_fmt(r['max_err_cont'])} / {_fmt(r['max_err_sampled'])}", f"{_fmt(r['peak_cont'])} / {_fmt(r['peak_sampled'])}",
                    f"{r['impacts_cont']} / {r['impacts_sampled']}", f"{_fmt(r['vmax_cont'])} / {_fmt(r['vmax_sampled'])}"]
                   for r in _sampled_rows(st)])

    doc.heading("Figures", 2)
    doc.paragraph("The paper's Figures 2–8 (Test 1) and 9–14 (Test 2), same quantities and axes, one set per variant; the zoom "
                  "insets show the first reversal (Test 1: t = 12.4–13.2 s; Test 2: the step at 15 s) where the run is long enough, "
                  "else the start. Fig. 4/10 add the flank N θ_l + β·sgn the motor must reach (dotted).")
    for (test, v), figs in figures.items():
        doc.group(f"{test} / {v}")
        for name, cap in figs:
            doc.figure(os.path.join(root, test, v, name), f"{test}/{v}/{name}", cap)
        doc.end_group()

    doc.heading("Files", 2)
    doc.code("\n".join([
        "report.md, report.html   this report (the HTML embeds the figures)",
        "metrics.json             settings, runs[test][variant] = gearplay.metrics, checks (sampled_10kHz, sign_10kHz, corners, comparison), claims",
        "test1/<variant>/         trajectory.csv, events.csv, metrics.json, fig02_load_angle.png … fig08_torque.png",
        "test2/<variant>/         trajectory.csv, events.csv, metrics.json, fig09_load_angle.png … fig14_torque.png",
        f"variants: {', '.join(VARIANTS)}",
    ]))
    return doc


# ----------------------------------------------------------------------------
# files and CLI entry
# ----------------------------------------------------------------------------
OUTPUT_NAMES = ("test1", "test2", "metrics.json", "report.md", "report.html")


def write_outputs(st: Study, root: str) -> None:
    """Write every output of the study into directory ``root`` (normally a temporary one)."""
    figures = {}
    for (test, v), (r, m, _) in st.runs.items():
        d = os.path.join(root, test, v)
        os.makedirs(d, exist_ok=True)
        r.to_csv(os.path.join(d, "trajectory.csv"))
        r.events_to_csv(os.path.join(d, "events.csv"))
        with open(os.path.join(d, "metrics.json"), "w") as fh:
            json.dump(m, fh, indent=1, allow_nan=False)
        figures[test, v] = make_figures(test, r, d, f"{test}, {v}")
    with open(os.path.join(root, "metrics.json"), "w") as fh:
        json.dump(study_json(st), fh, indent=1, allow_nan=False)
    doc = build_report(st, figures, root)
    with open(os.path.join(root, "report.md"), "w", encoding="utf-8") as fh:
        fh.write(doc.to_markdown())
    with open(os.path.join(root, "report.html"), "w", encoding="utf-8") as fh:
        fh.write(doc.to_html())


def _install(tmp: str, out: str) -> None:
    """Move each output from ``tmp`` into ``out`` with a rename (other files in ``out`` stay)."""
    for name in OUTPUT_NAMES:
        src, dst = os.path.join(tmp, name), os.path.join(out, name)
        if os.path.isdir(src) and os.path.lexists(dst):
            old = os.path.join(tmp, f".old-{name}")
            os.rename(dst, old)
            os.rename(src, dst)
            shutil.rmtree(old) if os.path.isdir(old) else os.remove(old)
        else:
            os.replace(src, dst)


def main(args) -> int:
    """``gearplay paper``: ``args.out`` (directory), ``args.duration`` (s or None = 100), ``args.quick``."""
    out = os.path.abspath(os.fspath(args.out))
    duration = PAPER_DURATION if getattr(args, "duration", None) is None else float(args.duration)
    quick = bool(getattr(args, "quick", False))
    if not (math.isfinite(duration) and duration > 0):
        print(f"gearplay paper: --duration must be > 0, got {duration}", file=sys.stderr)
        return 2
    os.makedirs(out, exist_ok=True)
    tmp = os.path.join(out, f".paper-tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    os.mkdir(tmp)
    print(f"gearplay paper: Tests 1 and 2, {len(VARIANTS)} variants, {duration:g} s" + (" (--quick)" if quick else ""))
    try:
        st = run_study(duration, quick)
        write_outputs(st, tmp)
        _install(tmp, out)
    except Exception as e:  # noqa: BLE001 - reported with a non-zero status; nothing half-written is left
        from gearplay.results.result import SimulationError

        if not isinstance(e, SimulationError):
            raise
        print(f"gearplay paper: {e}", file=sys.stderr)
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    c = _count(st.claims)
    print(f"  claims: {c[REPRODUCED]} reproduced, {c[NOT_REPRODUCED]} not reproduced, {c[NOT_MEASURABLE]} not measurable")
    print(f"  report:  {os.path.join(out, 'report.html')} (and report.md)")
    print(f"  metrics: {os.path.join(out, 'metrics.json')}")
    print(f"  runs:    {os.path.join(out, 'test1')}/<variant>/, {os.path.join(out, 'test2')}/<variant>/ "
          f"(trajectory.csv, events.csv, metrics.json, figures); variants: {', '.join(VARIANTS)}")
    return 0


def _parser():
    import argparse

    p = argparse.ArgumentParser(prog="gearplay paper", description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="output directory (created; unrelated files in it are kept)")
    p.add_argument("--duration", type=float, default=None, help="run length [s] (default: the paper's 100 s)")
    p.add_argument("--quick", action="store_true", help="skip the 10 kHz, sign and corner runs")
    return p


if __name__ == "__main__":  # python -m gearplay.apps.paper.study --out DIR
    sys.exit(main(_parser().parse_args()))
