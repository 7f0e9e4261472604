"""The best pid for a realistic scenario: a grid over its design keys, scored by rms after 5 s.

    python benchmarks/tune_pid.py realistic-test1 [--set sensors.load_encoder=false] [--duration 100]

The grid: speed_bandwidth x (0.5, 1, 2) of its default, position_factor (5, 10, 20), speed_filter
(20, 50, 100, 200, 500 Hz), backlash_compensation (0, and the nominal backlash when the load angle
comes from the motor encoder). Prints every run sorted by rms_after_5s, best first (markdown).
"""

from __future__ import annotations

import argparse
import itertools
import sys

from gearplay.control.pid import design_pid
from gearplay.results.measures import metrics
from gearplay.scenario.load import load_scenario
from gearplay.studies.batch import simulate_batch


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--duration", type=float, default=100.0)
    ap.add_argument("--workers", type=int, default=1)
    a = ap.parse_args(argv)
    import json

    ov = {"controller.kind": "pid", "simulation.duration": a.duration}
    for s in a.set:
        k, v = s.split("=", 1)
        ov[k] = json.loads(v)
    base = load_scenario(a.scenario, ov)
    wv0 = design_pid(base).speed_bandwidth
    motor_only = base.sensors is not None and not base.sensors.load_encoder
    grid = list(itertools.product((0.5, 1.0, 2.0), (5.0, 10.0, 20.0), (20.0, 50.0, 100.0, 200.0, 500.0),
                                  (0.0, base.nominal.backlash) if motor_only else (0.0,)))
    scs = [load_scenario(a.scenario, {**ov, "controller.design.speed_bandwidth": f * wv0,
                                      "controller.design.position_factor": pf, "controller.design.speed_filter": fc,
                                      "controller.design.backlash_compensation": bc})
           for f, pf, fc, bc in grid]
    res = simulate_batch(scs, workers=a.workers, metrics_fn=metrics)
    rows = []
    for (f, pf, fc, bc), m in zip(grid, res):
        if not isinstance(m, dict):
            rows.append((float("inf"), f, pf, fc, bc, None))
            continue
        rows.append((m["load_tracking"]["rms_after_5s"], f, pf, fc, bc, m))
    rows.sort(key=lambda r: r[0])
    print(f"{a.scenario} {' '.join(a.set)}: pid grid, {len(grid)} runs (speed_bandwidth default {wv0:.4g} rad/s)")
    print("| speed_bandwidth [rad/s] | position_factor | speed_filter [Hz] | backlash_compensation [rad] | rms after 5 s [rad] | max after 5 s [rad] | max impact [rad/s] | hf_rms [N m] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for rms, f, pf, fc, bc, m in rows:
        if m is None:
            print(f"| {f * wv0:.4g} | {pf:g} | {fc:g} | {bc:g} | stopped | | | |")
            continue
        print(f"| {f * wv0:.4g} | {pf:g} | {fc:g} | {bc:g} | {rms:.3g} | {m['load_tracking']['max_abs_after_5s']:.3g} | "
              f"{m['max_impact_velocity']:.3g} | {m['motor_torque']['hf_rms']:.3g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
