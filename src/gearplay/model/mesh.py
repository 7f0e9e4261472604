"""The elastic mesh in the numbers a data sheet or a test rig gives: stiffness and damping <-> frequency,
damping ratio and coefficient of restitution.

Pure functions (``math`` only; :func:`damping_ratio_for_restitution` imports
scipy's root finder when called), SI units, every quantity on the **load side**
like ``plant.mesh_stiffness`` and ``plant.mesh_damping``
(:class:`~gearplay.model.params.PlantParams`).

The engaged mesh (``contact = "elastic"``)
-------------------------------------------
With the load-side deflection beyond the dead zone on flank sigma = +-1::

    d   = sigma (theta_m / N - theta_l) - beta / N          [rad, load side]
    T_e = max(0, k d + c d')   while d > 0,   else 0         (torque on the load, sign sigma)

the motor gets -sigma T_e / N. Two free bodies (no viscous or Coulomb friction:
an impact is short against their time constants) then move in d as one mass::

    mu_l d'' = -T_e,     mu_l = J_l N^2 J_m / (J_l + N^2 J_m)   (reduced load-side inertia)

so while the mesh pushes, mu_l d'' + c d' + k d = 0, with the natural (contact)
frequency and damping ratio::

    omega_n = sqrt(k / mu_l),   f_n = omega_n / (2 pi),   zeta = c / (2 sqrt(k mu_l))

Effective restitution of one impact
-----------------------------------
The teeth meet at d = 0 with d' = v > 0. Because the mesh never pulls, the
contact ends when k d + c d' falls to zero -- while d is still > 0, at the
instant where d'' = 0 (the relative speed is at its most negative) -- and the
bodies then separate freely at the speed -d'(t*). Schwager & Poeschel (2007),
"Coefficient of restitution and linear-dashpot model revisited", Granular
Matter 9:465, derive this; in the present notation, with
g(zeta) = arccos(zeta) / sqrt(1 - zeta^2) for zeta < 1, g(1) = 1 and
g(zeta) = arccosh(zeta) / sqrt(zeta^2 - 1) for zeta > 1::

    e  = -d'(t*) / v = exp(-2 zeta g(zeta))
    t* = 2 g(zeta) / omega_n                                   (contact duration)

Underdamped: d' = v exp(-zeta w t) [cos(w_d t) - zeta/sqrt(1-zeta^2) sin(w_d t)],
d'' = 0 at w_d t* = pi - 2 arcsin(zeta) = 2 arccos(zeta), where the bracket is
exactly -1, hence e = exp(-zeta omega_n t*). Overdamped (roots
r_1,2 = -omega_n (zeta -+ s), s = sqrt(zeta^2 - 1)): d'' = 0 at
t* = ln(r_2/r_1) / (omega_n s) = 2 arccosh(zeta) / (omega_n s), and
e = (r_1/r_2) exp(r_1 t*) = exp(-2 zeta arccosh(zeta) / s). Both are the one
analytic function exp(-2 zeta g(zeta)): e(0) = 1, e(1) = exp(-2) = 0.1353,
e ~ 1 / (4 zeta^2) for large zeta; e falls strictly with zeta, so it can be
inverted (:func:`damping_ratio_for_restitution`). The unclamped Kelvin-Voigt
mesh (contact until d = 0, the spring-damper pulling at the end) would give
the smaller exp(-pi zeta / sqrt(1 - zeta^2)), and no separation at all for
zeta >= 1 (:func:`unclamped_restitution`). Viscous damping of the bodies,
friction and the input torque are left out of e: it is the property of the
mesh alone that ``plant.restitution`` is of the rigid model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "MeshProperties",
    "reduced_load_inertia",
    "natural_frequency",
    "damping_ratio",
    "damping_of_ratio",
    "stiffness_damping",
    "restitution_of_damping_ratio",
    "contact_duration",
    "unclamped_restitution",
    "damping_ratio_for_restitution",
    "mesh_properties",
]

_TWO_PI = 2.0 * math.pi


def _positive(name: str, v: float) -> float:
    v = float(v)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name}: must be finite and > 0, got {v!r}")
    return v


def _nonnegative(name: str, v: float) -> float:
    v = float(v)
    if not (math.isfinite(v) and v >= 0):
        raise ValueError(f"{name}: must be finite and >= 0, got {v!r}")
    return v


def reduced_load_inertia(motor_inertia: float, load_inertia: float, gear_ratio: float) -> float:
    """The reduced inertia of the two bodies seen on the load side [kg m^2].

    Parameters
    ----------
    motor_inertia, load_inertia : float
        J_m, J_l [kg m^2], > 0.
    gear_ratio : float
        N [-], > 0.

    Returns
    -------
    float
        mu_l = J_l N^2 J_m / (J_l + N^2 J_m) (N^2 times the motor-side
        :attr:`~gearplay.model.params.PlantParams.reduced_inertia`).
    """
    jm = _positive("motor_inertia", motor_inertia)
    jl = _positive("load_inertia", load_inertia)
    n = _positive("gear_ratio", gear_ratio)
    jm_l = jm * n * n  # the motor's inertia seen on the load side
    return jl * jm_l / (jl + jm_l)


def natural_frequency(stiffness: float, reduced_inertia: float) -> float:
    """Contact (natural) frequency of the engaged mesh, f_n = sqrt(k / mu_l) / (2 pi) [Hz].

    Parameters
    ----------
    stiffness : float
        k [N m/rad, load side], >= 0.
    reduced_inertia : float
        mu_l [kg m^2] (:func:`reduced_load_inertia`), > 0.
    """
    k = _nonnegative("mesh_stiffness", stiffness)
    mu = _positive("reduced_inertia", reduced_inertia)
    return _omega(k, mu) / _TWO_PI


def _omega(k: float, mu: float) -> float:
    """omega_n = sqrt(k / mu) [rad/s], as sqrt(k) / sqrt(mu): no underflow of k / mu for tiny k."""
    return math.sqrt(k) / math.sqrt(mu)


def damping_ratio(stiffness: float, damping: float, reduced_inertia: float) -> float:
    """Damping ratio of the engaged mesh, zeta = c / (2 sqrt(k mu_l)) [-].

    Parameters
    ----------
    stiffness : float
        k [N m/rad, load side], > 0.
    damping : float
        c [N m s/rad, load side], >= 0.
    reduced_inertia : float
        mu_l [kg m^2], > 0.
    """
    k = _positive("mesh_stiffness", stiffness)
    c = _nonnegative("mesh_damping", damping)
    mu = _positive("reduced_inertia", reduced_inertia)
    return c / (2.0 * math.sqrt(k) * math.sqrt(mu))  # (no underflow of k mu)


def damping_of_ratio(stiffness: float, zeta: float, reduced_inertia: float) -> float:
    """The inverse of :func:`damping_ratio` at fixed k: c = 2 zeta sqrt(k mu_l) [N m s/rad, load side].

    Parameters
    ----------
    stiffness : float
        k [N m/rad, load side], >= 0.
    zeta : float
        Damping ratio [-], >= 0.
    reduced_inertia : float
        mu_l [kg m^2], > 0.
    """
    k = _nonnegative("mesh_stiffness", stiffness)
    z = _nonnegative("mesh_damping_ratio", zeta)
    mu = _positive("reduced_inertia", reduced_inertia)
    return 2.0 * z * math.sqrt(k) * math.sqrt(mu)


def stiffness_damping(frequency_hz: float, zeta: float, reduced_inertia: float) -> tuple[float, float]:
    """The inverse of (:func:`natural_frequency`, :func:`damping_ratio`).

    Parameters
    ----------
    frequency_hz : float
        f_n [Hz], > 0.
    zeta : float
        Damping ratio [-], >= 0.
    reduced_inertia : float
        mu_l [kg m^2], > 0.

    Returns
    -------
    (float, float)
        k = mu_l (2 pi f_n)^2 [N m/rad] and c = 2 zeta mu_l (2 pi f_n)
        = 2 zeta sqrt(k mu_l) [N m s/rad], both load side.
    """
    f = _positive("mesh_frequency", frequency_hz)
    z = _nonnegative("mesh_damping_ratio", zeta)
    mu = _positive("reduced_inertia", reduced_inertia)
    w = _TWO_PI * f
    return mu * w * w, 2.0 * z * mu * w


def _g(zeta: float) -> float:
    """g(zeta) = arccos(zeta)/sqrt(1-zeta^2) (zeta < 1), arccosh(zeta)/sqrt(zeta^2-1) (zeta > 1).

    One analytic function; near zeta = 1 its series 1 - x/3 + 2 x^2/15 - 2 x^3/35
    (x = zeta - 1) replaces the 0/0.
    """
    x = zeta - 1.0
    if abs(x) < 1e-5:
        return 1.0 - x / 3.0 + 2.0 * x * x / 15.0 - 2.0 * x**3 / 35.0
    if zeta < 1.0:
        return math.acos(zeta) / math.sqrt((1.0 - zeta) * (1.0 + zeta))
    return math.acosh(zeta) / math.sqrt(x * (zeta + 1.0))


def restitution_of_damping_ratio(zeta: float) -> float:
    """Effective coefficient of restitution of one free impact on the force-clamped mesh [-].

    Parameters
    ----------
    zeta : float
        Damping ratio c / (2 sqrt(k mu_l)) [-], >= 0 (under- or overdamped).

    Returns
    -------
    float
        e = exp(-2 zeta g(zeta)) in (0, 1] (module docstring; Schwager &
        Poeschel 2007): 1 at zeta = 0, exp(-2) at zeta = 1, ~ 1/(4 zeta^2)
        for large zeta, 0 for zeta = inf. It does not depend on k or the
        impact speed.
    """
    if zeta == math.inf:  # the plastic limit
        return 0.0
    z = _nonnegative("mesh_damping_ratio", zeta)
    return math.exp(-2.0 * z * _g(z))


def contact_duration(stiffness: float, damping: float, reduced_inertia: float) -> float:
    """Duration of one free impact on the force-clamped mesh, t* = 2 g(zeta) / omega_n [s].

    Half the undamped period 1/(2 f_n) at zeta = 0, shorter with damping
    (the contact ends when k d + c d' reaches 0, before d does).
    """
    k = _positive("mesh_stiffness", stiffness)
    mu = _positive("reduced_inertia", reduced_inertia)
    z = damping_ratio(k, damping, mu)
    return 2.0 * _g(z) / _omega(k, mu)


def unclamped_restitution(zeta: float) -> float:
    """Restitution of the unclamped Kelvin-Voigt mesh (contact until d = 0) [-], for comparison.

    e_KV = exp(-pi zeta / sqrt(1 - zeta^2)) for zeta < 1, 0 for zeta >= 1 (the
    bodies never separate). Always below :func:`restitution_of_damping_ratio`
    for zeta > 0: the clamped mesh stops pushing before the end of the
    half-oscillation, so it dissipates less.
    """
    z = _nonnegative("mesh_damping_ratio", zeta)
    if z >= 1.0:
        return 0.0
    return math.exp(-math.pi * z / math.sqrt((1.0 - z) * (1.0 + z)))


def damping_ratio_for_restitution(restitution: float) -> float:
    """The damping ratio whose force-clamped mesh has the effective restitution ``restitution``.

    Parameters
    ----------
    restitution : float
        e in (0, 1] [-].

    Returns
    -------
    float
        zeta >= 0 with :func:`restitution_of_damping_ratio` (zeta) = e: the
        root of 2 zeta g(zeta) + ln e = 0 (strictly increasing in zeta), found
        by Brent's method on [0, max(1, 1/sqrt(e))] (at zeta = 1/sqrt(e)
        the left side is >= 2 ln 2 > 0). e = 1 gives 0.

    Raises
    ------
    ValueError
        e outside (0, 1]: e = 0 (plastic) needs an infinite damping ratio.
    """
    e = float(restitution)
    if not (math.isfinite(e) and 0.0 < e <= 1.0):
        raise ValueError(f"restitution: must be in (0, 1] for an elastic mesh, got {e!r}")
    if e == 1.0:
        return 0.0
    from scipy.optimize import brentq

    target = -math.log(e)
    hi = max(1.0, 1.0 / math.sqrt(e))
    return brentq(lambda z: 2.0 * z * _g(z) - target, 0.0, hi, xtol=1e-300, rtol=4 * 2.0**-52, maxiter=500)


@dataclass(frozen=True)
class MeshProperties:
    """The derived numbers of an elastic mesh (:func:`mesh_properties`).

    Attributes
    ----------
    frequency_hz : float
        f_n = sqrt(k / mu_l) / (2 pi), contact (natural) frequency [Hz].
    damping_ratio : float
        zeta = c / (2 sqrt(k mu_l)) [-].
    restitution : float
        e = exp(-2 zeta g(zeta)), effective coefficient of restitution of one
        free impact [-] (module docstring).
    reduced_inertia : float
        mu_l = J_l N^2 J_m / (J_l + N^2 J_m), load side [kg m^2].
    period_s : float
        1 / f_n, period of the undamped mesh oscillation [s].
    contact_s : float
        t* = 2 g(zeta) / omega_n, duration of one free impact [s].
    """

    frequency_hz: float
    damping_ratio: float
    restitution: float
    reduced_inertia: float
    period_s: float
    contact_s: float


def mesh_properties(plant) -> MeshProperties:
    """The derived numbers of a plant's elastic mesh.

    Parameters
    ----------
    plant : PlantParams
        With ``mesh_stiffness`` > 0 (``contact = "elastic"``); its inertias
        and gear ratio give mu_l (:func:`reduced_load_inertia`).

    Returns
    -------
    MeshProperties

    Raises
    ------
    ValueError
        ``plant.mesh_stiffness`` is not > 0 (no elastic mesh).
    """
    k = float(plant.mesh_stiffness)
    if not k > 0:
        raise ValueError(f"plant.mesh_stiffness: no elastic mesh (stiffness {k!r} N m/rad, contact {plant.contact!r})")
    mu = reduced_load_inertia(plant.motor_inertia, plant.load_inertia, plant.gear_ratio)
    f = natural_frequency(k, mu)
    z = damping_ratio(k, plant.mesh_damping, mu)
    return MeshProperties(
        frequency_hz=f,
        damping_ratio=z,
        restitution=restitution_of_damping_ratio(z),
        reduced_inertia=mu,
        period_s=1.0 / f,
        contact_s=contact_duration(k, plant.mesh_damping, mu),
    )
