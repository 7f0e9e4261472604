"""The scenario schema: one pydantic model per TOML section, with types, defaults and ranges.

The defaults are those of the dataclasses in :mod:`gearplay.model.config` and
:mod:`gearplay.model.params`; unknown keys are rejected (``extra="forbid"``),
numbers must be finite and bools are not numbers (``strict``). The allowed
range of every key is listed in docs/scenario.md.
"""

from __future__ import annotations

from dataclasses import fields
import typing
from typing import Annotated, Any, Literal, Optional

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, create_model

from gearplay.model.config import (
    DISTRIBUTIONS,
    DISTURBANCE_KINDS,
    ENGINES,
    GAIN_RULES,
    READINGS,
    REFERENCE_KINDS,
    SMOOTHINGS,
    ControllerConfig,
    DisturbanceConfig,
    ReferenceConfig,
    SimulationConfig,
    UncertaintyConfig,
)
from gearplay.model.params import PlantParams

__all__ = [
    "ScenarioModel", "PlantModel", "NominalModel", "BoundsModel", "ControllerModel", "ReferenceModel",
    "DisturbanceModel", "SimulationModel", "UncertaintyModel", "PHYSICAL_KEYS", "MESH_KEYS", "MESH_FORMS", "MAX_SAMPLES", "MAX_CONTROL_SAMPLES", "BOUNDS_TABLE4", "UNCERTAIN_FIELDS",
    "DistributionModel", "NAMED_BOXES", "UNCERTAIN_SECTIONS", "uncertain_fields", "field_ranges"]

#: The six physical plant keys (also the keys of ``[controller.nominal]``).
PHYSICAL_KEYS = ("motor_inertia", "load_inertia", "motor_damping", "load_damping", "gear_ratio", "backlash")

#: Largest number of output samples (duration x output_rate) a scenario may ask for.
MAX_SAMPLES = 20_000_000

#: Largest number of control samples (duration x controller.sample_rate) a scenario may ask for:
#: the compiled sampled engine takes some 2.5e-7 s a sample, so this bounds a run to tens of seconds.
MAX_CONTROL_SAMPLES = 100_000_000

#: The string form of ``[controller.bounds]``: the paper's Table 4.
BOUNDS_TABLE4 = "paper-table4"

#: Plant fields that [uncertainty.rel] may perturb (the numeric ones).
UNCERTAIN_FIELDS = tuple(f.name for f in fields(PlantParams) if f.name != "contact")

#: Named uncertainty boxes (``[uncertainty] box = "<name>"``): plant field -> relative half-width.
#: ``paper-table4``: +/-20 % on J_m, J_l, B_m, B_l, the largest equal box of true plants whose
#: model coefficients stay inside the paper's Table 4 bounds (the robustness corners of `gearplay paper`).
NAMED_BOXES = {
    BOUNDS_TABLE4: {"motor_inertia": 0.2, "load_inertia": 0.2, "motor_damping": 0.2, "load_damping": 0.2},
}

#: Scenario sections that do not describe the true system (the controller keeps its nominal model,
#: the reference and the run settings are the experiment); every other section's numeric fields
#: may be given a distribution in ``[uncertainty.<section>]``.
NOT_UNCERTAIN_SECTIONS = ("controller", "reference", "simulation", "uncertainty", "sensors", "actuator")

_CFG = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

_PLANT_DEFAULTS = {f.name: f.default for f in fields(PlantParams)}
_C = ControllerConfig()
_R = ReferenceConfig()
_D = DisturbanceConfig()
_S = SimulationConfig()
_U = UncertaintyConfig()


class _Model(BaseModel):
    model_config = _CFG


# -- physical ranges (SI; docs/scenario.md lists every key with its unit, default and range) --------------
INERTIA = {"ge": 1e-9, "le": 1e9}  # [kg m^2]: a micro motor's rotor .. a ship's propeller shaft, and an ideal speed source
DAMPING = {"ge": 0.0, "le": 1e6}  # [N m s/rad]
BACKLASH = {"ge": 0.0, "le": 10.0}  # [rad] half-play, motor side
GEAR_RATIO = {"ge": 1e-3, "le": 1e4}  # [-]
SPEED_LIMIT = {"ge": 0.0, "le": 1e3}  # [rad/s]
TORQUE = {"ge": 1e-9, "le": 1e6}  # [N m] an actuator limit
TORQUE_BOUND = {"ge": 0.0, "le": 1e6}  # [N m] a bound on |T_L|
SIGNED_TORQUE = {"ge": -1e6, "le": 1e6}  # [N m]
COEFF_BOUND = {"ge": 0.0, "le": 1e15}  # [1/s], [1/(kg m^2)], [rad/s^2]: coefficient bounds
SAMPLE_RATE = {"ge": 0.0, "le": 1e7}  # [Hz]; 0 = continuous time, else >= MIN_SAMPLE_RATE (checked in load)
SLOPE = {"ge": 1e-6, "le": 1e6}  # [1/s] sliding-surface slopes
GAMMA = {"ge": 1e-6, "le": 1e9}  # [s/rad] atan / tanh slope
LAYER = {"ge": 1e-12, "le": 1e6}  # [rad/s] boundary layer
ANGLE = {"ge": -1e6, "le": 1e6}  # [rad] positions, amplitudes, offsets, phases
SPEED = {"ge": -1e6, "le": 1e6}  # [rad/s]
PERIOD = {"ge": 1e-6, "le": 1e9}  # [s]
TIME = {"ge": 0.0, "le": 1e9}  # [s] times of a level reference, transition
DURATION = {"ge": 1e-6, "le": 1e7}  # [s]
OUTPUT_RATE = {"ge": 1e-3, "le": 1e7}  # [Hz]
RTOL = {"ge": 1e-14, "le": 1.0}  # [-]
ATOL = {"ge": 1e-15, "le": 1.0}  # [rad, rad/s]
REL = {"ge": 0.0, "lt": 1.0}  # [-] relative half-widths and bounds
MESH_STIFFNESS = {"ge": 0.0, "le": 1e12}  # [N m/rad] load side: a hair spring .. a ship's gearbox
MESH_DAMPING = {"ge": 0.0, "le": 1e9}  # [N m s/rad] load side
MESH_FREQUENCY = {"gt": 0.0, "le": 1e6}  # [Hz] contact frequency (alternative to mesh_stiffness)
MESH_DAMPING_RATIO = {"ge": 0.0, "le": 1e3}  # [-] (alternative to mesh_damping)
FRICTION = {"ge": 0.0, "le": 1e6}  # [N m] Coulomb and static friction levels
STRIBECK_VELOCITY = {"ge": 0.0, "le": 1e3}  # [rad/s]
NOISE = {"ge": 0.0, "le": 1.0}  # [rad] standard deviation of an encoder's angle noise
DELAY = {"ge": 0, "le": 1000}  # [samples]
LAG = {"gt": 0.0, "le": 10.0}  # [s] current-loop time constant
RATE_LIMIT = {"gt": 0.0, "le": 1e12}  # [N m/s]
#: Smallest non-zero encoder resolution [counts per revolution].
MIN_COUNTS = 4

#: Smallest non-zero controller.sample_rate [Hz].
MIN_SAMPLE_RATE = 1.0


def _registered_kind(v: str) -> str:
    """A registered controller kind (gearplay.control.registry: the built-ins, registered and installed ones)."""
    from gearplay.control.registry import CONTROLLERS, load_plugins

    errors = load_plugins()
    if v not in CONTROLLERS:
        names = [repr(n) for n in CONTROLLERS]
        why = f"; plugin {v!r} failed to load: {errors[v]}" if v in errors else ""
        raise ValueError(f"must be one of {', '.join(names[:-1])} or {names[-1]} (got {v!r}){why}")
    return v


def _registered_contact(v: str) -> str:
    """A registered contact model (gearplay.model.contact.CONTACTS: the built-ins and any a user registered)."""
    from gearplay.model.contact import CONTACTS

    if v not in CONTACTS:
        names = [repr(n) for n in CONTACTS]
        raise ValueError(f"must be one of {', '.join(names[:-1])} or {names[-1]} (got {v!r})")
    return v


def _opt(**rng):
    return Field(None, **rng)


class PlantModel(_Model):
    contact: Annotated[str, AfterValidator(_registered_contact)] = _PLANT_DEFAULTS["contact"]
    backlash: float = Field(**BACKLASH)
    gear_ratio: float = Field(**GEAR_RATIO)
    motor_inertia: float = Field(**INERTIA)
    load_inertia: float = Field(**INERTIA)
    motor_damping: float = Field(**DAMPING)
    load_damping: float = Field(**DAMPING)
    restitution: float = Field(_PLANT_DEFAULTS["restitution"], ge=0, le=1)
    stick_velocity: float = Field(_PLANT_DEFAULTS["stick_velocity"], **SPEED_LIMIT)
    # elastic mesh (contact = "elastic" only; gearplay.scenario.plant_keys): either form of each quantity
    mesh_stiffness: float = Field(_PLANT_DEFAULTS["mesh_stiffness"], **MESH_STIFFNESS)
    mesh_damping: float = Field(_PLANT_DEFAULTS["mesh_damping"], **MESH_DAMPING)
    mesh_frequency: Optional[float] = _opt(**MESH_FREQUENCY)
    mesh_damping_ratio: Optional[float] = _opt(**MESH_DAMPING_RATIO)
    # friction (any contact model)
    motor_coulomb: float = Field(_PLANT_DEFAULTS["motor_coulomb"], **FRICTION)
    load_coulomb: float = Field(_PLANT_DEFAULTS["load_coulomb"], **FRICTION)
    motor_static: Optional[float] = Field(_PLANT_DEFAULTS["motor_static"], **FRICTION)
    load_static: Optional[float] = Field(_PLANT_DEFAULTS["load_static"], **FRICTION)
    stribeck_velocity: float = Field(_PLANT_DEFAULTS["stribeck_velocity"], **STRIBECK_VELOCITY)


#: The [plant] keys of the elastic mesh: the stored ones and their alternative forms.
MESH_KEYS = ("mesh_stiffness", "mesh_damping", "mesh_frequency", "mesh_damping_ratio")

#: Alternative forms of one quantity: (stored key, alternative key). Giving both is an error.
MESH_FORMS = (("mesh_stiffness", "mesh_frequency"), ("mesh_damping", "mesh_damping_ratio"))


class NominalModel(_Model):
    backlash: Optional[float] = _opt(**BACKLASH)
    gear_ratio: Optional[float] = _opt(**GEAR_RATIO)
    motor_inertia: Optional[float] = _opt(**INERTIA)
    load_inertia: Optional[float] = _opt(**INERTIA)
    motor_damping: Optional[float] = _opt(**DAMPING)
    load_damping: Optional[float] = _opt(**DAMPING)


class BoundsModel(_Model):
    da_c: float = Field(**COEFF_BOUND)
    db_c: float = Field(**COEFF_BOUND)
    d_c: float = Field(**COEFF_BOUND)
    da_1: float = Field(**COEFF_BOUND)
    da_2: float = Field(**COEFF_BOUND)
    db_b: float = Field(**COEFF_BOUND)
    d_b: float = Field(**COEFF_BOUND)


class ControllerModel(_Model):
    kind: Annotated[str, AfterValidator(_registered_kind)] = _C.kind
    sample_rate: float = Field(_C.sample_rate, **SAMPLE_RATE)
    torque_limit: Optional[float] = Field(_C.torque_limit, **TORQUE)
    smoothing: Literal[SMOOTHINGS] = _C.smoothing
    gamma: float = Field(_C.gamma, **GAMMA)
    boundary_layer: float = Field(_C.boundary_layer, **LAYER)
    lambda_cm: float = Field(_C.lambda_cm, **SLOPE)
    lambda_bm: float = Field(_C.lambda_bm, **SLOPE)
    reading: Literal[READINGS] = _C.reading
    gains: Literal[GAIN_RULES] = _C.gains
    coeff_rel: float = Field(_C.coeff_rel, **REL)
    load_torque_max: float = Field(_C.load_torque_max, **TORQUE_BOUND)
    nominal: Optional[NominalModel] = None
    bounds: Optional[BoundsModel] = None
    design: dict[str, Any] = Field(default_factory=dict)


class ReferenceModel(_Model):
    kind: Literal[REFERENCE_KINDS] = _R.kind
    amplitude: float = Field(_R.amplitude, **ANGLE)
    period: float = Field(_R.period, **PERIOD)
    phase: float = Field(_R.phase, **ANGLE)
    offset: float = Field(_R.offset, **ANGLE)
    times: list[Annotated[float, Field(**TIME)]] = Field(default_factory=lambda: list(_R.times))
    values: list[Annotated[float, Field(**ANGLE)]] = Field(default_factory=lambda: list(_R.values))
    transition: float = Field(_R.transition, **TIME)


class DisturbanceModel(_Model):
    kind: Literal[DISTURBANCE_KINDS] = _D.kind
    amplitude: float = Field(_D.amplitude, **SIGNED_TORQUE)
    period: float = Field(_D.period, **PERIOD)
    phase: float = Field(_D.phase, **ANGLE)
    offset: float = Field(_D.offset, **SIGNED_TORQUE)


class SimulationModel(_Model):
    duration: float = Field(_S.duration, **DURATION)
    output_rate: float = Field(_S.output_rate, **OUTPUT_RATE)
    initial_state: list[Annotated[float, Field(**ANGLE)]] = Field(default_factory=lambda: list(_S.initial_state))
    engine: Literal[ENGINES] = _S.engine
    rtol: float = Field(_S.rtol, **RTOL)
    atol: float = Field(_S.atol, **ATOL)
    max_events: int = Field(_S.max_events, ge=1, le=10**9)
    seed: int = Field(_S.seed, ge=0, le=2**63 - 1)


def _counts_ok(v: int) -> int:
    if v != 0 and v < MIN_COUNTS:
        raise ValueError(f"must be 0 (the exact angle) or >= {MIN_COUNTS} counts per revolution (got {v})")
    return v


Counts = Annotated[int, Field(ge=0, le=2**32), AfterValidator(_counts_ok)]


class SensorsModel(_Model):
    motor_counts: Counts = 0
    load_counts: Counts = 0
    load_encoder: bool = True
    motor_noise: float = Field(0.0, **NOISE)
    load_noise: float = Field(0.0, **NOISE)
    delay: int = Field(0, **DELAY)


class ActuatorModel(_Model):
    lag: Optional[float] = _opt(**LAG)
    rate_limit: Optional[float] = _opt(**RATE_LIMIT)


class DistributionModel(_Model):
    """``[uncertainty.<section>.<field>]``: the distribution of one true-system field."""

    dist: Literal[DISTRIBUTIONS] = "uniform"
    rel: Optional[float] = Field(None, **REL)
    low: Optional[float] = None
    high: Optional[float] = None
    std: Optional[float] = Field(None, gt=0.0, le=1e15)


class _ScenarioSections(_Model):
    name: Optional[str] = None
    description: str = ""
    plant: PlantModel
    controller: ControllerModel = Field(default_factory=ControllerModel)
    reference: ReferenceModel = Field(default_factory=ReferenceModel)
    disturbance: DisturbanceModel = Field(default_factory=DisturbanceModel)
    simulation: SimulationModel = Field(default_factory=SimulationModel)
    sensors: Optional[SensorsModel] = None
    actuator: Optional[ActuatorModel] = None


def _section_model(annotation):
    """The pydantic model of a section field's annotation (``X`` or ``Optional[X]``), else None."""
    for a in (annotation, *typing.get_args(annotation)):
        if isinstance(a, type) and issubclass(a, BaseModel):
            return a
    return None


#: Sections of the true system: every section of the schema but :data:`NOT_UNCERTAIN_SECTIONS`
#: (discovered from the schema, so a later section is included by declaring it above).
UNCERTAIN_SECTIONS = tuple(
    n for n, f in _ScenarioSections.model_fields.items() if _section_model(f.annotation) and n not in NOT_UNCERTAIN_SECTIONS
)


class _UncertaintyBase(_Model):
    rel: dict[str, Annotated[float, Field(**REL)]] = Field(default_factory=lambda: dict(_U.rel))
    draws: int = Field(_U.draws, ge=1, le=10**6)
    box: Optional[Literal[tuple(NAMED_BOXES)]] = None


UncertaintyModel = create_model(
    "UncertaintyModel",
    __base__=_UncertaintyBase,
    **{sec: (dict[str, DistributionModel], Field(default_factory=dict)) for sec in UNCERTAIN_SECTIONS},
)


class ScenarioModel(_ScenarioSections):
    uncertainty: UncertaintyModel = Field(default_factory=UncertaintyModel)


def _is_float(annotation) -> bool:
    return annotation is float or (typing.get_origin(annotation) is typing.Union
                                   and set(typing.get_args(annotation)) == {float, type(None)})


def uncertain_fields() -> dict:
    """Every field a study may perturb -> its physical range.

    Returns
    -------
    dict
        ``{"plant.backlash": {"ge": 0.0, "le": 10.0}, "disturbance.amplitude": {...}, ...}``:
        the float fields of the sections in :data:`UNCERTAIN_SECTIONS`, read from
        the schema (a field added to a section model is included with the range
        its ``Field(ge=..., le=...)`` declares; ``{}`` if it declares none). The
        alternative input forms ``plant.mesh_frequency`` / ``mesh_damping_ratio`` are left
        out: a study perturbs ``mesh_stiffness`` / ``mesh_damping``.
    """
    out = {}
    alternates = {"plant." + alt for _, alt in MESH_FORMS}  # another form of a field: perturb the field
    for sec in UNCERTAIN_SECTIONS:
        model = _section_model(ScenarioModel.model_fields[sec].annotation)
        ranges = field_ranges(model, sec + ".")
        for name, f in model.model_fields.items():
            if _is_float(f.annotation) and f"{sec}.{name}" not in alternates:
                out[f"{sec}.{name}"] = ranges.get(f"{sec}.{name}", {})
    return out


def field_ranges(model: type[BaseModel] = None, prefix: str = "") -> dict:
    """Every numeric key of the schema -> its range ``{"ge"|"gt": lo, "le"|"lt": hi}``.

    Dotted keys (``"plant.backlash"``); array items appear as ``"reference.times[]"``
    and table values as ``"uncertainty.rel.<field>"``. The source of the ranges
    listed in docs/scenario.md (a test checks that page against this table).
    """
    import annotated_types as at

    model = model or ScenarioModel
    out: dict = {}

    def bounds_of(metadata) -> dict:
        rng = {}
        for m in metadata:
            for key, cls in (("ge", at.Ge), ("gt", at.Gt), ("le", at.Le), ("lt", at.Lt)):
                if isinstance(m, cls):
                    rng[key] = getattr(m, key)
        return rng

    for name, f in model.model_fields.items():
        key = f"{prefix}{name}"
        ann = f.annotation
        args = [a for a in typing.get_args(ann) if a is not type(None)]
        sub = [a for a in [ann, *args] if isinstance(a, type) and issubclass(a, BaseModel)]
        if sub and typing.get_origin(ann) is dict:  # dict[str, Model]: "<key>.<field>.<subkey>"
            out.update(field_ranges(sub[0], key + ".<field>."))
            continue
        if sub:
            out.update(field_ranges(sub[0], key + "."))
            continue
        rng = bounds_of(f.metadata)
        if rng:
            out[key] = rng
            continue
        for a in args:  # list[Annotated[float, Field(...)]] / dict[str, Annotated[...]]
            if typing.get_origin(a) is Annotated:
                rng = {}
                for m in typing.get_args(a)[1:]:
                    rng.update(bounds_of(getattr(m, "metadata", ())))
                out[key + ("[]" if typing.get_origin(ann) is list else ".<field>")] = rng
    return out
