"""The scenario schema: one pydantic model per TOML section, with types, defaults and ranges.

The defaults are those of the dataclasses in :mod:`gearplay.model.config` and
:mod:`gearplay.model.params`; unknown keys are rejected (``extra="forbid"``),
numbers must be finite and bools are not numbers (``strict``). The allowed
range of every key is listed in docs/scenario.md.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Annotated, Any, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field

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
    SimulationConfig,
    UncertaintyConfig,
)
from gearplay.model.params import CONTACT_MODELS, PlantParams

__all__ = [
    "ScenarioModel", "PlantModel", "NominalModel", "BoundsModel", "ControllerModel", "ReferenceModel",
    "DisturbanceModel", "SimulationModel", "UncertaintyModel", "PHYSICAL_KEYS", "MAX_SAMPLES", "MAX_CONTROL_SAMPLES", "BOUNDS_TABLE4", "UNCERTAIN_FIELDS"]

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

_CFG = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)

_PLANT_DEFAULTS = {f.name: f.default for f in fields(PlantParams)}
_C = ControllerConfig()
_R = ReferenceConfig()
_D = DisturbanceConfig()
_S = SimulationConfig()
_U = UncertaintyConfig()


class _Model(BaseModel):
    model_config = _CFG


class PlantModel(_Model):
    contact: Literal[CONTACT_MODELS] = _PLANT_DEFAULTS["contact"]
    backlash: float = Field(ge=0)
    gear_ratio: float = Field(gt=0)
    motor_inertia: float = Field(gt=0)
    load_inertia: float = Field(gt=0)
    motor_damping: float = Field(ge=0)
    load_damping: float = Field(ge=0)
    restitution: float = Field(_PLANT_DEFAULTS["restitution"], ge=0, le=1)
    stick_velocity: float = Field(_PLANT_DEFAULTS["stick_velocity"], ge=0)


class NominalModel(_Model):
    backlash: Optional[float] = Field(None, ge=0)
    gear_ratio: Optional[float] = Field(None, gt=0)
    motor_inertia: Optional[float] = Field(None, gt=0)
    load_inertia: Optional[float] = Field(None, gt=0)
    motor_damping: Optional[float] = Field(None, ge=0)
    load_damping: Optional[float] = Field(None, ge=0)


class BoundsModel(_Model):
    da_c: float = Field(ge=0)
    db_c: float = Field(ge=0)
    d_c: float = Field(ge=0)
    da_1: float = Field(ge=0)
    da_2: float = Field(ge=0)
    db_b: float = Field(ge=0)
    d_b: float = Field(ge=0)


class ControllerModel(_Model):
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
    nominal: Optional[NominalModel] = None
    bounds: Optional[BoundsModel] = None
    design: dict[str, Any] = Field(default_factory=dict)


class ReferenceModel(_Model):
    kind: Literal[REFERENCE_KINDS] = _R.kind
    amplitude: float = _R.amplitude
    period: float = _R.period
    phase: float = _R.phase
    offset: float = _R.offset
    times: list[float] = Field(default_factory=lambda: list(_R.times))
    values: list[float] = Field(default_factory=lambda: list(_R.values))
    transition: float = Field(_R.transition, ge=0)


class DisturbanceModel(_Model):
    kind: Literal[DISTURBANCE_KINDS] = _D.kind
    amplitude: float = _D.amplitude
    period: float = _D.period
    phase: float = _D.phase
    offset: float = _D.offset


class SimulationModel(_Model):
    duration: float = Field(_S.duration, gt=0)
    output_rate: float = Field(_S.output_rate, gt=0)
    initial_state: list[float] = Field(default_factory=lambda: list(_S.initial_state))
    engine: Literal[ENGINES] = _S.engine
    rtol: float = Field(_S.rtol, gt=0)
    atol: float = Field(_S.atol, gt=0)
    max_events: int = Field(_S.max_events, gt=0)
    seed: int = Field(_S.seed, ge=0)


class UncertaintyModel(_Model):
    rel: dict[str, Annotated[float, Field(ge=0, lt=1)]] = Field(default_factory=lambda: dict(_U.rel))
    draws: int = Field(_U.draws, gt=0)


class ScenarioModel(_Model):
    name: Optional[str] = None
    description: str = ""
    plant: PlantModel
    controller: ControllerModel = Field(default_factory=ControllerModel)
    reference: ReferenceModel = Field(default_factory=ReferenceModel)
    disturbance: DisturbanceModel = Field(default_factory=DisturbanceModel)
    simulation: SimulationModel = Field(default_factory=SimulationModel)
    uncertainty: UncertaintyModel = Field(default_factory=UncertaintyModel)

