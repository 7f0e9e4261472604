"""The design of hybrid-smc: gains and limits from the nominal model, the bounds and the torque limit.

Plain Python (no kernels): :func:`design_hybrid` turns a scenario into a
:class:`HybridDesign`; :func:`gearplay.control.hybrid_smc.pack` stores it in
the kind's block of ``C``. The design and its reasoning: docs/hybrid-smc.md.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from gearplay.control.registry import CONTROLLERS

DESIGN_DEFAULTS = CONTROLLERS["hybrid-smc"].defaults()  # the design keys, their types and defaults: the registry


@dataclass(frozen=True)
class HybridDesign:
    """The numbers of a hybrid-smc design (SI units; motor side unless noted).

    ``crossing_time`` is the planned time to traverse the whole play 2 beta:
    full torque on the nominal motor, then the braking curve at ``a_b``,
    landing at ``creep_speed``.
    """

    sample_period: float
    torque: float  # planned (and internally enforced) torque limit [N m]
    bandwidth: float  # omega_b = lambda = K [1/s]
    boundary_layer: float  # phi_c [rad/s]
    gap_bandwidth: float  # K_b [1/s]
    curve_slope: float  # K_g [1/s]
    a_b: float  # landing deceleration [rad/s^2]
    a_acc: float  # nominal full-torque relative acceleration [rad/s^2]
    landing_speed: float
    creep_speed: float
    gap_boundary_layer: float
    observer_bandwidth: float
    observer_alpha: float
    flank_hysteresis: float  # T_h [N m, load side]
    small_need: float  # T_s [N m, load side]
    preview: float  # [s]
    a_ref: float  # step-profile acceleration [rad/s^2, load side]
    crossing_time: float  # [s]
    coast_time: float  # [s]
    step_profile: bool
    coast_damping: float  # B_l/J_l [1/s]
    motor_inertia_range: tuple  # clamp of the J_m estimate: (J_lo/2, 2 J_hi) of the bounds [kg m^2]
    contact_margin: float  # gear torque the contact clamp keeps [N m, load side]
    load_torque_bound: float  # |T_L| bound of the bounds, d_b J_l [N m]

    def as_dict(self) -> dict:
        return asdict(self)


def _opt(c, key):
    v = c.option(key, None)
    return DESIGN_DEFAULTS[key] if v is None else v


def design_torque(c, kind: str) -> float:
    """The torque a design plans with: ``controller.torque_limit``, or the design
    key ``design_torque`` when the scenario sets no limit [N m]."""
    lim = c.torque_limit
    if lim is not None and math.isfinite(lim):
        if lim <= 0:
            raise ValueError(f"controller.torque_limit: must be > 0 for {kind} (got {lim})")
        return float(lim)
    dt = c.option("design_torque", None)
    if dt is None:
        raise ValueError(
            f"controller.torque_limit: {kind} plans its accelerations from the actuator limit; "
            "set controller.torque_limit (or controller.design.design_torque)"
        )
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"controller.design.design_torque: must be > 0 (got {dt})")
    return float(dt)


def crossing_time(two_beta: float, a_acc: float, a_b: float, v_end: float, k_g: float) -> float:
    """Planned time [s] to traverse ``two_beta`` [rad] of play from rest (relative).

    Full acceleration a_acc up to the braking curve v*(d) = v_end + r - c,
    r = sqrt(2 a_b d + c^2), c = a_b / K_g, then along the curve to the flank.
    With r_p the value of r at the switch (v_p = r_p + k, k = v_end - c), the
    distance balance (r_p + k)^2 / (2 a_acc) + (r_p^2 - c^2) / (2 a_b) = 2 beta
    is a quadratic in r_p, and the time on the curve is, from dd = r dr / a_b,

        t_curve = [ (r_p - c) - k ln((r_p + k) / (c + k)) ] / a_b.
    """
    if two_beta <= 0:
        return 0.0
    c = a_b / k_g
    k = v_end - c
    qa = 0.5 / a_acc + 0.5 / a_b
    qb = k / a_acc
    qc = 0.5 * k * k / a_acc - 0.5 * c * c / a_b - two_beta
    rp = (-qb + math.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)
    rp = max(rp, c)
    vp = rp + k
    t_curve = ((rp - c) - k * math.log((rp + k) / (c + k))) / a_b
    return vp / a_acc + t_curve


def design_hybrid(sc) -> HybridDesign:
    """The hybrid-smc gains of a scenario, from the nominal model, the bounds,
    the torque limit, the sample rate and the ``[controller.design]`` choices.

    Raises ValueError if the scenario has no sample rate or no torque limit
    (the design is sampled-data and plans accelerations from the limit).
    """
    from gearplay.model.config import resolved_bounds

    c = sc.controller
    nom = sc.nominal
    b = resolved_bounds(sc)
    if not c.sample_rate or c.sample_rate <= 0:
        raise ValueError("controller.sample_rate: hybrid-smc is a sampled-data design, needs sample_rate > 0")
    tlim = design_torque(c, "hybrid-smc")
    h = 1.0 / c.sample_rate
    ws = 2 * math.pi * c.sample_rate
    N = nom.gear_ratio
    beta = nom.backlash
    eta = float(_opt(c, "torque_margin"))
    if not 0 < eta <= 1:
        raise ValueError(f"controller.design.torque_margin: must be in (0, 1], got {eta}")

    kb = float(_opt(c, "gap_bandwidth") or ws / 20.0)
    kg = kb / 4.0
    # worst-case input gains of the bounds (fall back to half the nominal one)
    bb_min = nom.b_b - b.db_b
    if bb_min <= 0:
        bb_min = 0.5 * nom.b_b
    bc_min = nom.b_c - b.db_c
    if bc_min <= 0:
        bc_min = 0.5 * nom.b_c
    a_b = eta * tlim * bb_min
    a_acc = tlim / nom.motor_inertia
    v_land = float(_opt(c, "landing_speed"))
    v_creep = float(_opt(c, "creep_speed") or v_land / 1000.0)
    if not (0 < v_creep <= v_land):
        raise ValueError("controller.design: need 0 < creep_speed <= landing_speed")
    t_c = crossing_time(2 * beta, a_acc, a_b, v_creep, kg)
    wb = float(_opt(c, "bandwidth") or (1.0 / t_c if t_c > 0 else ws / 200.0))
    lobs = float(_opt(c, "observer_bandwidth") or ws / 50.0)
    alpha = 1.0 - math.exp(-lobs * h)
    tl_max = b.d_b * nom.load_inertia  # |T_L| bound [N m]
    t_h = _opt(c, "flank_hysteresis")
    if t_h is None:
        # a quarter of the T_L bound, and at least four times the change of the
        # need that the velocity kick of a landing at creep speed causes
        # (J_l (lambda + K) m1/(m1 + m2) v_creep / N)
        m1 = nom.motor_inertia
        m2 = nom.load_inertia / N**2
        kick = nom.load_inertia * 2.0 * wb * m1 / (m1 + m2) * v_creep / N
        t_h = max(0.25 * tl_max, 4.0 * kick)
    t_h = float(t_h)
    e_coast = _opt(c, "coast_tolerance")
    e_coast = float(0.01 * beta / N if e_coast is None else e_coast)
    t_s = 2.0 * nom.load_inertia * e_coast / (t_c * t_c) if t_c > 0 else 0.0
    prev = _opt(c, "preview")
    prev = float(t_c if prev is None else prev)
    a_ref = eta * tlim * bc_min / N
    # boundary layers: inside the layer the switching term at most doubles the
    # proportional reaching gain
    phi_c = max(b.d_c / wb, 1e-12)
    phi_b = max(N * b.d_b / kb, 1e-12)
    return HybridDesign(
        sample_period=h,
        torque=tlim,
        bandwidth=wb,
        boundary_layer=phi_c,
        gap_bandwidth=kb,
        curve_slope=kg,
        a_b=a_b,
        a_acc=a_acc,
        landing_speed=v_land,
        creep_speed=v_creep,
        gap_boundary_layer=phi_b,
        observer_bandwidth=lobs,
        observer_alpha=alpha,
        flank_hysteresis=t_h,
        small_need=t_s,
        preview=prev,
        a_ref=a_ref,
        crossing_time=t_c,
        coast_time=t_c,
        step_profile=bool(_opt(c, "step_profile")),
        coast_damping=nom.load_damping / nom.load_inertia,
        # the estimator's safety clamp: twice the range the bounds allow
        motor_inertia_range=(0.5 / (nom.b_b + b.db_b), 2.0 / bb_min),
        contact_margin=0.025 * tl_max,
        load_torque_bound=tl_max,
    )


