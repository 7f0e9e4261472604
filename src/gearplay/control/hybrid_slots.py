"""The packed layout of hybrid-smc: its block of C (``H_*``), its discrete state CS (``S_*``), and
:func:`pack_hybrid`, which fills both from :func:`~gearplay.control.hybrid_design.design_hybrid`.

The kernels (:mod:`gearplay.control.hybrid_smc`) compile these slot numbers in as constants.
"""

from __future__ import annotations

import math

from gearplay.control.hybrid_design import design_hybrid
from gearplay.layout import CL, CSL, LOG_SIZE, PR_AREF, PR_CDAMP, PR_CFRIC, PR_CPUSH, PR_D0, PR_H, PR_PROFILE, PR_SUA, PR_SUD, PR_SUTMAX, PR_SUV0, PR_SUX0, PR_TC

# --- C: the kind's block (after the header K_* and the shared step-profile block PR_*) ----
(
    H_WB,  # contact bandwidth omega_b = lambda = K [1/s]
    H_PHIC,  # contact boundary layer [rad/s, motor side]
    H_KB,  # backlash reaching gain K_b [1/s]
    H_KG,  # slope of the braking curve at the flank K_g [1/s]
    H_AB,  # landing deceleration a_b [rad/s^2, motor side]
    H_VMAX,  # landing speed limit [rad/s, motor side]
    H_VMIN,  # creep speed [rad/s, motor side]
    H_PHIB,  # backlash boundary layer [rad/s]
    H_ALPHA,  # observer filter coefficient 1 - exp(-L h)
    H_TH,  # flank hysteresis [N m, load side]
    H_TS,  # "small need" threshold for the preview [N m]
    H_TP,  # preview time [s]
    H_AACC,  # nominal full-torque motor acceleration T_lim / J_m [rad/s^2]
    H_JLO,  # smallest motor inertia of the bounds [kg m^2]
    H_JHI,  # largest motor inertia of the bounds [kg m^2]
    H_PJ,  # prior variance of the motor-inertia error [(kg m^2)^2]
    H_PB,  # prior variance of the motor-damping error [(N m s)^2]
    H_RLS,  # measurement variance of the estimator [(N m)^2]
    H_MARGIN,  # contact-keeping gear torque of the clamp [N m, load side]
    H_TLIM,  # planned torque limit, enforced inside the law [N m]
    H_TLMAX,  # |T_L| bound of the uncertainty bounds [N m]
    H_MW,  # mesh weight w = N^2 J_m / (N^2 J_m + J_l) of an elastic nominal mesh; 0: rigid
    H_GAD,  # active mesh damping g_v [N m s/rad, motor-side relative speed]
    H_FCM,  # nominal motor Coulomb friction F_c,m [N m] (exact-state path; the observer has its own)
    H_RAMP,  # largest rise per sample of the contact law's torque into the flank [N m]; 0: none (exact state)
    H_REST,  # the rest band [rad, motor side] (hybrid_plans.rest_bands)
    H_HOLD,  # the hold band [rad, motor side]
    H_ATF,  # sensed steps: within this of its flank the motor is at it, not heading away [rad, motor side]; 0: none
    H_NF,  # a frictionless load's flank decision: filter coefficient 1 - exp(-h / tau) of its T_L_hat; 0: off
    H_RING,  # ... and its hold after each landing the observer reports [s] (hybrid_plans.free_decision)
    H_FMO,  # 1: the observer's contact T_L_hat leaves the motor's Coulomb friction to the law (:func:`observes_twist`)
) = CL.block("hybrid-smc", "wb phic kb kg a_b v_max v_min phib alpha t_h t_s t_p a_acc J_lo J_hi P_J P_B r_ls "
                           "margin t_lim tl_max mesh_w g_ad F_cm ramp rest hold at_flank nf ring fm_obs",
             uses=("nominal", "profile"))

# --- CS: the kind's discrete state ---------------------------------------------------------
(S_TL, S_DM, S_WM, S_WL, S_U, S_ON, S_INIT, S_LAST, S_VR, S_DPREV, S_TJ, S_TB, S_P11, S_P12, S_P22, S_HEAD,
 S_GAP, S_TF, S_P13, S_P23, S_P33,
 S_SUT,  # the start-up catch-up's start t_c [s]; -1: waiting for the first contact, -2: none (or over)
 S_SUE, S_SUED, S_SUUP,  # its lag E, speed difference Edot at t_c, overspeed u_p [rad, rad/s] (control.profile)
 S_RT,  # since when the load has stood still (N |omega_l| <= v_land at every sample) [s]; -1: it moves
 S_LDIR,  # the direction the load last moved in (sign omega_l while N |omega_l| > v_land); 0: not yet
 S_TLD,  # with C[H_NF] > 0: the flank decision's T_L_hat (low-passed, held after a landing) [N m]
 S_TLAND,  # ... the time of the observer's last landing [s]
 S_SIGP,  # ... the flank the law wanted at the last sample (post_sample commits its LOG_FLANK); 0: none
 ) = CSL.block("hybrid-smc", "T_L d_m w_m w_l u on init last v_r d_prev t_j t_b P11 P12 P22 "
               "head gap t_f P13 P23 P33 su_t su_e su_ed su_up rest_t l_dir tl_dec t_land sig_prev")

# --- LOG: the slot of the law's record that post_sample reads: the last one, after any signals of the spec's own
# (the registry's hybrid-smc entry may declare at most LOG_FLANK - LOG_EXTRA of them; tests/control/test_hybrid_free.py)
LOG_FLANK = LOG_SIZE - 1  # the flank (+-1) the law wants at this sample


def pack_hybrid(sc, C, CS) -> None:
    """Fill the hybrid-smc slots of C and its initial discrete state CS."""
    d = design_hybrid(sc)
    C[H_WB] = d.bandwidth
    C[H_PHIC] = d.boundary_layer
    C[H_KB] = d.gap_bandwidth
    C[H_KG] = d.curve_slope
    C[H_AB] = d.a_b
    C[H_VMAX] = d.landing_speed
    C[H_VMIN] = d.creep_speed
    C[H_PHIB] = d.gap_boundary_layer
    C[H_ALPHA] = d.observer_alpha
    C[H_TH] = d.flank_hysteresis
    C[H_TS] = d.small_need
    C[H_TP] = d.preview
    C[PR_AREF] = d.a_ref
    C[PR_TC] = d.coast_time
    C[PR_H] = d.sample_period
    C[PR_PROFILE] = 2.0 if d.move_profile else (1.0 if d.step_profile else 0.0)
    C[PR_CDAMP] = d.coast_damping
    C[PR_CFRIC] = d.coast_friction
    C[PR_CPUSH] = d.coast_push_accel
    C[PR_SUV0], C[PR_SUX0], C[PR_SUA], C[PR_SUD], C[PR_SUTMAX] = d.startup
    C[PR_D0] = d.start_delay
    C[H_REST], C[H_HOLD] = d.rest_bands
    C[H_ATF] = d.at_flank
    tau, C[H_RING] = d.free_decision
    C[H_NF] = -math.expm1(-d.sample_period / tau) if tau > 0.0 else 0.0
    C[H_AACC] = d.a_acc
    C[H_MARGIN] = d.contact_margin
    C[H_RAMP] = d.torque * d.sample_period / d.contact_ramp if d.contact_ramp > 0.0 else 0.0
    C[H_TLIM] = d.torque
    C[H_TLMAX] = d.load_torque_bound
    C[H_MW] = d.mesh_weight
    C[H_GAD] = d.mesh_damping_gain
    C[H_JLO] = d.motor_inertia_range[0]
    C[H_JHI] = d.motor_inertia_range[1]
    nom = sc.nominal
    C[H_PJ] = (0.5 * (d.motor_inertia_range[1] - d.motor_inertia_range[0])) ** 2
    C[H_PB] = (0.5 * nom.motor_damping) ** 2
    C[H_RLS] = (1e-3 * d.torque) ** 2
    C[H_FCM] = nom.motor_coulomb
    C[H_FMO] = 1.0 if observes_twist(sc, d) else 0.0
    CS[:] = 0.0
    CS[S_P11] = C[H_PJ]
    CS[S_P22] = C[H_PB]
    CS[S_P33] = (0.5 * nom.motor_coulomb) ** 2  # no friction in the model: none identified
    CS[S_SUT] = -1.0 if d.startup[0] != 0.0 else -2.0
    CS[S_RT] = -1.0
    CS[S_TLAND] = -1e300


def observes_twist(sc, d) -> bool:
    """True where the observer runs its mesh-twist model in contact (the design key ``twist_observer``, with
    ``[sensors]``, a load encoder and the mesh-aware contact law's active damping on:
    :func:`gearplay.control.observer.twist_gains`); its contact T_L_hat then leaves the motor's nominal Coulomb
    friction to the law, as the exact-state path does (docs/hybrid-smc.md items 11 and 27)."""
    s = sc.sensors
    return d.twist_observer and s is not None and bool(s.load_encoder) and d.mesh_damping_gain > 0.0
