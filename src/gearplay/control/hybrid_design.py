"""The design of hybrid-smc: gains and limits from the nominal model, the bounds and the torque limit.

Plain Python (no kernels): :func:`design_hybrid` turns a scenario into a
:class:`HybridDesign`; :func:`gearplay.control.hybrid_smc.pack` stores it in
the kind's block of ``C``. The design and its reasoning: docs/hybrid-smc.md.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace

from gearplay.control.hybrid_plans import coast_push, free_decision, plan_startup, rest_bands
from gearplay.control.registry import CONTROLLERS
from gearplay.textio import fmt_num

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
    coast_friction: float = 0.0  # F_c,l / J_l of the nominal load [rad/s^2] (step profile's coast)
    mesh_weight: float = 0.0  # w = N^2 J_m / (N^2 J_m + J_l) of an elastic nominal mesh; 0: rigid
    mesh_damping_gain: float = 0.0  # g_v [N m s/rad] on the motor-side relative speed (active damping)
    move_profile: bool = False  # point-to-point moves shaped too (the planned coast >= MOVE_COAST_SHARE T)
    rest_bands: tuple = (0.0, 0.0)  # (rest, hold) bands [rad, motor side]: rest_bands()
    contact_ramp: float = 0.0  # [s] full-limit rise time of the contact law's torque into the flank; 0: none
    at_flank: float = 0.0  # [rad, motor side] sensed steps: a motor this close to its flank is at it (at_flank()); 0: none
    start_delay: float = 0.0  # [s] the first shaped level's wait for the crossing to its driving flank (plan_start_delay)
    twist_observer: bool = False  # the design key: the observer sees the mesh twist in contact (hybrid_slots.observes_twist)
    startup: tuple = (0.0,) * 5  # start-up catch-up (V [rad/s], x0 [rad], a, d [rad/s^2], t_max [s]); V = 0: none
    free_decision: tuple = (0.0, 0.0)  # (tau, ring) [s] of a frictionless load's flank decision (free_decision()); 0: off
    coast_push_accel: float = 0.0  # N p_h / J_l [rad/s^2, load side]: the coast's extra deceleration for the push p_h
                                   # it keeps on the braking flank (hybrid_plans.coast_push); 0: none

    def as_dict(self) -> dict:
        return asdict(self)


def _opt(c, key):
    return design_option(c, key, DESIGN_DEFAULTS)


def design_torque(c, kind: str) -> float:
    """The torque a design plans with: ``controller.torque_limit``, or the design
    key ``design_torque`` when the scenario sets no limit [N m]."""
    lim = c.torque_limit
    if lim is not None and math.isfinite(lim):
        if lim <= 0:
            raise ValueError(f"controller.torque_limit: must be > 0 for {kind} (got {lim})")
        return float(lim)
    dt = design_option(c, "design_torque", {"design_torque": None})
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

    Parameters
    ----------
    two_beta : float
        The play to traverse, 2 beta [rad, motor side].
    a_acc, a_b : float
        Full-torque acceleration and landing deceleration [rad/s^2], > 0.
    v_end : float
        Landing (creep) speed [rad/s], > 0.
    k_g : float
        Slope of the braking curve near the flank [1/s], > 0.

    Returns
    -------
    float
        The crossing time [s].

    Notes
    -----
    Full acceleration a_acc up to the braking curve v*(d) = v_end + r - c,
    r = sqrt(2 a_b d + c^2), c = a_b / K_g, then along the curve to the flank.
    With r_p the value of r at the switch (v_p = r_p + k, k = v_end - c), the
    distance balance (r_p + k)^2 / (2 a_acc) + (r_p^2 - c^2) / (2 a_b) = 2 beta
    is a quadratic in r_p, and the time on the curve is, from dd = r dr / a_b,

        t_curve = [ (r_p - c) - k ln((r_p + k) / (c + k)) ] / a_b.

    If full acceleration over the whole play does not even reach v_end
    (v_end^2 >= 2 a_acc 2 beta: a very weak actuator), the curve is never met
    and the crossing is pure acceleration, t = sqrt(2 (2 beta) / a_acc).
    """
    if two_beta <= 0:
        return 0.0
    if v_end * v_end >= 2.0 * a_acc * two_beta:
        return math.sqrt(2.0 * two_beta / a_acc)
    t_stable = _crossing_time_stable(two_beta, a_acc, a_b, v_end, k_g)
    t_direct = _crossing_time_direct(two_beta, a_acc, a_b, v_end, k_g)
    # the direct form (historical: the committed results were computed with it) where it is accurate
    if t_direct is not None and math.isfinite(t_direct) and abs(t_direct - t_stable) <= 1e-9 * t_stable:
        return t_direct
    return t_stable


def _crossing_time_direct(two_beta, a_acc, a_b, v_end, k_g):
    """The quadratic in r_p solved as written; None where rounding makes it fail (c >> v_end)."""
    c = a_b / k_g
    k = v_end - c
    qa = 0.5 / a_acc + 0.5 / a_b
    qb = k / a_acc
    qc = 0.5 * k * k / a_acc - 0.5 * c * c / a_b - two_beta
    disc = qb * qb - 4.0 * qa * qc
    if not disc >= 0:
        return None
    rp = max((-qb + math.sqrt(disc)) / (2.0 * qa), c)
    vp = rp + k
    if not (vp > 0 and c + k > 0):
        return None
    return vp / a_acc + ((rp - c) - k * math.log(vp / (c + k))) / a_b


def _crossing_time_stable(two_beta, a_acc, a_b, v_end, k_g):
    """The same time in u = r_p - c (speed above v_end at the switch), free of cancellation.

    With r^2 - c^2 = u (u + 2c) and c / a_b = 1 / K_g the balance is
    A u^2 + B u + C = 0, A = 1/(2 a_acc) + 1/(2 a_b), B = v_end / a_acc + 1 / K_g,
    C = v_end^2 / (2 a_acc) - 2 beta < 0, so u = 2|C| / (B + sqrt(B^2 + 4 A |C|)), and
    t = (v_end + u) / a_acc + (u - v_end L) / a_b + L / K_g with L = ln(1 + u / v_end).
    """
    qa = 0.5 / a_acc + 0.5 / a_b
    qb = v_end / a_acc + 1.0 / k_g
    qc = two_beta - 0.5 * v_end * v_end / a_acc  # = |C| > 0
    u = 2.0 * qc / (qb + math.sqrt(qb * qb + 4.0 * qa * qc))
    L = math.log1p(u / v_end)
    return (v_end + u) / a_acc + (u - v_end * L) / a_b + L / k_g


def check_design_value(key: str, v) -> None:
    """Raise ``ValueError("controller.design.<key>: must be in [lo, hi] (got v)")`` if a numeric design
    value lies outside the range its :class:`~gearplay.control.spec.DesignKey` declares (the registry;
    a key shared by two kinds has one range there, :func:`gearplay.control.registry.design_ranges`)."""
    for spec in CONTROLLERS.values():
        spec.check_design(key, v)


def design_option(c, key: str, defaults: dict):
    """The value of design key ``key`` of controller config ``c`` (or ``defaults[key]``), range-checked.

    Raises
    ------
    ValueError
        ``controller.design.<key>: must be in [lo, hi] (got v)`` for a value outside the key's range.
    """
    v = c.option(key, None)
    if v is None:
        return defaults[key]
    check_design_value(key, v)
    return v


def check_finite_design(d, kind: str, where: str) -> None:
    """Raise the field-naming ValueError if a design came out non-finite (an impossible combination)."""
    vals = d.as_dict()
    bad = [k for k, v in vals.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise ValueError(
            f"{where}: {kind}'s design is not possible with this plant, torque limit and sample rate "
            f"({bad[0]} = {vals[bad[0]]})"
        )


def _check_disturbance_bounds(c, b) -> None:
    """hybrid-smc needs d_c > 0 and d_b > 0: its switching gains k_c = da_c |x2| + d_c and
    k_b = ... + N d_b (eqs 27, 38) divide the boundary-layer arguments."""
    for name, val in (("d_c", b.d_c), ("d_b", b.d_b)):
        if not val > 0:
            where = f"controller.bounds.{name}" if c.bounds is not None else "controller.load_torque_max"
            raise ValueError(f"{where}: hybrid-smc needs a load-torque bound > 0 (bound {name} = {fmt_num(val)})")


#: With measured feedback the coast phase of a step profile is this many planned crossings long: the
#: crossing's landing waits for the observer's contact, so it overruns its plan by a margin.
COAST_MARGIN_SENSED = 1.3


#: With measured feedback the landing is at least fast enough that the planned crossing takes at most
#: this many times the full-torque (bang-bang) crossing of the play.
CROSSING_STRETCH = 1.6
#: With measured feedback the observer's time constant is at most this fraction of the planned crossing.
OBSERVER_SETTLE = 0.1


def _landing_floor(two_beta: float, a_acc: float, a_b: float, v_end: float) -> float:
    """The smallest gap bandwidth K_b = 4 K_g [1/s] whose planned crossing (:func:`crossing_time`)
    takes at most CROSSING_STRETCH times the bang-bang crossing of the play (K_g -> infinity).

    The crossing time falls monotonically with K_g, so the floor is found by bisection in log K_g.
    """
    if not two_beta > 0:
        return 0.0
    t0 = crossing_time(two_beta, a_acc, a_b, v_end, 1e300)
    if not (t0 > 0 and math.isfinite(t0)):
        return 0.0
    goal = CROSSING_STRETCH * t0
    lo, hi = 1e-6, 1e9
    if crossing_time(two_beta, a_acc, a_b, v_end, hi) > goal:
        return 4.0 * hi
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        if crossing_time(two_beta, a_acc, a_b, v_end, mid) > goal:
            lo = mid
        else:
            hi = mid
    return 4.0 * hi


def _loop_rates(c, senses: bool, ws: float, l_noise: float = math.inf, crossing=None) -> tuple:
    """(observer bandwidth, gap bandwidth K_b) [1/s]: the design keys or their defaults, ws = 2 pi f_s.

    Exact state: ws / 50 and ws / 20. Measured feedback ([sensors]): the landing at ws / 200, but
    at least :func:`_landing_floor` (the crossing stays within CROSSING_STRETCH of the bang-bang
    one) and at most the exact-state ws / 20; the observer (gearplay.control.observer) at ws / 500,
    but at least 1 / (OBSERVER_SETTLE t_c) (t_c the planned crossing at that landing) and at most
    ws / 100, and in any case at most ``l_noise`` (:func:`noise_bandwidth`).

    ``crossing`` = (2 beta, a_acc, a_b, v_creep) of the design; None: no floors. At the built-ins'
    10 kHz and above the proportional rates are above both floors; below about 5 kHz they are not:
    at 1 kHz ws / 200 = 31 1/s stretches each crossing of realistic-test1 to 6.3 times the bang-bang
    one (docs/robustness.md, 'The envelope').
    """
    lobs = _opt(c, "observer_bandwidth")
    kb = _opt(c, "gap_bandwidth")
    if not senses:
        return float(lobs or ws / 50.0), float(kb or ws / 20.0)
    if kb is None:
        kb = ws / 200.0
        if crossing is not None:
            kb = max(kb, min(_landing_floor(*crossing), ws / 20.0))
    kb = float(kb)
    if lobs is None:
        lobs = ws / 500.0
        if crossing is not None:
            t_c = crossing_time(*crossing, kb / 4.0)
            if t_c > 0:
                lobs = max(lobs, min(1.0 / (OBSERVER_SETTLE * t_c), ws / 100.0))
        lobs = min(lobs, l_noise)
    return float(lobs), kb


#: the observer's scatter of the relative speed is kept below landing_speed / SPEED_SCATTER
SPEED_SCATTER = 15.0


def _quantum(counts) -> float:
    """One count of an encoder of ``counts`` per turn [rad]; 0 for an exact angle (counts 0)."""
    return 2.0 * math.pi / counts if counts else 0.0


def measurement_scatter(sc) -> float:
    """sigma_y^2 [rad^2, motor side]: the variance of one reading of the gap delta = theta_m - N theta_l.

    Quantisation as uniform noise q^2 / 12 (q = 2 pi / counts; 0 for an exact angle) plus the
    encoders' Gaussian noise, the load's scaled by N^2; without a load encoder the motor's alone.
    """
    s = sc.sensors
    if s is None:
        return 0.0
    N = sc.nominal.gear_ratio

    def var(counts, noise):
        q = _quantum(counts)
        return q * q / 12.0 + noise * noise

    v = var(s.motor_counts, s.motor_noise)
    if s.load_encoder:
        v += N * N * var(s.load_counts, s.load_noise)
    return v


#: The landing speed limit [rad/s, motor side] of exact state and of fine sensing, and the most it is raised to
LANDING_SPEED = 0.01
LANDING_SPEED_MAX = 0.02
#: With [sensors] the landing crosses the observer's uncertain margin of two gap tolerances at v_land in at
#: most this time [s] (docs/hybrid-smc.md item 16)
MARGIN_CREEP_TIME = 0.1
#: The observer's reporting margin at the opening of the gap, in gap tolerances (:func:`gap_tolerance`)
MU0_TOLS = 2.0
#: The smallest distance to a flank the observer reports until it sees the contact, in v_land h (O_EPS)
REPORT_FLOOR = 2.0


def gap_tolerance(sc) -> float:
    """The observer's gap tolerance [rad, motor side]: one count of each encoder plus three standard
    deviations of their noise (the load's scaled by N; the motor's alone without a load encoder)."""
    se, nom = sc.sensors, sc.nominal
    N = nom.gear_ratio
    noise = 3.0 * (se.motor_noise + (N * se.load_noise if se.load_encoder else 0.0))
    load = N * _quantum(se.load_counts) if se.load_encoder else 0.0
    return _quantum(se.motor_counts) + load + noise + 1e-9 * max(1.0, nom.backlash)


def _sensed_steps(sc) -> bool:
    """Measured feedback and a step reference: where items 19-21 of docs/hybrid-smc.md apply."""
    return bool(sc.senses and sc.reference.kind == "steps")


def at_flank(sc) -> float:
    """The distance [rad, motor side] within which a sensed motor counts as at its flank (docs/hybrid-smc.md
    item 20): two observer margins, 2 MU0_TOLS gap tolerances, with [sensors] and a step reference; 0 (no
    parking, no guard of the flank memory) otherwise -- exact state, sines and point-to-point moves are
    unchanged (moves: the 30 % move of tests/control/test_hybrid_design.py rose 0.0095 -> 0.0115 N m in
    hf_rms with it)."""
    return 2.0 * MU0_TOLS * gap_tolerance(sc) if _sensed_steps(sc) else 0.0


def sensed_landing_speed(sc) -> float:
    """The default landing speed [rad/s, motor side]: LANDING_SPEED, raised with coarse or noisy readings
    so that the landing crosses the observer's uncertain margin (2 gap tolerances) in MARGIN_CREEP_TIME,
    up to LANDING_SPEED_MAX (docs/hybrid-smc.md item 16). Exact state and the built-ins' encoders keep
    LANDING_SPEED (their margin, 3.8e-4 rad, takes 0.04 s at it)."""
    if not sc.senses:
        return LANDING_SPEED
    return min(LANDING_SPEED_MAX, max(LANDING_SPEED, MU0_TOLS * gap_tolerance(sc) / MARGIN_CREEP_TIME))


def noise_bandwidth(sc, v_land: float) -> float:
    """The largest observer bandwidth L [1/s] whose relative-speed scatter stays below v_land / 15.

    Notes
    -----
    A reading scatter of variance sigma_y^2 per sample h, through an observer of bandwidth L,
    scatters the speed estimate by about sigma_v = sigma_y sqrt(h L^3); sigma_v <= v_land / 15 gives
    L = (v_land / 15)^(2/3) / (sigma_y^2 h)^(1/3). The landing plans speeds of v_land: a scatter
    of that order lands at random speeds (measured on realistic-test1 at 20 kHz, 2^12-2^14-count
    motor encoders and 0.5-3 counts of noise: docs/robustness.md, 'The envelope'); the built-ins'
    own encoders give L above ws / 500, which stays.
    """
    v = measurement_scatter(sc)
    h = 1.0 / sc.controller.sample_rate
    if not v > 0.0:
        return math.inf
    return (v_land / SPEED_SCATTER) ** (2.0 / 3.0) / (v * h) ** (1.0 / 3.0)


def _landing_kick(nom, wb: float, v: float) -> float:
    """J_l (lambda + K) m1 / (m1 + m2) v / N [N m, load side], m1 = J_m, m2 = J_l / N^2 (lambda = K = wb):
    the change of the need when a landing at relative speed v changes the tracked load speed by
    m1 / (m1 + m2) v / N (the plastic impact; with the mesh-aware law the rigid body's w = m1 / (m1 + m2))."""
    N = nom.gear_ratio
    m1 = nom.motor_inertia
    m2 = nom.load_inertia / N**2
    return nom.load_inertia * 2.0 * wb * m1 / (m1 + m2) * v / N


#: With a load encoder the flank dead band is at least this many times the need's change for the
#: observer's speed scatter, ``_landing_kick(nom, wb, sigma_v)`` (docs/hybrid-smc.md item 12)
NEED_SCATTER = 10.0


def speed_scatter(sc, lobs: float) -> float:
    """sigma_v = sigma_y sqrt(h L^3) [rad/s, motor side]: the observer's scatter of the relative speed
    (:func:`noise_bandwidth`); 0 for exact state."""
    v = measurement_scatter(sc)
    if not v > 0.0:
        return 0.0
    return math.sqrt(v / sc.controller.sample_rate * lobs**3)


def _flank_hysteresis(c, nom, wb: float, v_creep: float, tl_max: float, sigma_v: float = 0.0) -> float:
    """T_h [N m, load side]: the design key, or a quarter of the T_L bound and at least four times
    the change of the need that the velocity kick of a landing at creep speed causes
    (:func:`_landing_kick`); with a load encoder at least :data:`NEED_SCATTER` times the need's
    change for the observer's speed scatter ``sigma_v`` [rad/s, motor side]."""
    t_h = _opt(c, "flank_hysteresis")
    if t_h is None:
        t_h = max(0.25 * tl_max, 4.0 * _landing_kick(nom, wb, v_creep), NEED_SCATTER * _landing_kick(nom, wb, sigma_v))
    return float(t_h)


#: With a load encoder the contact law's torque into the flank rises by the full torque limit in at least
#: this share of the planned crossing time (docs/hybrid-smc.md item 13)
CONTACT_RAMP_SHARE = 0.25


def _load_sensed(sc) -> bool:
    """Measured feedback with a load encoder: the readings reach the load's estimate (without one the
    load is the observer's open-loop prediction, and a contact is found by its torque)."""
    return bool(sc.senses and sc.sensors.load_encoder)


def _contact_ramp(c, sc, t_c: float) -> float:
    """[s]: the design key or :data:`CONTACT_RAMP_SHARE` x the planned crossing ``t_c``, with a load
    encoder; 0 (no limit) with exact state or the motor encoder only (:func:`_load_sensed`)."""
    if not _load_sensed(sc):
        return 0.0
    r = _opt(c, "contact_ramp")
    return float(CONTACT_RAMP_SHARE * t_c if r is None else r)


def plan_start_delay(sc, step_profile, a_acc, a_b, v_creep, k_g) -> float:
    """[s] How long the first shaped level's profile waits (docs/hybrid-smc.md item 19).

    The planned crossing from the initial gap to the flank that drives the first step
    (:func:`crossing_time` over that distance), for a drive with measured feedback that starts at rest; 0
    where the reference is not a shaped step, the teeth start on that flank, or the state is exact.
    Point-to-point moves have no wait: with it (and item 18) their settling shortens (the 60 % move of
    benchmarks/moves.py 2.48 -> 1.8 s from the move's start) but the 60 % move's hf_rms rises 0.0096 ->
    0.012 N m, beyond its 0.01 target. A profile that
    starts while the motor still crosses leaves the load behind it by the crossing, and a wide gap then
    costs a second drive and coast (beta = 0.3 rad with the encoders: the first step settled 2.44 s after
    its profile came to rest). With exact state the contact law catches that lag up inside the profile
    (physical-test2's first step settles in 1.55 s, 1.74 s with the wait), so there is none.
    """
    ref, nom = sc.reference, sc.nominal
    x = sc.simulation.initial_state
    if not (step_profile and _sensed_steps(sc)) or x[1] != 0.0 or x[3] != 0.0 or not ref.values:
        return 0.0
    d = ref.values[0] - x[2]
    if d == 0.0:
        return 0.0
    sg = 1.0 if d > 0.0 else -1.0
    dist = nom.backlash - sg * (x[0] - nom.gear_ratio * x[2])
    return crossing_time(dist, a_acc, a_b, v_creep, k_g) if dist > 0.0 else 0.0


#: A point-to-point move is shaped like a step once the planned coast is this share of its transition
MOVE_COAST_SHARE = 0.1


def _shapes_moves(sc, step_profile: bool, coast: float) -> bool:
    """Whether point-to-point moves get the rest-to-rest profile with a coast (``step_profile`` on).

    A quintic move accelerates, then decelerates: the flank change in between leaves the load
    uncontrolled for one planned crossing at its peak speed. Where that is short against the move
    (drive-n10: 0.047 s against 3 s) the quintic is tracked as it is; from a tenth of the transition
    on (realistic-test1: a 0.52 s coast against 1 s moves) the move is planned accelerate / coast /
    decelerate like a step, in the move's own time where the torque allows.
    """
    ref = sc.reference
    return bool(step_profile and ref.kind == "point-to-point" and coast >= MOVE_COAST_SHARE * ref.transition)


def design_hybrid(sc) -> HybridDesign:
    """The hybrid-smc gains of a scenario, from the nominal model, the bounds,
    the torque limit, the sample rate and the ``[controller.design]`` choices.

    Parameters
    ----------
    sc : Scenario
        Its nominal model, bounds, ``controller.sample_rate`` [Hz],
        ``controller.torque_limit`` [N m] and design keys (docs/scenario.md).

    Returns
    -------
    HybridDesign

    Raises
    ------
    ValueError
        One line starting with the field that makes the design impossible: no
        sample rate or torque limit (the design is sampled-data and plans its
        accelerations from the limit), a design key outside
        its range (the registry), a zero disturbance bound d_c or d_b, or a
        combination whose design is not finite.

    Notes
    -----
    a_acc = T_lim / J_m, a_b = eta T_lim (b_bn - |Delta b_b|), K_b = 2 pi f_s / 20,
    K_g = K_b / 4, omega_b = 1 / t_c with t_c from :func:`crossing_time`
    (docs/hybrid-smc.md, "Design procedure").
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
    N, beta = nom.gear_ratio, nom.backlash
    check_design_value("gap_tolerance", c.option("gap_tolerance", 0.0))  # packed by gearplay.control.packing
    eta = float(_opt(c, "torque_margin"))
    if not 0 < eta <= 1:
        raise ValueError(f"controller.design.torque_margin: must be in (0, 1], got {eta}")

    # worst-case input gains of the bounds (fall back to half the nominal one)
    bb_min = nom.b_b - b.db_b if nom.b_b - b.db_b > 0 else 0.5 * nom.b_b
    bc_min = nom.b_c - b.db_c if nom.b_c - b.db_c > 0 else 0.5 * nom.b_c
    _check_disturbance_bounds(c, b)
    a_b = eta * tlim * bb_min
    a_acc = tlim / nom.motor_inertia
    v_land = float(_opt(c, "landing_speed") or sensed_landing_speed(sc))  # the key is > 0 when set
    v_creep = float(_opt(c, "creep_speed") or v_land / 1000.0)
    if not (0 < v_creep <= v_land):
        raise ValueError(
            f"controller.design.creep_speed: must be > 0 and <= landing_speed = {fmt_num(v_land)} rad/s (got {fmt_num(v_creep)})"
        )
    lobs, kb = _loop_rates(c, sc.senses, ws, noise_bandwidth(sc, v_land) if sc.senses else math.inf,
                           crossing=(2 * beta, a_acc, a_b, v_creep))
    kg = kb / 4.0
    t_c = crossing_time(2 * beta, a_acc, a_b, v_creep, kg)
    # with sensors the contact loop keeps the exact-state bandwidth (the slower landing lengthens the coast)
    t_w = crossing_time(2 * beta, a_acc, a_b, v_creep, ws / 80.0) if sc.senses else t_c
    wb = float(_opt(c, "bandwidth") or (1.0 / t_w if t_w > 0 else ws / 200.0))
    alpha = 1.0 - math.exp(-lobs * h)
    tl_max = b.d_b * nom.load_inertia  # |T_L| bound [N m]
    # the need's scatter from the readings, which reach it only with a load encoder (docs/hybrid-smc.md item 12)
    sv = speed_scatter(sc, lobs) if _load_sensed(sc) else 0.0
    t_h = _flank_hysteresis(c, nom, wb, v_creep, tl_max, sv)
    e_coast = _opt(c, "coast_tolerance")
    e_coast = float(0.01 * beta / N if e_coast is None else e_coast)
    t_s = 2.0 * nom.load_inertia * e_coast / (t_c * t_c) if t_c > 0 else 0.0
    coast = t_c * (COAST_MARGIN_SENSED if sc.senses else 1.0)
    step_profile = bool(_opt(c, "step_profile"))
    prev = _opt(c, "preview")
    prev = float(t_c if prev is None else prev)
    a_ref = eta * tlim * bc_min / N
    # boundary layers: inside the layer the switching term at most doubles the
    # proportional reaching gain
    phi_c = max(b.d_c / wb, 1e-12)
    phi_b = max(N * b.d_b / kb, 1e-12)
    d = HybridDesign(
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
        coast_time=coast, step_profile=step_profile, at_flank=at_flank(sc),
        move_profile=_shapes_moves(sc, step_profile, coast),
        contact_ramp=_contact_ramp(c, sc, t_c),
        startup=plan_startup(sc, float(_opt(c, "startup_share")), a_ref, t_c),
        rest_bands=rest_bands(beta, N, float(_opt(c, "rest_tolerance"))),
        start_delay=plan_start_delay(sc, step_profile, a_acc, a_b, v_creep, kg),
        coast_damping=nom.load_damping / nom.load_inertia,
        coast_friction=nom.load_coulomb / nom.load_inertia,
        # the estimator's safety clamp: twice the range the bounds allow
        motor_inertia_range=(0.5 / (nom.b_b + b.db_b), 2.0 / bb_min),
        contact_margin=0.025 * tl_max,
        load_torque_bound=tl_max, twist_observer=bool(_opt(c, "twist_observer")),
    )
    check_finite_design(d, "hybrid-smc", "controller")
    given = _opt(c, "flank_hysteresis") is not None
    d = mesh_terms(d, nom, _opt(c, "mesh_damping"), hysteresis_given=given)
    mode = mesh_mode(nom)  # a frictionless load's flank decision and the coast's push (docs/hybrid-smc.md items 24, 26)
    tau, ring, t_h = free_decision(sc.senses, nom.load_coulomb, d.flank_hysteresis, t_c, mode, given)
    p_h = coast_push(sc, mode is not None, d.torque, _opt(c, "coast_push"))
    return replace(d, free_decision=(tau, ring), flank_hysteresis=t_h, coast_push_accel=nom.gear_ratio * p_h / nom.load_inertia)


#: default target damping ratio of the mesh mode under the mesh-aware contact law
MESH_DAMPING = 0.5
#: the mesh-aware law's flank dead band in units of the need's jump at a landing (:func:`mesh_terms`)
MESH_KICKS = 4.0


def rigid_law_mesh_damping(d: HybridDesign, nom) -> tuple:
    """(zeta_n, zeta_eff): the mesh mode's own damping ratio and what the rigid contact law leaves of it.

    Inside its boundary layer (the switching term adds K s) the rigid law feeds the load speed back
    with k_v = J N (lambda + 2 K) = 3 J N omega_b [N m s/rad]; the load's share of the mesh twist
    speed, omega_l = omega_c - (mu / J_l) q', turns that into positive feedback of q' through the
    motor: zeta_eff = zeta_n - k_v mu / (2 J_l N J_m omega_n) (docs/hybrid-smc.md, 'Elastic mesh';
    tests/control/test_hybrid_design.py checks it against the eigenvalues of the linear loop). (0, 0)
    for rigid teeth.
    """
    mode = mesh_mode(nom)
    if mode is None:
        return 0.0, 0.0
    mu, wn, zeta_n = mode
    N = nom.gear_ratio
    kv = 3.0 * (nom.motor_inertia + nom.load_inertia / N**2) * N * d.bandwidth
    return zeta_n, zeta_n - kv * mu / (2.0 * nom.load_inertia * N * nom.motor_inertia * wn)


def mesh_mode(nom):
    """(mu [kg m^2], omega_n [rad/s], zeta_n) of the nominal mesh mode in contact, load side:
    mu = N^2 J_m J_l / (N^2 J_m + J_l), omega_n = sqrt(k / mu), zeta_n = c / (2 sqrt(k mu)); None for
    rigid teeth (k = 0, as packed into K_KMESH) or a mesh too soft or too stiff to have a mode in
    floating point."""
    k = nom.mesh_stiffness
    if not (k > 0 and math.isfinite(k)):
        return None
    m1 = nom.gear_ratio * nom.gear_ratio * nom.motor_inertia
    mu = m1 * nom.load_inertia / (m1 + nom.load_inertia)
    wn = math.sqrt(k / mu)
    sq = math.sqrt(k * mu)
    if not (wn > 0 and sq > 0 and math.isfinite(wn) and math.isfinite(sq)):
        return None
    return mu, wn, nom.mesh_damping / (2.0 * sq)


def mesh_terms(d: HybridDesign, nom, zeta_target, hysteresis_given: bool = False) -> HybridDesign:
    """The design with the contact law's mesh terms for an elastic nominal model (unchanged if rigid,
    or if ``zeta_target`` is 0, or if it is None and the rigid law leaves the mesh mode stable:
    :func:`rigid_law_mesh_damping`), and its flank dead band widened to cover them (unless
    ``hysteresis_given``: the design key set).

    Notes
    -----
    In contact, with q = theta_m / N - theta_l the load-side mesh deflection, mu = N^2 J_m J_l /
    (N^2 J_m + J_l) and w = N^2 J_m / (N^2 J_m + J_l), the rigid-body (centre-of-mass) motion
    theta_c = theta_l + w (q - sigma beta / N) obeys the rigid model exactly (the mesh force is
    internal), while the mesh mode obeys::

        mu q'' + (c + mu g_v / J_m) q' + k (q - sigma beta / N) = mu u_ad / (N J_m) + ...

    The contact law therefore tracks theta_c, not theta_l (a load-position loop closed through the
    mesh feeds the load's share of q' back and removes the mesh's own damping: the limit cycle of
    docs/robustness.md, 'Resonant drives'), and adds u_ad = -g_v (omega_m - N omega_l) with
    g_v = 2 (zeta_t - zeta_n) omega_n J_m, omega_n = sqrt(k / mu), zeta_n = c / (2 sqrt(k mu)): the
    mesh mode gets the damping ratio zeta_t (Szabat & Orlowska-Kowalska 2007: two-mass state
    feedback of the shaft twist speed), at most 0.5 J_m / h (sampled-data bound). In the gap the
    mesh does not exist and neither term acts.

    The rigid-body error makes the need jump where the mode changes: landing at relative speed v,
    the tracked speed changes by w v / N, the need by J_l (lambda + K) w v / N. At the landing speed
    (elastic-drive-n10: 0.013 N m, against a dead band of 0.0175) a need near zero then picks the other
    flank just after each landing, so the dead band T_h is at least MESH_KICKS times that jump.
    """
    mode = mesh_mode(nom)
    if mode is None:
        return d
    if zeta_target is None:
        zn, zeff = rigid_law_mesh_damping(d, nom)
        zeta_target = MESH_DAMPING if zeff < 0.0 else 0.0
    zeta_target = float(zeta_target)
    if zeta_target == 0.0:
        return d
    _, wn, zeta_n = mode
    m1 = nom.gear_ratio * nom.gear_ratio * nom.motor_inertia
    g = 2.0 * max(zeta_target - zeta_n, 0.0) * wn * nom.motor_inertia
    # sampled: the damping torque held over a sample removes g h / J_m of the twist speed; keep it
    # below half of it (a stiff mesh at a slow rate would otherwise be over-corrected every sample)
    g = min(g, 0.5 * nom.motor_inertia / d.sample_period)
    w = m1 / (m1 + nom.load_inertia)
    t_h = d.flank_hysteresis
    if not hysteresis_given:
        t_h = max(t_h, MESH_KICKS * _landing_kick(nom, d.bandwidth, d.landing_speed))
    return replace(d, mesh_weight=w, mesh_damping_gain=g, flank_hysteresis=t_h)


