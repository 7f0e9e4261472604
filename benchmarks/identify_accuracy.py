"""The identification campaign of docs/identification.md: random drives, three experiments, the fit's errors.

    python benchmarks/identify_accuracy.py [--cases N] [--seed S] [--duration S] [--json FILE]

Each case (tests/identify/campaign.py: a random plant, rough values for the experiment, one of the
experiments ``gp/gearplay``, ``gp/truth``, ``other/truth``; every fourth case with the motor encoder
only) is identified with the gear ratio pinned (``--fix plant.gear_ratio=N``) and the contact model of
the truth (rigid teeth or an elastic mesh). Prints the per-parameter table (target, median and worst
error, within target, true value inside the 95 % interval) as Markdown, and the wall time per fit.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "identify"))
import campaign  # noqa: E402


def run(cases: int, seed: int, duration: float, kinds=campaign.KINDS, motor_only_every: int = 4):
    from gearplay.identify.fit import FitSettings, identify

    rows, runs = [], []
    for i in range(cases):
        kind = kinds[i % len(kinds)]
        load = (i % motor_only_every) != motor_only_every - 1
        case = campaign.make_case(seed + i, kind, load_encoder=load, duration=duration)
        model = "elastic" if "mesh_stiffness" in case.true else "rigid"
        t0 = time.perf_counter()
        ident = identify(case.log, FitSettings(model=model, fixed=(("gear_ratio", case.true["gear_ratio"]),)))
        wall = time.perf_counter() - t0
        r = campaign.evaluate(case, ident)
        runs.append({"case": case.name, "model": model, "wall_s": wall, "lack_of_fit": ident.unc.scale,
                     "not_identifiable": sorted(ident.not_identifiable), "rows": r})
        rows += [(case.name, load) + x for x in r]
        print(f"{case.name:28s} {model:7s} {wall:5.1f} s  " + "  ".join(
            f"{k}={'n.i.' if e is None else f'{100 * e:+.1f}%'}{'' if ins is None else ('' if ins else '!')}"
            for k, _, _, e, ins, _ in r), flush=True)
    return rows, runs


def table(rows) -> str:
    """The Markdown table: per parameter (and sensing), target, cases, median / worst |error|, within target,
    inside the 95 % interval, not identifiable."""
    out = ["| parameter | encoders | target | cases | median error | worst error | within target | true inside 95 % interval | reported not identifiable |",
           "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for load, tg in ((True, campaign.TARGETS), (False, campaign.TARGETS_MOTOR_ONLY)):
        for k in list(tg) + (["mesh_damping"] if load else []):
            sel = [r for r in rows if r[1] == load and r[2] == k]
            if not sel:
                continue
            err = np.array([abs(r[5]) for r in sel if r[5] is not None])
            ins = [r[6] for r in sel if r[6] is not None]
            ni = sum(1 for r in sel if not r[7])
            target = tg.get(k)
            within = f"{int(np.sum(err <= target))} / {len(err)}" if target and len(err) else "-"
            out.append(f"| {k} | {'both' if load else 'motor only'} | {f'{100 * target:.0f} %' if target else '-'} | "
                       f"{len(sel)} | {f'{100 * np.median(err):.2f} %' if len(err) else '-'} | "
                       f"{f'{100 * err.max():.2f} %' if len(err) else '-'} | {within} | "
                       f"{f'{sum(ins)} / {len(ins)}' if ins else '-'} | {ni} |")
    return "\n".join(out)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cases", type=int, default=12)
    p.add_argument("--seed", type=int, default=100)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--json", default=None)
    a = p.parse_args(argv)
    rows, runs = run(a.cases, a.seed, a.duration)
    print()
    print(table(rows))
    ins = [r[6] for r in rows if r[6] is not None]
    print(f"\ntrue value inside the reported 95 % interval: {sum(ins)} / {len(ins)} = {100 * sum(ins) / max(1, len(ins)):.0f} %")
    walls = [r["wall_s"] for r in runs]
    print(f"wall per fit: median {np.median(walls):.1f} s, max {np.max(walls):.1f} s")
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"runs": runs}, f, indent=1, default=float)
    return 0


if __name__ == "__main__":
    sys.exit(main())
