"""Robustness studies: Monte Carlo over the plant, box corners, parameter sweeps.

All three build a list of scenarios, run them with
:func:`gearplay.studies.batch.simulate_batch` and return a :class:`StudyResult`
(per-run parameters and metrics, and a summary).

Monte Carlo (:func:`monte_carlo`)
    The *true* plant is drawn from the scenario's ``[uncertainty]`` section:
    each listed field uniformly in value * (1 +/- rel). Draw i uses its own
    generator ``numpy.random.default_rng([seed, i])``, so a draw does not
    depend on the number of draws, the workers or the order of execution.
    The controller keeps its model: ``controller.nominal`` is set explicitly
    to the scenario's nominal model (the un-perturbed plant unless the
    scenario names another), so the gains and the model-based terms are not
    retuned to the perturbed plant. The nominal run itself is included in
    the summary for comparison.
Corners (:func:`corners`)
    The 2^k corners of the same box (k fields), nominal model kept likewise.
Sweep (:func:`sweep`)
    One dotted scenario key (``"plant.backlash"``, ``"controller.gamma"``)
    over a list of values, applied like a command-line override (validated
    by :mod:`gearplay.scenario`).

Summary (``StudyResult.summary``)
    For every key of :func:`gearplay.results.measures.flatten_metrics` (the
    scalar metrics under dotted names, e.g. ``load_tracking.rms_after_5s``,
    and the summaries of the backlash intervals and of the steps; the
    columns of ``draws.csv``): count, min, mean, max, the 5/50/95 %
    percentiles and the runs where the min and the max occur; the worst run
    (largest ``WORST_KEY``, or ``load_tracking.rms`` for runs shorter than
    5 s); the number of runs that failed, split into
    diverged (the simulation stopped: non-finite state, event budget) and
    refused (invalid perturbed scenario).
"""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass, field, replace
from typing import Optional, Sequence

import numpy as np

from gearplay.results.measures import flatten_metrics
from gearplay.studies.batch import RunError, simulate_batch
from gearplay.textio import atomic_write_text, csv_text, json_dumps

__all__ = ["StudyResult", "monte_carlo", "corners", "sweep", "draw_scenarios", "corner_scenarios", "main", "WORST_KEY"]

#: The metric that defines the "worst" run (largest value); for runs shorter than
#: 5 s, which have no "after 5 s" statistics, the next key of WORST_KEYS.
WORST_KEY = "load_tracking.rms_after_5s"
WORST_KEYS = (WORST_KEY, "load_tracking.rms")
PERCENTILES = (5, 50, 95)


@dataclass(frozen=True)
class StudyResult:
    """Outcome of a study.

    Attributes
    ----------
    kind : ``monte-carlo`` | ``corners`` | ``sweep``
    scenario : Scenario
        The base scenario.
    params : list of dict
        Per run, the values that define it (plant fields, or the swept key).
    outcomes : list
        Per run, the metrics dict or a :class:`~gearplay.studies.batch.RunError`.
    nominal : dict or RunError or None
        Metrics of the un-perturbed scenario (Monte Carlo and corners).
    settings : dict
        seed, draws, the uncertainty box / swept key, workers.
    """

    kind: str
    scenario: object
    params: list
    outcomes: list
    nominal: object = None
    settings: dict = field(default_factory=dict)

    @property
    def failures(self) -> list:
        """The :class:`~gearplay.studies.batch.RunError` entries of :attr:`outcomes`."""
        return [o for o in self.outcomes if isinstance(o, RunError)]

    @property
    def summary(self) -> dict:
        """:func:`summarize` of this study (computed on each access)."""
        return summarize(self)

    def rows(self) -> tuple[list, list]:
        """(header, rows) of the per-run table written to ``draws.csv``.

        Columns: ``run`` (index), the keys of ``params[0]``, ``status``
        (``ok`` / ``diverged`` / ``refused``), ``error`` (``kind: message``
        of a failed run), then the union of the :func:`flatten_metrics` keys
        of the ok runs in order of first appearance (empty cells where a run
        has no value).
        """
        pkeys = list(self.params[0]) if self.params else []
        flat = [flatten_metrics(o) if not isinstance(o, RunError) else {} for o in self.outcomes]
        mkeys: list = []
        for f in flat:
            for k in f:
                if k not in mkeys:
                    mkeys.append(k)
        header = ["run"] + pkeys + ["status", "error"] + mkeys
        rows = []
        for i, (p, o, f) in enumerate(zip(self.params, self.outcomes, flat)):
            status = "ok" if not isinstance(o, RunError) else ("diverged" if o.diverged else "refused")
            err = "" if not isinstance(o, RunError) else f"{o.kind}: {o.message}"
            rows.append([i] + [p.get(k) for k in pkeys] + [status, err] + [f.get(k) for k in mkeys])
        return header, rows

    def write(self, out_dir) -> None:
        """Write ``summary.json`` (:attr:`summary`) and ``draws.csv`` (:meth:`rows`) into ``out_dir``.

        ``out_dir`` is created if needed; each file is written atomically
        (:mod:`gearplay.textio`), NaN and infinity as JSON ``null``.
        """
        os.makedirs(out_dir, exist_ok=True)
        atomic_write_text(os.path.join(out_dir, "summary.json"), json_dumps(self.summary))
        header, rows = self.rows()
        atomic_write_text(os.path.join(out_dir, "draws.csv"), csv_text(header, rows))


# ----------------------------------------------------------------------------
# building the runs
# ----------------------------------------------------------------------------
def _box(scenario, fields=None) -> list[tuple[str, float]]:
    """(field, rel) pairs: the scenario's uncertainty box, or a subset / explicit pairs."""
    from gearplay.scenario import UNCERTAIN_FIELDS

    rel = dict(scenario.uncertainty.rel)
    if fields is None:
        pairs = list(scenario.uncertainty.rel)
    else:
        pairs = []
        for f in fields:
            if isinstance(f, str):
                if f not in rel:
                    raise ValueError(f"uncertainty.rel.{f}: not in the scenario's uncertainty box ({', '.join(rel) or 'empty'})")
                pairs.append((f, rel[f]))
            else:
                name, r = f
                pairs.append((name, float(r)))
    for name, r in pairs:
        if name not in UNCERTAIN_FIELDS:
            raise ValueError(f"uncertainty.rel.{name}: not a numeric plant field (allowed: {', '.join(UNCERTAIN_FIELDS)})")
        if not (isinstance(r, (int, float)) and math.isfinite(r) and 0 <= r < 1):
            raise ValueError(f"uncertainty.rel.{name}: must be in [0, 1), got {r!r}")
    return pairs


def _keep_nominal(scenario):
    """The scenario with its controller model pinned to the un-perturbed nominal model."""
    return replace(scenario, controller=replace(scenario.controller, nominal=scenario.nominal))


def _with_plant(base, changes: dict):
    """``base`` (nominal pinned) with the true plant's fields changed; a ValueError if invalid."""
    return replace(base, plant=replace(base.plant, **changes))


def _draw_values(pairs, plant, seed: int, index: int) -> dict:
    rng = np.random.default_rng([seed, index])
    # fields in name order, so that a draw does not depend on how the box was listed
    return {name: getattr(plant, name) * (1.0 + r * rng.uniform(-1.0, 1.0)) for name, r in sorted(pairs)}


def draw_scenarios(scenario, draws: Optional[int] = None, seed: Optional[int] = None):
    """(params, scenarios) of the Monte Carlo draws (see :func:`monte_carlo`).

    A draw whose perturbed plant is invalid (e.g. restitution > 1) comes back
    as the ValueError instead of a scenario.
    """
    pairs = _box(scenario)
    draws = scenario.uncertainty.draws if draws is None else draws
    seed = scenario.simulation.seed if seed is None else seed
    if not isinstance(draws, int) or isinstance(draws, bool) or draws < 1:
        raise ValueError(f"draws: must be a positive integer, got {draws!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed: must be a non-negative integer, got {seed!r}")
    base = _keep_nominal(scenario)
    params, scs = [], []
    for i in range(draws):
        v = _draw_values(pairs, scenario.plant, seed, i)
        params.append(v)
        scs.append(_try(_with_plant, base, v))
    return params, scs


def corner_scenarios(scenario, fields=None):
    """(params, scenarios) of the 2^k corners value*(1 +/- rel) of the box (see :func:`corners`)."""
    pairs = _box(scenario, fields)
    base = _keep_nominal(scenario)
    params, scs = [], []
    for signs in itertools.product((-1.0, 1.0), repeat=len(pairs)):
        v = {name: getattr(scenario.plant, name) * (1.0 + s * r) for (name, r), s in zip(pairs, signs)}
        params.append(v)
        scs.append(_try(_with_plant, base, v))
    return params, scs


def _try(fn, *args):
    try:
        return fn(*args)
    except ValueError as exc:
        return exc


def _run(scs: list, workers, metrics_fn=None) -> list:
    """simulate_batch over the valid scenarios; invalid ones become RunError in place."""
    idx = [i for i, s in enumerate(scs) if not isinstance(s, Exception)]
    res = simulate_batch([scs[i] for i in idx], workers=workers, metrics_fn=metrics_fn) if idx else []
    out: list = [None] * len(scs)
    for i, s in enumerate(scs):
        if isinstance(s, Exception):
            out[i] = RunError(i, type(s).__name__, " ".join(str(s).split()))
    for i, r in zip(idx, res):
        out[i] = RunError(i, r.kind, r.message) if isinstance(r, RunError) else r
    return out


# ----------------------------------------------------------------------------
# studies
# ----------------------------------------------------------------------------
def monte_carlo(scenario, draws: Optional[int] = None, seed: Optional[int] = None, workers: Optional[int] = None,
                *, metrics_fn=None) -> StudyResult:
    """Monte Carlo over the true plant, the controller's model held at the nominal plant.

    Parameters
    ----------
    scenario : Scenario
        The base scenario; its ``uncertainty.rel`` lists (plant field,
        relative half-width rel in [0, 1)).
    draws : int, optional
        Number of draws; default ``scenario.uncertainty.draws``.
    seed : int, optional
        Non-negative seed; default ``scenario.simulation.seed``.
    workers : int, optional
        Passed to :func:`gearplay.studies.batch.simulate_batch` (default:
        the usable cores). The result does not depend on it.
    metrics_fn : callable, optional
        ``metrics_fn(result)`` per run, default :func:`gearplay.metrics`.

    Returns
    -------
    StudyResult
        ``kind = "monte-carlo"``; ``params[i]`` the drawn plant fields of
        draw i, ``outcomes[i]`` its metrics or a RunError, ``nominal`` the
        metrics of the un-perturbed scenario, ``settings`` the seed, draws,
        box and sampling rule.

    Raises
    ------
    ValueError
        The scenario lists no uncertain field, a field or rel is invalid,
        ``draws`` is not a positive integer or ``seed`` not a non-negative
        one. A perturbed plant the engine refuses is a ``refused`` run, and
        a run that stops a ``diverged`` one, not an exception.

    Notes
    -----
    For each field p with half-width r, draw i takes
    p_i = p (1 + r u), u ~ U(-1, 1) from ``numpy.random.default_rng([seed, i])``
    (fields in name order), so a draw does not depend on the number of
    draws, the workers or the order of execution. ``controller.nominal`` is
    pinned to the scenario's nominal model, so the gains and model-based
    terms are not retuned to the perturbed plant.
    """
    if not scenario.uncertainty.rel:
        raise ValueError("uncertainty.rel: the scenario lists no uncertain plant field")
    params, scs = draw_scenarios(scenario, draws, seed)
    outcomes = _run(scs, workers, metrics_fn)
    settings = {
        "seed": scenario.simulation.seed if seed is None else seed,
        "draws": len(scs),
        "uncertainty": {k: v for k, v in _box(scenario)},
        "workers": workers,
        "sampling": "uniform value*(1 +/- rel), numpy default_rng([seed, draw])",
    }
    return StudyResult("monte-carlo", scenario, params, outcomes, _run([_keep_nominal(scenario)], 1, metrics_fn)[0], settings)


def corners(scenario, fields=None, workers: Optional[int] = None, *, metrics_fn=None) -> StudyResult:
    """Run the 2^k corners of the uncertainty box, the controller's model held at the nominal plant.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    fields : sequence, optional
        Names from ``scenario.uncertainty.rel`` (default: all of them), or
        explicit ``(field, rel)`` pairs.
    workers : int, optional
        Passed to :func:`gearplay.studies.batch.simulate_batch`.
    metrics_fn : callable, optional
        ``metrics_fn(result)`` per run, default :func:`gearplay.metrics`.

    Returns
    -------
    StudyResult
        ``kind = "corners"``; run j is the corner p (1 + s_p r_p) with the
        signs s in ``itertools.product((-1, 1), repeat=k)`` order (fields in
        the order given); ``nominal`` the un-perturbed run.

    Raises
    ------
    ValueError
        No field given, a name not in the box or not a numeric plant field,
        or rel outside [0, 1).
    """
    pairs = _box(scenario, fields)
    if not pairs:
        raise ValueError("corners: no uncertain plant field given")
    params, scs = corner_scenarios(scenario, fields)
    outcomes = _run(scs, workers, metrics_fn)
    settings = {"fields": {k: v for k, v in pairs}, "workers": workers}
    return StudyResult("corners", scenario, params, outcomes, _run([_keep_nominal(scenario)], 1, metrics_fn)[0], settings)


def sweep(scenario, key: str, values: Sequence, workers: Optional[int] = None, *, metrics_fn=None) -> StudyResult:
    """Run ``scenario`` with the dotted ``key`` set to each of ``values``.

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    key : str
        A dotted scenario key, e.g. ``"plant.backlash"`` or ``"controller.gamma"``.
    values : sequence
        The values, applied like ``gearplay run --set key=value``: to the
        scenario's resolved data, then validated.
    workers : int, optional
        Passed to :func:`gearplay.studies.batch.simulate_batch`.
    metrics_fn : callable, optional
        ``metrics_fn(result)`` per run, default :func:`gearplay.metrics`.

    Returns
    -------
    StudyResult
        ``kind = "sweep"``, ``params[i] = {key: values[i]}``, no nominal run.

    Raises
    ------
    ValueError
        ``values`` is empty. An invalid value is a ``refused`` run, not an
        exception.

    Notes
    -----
    The controller's model follows the scenario's rules (a plant override
    also changes a model that is not given separately); pin it with
    ``controller.nominal`` if needed.
    """
    from gearplay.scenario import scenario_from_dict, scenario_to_dict

    values = list(values)
    if not values:
        raise ValueError("sweep: no values given")
    data = scenario_to_dict(scenario)
    scs = [_try(scenario_from_dict, data, {key: v}) for v in values]
    outcomes = _run(scs, workers, metrics_fn)
    return StudyResult("sweep", scenario, [{key: v} for v in values], outcomes, None, {"key": key, "workers": workers})


# ----------------------------------------------------------------------------
# summary
# ----------------------------------------------------------------------------
def summarize(study: StudyResult) -> dict:
    """The summary of a study (``StudyResult.summary``, ``summary.json``).

    Parameters
    ----------
    study : StudyResult

    Returns
    -------
    dict
        ``kind``, ``scenario`` (name), ``settings``; ``runs``, ``ok``,
        ``failed`` = ``diverged`` (the simulation stopped) + ``refused``
        (invalid perturbed scenario) and ``failures`` (their RunError
        dicts); ``metrics``: for every key of
        :func:`gearplay.results.measures.flatten_metrics` over the ok runs,
        ``count`` of finite values, ``min``, ``mean``, ``max``, ``p5``,
        ``p50``, ``p95`` and ``argmin`` / ``argmax`` (the run index), or
        only ``count: 0``; ``worst_key`` and ``worst`` (the run with the
        largest ``worst_key``: index, params, value, its flat metrics);
        ``nominal`` (flat metrics of the un-perturbed run, its RunError
        dict, or None).

    Notes
    -----
    ``worst_key`` is :data:`WORST_KEY` (``load_tracking.rms_after_5s``), or
    ``load_tracking.rms`` if no run has a value for it (runs shorter than
    5 s); None if neither has one. Percentiles are numpy's linear
    interpolation between order statistics. Non-finite values (a worst
    settling time of +inf: a level that did not settle) are left out of the
    statistics; their runs are counted in ``runs`` but not in ``count``.
    """
    ok = [(i, flatten_metrics(o)) for i, o in enumerate(study.outcomes) if not isinstance(o, RunError)]
    keys: list = []
    for _, f in ok:
        for k in f:
            if k not in keys:
                keys.append(k)
    stats = {}
    for k in keys:
        vals = [(i, f[k]) for i, f in ok if f.get(k) is not None and math.isfinite(f[k])]
        if not vals:
            stats[k] = {"count": 0}
            continue
        idx = np.array([i for i, _ in vals])
        arr = np.array([v for _, v in vals], dtype=float)
        st = {
            "count": int(arr.size),
            "min": float(arr.min()),
            "mean": float(arr.mean()),
            "max": float(arr.max()),
            "argmin": int(idx[int(np.argmin(arr))]),
            "argmax": int(idx[int(np.argmax(arr))]),
        }
        for p in PERCENTILES:
            st[f"p{p}"] = float(np.percentile(arr, p))
        stats[k] = st
    fails = study.failures
    worst = None
    worst_key = next((k for k in WORST_KEYS if stats.get(k, {}).get("count", 0)), None)
    if worst_key is not None:
        w = stats[worst_key]["argmax"]
        worst = {"run": w, "params": study.params[w], worst_key: stats[worst_key]["max"], "metrics": flatten_metrics(study.outcomes[w])}
    nominal = study.nominal
    return {
        "kind": study.kind,
        "scenario": getattr(study.scenario, "name", None),
        "settings": study.settings,
        "runs": len(study.outcomes),
        "ok": len(ok),
        "failed": len(fails),
        "diverged": sum(1 for f in fails if f.diverged),
        "refused": sum(1 for f in fails if not f.diverged),
        "failures": [f.to_dict() for f in fails],
        "worst_key": worst_key,
        "worst": worst,
        "nominal": (nominal.to_dict() if isinstance(nominal, RunError) else flatten_metrics(nominal)) if nominal is not None else None,
        "metrics": stats,
    }


# ----------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------
def main(args) -> int:
    """``gearplay study``: see :mod:`gearplay.studies.command` (this name is kept for callers of the first version)."""
    from gearplay.studies.command import main as study_main

    return study_main(args)
