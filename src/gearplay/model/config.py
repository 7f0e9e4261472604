"""Frozen configuration objects that make up a :class:`Scenario`.

A scenario is plant + controller + reference + disturbance + simulation
settings (+ optional uncertainty for studies). ``gearplay.scenario`` reads
and validates TOML into these objects; the engines only ever see these.
Units: SI (rad, rad/s, N m, kg m^2, s, Hz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Optional

from gearplay.model.params import CoefficientBounds, PlantParams, paper_table4_bounds

SMOOTHINGS = ("atan", "sign", "sat", "tanh")
READINGS = ("corrected", "literal")
GAIN_RULES = ("paper", "rigorous")
REFERENCE_KINDS = ("sine", "steps", "point-to-point")
DISTURBANCE_KINDS = ("sine", "constant", "none")
ENGINES = ("compiled", "reference")


@dataclass(frozen=True)
class ControllerConfig:
    """Controller settings.

    Parameters
    ----------
    kind : ``paper-smc`` | ``hybrid-smc`` | ``pid`` | ``none``
    sample_rate : float
        [Hz]; zero-order hold at this rate. 0 = continuous-time control
        evaluated inside the right-hand side (the paper's setting).
    torque_limit : float or None
        Actuator limit |T_m| <= torque_limit [N m]; None = unlimited.
    smoothing : ``atan`` (eq 39) | ``sign`` | ``sat`` | ``tanh``
    gamma : float
        Slope of the atan / tanh smoothing [1/(rad/s)] (Table 3: 100).
    boundary_layer : float
        Width of the ``sat`` boundary layer [rad/s].
    lambda_cm, lambda_bm : float
        Sliding-surface slopes [1/s] (Table 3: 25).
    reading : ``corrected`` | ``literal``
        Which reading of the paper's ambiguous equations (docs/errata.md).
    gains : ``paper`` | ``rigorous``
        ``paper``: eqs 27/38 as in section 5 (the Delta b u term left out);
        ``rigorous``: includes it.
    nominal : PlantParams or None
        The controller's model; None = the plant's own parameters.
    bounds : CoefficientBounds or None
        Uncertainty bounds for the gains; None = derived from
        ``coeff_rel``/``load_torque_max`` and the nominal model.
    coeff_rel, load_torque_max : float
        Relative coefficient bound and |T_L| bound [N m] used when
        ``bounds`` is None.
    options : dict
        Kind-specific design choices (hybrid-smc, pid), as a sorted tuple of
        (key, value) pairs.
    """

    kind: str = "paper-smc"
    sample_rate: float = 10000.0
    torque_limit: Optional[float] = None
    smoothing: str = "atan"
    gamma: float = 100.0
    boundary_layer: float = 0.01
    lambda_cm: float = 25.0
    lambda_bm: float = 25.0
    reading: str = "corrected"
    gains: str = "paper"
    nominal: Optional[PlantParams] = None
    bounds: Optional[CoefficientBounds] = None
    coeff_rel: float = 0.5
    load_torque_max: float = 0.0005
    options: tuple = ()

    def option(self, key: str, default=None):
        return dict(self.options).get(key, default)

    def with_kind(self, kind: str) -> "ControllerConfig":
        """This configuration for controller ``kind``: the design keys and the top-level keys it does not
        read (:attr:`gearplay.control.spec.ControllerSpec.uses`) back to their defaults."""
        from gearplay.control.registry import spec_of
        from gearplay.control.spec import CONTROLLER_KEYS

        spec = spec_of(kind)
        allowed = spec.key_types()
        default = ControllerConfig()
        reset = {k: getattr(default, k) for k in CONTROLLER_KEYS if k not in spec.uses}
        opts = tuple((k, v) for k, v in self.options if k in allowed)
        return replace(self, kind=kind, options=opts, **reset)


@dataclass(frozen=True)
class ReferenceConfig:
    """Load-position reference x3d(t) [rad].

    ``sine``: x3d = offset + amplitude sin(2 pi t / period + phase).
    ``steps``: piecewise constant; ``values[i]`` holds on
    (times[i], times[i+1]] with times[0] = 0 (section 5.3).
    ``point-to-point``: the same levels joined by quintic (minimum-jerk)
    blends of duration ``transition`` [s] starting at each time.
    """

    kind: str = "sine"
    amplitude: float = 2.0
    period: float = 50.0
    phase: float = 0.0
    offset: float = 0.0
    times: tuple = ()
    values: tuple = ()
    transition: float = 1.0


@dataclass(frozen=True)
class DisturbanceConfig:
    """Load torque T_L(t) = offset + amplitude sin(2 pi t / period + phase) [N m]."""

    kind: str = "sine"
    amplitude: float = 0.00035
    period: float = 50.0
    phase: float = 0.0
    offset: float = 0.0


@dataclass(frozen=True)
class SimulationConfig:
    """Run settings.

    duration [s] > 0; output_rate [Hz] > 0; initial_state
    (theta_m, omega_m, theta_l, omega_l); engine ``compiled`` | ``reference``;
    rtol/atol for continuous-time runs; max_events: the event budget (a run
    exceeding it stops with an error naming the time and state).
    """

    duration: float = 100.0
    output_rate: float = 1000.0
    initial_state: tuple = (0.0, 0.0, 0.0, 0.0)
    engine: str = "compiled"
    rtol: float = 1e-9
    atol: float = 1e-11
    max_events: int = 200000
    seed: int = 0


@dataclass(frozen=True)
class SensorsConfig:
    """What the controller measures (``[sensors]``; sampled control only).

    With a ``[sensors]`` section the controller sees only encoder angles (and its own past
    torques): speeds are estimated (:mod:`gearplay.control.estimators`), the exact state is
    for the metrics. Without the section it reads the exact state (the default).

    Parameters
    ----------
    motor_counts, load_counts : int
        Encoder counts per revolution of the motor / load shaft; 0 = the exact angle.
        A reading is floor(theta / q) q, q = 2 pi / counts [rad] (a counter).
    load_encoder : bool
        False: no load-side angle at all (motor-only sensing).
    motor_noise, load_noise : float
        Standard deviation [rad] of additive Gaussian noise on the angle before the
        counter, drawn from ``simulation.seed``.
    delay : int
        [samples] the measurement used at sample k was taken at sample k - delay.
    """

    motor_counts: int = 0
    load_counts: int = 0
    load_encoder: bool = True
    motor_noise: float = 0.0
    load_noise: float = 0.0
    delay: int = 0


@dataclass(frozen=True)
class ActuatorConfig:
    """The torque actuator between the controller and the motor (``[actuator]``).

    Parameters
    ----------
    lag : float or None
        [s] first-order current (torque) loop T_m' = (u - T_m) / lag, propagated exactly
        within a sample; None = an instant actuator.
    rate_limit : float or None
        [N m/s] |u_k - u_(k-1)| <= rate_limit h on the held command (after
        ``controller.torque_limit``); None = none.
    """

    lag: Optional[float] = None
    rate_limit: Optional[float] = None


#: Distribution kinds of ``[uncertainty.<section>.<field>]``.
DISTRIBUTIONS = ("uniform", "normal")


@dataclass(frozen=True)
class Distribution:
    """How one numeric scenario field of the *true* system varies between study runs.

    Parameters
    ----------
    key : str
        The dotted field, ``"<section>.<field>"`` (``"plant.backlash"``,
        ``"disturbance.amplitude"``): any numeric field of a section that
        describes the true system (``gearplay.scenario.schema.uncertain_fields``).
    dist : ``uniform`` | ``normal``
    rel : float or None
        ``uniform`` only: value * (1 +/- rel), rel in [0, 1) (the form of
        ``[uncertainty.rel]``).
    low, high : float or None
        ``uniform``: the absolute bounds (instead of ``rel``); ``normal``:
        optional truncation bounds (the physical range always truncates).
    std : float or None
        ``normal``: the standard deviation, in the unit of the field; the
        mean is the scenario's value.

    Notes
    -----
    Drawing and the box are in :mod:`gearplay.studies.uncertainty`.
    """

    key: str
    dist: str = "uniform"
    rel: Optional[float] = None
    low: Optional[float] = None
    high: Optional[float] = None
    std: Optional[float] = None


@dataclass(frozen=True)
class UncertaintyConfig:
    """Study description of the *true* system around the scenario's values.

    ``rel``: ((plant field, rel), ...): each listed plant field drawn
    uniformly in value*(1 +/- rel) (sorted by field). ``dists``: further
    :class:`Distribution` entries for any numeric field of the true system,
    sorted by key. ``draws``: the default number of Monte Carlo draws.
    The controller keeps its nominal model in a study.
    """

    rel: tuple = ()  # ((field, rel), ...)
    draws: int = 200
    dists: tuple = ()  # (Distribution, ...) sorted by key


@dataclass(frozen=True)
class Scenario:
    name: str
    plant: PlantParams
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    reference: ReferenceConfig = field(default_factory=ReferenceConfig)
    disturbance: DisturbanceConfig = field(default_factory=DisturbanceConfig)
    simulation: SimulationConfig = field(default_factory=SimulationConfig)
    uncertainty: UncertaintyConfig = field(default_factory=UncertaintyConfig)
    description: str = ""
    sensors: Optional[SensorsConfig] = None  # None: the controller reads the exact state
    actuator: Optional[ActuatorConfig] = None  # None: the torque appears at once

    @property
    def senses(self) -> bool:
        """True if the controller sees measurements (a ``[sensors]`` section)."""
        return self.sensors is not None

    @property
    def has_chain(self) -> bool:
        """True if a measurement or actuation chain is on (``[sensors]`` or an active ``[actuator]``)."""
        a = self.actuator
        return self.sensors is not None or (a is not None and (a.lag is not None or a.rate_limit is not None))

    # -- resolved helpers -----------------------------------------------------
    @property
    def nominal(self) -> PlantParams:
        """The controller's nominal model (defaults to the plant)."""
        return self.controller.nominal if self.controller.nominal is not None else self.plant

    def replace(self, **sections) -> "Scenario":
        return replace(self, **sections)


def resolved_bounds(sc: Scenario) -> CoefficientBounds:
    """The bounds the gain design uses for this scenario."""
    from gearplay.model.params import relative_bounds

    c = sc.controller
    if c.bounds is not None:
        return c.bounds
    return relative_bounds(sc.nominal, c.coeff_rel, c.load_torque_max)


def is_finite(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


__all__ = [
    "ControllerConfig",
    "ReferenceConfig",
    "DisturbanceConfig",
    "SimulationConfig",
    "SensorsConfig",
    "ActuatorConfig",
    "UncertaintyConfig",
    "Distribution",
    "DISTRIBUTIONS",
    "Scenario",
    "resolved_bounds",
    "paper_table4_bounds",
]
