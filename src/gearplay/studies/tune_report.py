"""The files of a finished ``gearplay tune``: ``tune.json``, ``tuned.toml``, ``convergence.png``, ``tune.html``.

Everything but the ``execution`` entry of tune.json depends on the journal's rows only, so the
files are the same whatever executed the runs (workers, Dask, a resume).
"""

from __future__ import annotations

import html

from gearplay.textio import atomic_write_text, fmt_num, json_dumps

__all__ = ["tune_document", "write_tune", "print_report", "convergence_figure"]


def _side(ev: dict) -> dict:
    return {k: ev[k] for k in ("objective", "failed", "feasible", "requirements")}


def _unmet(problem, after_set: dict) -> list:
    """One sentence per requirement that the tuned design does not meet on every plant of the set."""
    out = []
    for r in after_set["requirements"]:
        if not r["met"]:
            out.append(f"no design found meets {r['require']} on every plant of the set: the best found has "
                       f"worst {fmt_num(r['worst'], 4)} ({r['passed']} of {r['plants']} plants pass)")
    return out


def tune_document(ctx: dict) -> dict:
    """The content of tune.json (see docs/tuning.md)."""
    problem, loop = ctx["problem"], ctx["loop"]
    best, untuned = loop["best"], loop["untuned"]
    tuned_values = {k.name: best["design"].get(k.name, k.untuned) for k in problem.keys}
    keys = [dict(k.as_dict(), tuned=tuned_values[k.name]) for k in problem.keys]
    doc = {
        "scenario": problem.scenario.name, "controller": problem.scenario.controller.kind, "metric": problem.metric,
        "stat": problem.stat, "requirements": [r.text for r in problem.requirements], "fingerprint": ctx["fingerprint"],
        "settings": ctx["settings"], "keys": keys, "tuned_design": tuned_values,
        "chosen": best.get("label", "untuned"),
        "before": {"set": _side(untuned), "check": ctx["check_before"]},
        "after": {"set": _side(best), "check": ctx["check_after"]},
        "set": loop["plants"], "rounds": loop["rounds"], "stopped": loop["stopped"],
        "converged": loop["stopped"] == "converged", "history": loop["history"], "runs": ctx["runs"],
        "notes": _unmet(problem, best),
        "execution": ctx["execution"],
    }
    if untuned["objective"] and best["objective"] is not None:
        doc["improvement"] = untuned["objective"] / best["objective"] if best["objective"] > 0 else None
    return doc


def convergence_figure(path, doc: dict) -> None:
    """The search objective per generation (best so far and the generation's best/median), rounds, worst cases."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from gearplay.results.plot import save_figure

    reqs = doc["requirements"]
    fig = Figure(figsize=(8.0, 6.5 if reqs else 4.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if reqs else 1, 1, sharex=True, squeeze=False, height_ratios=[3, 2] if reqs else None)[:, 0]
    ax = axes[0]
    h = doc["history"]
    log = doc["settings"]["log_objective"]
    nan = float("nan")
    if h:
        runs = [e["runs"] for e in h]
        ax.plot(runs, [nan if e["generation_median"] is None else e["generation_median"] for e in h], ".", color="0.6",
                label="generation median")
        ax.plot(runs, [nan if e["generation_best"] is None else e["generation_best"] for e in h], "o", ms=3, color="C0",
                label="generation best" + (" (meeting the requirements)" if doc["requirements"] else ""))
        ax.plot(runs, [e["best_objective"] if e["best_feasible"] or not doc["requirements"] else nan for e in h],
                drawstyle="steps-post", color="C3", lw=1.8, label="best so far, on the round's set")
        bad = [(e["runs"], e["best_objective"]) for e in h if doc["requirements"] and not e["best_feasible"]
               and e["best_objective"] is not None]
        if bad:
            ax.plot(*zip(*bad), "x", color="C3", label="best so far misses a requirement")
    for k, r in enumerate(doc["rounds"]):
        ax.axvline(r["runs"], color="k", ls=":", lw=0.8)
        v = r["worst_case"]["metric"]
        if v is not None:
            ax.plot([r["runs"]], [v], "v", color="C1", ms=8, label="worst plant found in the box (end of a round)" if k == 0 else None)
    before = doc["before"]["set"]["objective"]
    if before is not None:
        ax.axhline(before, color="C2", ls="--", lw=1.2, label=f"untuned, {doc['stat']} on the final set")
    after = doc["after"]["set"]["objective"]
    if after is not None:
        ax.axhline(after, color="C3", ls="--", lw=1.2, label=f"tuned, {doc['stat']} on the final set")
    ax.set_yscale("log" if log else "linear")
    if reqs:
        _requirement_panel(axes[1], doc)
    axes[-1].set_xlabel("runs")
    ax.set_ylabel(f"{doc['stat']} of {doc['metric']}")
    ax.set_title(f"gearplay tune: {doc['controller']} on {doc['scenario']} ({len(doc['rounds'])} rounds, {doc['stopped']})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    save_figure(fig, path)


def _requirement_panel(ax, doc: dict) -> None:
    """Each requirement's worst value over the set for the best design so far, as a ratio to its bound."""
    h = doc["history"]
    for j, text in enumerate(doc["requirements"]):
        bound = doc["settings"]["requirement_bounds"][j]
        ys = [e["best_requirements"][j] / bound if e["best_requirements"][j] is not None and bound else float("nan")
              for e in h]
        ax.plot([e["runs"] for e in h], ys, drawstyle="steps-post", marker="o", ms=3, color=f"C{4 + j}", lw=1.6,
                label=f"{text}: worst on the set / bound")
    ax.axhline(1.0, color="k", lw=1.0, ls="--", label="bound")
    ax.set_yscale("log")
    ax.set_ylabel("best so far: worst / bound")
    ax.set_title("requirements (met below the dashed line, for <=)", fontsize="medium")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")


def _rows(doc: dict) -> list:
    b, a = doc["before"], doc["after"]
    rows = [[f"{doc['stat']} of {doc['metric']}", fmt_num(b["set"]["objective"], 4), fmt_num(a["set"]["objective"], 4),
             fmt_num(b["check"]["objective"], 4), fmt_num(a["check"]["objective"], 4)]]
    for rb, ra, cb, ca in zip(b["set"]["requirements"], a["set"]["requirements"], b["check"]["requirements"],
                              a["check"]["requirements"]):
        rows.append([f"require {rb['require']}: worst (plants passing)"] + [
            f"{fmt_num(r['worst'], 4)} ({r['passed']}/{r['plants']})" for r in (rb, ra, cb, ca)])
    rows.append(["failed runs", b["set"]["failed"], a["set"]["failed"], b["check"]["failed"], a["check"]["failed"]])
    return rows


def write_tune(tmp, ctx: dict) -> dict:
    """Write the four files into ``tmp``; returns the tune.json document."""
    from gearplay.scenario import scenario_to_toml
    from gearplay.studies.figures import _table
    from gearplay.studies.tune_space import design_scenario

    doc = tune_document(ctx)
    tuned = design_scenario(ctx["problem"].scenario, doc["tuned_design"])
    atomic_write_text(tmp / "tuned.toml", scenario_to_toml(tuned))
    atomic_write_text(tmp / "tune.json", json_dumps(doc))
    convergence_figure(tmp / "convergence.png", doc)
    n_set, n_chk = len(doc["set"]), doc["after"]["check"]["draws"]
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>gearplay tune: {html.escape(doc['controller'])} on {html.escape(doc['scenario'])}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}"
        "th{background:#eee}img{max-width:100%;border:1px solid #ddd}</style></head><body>",
        f"<h1>gearplay tune: {html.escape(doc['controller'])} on {html.escape(doc['scenario'])}</h1>",
        f"<p>{html.escape(doc['stat'])} of <code>{html.escape(doc['metric'])}</code> over a set of {n_set} plants, "
        f"{len(doc['rounds'])} rounds ({html.escape(doc['stopped'])}), {doc['runs']['total']} runs. "
        f"Tuned design: {html.escape(doc['chosen'])}. Files: tuned.toml (run it with <code>gearplay run</code>), tune.json.</p>",
    ]
    parts += [f"<p><b>{html.escape(n)}</b></p>" for n in doc["notes"]]
    parts.append("<h2>before / after</h2>" + _table(["", "untuned, set", "tuned, set", f"untuned, {n_chk} draws",
                                                     f"tuned, {n_chk} draws"], _rows(doc)))
    parts.append("<h2>keys</h2>" + _table(["key", "range", "scale", "untuned", "tuned"], [
        [k["key"], f"{fmt_num(k['lo'], 4)} .. {fmt_num(k['hi'], 4)} ({k['range_from']})", k["scale"],
         fmt_num(k["untuned"], 4), fmt_num(k["tuned"], 4)] for k in doc["keys"]]))
    parts.append("<h2>rounds</h2>" + _table(["round", "set", "generations", "objective on the set", "worst case found", "converged"], [
        [j + 1, r["set_size"], r["generations"], fmt_num(r["objective"], 4), fmt_num(r["worst_case"]["metric"], 4),
         "yes" if r["converged"] else "no"] for j, r in enumerate(doc["rounds"])]))
    parts.append("<h2>convergence</h2><img src='convergence.png' alt='convergence'>")
    parts.append("</body></html>\n")
    atomic_write_text(tmp / "tune.html", "\n".join(parts))
    return doc


def print_report(doc: dict, out, names) -> None:
    """The console summary of a finished tune."""
    b, a = doc["before"], doc["after"]
    r = doc["runs"]
    print(f"{r['total']} runs in {doc['execution']['wall_s']:.1f} s ({r['from_journal']} from the journal), "
          f"{len(doc['rounds'])} rounds: {doc['stopped']}; set of {len(doc['set'])} plants")
    print(f"  {doc['stat']} of {doc['metric']}: set {fmt_num(b['set']['objective'], 4)} -> {fmt_num(a['set']['objective'], 4)}, "
          f"{a['check']['draws']} fresh draws {fmt_num(b['check']['objective'], 4)} -> {fmt_num(a['check']['objective'], 4)}")
    for rb, ra in zip(b["check"]["requirements"], a["check"]["requirements"]):
        print(f"  require {ra['require']}: fresh draws passing {rb['passed']} -> {ra['passed']} of {ra['plants']}")
    print("  tuned: " + ", ".join(f"{k} = {fmt_num(v, 4)}" for k, v in doc["tuned_design"].items()))
    for n in doc["notes"]:
        print(f"  {n}")
    print(f"  wrote {', '.join(names)} to {out}")
