"""Parameter values: the plant, its nominal model and the uncertainty bounds.

Everything here is a frozen dataclass holding SI values (units in the field
docstrings). The paper's numbers are *named parameter sets*: functions whose
docstring cites their source, in the style of PyBaMM.

Derived coefficients (paper eqs 5, 7 and 14)
--------------------------------------------
Contact mode (one rigid body seen from the motor, eq 5-7)::

    J   = J_m + J_l / N**2            (eq 5)
    B   = B_m + B_l / N**2            (eq 5)
    a_c = -B / J,   b_c = 1 / J       (eq 7)

Backlash mode (two free bodies, eq 14)::

    a_1 = -B_m / J_m,  b_b = 1 / J_m,  a_2 = -B_l / J_l

The paper's Table 4 prints the magnitudes |a_c|, |a_1|, |a_2| (positive
numbers) although section 3 defines them with a minus sign; see
``docs/errata.md`` (E1).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields, replace

__all__ = [
    "PlantParams",
    "CoefficientBounds",
    "paper_table2",
    "paper_table4_bounds",
    "relative_bounds",
    "paper_uncertainty_assumptions",
]

CONTACT_MODELS = ("rigid", "paper", "elastic")  # the built-ins; gearplay.model.contact.CONTACTS holds every registered one


def _is_number(v) -> bool:
    """True for a real number (int, float, numpy scalar), False for a bool, a string, a table, None."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


@dataclass(frozen=True)
class PlantParams:
    """Physical parameters of the gearbox-connected two-mass drive.

    Parameters
    ----------
    motor_inertia : float
        J_m, motor-side inertia [kg m^2], > 0.
    load_inertia : float
        J_l, load-side inertia [kg m^2], > 0.
    motor_damping : float
        B_m, motor viscous friction [N m s/rad], >= 0.
    load_damping : float
        B_l, load viscous friction [N m s/rad], >= 0.
    gear_ratio : float
        N = omega_m / omega_l [-], > 0.
    backlash : float
        beta, *half* of the total play, measured on the motor side [rad],
        >= 0. Contact happens at theta_m - N theta_l = +beta or -beta.
    restitution : float
        Coefficient of restitution e of the tooth impact, in [0, 1]
        (0 = plastic: the teeth stay together).
    contact : str
        ``"rigid"`` (physically consistent: teeth cannot pull),
        ``"paper"`` (the mode rule of the paper's section 3.3) or
        ``"elastic"`` (a compliant mesh that never pulls:
        :mod:`gearplay.model.realistic`).
    stick_velocity : float
        Sticking threshold [rad/s, motor side]: an impact whose relative
        speed is below it is treated as plastic, whatever ``restitution``
        says. Prevents an infinite sequence of ever smaller bounces.
    mesh_stiffness : float
        k, torsional stiffness of the engaged mesh on the **load side**
        [N m/rad]: the torque on the load per rad of load-side deflection
        theta_m/N - theta_l beyond the dead zone. > 0 with
        ``contact = "elastic"``, 0 (unused) otherwise. Its contact
        frequency, damping ratio and effective restitution:
        :func:`gearplay.model.mesh.mesh_properties`.
    mesh_damping : float
        c, viscous damping of the engaged mesh on the load side
        [N m s/rad], >= 0 (elastic contact only).
    motor_coulomb, load_coulomb : float
        Kinetic (Coulomb) friction level of the motor / load bearing [N m], >= 0.
    motor_static, load_static : float or None
        Breakaway (static) friction [N m], >= the Coulomb level; ``None``
        (default) = the Coulomb level (see :attr:`motor_breakaway`).
    stribeck_velocity : float
        v_s of the Stribeck curve [rad/s of that body], >= 0; 0 = none:
        F(v) = F_c + (F_s - F_c) exp(-(v/v_s)^2).
    """

    motor_inertia: float
    load_inertia: float
    motor_damping: float
    load_damping: float
    gear_ratio: float
    backlash: float
    restitution: float = 0.0
    contact: str = "rigid"
    stick_velocity: float = 1e-6
    mesh_stiffness: float = 0.0
    mesh_damping: float = 0.0
    motor_coulomb: float = 0.0
    load_coulomb: float = 0.0
    motor_static: float | None = None
    load_static: float | None = None
    stribeck_velocity: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "contact":
                if not isinstance(v, str):
                    raise ValueError(f"plant.contact: must be a string, got {v!r}"[:200])
                continue
            if v is None and f.name in ("motor_static", "load_static"):
                continue
            if not _is_number(v):  # a part built in code: a string or a table here would fail below untidily
                raise ValueError(f"plant.{f.name}: must be a number, got {v!r}"[:200])
            if not math.isfinite(v):
                raise ValueError(f"plant.{f.name}: must be finite, got {v}")
        checks = {
            "motor_inertia": self.motor_inertia > 0,
            "load_inertia": self.load_inertia > 0,
            "motor_damping": self.motor_damping >= 0,
            "load_damping": self.load_damping >= 0,
            "gear_ratio": self.gear_ratio > 0,
            "backlash": self.backlash >= 0,
            "restitution": 0 <= self.restitution <= 1,
            "stick_velocity": self.stick_velocity >= 0,
            "mesh_stiffness": self.mesh_stiffness >= 0,
            "mesh_damping": self.mesh_damping >= 0,
            "motor_coulomb": self.motor_coulomb >= 0,
            "load_coulomb": self.load_coulomb >= 0,
            "stribeck_velocity": self.stribeck_velocity >= 0,
        }
        for name, ok in checks.items():
            if not ok:
                raise ValueError(f"plant.{name}: non-physical value {getattr(self, name)!r}")
        from gearplay.model.contact import CONTACTS, uses_mesh

        if self.contact not in CONTACTS:
            raise ValueError(f"plant.contact: must be one of {tuple(CONTACTS)}, got {self.contact!r}")
        for side in ("motor", "load"):
            st = getattr(self, f"{side}_static")
            if st is not None and not st >= getattr(self, f"{side}_coulomb"):
                raise ValueError(f"plant.{side}_static: breakaway friction {st!r} N m is below "
                                 f"{side}_coulomb = {getattr(self, f'{side}_coulomb')!r} N m")
        if uses_mesh(self.contact):
            if not self.mesh_stiffness > 0:
                raise ValueError(f"plant.mesh_stiffness: must be > 0 with contact = \"{self.contact}\", got {self.mesh_stiffness!r}")
        else:
            for key in ("mesh_stiffness", "mesh_damping"):
                if getattr(self, key) != 0.0:
                    raise ValueError(f"plant.{key}: only used with contact = \"elastic\" (contact is {self.contact!r})")
        if self.stribeck_velocity > 0 and not self.has_friction:
            raise ValueError("plant.stribeck_velocity: a Stribeck curve needs Coulomb or static friction")

    # -- derived coefficients (eqs 5, 7, 14) ---------------------------------
    @property
    def J(self) -> float:
        """Equivalent inertia on the motor side, J = J_m + J_l/N^2 [kg m^2] (eq 5)."""
        return self.motor_inertia + self.load_inertia / self.gear_ratio**2

    @property
    def B(self) -> float:
        """Equivalent damping on the motor side, B = B_m + B_l/N^2 [N m s/rad] (eq 5)."""
        return self.motor_damping + self.load_damping / self.gear_ratio**2

    @property
    def a_c(self) -> float:
        """a_c = -B/J [1/s] (eq 7)."""
        return -self.B / self.J

    @property
    def b_c(self) -> float:
        """b_c = 1/J [1/(kg m^2)] (eq 7)."""
        return 1.0 / self.J

    @property
    def a_1(self) -> float:
        """a_1 = -B_m/J_m [1/s] (eq 14)."""
        return -self.motor_damping / self.motor_inertia

    @property
    def a_2(self) -> float:
        """a_2 = -B_l/J_l [1/s] (eq 14)."""
        return -self.load_damping / self.load_inertia

    @property
    def b_b(self) -> float:
        """b_b = 1/J_m [1/(kg m^2)] (eq 14)."""
        return 1.0 / self.motor_inertia

    @property
    def reduced_inertia(self) -> float:
        """Impact mass mu = J_m (J_l/N^2) / J [kg m^2], motor side."""
        jl = self.load_inertia / self.gear_ratio**2
        return self.motor_inertia * jl / (self.motor_inertia + jl)

    @property
    def motor_breakaway(self) -> float:
        """Static (breakaway) friction of the motor [N m]: ``motor_static``, else the Coulomb level."""
        return self.motor_coulomb if self.motor_static is None else self.motor_static

    @property
    def load_breakaway(self) -> float:
        """Static (breakaway) friction of the load [N m]: ``load_static``, else the Coulomb level."""
        return self.load_coulomb if self.load_static is None else self.load_static

    @property
    def has_friction(self) -> bool:
        """True if any Coulomb or static friction level is non-zero."""
        return max(self.motor_coulomb, self.load_coulomb, self.motor_breakaway, self.load_breakaway) > 0

    @property
    def is_ideal(self) -> bool:
        """True for the paper's idealisation: rigid or paper contact, viscous damping only."""
        return self.contact in ("rigid", "paper") and not self.has_friction

    def replace(self, **changes) -> "PlantParams":
        """Return a copy with some fields changed (validated again)."""
        return replace(self, **changes)


def paper_table2(**changes) -> PlantParams:
    """Nominal plant of Mohammed, Al-Samarraie & Jaber (2022), Table 2.

    beta = 0.1 rad, N = 4, J_m = 0.02 kg m^2, J_l = 0.165 kg m^2,
    B_m = 0.002 N m s/rad, B_l = 0.007 N m s/rad.

    Source: A. M. Mohammed, S. A. Al-Samarraie, A. A. Jaber, "Design of a
    Robust Controller for a Gearbox Connected Two-Mass System Based on a
    Hybrid Model", FME Transactions 50 (2022) 79-??, doi 10.5937/fme2201079M,
    Table 2 (which the paper takes from its reference [45]).
    Keyword arguments override fields (e.g. ``contact="paper"``).
    """
    base = PlantParams(
        motor_inertia=0.02,
        load_inertia=0.165,
        motor_damping=0.002,
        load_damping=0.007,
        gear_ratio=4.0,
        backlash=0.1,
    )
    return replace(base, **changes) if changes else base


@dataclass(frozen=True)
class CoefficientBounds:
    """Absolute bounds on the model-coefficient errors and the disturbance.

    All bounds are on magnitudes (>= 0), in the units of the coefficient.

    Parameters
    ----------
    da_c, db_c : |Delta a_c| [1/s], |Delta b_c| [1/(kg m^2)] (contact mode, eq 9)
    d_c : bound on |d| = |T_L/(J N)| [rad/s^2] (contact mode, eq 10)
    da_1, da_2, db_b : |Delta a_1|, |Delta a_2| [1/s], |Delta b_b| [1/(kg m^2)] (eq 15)
    d_b : bound on |d| = |T_L/J_l| [rad/s^2] (backlash mode, eq 16)
    """

    da_c: float
    db_c: float
    d_c: float
    da_1: float
    da_2: float
    db_b: float
    d_b: float

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not _is_number(v):
                raise ValueError(f"controller.bounds.{f.name}: must be a number, got {v!r}"[:200])
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"controller.bounds.{f.name}: must be finite and >= 0, got {v}")


def paper_table4_bounds() -> CoefficientBounds:
    """The uncertainty bounds exactly as printed in the paper's Table 4.

    Contact mode: |Delta a_c| < 0.0403, |Delta b_c| < 16.5, |d| < 0.00412;
    backlash mode: |Delta a_1| < 0.05, |Delta a_2| < 0.02121,
    |Delta b_b| < 25, |d| < 0.00303.

    Source: Mohammed, Al-Samarraie & Jaber (2022), Table 4.
    """
    return CoefficientBounds(
        da_c=0.0403, db_c=16.5, d_c=0.00412, da_1=0.05, da_2=0.02121, db_b=25.0, d_b=0.00303
    )


def relative_bounds(nominal: PlantParams, coeff_rel: float = 0.5, load_torque_max: float = 0.0005) -> CoefficientBounds:
    """Bounds from a relative error on every model coefficient.

    |Delta a| = coeff_rel |a_n| and |Delta b| = coeff_rel b_n for each of the
    coefficients of eqs 7 and 14, and |d| <= T_L,max / (J N) (contact),
    T_L,max / J_l (backlash).

    With the Table 2 plant, ``coeff_rel = 0.5`` and ``load_torque_max =
    0.0005`` N m this reproduces Table 4 to the printed digits except
    |Delta a_c|: 0.5 * 0.0804123 = 0.04021, printed as 0.0403 (erratum E9).
    0.0005 N m is the paper's T_L amplitude 0.00035 N m divided by 0.7, i.e.
    a 43 % margin on the disturbance (equivalently, the load torque bound
    taken with inertias 30 % below nominal).
    """
    if not (math.isfinite(coeff_rel) and 0 <= coeff_rel < 1):
        raise ValueError(f"controller.bounds.coeff_rel: must be in [0, 1), got {coeff_rel}")
    if not (math.isfinite(load_torque_max) and load_torque_max >= 0):
        raise ValueError(f"controller.bounds.load_torque_max: must be >= 0, got {load_torque_max}")
    n = nominal
    return CoefficientBounds(
        da_c=coeff_rel * abs(n.a_c),
        db_c=coeff_rel * n.b_c,
        d_c=load_torque_max / (n.J * n.gear_ratio),
        da_1=coeff_rel * abs(n.a_1),
        da_2=coeff_rel * abs(n.a_2),
        db_b=coeff_rel * n.b_b,
        d_b=load_torque_max / n.load_inertia,
    )


def paper_uncertainty_assumptions() -> dict:
    """The uncertainty assumptions that regenerate Table 4 (documented reading).

    Returns the keyword arguments of :func:`relative_bounds`.
    """
    return {"coeff_rel": 0.5, "load_torque_max": 0.0005}
