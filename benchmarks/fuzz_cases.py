"""The cases of the fuzz campaign (benchmarks/fuzz_campaign.py): drawing, running, classifying.

A case is a JSON-able dict, drawn from a numpy Generator seeded with ``(seed, index)`` (so case i
of a seed is the same whatever the budget, and ``--case i`` replays it alone)::

    {"index": i, "path": "loader" | "toml" | "code" | "cli", "scenario": NAME,
     "family": "fuzz" | "passive", "keys": [[key, value], ...]}

``keys`` are dotted keys of docs/scenario.md (``plant.backlash``, ``controller.design.bandwidth``,
``reference.times[]`` = one item of the array) with a value drawn inside the key's documented
range, on its edges or outside (negative, zero, NaN, inf, huge, tiny, a wrong type). The entry
paths: ``loader`` = ``load_scenario(NAME, overrides)``; ``toml`` = the built-in's TOML data with the
overrides applied, written as TOML text and loaded from the file; ``code`` = the built-in loaded
with the base keys only, then every fuzzed key put in with ``dataclasses.replace`` on the
scenario's parts (no loader checks) and run with ``gearplay.simulate``; ``cli`` = ``gearplay run
NAME --set key=value ...`` in a subprocess. ``passive`` cases have no input at all (controller kind
"none", no load torque, a random initial state) so the energy invariant applies.

:func:`run_case` runs a library case and :func:`classify_exception` / :func:`classify_result`
classify it: ``ok`` / ``rejected`` (a clean rejection) / ``unhandled`` / ``nonsense``; the runner
adds ``hang`` (over the wall-clock limit).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import re
import tempfile
import traceback

import numpy as np

CLASSES = ("ok", "rejected", "unhandled", "hang", "nonsense")
PATHS = ("loader", "toml", "code", "cli")

#: base simulated duration [s] of a case, drawn uniformly in this interval
DURATION = (0.05, 0.5)
#: the most control samples / output rows a valid case may ask for (the work keys are drawn so)
WORK = 2e5
#: the same on the scipy reference engine (slow: one solve_ivp call per control sample)
WORK_REFERENCE = 2e3
#: ... and at most this many periods of an elastic mesh (its steps follow the mesh)
MESH_PERIODS = 100
#: integer keys of the schema
INT_KEYS = {"sensors.delay", "sensors.motor_counts", "sensors.load_counts", "simulation.max_events",
            "simulation.seed", "uncertainty.draws"}
#: enumerated keys: key -> the documented choices
ENUM_KEYS = {
    "plant.contact": ("rigid", "paper", "elastic"),
    "controller.kind": ("paper-smc", "hybrid-smc", "pid", "none", "keeper"),
    "controller.smoothing": ("atan", "sign", "sat", "tanh"),
    "controller.reading": ("corrected", "literal"),
    "controller.gains": ("paper", "rigorous"),
    "controller.bounds": ("paper-table4",),
    "reference.kind": ("sine", "steps", "point-to-point"),
    "disturbance.kind": ("sine", "constant", "none"),
    "simulation.engine": ("compiled", "reference"),
    "sensors.load_encoder": (True, False),
    "uncertainty.box": ("paper-table4",),
    "name": ("a-name",),
    "description": ("any text",),
}
#: the loader-only forms of the mesh keys (not fields of PlantParams)
LOADER_ONLY = {"plant.mesh_frequency", "plant.mesh_damping_ratio", "controller.bounds", "uncertainty.box"}
#: the uncertainty keys' <field> stand-ins
UNCERTAIN_FIELD = {"plant": ("motor_inertia", "backlash", "load_coulomb"), "disturbance": ("amplitude",)}
JUNK = ["abc", "", "nan", "1e3", True, False, [1.0], [], {"x": 1.0}, "rigid"]
SPECIAL = [0.0, -0.0, -1.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -1e-300, 5e-324, 1e30, -1e30]


# ----------------------------------------------------------------------------
# the documented keys
# ----------------------------------------------------------------------------
def numeric_ranges() -> dict:
    """Every documented numeric key -> (lo, hi, lo_open, hi_open, is_int): the schema's
    (``field_ranges``) and every kind's design keys (``design_ranges``)."""
    from gearplay.control.registry import design_ranges
    from gearplay.scenario.schema import field_ranges

    out = {}
    for key, r in field_ranges().items():
        lo = r.get("ge", r.get("gt"))
        hi = r.get("le", r.get("lt"))
        out[key] = (float(lo), float(hi), "gt" in r, "lt" in r, key in INT_KEYS)
    for key, (lo, hi, lo_open) in design_ranges().items():
        out[f"controller.design.{key}"] = (float(lo), float(hi), bool(lo_open), False, False)
    return out


def keys_of(kind: str, sensing: bool, path: str) -> list[str]:
    """The keys a case of a scenario with controller ``kind`` draws from (design keys of its kind only;
    the loader-only forms not on the code path)."""
    from gearplay.control.registry import design_keys

    dk = design_keys()
    own = set(dk.get(kind, {}))
    keys = []
    for key in numeric_ranges():
        if key.startswith("controller.design.") and key.rpartition(".")[2] not in own:
            continue
        if path == "code" and (key in LOADER_ONLY or key.startswith("uncertainty.")):
            continue
        keys.append(key)
    keys += [k for k in ENUM_KEYS if not (path == "code" and (k in LOADER_ONLY or k.startswith("uncertainty.")))]
    keys += [f"controller.design.{k}" for k, t in dk.get(kind, {}).items() if t is bool]
    return sorted(keys)


# ----------------------------------------------------------------------------
# drawing values
# ----------------------------------------------------------------------------
def _inside(rng, lo: float, hi: float, is_int: bool):
    if is_int:
        top = min(hi, 10 ** rng.uniform(0, math.log10(hi + 1))) if hi > 1 else hi
        return int(rng.integers(int(lo), int(max(lo, top)) + 1))
    if lo > 0:
        v = math.exp(rng.uniform(math.log(lo), math.log(hi)))
    elif lo == 0:
        v = 0.0 if rng.random() < 0.1 else 10 ** rng.uniform(max(-12.0, math.log10(hi) - 14), math.log10(hi))
    else:  # a signed range: magnitudes over many decades, either sign
        v = (1 if rng.random() < 0.5 else -1) * 10 ** rng.uniform(-6, math.log10(max(abs(lo), hi)))
    return float(min(max(v, lo), hi))


def _edge(rng, lo, hi, lo_open, hi_open, is_int):
    if is_int:
        return int(rng.choice([lo, hi, lo + 1, hi - 1]))
    cands = [np.nextafter(lo, math.inf) if lo_open else lo, np.nextafter(lo, math.inf),
             np.nextafter(hi, -math.inf) if hi_open else hi, np.nextafter(hi, -math.inf)]
    return float(cands[int(rng.integers(len(cands)))])


def _outside(rng, lo, hi, lo_open, hi_open, is_int):
    r = rng.random()
    if r < 0.2:
        return JUNK[int(rng.integers(len(JUNK)))]
    if is_int:
        c = [int(lo) - 1, int(hi) + 1, -(2 ** 63), 2 ** 64, 1.5, float(lo), "3", True]
        return c[int(rng.integers(len(c)))]
    if r < 0.55:
        return float(SPECIAL[int(rng.integers(len(SPECIAL)))])
    c = [lo if lo_open else np.nextafter(lo, -math.inf), hi if hi_open else np.nextafter(hi, math.inf),
         lo - abs(lo) - 1.0, hi * 10.0 + 1.0, -abs(hi)]
    return float(c[int(rng.integers(len(c)))])


@functools.lru_cache(maxsize=None)
def _bool_design_keys() -> frozenset:
    """``controller.design.<key>`` of every bool-typed design key the registry declares (any kind)."""
    from gearplay.control.registry import design_keys

    return frozenset(f"controller.design.{k}" for keys in design_keys().values() for k, t in keys.items() if t is bool)


def draw_value(rng, key: str, where: str | None = None):
    """A value for ``key``: inside its range, on an edge or outside; ``where`` forces the class."""
    if key in ENUM_KEYS or key in _bool_design_keys():
        choices = ENUM_KEYS.get(key, (True, False))
        if where == "outside" or (where is None and rng.random() < 0.15):
            return JUNK[int(rng.integers(len(JUNK)))] if rng.random() < 0.7 else 3.0
        return choices[int(rng.integers(len(choices)))]
    lo, hi, lo_open, hi_open, is_int = numeric_ranges()[key]
    where = where or rng.choice(["inside", "edge", "outside"], p=[0.5, 0.2, 0.3])
    if where == "inside":
        return _inside(rng, lo, hi, is_int)
    if where == "edge":
        return _edge(rng, lo, hi, lo_open, hi_open, is_int)
    return _outside(rng, lo, hi, lo_open, hi_open, is_int)


# ----------------------------------------------------------------------------
# drawing cases
# ----------------------------------------------------------------------------
def _base(rng, sc) -> list:
    """The keys every case gets: a short duration, and a work bound for the keys that scale the work."""
    return [["simulation.duration", float(round(rng.uniform(*DURATION), 4))]]


def _bound_work(keys: list, sc) -> list:
    """Shorten the duration (or slow the rates) so that a valid case asks for at most :data:`WORK`
    control samples and output rows (:data:`WORK_REFERENCE` and 2 s on the scipy reference engine). A case
    the loader refuses for its sample counts (over 1e8 control samples, 2e7 output rows) is left as it is,
    and so are values that are not finite numbers in the key's range (they are rejected anyway)."""
    vals = dict((k, v) for k, v in keys)
    ranges = numeric_ranges()

    def num(k, default):
        v = vals.get(k, default)
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        return float(v) if ok and ranges[k][0] <= v <= ranges[k][1] else None

    dur = num("simulation.duration", keys[0][1])
    rate = num("controller.sample_rate", sc.controller.sample_rate)
    out = num("simulation.output_rate", sc.simulation.output_rate)
    if dur is None or rate is None or out is None:
        return keys
    fuzzed = {k for k, _ in keys[1:]}
    extra = []
    if "simulation.duration" in fuzzed and dur > 2.0:  # a long in-range duration: slow rates keep it cheap
        if "controller.sample_rate" not in fuzzed:
            extra.append(["controller.sample_rate", 1.0])
            rate = 1.0
        if "simulation.output_rate" not in fuzzed:
            extra.append(["simulation.output_rate", 0.001])
            out = 0.001
    reference = vals.get("simulation.engine", sc.simulation.engine) == "reference"
    limit, longest = (WORK_REFERENCE, 2.0) if reference else (WORK, math.inf)
    if dur * rate > 1e8 or dur * out > 2e7:  # refused by the loader's sample-count checks: cheap
        return keys + extra
    if max(dur * rate, dur * out) > limit or dur > longest:
        short = float(min(limit / max(rate, out), longest))
        for entry in keys:
            if entry[0] == "simulation.duration":
                entry[1] = short
    return keys + extra


def _bound_stiff_reference(keys: list, name: str) -> list:
    """On the scipy reference engine the steps follow an elastic mesh's period too: a valid case simulates at most
    :data:`MESH_PERIODS` periods of the mesh (a 120 kHz mesh for 0.2 s costs the reference engine minutes:
    docs/reliability.md)."""
    import gearplay.scenario

    try:
        sc = gearplay.scenario.load_scenario(name, dict((k, v) for k, v in keys))
    except Exception:  # noqa: BLE001 - an invalid case is left as it is (the run refuses it)
        return keys
    p = sc.plant
    if sc.simulation.engine != "reference" or p.contact != "elastic":
        return keys
    n2 = p.gear_ratio ** 2
    mu = p.load_inertia * n2 * p.motor_inertia / (p.load_inertia + n2 * p.motor_inertia)
    f = math.sqrt(p.mesh_stiffness / mu) / (2 * math.pi)
    longest = max(MESH_PERIODS / f, 1e-6)
    if sc.simulation.duration > longest:
        for entry in keys:
            if entry[0] == "simulation.duration":
                entry[1] = float(longest)
    return keys


def _passive(rng, sc) -> list:
    """A case with no input: kind none, no load torque, a random initial state inside the play."""
    p = sc.plant
    gap = float(rng.uniform(-1, 1) * p.backlash)
    thl = float(rng.uniform(-1, 1))
    x0 = [p.gear_ratio * thl + gap, float(rng.normal(0, 5)), thl, float(rng.normal(0, 5 / p.gear_ratio))]
    keys = [["controller.kind", "none"], ["disturbance.kind", "none"], ["simulation.initial_state", x0]]
    if rng.random() < 0.3:
        keys.append(["controller.sample_rate", 0.0])
    for key in ("plant.restitution", "plant.motor_coulomb", "plant.load_coulomb", "plant.motor_damping",
                "plant.load_damping", "plant.stick_velocity"):
        if rng.random() < 0.3:
            lo, hi, *_ = numeric_ranges()[key]
            keys.append([key, _inside(rng, lo, min(hi, 1.0), False)])
    if rng.random() < 0.15:
        keys.append(["plant.contact", "paper" if p.contact != "elastic" else "elastic"])
    if rng.random() < 0.15:
        keys.append(["simulation.engine", "reference"])
    return keys


def _list_value(sc, key: str, value, rng):
    """``reference.times[]`` / ``values[]`` / ``simulation.initial_state[]``: the scenario's array with one
    item replaced by ``value`` (times: the values array is fitted to the new length)."""
    sec, field = key[:-2].split(".")
    items = [float(x) for x in getattr(getattr(sc, sec), field)] or [0.0]
    if field == "times" and len(items) == 1:
        items = [0.0, 1.0]
    i = int(rng.integers(len(items)))
    items[i] = value
    return key[:-2], items


@functools.lru_cache(maxsize=None)
def _builtin(name: str):
    from gearplay.scenario import load_scenario

    return load_scenario(name)


def draw_case(seed: int, index: int, *, cli_share: float = 0.04) -> dict:
    """Case ``index`` of campaign ``seed`` (see the module docstring)."""
    from gearplay.scenario import builtin_scenarios

    rng = np.random.default_rng([seed, index])
    names = builtin_scenarios()
    name = names[int(rng.integers(len(names)))]
    sc = _builtin(name)
    r = rng.random()
    path = "cli" if r < cli_share else ("loader" if r < 0.38 else ("toml" if r < 0.55 else "code"))
    r = rng.random()
    family = "passive" if r < 0.12 else ("valid" if r < 0.35 else "fuzz")
    keys = _base(rng, sc)
    kind = sc.controller.kind
    if family == "passive":
        keys += _passive(rng, sc)
        kind = "none"
        n_fuzz = int(rng.choice([0, 1], p=[0.7, 0.3]))
    elif family == "valid":  # several keys at once, every value inside its range or on an edge
        n_fuzz = int(rng.choice([2, 3, 4, 5]))
    else:
        n_fuzz = int(rng.choice([1, 2, 3, 4], p=[0.5, 0.3, 0.12, 0.08]))
    if family != "passive" and rng.random() < 0.2:  # another kind, so that every kind's design keys are drawn
        kind = ENUM_KEYS["controller.kind"][int(rng.integers(len(ENUM_KEYS["controller.kind"])))]
        keys.append(["controller.kind", kind])
    pool = keys_of(kind, sc.sensors is not None, path)
    design = [k for k in pool if k.startswith("controller.design.")]
    for j in range(n_fuzz):
        key = pool[int(rng.integers(len(pool)))]
        if j == 0 and design and rng.random() < 0.25:  # the kind's design keys, more often than 1 in ~90
            key = design[int(rng.integers(len(design)))]
        where = None
        if family != "fuzz":
            where = "inside" if family == "passive" or rng.random() < 0.8 else "edge"
        value = draw_value(rng, key, where)
        if key.endswith("[]"):
            key, value = _list_value(sc, key, value, rng)
        elif ".<field>" in key:
            sec = key.split(".")[1] if key.count(".") > 2 else "plant"
            fields = UNCERTAIN_FIELD.get(sec, UNCERTAIN_FIELD["plant"])
            key = key.replace("<field>", fields[int(rng.integers(len(fields)))])
        keys.append([key, value])
    keys = _bound_stiff_reference(_bound_work(keys, sc), name)
    return {"index": index, "seed": seed, "path": path, "scenario": name, "family": family, "keys": keys}


# ----------------------------------------------------------------------------
# building the scenario of a case
# ----------------------------------------------------------------------------
def _nested(data: dict, key: str, value) -> None:
    parts = key.split(".")
    node = data
    for p in parts[:-1]:
        if not isinstance(node.get(p), dict):
            node[p] = {}
        node = node[p]
    node[parts[-1]] = value


def build_loader(case: dict):
    """The case's Scenario through ``load_scenario(name, overrides)``."""
    from gearplay.scenario import load_scenario

    return load_scenario(case["scenario"], dict((k, v) for k, v in case["keys"]))


def build_toml(case: dict, folder: str):
    """The case's Scenario through a TOML file: the built-in's data with the keys put in, as text."""
    import tomllib

    import tomli_w

    from gearplay.scenario import builtin_path, load_scenario
    from gearplay.scenario.load import _switch_kind
    from gearplay.scenario.overrides import apply_overrides

    raw = tomllib.loads(builtin_path(case["scenario"]).read_text(encoding="utf-8"))
    overrides = dict((k, v) for k, v in case["keys"])
    raw = _switch_kind(raw, overrides)  # a file written for the new kind, as the loader reads an override of it
    data = apply_overrides(raw, overrides)
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError, OverflowError):  # not representable as TOML (an int beyond 64 bits): load the data
        return build_loader(case)
    p = os.path.join(folder, "case.toml")
    with open(p, "w", encoding="utf-8") as fh:
        fh.write(text)
    return load_scenario(p)


def _code_value(key: str, value):
    return tuple(value) if key.rpartition(".")[2] in ("times", "values", "initial_state") and isinstance(value, list) \
        else value


def put(sc, key: str, value):
    """``sc`` with ``key`` set to ``value`` by ``dataclasses.replace`` on its parts (no checks)."""
    from gearplay.model.config import ActuatorConfig, SensorsConfig, resolved_bounds

    rep = dataclasses.replace
    sec, _, rest = key.partition(".")
    value = _code_value(key, value)
    if sec in ("name", "description"):
        return rep(sc, **{sec: value})
    if sec == "plant":
        return rep(sc, plant=rep(sc.plant, **{rest: value}))
    if sec == "controller":
        c = sc.controller
        head, _, field = rest.partition(".")
        if head == "nominal":
            return rep(sc, controller=rep(c, nominal=rep(c.nominal or sc.plant, **{field: value})))
        if head == "bounds":
            return rep(sc, controller=rep(c, bounds=rep(c.bounds or resolved_bounds(sc), **{field: value})))
        if head == "design":
            opts = dict(c.options)
            opts[field] = value
            return rep(sc, controller=rep(c, options=tuple(sorted(opts.items()))))
        return rep(sc, controller=rep(c, **{rest: value}))
    if sec == "sensors":
        return rep(sc, sensors=rep(sc.sensors or SensorsConfig(), **{rest: value}))
    if sec == "actuator":
        return rep(sc, actuator=rep(sc.actuator or ActuatorConfig(), **{rest: value}))
    return rep(sc, **{sec: rep(getattr(sc, sec), **{rest: value})})


def build_code(case: dict):
    """The case's Scenario built in code: the built-in with the base duration, then :func:`put` per key."""
    from gearplay.scenario import load_scenario

    keys = case["keys"]
    sc = load_scenario(case["scenario"], {keys[0][0]: keys[0][1]})
    for key, value in keys[1:]:
        sc = put(sc, key, value)
    return sc


# ----------------------------------------------------------------------------
# running and classifying
# ----------------------------------------------------------------------------
#: the first word of a message that names a field (the ValueError contract of gearplay.simulate)
FIELD_HEADS = ("plant", "controller", "reference", "disturbance", "simulation", "sensors", "actuator", "uncertainty",
               "name", "description", "scenario", "torque_input", "<root>")
_FIELD_RE = re.compile(r'^(<root>|[A-Za-z_]+)((\.[A-Za-z0-9_<>"-]+)|(\[\d+\]))*( / [a-z_]+)?: \S')


def names_a_field(msg: str) -> bool:
    """True if ``msg`` starts with a documented dotted field (``plant.backlash: ...``)."""
    m = _FIELD_RE.match(msg)
    return bool(m) and m.group(1) in FIELD_HEADS


def classify_exception(exc: BaseException) -> tuple[str, str]:
    """(class, detail) of a case that raised ``exc``: ``rejected`` for a ScenarioError / SimulationError
    with a one-line message, or a ValueError whose one line names the field; else ``unhandled``."""
    from gearplay.results.result import SimulationError
    from gearplay.scenario import ScenarioError

    msg = str(exc)
    one = bool(msg) and "\n" not in msg
    name = type(exc).__name__
    if isinstance(exc, (ScenarioError, SimulationError)) and one:
        return "rejected", f"{name}: {msg}"
    if type(exc) is ValueError and one and names_a_field(msg):
        return "rejected", f"ValueError: {msg}"
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" [{os.path.basename(tb[-1].filename)}:{tb[-1].lineno} in {tb[-1].name}]" if tb else ""
    return "unhandled", f"{name}: {' '.join(msg.split())[:300]}{where}"


def classify_result(result, metrics) -> tuple[str, str]:
    """(class, detail) of a finished run: ``nonsense`` if it breaks an invariant
    (:func:`gearplay.results.invariants.violations`), else ``ok``."""
    from gearplay.results.invariants import violations

    bad = violations(result, metrics)
    return ("nonsense", "; ".join(bad)) if bad else ("ok", coverage(result))


def coverage(result) -> str:
    """What an ok run exercised: ``engine=... contact=... rows=... contact_rows=... passive=0/1``."""
    from gearplay.results.invariants import is_passive

    p = result.scenario.plant
    return (f"engine={result.engine} contact={p.contact} kind={result.scenario.controller.kind} "
            f"rows={result.t.size} contact_rows={int((result.plant_mode != 0).sum())} events={result.events_raw.shape[0]} "
            f"passive={int(is_passive(result))} chain={int(result.scenario.has_chain)} friction={int(p.has_friction)}")


def run_case(case: dict) -> tuple[str, str]:
    """Run a library case (loader, toml or code path): (class, detail); never raises."""
    import gearplay

    try:
        with tempfile.TemporaryDirectory() as d:
            if case["path"] == "code":
                sc = build_code(case)
            elif case["path"] == "toml":
                sc = build_toml(case, d)
            else:
                sc = build_loader(case)
        result = gearplay.simulate(sc)
        m = gearplay.metrics(result)
    except Exception as exc:  # noqa: BLE001 - the campaign classifies every exception
        return classify_exception(exc)
    try:
        return classify_result(result, m)
    except Exception as exc:  # noqa: BLE001 - a check that cannot run on a result is itself a finding
        return "unhandled", f"invariant check failed: {type(exc).__name__}: {exc}"


def set_text(key: str, value) -> str:
    """``key=value`` for ``--set``: the value as a TOML literal."""
    import json

    if isinstance(value, bool):
        v = "true" if value else "false"
    elif isinstance(value, float):
        v = "nan" if math.isnan(value) else ("inf" if value == math.inf else ("-inf" if value == -math.inf else repr(value)))
    elif isinstance(value, list):
        v = "[" + ", ".join(set_text("k", x).partition("=")[2] for x in value) + "]"
    elif isinstance(value, dict):
        v = "{ " + ", ".join(f"{k} = {set_text('k', x).partition('=')[2]}" for k, x in value.items()) + " }"
    elif isinstance(value, str):
        v = json.dumps(value)
    else:
        v = str(value)
    return f"{key}={v}"


def cli_args(case: dict, out: str) -> list[str]:
    """``gearplay run NAME --set ... --no-plot --out OUT`` of a cli case."""
    args = ["run", case["scenario"]]
    for k, v in case["keys"]:
        args += ["--set", set_text(k, v)]
    return args + ["--no-plot", "--out", out]


def classify_cli(rc: int, stderr: str, wrote: bool) -> tuple[str, str]:
    """(class, detail) of a finished ``gearplay run``: exit 0 with nothing on stderr and the outputs written,
    or exit 2 with exactly one ``gearplay: ...`` line and nothing written, is ``ok`` / ``rejected``."""
    lines = stderr.splitlines()
    if rc == 0 and not stderr and wrote:
        return "ok", ""
    if rc == 2 and len(lines) == 1 and lines[0].startswith("gearplay: ") and not wrote:
        return "rejected", lines[0]
    tail = " | ".join(lines[-3:])[:300]
    return "unhandled", f"exit {rc}, {len(lines)} stderr line(s), outputs {'written' if wrote else 'absent'}: {tail}"
