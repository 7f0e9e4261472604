"""What a study runs: its plan (run index -> parameter values -> scenario), the ``--sweep`` and
``--require`` syntax, and the study fingerprint.

A plan is deterministic: run i's values depend on the study's definition and
i only (Monte Carlo: (seed, i), :mod:`gearplay.studies.uncertainty`; corners,
sweeps and Sobol' samples: row i of a fixed table), so runs may be executed in
any order, on any worker, resumed, and give the same rows.

Kinds
-----
``monte-carlo``  ``draws`` runs drawn from ``[uncertainty]``.
``corners``      the 2^k corners of the box, signs in ``itertools.product((-1, +1), repeat=k)`` order
                 (the keys in name order); k <= :data:`MAX_CORNER_KEYS` unless forced.
``sweep``        the grid of one or more ``--sweep KEY=...`` axes (the last key varies fastest),
                 applied like ``--set`` (validated per run); the controller's model stays pinned.
``sobol``        SALib's Sobol' sequence (Saltelli's scheme) of N (D + 2) points in the box.
``worst-case``   (:mod:`gearplay.studies.search`) the points of a seeded differential evolution.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import re
from dataclasses import asdict, dataclass, field

from gearplay.studies.uncertainty import apply_values, box, distributions, draw_values, keep_nominal, run_seed
from gearplay.textio import fmt_num, json_dumps

__all__ = ["Plan", "Requirement", "parse_sweep", "parse_require", "monte_carlo_plan", "corners_plan", "sweep_plan",
           "sobol_plan", "worst_case_plan", "PlanError", "fingerprint", "MAX_CORNER_KEYS", "MAX_RUNS"]

#: Largest k of a corner study without ``--force`` (2^12 = 4096 runs).
MAX_CORNER_KEYS = 12
#: Largest number of runs a study may plan (a journal line each).
MAX_RUNS = 10_000_000


class PlanError(ValueError):
    """A study definition that cannot be run (one line naming the flag or field)."""


@dataclass(frozen=True)
class Plan:
    """The runs of a study.

    Attributes
    ----------
    kind : str
    scenario : Scenario
        The base scenario (its controller model pinned to the nominal one).
    keys : tuple of str
        The dotted parameter names (columns of runs.parquet).
    n : int
        Number of runs (worst case: the evaluation budget).
    settings : dict
        What defines the runs (JSON; part of the fingerprint).
    table : tuple
        Per run, the parameter values (corners, sweep, Sobol'); empty for
        Monte Carlo (drawn on demand) and the worst case.
    seed : int
    """

    kind: str
    scenario: object
    keys: tuple
    n: int
    settings: dict
    table: tuple = ()
    seed: int = 0
    dists: tuple = field(default=(), repr=False)
    sweep_data: dict = field(default=None, repr=False, compare=False)

    def values(self, i: int) -> dict:
        """{key: value} of run ``i``."""
        if self.kind == "monte-carlo":
            return draw_values(self.scenario, self.dists, self.seed, i)
        return dict(zip(self.keys, self.table[i]))

    def build(self, values: dict, i: int):
        """The scenario of run ``i`` with ``values``, or the ValueError that refuses it."""
        try:
            if self.kind == "sweep":
                from gearplay.scenario import scenario_from_dict

                return scenario_from_dict(self.sweep_data, dict(values), name=self.scenario.name)
            seed = run_seed(self.seed, i) if self.kind == "monte-carlo" else None
            return apply_values(self.scenario, values, seed)
        except ValueError as exc:
            return exc


@dataclass(frozen=True)
class Requirement:
    """``--require 'KEY<=VALUE'``: a run passes if it finished and its metric satisfies the bound."""

    key: str
    op: str
    value: float

    @property
    def text(self) -> str:
        return f"{self.key}{self.op}{fmt_num(self.value)}"

    def passes(self, v) -> bool:
        if v is None or not isinstance(v, (int, float)) or math.isnan(v):
            return False
        return {"<=": v <= self.value, "<": v < self.value, ">=": v >= self.value, ">": v > self.value}[self.op]


_REQ = re.compile(r"^\s*([A-Za-z0-9_.]+)\s*(<=|>=|<|>)\s*([^<>=\s]+)\s*$")


def parse_require(text: str) -> Requirement:
    """``"load_tracking.rms_after_5s<=0.005"`` -> :class:`Requirement`; PlanError for bad syntax."""
    m = _REQ.match(text or "")
    if not m:
        raise PlanError(f"--require {text!r}: expected METRIC<=VALUE (or <, >=, >), e.g. 'load_tracking.rms_after_5s<=0.005'")
    try:
        v = float(m.group(3))
    except ValueError:
        raise PlanError(f"--require {text!r}: {m.group(3)!r} is not a number") from None
    if not math.isfinite(v):
        raise PlanError(f"--require {text!r}: the bound must be finite")
    return Requirement(m.group(1), m.group(2), v)


def _sweep_values(text: str, spec: str) -> list:
    import tomllib

    if ":" in spec and (spec.count(":") != 2 or "," in spec):
        raise PlanError(f"--sweep {text!r}: a range is START:STOP:COUNT (three parts), e.g. plant.backlash=0.02:0.2:10")
    if spec.count(":") == 2:
        a, b, n = spec.split(":")
        try:
            lo, hi, count = float(a), float(b), int(n)
        except ValueError:
            raise PlanError(f"--sweep {text!r}: START:STOP:COUNT needs two numbers and an integer count") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or count < 1:
            raise PlanError(f"--sweep {text!r}: START and STOP must be finite and COUNT >= 1")
        return [lo + (hi - lo) * k / (count - 1) for k in range(count)] if count > 1 else [lo]
    out = []
    for item in spec.split(","):
        item = item.strip()
        if not item:
            raise PlanError(f"--sweep {text!r}: an empty value in the list")
        try:
            out.append(tomllib.loads(f"v = {item}")["v"])
        except tomllib.TOMLDecodeError:
            out.append(item)  # a bare word, e.g. controller.kind=pid,hybrid-smc
    return out


def parse_sweep(text: str) -> tuple[str, list]:
    """``"plant.backlash=0.02:0.2:10"`` or ``"controller.torque_limit=0.2,0.4,0.8"`` -> (key, values)."""
    key, eq, spec = (text or "").partition("=")
    key = key.strip()
    if not eq or not re.match(r"^[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)+$", key) or not spec.strip():
        raise PlanError(f"--sweep {text!r}: expected KEY=START:STOP:COUNT or KEY=V1,V2,..., e.g. plant.backlash=0.02:0.2:10")
    return key, _sweep_values(text, spec.strip())


def _flat_keys(data: dict, prefix: str = "") -> set:
    out = set()
    for k, v in data.items():
        out.add(prefix + k)
        if isinstance(v, dict):
            out |= _flat_keys(v, prefix + k + ".")
    return out


def _need_box(scenario, what: str) -> list:
    b = box(scenario)
    if not b:
        raise PlanError(f"{what}: the scenario has no [uncertainty] distributions: nothing to vary "
                        "(add [uncertainty.rel], box = \"paper-table4\" or [uncertainty.plant.<field>])")
    return b


def monte_carlo_plan(scenario, draws: int, seed: int) -> Plan:
    """``draws`` runs drawn from ``[uncertainty]`` (the module's draw rule)."""
    _need_box(scenario, "monte carlo")
    if draws < 1 or draws > MAX_RUNS:
        raise PlanError(f"--draws: must be in [1, {MAX_RUNS}] (got {draws})")
    dists = distributions(scenario)
    keys = tuple(d.key for d in dists)
    settings = {"draws": draws, "seed": seed, "distributions": [asdict(d) for d in dists]}
    return Plan("monte-carlo", keep_nominal(scenario), keys, draws, settings, seed=seed, dists=dists)


def corners_plan(scenario, force: bool = False) -> Plan:
    """The 2^k corners of the box (keys in name order)."""
    b = _need_box(scenario, "--corners")
    if len(b) > MAX_CORNER_KEYS and not force:
        raise PlanError(f"--corners: {len(b)} uncertain fields make 2^{len(b)} = {2 ** len(b)} corners "
                        f"(more than 2^{MAX_CORNER_KEYS}); add --force to run them all")
    keys = tuple(k for k, _, _ in b)
    table = tuple(tuple(lo if s < 0 else hi for (_, lo, hi), s in zip(b, signs))
                  for signs in itertools.product((-1, 1), repeat=len(b)))
    return Plan("corners", keep_nominal(scenario), keys, len(table), {"box": [list(x) for x in b]}, table=table)


def sweep_plan(scenario, sweeps: list[str]) -> Plan:
    """The grid of the ``--sweep`` axes; unknown keys are refused before anything runs."""
    from gearplay.scenario import scenario_to_dict
    from gearplay.scenario.schema import field_ranges

    axes = [parse_sweep(t) for t in sweeps]
    keys = tuple(k for k, _ in axes)
    if len(set(keys)) != len(keys):
        raise PlanError(f"--sweep: a key is given twice ({', '.join(keys)})")
    base = keep_nominal(scenario)
    data = scenario_to_dict(base)
    known = _flat_keys(data) | set(field_ranges())
    for k in keys:
        if k not in known:
            raise PlanError(f"--sweep {k}: unknown scenario field (see `gearplay show SCENARIO` for the keys)")
    table = tuple(itertools.product(*[v for _, v in axes]))
    if len(table) > MAX_RUNS:
        raise PlanError(f"--sweep: the grid has {len(table)} points (more than {MAX_RUNS})")
    settings = {"axes": [[k, v] for k, v in axes]}
    return Plan("sweep", base, keys, len(table), settings, table=table, sweep_data=data)


def sobol_plan(scenario, n: int, seed: int) -> Plan:
    """SALib's Sobol' sample (``calc_second_order=False``): N (D + 2) points of the box."""
    from SALib.sample import sobol as sobol_sample

    b = _need_box(scenario, "--sobol")
    if n < 2 or n > MAX_RUNS:
        raise PlanError(f"--sobol: N must be in [2, {MAX_RUNS}] (got {n})")
    if n & (n - 1):
        raise PlanError(f"--sobol: N must be a power of 2 for Sobol' sequences (got {n}; e.g. {1 << (n.bit_length() - 1)})")
    flat = [(k, lo, hi) for k, lo, hi in b if hi > lo]
    if not flat:
        raise PlanError("--sobol: every uncertain field has an empty range")
    problem = {"num_vars": len(flat), "names": [k for k, _, _ in flat], "bounds": [[lo, hi] for _, lo, hi in flat]}
    x = sobol_sample.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
    table = tuple(tuple(float(v) for v in row) for row in x)
    settings = {"n": n, "seed": seed, "box": [list(t) for t in flat], "scheme": "SALib sobol, calc_second_order=False"}
    return Plan("sobol", keep_nominal(scenario), tuple(problem["names"]), len(table), settings, table=table, seed=seed)


def fingerprint(plan: Plan, extra: dict | None = None) -> str:
    """sha256 of what defines the runs: kind, settings, the resolved scenario (and ``extra``)."""
    from gearplay import __version__
    from gearplay.scenario import scenario_to_dict

    doc = {"kind": plan.kind, "settings": plan.settings, "scenario": scenario_to_dict(plan.scenario),
           "extra": extra or {}, "gearplay": __version__}
    return hashlib.sha256(json_dumps(doc).encode()).hexdigest()


def worst_case_plan(scenario, budget: int, seed: int, metric: str) -> Plan:
    """The box of a worst-case search of about ``budget`` runs (:func:`gearplay.studies.search.de_budget`)."""
    from gearplay.studies.search import de_budget

    b = [(k, lo, hi) for k, lo, hi in _need_box(scenario, "--worst-case") if hi > lo]
    if not b:
        raise PlanError("--worst-case: every uncertain field has an empty range")
    if budget < 4 or budget > MAX_RUNS:
        raise PlanError(f"--draws: the worst-case budget must be in [4, {MAX_RUNS}] (got {budget})")
    popsize, maxiter, runs = de_budget(budget, len(b))
    settings = {"budget": budget, "seed": seed, "metric": metric, "box_bounds": [[lo, hi] for _, lo, hi in b],
                "popsize": popsize, "maxiter": maxiter, "method": "scipy differential_evolution best1bin, deferred"}
    return Plan("worst-case", keep_nominal(scenario), tuple(k for k, _, _ in b), runs, settings, seed=seed)
