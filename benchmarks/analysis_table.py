"""The limit-cycle targets of issue 22: predictions (describing functions, harmonic balance) against simulation.

Prints the markdown table of docs/analysis.md ("Limit cycles: the targets"):

    python benchmarks/analysis_table.py > table.md

Cases: the default pid (its design from the nominal model, docs/hybrid-smc.md) on physical-test1,
elastic-test1, drive-n10 and physical-test1 with a Coulomb load friction of 0.005 N m (which stops
its hunting); then, on that drive and on elastic-test1, a pid whose position gain is raised
(``controller.design.position_factor`` lowered from its default 10 to 8, 6, 5, ...) until the
simulation hunts. Every number comes from :func:`gearplay.analysis.limitcycles.limit_cycles`
(predictions and the simulation check on the compiled engine).
"""

from __future__ import annotations

import sys
import time
import warnings

import gearplay
from gearplay.analysis.limitcycles import limit_cycles
from gearplay.textio import fmt_num

FRICTION = {"plant.load_coulomb": 0.005}  # physical-test1's load with Coulomb friction: the default pid no longer hunts
CASES = [
    ("physical-test1", {}),
    ("elastic-test1", {}),
    ("drive-n10", {}),
    ("physical-test1", FRICTION),
]
FACTORS = (8.0, 6.0, 5.0, 4.0, 3.0, 2.0)  # controller.design.position_factor (default 10): K_p = omega_v / factor
RAISED = [("physical-test1", FRICTION), ("elastic-test1", {})]


def _label(name, over):
    return name + "".join(f", {k.split('.')[-1]} = {fmt_num(v, 4)}" for k, v in over.items())


def _run(name, over):
    sc = gearplay.load_scenario(name, {"controller.kind": "pid", **over})
    t0 = time.perf_counter()
    r = limit_cycles(sc)
    return r, time.perf_counter() - t0


def _rows(label, r):
    out = []
    for row in r["rows"]:
        p, s = row["predicted"], row["simulated"]
        sim = s is not None and s.get("cycle")
        pct = lambda x: "-" if x is None else f"{100 * x:+.1f} %"  # noqa: E731
        out.append([label, row["method"],
                    "none" if p is None else fmt_num(p["frequency_hz"], 4), "-" if p is None else fmt_num(p["theta_l"], 4),
                    "-" if row["stable"] is None else ("yes" if row["stable"] else "no"),
                    fmt_num(s["frequency_hz"], 4) if sim else "none", fmt_num(s["theta_l"], 4) if sim else "-",
                    pct(row.get("amplitude_error")), pct(row.get("frequency_error")), row["verdict"],
                    "; ".join(row["notes"]) or "-"])
    return out


def main() -> int:
    warnings.simplefilter("ignore")
    head = ["case", "method", "predicted f [Hz]", "predicted theta_l [rad]", "stable", "simulated f [Hz]",
            "simulated theta_l [rad]", "amplitude error", "frequency error", "verdict", "known poor / notes"]
    rows, times = [], []
    for name, over in CASES:
        r, dt = _run(name, over)
        rows += _rows(_label(name, over), r)
        times.append(dt)
    key = "controller.design.position_factor"
    for name, base in RAISED:
        for f in FACTORS:
            over = {**base, key: f}
            r, dt = _run(name, over)
            times.append(dt)
            if r["observed"]["cycle"]:
                rows += _rows(_label(name, over) + " (raised until it hunts)", r)
                break
            print(f"<!-- {_label(name, over)}: no hunting ({r['observed']['why']}) -->", file=sys.stderr)
    print("| " + " | ".join(head) + " |")
    print("| " + " | ".join("---" for _ in head) + " |")
    for row in rows:
        print("| " + " | ".join(str(x).replace("|", "/") for x in row) + " |")
    print(f"\n<!-- {len(times)} studies, {sum(times):.1f} s -->", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
