"""Generate ``tests/data/committed_metrics.json``: the metrics of a fixed set of runs.

The set covers every built-in scenario with every controller kind that its
engine admits, both contact models, the sampled engine (at 10 kHz), the
continuous engine (paper-smc, sample_rate = 0) and one short run of the scipy
reference engine. Runs are shortened to keep the test fast but every one
passes at least one reversal or step. Only the public API is used, so the file
survives refactoring: ``tests/results/test_committed_metrics.py`` recomputes
every case and demands *bit-identical* metrics (JSON floats round-trip).

Regenerate only after an intentional change of results, and say which in the
commit::

    .venv/bin/python benchmarks/make_committed_metrics.py
"""

from __future__ import annotations

import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "data", "committed_metrics.json")

# (case name, built-in scenario, overrides)
CASES = []
for _name in ("paper-test1", "paper-test2", "physical-test1", "physical-test2", "drive-n10"):
    for _kind in ("paper-smc", "hybrid-smc", "pid", "none"):
        CASES.append((f"{_name}/{_kind}/sampled", _name, {"controller.kind": _kind, "simulation.duration": 16.0}))
for _name in ("paper-test1", "paper-test2"):
    for _reading in ("corrected", "literal"):
        CASES.append(
            (f"{_name}/paper-smc/continuous/{_reading}", _name,
             {"controller.kind": "paper-smc", "controller.sample_rate": 0.0, "controller.reading": _reading, "simulation.duration": 16.0})
        )
CASES.append(("paper-test2/paper-smc/reference", "paper-test2", {"simulation.engine": "reference", "simulation.duration": 1.5}))


def compute(name: str, overrides: dict) -> dict:
    import gearplay

    try:
        sc = gearplay.load_scenario(name, overrides=overrides)
        return gearplay.metrics(gearplay.simulate(sc))
    except (ValueError, gearplay.SimulationError) as exc:  # a design that refuses the plant is a result too
        return {"error": f"{type(exc).__name__}: {exc}"}


def main() -> int:
    out = {case: compute(name, ov) for case, name, ov in CASES}
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1, sort_keys=True)
        f.write("\n")
    print(f"wrote {len(out)} cases to {os.path.normpath(OUT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
