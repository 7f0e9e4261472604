"""Why a claim is not reproduced: quantities measured on the run, turned into short prose.

:func:`diagnose` collects the quantities that explain a run's behaviour
(reaching phases of the sliding laws, the law running in the wrong mode,
impacts, separations of the rigid plant, the torque peak); the ``_why_*``
functions each turn one of them into a sentence, or None when it does not
apply; :func:`explain` picks the sentences for one claim's finding.

Notes
-----
Reaching-phase estimates: with s' = -k phi(s) and |phi| <= 1, |s| falls at
most at rate k, so it needs at least |s(0)| / k. The switching gains are
those of the paper's design (eqs 27 and 38 with the Table 4 bounds):
k_b = |da_1| |omega_m| + N (|da_2| |omega_l| + |d_b|) in BM and
k_c = |da_c| |omega_m| + |d_c| in CM. The literal eq 33 (E7) closes the gap
with e'' = -lambda e - k phi(s), an undamped oscillator of angular frequency
sqrt(lambda): it crosses a gap e0 in pi / (2 sqrt(lambda)) and lands at
sqrt(lambda) |e0|.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay.apps.paper.criteria import (
    LAYER,
    NOT_MEASURABLE,
    NOT_REPRODUCED,
    REPRODUCED,
    S_TOL,
    SOFT_SPEED,
    T1_RECONTACT,
    T2_FIRST_GAP,
    T2_GAP,
    Finding,
)
from gearplay.apps.paper.measure import first_closure, motion_reversals, sgn, true_runs
from gearplay.model.config import resolved_bounds

__all__ = ["diagnose", "explain", "WHY_SUMMARY"]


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
    side_end = sgn(result.x1d[-1] - N * result.x3d[-1])
    d["gap_left"] = float(abs(side_end * beta - result.gap[-1])) if int(pm[-1]) == 0 else 0.0
    cml = cm == 0
    if cml.any():
        kc = b.da_c * np.abs(x2[cml]) + b.d_c
        ms = float(np.median(np.abs(s[cml])))
        mk = float(np.median(kc))
        d["cm_reach"] = {"s": ms, "k": mk, "t_est": ms / mk if mk > 0 else math.inf, "lam": c.lambda_cm,
                         "model_error": 2 * abs(nom.a_c) if c.reading == "literal" else 0.0,
                         "omega": float(np.median(np.abs(x2[cml])))}
    runs = [r for r in true_runs((pm != 0) & (cm == 1), t) if r[1] - r[0] >= 0.5]
    if runs:
        k = int(np.searchsorted(t, runs[0][0]))
        d["bm_law_in_contact"] = {"first": runs[0][0], "total": sum(e - a for a, e in runs),
                                  "flank": int(pm[k]), "theta_m": float(result.theta_m[k])}
    runs = [r for r in true_runs((pm == 0) & (cm == 0), t) if r[1] - r[0] >= 0.5]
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


def never_lost_tracking(cid: str, f: Finding) -> str | None:
    """T1-4 met only because the load stayed within the tracking band through every flank change (else None)."""
    n = f.detail.get("flank_changes")
    if cid != "T1-4" or f.verdict != REPRODUCED or not n or f.detail.get("never_lost_tracking") != n:
        return None
    return ("met because the load never lost tracking: |θ_l − x3d| stayed within the band through every flank change, "
            "so the re-follow times are the times to re-contact")


def explain(cid: str, f: Finding, d: dict | None, J_m: float = 0.02, beta: float = 0.1) -> str:
    """A short explanation grounded in the run's diagnosis ``d`` (None: only the finding)."""
    never = never_lost_tracking(cid, f)
    if d is None:
        return never or ""
    parts = [never] if never else []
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


WHY_SUMMARY = (_why_bm_stuck, _why_bm_law_in_contact, _why_cm_slow, _why_impacts, _why_rigid)
