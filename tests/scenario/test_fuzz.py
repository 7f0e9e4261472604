"""Fuzzing the scenario layer (hypothesis): bad input gives one line, never a traceback.

(a) Any TOML text -- random text, and random TOML documents built from the
    schema's keys with random values and types -- either loads or raises
    :class:`ScenarioError` with a one-line message.
(b) Every numeric key of every section (and the numeric design keys of the
    scenario's controller kind), set to floats over 1e-300 .. 1e300, negatives,
    0, nan, inf and -inf through ``gearplay run NAME --set key=value``, gives
    exit 0 (a finished run) or exit 2 with one stderr line; a value outside the
    key's documented range is rejected naming the key.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import re
import tempfile

import pytest
import tomli_w
from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from gearplay.apps.cli import main
from gearplay.control.registry import design_keys

DESIGN_KEYS = design_keys()
from gearplay.control.registry import design_ranges
from gearplay.scenario import ScenarioError, load_scenario, scenario_from_dict, scenario_to_dict
from gearplay.scenario.schema import ScenarioModel, field_ranges

DESIGN_RANGES = design_ranges()

RANGES = field_ranges()
SPECIAL = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, -1e-300, 1e300, -1e300, 5e-324, 1.0, -1.0]
FLOATS = st.one_of(
    st.sampled_from(SPECIAL),
    st.floats(min_value=1e-300, max_value=1e300),
    st.floats(min_value=-1e300, max_value=-1e-300),
    st.floats(allow_nan=True, allow_infinity=True),
)
FUZZ = settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow], database=None)
SECTIONS = ("plant", "controller", "reference", "disturbance", "simulation", "uncertainty", "sensors", "actuator", "<root>",
            "name", "description")


# ----------------------------------------------------------------------------
# (a) any TOML text
# ----------------------------------------------------------------------------
def _loads_or_one_line(text: str) -> None:
    with tempfile.TemporaryDirectory() as d:
        p = os.path.join(d, "sc.toml")
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(text)
        try:
            load_scenario(p)
        except ScenarioError as exc:
            msg = str(exc)
            assert msg and "\n" not in msg, msg


@settings(max_examples=150, deadline=None, database=None)
@given(st.text(max_size=300))
def test_random_text_loads_or_one_line(text):
    _loads_or_one_line(text)


_BASE = scenario_to_dict(load_scenario("paper-test2"))

_SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(2**70), max_value=2**70), FLOATS,
    st.text(max_size=12), st.sampled_from(["sine", "steps", "pid", "hybrid-smc", "none", "paper-table4", "rigid"]),
)
_VALUES = st.one_of(_SCALARS, st.lists(_SCALARS, max_size=5), st.dictionaries(st.text(max_size=6), _SCALARS, max_size=3))


def _schema_keys(model=ScenarioModel, prefix=()):
    out = []
    for name, f in model.model_fields.items():
        sub = [a for a in (f.annotation, *getattr(f.annotation, "__args__", ())) if isinstance(a, type) and hasattr(a, "model_fields")]
        if sub:
            out.extend(_schema_keys(sub[0], prefix + (name,)))
        else:
            out.append(prefix + (name,))
    return out


KEYS = _schema_keys() + [("controller", "design", k) for k in sorted({k for v in DESIGN_KEYS.values() for k in v})]


@st.composite
def _documents(draw):
    """A paper-test2 document with a few schema keys set to random values of random types."""
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in _BASE.items()}
    data["controller"] = {k: v for k, v in _BASE["controller"].items()}
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(KEYS))
        value = draw(_VALUES)
        node = data
        for p in path[:-1]:
            if not isinstance(node.get(p), dict):
                node[p] = {}
            node = node[p]
        if value is None:
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    return data


def _without_none(v):
    if isinstance(v, dict):
        return {k: _without_none(x) for k, x in v.items() if x is not None}
    if isinstance(v, list):
        return [_without_none(x) for x in v if x is not None]
    return v


@settings(max_examples=150, deadline=None, database=None)
@given(_documents())
def test_random_toml_documents_load_or_one_line(data):
    data = _without_none(data)
    try:
        text = tomli_w.dumps(data)
    except (TypeError, ValueError):  # not representable as TOML (e.g. mixed arrays are fine, None is not)
        return
    _loads_or_one_line(text)
    try:
        scenario_from_dict(data)
    except ScenarioError as exc:
        assert "\n" not in str(exc)


# ----------------------------------------------------------------------------
# (b) every numeric key through the CLI
# ----------------------------------------------------------------------------
def _numeric_keys(name: str):
    sc = load_scenario(name)
    keys = list(RANGES)
    keys += [f"controller.design.{k}" for k, t in DESIGN_KEYS[sc.controller.kind].items() if t is float]
    return [(name, k) for k in keys]


#: physical-test1 with an elastic mesh (given as mesh_frequency / mesh_damping_ratio) and friction:
#: its plant keys, so that the mesh forms and the friction checks are fuzzed on an elastic plant too.
ELASTIC = os.path.join(os.path.dirname(__file__), "..", "data", "elastic_friction.toml")

CASES = _numeric_keys("physical-test1")  # the measurement chain's keys ([sensors], [actuator]) on this one only
CASES += [(n, k) for n, k in _numeric_keys("paper-test2") if not k.startswith(("sensors.", "actuator."))]
CASES += [(ELASTIC, k) for _, k in _numeric_keys(ELASTIC) if k.startswith("plant.")]


def _override(name: str, key: str, value: float) -> list[str]:
    """The --set arguments that put ``value`` at ``key`` of built-in ``name`` (0.05 s runs)."""
    sets = ["simulation.duration=0.05"]
    if key == "simulation.duration":  # keep long durations fast: few control and output samples
        sets = ["controller.sample_rate=1.0", "simulation.output_rate=0.001"]
    if key.endswith("[]"):
        base = key[:-2]
        sc = scenario_to_dict(load_scenario(name))
        section, field = base.split(".")
        items = list(sc[section][field]) or [0.0]
        i = 1 if field == "initial_state" else len(items) - 1
        items[i] = value
        rendered = "[" + ", ".join(repr(float(x)) for x in items) + "]"
        if field == "times":
            vals = list(sc[section]["values"]) or [0.0]
            sets.append(f"reference.values=[{', '.join(repr(float(x)) for x in vals[:len(items)])}]")
        return sets + [f"{base}={rendered}"]
    if ".<field>" in key:  # uncertainty.rel.<field>, uncertainty.plant.<field>.std, ...
        key = key.replace("<field>", "motor_inertia")
    return sets + [f"{key}={value!r}"]


def _in_range(key: str, value: float) -> bool:
    if key.startswith("controller.design."):
        lo, hi, lo_open = DESIGN_RANGES[key.rpartition(".")[2]]
        return math.isfinite(value) and (value > lo if lo_open else value >= lo) and value <= hi
    r = RANGES[key]
    ok = math.isfinite(value)
    ok = ok and ("ge" not in r or value >= r["ge"]) and ("gt" not in r or value > r["gt"])
    return ok and ("le" not in r or value <= r["le"]) and ("lt" not in r or value < r["lt"])


def _inside(key: str, frac: float) -> float:
    """The point ``frac`` of the way through the key's range (geometric where the range is positive)."""
    if key.startswith("controller.design."):
        lo, hi, _ = DESIGN_RANGES[key.rpartition(".")[2]]
    else:
        r = RANGES[key]
        lo, hi = r.get("ge", r.get("gt")), r.get("le", r.get("lt"))
    lo, hi = float(lo), float(hi)
    if lo > 0:
        v = math.exp(math.log(lo) + frac * (math.log(hi) - math.log(lo)))
    else:
        v = lo + frac * (hi - lo)
    return min(max(v, lo), hi)


def _run(args):
    out, err = io.StringIO(), io.StringIO()
    with tempfile.TemporaryDirectory() as d, contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", *args, "--no-plot", "--out", os.path.join(d, "out")])
    return rc, err.getvalue()


@pytest.mark.parametrize("name, key", CASES, ids=[f"{os.path.basename(n)}:{k}" for n, k in CASES])
@FUZZ
@given(value=FLOATS, frac=st.none() | st.floats(0.0, 1.0))
@example(value=math.nan, frac=None)
@example(value=1e300, frac=None)
@example(value=1e-300, frac=None)
@example(value=-1e300, frac=None)
def test_numeric_key_runs_or_one_line(name, key, value, frac):
    if frac is not None:  # a value inside the key's range, so that runs finish too
        value = _inside(key, frac)
    sets = _override(name, key, value)
    args = [name]
    for s in sets:
        args += ["--set", s]
    rc, err = _run(args)
    event(f"exit {rc}")
    assert rc in (0, 2), (rc, err)
    if rc == 2:
        lines = err.splitlines()
        assert len(lines) == 1 and lines[0].startswith("gearplay: "), err
        field = lines[0][len("gearplay: "):]
        assert re.match(r"[a-z<>_]+", field).group(0) in SECTIONS, err  # names a field (or "simulation stopped ...")
        if key in INT_KEYS or not _in_range(key, value):
            assert field.startswith(key.replace("[]", "").replace(".<field>", ".motor_inertia")), err
    else:
        assert err == ""


INT_KEYS = ("simulation.max_events", "simulation.seed", "uncertainty.draws", "sensors.delay", "sensors.motor_counts")
INT_CASES = [(n, k) for n in ("physical-test1", "paper-test2") for k in INT_KEYS
             if n == "physical-test1" or not k.startswith("sensors.")]


@pytest.mark.parametrize("name, key", INT_CASES, ids=[f"{n}:{k}" for n, k in INT_CASES])
@FUZZ
@given(value=st.one_of(st.integers(-(2**70), 2**70), st.sampled_from([0, -1, 1, 2**63, 2**63 - 1, 10**9, 10**9 + 1])))
def test_integer_key_runs_or_one_line(name, key, value):
    rc, err = _run([name, "--set", "simulation.duration=0.05", "--set", f"{key}={value}"])
    assert rc in (0, 2), (rc, err)
    if rc == 2:
        assert len(err.splitlines()) == 1 and err.startswith(f"gearplay: {key}: must be"), err
    else:
        assert err == "" and 0 <= value
