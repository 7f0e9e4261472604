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
per encoder and hybrid-smc's two points. The unconstrained winner (the lower worst rms on the
fresh draws of the two encoders) is written as the built-in ``realistic-test1-pid-free`` (the
rms-optimal pid that ``gearplay paper`` also compares with); ``--no-write`` leaves it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
from tune_baseline import KEYS, SETS, tuned_data  # noqa: E402  (the same keys and encoders as the baseline)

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
    return {"controller": "pid", "encoder": which, "limit": limit, "rms_worst": chk["objective"], "folder": str(folder),
            "impact_worst": chk["requirements"][0]["worst"], "feasible_on_check": chk["requirements"][0]["met"],
            "design": doc["tuned_design"], "runs": doc["runs"]["total"], "wall_s": time.perf_counter() - t0}


def hybrid_point(which: str, a, out: Path) -> dict:
    """hybrid-smc on the tunes' check draws (``gearplay study --seed seed+1``): its worst rms and impact."""
    from gearplay.apps.cli import main

    folder = out / f"hybrid-smc-{which}"
    if (folder / "runs.parquet").exists():  # the same study, run before (a study is deterministic)
        return _hybrid_row(which, folder, 0.0)
    argv = ["study", "realistic-test1", "--draws", str(a.check_draws), "--seed", str(a.seed + 1), "--set",
            f"simulation.duration={a.duration:g}", *SETS[which], "--workers", str(a.workers), "--quiet",
            "--out", str(folder)]
    t0 = time.perf_counter()
    if main(argv) != 0:
        raise SystemExit(f"gearplay study (hybrid-smc, {which}) failed")
    return _hybrid_row(which, folder, time.perf_counter() - t0)


def _hybrid_row(which: str, folder: Path, wall: float) -> dict:
    import pyarrow.parquet as pq

    t = pq.read_table(folder / "runs.parquet").to_pydict()
    ok = [i for i, s in enumerate(t["status"]) if s == "ok"]
    return {"controller": "hybrid-smc", "encoder": which, "limit": None,
            "rms_worst": max(t[METRIC][i] for i in ok), "impact_worst": max(t["max_impact_velocity"][i] for i in ok),
            "runs": len(t[METRIC]), "failed": len(t[METRIC]) - len(ok), "wall_s": wall}


def free_builtin_text(p: dict, a) -> str:
    """realistic-test1 with the unconstrained winner's encoder and design, as a commented TOML built-in."""
    import tomli_w

    which = p["encoder"]
    description = ("realistic-test1 with the pid gearplay tune finds for the worst rms after 5 s over its box, with no "
                   f"impact limit ({'motor encoder only' if which == 'motor' else 'both encoders'})")
    data = tuned_data("realistic-test1-pid-free", description, which, p["design"])
    head = [
        "# Generated by benchmarks/tune_pareto.py (do not edit by hand): the rms-optimal pid of realistic-test1",
        f"# (issue 20 section 5). gearplay tune, pid, keys {KEYS[which]}, {a.duration:g} s runs, budget {a.budget},",
        f"# seed {a.seed}: minimise the worst load_tracking.rms_after_5s over the box, no impact limit; encoder: {which}.",
        f"# On {a.check_draws} fresh draws: worst rms after 5 s {p['rms_worst']:.4g} rad, worst impact {p['impact_worst']:.3g} rad/s.",
        "",
    ]
    return "\n".join(head) + tomli_w.dumps(data)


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
        labels: dict = {}  # designs that land on one point (the limits that bind alike) share one label
        for p in pts:
            at = (round(p["impact_worst"], 4), round(p["rms_worst"], 6))
            labels.setdefault(at, []).append("free" if p["limit"] is None else f"{p['limit']:g}")
        for (x, y), names in labels.items():
            text = "free" if names == ["free"] else "<= " + ", ".join(n for n in names if n != "free")
            ax.annotate(text, (x, y), textcoords="offset points", xytext=(5, 4 if which == "load" else -10), fontsize=7)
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


def _table(points: list) -> None:
    """The points as a markdown table."""
    print("| controller | encoder | impact limit [rad/s] | worst rms after 5 s [rad] | worst impact [rad/s] | "
          "limit met on the draws | runs | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for p in points:
        lim = "-" if p["controller"] == "hybrid-smc" else ("none" if p["limit"] is None else f"{p['limit']:g}")
        met = "-" if p["controller"] == "hybrid-smc" or p["limit"] is None else ("yes" if p["feasible_on_check"] else "no")
        print(f"| {p['controller']} | {p['encoder']} | {lim} | {p['rms_worst']:.3g} | {p['impact_worst']:.3g} | {met} | "
              f"{p['runs']} | {p['wall_s']:.0f} |")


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
    ap.add_argument("--no-write", action="store_true", help="do not write the built-in realistic-test1-pid-free")
    ap.add_argument("--replot", action="store_true", help="only redraw the figure and the table from --out's pareto.json")
    a = ap.parse_args(argv)
    out = Path(a.out)
    limits = [None if s.strip() == "none" else float(s) for s in a.limits.split(",")]
    if a.replot:
        points = json.loads((out / "pareto.json").read_text())
        figure(points, Path(a.figure))
        _table(points)
        return 0
    points = [hybrid_point(w, a, out) for w in ("load", "motor")]
    points += [tune_point(w, lim, a, out) for w in ("load", "motor") for lim in limits]
    out.mkdir(parents=True, exist_ok=True)
    (out / "pareto.json").write_text(json.dumps(points, indent=1) + "\n")
    figure(points, Path(a.figure))
    free = [p for p in points if p["controller"] == "pid" and p["limit"] is None]
    if free and not a.no_write:
        best = min(free, key=lambda p: p["rms_worst"])
        path = ROOT / "src" / "gearplay" / "scenarios" / "realistic-test1-pid-free.toml"
        path.write_text(free_builtin_text(best, a))
        print(f"wrote {path.relative_to(ROOT)} ({best['encoder']} encoder)\n")
    _table(points)
    return 0


if __name__ == "__main__":
    sys.exit(main())
