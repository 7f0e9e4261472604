"""The report's answer to "and on a real drive?": the realistic built-ins against issue 12's targets.

``realistic-test1`` / ``realistic-test2`` are the paper's tests on the Table 2 drive with an elastic mesh
and friction (``elastic-test1/2``) seen through 2^16 / 2^18-count encoders, one sample of delay and a
0.2 ms current loop (docs/realism.md). hybrid-smc and pid run each of them, and the motor-encoder-only
variant of Test 1; every target is a threshold on a :func:`gearplay.results.measures.metrics` value.

The pid of a case is its default tuning, except where a tuned baseline is shipped
(:data:`TUNED_PID`: ``realistic-test1-pid``, the pid ``gearplay tune`` finds over realistic-test1's
box at the same impact limit, with its own choice of encoder; benchmarks/tune_baseline.py): there
the report compares hybrid-smc with that pid and says which one is lower, by how much.
"""

from __future__ import annotations

from gearplay.results.measures import metrics
from gearplay.scenario.load import load_scenario
from gearplay.textio import fmt_num

__all__ = ["CASES", "TARGETS", "TUNED_PID", "TUNED_PID_FREE", "run_realistic", "target_rows", "comparison_rows", "worst_step"]

#: case -> (built-in, overrides)
CASES = {
    "realistic-test1": ("realistic-test1", {}),
    "realistic-test1, motor encoder only": ("realistic-test1", {"sensors.load_encoder": False}),
    "realistic-test2": ("realistic-test2", {}),
}
KINDS = ("hybrid-smc", "pid")
#: case -> the built-in of its tuned pid baseline (the pid column of that case)
TUNED_PID = {"realistic-test1": "realistic-test1-pid"}
#: case -> the built-in of its rms-optimal tuned pid (no impact limit; benchmarks/tune_pareto.py), run as "pid-free"
TUNED_PID_FREE = {"realistic-test1": "realistic-test1-pid-free"}


def worst_step(m, key):
    """The largest |key| over the steps of metrics ``m``; None if a step lacks it (or there are no steps)."""
    vals = [s.get(key) for s in m.get("steps", [])]
    if not vals or any(v is None for v in vals):
        return None
    return max(abs(v) for v in vals)


#: case -> [(label, getter(metrics), bound)] for hybrid-smc (issue 12)
TARGETS = {
    "realistic-test1": [
        ("rms after 5 s [rad]", lambda m: m["load_tracking"]["rms_after_5s"], 2e-3),
        ("max after 5 s [rad]", lambda m: m["load_tracking"]["max_abs_after_5s"], 1e-2),
        ("max impact speed [rad/s]", lambda m: m["max_impact_velocity"], 0.05),
        ("motor_torque.hf_rms [N m]", lambda m: m["motor_torque"]["hf_rms"], 0.01),
    ],
    "realistic-test1, motor encoder only": [
        ("rms after 5 s [rad]", lambda m: m["load_tracking"]["rms_after_5s"], 5e-3),
        ("max after 5 s [rad]", lambda m: m["load_tracking"]["max_abs_after_5s"], 2e-2),
        ("max impact speed [rad/s]", lambda m: m["max_impact_velocity"], 0.1),
    ],
    "realistic-test2": [
        ("worst settling (2 %) [s]", lambda m: worst_step(m, "settling_time_2pct"), 3.5),
        ("worst overshoot [%]", lambda m: worst_step(m, "overshoot_pct"), 5.0),
        ("worst steady-state error [rad]", lambda m: worst_step(m, "steady_state_error"), 2e-3),
    ],
}


def run_realistic(duration: float, simulate=None) -> dict:
    """{case: {kind: metrics}} for :data:`CASES` x hybrid-smc, pid, each ``duration`` seconds.

    A case with a :data:`TUNED_PID_FREE` built-in also has ``"pid-free"``: that pid's metrics."""
    if simulate is None:
        from gearplay import simulate
    from gearplay.scenario.load import builtin_scenarios

    out: dict = {}
    for case, (name, ov) in CASES.items():
        for kind in KINDS:
            tuned = TUNED_PID.get(case) if kind == "pid" else None
            if tuned in builtin_scenarios():
                sc = load_scenario(tuned, {"simulation.duration": duration})
            else:
                sc = load_scenario(name, {**ov, "controller.kind": kind, "simulation.duration": duration})
            out.setdefault(case, {})[kind] = metrics(simulate(sc))
        free = TUNED_PID_FREE.get(case)
        if free in builtin_scenarios():
            out[case]["pid-free"] = metrics(simulate(load_scenario(free, {"simulation.duration": duration})))
    return out


def _who_wins(h, p) -> str:
    """The verdict of hybrid-smc's value ``h`` against the tuned pid's ``p`` (lower is better)."""
    if h is None or p is None:
        return "not met: a run has no value"
    if h <= 0 or p <= 0:
        return "met" if h <= p else "not met: the tuned pid is lower"
    if 3.0 * h <= p:
        return f"met: hybrid-smc {p / h:.3g}x below the tuned pid"
    if h <= p:
        return f"not met: hybrid-smc lower, but only {p / h:.3g}x"
    return f"not met: the tuned pid is {h / p:.3g}x below hybrid-smc"


def comparison_rows(results: dict) -> list:
    """Rows (case, target, bound, hybrid-smc, pid, verdict): hybrid-smc 3x below the *tuned* pid, where one is shipped.

    Against the pid tuned at hybrid-smc's impact limit (:data:`TUNED_PID`: rms and impact), and, where
    the case has one, against the rms-optimal pid (:data:`TUNED_PID_FREE`: rms), which may win."""
    rows = []
    for case, tuned in TUNED_PID.items():
        got = results.get(case)
        if not got:
            continue
        targets = TARGETS[case]
        checks = [(f"rms after 5 s, 3x below {tuned}", targets[0][1], "pid"),
                  (f"max impact, 3x below {tuned}", targets[2][1], "pid")]
        if "pid-free" in got:
            checks.append((f"rms after 5 s, 3x below {TUNED_PID_FREE[case]} (no impact limit)", targets[0][1], "pid-free"))
        for label, get, other in checks:
            h, p = get(got["hybrid-smc"]), get(got[other])
            rows.append([case, label, "hybrid x 3 <= pid", fmt_num(h, 3, none="-"), fmt_num(p, 3, none="-"), _who_wins(h, p)])
    return rows


def target_rows(results: dict) -> list:
    """Rows (case, target, bound, hybrid-smc, pid, verdict) of the targets, then :func:`comparison_rows`."""
    rows = []
    for case, targets in TARGETS.items():
        got = results.get(case)
        if not got:
            continue
        for label, get, bound in targets:
            h, p = get(got["hybrid-smc"]), get(got["pid"])
            ok = h is not None and h <= bound
            rows.append([case, label, f"<= {bound:g}", fmt_num(h, 3, none="-"), fmt_num(p, 3, none="-"), "met" if ok else "not met"])
    return rows + comparison_rows(results)
