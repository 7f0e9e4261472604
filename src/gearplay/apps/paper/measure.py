"""Measurements on a :class:`~gearplay.results.result.Result` for the claims table.

Pure functions of a Result (and its events): the reference's motion
reversals, the plant's own flank changes (departure from one flank, contact
on the other), the first closing of the gap from a start in backlash, and
how well the sliding variable is held at zero. They can be tested on crafted results.

Notes
-----
The gap is delta = theta_m - N theta_l (motor side); the plant is in contact
on flank sigma = +/-1 when delta = sigma beta. The reference flank is
sgn(x1d - N x3d) (x1d = N x3d + beta sgn(.), eqs 5-6 of the paper).
"""

from __future__ import annotations

import numpy as np

from gearplay.apps.paper.criteria import APPROACH_FRACTION, PRE, S_TOL, TRANSIENT, WINDOW

__all__ = ["sgn", "true_runs", "motion_reversals", "reversal_windows", "approach_time", "flank_changes",
           "reversals_without_change", "first_closure", "sliding_check"]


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


def flank_changes(result) -> dict:
    """The plant's own flank changes: departure from flank s, then contact on flank -s.

    Read from the run's events (``result.events``): a *separation* from
    flank s starts a backlash episode; the next *contact* ends it, a flank
    change if it is on -s, a *lift-off* if it is on s again. Impacts in
    between (held or not) belong to the episode. A ``flank-change`` event
    (beta = 0: the contact jumps from one flank to the other) is a flank
    change of zero duration. The start of the run in backlash (no flank
    left) is the first closure (:func:`first_closure`), not a flank change.

    Returns
    -------
    dict
        ``changes``: list of dicts, one per flank change, in time order:
        ``old_side`` (s), ``new_side`` (-s), ``departure`` and ``arrival``
        [s], ``duration`` = arrival - departure (the backlash interval),
        ``impact_speed`` = max |v_rel| [rad/s, motor side] over the impacts
        of the episode (0 for a grazing contact), ``unheld_impacts`` (impacts
        not followed by contact at the same instant), ``approach_time`` =
        time within APPROACH_FRACTION x 2 beta of the new flank before the
        arrival (:func:`approach_time`);
        ``lift_offs``: number of episodes that end on the flank they left;
        ``open``: the episode still running at the end of the run (dict with
        ``old_side``, ``departure``), or None.

    Notes
    -----
    These are defined on the plant alone, so they measure every controller
    the same way, whether it changes flank at a reversal of x3d (the
    paper's x1d = N x3d + beta sgn(.), eq 6) or wherever its gear torque
    changes sign.
    """
    beta = result.scenario.plant.backlash
    ev = result.events
    contact_times = {(round(e["time"], 9), e["side"]) for e in ev if e["type"] == "contact"}
    changes, lift_offs = [], 0
    dep, old, imps = None, 0, []
    for e in ev:
        typ, side, te = e["type"], int(e["side"]), float(e["time"])
        if typ == "separation":
            dep, old, imps = te, side, []
        elif typ == "impact":
            if dep is not None:
                imps.append(e)
        elif typ == "flank-change":
            changes.append({"old_side": -side, "new_side": side, "departure": te, "arrival": te, "duration": 0.0,
                            "impact_speed": 0.0, "unheld_impacts": 0, "approach_time": 0.0})
            dep, old, imps = None, 0, []
        elif typ == "contact" and dep is not None:
            if side == -old:
                changes.append({
                    "old_side": old, "new_side": side, "departure": dep, "arrival": te, "duration": te - dep,
                    "impact_speed": max((abs(i["relative_velocity"]) for i in imps), default=0.0),
                    "unheld_impacts": sum((round(i["time"], 9), int(i["side"])) not in contact_times for i in imps),
                    "approach_time": approach_time(result, dep, te, side * beta, 2 * beta)})
            else:
                lift_offs += 1
            dep, old, imps = None, 0, []
    still = {"old_side": old, "departure": dep} if dep is not None else None
    return {"changes": changes, "lift_offs": lift_offs, "open": still}


def reversals_without_change(result, revs, changes) -> list[tuple[float, str]]:
    """The reversals of x3d with no flank change departing in (t_r - PRE, t_r + WINDOW] (before the next reversal).

    Returns
    -------
    list of (t_r, note)
        ``note`` is " — x1d keeps the old flank" (with the literal reading's
        cause, sign(x3d), E6) when sgn(x1d - N x3d) is the same just before
        and just after t_r, else "".
    """
    t = result.t
    N = result.scenario.plant.gear_ratio
    deps = [c["departure"] for c in changes]
    out = []
    for t_r, t_stop in zip(revs, reversal_windows(result, revs)):
        if any(t_r - PRE < d <= t_stop for d in deps):
            continue
        k = max(int(np.searchsorted(t, t_r - PRE, side="right")) - 1, 0)
        k2 = min(int(np.searchsorted(t, t_r, side="right")), t.size - 1)
        keeps = sgn(result.x1d[k] - N * result.x3d[k]) == sgn(result.x1d[k2] - N * result.x3d[k2])
        note = ""
        if keeps:
            note = " — x1d keeps the old flank" + (" (sign(x3d), E6)" if result.scenario.controller.reading == "literal" else "")
        out.append((float(t_r), note))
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
