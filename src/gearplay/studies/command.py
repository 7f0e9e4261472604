"""``gearplay study``: Monte Carlo, corners, sweeps, Sobol' indices and worst-case search; resumable, local or Dask.

::

    gearplay study SCENARIO [--draws N] [--seed S] --out DIR            # Monte Carlo (default)
    gearplay study SCENARIO --corners [--force] --out DIR
    gearplay study SCENARIO --sweep plant.backlash=0.02:0.2:10 [--sweep KEY=V1,V2] --out DIR
    gearplay study SCENARIO --sobol N --out DIR
    gearplay study SCENARIO --worst-case [--draws BUDGET] --out DIR
      common: --metric KEY, --require 'KEY<=V' (repeatable), --resume, --workers W,
              --backend threads|processes, --scheduler tcp://HOST:PORT, --quiet, --set KEY=VALUE

Order of work: every flag, the scenario, the plan, ``--out``, the journal and
the scheduler are checked before any run; then the nominal run (the metric
names are checked against it); then the runs, each streamed to the journal
``DIR/.gearplay-study/`` as it finishes; then the output files are written
into a temporary folder and moved into DIR together
(:func:`gearplay.apps.cli.write_outputs`). docs/studies.md describes it all.
"""

from __future__ import annotations

import os
import time

from gearplay.studies import plans as P
from gearplay.textio import fmt_num

__all__ = ["main", "DEFAULT_METRIC", "FALLBACK_METRIC"]

DEFAULT_METRIC = "load_tracking.rms_after_5s"
#: What a study writes into --out (names and patterns; checked before the runs).
STUDY_FILES = ("runs.parquet", "draws.csv", "summary.json", "study.html", "*.png")

#: The default metric of runs shorter than 5 s (which have no "after 5 s" statistics).
FALLBACK_METRIC = "load_tracking.rms"

_DEFAULTS = {"draws": None, "seed": None, "workers": None, "corners": False, "force": False, "sweep": None,
             "sobol": None, "worst_case": False, "metric": None, "require": None, "resume": False, "scheduler": None,
             "quiet": False, "set": None, "backend": "threads"}


def _opts(args) -> dict:
    o = {k: getattr(args, k, d) for k, d in _DEFAULTS.items()}
    o["sweep"], o["require"], o["set"] = o["sweep"] or [], o["require"] or [], o["set"] or []
    kinds = [k for k, on in (("--corners", o["corners"]), ("--sweep", o["sweep"]), ("--sobol", o["sobol"] is not None),
                             ("--worst-case", o["worst_case"])) if on]
    if len(kinds) > 1:
        raise P.PlanError(f"{' and '.join(kinds)}: choose one study kind")
    o["kind"] = {"--corners": "corners", "--sweep": "sweep", "--sobol": "sobol", "--worst-case": "worst-case"}.get(
        kinds[0] if kinds else "", "monte-carlo")
    if o["workers"] is not None and o["workers"] < 1:
        raise P.PlanError(f"--workers: must be >= 1 (got {o['workers']})")
    if o["seed"] is not None and o["seed"] < 0:
        raise P.PlanError(f"--seed: must be >= 0 (got {o['seed']})")
    if o["backend"] not in ("threads", "processes"):
        raise P.PlanError(f"--backend: must be threads or processes (got {o['backend']!r})")
    sch = o["scheduler"]
    if sch is not None and not (sch.startswith(("tcp://", "tls://")) and ":" in sch.split("://", 1)[1]
                                or sch.startswith("inproc://")):  # inproc: a cluster inside this process
        raise P.PlanError(f"--scheduler {sch!r}: expected tcp://HOST:PORT")
    return o


def _plan(sc, o, metric):
    seed = sc.simulation.seed if o["seed"] is None else o["seed"]
    if o["kind"] == "corners":
        return P.corners_plan(sc, o["force"])
    if o["kind"] == "sweep":
        return P.sweep_plan(sc, o["sweep"])
    if o["kind"] == "sobol":
        return P.sobol_plan(sc, o["sobol"], seed)
    if o["kind"] == "worst-case":
        return P.worst_case_plan(sc, o["draws"] or 200, seed, metric)
    return P.monte_carlo_plan(sc, sc.uncertainty.draws if o["draws"] is None else o["draws"], seed)


def _nominal(plan):
    """(Result, flat metrics) of the nominal run (the scenario itself, controller model pinned)."""
    from gearplay.results.measures import flatten_metrics, metrics
    from gearplay.results.result import SimulationError
    from gearplay.sim.run import simulate

    try:
        res = simulate(plan.scenario)
    except SimulationError as exc:
        return None, {"error": " ".join(str(exc).split())}
    return res, flatten_metrics(metrics(res))


def _check_metrics(nominal_flat: dict, metric: str, requirements) -> None:
    if "error" in nominal_flat:
        return  # the nominal run stopped: the names cannot be checked against it
    for flag, key in [("--metric", metric)] + [("--require", r.key) for r in requirements]:
        if key not in nominal_flat:
            near = [k for k in nominal_flat if key.split(".")[-1] in k][:5] or list(nominal_flat)[:8]
            raise P.PlanError(f"{flag} {key}: not a metric of this scenario (e.g. {', '.join(near)})")


def _metric(o, sc) -> str:
    if o["metric"] is not None:
        if not o["metric"].strip():
            raise P.PlanError(f"--metric {o['metric']!r}: must be a metric name, e.g. {DEFAULT_METRIC}")
        return o["metric"].strip()
    return DEFAULT_METRIC if sc.simulation.duration > 5.0 else FALLBACK_METRIC


def _trajectories(plan, nominal):
    def get(worst):
        from gearplay.results.result import SimulationError
        from gearplay.sim.run import simulate

        sc = plan.build(worst["params"], worst["run"])
        if nominal is None or isinstance(sc, Exception):
            return nominal, None
        try:
            return nominal, simulate(sc)
        except SimulationError:
            return nominal, None

    return get


def _run(plan, o, journal, executor, metric) -> dict | None:
    from gearplay.studies.progress import make_progress
    from gearplay.studies.runner import execute_plan, run_worst_case

    done = len(journal.offsets)
    journal.open()
    try:
        with make_progress(plan.n, done, quiet=o["quiet"], label=plan.kind) as prog:
            if plan.kind == "worst-case":
                return run_worst_case(plan, journal, executor, prog, metric)
            execute_plan(plan, journal, executor, prog)
            return None
    finally:
        journal.close(complete=False)


def _report(summary, out, names, wall, resumed) -> None:
    s = summary
    print(f"{s['runs']} runs in {wall:.1f} s ({resumed} from the journal): {s['ok']} ok, {s['diverged']} diverged, "
          f"{s['refused']} refused")
    st = s["metrics"].get(s["metric"], {"count": 0})
    if st.get("count"):
        print(f"  {s['metric']}: mean {fmt_num(st['mean'], 4)}, q95 {fmt_num(st['q95'], 4)}, "
              f"max {fmt_num(st['max'], 4)} (run {st['max_run']})")
    for r in (s.get("requirements") or {}).get("requirements", []):
        bad = ", ".join(map(str, r["failing_runs"][:10])) + (" ..." if r["failing"] > 10 else "")
        print(f"  require {r['require']}: {r['passed']}/{s['runs']} pass ({fmt_num(100 * r['pass_rate'], 4)} %)"
              + (f"; failing runs {bad}" if r["failing"] else ""))
    w = s.get("worst")
    if w is not None and s["kind"] in ("corners", "worst-case", "sweep"):
        print(f"  worst: run {w['run']}, {s['metric']} = {fmt_num(w['value'], 4)} at "
              + ", ".join(f"{k} = {fmt_num(v, 4) if isinstance(v, float) else v}" for k, v in w["params"].items()))
    if "sobol" in s:
        si = s["sobol"]
        if "indices" in si:
            print(f"  Sobol' total order: " + ", ".join(f"{d['key']} {fmt_num(d['ST'], 3)}" for d in
                                                        sorted(si["indices"], key=lambda d: -d["ST"])))
        else:
            print(f"  Sobol': {si['note']}")
    print(f"  wrote {', '.join(names)} to {out}")


def main(args) -> int:
    """``gearplay study``; ``args`` as parsed by :func:`gearplay.apps.cli.build_parser` (missing flags: defaults)."""
    from gearplay.apps.cli import check_out_dir, write_outputs
    from gearplay.scenario import load_scenario, parse_overrides
    from gearplay.studies.executor import make_executor
    from gearplay.studies.journal import Journal
    from gearplay.studies.outputs import write_study
    from gearplay.studies.batch import default_workers

    o = _opts(args)
    requirements = [P.parse_require(t) for t in o["require"]]
    overrides = getattr(args, "overrides", None) or parse_overrides(o["set"])
    out = check_out_dir(args.out, STUDY_FILES)
    sc = load_scenario(args.scenario, overrides or None)
    metric = _metric(o, sc)
    plan = _plan(sc, o, metric)
    fp = P.fingerprint(plan)
    journal = Journal(out, fp, {"kind": plan.kind, "scenario": sc.name, "runs": plan.n}, o["resume"])
    resumed = journal.check()
    workers = o["workers"] or default_workers()
    t0 = time.perf_counter()
    with make_executor(o["backend"], workers, plan.n, o["scheduler"]) as executor:
        nominal, nominal_flat = _nominal(plan)
        _check_metrics(nominal_flat, metric, requirements)
        where = f"scheduler {o['scheduler']} ({executor.workers} threads)" if o["scheduler"] else f"{workers} {o['backend']}"
        if not o["quiet"]:
            print(f"gearplay study: {plan.kind} of {sc.name}, {plan.n} runs ({resumed} in the journal), {where}", flush=True)
        search = _run(plan, o, journal, executor, metric)
    wall = time.perf_counter() - t0
    ctx = {"plan": plan, "metric": metric, "requirements": requirements, "fingerprint": fp, "nominal_flat": nominal_flat,
           "search": search, "trajectories": _trajectories(plan, nominal),
           "execution": {"backend": "dask" if o["scheduler"] else o["backend"], "scheduler": o["scheduler"],
                         "workers": executor.workers, "wall_s": wall, "from_journal": resumed}}
    box = {}
    names = write_outputs(out, lambda tmp: box.update(summary=write_study(tmp, ctx, journal)))
    journal.close(complete=True)
    if not o["quiet"]:
        _report(box["summary"], out, names, wall, resumed)
    return 0
