"""Running a study's plan: the journal, the executor and the progress display put together.

:func:`execute_plan` runs every run of a plan that the journal does not hold
yet and streams each row to the journal as it arrives; :func:`run_worst_case`
drives the differential evolution one generation (one batch) at a time
through the same path. The row of run i is ``{"run": i, <its parameters>,
"status", "error", <flat metrics>}``, whatever executed it.
"""

from __future__ import annotations

from gearplay.studies.executor import run_row

__all__ = ["execute_plan", "run_worst_case", "row_with_params"]


def row_with_params(row: dict, keys: tuple, values: dict) -> dict:
    """``row`` with the run's parameters inserted after ``run`` (the column order of runs.parquet)."""
    out = {"run": row["run"]}
    out.update({k: values[k] for k in keys})
    out.update((k, v) for k, v in row.items() if k != "run")
    return out


def _tasks(plan, indices, journal, pending: dict):
    """(index, scenario or refusal) of the runs not in the journal; their values kept in ``pending``."""
    for i in indices:
        if journal.done(i):
            continue
        values = plan.values(i)
        pending[i] = values
        yield i, plan.build(values, i)


def _drain(executor, tasks, journal, progress, plan, pending: dict) -> None:
    for row in executor.imap(tasks):
        i = row["run"]
        journal.append(row_with_params(row, plan.keys, pending.pop(i)))
        progress.advance()


def execute_plan(plan, journal, executor, progress) -> None:
    """Run the runs of ``plan`` missing from ``journal``, streaming each row into it as it finishes."""
    pending: dict = {}
    _drain(executor, _tasks(plan, range(plan.n), journal, pending), journal, progress, plan, pending)


class _Points:
    """A plan-like view of the worst-case points: run i -> the values the search asked for."""

    def __init__(self, plan, items):
        self.plan, self.keys, self.values_of = plan, plan.keys, dict(items)

    def values(self, i):
        return self.values_of[i]

    def build(self, values, i):
        return self.plan.build(values, i)


def run_worst_case(plan, journal, executor, progress, metric: str) -> dict:
    """The differential evolution of :func:`gearplay.studies.search.worst_case` over ``plan``'s box.

    Evaluations already in the journal (a resumed study) are taken from it;
    their parameters must be the ones the (deterministic) search asks for.
    """
    from gearplay.studies.search import worst_case

    def run_batch(items):
        view = _Points(plan, items)
        pending: dict = {}
        _drain(executor, _tasks(view, [i for i, _ in items], journal, pending), journal, progress, view, pending)
        rows = []
        for i, values in items:
            row = journal.row(i)
            if any(row.get(k) != v for k, v in values.items()):
                raise RuntimeError(f"--resume: run {i} of the journal has other parameters than the search asks for "
                                   "(the journal is from another version); use another --out")
            rows.append(row)
        return rows

    bounds = [tuple(b) for b in plan.settings["box_bounds"]]
    return worst_case(plan.keys, bounds, metric, plan.settings["budget"], plan.seed, run_batch)
