"""Point-to-point moves near the torque limit on realistic-test1 (docs/robustness.md, "The envelope").

realistic-test1 (both encoders, the scenario's own design) with quintic moves of 1 s,
0 -> A -> 0 -> -A -> 0, starting 10 s apart, 40 s in all. A is chosen so that the quintic's peak
acceleration, 10 sqrt(3) / 3 A / T^2, needs ``share`` of the torque limit on the rigid pair:

    a_peak = (share N T_lim - F_c,l - N F_c,m) / (J_l + N^2 J_m)     [rad/s^2, load side]

(Table 2 inertias, N = 4, T_lim = 0.4 N m, Coulomb frictions F_c,l = 0.02 and F_c,m = 0.004 N m).
Prints one row per share: the worst overshoot,
settling time (2 %, from each move's start; issue 20's target is 1.5 s after the 1 s move ends),
steady-state error, the largest impact speed and motor_torque.hf_rms, with the issue's targets
checked.

    python benchmarks/moves.py [--shares 0.3,0.6,0.9,1.2] [--set KEY=VALUE ...] [--perturb N]

``--perturb N`` runs each share 1 + N times, the initial load angle moved by 1e-6 rad x k (k = 0..N, as
``benchmarks/envelope.py --perturb``), and prints per share the runs beyond a target and the worst of each column.
"""

from __future__ import annotations

import argparse
import math

import gearplay

TARGETS = {"overshoot_pct": 5.0, "settling_s": 2.5, "sse_rad": 2e-3, "impact": 0.05, "hf_rms": 0.01}


def move_amplitude(sc, share: float, transition: float = 1.0) -> float:
    """A [rad, load side] of a quintic move of ``transition`` s whose peak acceleration needs ``share`` of the limit."""
    p = sc.nominal
    n = p.gear_ratio
    a_peak = (share * n * sc.controller.torque_limit - p.load_coulomb - n * p.motor_coulomb) / (p.load_inertia + n * n * p.motor_inertia)
    return a_peak * transition**2 / (10.0 * math.sqrt(3.0) / 3.0)


PERTURB_STEP = 1e-6  # [rad] of initial load angle per perturbed run (--perturb)


def scenario(share: float, overrides: dict):
    """realistic-test1 with the four moves at ``share`` of the torque limit."""
    base = gearplay.load_scenario("realistic-test1")
    a = move_amplitude(base, share)
    ov = {"reference.kind": "point-to-point", "reference.times": [0.0, 10.0, 20.0, 30.0],
          "reference.values": [a, 0.0, -a, 0.0], "reference.transition": 1.0, "simulation.duration": 40.0,
          **overrides}
    return gearplay.load_scenario("realistic-test1", ov)


def row(share: float, overrides: dict) -> dict:
    """The worst step metrics of the four moves at ``share`` of the torque limit."""
    sc = scenario(share, overrides)
    return summary(share, sc, gearplay.metrics(gearplay.simulate(sc)))


def summary(share: float, sc, m: dict) -> dict:
    """A row's columns from the metrics ``m`` of the moves scenario ``sc``."""
    st = m["steps"]
    return {
        "share": share,
        "amplitude": sc.reference.values[0],
        "overshoot_pct": max(s["overshoot_pct"] for s in st),
        "settling_s": max((s["settling_time_2pct"] if s["settling_time_2pct"] is not None else math.inf) for s in st),
        "sse_rad": max(abs(s["steady_state_error"]) for s in st),
        "impact": m["max_impact_velocity"],
        "hf_rms": m["motor_torque"]["hf_rms"],
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shares", default="0.3,0.6,0.9,1.2")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--perturb", type=int, default=0, metavar="N", help="each share in 1 + N runs (initial load angle moved)")
    a = ap.parse_args(argv)
    from gearplay.scenario import parse_overrides

    overrides = parse_overrides(a.set)  # typed as `gearplay run --set` types them
    if a.perturb > 0:
        return perturbed([float(s) for s in a.shares.split(",")], overrides, a.perturb)
    print("| moves at | A [rad] | overshoot [%] | settling from the move's start [s] | steady-state error [rad] "
          "| max impact [rad/s] | hf_rms [N m] | beyond |")
    print("|---|---|---|---|---|---|---|---|")
    for share in (float(s) for s in a.shares.split(",")):
        r = row(share, overrides)
        beyond = [k for k, lim in TARGETS.items() if not r[k] <= lim]
        print(f"| {100 * share:.0f} % | {r['amplitude']:.3f} | {r['overshoot_pct']:.3g} | {r['settling_s']:.3g} "
              f"| {r['sse_rad']:.2g} | {r['impact']:.3g} | {r['hf_rms']:.3g} | {', '.join(beyond) or '-'} |")
    return 0



def perturbed(shares: list, overrides: dict, n: int) -> int:
    """Each share in 1 + ``n`` runs (the initial load angle moved by PERTURB_STEP x k): prints the runs beyond a target
    and the worst of each column."""
    from dataclasses import replace

    jobs, where = [], []
    for share in shares:
        sc = scenario(share, overrides)
        for k in range(n + 1):
            jobs.append(sc.replace(simulation=replace(sc.simulation, initial_state=(0.0, 0.0, PERTURB_STEP * k, 0.0))))
            where.append(share)
    print("| moves at | runs beyond a target | worst overshoot [%] / settling [s] / sse [rad] / impact [rad/s] / hf_rms [N m] |")
    print("|---|---|---|")
    worst: dict = {}
    for share, sc, m in zip(where, jobs, gearplay.simulate_batch(jobs, workers=2)):
        r = summary(share, sc, m)
        w = worst.setdefault(share, {"beyond": 0, "runs": 0, **{k: -math.inf for k in TARGETS}})
        w["runs"] += 1
        w["beyond"] += any(not r[k] <= lim for k, lim in TARGETS.items())
        for k in TARGETS:
            w[k] = max(w[k], r[k])
    for share, w in worst.items():
        print(f"| {100 * share:.0f} % | {w['beyond']} of {w['runs']} | " + " / ".join(f"{w[k]:.3g}" for k in TARGETS) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
