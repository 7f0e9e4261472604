"""The files of a finished study, built from its journal into a temporary folder (then moved into ``--out``).

``runs.parquet`` and ``draws.csv`` (:mod:`gearplay.studies.tables`),
``summary.json`` (:func:`build_summary`), the figures and ``study.html``
(:mod:`gearplay.studies.figures`). Everything here depends on the rows only,
which depend on (study, run index) only: the files are the same whatever
executed the runs, except the ``execution`` entry of summary.json (backend,
workers, wall time, runs taken from the journal).
"""

from __future__ import annotations

import numpy as np

from gearplay.studies import figures as F
from gearplay.studies.search import rank_rows, sobol_indices
from gearplay.studies.tables import metric_stats, read_column, requirement_stats, table_columns, write_csv, write_parquet
from gearplay.textio import atomic_write_text, fmt_num, json_dumps

__all__ = ["write_study", "build_summary"]


def _status_counts(status: np.ndarray) -> dict:
    return {"runs": int(status.size), "ok": int(np.sum(status == "ok")), "diverged": int(np.sum(status == "diverged")),
            "refused": int(np.sum(status == "refused"))}


def _failures(path, status, runs, limit=100) -> list:
    err = read_column(path, "error")
    bad = np.flatnonzero(status != "ok")[:limit]
    return [{"run": int(runs[k]), "status": str(status[k]), "error": str(err[k])} for k in bad]


def _kind_analysis(ctx, path, runs, status, y) -> tuple[dict, list, list]:
    """(summary entries, tables, figures) specific to the study kind."""
    plan, metric = ctx["plan"], ctx["metric"]
    out, tables, figs = {}, [], []
    if plan.kind == "corners":
        ranked = rank_rows(runs, y, status, limit=min(32, plan.n))
        out["ranking"] = [dict(r, params=plan.values(r["run"])) for r in ranked]
        F.ranking_figure(ctx["tmp"] / "corners.png", metric, ranked, title=f"{plan.n} corners ranked by {metric}, worst first")
        figs.append(("corners, worst first", "corners.png"))
        tables.append(("corners, worst first", ["run", "status", metric, *plan.keys],
                       [[r["run"], r["status"], fmt_num(r["value"], 4)] + [fmt_num(v, 4) for v in plan.values(r["run"]).values()]
                        for r in ranked]))
    elif plan.kind == "sweep":
        rows = [[*(fmt_num(v, 4) if isinstance(v, float) else v for v in plan.table[k]), str(status[k]), fmt_num(y[k], 4)]
                for k in range(plan.n)]
        out["table"] = [{"run": k, **plan.values(k), "status": str(status[k]), metric: (float(y[k]) if np.isfinite(y[k]) else None)}
                        for k in range(plan.n)]
        tables.append(("sweep", [*plan.keys, "status", metric], rows))
        F.sweep_figure(ctx["tmp"] / "sweep.png", metric, plan.keys, plan.table, y)
        figs.append(("sweep" if len(plan.keys) != 2 else "sweep (heat map)", "sweep.png"))
    elif plan.kind == "sobol":
        bounds = [tuple(b[1:]) for b in plan.settings["box"]]
        si = sobol_indices(plan.keys, bounds, y, plan.seed)
        out["sobol"] = si
        if "indices" in si:
            F.sobol_figure(ctx["tmp"] / "sobol.png", metric, si["indices"])
            figs.append(("Sobol' indices", "sobol.png"))
            tables.append(("Sobol' indices (95 % confidence half-widths)", ["field", "S1", "+/-", "ST", "+/-"],
                           [[d["key"], fmt_num(d["S1"], 3), fmt_num(d["S1_conf"], 2), fmt_num(d["ST"], 3), fmt_num(d["ST_conf"], 2)]
                            for d in si["indices"]]))
    elif plan.kind == "worst-case":
        out["search"] = ctx["search"]
        F.search_figure(ctx["tmp"] / "search.png", metric, y)
        figs.append(("worst-case search", "search.png"))
    return out, tables, figs


def build_summary(ctx, path, columns, types) -> tuple[dict, list, list, np.ndarray]:
    """(summary, tables, figures, metric values) of the study whose runs are in ``path`` (runs.parquet)."""
    plan, metric = ctx["plan"], ctx["metric"]
    runs = read_column(path, "run").astype(np.int64)
    status = read_column(path, "status")
    y = read_column(path, metric) if metric in columns else np.full(runs.size, np.nan)
    y = np.where(status == "ok", y, np.nan)
    stats = metric_stats(path, columns, types, plan.keys)
    reqs = requirement_stats(path, ctx["requirements"], columns)
    worst = None
    if np.isfinite(y).any():
        k = int(np.nanargmax(y))
        params = {}
        for c in plan.keys:
            v = read_column(path, c)[k]
            params[c] = v if isinstance(v, str) else float(v)
        worst = {"run": int(runs[k]), "value": float(y[k]), "params": params}
    summary = {
        "kind": plan.kind, "scenario": plan.scenario.name, "fingerprint": ctx["fingerprint"], "settings": plan.settings,
        "metric": metric, **_status_counts(status), "failures": _failures(path, status, runs),
        "worst": worst, "nominal": ctx["nominal_flat"], "metrics": stats,
    }
    if reqs:
        summary["requirements"] = reqs
    extra, tables, figs = _kind_analysis(ctx, path, runs, status, y)
    summary.update(extra)
    return summary, tables, figs, y


def _figures(ctx, path, summary, y, columns) -> list:
    tmp, metric, plan = ctx["tmp"], ctx["metric"], ctx["plan"]
    figs = []
    chosen = list(dict.fromkeys([metric, *(r.key for r in ctx["requirements"])]))
    status = read_column(path, "status")
    for key in chosen:
        vals = read_column(path, key)[status == "ok"] if key in columns else np.array([])
        bounds = [(r.text, r.value) for r in ctx["requirements"] if r.key == key]
        name = f"hist_{F.safe_name(key)}.png"
        F.histogram(tmp / name, key, vals, ctx["nominal_flat"].get(key), bounds, title=f"{key} over {vals.size} ok runs")
        figs.append((f"histogram of {key}", name))
    if plan.keys and plan.kind != "sweep":
        params = {k: read_column(path, k) for k in plan.keys}
        req = summary.get("requirements")
        failing = np.zeros(y.size, dtype=bool)
        if req:
            failing[np.isin(read_column(path, "run").astype(np.int64), req["failing_runs"])] = True
        F.scatter(tmp / "scatter.png", metric, y, params, failing)
        figs.append((f"{metric} vs the parameters", "scatter.png"))
    w = summary.get("worst")
    if w is not None and ctx.get("trajectories") is not None:
        nominal, worst = ctx["trajectories"](w)
        if worst is not None:
            from gearplay.results.plot import overlay_figure

            overlay_figure({"nominal": nominal, f"worst: run {w['run']}": worst}, path=str(tmp / "worst.png"),
                           title=f"worst run {w['run']} ({metric} = {fmt_num(w['value'], 4)}) and the nominal run")
            figs.append(("the worst run next to the nominal one", "worst.png"))
    return figs


def _stats_table(summary) -> tuple:
    rows = []
    for key in [summary["metric"]] + [k for k in summary["metrics"] if k != summary["metric"]][:15]:
        st = summary["metrics"].get(key, {"count": 0})
        if st.get("count"):
            rows.append([key, st["count"], *(fmt_num(st[q], 4) for q in ("mean", "std", "q5", "q50", "q95", "max")),
                         st["max_run"]])
    return ("metrics over the ok runs", ["metric", "count", "mean", "std", "q5", "q50", "q95", "max", "run of max"], rows)


def _requirements_table(summary) -> list:
    req = summary.get("requirements")
    if not req:
        return []
    rows = [[r["require"], r["passed"], r["failing"], fmt_num(100 * r["pass_rate"], 4) + " %",
             ", ".join(map(str, r["failing_runs"][:20])) + (" ..." if r["failing"] > 20 else "")] for r in req["requirements"]]
    rows.append(["all", req["passed"], req["failing"], fmt_num(100 * req["pass_rate"], 4) + " %",
                 ", ".join(map(str, req["failing_runs"][:20])) + (" ..." if req["failing"] > 20 else "")])
    return [("requirements", ["require", "pass", "fail", "pass rate", "failing runs"], rows)]


def write_study(tmp, ctx, journal) -> dict:
    """Write every output file of the study into ``tmp``; returns the summary."""
    ctx = dict(ctx, tmp=tmp)
    plan = ctx["plan"]
    columns, types = table_columns(journal.rows(), plan.keys)
    pq_path = tmp / "runs.parquet"
    write_parquet(pq_path, journal.rows(), columns, types)
    write_csv(tmp / "draws.csv", journal.rows(), columns)
    summary, tables, kind_figs, y = build_summary(ctx, pq_path, columns, types)
    figs = _figures(ctx, pq_path, summary, y, columns) + kind_figs
    summary["figures"] = [name for _, name in figs]
    summary["execution"] = ctx["execution"]
    atomic_write_text(tmp / "summary.json", json_dumps(summary))
    F.study_html(tmp / "study.html", summary, figs, [_stats_table(summary), *_requirements_table(summary), *tables])
    return summary
