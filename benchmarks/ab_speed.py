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
ov = {"controller.kind": kind, "controller.sample_rate": rate}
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
}


def run(src: str, pair: str, repeats: int) -> dict:
    name, kind, rate = PAIRS[pair]
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, PYTHONPATH=src, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", CHILD, name, kind, str(rate), str(repeats)], env=env,
                             capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--pairs", default=",".join(PAIRS))
    a = ap.parse_args()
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
