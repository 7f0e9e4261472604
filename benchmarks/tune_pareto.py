"""The pid Pareto front of realistic-test1 against hybrid-smc: worst rms against worst impact speed over the box.

    python benchmarks/tune_pareto.py [--limits none,1,0.5,0.25,0.1] [--budget 1000] [--duration 30]
                                     [--workers 2] [--seed 1] [--out DIR] [--figure FILE]

For every impact limit L (``none``: unconstrained) and both encoder choices of pid (``load``: both
encoders, keys speed_bandwidth, position_factor, speed_filter; ``motor``: motor encoder only, the
same keys + backlash_compensation), ``gearplay tune`` minimises the worst ``load_tracking.rms_after_5s``
over realistic-test1's [uncertainty] box subject to ``max_impact_velocity <= L`` on every plant
(issue 20 section 5). The unconstrained tune carries the bound ``max_impact_velocity <= 100``, which
never binds, so that its tune.json reports the worst impact too. Each tuned design is checked on
the same 200 fresh draws (seed + 1); hybrid-smc (both encoders, and motor encoder only) is run on
those same draws with ``gearplay study --seed (seed + 1)``. The script prints a markdown table,
writes ``pareto.json`` in ``--out`` (default results/tune_pareto) and the figure (default
docs/figures/pid_pareto.png): worst rms after 5 s against worst impact speed, log-log, pid's front
per encoder and hybrid-smc's two points.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KEYS = {"load": "speed_bandwidth,position_factor,speed_filter",
        "motor": "speed_bandwidth,position_factor,speed_filter,backlash_compensation"}
SETS = {"load": [], "motor": ["--set", "sensors.load_encoder=false"]}
NEVER_BINDS = 100.0  # rad/s: the "unconstrained" tune's bound, only there to report the worst impact
METRIC = "load_tracking.rms_after_5s"


def tune_point(which: str, limit, a, out: Path) -> dict:
    """One tune; the worst rms and impact of its tuned design on the fresh draws, and the tuned design."""
    from gearplay.apps.cli import main

    bound = NEVER_BINDS if limit is None else limit
    folder = out / f"{which}-{'none' if limit is None else f'{limit:g}'}"
    argv = ["tune", "realistic-test1", "--controller", "pid", "--keys", KEYS[which], "--metric", METRIC,
            "--require", f"max_impact_velocity<={bound:g}", "--set", f"simulation.duration={a.duration:g}",
            *SETS[which], "--budget", str(a.budget), "--workers", str(a.workers), "--seed", str(a.seed),
            "--out", str(folder), "--quiet"]
    t0 = time.perf_counter()
    if main(argv) != 0:
        raise SystemExit(f"gearplay tune ({which}, limit {limit}) failed")
    doc = json.loads((folder / "tune.json").read_text())
    chk = doc["after"]["check"]
    return {"controller": "pid", "encoder": which, "limit": limit, "rms_worst": chk["objective"],
            "impact_worst": chk["requirements"][0]["worst"], "feasible_on_check": chk["requirements"][0]["met"],
            "design": doc["tuned_design"], "runs": doc["runs"]["total"], "wall_s": time.perf_counter() - t0}


def hybrid_point(which: str, a, out: Path) -> dict:
    """hybrid-smc on the tunes' check draws (``gearplay study --seed seed+1``): its worst rms and impact."""
    import pyarrow.parquet as pq

    from gearplay.apps.cli import main

    folder = out / f"hybrid-smc-{which}"
    argv = ["study", "realistic-test1", "--draws", str(a.check_draws), "--seed", str(a.seed + 1), "--set",
            f"simulation.duration={a.duration:g}", *SETS[which], "--workers", str(a.workers), "--quiet",
            "--out", str(folder)]
    t0 = time.perf_counter()
    if main(argv) != 0:
        raise SystemExit(f"gearplay study (hybrid-smc, {which}) failed")
    t = pq.read_table(folder / "runs.parquet").to_pydict()
    ok = [i for i, s in enumerate(t["status"]) if s == "ok"] if "status" in t else range(len(t[METRIC]))
    return {"controller": "hybrid-smc", "encoder": which, "limit": None,
            "rms_worst": max(t[METRIC][i] for i in ok), "impact_worst": max(t["max_impact_velocity"][i] for i in ok),
            "runs": len(t[METRIC]), "failed": len(t[METRIC]) - len(ok), "wall_s": time.perf_counter() - t0}


def figure(points: list, path: Path) -> None:
    """Worst rms against worst impact, log-log: pid's front per encoder, hybrid-smc's points."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for which, marker in (("load", "o"), ("motor", "s")):
        pts = sorted((p for p in points if p["controller"] == "pid" and p["encoder"] == which),
                     key=lambda p: p["impact_worst"])
        ax.plot([p["impact_worst"] for p in pts], [p["rms_worst"] for p in pts], marker=marker, ls="-",
                label=f"pid tuned, {'both encoders' if which == 'load' else 'motor encoder + backlash comp.'}")
        for p in pts:
            ax.annotate("free" if p["limit"] is None else f"<= {p['limit']:g}", (p["impact_worst"], p["rms_worst"]),
                        textcoords="offset points", xytext=(4, 4), fontsize=7)
    for p in (p for p in points if p["controller"] == "hybrid-smc"):
        ax.plot([p["impact_worst"]], [p["rms_worst"]], marker="*", ms=14, ls="none",
                label=f"hybrid-smc, {'both encoders' if p['encoder'] == 'load' else 'motor encoder only'}")
    ax.axvline(0.1, color="0.6", ls=":", lw=1)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("worst impact speed over 200 draws [rad/s]")
    ax.set_ylabel("worst rms after 5 s over 200 draws [rad]")
    ax.set_title("realistic-test1: pid tuned at impact limits vs hybrid-smc", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limits", default="none,1,0.5,0.25,0.1")
    ap.add_argument("--budget", type=int, default=1000)
    ap.add_argument("--check-draws", type=int, default=200)
    ap.add_argument("--duration", type=float, default=30.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default=str(ROOT / "results" / "tune_pareto"))
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "pid_pareto.png"))
    a = ap.parse_args(argv)
    out = Path(a.out)
    limits = [None if s.strip() == "none" else float(s) for s in a.limits.split(",")]
    points = [hybrid_point(w, a, out) for w in ("load", "motor")]
    points += [tune_point(w, lim, a, out) for w in ("load", "motor") for lim in limits]
    out.mkdir(parents=True, exist_ok=True)
    (out / "pareto.json").write_text(json.dumps(points, indent=1) + "\n")
    figure(points, Path(a.figure))
    print("| controller | encoder | impact limit [rad/s] | worst rms after 5 s [rad] | worst impact [rad/s] | "
          "limit met on the draws | runs | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for p in points:
        lim = "-" if p["controller"] == "hybrid-smc" else ("none" if p["limit"] is None else f"{p['limit']:g}")
        met = "-" if p["controller"] == "hybrid-smc" or p["limit"] is None else ("yes" if p["feasible_on_check"] else "no")
        print(f"| {p['controller']} | {p['encoder']} | {lim} | {p['rms_worst']:.3g} | {p['impact_worst']:.3g} | {met} | "
              f"{p['runs']} | {p['wall_s']:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
