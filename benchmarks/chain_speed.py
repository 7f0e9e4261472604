"""Wall time of the measurement chain against the ideal run, in one process (ratios; the machine is noisy).

    python benchmarks/chain_speed.py [--repeats 5]

Rows: physical-test1 (the ideal plant, exact state: the baseline), elastic-test1 (the realistic plant,
exact state), realistic-test1 (the same plant through the chain), each 100 s at 10 kHz with hybrid-smc,
warm (compiled before timing); the minimum of ``--repeats`` runs and its ratio to the baseline.
"""

from __future__ import annotations

import argparse
import sys
import time

from gearplay import simulate
from gearplay.scenario.load import load_scenario

ROWS = ("physical-test1", "elastic-test1", "realistic-test1")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args(argv)
    scs = {n: load_scenario(n) for n in ROWS}
    for sc in scs.values():
        simulate(sc)  # compile
    best = {n: float("inf") for n in ROWS}
    for _ in range(a.repeats):
        for n, sc in scs.items():  # interleaved, so that drifts of the machine hit every row alike
            t = time.perf_counter()
            simulate(sc)
            best[n] = min(best[n], time.perf_counter() - t)
    base = best[ROWS[0]]
    print("| scenario | wall time [s] (min of %d) | ratio to physical-test1 |" % a.repeats)
    print("| --- | --- | --- |")
    for n in ROWS:
        print(f"| {n} | {best[n]:.3f} | {best[n] / base:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
