"""The analyses on top of the runs: worst-case search, Sobol' indices, corner ranking, sweep tables.

Worst case (:func:`worst_case`)
    scipy's :func:`~scipy.optimize.differential_evolution` maximises the
    study metric over the box (``best1bin``, Latin-hypercube start, seeded
    ``rng``, ``updating="deferred"`` so that each generation is one batch of
    runs executed in parallel, no polishing, ``tol = atol = 0`` so that it
    spends exactly its budget: popsize * D * (maxiter + 1) runs). Evaluation
    k of the search is run k of the study: deterministic, journaled and
    resumable like any other study. A run that fails (diverged, refused) or
    has no value counts as the worst (objective -1e300), since a controller
    that stops working is worse than any finite error.
Sobol' (:func:`sobol_indices`)
    SALib's ``sobol.analyze`` (Saltelli's estimators, ``calc_second_order =
    False``) of the metric over the Sobol' sample: first-order S1 (the share of
    the variance explained by one field alone) and total-order ST (with all
    its interactions), with their 95 % bootstrap confidence half-widths.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["worst_case", "de_budget", "sobol_indices", "rank_rows", "FAILED_OBJECTIVE"]

#: Objective value of a failed run in the worst-case search (maximised metric: a failure is the worst).
FAILED_OBJECTIVE = 1e300


def de_budget(budget: int, dims: int) -> tuple[int, int, int]:
    """(popsize, maxiter, runs) of a differential evolution of about ``budget`` runs in ``dims`` dimensions."""
    popsize = max(2, min(10, budget // (2 * dims)))
    maxiter = max(1, budget // (popsize * dims) - 1)
    return popsize, maxiter, popsize * dims * (maxiter + 1)


def _objective(row: dict, metric: str) -> float:
    v = row.get(metric)
    if row.get("status") != "ok" or v is None or not math.isfinite(v):
        return -FAILED_OBJECTIVE
    return -float(v)


def worst_case(keys: tuple, bounds: list, metric: str, budget: int, seed: int, run_batch) -> dict:
    """Search the box for the largest ``metric``.

    Parameters
    ----------
    keys : tuple of str
        The dotted fields searched.
    bounds : list of (lo, hi)
    metric : str
        A flat metric key; maximised.
    budget : int
        About this many runs (:func:`de_budget`).
    seed : int
    run_batch : callable
        ``run_batch([(run index, {key: value}), ...]) -> [row, ...]`` in the
        same order (runs the batch, or takes the rows from the journal).

    Returns
    -------
    dict
        ``run`` (the worst run's index), ``value``, ``params``, ``evaluations``,
        ``generations``, ``popsize``, ``maxiter``, ``message``.
    """
    from scipy.optimize import differential_evolution

    popsize, maxiter, _ = de_budget(budget, len(keys))
    state = {"next": 0, "best": None}

    def evaluate(func, xs):  # scipy's map-like ``workers``: one generation per call
        xs = [np.asarray(x, dtype=float) for x in xs]
        start = state["next"]
        state["next"] += len(xs)
        items = [(start + k, {key: float(v) for key, v in zip(keys, x)}) for k, x in enumerate(xs)]
        rows = run_batch(items)
        out = []
        for (i, p), row in zip(items, rows):
            f = _objective(row, metric)
            out.append(f)
            if state["best"] is None or f < state["best"][0]:
                state["best"] = (f, i, p)
        return out

    res = differential_evolution(lambda x: 0.0, bounds, strategy="best1bin", maxiter=maxiter, popsize=popsize, tol=0.0,
                                 atol=0.0, rng=np.random.default_rng(seed), polish=False, init="latinhypercube",
                                 updating="deferred", workers=evaluate)
    f, i, p = state["best"]
    return {"run": i, "value": None if f <= -FAILED_OBJECTIVE else -f, "failed": f <= -FAILED_OBJECTIVE, "params": p,
            "evaluations": state["next"], "generations": int(res.nit), "popsize": popsize, "maxiter": maxiter,
            "message": str(res.message)}


def sobol_indices(keys: tuple, bounds: list, y: np.ndarray, seed: int) -> dict:
    """S1 / ST (and 95 % confidence half-widths) of ``y`` over the Sobol' sample; ``note`` if not computable."""
    from SALib.analyze import sobol

    bad = int(np.sum(~np.isfinite(y)))
    if bad:
        return {"note": f"not computed: {bad} of {y.size} runs failed or have no value of the metric"}
    if float(np.var(y)) == 0.0:
        return {"note": "not computed: the metric does not vary over the box"}
    problem = {"num_vars": len(keys), "names": list(keys), "bounds": [list(b) for b in bounds]}
    si = sobol.analyze(problem, y, calc_second_order=False, print_to_console=False, seed=seed)
    return {"indices": [{"key": k, "S1": float(si["S1"][j]), "S1_conf": float(si["S1_conf"][j]),
                         "ST": float(si["ST"][j]), "ST_conf": float(si["ST_conf"][j])} for j, k in enumerate(keys)],
            "most_important": keys[int(np.argmax(si["ST"]))]}


def rank_rows(runs: np.ndarray, y: np.ndarray, status: np.ndarray, limit: int = 20) -> list:
    """Runs ranked worst first: failed runs, then by decreasing metric (NaN last); ``limit`` of them."""
    order = sorted(range(len(runs)), key=lambda k: (status[k] == "ok", -(y[k] if np.isfinite(y[k]) else -math.inf), runs[k]))
    return [{"run": int(runs[k]), "status": str(status[k]), "value": float(y[k]) if np.isfinite(y[k]) else None}
            for k in order[:limit]]
