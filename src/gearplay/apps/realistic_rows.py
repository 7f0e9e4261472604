"""``gearplay bench`` rows of the realistic plant (issue 11) and of the measurement chain (issue 12).

Paper Test 1 on the Table 2 drive with hybrid-smc at 10 kHz, |T_m| <= 0.4 N m (built-in
``physical-test1``), run on the ideal plant (rigid teeth, viscous damping only: the closed-form
engine :mod:`gearplay.sim.driver`) and with each realistic effect of ``elastic-test1`` alone and
together (the exact realistic loop :mod:`gearplay.sim.realistic_loop`). The runs alternate in one
process and each row keeps the minimum of its repeats, so the ratios to the rigid run are measured
under the same machine load.
"""

from __future__ import annotations

import dataclasses
import time

__all__ = ["bench_realistic", "realistic_markdown", "VARIANTS"]

#: (label, [plant] changes of elastic-test1 applied to physical-test1)
VARIANTS = (
    ("rigid teeth, viscous damping (physical-test1)", ()),
    ("elastic mesh 5000 N m/rad, zeta 0.05", ("contact", "mesh_stiffness", "mesh_damping")),
    ("Coulomb + static friction", ("motor_coulomb", "load_coulomb", "motor_static", "load_static")),
    ("both (elastic-test1)", ("contact", "mesh_stiffness", "mesh_damping", "motor_coulomb", "load_coulomb",
                              "motor_static", "load_static")),
)


def _scenarios(duration: float) -> list:
    from gearplay.scenario.load import load_scenario

    base = load_scenario("physical-test1", {"simulation.duration": duration})
    full = load_scenario("elastic-test1").plant
    out = []
    for label, keys in VARIANTS:
        plant = base.plant.replace(**{k: getattr(full, k) for k in keys})
        out.append((label, dataclasses.replace(base, plant=plant)))
    # issue 12: the same drive seen through the measurement and actuation chain (target <= 2.5 x rigid)
    out.append(("both + encoders, delay, current loop (realistic-test1)",
                load_scenario("realistic-test1", {"simulation.duration": duration})))
    return out


def bench_realistic(rep: dict, quick: bool, log=print) -> None:
    """Fill ``rep["realistic"]``: wall time per run of each variant and its ratio to the rigid run."""
    from gearplay.results.measures import flatten_metrics, metrics
    from gearplay.sim.run import simulate

    dur = 5.0 if quick else 100.0
    reps = 2 if quick else 4
    log(f"[bench] realistic plant, Test 1 hybrid-smc 10 kHz, {dur:g} s ...")
    cases = _scenarios(dur)
    best = [float("inf")] * len(cases)
    last = [None] * len(cases)
    for _, sc in cases:
        simulate(sc)  # load / compile
    for _ in range(reps):
        for i, (_, sc) in enumerate(cases):
            t0 = time.perf_counter()
            last[i] = simulate(sc)
            best[i] = min(best[i], time.perf_counter() - t0)
    rows = rep["realistic"] = []
    for i, (label, sc) in enumerate(cases):
        m = flatten_metrics(metrics(last[i]))
        rows.append({"label": label, "wall": best[i], "ratio": best[i] / best[0], "duration": dur,
                     "rms_after_5s": m.get("load_tracking.rms_after_5s"), "n_events": len(last[i].events)})


def realistic_markdown(rep: dict) -> list:
    rows = rep.get("realistic")
    if not rows:
        return []
    L = ["", "## The realistic plant (issue 11)", "",
         f"Paper Test 1, Table 2 drive, hybrid-smc at 10 kHz, |T_m| <= 0.4 N m, {rows[0]['duration']:g} s; min of the "
         "repeats, alternating in one process; ratio to the rigid run (targets: <= 2 with mesh + friction, "
         "<= 2.5 through the chain of realistic-test1).", "",
         "| plant | wall / run [s] | ratio to rigid | events | rms after 5 s [rad] |", "|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['label']} | {r['wall']:.3f} | {r['ratio']:.2f} | {r['n_events']} | {r['rms_after_5s']:.3g} |")
    return L
