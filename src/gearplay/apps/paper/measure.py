"""Measurements on a :class:`~gearplay.results.result.Result` for the claims table.

Pure functions of a Result (and its events): the reference's motion
reversals, the plant's traversal of the gap after a reversal, the first
closing of the gap from a start in backlash, and how well the sliding
variable is held at zero. They can be tested on crafted results.

Notes
-----
The gap is delta = theta_m - N theta_l (motor side); the plant is in contact
on flank sigma = +/-1 when delta = sigma beta. The reference flank is
sgn(x1d - N x3d) (x1d = N x3d + beta sgn(.), eqs 5-6 of the paper).
"""

from __future__ import annotations

import numpy as np

from gearplay.apps.paper.criteria import APPROACH_FRACTION, PRE, S_TOL, TRANSIENT, WINDOW

__all__ = ["sgn", "true_runs", "motion_reversals", "reversal_windows", "approach_time", "traversal", "first_closure",
           "sliding_check"]


def sgn(v: float) -> int:
    """The sign of ``v`` as -1, 0 or 1."""
    return 1 if v > 0 else (-1 if v < 0 else 0)


def true_runs(mask: np.ndarray, t: np.ndarray) -> list[tuple[float, float]]:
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
        d = sgn(float(v) - prev)
        if d != 0:
            if last_dir != 0 and d != last_dir and 0 < ts < t_end:
                out.append(ts)
            last_dir = d
        prev = float(v)
    return out


def reversal_windows(result, revs):
    """The end of the search window after each reversal [s]: min(t_r + WINDOW, next reversal, end of run)."""
    t_end = float(result.t[-1])
    return [min(r + WINDOW, revs[i + 1] if i + 1 < len(revs) else t_end, t_end) for i, r in enumerate(revs)]


def approach_time(result, t0: float, ta: float, flank: float, gap_size: float):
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
    out["reference_flank_changes"] = sgn(result.x1d[k] - N * result.x3d[k]) != sgn(result.x1d[k2] - N * result.x3d[k2])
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
    out["approach_time"] = approach_time(result, out["departure"], ta, -old * beta, 2 * beta)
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

    ``delta0`` = delta(0); ``to_plus`` / ``to_minus``: its distance to the
    +beta and -beta flanks (beta -/+ delta0); ``side``: the flank the plant
    closes first (the side of its first contact, else of its first impact,
    else the reference flank sgn(x1d - N x3d) at t0; 0 if none of them
    exists); ``gap``: distance from delta(0) to that flank (the nearer flank
    when ``side`` = 0). ``arrival``: first impact/contact event;
    ``first_contact``: first *contact* event (the plant in contact mode);
    ``duration`` = first_contact - t0; ``approach_time`` before the first
    contact.

    Notes
    -----
    The flank is taken from the plant's own events so that a controller
    whose x1d carries no flank offset (x1d = N x3d, e.g. ``pid``) is
    measured against the gap it really closes: from rest, delta(0) = 0 and
    the gap is beta to either flank.
    """
    t = result.t
    beta = result.scenario.plant.backlash
    N = result.scenario.plant.gear_ratio
    ev = result.events
    delta0 = float(result.gap[0])
    arr = next((e for e in ev if e["type"] in ("impact", "contact")), None)
    con = next((e for e in ev if e["type"] == "contact"), None)
    side = int(con["side"]) if con is not None else (int(arr["side"]) if arr is not None else sgn(result.x1d[0] - N * result.x3d[0]))
    gap = float(abs(side * beta - delta0)) if side != 0 else float(beta - abs(delta0))
    out = {"starts_in_backlash": int(result.plant_mode[0]) == 0, "delta0": delta0, "to_plus": float(beta - delta0),
           "to_minus": float(beta + delta0), "gap": gap, "side": side, "arrival": None, "arrival_speed": None,
           "first_contact": None, "duration": None, "approach_time": None}
    if arr is not None:
        out["arrival"] = float(arr["time"])
        out["arrival_speed"] = max((abs(e["relative_velocity"]) for e in ev if e["type"] == "impact" and abs(e["time"] - arr["time"]) <= 1e-9), default=0.0)
    if con is not None:
        tc = float(con["time"])
        out["first_contact"] = tc
        out["duration"] = tc - float(t[0])
        out["approach_time"] = approach_time(result, float(t[0]), tc, con["side"] * beta, out["gap"] or beta)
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
