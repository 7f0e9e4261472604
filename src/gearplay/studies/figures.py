"""A study's figures and its HTML page (``study.html``, which shows every figure and the tables).

Figures (PNG, matplotlib without pyplot, written atomically):

* ``hist_<metric>.png``: histogram of each chosen metric over the ok runs
  (``--metric`` and the metrics of ``--require``), with the nominal value
  and the requirement's bound;
* ``scatter.png``: the study metric against each parameter (failing runs in red);
* ``worst.png``: the worst run's trajectory next to the nominal one (the
  two are simulated again for the plot: only these trajectories are kept);
* ``sweep.png``: metric vs the swept value (one key), or a heat map (two keys);
* ``sobol.png``: first- and total-order indices; ``corners.png``: the corners
  ranked; ``search.png``: the worst-case search, metric per evaluation.
"""

from __future__ import annotations

import html
import math

import numpy as np

from gearplay.results.plot import save_figure
from gearplay.textio import atomic_write_text, fmt_num

__all__ = ["histogram", "scatter", "sweep_figure", "sobol_figure", "ranking_figure", "search_figure", "study_html",
           "safe_name"]


def safe_name(key: str) -> str:
    return "".join(c if c.isalnum() or c in "._-" else "_" for c in key)


def _fig(w=7.0, h=4.0, rows=1, cols=1):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def histogram(path, key: str, values: np.ndarray, nominal=None, bounds=(), title: str = "") -> None:
    """Histogram of ``values`` (finite ones) with the nominal value and requirement bounds as lines."""
    fig, ax = _fig()
    a = ax[0, 0]
    v = values[np.isfinite(values)]
    if v.size:
        a.hist(v, bins=max(5, min(60, int(math.sqrt(v.size)) + 1)), color="C0", alpha=0.8)
    else:
        a.text(0.5, 0.5, "no finite values", transform=a.transAxes, ha="center")
    if nominal is not None and math.isfinite(nominal):
        a.axvline(nominal, color="k", ls="--", lw=1.2, label=f"nominal {fmt_num(nominal, 4)}")
    for text, b in bounds:
        a.axvline(b, color="C3", lw=1.5, label=f"require {text}")
    a.set_xlabel(key)
    a.set_ylabel("runs")
    if a.get_legend_handles_labels()[0]:
        a.legend(fontsize="small")
    a.grid(True, alpha=0.3)
    fig.suptitle(title or f"{key}: {v.size} runs")
    save_figure(fig, path)


def scatter(path, metric: str, y: np.ndarray, params: dict, failing: np.ndarray, title: str = "") -> None:
    """``metric`` against each parameter; failing runs (``failing`` mask) in red."""
    keys = [k for k, x in params.items() if x.dtype != object]
    n = max(1, len(keys))
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, ax = _fig(4.0 * cols, 3.2 * rows, rows, cols)
    for j, k in enumerate(keys):
        a = ax[j // cols, j % cols]
        x = params[k]
        ok = np.isfinite(y) & ~failing
        a.plot(x[ok], y[ok], ".", ms=3, alpha=0.6, color="C0")
        bad = np.isfinite(y) & failing
        if bad.any():
            a.plot(x[bad], y[bad], ".", ms=4, color="C3", label="fails a requirement")
            a.legend(fontsize="x-small")
        a.set_xlabel(k)
        a.set_ylabel(metric, fontsize="small")
        a.grid(True, alpha=0.3)
    for j in range(len(keys), rows * cols):
        ax[j // cols, j % cols].set_visible(False)
    fig.suptitle(title or f"{metric} vs the parameters")
    save_figure(fig, path)


def sweep_figure(path, metric: str, keys: tuple, table: tuple, y: np.ndarray, title: str = "") -> None:
    """One key: metric vs value (a line); two keys: a heat map over the grid (more keys: vs the first)."""
    fig, ax = _fig()
    a = ax[0, 0]
    if len(keys) == 2:
        xs = list(dict.fromkeys(r[0] for r in table))
        ys = list(dict.fromkeys(r[1] for r in table))
        grid = np.full((len(ys), len(xs)), np.nan)
        for (u, v), val in zip(table, y):
            grid[ys.index(v), xs.index(u)] = val
        im = a.imshow(grid, origin="lower", aspect="auto", cmap="viridis")
        a.set_xticks(range(len(xs)), [fmt_num(x, 3) if isinstance(x, float) else str(x) for x in xs], fontsize="small",
                     rotation=45)
        a.set_yticks(range(len(ys)), [fmt_num(x, 3) if isinstance(x, float) else str(x) for x in ys], fontsize="small")
        a.set_xlabel(keys[0])
        a.set_ylabel(keys[1])
        fig.colorbar(im, ax=a, label=metric)
    else:
        x = [r[0] for r in table]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in x)
        pos = x if numeric else list(range(len(x)))
        a.plot(pos, y, "o-", color="C0")
        if not numeric:
            a.set_xticks(pos, [str(v) for v in x])
        a.set_xlabel(keys[0])
        a.set_ylabel(metric)
        a.grid(True, alpha=0.3)
    fig.suptitle(title or f"{metric} over the sweep")
    save_figure(fig, path)


def sobol_figure(path, metric: str, indices: list, title: str = "") -> None:
    """Bars of S1 and ST per field with their 95 % confidence half-widths."""
    fig, ax = _fig(7.0, 0.5 * len(indices) + 2.0)
    a = ax[0, 0]
    pos = np.arange(len(indices))
    a.barh(pos - 0.2, [d["S1"] for d in indices], 0.4, xerr=[d["S1_conf"] for d in indices], label="first order S1")
    a.barh(pos + 0.2, [d["ST"] for d in indices], 0.4, xerr=[d["ST_conf"] for d in indices], label="total order ST")
    a.set_yticks(pos, [d["key"] for d in indices])
    a.set_xlabel(f"Sobol' index of {metric}")
    a.legend(fontsize="small")
    a.grid(True, axis="x", alpha=0.3)
    fig.suptitle(title or f"which field matters most for {metric}")
    save_figure(fig, path)


def ranking_figure(path, metric: str, ranked: list, title: str = "") -> None:
    """The ranked runs (worst first) as horizontal bars; failed runs marked."""
    fig, ax = _fig(7.0, 0.28 * len(ranked) + 1.8)
    a = ax[0, 0]
    vals = [r["value"] if r["value"] is not None else 0.0 for r in ranked]
    colors = ["C3" if r["status"] != "ok" else "C0" for r in ranked]
    a.barh(range(len(ranked)), vals, color=colors)
    a.set_yticks(range(len(ranked)), [f"run {r['run']}" + ("" if r["status"] == "ok" else f" ({r['status']})") for r in ranked],
                 fontsize="small")
    a.invert_yaxis()
    a.set_xlabel(metric)
    a.grid(True, axis="x", alpha=0.3)
    fig.suptitle(title or "runs ranked, worst first")
    save_figure(fig, path)


def search_figure(path, metric: str, y: np.ndarray, title: str = "") -> None:
    """The worst-case search: metric of every evaluation and the running maximum."""
    fig, ax = _fig()
    a = ax[0, 0]
    k = np.arange(y.size)
    a.plot(k, y, ".", ms=3, color="C0", alpha=0.6, label="evaluation")
    run_max = np.fmax.accumulate(np.where(np.isfinite(y), y, -np.inf)) if y.size else y
    a.plot(k, run_max, "-", color="C3", label="worst so far")
    a.set_xlabel("evaluation (run)")
    a.set_ylabel(metric)
    a.legend(fontsize="small")
    a.grid(True, alpha=0.3)
    fig.suptitle(title or "worst-case search (differential evolution)")
    save_figure(fig, path)


def _table(header, rows) -> str:
    h = "".join(f"<th>{html.escape(str(c))}</th>" for c in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{body}</table>"


def study_html(path, summary: dict, figures: list, tables: list) -> None:
    """``study.html``: the study's headline, its tables and every figure (relative links to the PNGs).

    ``tables``: [(title, header, rows)]; ``figures``: [(title, file name)].
    """
    s = summary
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>gearplay study: {html.escape(str(s.get('kind')))} of {html.escape(str(s.get('scenario')))}</title>",
        "<style>body{font-family:sans-serif;max-width:1100px;margin:1em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #bbb;padding:2px 8px;text-align:right}"
        "th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin-bottom:1.5em}</style></head><body>",
        f"<h1>gearplay study: {html.escape(str(s.get('kind')))} of {html.escape(str(s.get('scenario')))}</h1>",
        f"<p>{s.get('runs')} runs: {s.get('ok')} ok, {s.get('diverged')} diverged, {s.get('refused')} refused. "
        f"Study metric <code>{html.escape(str(s.get('metric')))}</code>. Files: runs.parquet (every run), draws.csv "
        f"(the same table as CSV), summary.json.</p>",
    ]
    for title, header, rows in tables:
        parts.append(f"<h2>{html.escape(title)}</h2>" + _table(header, rows))
    for title, name in figures:
        parts.append(f"<h2>{html.escape(title)}</h2><img src='{html.escape(name)}' alt='{html.escape(title)}'>")
    parts.append("</body></html>\n")
    atomic_write_text(path, "\n".join(parts))
