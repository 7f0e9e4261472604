"""The one driver against the engines it replaced, on every built-in scenario (issue 19's evidence).

    python benchmarks/compare_engines.py --old <git ref> [--out benchmarks/engine_comparison.md]

Runs every built-in scenario (and the committed-metrics cases: every controller kind on the ideal
built-ins, 16 s) twice: on the old tree (``--old``: a git ref, checked out into a temporary worktree
and run in a subprocess) and on this tree; then compares, row by row and event by event:

* ``state``: max |difference| of theta_m, theta_l [rad] over the output rows;
* ``events``: the counts (they must be equal) and max |difference| of the event times [s];
* ``v dt``: max |dt| |v_rel| over the impacts [rad]: a soft landing (v_rel ~ 1e-5 rad/s) moves its
  time by (state difference) / v_rel, so a time difference is only meaningful against the speed;
* ``1-ulp``: the same quantities between this tree's run and the run of a plant whose load inertia is
  moved by 1e-15 relative (a few ulp, touching every step's arithmetic): the problem's own
  conditioning, the floor under any two correct engines. A run with quantised encoders is
  insensitive to most such changes until one flips a reading; then it follows another, equally
  valid, trajectory (its metrics barely move: compare them, not the states).

The table goes to ``--out`` (markdown); nothing is written without it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

_RUN = r"""
import json, sys, numpy as np, gearplay
cases = json.loads(sys.argv[1])
out = {}
for key, name, over in cases:
    try:
        r = gearplay.simulate(gearplay.load_scenario(name, over))
        m = gearplay.metrics(r)
        lt = m.get("load_tracking") or {}
        out[key] = {"x": r.data[:, [1, 3]].tolist(), "ev": r.events_raw[:, [0, 1, 3]].tolist(),
                    "rms": lt.get("rms_after_5s") or lt.get("rms"), "impact": m.get("max_impact_velocity")}
    except Exception as e:
        out[key] = {"error": f"{type(e).__name__}: {e}"}
json.dump(out, open(sys.argv[2], "w"))
"""


def cases():
    """(key, scenario, overrides): the built-ins as they are, and the committed-metrics cases."""
    sys.path.insert(0, os.path.join(ROOT, "src"))
    from gearplay.scenario.load import builtin_scenarios

    out = [(name, name, {}) for name in builtin_scenarios()]
    for name in ("paper-test1", "paper-test2", "physical-test1", "physical-test2", "drive-n10"):
        for kind in ("paper-smc", "hybrid-smc", "pid", "none"):
            out.append((f"{name}/{kind}", name, {"controller.kind": kind, "simulation.duration": 16.0}))
        for reading in ("corrected", "literal"):
            if name.startswith("paper"):
                out.append((f"{name}/continuous/{reading}", name, {"controller.kind": "paper-smc",
                            "controller.sample_rate": 0.0, "controller.reading": reading, "simulation.duration": 16.0}))
    return out


def run_tree(src: str, cs: list) -> dict:
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "out.json")
        env = {**os.environ, "PYTHONPATH": src}
        subprocess.run([sys.executable, "-c", _RUN, json.dumps(cs), path], check=True, env=env, cwd=d)
        return json.load(open(path))


def _diff(a: dict, b: dict) -> dict:
    if "error" in a or "error" in b:
        return {"error": a.get("error") or b.get("error"), "same_error": a.get("error") == b.get("error")}
    xa, xb = np.asarray(a["x"]), np.asarray(b["x"])
    ea, eb = np.asarray(a["ev"]).reshape(-1, 3), np.asarray(b["ev"]).reshape(-1, 3)
    d = {"state": float(np.abs(xa - xb).max()) if xa.shape == xb.shape else float("nan"),
         "n_events": (len(ea), len(eb)), "rms": (a["rms"], b["rms"]), "impact": (a["impact"], b["impact"])}
    if len(ea) == len(eb) and len(ea):
        dt = np.abs(ea[:, 0] - eb[:, 0])
        same = bool(np.array_equal(ea[:, 1], eb[:, 1]))
        imp = ea[:, 1] == 1
        d.update(dt=float(dt.max()), vdt=float((dt * np.abs(ea[:, 2]))[imp].max()) if imp.any() else 0.0, types=same)
    return d


def _fmt(v) -> str:
    return "-" if v is None else (f"{v:.3g}" if isinstance(v, float) else str(v))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", required=True, help="git ref of the engines to compare with")
    ap.add_argument("--out", default=None, help="markdown table file (default: print only)")
    args = ap.parse_args(argv)
    cs = cases()
    with tempfile.TemporaryDirectory() as d:
        wt = os.path.join(d, "old")
        subprocess.run(["git", "-C", ROOT, "worktree", "add", "--detach", wt, args.old], check=True,
                       capture_output=True)
        try:
            old = run_tree(os.path.join(wt, "src"), cs)
        finally:
            subprocess.run(["git", "-C", ROOT, "worktree", "remove", "--force", wt], check=False, capture_output=True)
    new = run_tree(os.path.join(ROOT, "src"), cs)
    pert = run_tree(os.path.join(ROOT, "src"), [(k, n, {**o, "plant.load_inertia": _perturbed(n, o)})
                                                 for k, n, o in cs])
    rows = ["| case | state [rad] | events old / new | max event dt [s] | max impact dt v_rel [rad] | 1-ulp: state | "
            "1-ulp: dt [s] | 1-ulp: dt v_rel [rad] | rms old / new [rad] | max impact old / new [rad/s] |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for key, _, _ in cs:
        d, p = _diff(old[key], new[key]), _diff(new[key], pert[key])
        if "error" in d:
            rows.append(f"| {key} | {'same refusal' if d['same_error'] else 'error: ' + d['error']} | | | | | | | | |")
            continue
        rows.append(f"| {key} | {_fmt(d['state'])} | {d['n_events'][0]} / {d['n_events'][1]}"
                    f"{'' if d.get('types', True) else ' (types differ)'} | {_fmt(d.get('dt'))} | {_fmt(d.get('vdt'))} "
                    f"| {_fmt(p.get('state'))} | {_fmt(p.get('dt'))} | {_fmt(p.get('vdt'))} "
                    f"| {_fmt(d['rms'][0])} / {_fmt(d['rms'][1])} | {_fmt(d['impact'][0])} / {_fmt(d['impact'][1])} |")
    text = (f"# The one driver against the engines it replaced ({args.old})\n\n"
            "Every built-in scenario as it is, and the committed-metrics cases (16 s). Generated by "
            "`python benchmarks/compare_engines.py --old " + args.old + " --out benchmarks/engine_comparison.md`."
            "\n\n" + "\n".join(rows) + "\n")
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    return 0


def _perturbed(name, over):
    sys.path.insert(0, os.path.join(ROOT, "src"))
    from gearplay.scenario.load import load_scenario

    return load_scenario(name, over).plant.load_inertia * (1.0 + 1e-15)


if __name__ == "__main__":
    sys.exit(main())
