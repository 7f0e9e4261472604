"""elastic-drive-n10 over a +-20 % box: issue 20 section 3's targets on every draw.

elastic-drive-n10 has no ``[uncertainty]`` of its own; this draws both inertias, both dampings, the mesh
stiffness and both Coulomb levels uniformly within +-20 % (the controller keeping the nominal model),
runs the 30 s built-in on each draw through ``gearplay study`` and prints the row of
docs/robustness.md ('Resonant drives'): draws beyond a target, hf_rms worst / median, the worst
impact and how many are beyond 0.05 rad/s, the median rms after 5 s.

    .venv/bin/python benchmarks/resonant_box.py [--draws 200] [--seed 11] [--sensed [--twist]] [--out DIR]

``--sensed`` runs it with realistic-test1's measurement chain (:data:`SENSED`: 2^16 / 2^18 counts, one sample of
delay, a 0.2 ms current loop) instead of exact state; ``--twist`` adds the opt-in twist observer
(``controller.design.twist_observer``, docs/hybrid-smc.md item 27).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile

from gearplay.apps import cli

FIELDS = ("motor_inertia", "load_inertia", "motor_damping", "load_damping", "mesh_stiffness", "motor_coulomb", "load_coulomb")
REQUIRE = ("max_impact_velocity<=0.05", "motor_torque.hf_rms<=0.05", "steps.max_overshoot_pct<=2",
           "steps.max_steady_state_error<=1e-3", "steps.max_settling_time_2pct<=4.5")  # settled 1.5 s after a 3 s move
#: --sensed: realistic-test1's encoders, delay and current loop
SENSED = {"sensors.motor_counts": 65536, "sensors.load_counts": 262144, "sensors.delay": 1, "actuator.lag": 0.0002}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=200)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="keep the study here (default: a temporary folder)")
    ap.add_argument("--sensed", action="store_true", help="with realistic-test1's measurement chain (SENSED)")
    ap.add_argument("--twist", action="store_true", help="with --sensed: controller.design.twist_observer=true")
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        out = a.out or os.path.join(tmp, "study")
        argv = ["study", "elastic-drive-n10", "--draws", str(a.draws), "--seed", str(a.seed), "--workers", str(a.workers),
                "--quiet", "--out", out]
        for f in FIELDS:
            argv += ["--set", f"uncertainty.rel.{f}=0.2"]
        for k, v in (SENSED.items() if a.sensed else ()):
            argv += ["--set", f"{k}={v}"]
        if a.sensed and a.twist:
            argv += ["--set", "controller.design.twist_observer=true"]
        for r in REQUIRE:
            argv += ["--require", r]
        cli.main(argv)  # a draw beyond a requirement makes the exit status non-zero: the table says which
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    m, req = s["metrics"], s["requirements"]
    imp = next(r for r in req["requirements"] if r["require"].startswith("max_impact_velocity"))
    print("| draws beyond a target | hf_rms worst / median [N m] | impact worst [rad/s] (draws beyond 0.05) | rms after 5 s median [rad] |")
    print("|---|---|---|---|")
    print(f"| {req['failing']} of {s['runs']} | {m['motor_torque.hf_rms']['max']:.3g} / {m['motor_torque.hf_rms']['q50']:.3g} "
          f"| {m['max_impact_velocity']['max']:.3g} ({imp['failing']}) | {m['load_tracking.rms_after_5s']['q50']:.2g} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
