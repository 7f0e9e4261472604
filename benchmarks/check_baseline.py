"""Compare the current sampled-data engine with the stored output of the original one.

``baseline_original_engine.npz`` holds paper Test 1 and Test 2 (the issue's
scenarios: Table 2 plant with the paper contact rule, literal reading,
Table 4 bounds, 10 kHz sampling, 100 s) as computed by the sampled engine
before the fast path (``src/gearplay/engine.py`` of commit ea79029, every
sample through the exact event search): every 100th output row (0.1 s) and
the full event table. Made by ``make_baseline.py``.

Run::

    .venv/bin/python benchmarks/check_baseline.py

It prints, per scenario and per engine path (fast = ``run_sampled``, exact =
``_run_sampled_exact``), the largest state / torque / event-time
differences and exits non-zero if one exceeds 1e-9. The baseline also
depends on the controller and plant kernels: after an intentional change of
those, regenerate it with ``make_baseline.py`` at the new revision instead.

One intentional change is allowed for here: Test 1's reversals (t = 12.5,
37.5, 62.5, 87.5 s) fall exactly on the 10 kHz sample grid, and since the
reversal tie-break of docs/errata.md E5 (``reference.COS_ZERO``) the push
side switches *at* that sample; the original engine switched one sample
later (cos(pi/2) rounds to +6e-17). Test 1 therefore moves by one sample:
its events must keep their types and sides with times within one sample
(1e-4 s); its states are reported, not checked. With the old tie-break the
current engine reproduces Test 1 to 1.4e-14 rad (exact path), measured
2026-12-16. Test 2 (steps) is checked at 1e-9.
"""

from __future__ import annotations

import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
TOL = 1e-9
ONE_SAMPLE = 1e-4 + 1e-9  # [s] Test 1: the tie-break moves the reversal sample (docstring)


def scenarios():
    from gearplay.model.config import ControllerConfig, ReferenceConfig, Scenario, SimulationConfig
    from gearplay.model.params import paper_table2, paper_table4_bounds

    ctrl = ControllerConfig(reading="literal", bounds=paper_table4_bounds())
    t1 = Scenario("t1", paper_table2(contact="paper"), ctrl, simulation=SimulationConfig(duration=100.0))
    steps = ReferenceConfig(kind="steps", times=(0, 15, 35, 55, 75), values=(1, -2, 0.5, -1.5, -0.75))
    t2 = Scenario("t2", paper_table2(contact="paper"), ctrl, reference=steps, simulation=SimulationConfig(duration=100.0))
    return {"t1": t1, "t2": t2}


def main() -> int:
    from gearplay.apps.bench import _engine_run
    from gearplay.layout import EV_SIDE, EV_T, EV_TYPE, OUT_THM, OUT_TORQUE, X_SIZE

    STATE = slice(OUT_THM, OUT_THM + X_SIZE)

    base = np.load(os.path.join(HERE, "baseline_original_engine.npz"))
    worst = 0.0
    for name, sc in scenarios().items():
        rows, ev = base[f"{name}_rows"], base[f"{name}_events"]
        for label, exact in (("fast", False), ("exact", True)):
            r = _engine_run(sc, exact)
            d = r.data[::100]
            if d.shape[0] != rows.shape[0] or r.events_raw.shape != ev.shape:  # (columns added since: not compared)
                print(f"{name} {label}: shapes differ: rows {d.shape} vs {rows.shape}, events {r.events_raw.shape} vs {ev.shape}")
                return 1
            dx = float(np.max(np.abs(d[:, STATE] - rows[:, STATE])))
            du = float(np.max(np.abs(d[:, OUT_TORQUE] - rows[:, OUT_TORQUE])))
            types = bool(np.array_equal(r.events_raw[:, [EV_TYPE, EV_SIDE]], ev[:, [EV_TYPE, EV_SIDE]]))
            dt = float(np.max(np.abs(r.events_raw[:, EV_T] - ev[:, EV_T]))) if len(ev) else 0.0
            print(f"{name} {label:5s}: max|dx| {dx:.2e}  max|du| {du:.2e}  events {len(ev)} same types {types}  max|dt_event| {dt:.2e} s")
            if name == "t1":
                worst = max(worst, 0.0 if (types and dt <= ONE_SAMPLE) else np.inf)
            else:
                worst = max(worst, dx, du, dt, 0.0 if types else np.inf)
    ok = worst <= TOL
    print("OK" if ok else f"DIFFERENT (worst {worst:.2e} > {TOL:g})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
