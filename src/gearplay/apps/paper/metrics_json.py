"""The content of the study's ``metrics.json``: settings, runs, checks and the claims table.

Everything here is JSON-ready data built from a :class:`~gearplay.apps.paper.runs.Study`
(serialised with :func:`gearplay.textio.json_dumps`).
"""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from gearplay.apps.paper import criteria as C
from gearplay.apps.paper.runs import Study, worst_corners
from gearplay.apps.paper.scenarios import CORNER_REL, SAMPLED_RATE, TESTS, VARIANTS, corner_coefficients, scenario
from gearplay.model.params import paper_table2, paper_table4_bounds

__all__ = ["sampled_rows", "brief", "study_json"]


def _settings(st: Study) -> dict:
    """The study's set-up: duration, Table 2 / Table 4, controller, disturbance, references, criteria."""
    sc = scenario("test1", VARIANTS[0], st.duration)
    return {
        "duration": st.duration, "quick": st.quick, "plant_table2": asdict(paper_table2()),
        "bounds_table4": asdict(paper_table4_bounds()),
        "controller": {"lambda_cm": sc.controller.lambda_cm, "lambda_bm": sc.controller.lambda_bm, "gamma": sc.controller.gamma,
                       "smoothing": sc.controller.smoothing, "gains": sc.controller.gains, "sample_rate": 0.0},
        "disturbance": asdict(sc.disturbance), "simulation": asdict(sc.simulation),
        "references": {k: asdict(v) for k, v in TESTS.items()}, "variants": list(VARIANTS),
        "criteria": {"track_fraction": C.TRACK_FRACTION, "layer": C.LAYER, "layer_min": C.LAYER_MIN, "motor_skip_s": C.MOTOR_SKIP, "step_band": C.STEP_BAND,
                     "value_tol": C.VALUE_TOL, "soft_speed": C.SOFT_SPEED, "approach_fraction": C.APPROACH_FRACTION,
                     "refollow_limit_s": C.REFOLLOW_LIMIT, "torque_limit": C.TORQUE_LIMIT, "s_tol": C.S_TOL,
                     "s_fraction": C.S_FRACTION, "mode_mismatch": C.MODE_MISMATCH, "chatter_ratio": C.CHATTER_RATIO,
                     "window_s": C.WINDOW, "corner_rel": CORNER_REL, "sampled_rate": SAMPLED_RATE},
    }


def sampled_rows(st: Study) -> list[dict]:
    """Continuous vs 10 kHz control per (test, variant): max differences on the common 1 ms grid and key metrics."""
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


def brief(m: dict) -> dict:
    """Metrics without the per-interval and per-impact lists (their counts stay)."""
    out = {k: v for k, v in m.items() if k not in ("backlash_intervals", "impacts")}
    out["n_backlash_intervals"] = len(m["backlash_intervals"])
    return out


def study_json(st: Study) -> dict:
    """``metrics.json``: settings, runs[test][variant] = metrics, checks (sampled, sign, corners, comparison), claims."""
    out = {"settings": _settings(st), "runs": {}, "checks": {}, "claims": st.claims, "wall_time_s": st.seconds}
    for (test, v), (_, m, secs) in st.runs.items():
        out["runs"].setdefault(test, {})[v] = dict(m, wall_time_s=secs)
    ch = out["checks"]
    ch["sampled_10kHz"] = {f"{r['test']}/{r['variant']}": r for r in sampled_rows(st)}
    ch["sign_10kHz"] = {f"{t}/{v}": brief(m) for (t, v), (_, m, _s) in st.sign.items()}
    ch["corners"] = {f"{t}/{v}": {"corners": c, "worst": worst_corners(c)} for (t, v), c in st.corners.items()}
    ch["corner_coefficients"] = corner_coefficients()
    ch["comparison"] = {"available": st.comparison is not None, "note": st.comparison_note,
                        "runs": {f"{t}/{k}": brief(m) for t, kinds in (st.comparison or {}).items() for k, (_, m) in kinds.items()}}
    ch["realistic"] = None if st.realistic is None else {f"{c}/{k}": brief(m) for c, kinds in st.realistic.items()
                                                          for k, m in kinds.items()}
    return out


