"""A study's tables: ``runs.parquet`` / ``draws.csv`` from the journal, and the statistics of ``summary.json``.

Columns (both files, sorted by run): ``run`` (int64), the study's parameters
(dotted keys, e.g. ``plant.backlash``), ``status`` (``ok`` / ``diverged`` /
``refused``), ``error``, then every scalar metric of
:func:`gearplay.results.measures.flatten_metrics` in order of first
appearance (integers as int64, other numbers as float64, null where a run
has no value). Both are written in batches from the journal, so memory does
not grow with the number of runs; the statistics read one column at a time.
"""

from __future__ import annotations

import csv
import math

import numpy as np

from gearplay.textio import csv_cell

__all__ = ["table_columns", "write_parquet", "write_csv", "column_stats", "metric_stats", "requirement_stats",
           "read_column", "QUANTILES"]

QUANTILES = (1, 5, 50, 95, 99)
_FIXED = ("run", "status", "error")


def table_columns(rows, params: tuple) -> tuple[list, dict]:
    """(columns, {column: "int" | "float" | "str"}) of the rows (one pass)."""
    metric_keys: dict = {}
    types: dict = {"run": "int", "status": "str", "error": "str"}
    for row in rows:
        for k, v in row.items():
            if k in _FIXED:
                continue
            if k not in params and k not in metric_keys:
                metric_keys[k] = None
            if v is None:
                continue
            t = "str" if isinstance(v, str) else ("int" if isinstance(v, int) and not isinstance(v, bool) else "float")
            old = types.get(k)
            types[k] = t if old is None or old == t else ("str" if "str" in (old, t) else "float")
    for k in params:
        types.setdefault(k, "float")
    for k in metric_keys:
        types.setdefault(k, "float")
    return ["run", *params, "status", "error", *metric_keys], types


def _arrow_type(t):
    import pyarrow as pa

    return {"int": pa.int64(), "float": pa.float64(), "str": pa.string()}[t]


def _cell(v, t):
    if v is None:
        return None
    if t == "float":
        return float(v)
    if t == "str":
        return str(v)
    return int(v)


def write_parquet(path, rows, columns: list, types: dict, batch: int = 2000) -> None:
    """Write ``rows`` (an iterable of dicts) as ``path`` in row groups of ``batch``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = pa.schema([(c, _arrow_type(types[c])) for c in columns])
    with pq.ParquetWriter(str(path), schema) as w:
        buf = {c: [] for c in columns}
        n = 0

        def flush():
            w.write_table(pa.table({c: pa.array(buf[c], type=schema.field(c).type) for c in columns}, schema=schema))
            for c in columns:
                buf[c].clear()

        for row in rows:
            for c in columns:
                buf[c].append(_cell(row.get(c), types[c]))
            n += 1
            if n % batch == 0:
                flush()
        if n % batch or n == 0:
            flush()


def write_csv(path, rows, columns: list) -> None:
    """``draws.csv``: the same columns as runs.parquet, for readers without pandas (empty cell = no value)."""
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(columns)
        for row in rows:
            w.writerow([csv_cell(row.get(c)) for c in columns])


def read_column(path, name: str) -> np.ndarray:
    """One column of runs.parquet as a numpy array (null -> NaN for numbers, None for strings)."""
    import pyarrow.parquet as pq

    col = pq.read_table(str(path), columns=[name]).column(0)
    if col.type == "string":
        return np.array(col.to_pylist(), dtype=object)
    return col.to_numpy(zero_copy_only=False).astype(float)


def column_stats(values: np.ndarray, runs: np.ndarray) -> dict:
    """Statistics of one metric over the runs where it is finite.

    ``count``, ``mean``, ``std`` (sample, ddof = 1; None for one value),
    ``q1`` ... ``q99`` (numpy's linear interpolation), ``min`` / ``max`` and
    ``min_run`` / ``max_run`` (the first run giving them); only ``count: 0``
    when no run has a finite value.
    """
    ok = np.isfinite(values)
    v, r = values[ok], runs[ok]
    if v.size == 0:
        return {"count": 0}
    st = {"count": int(v.size), "mean": float(v.mean()), "std": float(v.std(ddof=1)) if v.size > 1 else None}
    for q, x in zip(QUANTILES, np.percentile(v, QUANTILES)):
        st[f"q{q}"] = float(x)
    i, j = int(np.argmin(v)), int(np.argmax(v))
    st.update(min=float(v[i]), min_run=int(r[i]), max=float(v[j]), max_run=int(r[j]))
    return st


def metric_stats(path, columns: list, types: dict, params: tuple) -> dict:
    """{metric: :func:`column_stats`} over the ``ok`` runs, for every numeric metric column."""
    runs = read_column(path, "run").astype(np.int64)
    ok = read_column(path, "status") == "ok"
    out = {}
    for c in columns:
        if c in _FIXED or c in params or types.get(c) == "str":
            continue
        out[c] = column_stats(read_column(path, c)[ok], runs[ok])
    return out


def requirement_stats(path, requirements, columns: list, limit: int = 1000) -> dict:
    """Pass rates of ``--require``: per requirement and all together, with the failing runs.

    A run fails a requirement if it did not finish (status not ``ok``), has
    no value of the metric, or the value breaks the bound. ``failing_runs``
    lists at most ``limit`` runs (``failing`` counts them all).
    """
    if not requirements:
        return {}
    runs = read_column(path, "run").astype(np.int64)
    ok = read_column(path, "status") == "ok"
    n = int(runs.size)
    every = ok.copy()
    per = []
    for req in requirements:
        vals = read_column(path, req.key) if req.key in columns else np.full(n, np.nan)
        passed = ok & np.array([req.passes(None if math.isnan(x) else float(x)) for x in vals], dtype=bool)
        every &= passed
        bad = runs[~passed]
        per.append({"require": req.text, "passed": int(passed.sum()), "failing": int(bad.size),
                    "pass_rate": float(passed.sum() / n) if n else None, "failing_runs": [int(x) for x in bad[:limit]]})
    bad = runs[~every]
    return {"requirements": per, "passed": int(every.sum()), "failing": int(bad.size),
            "pass_rate": float(every.sum() / n) if n else None, "failing_runs": [int(x) for x in bad[:limit]]}
