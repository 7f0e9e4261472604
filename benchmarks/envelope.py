"""The operating envelope of issue 20 (section 1): hybrid-smc and the tuned pid along each axis.

Each axis moves one property of ``realistic-test1`` (30 s runs of its sine, the scenario's own
design: no ``[controller.design]`` entry for hybrid-smc) away from the built-in value; the other
properties stay at the built-in's. The controller keeps the built-in's nominal model (as the
studies do: :func:`gearplay.studies.uncertainty.keep_nominal`), except on the axes that change
what the designer knows (control rate, torque limit; gap, mesh and friction are the drive's own
design data, so there the nominal model moves with the plant). The pid is the built-in
``realistic-test1-pid-free`` (the rms-optimal pid ``gearplay tune`` found: motor encoder, backlash
compensation), with the same change.

Targets (issue 20, after 5 s): both encoders rms <= max(2e-3 rad, 5 load counts), max <= 1e-2
rad, impact <= 0.05 rad/s, hf_rms <= 2.5 % of the torque limit; motor encoder only rms <= 5e-3,
max <= 2e-2, impact <= 0.1.

``--reference steps`` runs realistic-test2's steps instead (100 s: 1, -2, 0.5, -1.5, -0.75 rad at
0, 15, 35, 55, 75 s) with the step targets of issue 20 as its Monte Carlo protocol checks them:
overshoot <= 5 %, steady-state error <= 2e-3 rad, settling (2 %) within 1.5 s of the moment the
shaped step comes to rest (hybrid-smc's profile, :func:`gearplay.control.profile.rest_to_rest` with the
point's design; the pid is measured against the same moment), impact <= 0.05 rad/s (0.1 with the motor encoder only), hf_rms <= 2.5 % of
the torque limit with both encoders.

Run::

    .venv/bin/python benchmarks/envelope.py            # runs (about 1 min on 2 cores), envelope.json
    .venv/bin/python benchmarks/envelope.py --replot   # figures + table from envelope.json
    .venv/bin/python benchmarks/envelope.py --reference steps   # envelope_steps.json, envelope_steps_<axis>.png
    .venv/bin/python benchmarks/envelope.py --reference steps --perturb 7   # each point in 8 runs: envelope_steps_perturbed.json

A single run at a point is one draw of what the quantisation and the event timing make of it: where a metric sits
near its target (a braking landing at 0.046 rad/s against 0.05), moving the initial load angle by a twentieth of a
count moves it across. ``--perturb N`` counts, per point, the runs beyond a target among 1 + N such runs.

Writes ``benchmarks/envelope.json``, ``docs/figures/envelope_<axis>.png`` and prints the markdown
table of docs/robustness.md ("The envelope").
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from dataclasses import replace

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "envelope.json")
FIG = os.path.join(HERE, "..", "docs", "figures")
BASE = "realistic-test1"
PID = "realistic-test1-pid-free"
DURATION = 30.0
TAU = 2 * math.pi
MU = 4.0**2 * 0.02 * 0.165 / (4.0**2 * 0.02 + 0.165)  # load-side reduced inertia of the drive [kg m^2]


def _mesh(f_hz, zeta=0.05):
    k = MU * (TAU * f_hz) ** 2
    return {"plant.mesh_stiffness": k, "plant.mesh_damping": 2 * zeta * math.sqrt(k * MU)}


def _noise(n):
    return {"sensors.motor_noise": n * TAU / 65536, "sensors.load_noise": n * TAU / 262144}


def _friction(x, ratio=1.5, tlim=0.4, N=4.0):
    return {"plant.motor_coulomb": x * tlim, "plant.load_coulomb": x * N * tlim,
            "plant.motor_static": ratio * x * tlim, "plant.load_static": ratio * x * N * tlim}


#: axis -> (label, unit, [(value, overrides, keep_nominal)])
AXES = {
    "rate": ("control rate", "Hz", [(f, {"controller.sample_rate": float(f)}, False) for f in (1000, 2000, 5000, 10000, 20000)]),
    "motor_counts": ("motor encoder", "bits", [(b, {"sensors.motor_counts": 2**b}, True) for b in (12, 14, 16, 18, 20, 22)]),
    "load_counts": ("load encoder", "bits (0: none)", [(b, {"sensors.load_counts": 2**b}, True) for b in (14, 16, 18, 20, 22, 24)]
                    + [(0, {"sensors.load_encoder": False}, True)]),
    "delay": ("delay", "samples", [(d, {"sensors.delay": d}, True) for d in (0, 1, 2, 3)]),
    "lag": ("current loop", "ms", [(t * 1e3, {"actuator.lag": t}, True) for t in (2e-5, 1e-4, 2e-4, 5e-4, 1e-3)]),
    "rate_limit": ("torque rate limit", "N m/s", [(r, {"actuator.rate_limit": r}, True) for r in (100.0, 300.0, 1000.0, 1e4)]),
    "noise": ("encoder noise", "counts rms", [(n, _noise(n), True) for n in (0.0, 0.5, 1.0, 2.0, 3.0)]),
    "mesh": ("mesh contact mode", "Hz (0: rigid)", [(f, _mesh(f), False) for f in (10, 30, 100, 300, 1000)]
             + [(0, {"rigid": True}, False)]),
    "mesh_zeta": ("mesh damping ratio", "", [(z, _mesh(34.2, z), False) for z in (0.01, 0.05, 0.1, 0.3)]),
    "friction": ("Coulomb friction", "% of the torque limit", [(100 * x, _friction(x), False) for x in (0.0, 0.025, 0.05, 0.1, 0.15)]),
    "breakaway": ("breakaway / Coulomb", "", [(r, _friction(0.05, r), False) for r in (1.0, 1.5, 2.0)]),
    "gap": ("gap beta", "rad", [(b, {"plant.backlash": b}, False) for b in (0.01, 0.03, 0.1, 0.3, 0.5)]),
    "inertia": ("true inertias / model", "", [(1 + e, {"plant.motor_inertia": 0.02 * (1 + e), "plant.load_inertia": 0.165 * (1 + e)}, True)
                                               for e in (-0.35, -0.15, 0.0, 0.15, 0.35)]),
    "damping": ("true dampings / model", "", [(1 + e, {"plant.motor_damping": 0.002 * (1 + e), "plant.load_damping": 0.007 * (1 + e)}, True)
                                               for e in (-0.5, 0.0, 0.5)]),
}
KEYS = ("load_tracking.rms_after_5s", "load_tracking.max_abs_after_5s", "max_impact_velocity", "motor_torque.hf_rms")
CONTROLLERS = (("hybrid-smc", BASE), ("pid (tuned)", PID))
#: --reference steps: realistic-test2's steps on the same drive (realistic-test2 is realistic-test1 with them)
STEPS = {"reference.kind": "steps", "reference.times": [0.0, 15.0, 35.0, 55.0, 75.0],
         "reference.values": [1.0, -2.0, 0.5, -1.5, -0.75]}
STEP_KEYS = ("steps.max_overshoot_pct", "steps.max_steady_state_error", "settling_after_rest",
             "max_impact_velocity", "motor_torque.hf_rms")
STEP_DURATION = 100.0
NAMES = {"load_tracking.rms_after_5s": "rms after 5 s [rad]", "load_tracking.max_abs_after_5s": "max after 5 s [rad]",
         "max_impact_velocity": "max impact [rad/s]", "motor_torque.hf_rms": "hf_rms [N m]",
         "steps.max_overshoot_pct": "overshoot [%]", "steps.max_steady_state_error": "steady-state error [rad]",
         "settling_after_rest": "settling (2 %) after the profile's rest [s]"}


def _rest_times(sc) -> list:
    """[s] for each step of ``sc``: when hybrid-smc's shaped step (control.profile.rest_to_rest with the
    scenario's design) comes to rest, from the step's time (0 where the step is not shaped)."""
    from gearplay.control.hybrid_design import design_hybrid
    from gearplay.control.profile import rest_to_rest

    d = design_hybrid(sc)
    out, x0 = [], 0.0
    for x1 in sc.reference.values:
        tau = 0.0
        if d.step_profile:
            afric = d.coast_friction + d.coast_push_accel  # the coast's deceleration (with the push of item 26)
            while tau < 20.0 and rest_to_rest(x0, x1, tau, d.a_ref, d.coast_time, d.coast_damping, afric) != (x1, 0.0, 0.0):
                tau += 1e-3
        out.append(tau)
        x0 = x1
    return out


def _settling_after_rest(m: dict, rest: list) -> float:
    """The worst settling time (2 %) of the steps counted from their profile's rest [s] (+inf: never settled)."""
    worst = -math.inf
    for s, r in zip(m["steps"], rest):
        ts = s["settling_time_2pct"]
        worst = max(worst, math.inf if ts is None else ts - r)
    return worst


def _mode(reference: str) -> tuple:
    """(reference overrides, duration [s], metric keys, json path, figure prefix) of ``reference``."""
    if reference == "steps":
        return STEPS, STEP_DURATION, STEP_KEYS, os.path.join(HERE, "envelope_steps.json"), "envelope_steps"
    return {}, DURATION, KEYS, OUT, "envelope"


def _scenario(name, overrides, keep, reference="sine"):
    import gearplay
    from gearplay.studies.uncertainty import keep_nominal

    ref, duration, _, _, _ = _mode(reference)
    common = {"simulation.duration": duration, **ref}
    base = gearplay.load_scenario(name, overrides=common)
    if overrides.get("rigid"):  # rigid teeth: the file's mesh keys go (an override cannot remove a key)
        return replace(base, plant=base.plant.replace(contact="rigid", mesh_stiffness=0.0, mesh_damping=0.0))
    if keep:
        # the controller keeps the built-in's model; the plant moves
        sc = gearplay.load_scenario(name, overrides={**common, **overrides})
        return replace(keep_nominal(base), plant=sc.plant, sensors=sc.sensors, actuator=sc.actuator)
    return gearplay.load_scenario(name, overrides={**common, **overrides})


def targets(sc, reference="sine") -> dict:
    """The issue's targets for this scenario's sensing (KEYS or STEP_KEYS order), None where there is none."""
    s = sc.sensors
    motor_only = s is not None and not s.load_encoder
    lim = sc.controller.torque_limit
    if reference == "steps":
        return dict(zip(STEP_KEYS, (5.0, 2e-3, 1.5, 0.1 if motor_only else 0.05, None if motor_only else 0.025 * lim)))
    if motor_only:
        return dict(zip(KEYS, (5e-3, 2e-2, 0.1, None)))
    q = TAU / s.load_counts if (s is not None and s.load_counts) else 0.0
    return dict(zip(KEYS, (max(2e-3, 5 * q), 1e-2, 0.05, 0.025 * lim)))


def _row(value, sc, m, reference, rest) -> dict:
    """A point's row: its value, its targets and the metric keys of ``reference`` from the metrics ``m`` (or the error
    of a run that failed); with steps the settling counted from ``rest`` (:func:`_rest_times`)."""
    from gearplay.results.measures import flatten_metrics

    row = {"value": value, "targets": targets(sc, reference)}
    if isinstance(m, dict):
        f = flatten_metrics(m)
        if reference == "steps":
            f["settling_after_rest"] = _settling_after_rest(m, rest)
        row.update({k: f.get(k) for k in _mode(reference)[2]})
    else:
        row["error"] = str(m)
    return row


def run(out_path=OUT, reference="sine") -> dict:
    """Every point of every axis for both controllers; written to ``out_path`` (None: not written)."""
    import gearplay

    jobs, where = [], []
    for axis, (_, _, points) in AXES.items():
        for value, ov, keep in points:
            for label, name in CONTROLLERS:
                jobs.append(_scenario(name, ov, keep, reference))
                where.append((axis, value, label))
    res = gearplay.simulate_batch(jobs, workers=2)
    out: dict = {}
    rest = None
    for (axis, value, label), sc, m in zip(where, jobs, res):
        if reference == "steps" and label == "hybrid-smc":
            rest = _rest_times(sc)  # the pid row of the same point is measured against the same rest
        out.setdefault(axis, {}).setdefault(label, []).append(_row(value, sc, m, reference, rest))
    if out_path is not None:
        with open(out_path, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


#: --perturb N: the k-th extra run of a point starts with the load PERTURB_STEP x k rad off (k = 1..N), a twentieth
#: of a count of the built-ins' 2^18-count load encoder at 1e-6: the same drive and design, another draw of what the
#: quantisation and the event timing make of it
PERTURB_STEP = 1e-6


def perturbed(n: int, reference="sine", out_path=None) -> dict:
    """hybrid-smc at every point, in 1 + ``n`` runs (the point itself, then :data:`PERTURB_STEP` x k of initial load
    angle, k = 1..n): per point the count of runs beyond a target and the worst of each key over the runs."""
    import gearplay

    keys = _mode(reference)[2]
    jobs, where = [], []
    for axis, (_, _, points) in AXES.items():
        for value, ov, keep in points:
            sc = _scenario(BASE, ov, keep, reference)
            for k in range(n + 1):
                x0 = (0.0, 0.0, PERTURB_STEP * k, 0.0)
                jobs.append(sc.replace(simulation=replace(sc.simulation, initial_state=x0)))
                where.append((axis, value))
    res = gearplay.simulate_batch(jobs, workers=2)
    out: dict = {}
    rest: dict = {}
    for (axis, value), sc, m in zip(where, jobs, res):
        if reference == "steps" and (axis, value) not in rest:
            rest[(axis, value)] = _rest_times(sc)
        row = _row(value, sc, m, reference, rest.get((axis, value)))
        pts = out.setdefault(axis, [])
        if not pts or pts[-1]["value"] != value:
            pts.append({"value": value, "targets": row["targets"], "runs": 0, "beyond": 0,
                        "worst": {k: -math.inf for k in keys}})
        p = pts[-1]
        p["runs"] += 1
        p["beyond"] += 0 if passes(row) else 1
        for k in keys:
            v = row.get(k)
            p["worst"][k] = max(p["worst"][k], math.inf if v is None else v)
    if out_path is not None:
        with open(out_path, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


def perturbed_table(data, reference="sine") -> str:
    """The points with a run beyond a target: runs beyond, and the worst over the runs of each target's key."""
    keys = _mode(reference)[2]
    lines = ["| axis | value | runs beyond a target | worst " + " / ".join(NAMES[k] for k in keys) + " |",
             "|---|---|---|---|"]
    n_pts = n_ok = 0
    for axis, (label, unit, _) in AXES.items():
        for p in data[axis]:
            n_pts += 1
            if p["beyond"] == 0:
                n_ok += 1
                continue
            worst = " / ".join(f"{p['worst'][k]:.2g}" for k in keys)
            lines.append(f"| {label} | {p['value']:g} | {p['beyond']} of {p['runs']} | {worst} |")
    lines.append(f"\n{n_ok} of {n_pts} points have every run inside every target.")
    return "\n".join(lines)


def passes(row) -> bool:
    return "error" not in row and all(t is None or (row[k] is not None and row[k] <= t)
                                      for k, t in row["targets"].items())


def plot(data, reference="sine") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    _, duration, keys, _, prefix = _mode(reference)
    os.makedirs(FIG, exist_ok=True)
    for axis, (label, unit, _) in AXES.items():
        fig, axs = plt.subplots(1, len(keys), figsize=(3.25 * len(keys), 3.1))
        for ctrl, marker in (("hybrid-smc", "o-"), ("pid (tuned)", "s--")):
            rows = data[axis][ctrl]
            xs = list(range(len(rows)))
            for ax, k in zip(axs, keys):
                ys = [r.get(k) if r.get(k) is not None and math.isfinite(r[k]) else float("nan") for r in rows]
                if k == "settling_after_rest":  # a time, negative where the load settles before the profile rests
                    ax.plot(xs, ys, marker, label=ctrl)
                else:
                    ax.semilogy(xs, [max(y, 1e-9) for y in ys], marker, label=ctrl)
                if ctrl == "hybrid-smc":
                    tg = [r["targets"][k] if r["targets"][k] is not None else float("nan") for r in rows]
                    ax.plot(xs, tg, "k:", lw=1, label="target (hybrid-smc's sensing)")
                ax.set_xticks(xs, [f"{r['value']:g}" for r in rows], fontsize=8)
                ax.set_title(NAMES[k], fontsize=9)
                ax.grid(True, alpha=0.3)
        for ax in axs:
            ax.set_xlabel(f"{label} [{unit}]" if unit else label, fontsize=8)
        axs[0].legend(fontsize=7)
        what = "realistic-test2's steps" if reference == "steps" else "realistic-test1"
        fig.suptitle(f"{what} ({duration:g} s): {label}", fontsize=10)
        fig.tight_layout()
        fig.savefig(os.path.join(FIG, f"{prefix}_{axis}.png"), dpi=90)
        plt.close(fig)


def table(data, reference="sine") -> str:
    keys = _mode(reference)[2]
    what = "overshoot / sse / settling / impact / hf" if reference == "steps" else "rms / max / impact / hf"
    lines = [f"| axis | values | hybrid-smc meets every target at | worst hybrid-smc {what} | pid (tuned) meets at |",
             "|---|---|---|---|---|"]
    for axis, (label, unit, _) in AXES.items():
        h, p = data[axis]["hybrid-smc"], data[axis]["pid (tuned)"]
        vals = ", ".join(f"{r['value']:g}" for r in h)
        ok_h = ", ".join(f"{r['value']:g}" for r in h if passes(r)) or "none"
        ok_p = ", ".join(f"{r['value']:g}" for r in p if passes(r)) or "none"
        worst = " / ".join(f"{max((r.get(k) if r.get(k) is not None else math.inf) for r in h):.2g}" for k in keys)
        name = f"{label} [{unit}]" if unit else label
        lines.append(f"| {name} | {vals} | {ok_h} | {worst} | {ok_p} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--replot", action="store_true", help="figures and table from the committed json")
    ap.add_argument("--reference", choices=("sine", "steps"), default="sine",
                    help="realistic-test1's sine (default) or realistic-test2's steps")
    ap.add_argument("--perturb", type=int, default=0, metavar="N",
                    help="hybrid-smc only, each point in 1 + N runs with the initial load angle moved by 1e-6 rad x k: "
                         "how many runs of each point are beyond a target (envelope[_steps]_perturbed.json)")
    args = ap.parse_args(argv)
    out = _mode(args.reference)[3]
    if args.perturb > 0:
        data = perturbed(args.perturb, args.reference, out.replace(".json", "_perturbed.json"))
        print(perturbed_table(data, args.reference))
        return 0
    if args.replot:
        with open(out) as fh:
            data = json.load(fh)
    else:
        data = run(out, args.reference)
    plot(data, args.reference)
    print(table(data, args.reference))
    return 0


if __name__ == "__main__":
    sys.exit(main())
