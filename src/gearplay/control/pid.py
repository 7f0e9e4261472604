"""The industrial baseline: cascade position P / speed PI with anti-windup.

Outer loop (load position, proportional, with speed feed-forward)::

    omega_l* = v3r + K_p (x3r - theta_l)

Inner loop (motor speed PI, reference N x load speed command)::

    e_v = N omega_l* - omega_m,   T_m = K_v e_v + I,   I' = K_i e_v

Anti-windup by clamping (conditional integration): the integrator is frozen
on the samples where the engine saturated the torque, and |I| <= T_lim. The
integrator lives in CS and is updated in ``post_sample`` from the *applied*
torque: unsaturated, e_v = (T_m - I)/K_v exactly, so the speed error need not
be recomputed there (post_sample has no access to the reference).

Tuning rule (docs/hybrid-smc.md, section "Baseline"), from the same nominal
parameters as hybrid-smc:

* inner loop: pole placement on the rigid model J s^2 + (B + K_v) s + K_i
  with a double pole at omega_v:  K_v = 2 J omega_v - B,  K_i = J omega_v^2;
  omega_v = min(2 pi f_s / 100, 4 / t_gap): at most a 100 Hz speed loop at
  10 kHz (the ZOH and one-sample delay then cost omega_v h = 3.6 degrees of
  phase), and not faster than the motor can cross the play, t_gap =
  2 sqrt(2 beta J_m / T_lim) being the minimum time to traverse 2 beta under
  the torque limit (a faster loop slams across the gap at full torque on
  every sign change of the load error);
* outer loop a factor ``position_factor`` (default 10) below:
  K_p = omega_v / position_factor [1/s];
* the reference: velocity feed-forward of the (shaped) load reference; step
  references go through the same torque-feasible rest-to-rest profile
  generator as hybrid-smc (same acceleration a_ref, no coast phase) unless
  ``step_profile = false``. A raw step into a saturated cascade overshoots by
  far more than its settling specification, which is not how a servo is
  operated.

Design keys (``[controller.design]``): see :data:`DESIGN_DEFAULTS`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from gearplay._jit import njit
from gearplay.control.profile import shaped_reference
from gearplay.control.registry import CONTROLLERS
from gearplay.layout import CL, CM, CSL, K_LIMIT, K_N, LOG_S, LOG_X1D, PR_AREF, PR_CDAMP, PR_H, PR_PROFILE, PR_TC

# C: the kind's block; the step-profile slots PR_* are shared with hybrid-smc (the same reference generator)
Q_KP, Q_KV, Q_KI, Q_BC = CL.block("pid", "K_p K_v K_i backlash_compensation", uses=("profile",))  # [1/s], [N m s/rad], [N m/rad], [rad]
# CS: the integrator [N m]
(S_I, S_DIR) = CSL.block("pid", "integral direction")

DESIGN_DEFAULTS = CONTROLLERS["pid"].defaults()  # the design keys, their types and defaults: the registry


@dataclass(frozen=True)
class PIDDesign:
    speed_bandwidth: float  # omega_v [rad/s]
    K_v: float  # [N m s/rad]
    K_i: float  # [N m/rad]
    K_p: float  # [1/s]
    a_ref: float  # step profile acceleration [rad/s^2, load side]
    step_profile: bool
    sample_period: float

    def as_dict(self) -> dict:
        return asdict(self)


def _opt(c, key):
    v = c.option(key, None)
    return DESIGN_DEFAULTS[key] if v is None else v


def design_pid(sc) -> PIDDesign:
    """Cascade gains from the nominal rigid model and the sample rate.

    Parameters
    ----------
    sc : Scenario
        Its nominal model (J, B of eq 5), ``controller.sample_rate`` [Hz],
        ``controller.torque_limit`` [N m] and ``[controller.design]`` keys.

    Returns
    -------
    PIDDesign

    Raises
    ------
    ValueError
        One line naming the field that makes the design impossible.

    Notes
    -----
    Double pole at omega_v of J s^2 + (B + K_v) s + K_i: K_v = 2 J omega_v - B,
    K_i = J omega_v^2; K_p = omega_v / position_factor; omega_v defaults to
    min(2 pi f_s / 100, 4 / t_gap), t_gap = 2 sqrt(2 beta J_m / T_lim).
    """
    from gearplay.control.hybrid_design import check_finite_design, design_option
    from gearplay.model.config import resolved_bounds
    from gearplay.textio import fmt_num

    c = sc.controller
    nom = sc.nominal
    if not c.sample_rate or c.sample_rate <= 0:
        raise ValueError("controller.sample_rate: pid is a sampled-data design, needs sample_rate > 0")
    h = 1.0 / c.sample_rate
    wv = design_option(c, "speed_bandwidth", DESIGN_DEFAULTS)
    if wv is None:
        wv = 2 * math.pi * c.sample_rate / 100.0
        if c.torque_limit is not None and math.isfinite(c.torque_limit) and nom.backlash > 0:
            # not faster than the motor can cross the play: t_gap = 2 sqrt(2 beta / a_max)
            # is the minimum time to traverse 2 beta with a_max = T_lim / J_m
            t_gap = 2.0 * math.sqrt(2.0 * nom.backlash * nom.motor_inertia / c.torque_limit)
            wv = min(wv, 4.0 / t_gap)
    wv = float(wv)
    pf = float(design_option(c, "position_factor", DESIGN_DEFAULTS))
    if pf <= 1:
        raise ValueError(f"controller.design.position_factor: must be > 1, got {pf}")
    kv = 2.0 * nom.J * wv - nom.B
    if not kv > 0:
        raise ValueError(
            f"controller.design.speed_bandwidth: pid's speed gain K_v = 2 J omega_v - B must be > 0 "
            f"(omega_v = {fmt_num(wv)} rad/s, B / (2 J) = {fmt_num(nom.B / (2.0 * nom.J))} rad/s): raise speed_bandwidth"
        )
    ki = nom.J * wv * wv
    kp = wv / pf
    eta = float(design_option(c, "torque_margin", DESIGN_DEFAULTS))
    b = resolved_bounds(sc)
    bc_min = nom.b_c - b.db_c
    if bc_min <= 0:
        bc_min = 0.5 * nom.b_c
    prof = bool(_opt(c, "step_profile")) and sc.reference.kind == "steps"
    a_ref = 0.0
    if prof:
        from gearplay.control.hybrid_design import design_torque

        a_ref = eta * design_torque(c, "pid (step_profile)") * bc_min / nom.gear_ratio
    d = PIDDesign(wv, kv, ki, kp, a_ref, prof, h)
    check_finite_design(d, "pid", "controller")
    return d


def pack_pid(sc, C, CS) -> None:
    d = design_pid(sc)
    C[Q_KP] = d.K_p
    C[Q_KV] = d.K_v
    C[Q_KI] = d.K_i
    C[Q_BC] = float(_opt(sc.controller, "backlash_compensation"))
    C[PR_H] = d.sample_period
    C[PR_PROFILE] = 1.0 if d.step_profile else 0.0
    C[PR_AREF] = d.a_ref
    C[PR_TC] = 0.0
    C[PR_CDAMP] = 0.0
    CS[:] = 0.0


@njit
def pid_supervise(C, CS, t, x):
    return CM  # one law


@njit
def pid_law(C, CS, t, x, cmode, R, RT, RV):
    """(u, e_v, x1d, x3d): torque before the limit and the speed error.

    With ``backlash_compensation`` b > 0 the fed-back load angle is shifted by the reversal offset,
    theta_l - dir b / N, dir = the sign of the reference speed (the last non-zero one): the load
    angle of a motor-encoder feedback (theta_m / N) leads the load by b / N on the driving flank.
    """
    N = C[K_N]
    x3r, v3r, a3r, x3d = shaped_reference(C, R, RT, RV, t)
    th = x[2]
    if C[Q_BC] > 0.0:
        if v3r != 0.0:
            CS[S_DIR] = 1.0 if v3r > 0.0 else -1.0
        th = th - CS[S_DIR] * C[Q_BC] / N
    wl = v3r + C[Q_KP] * (x3r - th)
    ev = N * wl - x[1]
    u = C[Q_KV] * ev + CS[S_I]
    return u, ev, N * x3r, x3d


@njit
def pid_post_sample(C, CS, t, x, u, cmode):
    lim = C[K_LIMIT]
    if abs(u) < lim * (1.0 - 1e-12):
        ev = (u - CS[S_I]) / C[Q_KV]
        i = CS[S_I] + C[Q_KI] * C[PR_H] * ev
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        CS[S_I] = i


# the spec's parts (gearplay.control.registry)
pack = pack_pid


def describe(sc) -> list:
    """The cascade's gains in one line (``gearplay compare``)."""
    d = design_pid(sc)
    return [f"omega_v = {d.speed_bandwidth:.4g} rad/s, K_v = {d.K_v:.4g} N m s/rad, K_i = {d.K_i:.4g} N m/rad, "
            f"K_p = {d.K_p:.4g} 1/s" + (f", step profile a_ref = {d.a_ref:.4g} rad/s^2" if d.step_profile else "")]


supervise = pid_supervise
post_sample = pid_post_sample


@njit
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    """:func:`pid_law`; logs the speed error (column ``sliding``) and the motor reference."""
    u, ev, x1d, _ = pid_law(C, CS, t, y, cmode, R, RT, RV)
    LOG[LOG_S] = ev
    LOG[LOG_X1D] = x1d
    return u
