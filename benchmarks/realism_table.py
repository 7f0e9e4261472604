"""The degradation table of docs/realism.md: each effect of the measurement chain alone, then all together.

Runs Test 1 (and Test 2 with everything on) on the elastic / friction drive of ``elastic-test1/2`` for
hybrid-smc, pid and paper-smc, and prints a markdown table of the targets' metrics::

    python benchmarks/realism_table.py [--duration 100] [--kinds hybrid-smc,pid,paper-smc] > table.md

Every number comes from :func:`gearplay.simulate` and :func:`gearplay.results.measures.metrics`.
"""

from __future__ import annotations

import argparse
import sys

from gearplay import simulate
from gearplay.apps.paper.realistic import worst_step
from gearplay.results.measures import metrics
from gearplay.scenario.load import load_scenario
from gearplay.textio import fmt_num

#: effect -> (built-in, overrides)
EFFECTS = {
    "exact state (elastic-test1)": ("elastic-test1", {}),
    "angles only, exact (speeds estimated)": ("elastic-test1", {"sensors.delay": 0}),
    "+ encoders 2^16 / 2^18": ("elastic-test1", {"sensors.motor_counts": 65536, "sensors.load_counts": 262144}),
    "+ delay 1 sample": ("elastic-test1", {"sensors.delay": 1}),
    "+ current loop 0.2 ms": ("elastic-test1", {"sensors.delay": 0, "actuator.lag": 2e-4}),
    "all (realistic-test1)": ("realistic-test1", {}),
    "all, motor encoder only": ("realistic-test1", {"sensors.load_encoder": False}),
}


def _fmt(v):
    return fmt_num(v, 3, none="-")


def test1_rows(kinds, duration):
    yield "| effect | controller | rms after 5 s [rad] | max after 5 s [rad] | max impact [rad/s] | hf_rms [N m] | TV [N m/s] |"
    yield "| --- | --- | --- | --- | --- | --- | --- |"
    for effect, (name, ov) in EFFECTS.items():
        for kind in kinds:
            sc = load_scenario(name, {**ov, "controller.kind": kind, "simulation.duration": duration})
            try:
                m = metrics(simulate(sc))
            except Exception as exc:  # a run that stops (event budget, divergence) is a result too
                yield f"| {effect} | {kind} | stopped: {str(exc).splitlines()[0][:60]} | | | | |"
                continue
            lt, mt = m["load_tracking"], m["motor_torque"]
            yield (f"| {effect} | {kind} | {_fmt(lt['rms_after_5s'])} | {_fmt(lt['max_abs_after_5s'])} | "
                   f"{_fmt(m['max_impact_velocity'])} | {_fmt(mt.get('hf_rms'))} | {_fmt(mt['total_variation_per_s'])} |")


def test2_rows(kinds, duration):
    yield "| scenario | controller | worst settling (2 %) [s] | worst overshoot [%] | worst steady-state error [rad] | max impact [rad/s] |"
    yield "| --- | --- | --- | --- | --- | --- |"
    for name in ("elastic-test2", "realistic-test2"):
        for kind in kinds:
            sc = load_scenario(name, {"controller.kind": kind, "simulation.duration": duration})
            try:
                m = metrics(simulate(sc))
            except Exception as exc:
                yield f"| {name} | {kind} | stopped: {str(exc).splitlines()[0][:60]} | | | |"
                continue
            yield (f"| {name} | {kind} | {_fmt(worst_step(m, 'settling_time_2pct'))} | "
                   f"{_fmt(worst_step(m, 'overshoot_pct'))} | {_fmt(worst_step(m, 'steady_state_error'))} | "
                   f"{_fmt(m['max_impact_velocity'])} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--kinds", default="hybrid-smc,pid,paper-smc")
    a = ap.parse_args(argv)
    kinds = a.kinds.split(",")
    for line in test1_rows(kinds, a.duration):
        print(line, flush=True)
    print()
    for line in test2_rows(kinds, a.duration):
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
