"""The study's simulations: the paper's runs, the 10 kHz and sign(.) checks, the corners, the comparison.

:func:`run_study` runs everything and fills the claims table (no files
written); :class:`Study` holds the runs and the table.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from gearplay.apps.paper.claims import CLAIM_BY_ID, CLAIMS, claim_load_tracks_sine, claim_steps_settle, evaluate_claims
from gearplay.apps.paper.criteria import REPRODUCED, TORQUE_LIMIT, VERDICTS, Finding
from gearplay.apps.paper.diagnosis import diagnose, explain
from gearplay.apps.paper.scenarios import PAPER_DURATION, SAMPLED_RATE, TESTS, VARIANTS, corner_plants, scenario
from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.textio import finite_or_none

__all__ = ["Study", "run_study", "run_corners", "run_comparison", "worst_corners", "CORNER_METRICS", "count_verdicts"]


def _simulate(sc):
    """(Result, metrics, wall time [s]) of one scenario."""
    from gearplay.results.measures import metrics
    from gearplay.sim.run import simulate

    t0 = time.perf_counter()
    r = simulate(sc)
    return r, metrics(r), time.perf_counter() - t0


def run_corners(test: str, variant: str, duration: float) -> list[dict]:
    """The test's tracking criterion and key metrics at each of the 16 corners (controller model at Table 2).

    A corner whose run fails (:class:`~gearplay.results.result.SimulationError`)
    is kept with ``track_ok = False`` and the error text.
    """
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


@dataclass
class Study:
    """The study's runs and its claims table (filled by :func:`run_study`)."""

    duration: float
    quick: bool
    runs: dict = field(default_factory=dict)  # (test, variant) -> (Result, metrics, seconds)
    sampled: dict = field(default_factory=dict)  # (test, variant) -> (Result, metrics, seconds) at 10 kHz, atan
    sign: dict = field(default_factory=dict)  # (test, variant) -> (Result, metrics, seconds) at 10 kHz, sign
    corners: dict = field(default_factory=dict)  # (test, variant) -> [corner rows]
    comparison: dict | None = None  # test -> {kind: (Result, metrics)}
    comparison_note: str = ""
    realistic: dict | None = None  # case -> {kind: metrics} (gearplay.apps.paper.realistic); None with --quick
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
        from gearplay.apps.paper.realistic import run_realistic

        st.realistic = run_realistic(duration)
        log("  realistic drive: realistic-test1/2 with hybrid-smc and pid")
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
                st.claims.append(_row(cid, kind, "rigid (10 kHz, |T_m| ≤ 0.4)", f, explain(cid, f, None)))
    order = {c.id: i for i, c in enumerate(CLAIMS)}
    st.claims.sort(key=lambda row: order[row["id"]])  # stable: variants stay in run order
    st.seconds = time.perf_counter() - t0
    return st


def _row(cid, controller, variant, f: Finding, why: str) -> dict:
    """One row of the claims table (JSON-ready)."""
    c = CLAIM_BY_ID[cid]
    return {"id": cid, "test": c.test, "source": c.source, "claim": c.text, "criterion": c.criterion,
            "controller": controller, "variant": variant, "measured": f.measured, "verdict": f.verdict,
            "value": finite_or_none(f.value), "explanation": why}




def count_verdicts(rows, **match) -> dict:
    """{verdict: number of claims-table ``rows`` with it}, over the rows whose fields equal ``match``."""
    sel = [r for r in rows if all(r[k] == v for k, v in match.items())]
    return {v: sum(r["verdict"] == v for r in sel) for v in VERDICTS}
