"""``gearplay tune``: robust tuning of a controller kind's ``[controller.design]`` keys over the uncertainty box.

::

    gearplay tune SCENARIO [--controller KIND] [--keys k1,k2:LO:HI,...] --metric KEY [--stat worst|q95|mean]
                  [--require 'KEY<=V' ...] [--draws N] [--budget RUNS] [--seed S] [--workers W]
                  [--scheduler tcp://...] [--resume] [--quiet] [--set KEY=VALUE] --out DIR

The loop (what MATLAB's ``systune`` does with uncertain parameters; docs/tuning.md):

1. the set: the nominal plant, the corners of the scenario's ``[uncertainty]`` box (all 2^k for
   k <= 3, else the two diagonal corners: every field at its low, every field at its high end) and
   ``--draws`` draws (default 2) of the box;
2. tune: CMA-ES (the ``cma`` package, seeded through its ``randn``) over the keys' search ranges
   (:mod:`gearplay.studies.tune_space`) minimises the ``--stat`` of ``--metric`` over the set,
   log-transformed, among the designs that meet every ``--require`` on every plant of the set;
   a design that does not is ranked after all those that do, by the sum over the requirements of
   log(1 + relative violation) on their worst plants (Deb's rule as one number);
3. search: the study's worst-case search (:func:`gearplay.studies.search.worst_case`) looks for
   the box's worst plant of the tuned design (the same per-plant score);
4. stop when that worst case is within ``--tolerance`` (5 %) of the set's worst, or after
   ``--rounds`` (4) rounds, or when the budget is spent; else add the plant to the set, re-tune
   from the incumbent.

The tuned design is the best, on the final set, of the rounds' incumbents and the untuned design.
Every run goes through the study executor and the journal (``DIR/.gearplay-study/``): the same
rows in any worker count, ``--resume`` continues, Dask via ``--scheduler``. A (design, plant) pair
already run is not run again.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from gearplay.studies.plans import PlanError, Requirement
from gearplay.studies.tune_space import TuneKey, design_scenario

__all__ = ["main", "TuneProblem", "TUNE_FILES", "MAX_ALL_CORNERS", "INFEASIBLE", "FAILED"]

#: What tune writes into --out.
TUNE_FILES = ("tuned.toml", "tune.json", "convergence.png", "tune.html")
#: Boxes of at most this many fields put all their corners into the set; larger ones the two diagonal corners.
MAX_ALL_CORNERS = 3
#: Search objective of a design (or a plant) that violates a requirement: this plus the log(1 + relative violations).
#: Above any transformed metric, so a design that meets every requirement beats any that does not.
INFEASIBLE = 1e3
#: Search objective of a design whose run failed on some plant (plus the number of failed plants).
FAILED = 1e6
#: The per-plant score column the worst-case search maximises.
SCORE = "tune.score"


@dataclass(frozen=True)
class TuneProblem:
    """What is tuned, over what, for what.

    Attributes
    ----------
    scenario : Scenario
        The scenario (overrides applied, the tuned kind set); its design is the untuned one.
    keys : tuple of TuneKey
    box : list of (dotted plant key, lo, hi)
    metric : str
    stat : ``worst`` | ``q95`` | ``mean``
    requirements : tuple of Requirement
    log : bool
        The objective is searched as log(metric) (a positive metric).
    """

    scenario: object
    keys: tuple
    box: list
    metric: str
    stat: str
    requirements: tuple = ()
    log: bool = True
    base: object = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        from gearplay.studies.uncertainty import keep_nominal

        object.__setattr__(self, "base", keep_nominal(self.scenario))

    @property
    def columns(self) -> tuple:
        """The parameter columns of a run: the design keys, then the plant keys."""
        return tuple(k.column for k in self.keys) + tuple(b[0] for b in self.box)

    def design(self, u) -> dict:
        """{key: value} at the normalised point ``u``."""
        return {k.name: k.value(x) for k, x in zip(self.keys, u)}

    def untuned(self) -> dict:
        """The untuned design: {} (the scenario's own values)."""
        return {}

    def build(self, design: dict, plant: dict, seed=None):
        """The scenario of one run, or the ValueError that refuses it."""
        from gearplay.studies.uncertainty import apply_values

        try:
            return apply_values(design_scenario(self.base, design), plant, seed)
        except ValueError as exc:
            return exc

    def transform(self, v: float) -> float:
        return math.log(max(v, 1e-300)) if self.log else v

    def tolerance(self, score: float, tol: float) -> float:
        """A relative tolerance ``tol`` of the metric (or of a violation), in score units at ``score``."""
        if score >= INFEASIBLE or self.log:
            return math.log1p(tol)
        return tol * abs(score)


# ----------------------------------------------------------------------------
# scoring
# ----------------------------------------------------------------------------
def _value(row: dict, key: str):
    v = row.get(key)
    if row.get("status") != "ok" or v is None or isinstance(v, bool) or not math.isfinite(v):
        return None
    return float(v)


def _violation(req: Requirement, v) -> float:
    """log(1 + relative violation) of ``req`` by value ``v`` (0 when met; inf when the run has no value)."""
    if v is None:
        return math.inf
    if req.passes(v):
        return 0.0
    scale = abs(req.value) if req.value != 0 else 1.0
    return max(math.log1p(abs(v - req.value) / scale), 1e-12)


def _stat(values: list, stat: str) -> float:
    a = np.asarray(values, dtype=float)
    if stat == "worst":
        return float(a.max())
    if stat == "q95":
        return float(np.percentile(a, 95))
    return float(a.mean())


def _req_summary(rows: list, reqs) -> list:
    out = []
    for r in reqs:
        vals = [_value(row, r.key) for row in rows]
        ok = [v for v in vals if v is not None]
        worst = (max(ok) if r.op in ("<=", "<") else min(ok)) if ok else None
        passed = sum(1 for v in vals if r.passes(v))
        out.append({"require": r.text, "worst": worst, "passed": passed, "plants": len(rows), "met": passed == len(rows)})
    return out


def evaluate(problem: TuneProblem, rows: list) -> dict:
    """The design's score on a set of plants (``rows``: one run per plant).

    Returns
    -------
    dict
        ``f`` (the search objective: the transformed ``stat`` of the metric if every requirement
        holds on every plant, else :data:`INFEASIBLE` + the sum of each requirement's worst
        log(1 + relative violation); :data:`FAILED` + the number of failed plants if a run failed),
        ``objective`` (the stat, None if a run failed), ``failed``, ``feasible``
        (every requirement met on every plant) and ``requirements`` (worst value, plants passed).
    """
    vals = [_value(r, problem.metric) for r in rows]
    failed = sum(1 for v in vals if v is None)
    reqs = _req_summary(rows, problem.requirements)
    feasible = all(r["met"] for r in reqs) and failed == 0
    if failed:
        return {"f": FAILED + failed, "objective": None, "failed": failed, "feasible": False, "requirements": reqs}
    obj = _stat(vals, problem.stat)
    viol = sum(max(_violation(q, _value(row, q.key)) for row in rows) for q in problem.requirements)
    f = problem.transform(obj) if viol == 0 else INFEASIBLE + viol
    return {"f": f, "objective": obj, "failed": 0, "feasible": feasible,
            "requirements": reqs}


def plant_score(problem: TuneProblem, row: dict):
    """The score of one plant (the worst-case search maximises it): as :func:`evaluate`'s ``f``; None if failed."""
    v = _value(row, problem.metric)
    if v is None:
        return None
    viol = sum(_violation(q, _value(row, q.key)) for q in problem.requirements)
    return problem.transform(v) if viol == 0 else INFEASIBLE + viol


# ----------------------------------------------------------------------------
# the runs: executor + journal + cache
# ----------------------------------------------------------------------------
class Runs:
    """Runs (design, plant) pairs through the executor, journaled, each pair at most once.

    Run indices are given in the order the (deterministic) loop asks for new pairs, so a resumed
    tune asks for the same runs in the same order and finds them in the journal.
    """

    def __init__(self, problem: TuneProblem, journal, executor, progress):
        self.problem, self.journal, self.executor, self.progress = problem, journal, executor, progress
        self.cache: dict = {}
        self.next = 0

    def _key(self, design: dict, plant: dict, seed):
        return tuple(design.get(k.name) for k in self.problem.keys), tuple(plant[b[0]] for b in self.problem.box), seed

    def _params(self, design: dict, plant: dict) -> dict:
        p = {k.column: design.get(k.name) for k in self.problem.keys}
        p.update(plant)
        return p

    def rows(self, requests: list) -> list:
        """The rows of ``[(design, plant, noise seed or None), ...]``, in that order."""
        from gearplay.studies.runner import row_with_params

        index, new = [], []
        for design, plant, seed in requests:
            key = self._key(design, plant, seed)
            if key not in self.cache:
                self.cache[key] = self.next
                new.append((self.next, design, plant, seed))
                self.next += 1
            index.append(self.cache[key])
        params = {i: self._params(d, p) for i, d, p, _ in new}
        todo = [(i, self.problem.build(d, p, s)) for i, d, p, s in new if not self.journal.done(i)]
        self.progress.advance(len(new) - len(todo))
        for row in self.executor.imap(todo):
            self.journal.append(row_with_params(row, self.problem.columns, params[row["run"]]))
            self.progress.advance()
        out = []
        for i in index:
            row = self.journal.row(i)
            if i in params and any(row.get(c) != v for c, v in params[i].items()):
                raise RuntimeError(f"--resume: run {i} of the journal has other parameters than the tuning asks for "
                                   "(the journal is from another version); use another --out")
            out.append(row)
        return out

    def on_set(self, design: dict, plants: list) -> list:
        return self.rows([(design, p, None) for p in plants])


# ----------------------------------------------------------------------------
# the set of plants
# ----------------------------------------------------------------------------
def initial_set(problem: TuneProblem, draws: int, seed: int) -> list:
    """The nominal plant, the corners (all for k <= :data:`MAX_ALL_CORNERS`, else the two diagonal ones), ``draws`` draws."""
    import itertools

    from gearplay.studies.uncertainty import distributions, draw_values, nominal_value

    sc, box = problem.scenario, problem.box
    plants = [{k: float(nominal_value(sc, k)) for k, _, _ in box}]
    signs = itertools.product((0, 1), repeat=len(box)) if len(box) <= MAX_ALL_CORNERS else [(0,) * len(box), (1,) * len(box)]
    plants += [{k: float(b[1 + s]) for b, s, k in zip(box, sg, (b[0] for b in box))} for sg in signs]
    dists = distributions(sc)
    plants += [{k: float(v) for k, v in draw_values(sc, dists, seed, i).items()} for i in range(draws)]
    return plants


# ----------------------------------------------------------------------------
# the budget
# ----------------------------------------------------------------------------
def popsize(dims: int) -> int:
    """CMA-ES's default population size, 4 + floor(3 ln D)."""
    return 4 + int(3 * math.log(dims))


def plan_budget(budget: int, n_set: int, dims: int, box_dims: int, rounds: int) -> dict:
    """How ``--budget`` runs are spent: the population, the worst-case search of each round, the rounds' shares.

    Each round's worst-case search gets about budget / (4 rounds) runs (at least 4 per box field,
    :func:`gearplay.studies.search.de_budget`); of the rest the first round may spend 60 %, each
    later round an equal share of the other 40 %.

    Raises
    ------
    PlanError
        ``--budget`` below one round: the set once, one generation and one search.
    """
    from gearplay.studies.search import de_budget

    lam = popsize(dims)
    target = max(4 * box_dims, budget // (4 * rounds))
    _, _, search = de_budget(target, box_dims)
    minimum = n_set * (1 + lam) + search
    if budget < minimum:
        raise PlanError(f"--budget: must be >= {minimum} runs here (got {budget}): the {n_set} plants of the set "
                        f"for the untuned design and one generation of {lam} designs, and a {search}-run worst-case search")
    tuning = budget - rounds * search
    first = max(n_set * (1 + lam), (6 * tuning) // 10) if rounds > 1 else tuning
    later = max(0, (tuning - first) // (rounds - 1)) if rounds > 1 else 0
    return {"budget": budget, "popsize": lam, "search_target": target, "search_runs": search, "first_round": first,
            "later_rounds": later, "rounds": rounds}


# ----------------------------------------------------------------------------
# the loop
# ----------------------------------------------------------------------------
def _candidate(problem, runs, cand: dict, plants: list) -> dict:
    ev = evaluate(problem, runs.on_set(cand["design"], plants))
    return dict(cand, **ev)


def _generation(rnd: int, gen: int, n_runs: int, best: dict, evs: list) -> dict:
    """The history entry of one generation: the best so far, the generation's best (meeting the requirements) and median."""
    ok = [e["objective"] for e in evs if e["objective"] is not None]
    feasible = [e["objective"] for e in evs if e["feasible"]]
    return {"round": rnd + 1, "generation": gen + 1, "runs": n_runs, "best_f": best["f"], "best_objective": best["objective"],
            "best_feasible": best["feasible"], "best_requirements": [r["worst"] for r in best["requirements"]],
            "generation_best": min(feasible) if feasible else None,
            "generation_median": float(np.median(ok)) if ok else None, "generation_feasible": len(feasible),
            "generation_size": len(evs)}


def tune_round(problem, runs, plants: list, start: dict, others: list, allowed: int, sigma: float, seed: int,
               rnd: int, history: list) -> dict:
    """One CMA-ES search on ``plants`` from ``start``; the best of it and of ``others`` (designs re-scored on the set).

    Spends at most ``allowed`` new runs (whole generations of ``popsize`` designs x the set).
    """
    import cma

    t0, m, lam = runs.next, len(plants), popsize(len(problem.keys))
    best = None
    starts = [_candidate(problem, runs, cand, plants) for cand in [start] + others]
    for c in starts:
        if best is None or c["f"] < best["f"]:
            best = c
    history.append(_generation(rnd, -1, runs.next, best, starts))  # generation 0: where the round starts
    rng = np.random.default_rng([seed, rnd])
    es = cma.CMAEvolutionStrategy(list(start["u"]), sigma, {
        "bounds": [0.0, 1.0], "popsize": lam, "seed": math.nan, "verbose": -9,
        "randn": lambda n_pop, n_dim: rng.standard_normal((n_pop, n_dim))})
    gen = 0
    while runs.next - t0 + lam * m <= allowed and not es.stop():
        xs = [np.clip(np.asarray(x, dtype=float), 0.0, 1.0) for x in es.ask()]
        designs = [problem.design(x) for x in xs]
        rows = runs.rows([(d, p, None) for d in designs for p in plants])
        evs = [evaluate(problem, rows[j * m:(j + 1) * m]) for j in range(len(xs))]
        for x, d, ev in zip(xs, designs, evs):
            if ev["f"] < best["f"]:
                best = dict(ev, design=d, u=[float(v) for v in x], label=f"round {rnd + 1}")
        es.tell(xs, [ev["f"] for ev in evs])
        history.append(_generation(rnd, gen, runs.next, best, evs))
        gen += 1
    return dict(best, generations=gen)


def search_worst(problem, runs, design: dict, target: int, seed: int) -> dict:
    """The study's worst-case search of the box for ``design``: the plant of the largest :func:`plant_score`."""
    from gearplay.studies.search import worst_case

    free = [(k, lo, hi) for k, lo, hi in problem.box if hi > lo]
    fixed = {k: lo for k, lo, hi in problem.box if not hi > lo}

    def run_batch(items):
        rows = runs.rows([(design, {**fixed, **v}, None) for _, v in items])
        return [dict(r, **{SCORE: plant_score(problem, r)}) for r in rows]

    res = worst_case(tuple(k for k, _, _ in free), [(lo, hi) for _, lo, hi in free], SCORE, target, seed, run_batch)
    plant = {**fixed, **res["params"]}
    row = runs.rows([(design, plant, None)])[0]
    return {"plant": plant, "score": res["value"], "failed": res["failed"], "metric": _value(row, problem.metric),
            "evaluations": res["evaluations"]}


def _round_record(problem, runs, best, plants, wc, tol) -> dict:
    scores = [plant_score(problem, r) for r in runs.on_set(best["design"], plants)]
    s_set = max((s for s in scores), default=None) if all(s is not None for s in scores) else None
    conv = (wc["score"] is not None and s_set is not None
            and wc["score"] <= s_set + problem.tolerance(s_set, tol))
    return {"set_size": len(plants), "design": best["design"], "f": best["f"], "objective": best["objective"],
            "feasible": best["feasible"], "generations": best.get("generations", 0), "set_worst_score": s_set,
            "worst_case": wc, "converged": bool(conv), "runs": runs.next}


def tune_loop(problem, runs, plants: list, budget: dict, seed: int, tol: float) -> dict:
    """The systune-style loop (module docstring): rounds of tune + worst-case search; the final choice.

    Returns
    -------
    dict
        ``plants`` (the final set), ``rounds``, ``history`` (one entry per generation), ``stopped``
        (converged / rounds / budget), ``best`` and ``untuned`` (each evaluated on the final set).
    """
    untuned = {"design": {}, "u": [k.position(k.untuned) for k in problem.keys], "label": "untuned"}
    incumbents, rounds, history, stopped = [], [], [], "rounds"
    for rnd in range(budget["rounds"]):
        left = budget["budget"] - runs.next
        m = len(plants)
        if rnd > 0 and left < budget["search_runs"] + m * (1 + budget["popsize"]):
            stopped = "budget"
            break
        share = budget["first_round"] if rnd == 0 else budget["later_rounds"]
        allowed = min(share, left - budget["search_runs"])
        start = incumbents[-1] if incumbents else untuned
        others = [untuned] if incumbents else []
        best = tune_round(problem, runs, plants, start, others, allowed, 0.25 if rnd == 0 else 0.1, seed, rnd, history)
        incumbents.append(best)
        wc = search_worst(problem, runs, best["design"], budget["search_target"], seed + 7919 * (rnd + 1))
        rounds.append(_round_record(problem, runs, best, plants, wc, tol))
        if rounds[-1]["converged"]:
            stopped = "converged"
            break
        plants = plants + [wc["plant"]]
    finals = [_candidate(problem, runs, c, plants) for c in [untuned] + incumbents]
    best = min(reversed(finals), key=lambda c: c["f"])  # a tie goes to the latest incumbent
    return {"plants": plants, "rounds": rounds, "history": history, "stopped": stopped, "best": best,
            "untuned": finals[0], "incumbents": finals[1:]}


def check_draws(problem, runs, design: dict, n: int, seed: int) -> dict:
    """The design on ``n`` fresh draws: ``gearplay study TUNED --draws n --seed seed``'s runs."""
    from gearplay.studies.plans import monte_carlo_plan
    from gearplay.studies.uncertainty import run_seed

    plan = monte_carlo_plan(problem.scenario, n, seed)
    rows = runs.rows([(design, plan.values(i), run_seed(seed, i)) for i in range(n)])
    ev = evaluate(problem, rows)
    ok = [v for v in (_value(r, problem.metric) for r in rows) if v is not None]
    return {"draws": n, "seed": seed, "objective": _stat(ok, problem.stat) if ok else None, "failed": n - len(ok),
            "feasible": ev["feasible"], "requirements": ev["requirements"]}


# ----------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------
_DEFAULTS = {"controller": None, "keys": None, "metric": None, "stat": "worst", "require": None, "draws": 2,
             "budget": 1000, "seed": None, "workers": None, "scheduler": None, "resume": False, "quiet": False,
             "set": None, "check_draws": 200, "rounds": 4, "tolerance": 0.05}


def _opts(args) -> dict:
    from gearplay.studies.command import _opts as study_opts

    o = {k: getattr(args, k, d) for k, d in _DEFAULTS.items()}
    o["require"], o["set"] = o["require"] or [], o["set"] or []
    study_opts(type("A", (), {"workers": o["workers"], "seed": o["seed"], "scheduler": o["scheduler"]})())
    if o["metric"] is None or not str(o["metric"]).strip():
        raise PlanError(f"--metric {o['metric']!r}: must be a metric name, e.g. load_tracking.rms_after_5s")
    o["metric"] = o["metric"].strip()
    if o["stat"] not in ("worst", "q95", "mean"):
        raise PlanError(f"--stat {o['stat']!r}: must be worst, q95 or mean")
    for flag, lo in (("draws", 0), ("budget", 1), ("check_draws", 1), ("rounds", 1)):
        if not isinstance(o[flag], int) or o[flag] < lo:
            raise PlanError(f"--{flag.replace('_', '-')}: must be an integer >= {lo} (got {o[flag]!r})")
    if not (isinstance(o["tolerance"], (int, float)) and 0 <= o["tolerance"] < 10):
        raise PlanError(f"--tolerance: must be in [0, 10) (got {o['tolerance']!r})")
    return o


def _problem(o, args):
    """(problem, scenario) from the scenario, --set, --controller and --keys; every name checked."""
    from gearplay.scenario import load_scenario, parse_overrides
    from gearplay.studies.plans import _need_box, parse_require
    from gearplay.studies.tune_space import tune_keys

    requirements = tuple(parse_require(t) for t in o["require"])
    overrides = dict(getattr(args, "overrides", None) or parse_overrides(o["set"]))
    if o["controller"] is not None:
        from gearplay.control.registry import spec_of

        try:
            spec_of(o["controller"])
        except ValueError as exc:
            raise PlanError(f"--controller {o['controller']!r}: {str(exc).split(': ', 1)[1]}") from None
        overrides["controller.kind"] = o["controller"]
    sc = load_scenario(args.scenario, overrides or None)
    keys = tune_keys(sc, o["keys"])
    box = _need_box(sc, "gearplay tune")
    return TuneProblem(sc, keys, box, o["metric"], o["stat"], requirements)


def _nominal_check(problem) -> None:
    """Run the untuned design on the nominal plant once: the metric names must be metrics of this scenario."""
    from gearplay.results.measures import flatten_metrics, metrics
    from gearplay.results.result import SimulationError
    from gearplay.sim.run import simulate
    from gearplay.studies.command import _check_metrics

    try:
        flat = flatten_metrics(metrics(simulate(problem.base)))
    except SimulationError as exc:
        flat = {"error": str(exc)}
    _check_metrics(flat, problem.metric, problem.requirements)
    v = flat.get(problem.metric)
    if isinstance(v, (int, float)) and not isinstance(v, bool) and v <= 0:
        object.__setattr__(problem, "log", False)  # a metric that is not positive is searched as it is


def _settings(problem, o, seed, budget) -> dict:
    return {"keys": [k.as_dict() for k in problem.keys], "box": [list(b) for b in problem.box], "metric": problem.metric,
            "stat": problem.stat, "requirements": [r.text for r in problem.requirements],
            "requirement_bounds": [r.value for r in problem.requirements], "draws": o["draws"],
            "seed": seed, "check_draws": o["check_draws"], "check_seed": seed + 1, "tolerance": o["tolerance"],
            "budget": budget, "log_objective": problem.log, "infeasible": INFEASIBLE,
            "optimiser": f"cma {_cma_version()} CMA-ES, popsize {budget['popsize']}, normalised keys, bounds [0, 1]"}


def _cma_version() -> str:
    import cma

    return str(cma.__version__).split()[0]


def main(args) -> int:
    """``gearplay tune``; ``args`` as parsed by :func:`gearplay.apps.cli.build_parser` (missing flags: defaults)."""
    from gearplay.apps.cli import check_out_dir, write_outputs
    from gearplay.studies.batch import default_workers
    from gearplay.studies.executor import make_executor
    from gearplay.studies.journal import Journal
    from gearplay.studies.plans import Plan, fingerprint
    from gearplay.studies.progress import make_progress
    from gearplay.studies.tune_report import print_report, write_tune

    o = _opts(args)
    out = check_out_dir(args.out, TUNE_FILES)
    problem = _problem(o, args)
    seed = problem.scenario.simulation.seed if o["seed"] is None else o["seed"]
    plants = initial_set(problem, o["draws"], seed)
    budget = plan_budget(o["budget"], len(plants), len(problem.keys), sum(1 for b in problem.box if b[2] > b[1]), o["rounds"])
    _nominal_check(problem)
    settings = _settings(problem, o, seed, budget)
    fp = fingerprint(Plan("tune", problem.base, problem.columns, o["budget"], settings))
    journal = Journal(out, fp, {"kind": "tune", "scenario": problem.scenario.name, "runs": o["budget"]}, o["resume"])
    resumed = journal.check()
    workers = o["workers"] or default_workers()
    total = o["budget"] + 2 * o["check_draws"]
    t0 = time.perf_counter()
    with make_executor("threads", workers, total, o["scheduler"]) as executor:
        if not o["quiet"]:
            where = f"scheduler {o['scheduler']}" if o["scheduler"] else f"{workers} threads"
            print(f"gearplay tune: {problem.scenario.controller.kind} on {problem.scenario.name}, keys "
                  f"{', '.join(k.name for k in problem.keys)}, set of {len(plants)} plants, budget {o['budget']} runs "
                  f"+ {2 * o['check_draws']} check runs ({resumed} in the journal), {where}", flush=True)
        journal.open()
        try:
            with make_progress(total, 0, quiet=o["quiet"], label="tune") as prog:
                runs = Runs(problem, journal, executor, prog)
                loop = tune_loop(problem, runs, plants, budget, seed, o["tolerance"])
                n_loop = runs.next
                before = check_draws(problem, runs, {}, o["check_draws"], seed + 1)
                after = check_draws(problem, runs, loop["best"]["design"], o["check_draws"], seed + 1)
        finally:
            journal.close(complete=False)
    wall = time.perf_counter() - t0
    ctx = {"problem": problem, "loop": loop, "check_before": before, "check_after": after, "fingerprint": fp,
           "settings": settings, "runs": {"total": runs.next, "tuning": n_loop, "check": runs.next - n_loop,
                                          "from_journal": resumed},
           "execution": {"backend": "dask" if o["scheduler"] else "threads", "scheduler": o["scheduler"],
                         "workers": executor.workers, "wall_s": wall, "from_journal": resumed}}
    box = {}
    names = write_outputs(out, lambda tmp: box.update(doc=write_tune(tmp, ctx)))
    journal.close(complete=True)
    if not o["quiet"]:
        print_report(box["doc"], out, names)
    return 0
