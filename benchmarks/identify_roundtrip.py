"""The round trip of docs/identification.md: experiment -> log -> identify -> hybrid-smc on the true plant.

    python benchmarks/identify_roundtrip.py [--motor-only]

1. rough values: realistic-test1's plant with J_m, J_l, beta and the mesh stiffness 20 % off (x 1.2, 0.8,
   1.2, 0.8) -- what the experiment is designed from;
2. ``gearplay experiment``'s design run on the *true* realistic-test1 drive (elastic mesh, Coulomb and
   breakaway friction, 2^16 / 2^18 encoders, one sample of delay, the 0.2 ms current loop) -> the log;
3. ``identify`` (gear ratio pinned at 4, elastic model) -> the identified plant;
4. realistic-test1 and realistic-test2 with hybrid-smc designed from the identified plant
   (``[controller.nominal]`` = the identified plant, mesh and friction included) on the true plant,
   100 s, against the realistic targets of docs/realism.md.
"""

from __future__ import annotations

import argparse
import sys
import time


def main(argv=None) -> int:
    import gearplay
    from gearplay.identify.experiment import design_experiment, simulate_experiment
    from gearplay.identify.fit import FitSettings, identify
    from gearplay.identify.log import DriveLog

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--motor-only", action="store_true", help="sensors.load_encoder = false throughout")
    a = p.parse_args(argv)
    over = {"sensors.load_encoder": False} if a.motor_only else {}
    true1 = gearplay.load_scenario("realistic-test1", over)
    pl = true1.plant
    rough = true1.replace(plant=pl.replace(motor_inertia=1.2 * pl.motor_inertia, load_inertia=0.8 * pl.load_inertia,
                                           backlash=1.2 * pl.backlash, mesh_stiffness=0.8 * pl.mesh_stiffness))
    exp = design_experiment(rough, 20.0)
    _, d = simulate_experiment(true1, exp)
    log = DriveLog(t=d["t"], torque=d["torque"], theta_m=d["theta_m"], theta_l=d.get("theta_l"), source="round-trip log")
    t0 = time.perf_counter()
    ident = identify(log, FitSettings(model="elastic", fixed=(("gear_ratio", 4.0),)))
    print(f"identify: {time.perf_counter() - t0:.1f} s")
    print("| parameter | true | identified | error |")
    print("| --- | --- | --- | --- |")
    for k in ("backlash", "motor_inertia", "load_inertia", "motor_damping", "load_damping", "motor_coulomb",
              "load_coulomb", "mesh_stiffness", "mesh_damping"):
        t, v = getattr(pl, k), getattr(ident.plant, k)
        note = " (not identifiable: held)" if k in ident.not_identifiable else ""
        print(f"| {k} | {t:.5g} | {v:.5g}{note} | {100 * (v / t - 1):+.2f} % |")
    from gearplay.apps.paper.realistic import TARGETS

    rows = []
    cases = [("realistic-test1, motor encoder only" if a.motor_only else "realistic-test1", "realistic-test1")]
    if not a.motor_only:
        cases.append(("realistic-test2", "realistic-test2"))
    for case, name in cases:
        true = gearplay.load_scenario(name, over)
        sc = true.replace(controller=true.controller.__class__(**{**true.controller.__dict__, "nominal": ident.plant}))
        m = gearplay.metrics(gearplay.simulate(sc))
        rows += [(f"{name}: {label}", bound, get(m)) for label, get, bound in TARGETS[case]]
    print()
    print("| target | bound | measured | met |")
    print("| --- | --- | --- | --- |")
    for name, bound, v in rows:
        ok = v is not None and v <= bound
        print(f"| {name} | {bound:g} | {'never' if v is None else f'{v:.3g}'} | {'yes' if ok else 'no'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
