"""Scenario files: TOML -> validated :class:`~gearplay.model.config.Scenario`.

A scenario file has the sections ``[plant]``, ``[controller]`` (with the
optional sub-tables ``[controller.nominal]``, ``[controller.bounds]`` and
``[controller.design]``), ``[reference]``, ``[disturbance]``,
``[simulation]`` and ``[uncertainty]`` (with ``[uncertainty.rel]``), plus the
optional top-level strings ``name`` and ``description``. Field names, units and
defaults are those of the dataclasses in :mod:`gearplay.model.config` and
:mod:`gearplay.model.params`; only the six physical ``[plant]`` keys are required.

Special forms
-------------
* ``[controller.nominal]`` (the controller's model): any of the six physical
  keys it omits is taken from ``[plant]``; without the table the controller
  uses the plant itself (``ControllerConfig.nominal = None``).
* ``[controller.bounds]``: all seven :class:`~gearplay.model.params.CoefficientBounds`
  fields, or ``bounds = "paper-table4"`` under ``[controller]``; without it the
  bounds follow from ``coeff_rel`` and ``load_torque_max``.
* ``[controller.design]``: kind-specific keys, listed per controller kind in
  :data:`gearplay.control.design_keys.DESIGN_KEYS`; stored as
  ``ControllerConfig.options`` (sorted ``(key, value)`` pairs).
* ``[uncertainty.rel]``: plant field -> relative half-width in [0, 1).

Every problem is reported as one :class:`ScenarioError` line naming the dotted
field, e.g. ``plant.motor_inertia: must be > 0 (got -0.02)``.

Overrides use dotted keys (``{"plant.backlash": 0.05}``) and are applied to
the raw TOML data before validation, so they are checked like file content.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
import typing
from dataclasses import asdict, fields
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from gearplay.model.config import (
    CONTROLLER_KINDS,
    DISTURBANCE_KINDS,
    ENGINES,
    GAIN_RULES,
    READINGS,
    REFERENCE_KINDS,
    SMOOTHINGS,
    ControllerConfig,
    DisturbanceConfig,
    ReferenceConfig,
    Scenario,
    SimulationConfig,
    UncertaintyConfig,
)
from gearplay.model.params import CONTACT_MODELS, CoefficientBounds, PlantParams, paper_table4_bounds

__all__ = [
    "ScenarioError",
    "load_scenario",
    "scenario_from_dict",
    "builtin_scenarios",
    "builtin_path",
    "apply_overrides",
    "parse_override",
    "parse_overrides",
    "scenario_to_dict",
    "scenario_to_toml",
    "toml_dumps",
    "PHYSICAL_KEYS",
    "MAX_SAMPLES",
]

#: The six physical plant keys (also the keys of ``[controller.nominal]``).
PHYSICAL_KEYS = ("motor_inertia", "load_inertia", "motor_damping", "load_damping", "gear_ratio", "backlash")

#: Largest number of output samples (duration x output_rate) a scenario may ask for.
MAX_SAMPLES = 20_000_000

BOUNDS_TABLE4 = "paper-table4"


class ScenarioError(ValueError):
    """An invalid scenario; the message is one line naming the dotted field."""


# ----------------------------------------------------------------------------
# schema (pydantic v2): types, ranges, unknown keys
# ----------------------------------------------------------------------------
_CFG = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

_PLANT_DEFAULTS = {f.name: f.default for f in fields(PlantParams)}
_C = ControllerConfig()
_R = ReferenceConfig()
_D = DisturbanceConfig()
_S = SimulationConfig()
_U = UncertaintyConfig()


class _Model(BaseModel):
    model_config = _CFG


class _PlantModel(_Model):
    contact: Literal[CONTACT_MODELS] = _PLANT_DEFAULTS["contact"]
    backlash: float = Field(ge=0)
    gear_ratio: float = Field(gt=0)
    motor_inertia: float = Field(gt=0)
    load_inertia: float = Field(gt=0)
    motor_damping: float = Field(ge=0)
    load_damping: float = Field(ge=0)
    restitution: float = Field(_PLANT_DEFAULTS["restitution"], ge=0, le=1)
    stick_velocity: float = Field(_PLANT_DEFAULTS["stick_velocity"], ge=0)


class _NominalModel(_Model):
    backlash: Optional[float] = Field(None, ge=0)
    gear_ratio: Optional[float] = Field(None, gt=0)
    motor_inertia: Optional[float] = Field(None, gt=0)
    load_inertia: Optional[float] = Field(None, gt=0)
    motor_damping: Optional[float] = Field(None, ge=0)
    load_damping: Optional[float] = Field(None, ge=0)


class _BoundsModel(_Model):
    da_c: float = Field(ge=0)
    db_c: float = Field(ge=0)
    d_c: float = Field(ge=0)
    da_1: float = Field(ge=0)
    da_2: float = Field(ge=0)
    db_b: float = Field(ge=0)
    d_b: float = Field(ge=0)


class _ControllerModel(_Model):
    kind: Literal[CONTROLLER_KINDS] = _C.kind
    sample_rate: float = Field(_C.sample_rate, ge=0)
    torque_limit: Optional[float] = Field(_C.torque_limit, gt=0)
    smoothing: Literal[SMOOTHINGS] = _C.smoothing
    gamma: float = Field(_C.gamma, gt=0)
    boundary_layer: float = Field(_C.boundary_layer, gt=0)
    lambda_cm: float = Field(_C.lambda_cm, gt=0)
    lambda_bm: float = Field(_C.lambda_bm, gt=0)
    reading: Literal[READINGS] = _C.reading
    gains: Literal[GAIN_RULES] = _C.gains
    coeff_rel: float = Field(_C.coeff_rel, ge=0, lt=1)
    load_torque_max: float = Field(_C.load_torque_max, ge=0)
    nominal: Optional[_NominalModel] = None
    bounds: Optional[_BoundsModel] = None
    design: dict[str, Any] = Field(default_factory=dict)


class _ReferenceModel(_Model):
    kind: Literal[REFERENCE_KINDS] = _R.kind
    amplitude: float = _R.amplitude
    period: float = _R.period
    phase: float = _R.phase
    offset: float = _R.offset
    times: list[float] = Field(default_factory=lambda: list(_R.times))
    values: list[float] = Field(default_factory=lambda: list(_R.values))
    transition: float = Field(_R.transition, ge=0)


class _DisturbanceModel(_Model):
    kind: Literal[DISTURBANCE_KINDS] = _D.kind
    amplitude: float = _D.amplitude
    period: float = _D.period
    phase: float = _D.phase
    offset: float = _D.offset


class _SimulationModel(_Model):
    duration: float = Field(_S.duration, gt=0)
    output_rate: float = Field(_S.output_rate, gt=0)
    initial_state: list[float] = Field(default_factory=lambda: list(_S.initial_state))
    engine: Literal[ENGINES] = _S.engine
    rtol: float = Field(_S.rtol, gt=0)
    atol: float = Field(_S.atol, gt=0)
    max_events: int = Field(_S.max_events, gt=0)
    seed: int = Field(_S.seed, ge=0)


class _UncertaintyModel(_Model):
    rel: dict[str, Annotated[float, Field(ge=0, lt=1)]] = Field(default_factory=lambda: dict(_U.rel))
    draws: int = Field(_U.draws, gt=0)


class _ScenarioModel(_Model):
    name: Optional[str] = None
    description: str = ""
    plant: _PlantModel
    controller: _ControllerModel = Field(default_factory=_ControllerModel)
    reference: _ReferenceModel = Field(default_factory=_ReferenceModel)
    disturbance: _DisturbanceModel = Field(default_factory=_DisturbanceModel)
    simulation: _SimulationModel = Field(default_factory=_SimulationModel)
    uncertainty: _UncertaintyModel = Field(default_factory=_UncertaintyModel)


# Plant fields that [uncertainty.rel] may perturb (the numeric ones).
UNCERTAIN_FIELDS = tuple(f.name for f in fields(PlantParams) if f.name != "contact")


# ----------------------------------------------------------------------------
# error messages
# ----------------------------------------------------------------------------
def _show(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def _loc(parts) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out or "<root>"


def _model_at(parts):
    model = _ScenarioModel
    for p in parts:
        f = model.model_fields.get(p) if isinstance(p, str) else None
        if f is None:
            return None
        ann = f.annotation
        cands = [ann] + list(typing.get_args(ann))
        nxt = [c for c in cands if isinstance(c, type) and issubclass(c, BaseModel)]
        if not nxt:
            return None
        model = nxt[0]
    return model


_TYPE_WORDS = {
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "string_type": "must be a string",
    "bool_type": "must be true or false",
    "list_type": "must be an array",
    "dict_type": "must be a table",
    "model_type": "must be a table",
    "model_attributes_type": "must be a table",
}


def _num_text(x) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


# pydantic's bound errors: (operator, context key of the bound)
_BOUND_WORDS = {
    "greater_than": (">", "gt"),
    "greater_than_equal": (">=", "ge"),
    "less_than": ("<", "lt"),
    "less_than_equal": ("<=", "le"),
}


def _format_error(err: dict) -> str:
    loc = tuple(err.get("loc", ()))
    where = _loc(loc)
    typ = err.get("type", "")
    ctx = err.get("ctx") or {}
    got = f" (got {_show(err.get('input'))})" if "input" in err else ""
    if typ == "extra_forbidden":
        model = _model_at(loc[:-1])
        allowed = f" (allowed: {', '.join(model.model_fields)})" if model is not None else ""
        return f"{where}: unknown key{allowed}"
    if typ == "missing":
        return f"{where}: required but missing"
    if typ in _TYPE_WORDS:
        return f"{where}: {_TYPE_WORDS[typ]}{got}"
    if typ == "finite_number":
        return f"{where}: must be finite{got}"
    if typ in _BOUND_WORDS:
        op, key = _BOUND_WORDS[typ]
        return f"{where}: must be {op} {_num_text(ctx.get(key))}{got}"
    if typ == "literal_error":
        return f"{where}: must be one of {ctx.get('expected')}{got}"
    return f"{where}: {err.get('msg', 'invalid value')}{got}"


def _one_line(s: str) -> str:
    return " ".join(str(s).split())


# ----------------------------------------------------------------------------
# raw data helpers
# ----------------------------------------------------------------------------
def _plain(v):
    """Plain TOML-like Python data: tuples -> lists, numpy scalars/arrays -> Python."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return _plain(v.tolist())
    return v


_KEY_RE = re.compile(r"^[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*$")


def _split_key(key) -> list[str]:
    if not isinstance(key, str) or not _KEY_RE.match(key.strip()):
        raise ScenarioError(f"override {key!r}: not a dotted key like 'plant.backlash'")
    return key.strip().split(".")


def _expand_bounds_string(ctrl: dict) -> None:
    b = ctrl.get("bounds")
    if isinstance(b, str):
        if b != BOUNDS_TABLE4:
            raise ScenarioError(
                f"controller.bounds: must be a table of the seven bounds or the string {BOUNDS_TABLE4!r} (got {_show(b)})"
            )
        ctrl["bounds"] = asdict(paper_table4_bounds())


def apply_overrides(raw: dict, overrides: dict | None) -> dict:
    """A copy of ``raw`` with dotted-key ``overrides`` applied (None deletes a key).

    Intermediate tables are created as needed; a value set on a dotted key
    replaces what was there (a table value replaces the whole table).
    """
    data = _plain(raw)
    if not overrides:
        return data
    for key, value in overrides.items():
        parts = _split_key(key)
        node = data
        for i, p in enumerate(parts[:-1]):
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            elif parts[: i + 1] == ["controller", "bounds"] and isinstance(nxt, str):
                _expand_bounds_string(node)
                nxt = node[p]
            if not isinstance(nxt, dict):
                raise ScenarioError(f"{'.'.join(parts[: i + 1])}: is not a table (cannot set {'.'.join(parts)})")
            node = nxt
        if value is None:
            node.pop(parts[-1], None)
        else:
            node[parts[-1]] = _plain(value)
    return data


def parse_override(text: str) -> tuple[str, Any]:
    """``"key=value"`` -> ``(key, value)``.

    The value is parsed as a TOML value (``0.05``, ``true``, ``[0, 15]``,
    ``"pid"``), falling back to the plain string (so ``controller.kind=pid``
    works without quotes).
    """
    if not isinstance(text, str) or "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected key=value, e.g. plant.backlash=0.05")
    key, _, value = text.partition("=")
    key = key.strip()
    if not _KEY_RE.match(key):
        raise ScenarioError(f"--set {text!r}: {key!r} is not a dotted key like plant.backlash")
    value = value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key, parsed


def parse_overrides(items) -> dict:
    """``["k=v", ...]`` (e.g. repeated ``--set``) -> ``{k: v}``; later items win."""
    out: dict = {}
    for text in items or ():
        k, v = parse_override(text)
        out[k] = v
    return out


# ----------------------------------------------------------------------------
# validation beyond the schema
# ----------------------------------------------------------------------------
def _typed_design_value(loc: str, value, typ):
    def is_num(x):
        return isinstance(x, (int, float)) and not isinstance(x, bool)

    if typ is float:
        if not is_num(value):
            raise ScenarioError(f"{loc}: must be a number (got {_show(value)})")
        if not math.isfinite(value):
            raise ScenarioError(f"{loc}: must be finite (got {_show(value)})")
        return float(value)
    if typ is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ScenarioError(f"{loc}: must be an integer (got {_show(value)})")
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise ScenarioError(f"{loc}: must be true or false (got {_show(value)})")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ScenarioError(f"{loc}: must be a string (got {_show(value)})")
        return value
    if typ in (tuple, list):
        if not isinstance(value, (list, tuple)):
            raise ScenarioError(f"{loc}: must be an array (got {_show(value)})")
        for i, x in enumerate(value):
            if not is_num(x):
                raise ScenarioError(f"{loc}[{i}]: must be a number (got {_show(x)})")
            if not math.isfinite(x):
                raise ScenarioError(f"{loc}[{i}]: must be finite (got {_show(x)})")
        return tuple(float(x) for x in value)
    if not isinstance(value, typ):
        raise ScenarioError(f"{loc}: must be of type {getattr(typ, '__name__', typ)} (got {_show(value)})")
    return value


def _design_options(kind: str, design: dict) -> tuple:
    if not design:
        return ()
    from gearplay.control.design_keys import DESIGN_KEYS

    allowed = DESIGN_KEYS.get(kind, {})
    out = []
    for key, value in design.items():
        loc = f"controller.design.{key}"
        if key not in allowed:
            names = ", ".join(sorted(allowed)) or "none"
            raise ScenarioError(f"{loc}: unknown design key for controller kind {kind!r} (allowed: {names})")
        out.append((key, _typed_design_value(loc, value, allowed[key])))
    return tuple(sorted(out))


def _check_levels(ref: _ReferenceModel) -> None:
    t, v = ref.times, ref.values
    kind = ref.kind
    if not t:
        raise ScenarioError(f"reference.times: a {kind!r} reference needs at least one time (got [])")
    if t[0] != 0:
        raise ScenarioError(f"reference.times: must start at 0 (got {_num_text(t[0])})")
    for i in range(1, len(t)):
        if not t[i] > t[i - 1]:
            raise ScenarioError(
                f"reference.times: must be strictly increasing (times[{i}] = {_num_text(t[i])} "
                f"after times[{i - 1}] = {_num_text(t[i - 1])})"
            )
    if len(v) != len(t):
        raise ScenarioError(f"reference.values: must have one value per time ({len(v)} values for {len(t)} times)")
    if kind == "point-to-point":
        if not ref.transition > 0:
            raise ScenarioError(f"reference.transition: must be > 0 for a point-to-point reference (got {_num_text(ref.transition)})")
        gaps = [t[i] - t[i - 1] for i in range(1, len(t))]
        if gaps and ref.transition > min(gaps):
            raise ScenarioError(
                f"reference.transition: must not exceed the shortest interval between times "
                f"({_num_text(min(gaps))} s; got {_num_text(ref.transition)})"
            )


def _build(m: _ScenarioModel, default_name: str) -> Scenario:
    p = m.plant
    plant = PlantParams(**p.model_dump())

    c = m.controller
    nominal = None
    if c.nominal is not None:
        given = {k: v for k, v in c.nominal.model_dump().items() if v is not None}
        nominal = plant.replace(**given)
    bounds = CoefficientBounds(**c.bounds.model_dump()) if c.bounds is not None else None
    options = _design_options(c.kind, c.design)
    controller = ControllerConfig(
        **c.model_dump(exclude={"nominal", "bounds", "design"}), nominal=nominal, bounds=bounds, options=options
    )

    r = m.reference
    if r.kind == "sine":
        if not r.period > 0:
            raise ScenarioError(f"reference.period: must be > 0 for a sine reference (got {_num_text(r.period)})")
    else:
        _check_levels(r)
    reference = ReferenceConfig(**r.model_dump(exclude={"times", "values"}), times=tuple(r.times), values=tuple(r.values))

    d = m.disturbance
    if d.kind == "sine" and not d.period > 0:
        raise ScenarioError(f"disturbance.period: must be > 0 for a sine disturbance (got {_num_text(d.period)})")
    disturbance = DisturbanceConfig(**d.model_dump())

    s = m.simulation
    if len(s.initial_state) != 4:
        raise ScenarioError(
            f"simulation.initial_state: must have 4 entries (theta_m, omega_m, theta_l, omega_l), got {len(s.initial_state)}"
        )
    n_samples = s.duration * s.output_rate
    if n_samples > MAX_SAMPLES:
        raise ScenarioError(
            f"simulation.output_rate: duration x output_rate = {n_samples:.3g} samples exceeds the limit of {MAX_SAMPLES:.3g}"
        )
    gap = s.initial_state[0] - plant.gear_ratio * s.initial_state[2]
    if abs(gap) > plant.backlash * (1 + 1e-12) + 1e-15:
        raise ScenarioError(
            f"simulation.initial_state: gap theta_m - N theta_l = {gap:g} rad lies outside "
            f"+/-backlash = +/-{plant.backlash:g} rad"
        )
    simulation = SimulationConfig(**s.model_dump(exclude={"initial_state"}), initial_state=tuple(s.initial_state))

    u = m.uncertainty
    for key in u.rel:
        if key not in UNCERTAIN_FIELDS:
            raise ScenarioError(f"uncertainty.rel.{key}: not a numeric plant field (allowed: {', '.join(UNCERTAIN_FIELDS)})")
    uncertainty = UncertaintyConfig(rel=tuple(sorted(u.rel.items())), draws=u.draws)

    return Scenario(
        name=m.name if m.name is not None else default_name,
        plant=plant,
        controller=controller,
        reference=reference,
        disturbance=disturbance,
        simulation=simulation,
        uncertainty=uncertainty,
        description=m.description,
    )


def scenario_from_dict(data: dict, overrides: dict | None = None, *, name: str = "scenario") -> Scenario:
    """Validate raw scenario data (as parsed from TOML) into a :class:`Scenario`.

    ``name`` is used when the data has no top-level ``name``.
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"<root>: must be a table (got {_show(data)})")
    raw = apply_overrides(data, overrides)
    ctrl = raw.get("controller")
    if isinstance(ctrl, dict):
        _expand_bounds_string(ctrl)
    try:
        model = _ScenarioModel.model_validate(raw)
    except ValidationError as exc:
        # name the most telling problem first: a wrong key or value before a missing one
        errs = sorted(exc.errors(include_url=False), key=lambda e: e.get("type") == "missing")
        more = f" (and {len(errs) - 1} more problem{'s' if len(errs) > 2 else ''})" if len(errs) > 1 else ""
        raise ScenarioError(_one_line(_format_error(errs[0]) + more)) from None
    try:
        return _build(model, name)
    except ScenarioError:
        raise
    except ValueError as exc:  # dataclass validation (should be caught by the schema)
        raise ScenarioError(_one_line(str(exc))) from None


# ----------------------------------------------------------------------------
# files and built-ins
# ----------------------------------------------------------------------------
def _builtin_dir():
    return resources.files("gearplay").joinpath("scenarios")


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``gearplay/scenarios/`` (sorted)."""
    return sorted(p.name[:-5] for p in _builtin_dir().iterdir() if p.name.endswith(".toml"))


def builtin_path(name: str):
    """The resource path of a built-in scenario (a Traversable)."""
    if name not in builtin_scenarios():
        raise ScenarioError(f"{name}: no such built-in scenario (built-ins: {', '.join(builtin_scenarios())})")
    return _builtin_dir().joinpath(name + ".toml")


def _parse_toml(text: str, where: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(_one_line(f"{where}: invalid TOML: {exc}")) from None


def load_scenario(name_or_path, overrides: dict | None = None) -> Scenario:
    """Load a built-in scenario (by name) or a TOML file (by path).

    Parameters
    ----------
    name_or_path : str or os.PathLike
        A name from :func:`builtin_scenarios` (e.g. ``"paper-test1"``) or the
        path of a TOML file.
    overrides : dict, optional
        Dotted keys -> values, applied before validation, e.g.
        ``{"plant.backlash": 0.05, "simulation.duration": 20}``.

    Raises
    ------
    ScenarioError
        One line naming the offending dotted field (or the file).
    """
    if isinstance(name_or_path, str) and name_or_path in builtin_scenarios():
        text = builtin_path(name_or_path).read_text(encoding="utf-8")
        return scenario_from_dict(_parse_toml(text, name_or_path), overrides, name=name_or_path)
    path = Path(os.fspath(name_or_path))
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(
            f"{path}: no such file or built-in scenario (built-ins: {', '.join(builtin_scenarios())})"
        ) from None
    except IsADirectoryError:
        raise ScenarioError(f"{path}: is a directory, not a scenario file") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return scenario_from_dict(_parse_toml(text, str(path)), overrides, name=path.stem)


# ----------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_str(s: str) -> str:
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ch == "\r":
            out.append("\\r")
        elif o < 0x20 or o == 0x7F:
            out.append(f"\\u{o:04X}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_key(k: str) -> str:
    return k if _BARE.match(k) else _toml_str(k)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"cannot write a non-finite float ({v}) to a scenario file")
        return repr(v)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def toml_dumps(data: dict, notes: dict | None = None) -> str:
    """A small TOML writer: scalars and arrays inline, nested dicts as tables.

    ``notes`` maps a dotted table name ("" for the root) to comment lines
    written at the end of that table.
    """
    notes = notes or {}
    lines: list[str] = []

    def emit(table: dict, path: list[str]) -> None:
        name = ".".join(path)
        if path:
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_toml_key(p) for p in path) + "]")
        subs = []
        for k, v in table.items():
            if isinstance(v, dict):
                subs.append((k, v))
            else:
                lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for note in notes.get(name, ()):
            lines.append(f"# {note}")
        for k, v in subs:
            emit(v, path + [k])

    emit(data, [])
    return "\n".join(lines) + "\n"


def _f(x) -> float:
    return float(x)


def scenario_to_dict(sc: Scenario) -> dict:
    """The fully resolved raw data of a scenario (loads back to an equal Scenario).

    ``None`` fields (``torque_limit``, ``nominal``, ``bounds``) are left out,
    which is what "absent" means in a file.
    """
    p = sc.plant
    plant = {"contact": p.contact}
    plant.update({k: _f(getattr(p, k)) for k in ("backlash", "gear_ratio", "motor_inertia", "load_inertia",
                                                  "motor_damping", "load_damping", "restitution", "stick_velocity")})
    c = sc.controller
    ctrl: dict = {"kind": c.kind, "sample_rate": _f(c.sample_rate)}
    if c.torque_limit is not None:
        ctrl["torque_limit"] = _f(c.torque_limit)
    ctrl.update(
        smoothing=c.smoothing,
        gamma=_f(c.gamma),
        boundary_layer=_f(c.boundary_layer),
        lambda_cm=_f(c.lambda_cm),
        lambda_bm=_f(c.lambda_bm),
        reading=c.reading,
        gains=c.gains,
        coeff_rel=_f(c.coeff_rel),
        load_torque_max=_f(c.load_torque_max),
    )
    if c.nominal is not None:
        ctrl["nominal"] = {k: _f(getattr(c.nominal, k)) for k in PHYSICAL_KEYS}
    if c.bounds is not None:
        ctrl["bounds"] = {f.name: _f(getattr(c.bounds, f.name)) for f in fields(CoefficientBounds)}
    if c.options:
        ctrl["design"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in c.options}
    r = sc.reference
    ref = {
        "kind": r.kind,
        "amplitude": _f(r.amplitude),
        "period": _f(r.period),
        "phase": _f(r.phase),
        "offset": _f(r.offset),
        "times": [_f(x) for x in r.times],
        "values": [_f(x) for x in r.values],
        "transition": _f(r.transition),
    }
    d = sc.disturbance
    dist = {"kind": d.kind, "amplitude": _f(d.amplitude), "period": _f(d.period), "phase": _f(d.phase), "offset": _f(d.offset)}
    s = sc.simulation
    sim = {
        "duration": _f(s.duration),
        "output_rate": _f(s.output_rate),
        "initial_state": [_f(x) for x in s.initial_state],
        "engine": s.engine,
        "rtol": _f(s.rtol),
        "atol": _f(s.atol),
        "max_events": int(s.max_events),
        "seed": int(s.seed),
    }
    u = sc.uncertainty
    unc = {"draws": int(u.draws), "rel": {k: _f(v) for k, v in u.rel}}
    return {
        "name": sc.name,
        "description": sc.description,
        "plant": plant,
        "controller": ctrl,
        "reference": ref,
        "disturbance": dist,
        "simulation": sim,
        "uncertainty": unc,
    }


def scenario_to_toml(sc: Scenario) -> str:
    """The fully resolved scenario as TOML text; loading it gives an equal Scenario.

    Every field is written; fields that are ``None`` (no torque limit, no
    separate nominal model, bounds derived from ``coeff_rel``) are absent and
    explained in comments.
    """
    data = scenario_to_dict(sc)
    c = sc.controller
    notes: dict[str, list[str]] = {"controller": []}
    if c.torque_limit is None:
        notes["controller"].append("torque_limit not set: the actuator is unlimited")
    if c.nominal is None:
        notes["controller"].append("no [controller.nominal]: the controller's model is the plant itself")
    if c.bounds is None:
        notes["controller"].append("no [controller.bounds]: bounds derived from coeff_rel and load_torque_max")
    elif c.bounds == paper_table4_bounds():
        notes["controller.bounds"] = [f'the paper\'s Table 4 values (bounds = "{BOUNDS_TABLE4}")']
    head = "# gearplay scenario (fully resolved; units SI: rad, rad/s, N m, kg m^2, s, Hz)\n"
    return head + toml_dumps(data, notes)
