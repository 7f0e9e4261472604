"""A/B timing of two source trees of gearplay, back to back on this machine.

For each source tree (a ``src`` folder) and each (engine, controller kind) pair, in a fresh
subprocess with an empty numba cache: the cold first run (compile + run) and the best of
``--repeats`` warm runs of the 100 s paper Test 1 scenario (``physical-test1`` with the kind
substituted; the continuous engine with paper-smc on ``paper-test1``). Trees are interleaved
pair by pair so that a change of machine load hits both alike. Prints a markdown table with
the ratio new / old.

    .venv/bin/python benchmarks/ab_speed.py OLD_SRC NEW_SRC [--repeats 7] [--pairs sampled:hybrid-smc,...]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import gearplay
name, kind, rate, repeats = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
ov = {"controller.kind": kind, "controller.sample_rate": rate} if rate >= 0 else {"controller.kind": kind}
sc = gearplay.load_scenario(name, overrides=ov)
t1 = time.perf_counter()
gearplay.simulate(sc)
cold = time.perf_counter() - t1
warm = []
for _ in range(repeats):
    t = time.perf_counter()
    gearplay.simulate(sc)
    warm.append(time.perf_counter() - t)
print(json.dumps({"import": t1 - t0, "cold": cold, "warm": min(warm)}))
"""

PAIRS = {
    "sampled:paper-smc": ("physical-test1", "paper-smc", 10000.0),
    "sampled:hybrid-smc": ("physical-test1", "hybrid-smc", 10000.0),
    "sampled:pid": ("physical-test1", "pid", 10000.0),
    "sampled:none": ("physical-test1", "none", 10000.0),
    "continuous:paper-smc": ("paper-test1", "paper-smc", 0.0),
    "elastic:hybrid-smc": ("elastic-test1", "hybrid-smc", 10000.0),  # exact state, mesh and friction
    "realistic:hybrid-smc": ("realistic-test1", "hybrid-smc", -1.0),  # the measurement chain (its own rate)
    "realistic:pid": ("realistic-test1", "pid", -1.0),
    "realistic-steps:hybrid-smc": ("realistic-test2", "hybrid-smc", -1.0),  # the chain with steps (rests, moves ahead)
}


def run(src: str, pair: str, repeats: int, cache: str | None = None) -> dict:
    """One subprocess: import, first run (cold with a fresh cache), best of ``repeats`` warm runs."""
    name, kind, rate = PAIRS[pair]
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, PYTHONPATH=src, NUMBA_CACHE_DIR=cache or tmp)
        out = subprocess.run([sys.executable, "-c", CHILD, name, kind, str(rate), str(repeats)], env=env,
                             capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def warm_rounds(a, rounds: int) -> int:
    """Warm timings only: one persistent cache per tree, ``rounds`` alternating processes per tree; the
    minimum and the median over the processes' best runs (the machine's noise hits both trees alike)."""
    import statistics

    print("| engine:kind | old min / median [ms] | new min / median [ms] | new/old (min) | new/old (median) |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as c_old, tempfile.TemporaryDirectory() as c_new:
        for pair in a.pairs.split(","):
            run(a.old, pair, 1, c_old)  # fill the caches
            run(a.new, pair, 1, c_new)
            wo, wn = [], []
            for _ in range(rounds):
                wo.append(run(a.old, pair, a.repeats, c_old)["warm"])
                wn.append(run(a.new, pair, a.repeats, c_new)["warm"])
            mo, mn = min(wo), min(wn)
            do, dn = statistics.median(wo), statistics.median(wn)
            print(f"| {pair} | {mo * 1e3:.1f} / {do * 1e3:.1f} | {mn * 1e3:.1f} / {dn * 1e3:.1f} | {mn / mo:.3f} | "
                  f"{dn / do:.3f} |", flush=True)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--pairs", default=",".join(PAIRS))
    ap.add_argument("--warm-rounds", type=int, default=0, help="warm timings only, this many processes per tree")
    a = ap.parse_args()
    if a.warm_rounds:
        return warm_rounds(a, a.warm_rounds)
    print("| engine:kind | cold old [s] | cold new [s] | new/old | warm old [ms] | warm new [ms] | new/old |")
    print("|---|---|---|---|---|---|---|")
    for pair in a.pairs.split(","):
        o = run(a.old, pair, a.repeats)
        n = run(a.new, pair, a.repeats)
        print(f"| {pair} | {o['cold']:.1f} | {n['cold']:.1f} | {n['cold'] / o['cold']:.2f} | {o['warm'] * 1e3:.1f} | "
              f"{n['warm'] * 1e3:.1f} | {n['warm'] / o['warm']:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
