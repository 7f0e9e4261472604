"""hybrid-smc's mode-aware observer: speeds, disturbances, the contact flank (and the load) from encoders.

The estimator of hybrid-smc in a ``[sensors]`` run (:mod:`gearplay.control.estimators`). It runs
the controller's nominal model (J_m, J_l, B_m, B_l, N, beta; the mesh stiffness k if the nominal
contact is elastic; the nominal load Coulomb level F_l) in the mode it believes the drive is in,
and reports that mode with the estimate (``XH_MODE``), which the controller's supervisor then uses.

Models (per sample h, the motor torque T averaged over the sample from the command and the
nominal actuator lag tau_a: T_bar = u + (T_0 - u)(1 - e) tau_a / h, T_1 = u + (T_0 - u) e,
e = exp(-h / tau_a); T_bar = T_1 = u without a lag). Each body is a double integrator with a
constant lumped disturbance w [N m] (everything the model leaves out: friction, T_L, model
errors)::

    a = (T - B omega + w) / J,  theta+ = theta + h omega + h^2 a / 2,  omega+ = omega + h a,  w+ = w

* **gap** (mode 0): the free motor (J_m, B_m, input T_bar; w_m) and the free load (J_l, B_l,
  no input; w_l), each corrected by its own encoder. Without a load encoder the load is
  predicted open loop: w_l = -sign(omega_l) F_l - T_L_hat, stopping at zero speed, T_L_hat the
  slow part (filtered at omega_o / 50) of the pair's disturbance in contact, clamped to the bounds'
  |T_L| bound;
* **contact** on flank sigma (mode +-1): the rigid pair J = J_m + J_l / N^2, B = B_m + B_l / N^2,
  input T_bar, disturbance w_p (motor side), corrected by the motor encoder; the load is slaved,
  theta_l = (theta_m - sigma beta) / N - o, omega_l = omega_m / N, where o is the load-side
  offset: with a load encoder a first-order filter of the measured (y_m - sigma beta) / N - y_l,
  without one the nominal deflection sigma max(0, sigma T_g) / k of the predicted gear torque.

* **contact with the mesh-aware law, opt-in** (design key ``twist_observer``, a load encoder and the law's active damping on:
  :func:`gearplay.control.hybrid_slots.observes_twist`; docs/hybrid-smc.md item 27): the pair's
  state is the rigid body's (theta_c, the centre of mass, motor side), corrected by the motor reading
  less its share of the deflection, y_m - N (1 - w) q_hat; the deflection q = (theta_m - sigma beta) / N
  - theta_l obeys the mesh mode about the rest point of the pair's gear torque T_g,
  q'' = omega_n^2 (T_g / k + b - q) - 2 zeta_n omega_n q' (b a constant bias), sampled exactly and
  corrected by the measured deflection at 2 omega_n (:func:`twist_gains`). The bodies are reported
  at theta_m / N = theta_c + sigma beta / N + (1 - w) q and theta_l = theta_c - w q, so the law's
  omega_m - N omega_l is N q' (zero with the slaved load: no active damping). The teeth part where
  sigma q_hat < -tol / N (the rigid pair's T_g turns at the first sample of a flank change while the
  mesh is still loaded), and the contact's T_L_hat leaves the motor's nominal Coulomb friction
  (F_c,m sat(omega_m / v_land)) to the law, as the exact-state path does (item 11): the free load then
  inherits N (w_p + F_c,m sat), the free motor -F_c,m sat.

Correction (current-estimator form): with e = y - theta_hat, (theta, omega, w) += (L1, L2, L3) e;
the gains place the three eigenvalues of (I - L C) A at exp(-omega_o h) (Ackermann), omega_o the
``observer_bandwidth`` of each model.

Mode changes:

* gap -> contact on sigma = sign(delta), delta = theta_m - N theta_l: with a load encoder when
  sigma delta >= beta, or sigma delta >= beta - tol (tol: one count of each encoder, motor side)
  and the motor feels the mesh (sigma w_m < -w_thr, below); without one
  when the motor feels the mesh -- the sudden deceleration at engagement, sigma w_m < -w_thr
  (w_thr = 2 F_m,s + 0.1 % of the torque limit, above the motor's own friction; with a load
  encoder plus k_J T_env: k_J = Delta b_b / b_b the bounds' relative error of 1/J_m and T_env the
  drive torque |T_bar - B_m omega_m| with a peak hold decaying at exp(-omega_o h / 3) per sample (about
  as slowly as the estimate forgets a step of its disturbance), what
  the free motor's inertia error can show in w_m) while the predicted
  gap is within the prediction's uncertainty m_u of the flank -- or when the predicted gap passes
  the flank by m_u. The pair takes the plastic-impact speed (J_m omega_m + J_l omega_l / N) / J
  (motor only, contact seen by its torque: the motor's estimate, which has followed the engaged pair
  since the engagement while the open-loop load estimate has not).
* **motor only: the inertia identified.** In the gap the free motor's disturbance estimate holds
  w_m = kappa T_d + (1 + kappa) f_m, kappa = J_m,model / J_m - 1 the error of its input gain,
  T_d = T_bar - B_m omega_m, f_m its friction: at full torque kappa T_d reaches the mesh's own
  signature (J_l / N^2 / J x T = 0.34 T on realistic-test1) for a 20 % lighter motor. Two shadows of
  the free-motor observer (its error dynamics, driven by T_d and by the nominal friction
  -F_m,c sign(omega_m), restarted with the free motor) give what the estimate holds of each, G(T_d) and
  G(f_m); the residual r = w_m - kappa_hat G(T_d) - G(f_m) is the contact test's torque
  (|r| > w_thr + (u_kappa + k_res) T_env, flank -sign(r)), and on every free-motor sample with
  |G(T_d)| >= 0.25 T_lim a normalised LMS step kappa_hat += mu r / G(T_d) (mu = omega_o h / 2, kappa_hat
  within the bounds' +-Delta b_b / b_b) identifies kappa, while its uncertainty u_kappa, the bounds'
  Delta b_b / b_b at the start, shrinks by (1 - mu) per such sample to a floor of 0.02
  (k_res = 0.05: actuator and friction model errors).
* contact -> gap: when the predicted gear torque T_g = J_l a_m / N + B_l omega_m / N - N w_p
  turns against the flank (sigma T_g < 0; teeth cannot pull), or with a load encoder when the
  measured gap leaves the flank by 2 tol. Motor only with an elastic nominal mesh the mesh then
  unloads (:func:`_unload`): the free bodies carry its gear torque sigma k q(t) until it is gone
  (docs/hybrid-smc.md item 25).

Delay: the estimate is kept at the time of the reading used (sample k - d) and predicted forward
over the d samples since with the stored commands (mode changes by the gear torque included).

Reporting: in the gap the controller is told a distance to the nearer flank that is smaller by
m_u = 2 tol (two counts), and never below eps = 2 v_max h: the landing law arrives at the creep
speed before the uncertain flank and the contact law only takes over once the observer has seen
the contact. (A margin growing with the time in the gap, for the open-loop load of the motor-only
case, was tried: it made the landings worse.)
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.control.estimators import centred
from gearplay.layout import (
    ESL,
    K_BETA,
    K_BLD,
    K_BM,
    K_JL,
    K_JM,
    K_KMESH,
    K_N,
    SN_DELAY,
    SN_H,
    SN_LAG,
    SN_LOADENC,
    SN_QL,
    SN_QM,
    XH_DM,
    XH_MODE,
    XH_THL,
    XH_THM,
    XH_TL,
    XH_WL,
    XH_WM,
)

(O_LM1, O_LM2, O_LM3,  # free-motor observer gains
 O_LL1, O_LL2, O_LL3,  # free-load observer gains
 O_LP1, O_LP2, O_LP3,  # rigid-pair observer gains
 O_AO,  # offset filter coefficient (contact, load encoder)
 O_TOL,  # gap tolerance [rad, motor side]
 O_WTHR,  # motor-side contact threshold [N m]
 O_MU0,  # reporting margin at the opening of the gap [rad, motor side]
 O_EPS,  # smallest reported distance to a flank [rad]
 O_FCL,  # nominal load Coulomb friction [N m]
 O_FSL,  # nominal load breakaway friction [N m]
 O_TLMAX,  # the bounds' |T_L| bound [N m]
 O_ASLOW,  # filter coefficient of the external-torque estimate (motor only)
 O_KJ,  # relative uncertainty of the motor's input gain (the bounds' Delta b_b / b_b)
 O_DENV,  # per-sample decay of the drive-torque envelope, exp(-omega_o h / 3)
 O_MUK,  # per-sample gain of the motor's inertia identification (motor only)
 O_GMIN,  # smallest |G(T_d)| [N m] a sample needs to inform the identification
 O_KRES,  # what the contact test allows beyond the identification's uncertainty [x T_env]
 O_KMIN,  # the identification's uncertainty floor [relative]
 O_FCM,  # nominal motor Coulomb friction [N m]
 O_AMESH,  # motor only, elastic nominal mesh: filter coefficient 1 - exp(-omega_n h) of the mesh's gear torque; 0: none
 O_WN,  # ... its omega_n = sqrt(k / mu) [rad/s] (hybrid_design.mesh_mode)
 O_TW,  # load encoder, mesh-aware contact law: 1 - w = J_l / (N^2 J_m + J_l), the twist's share of the motor; 0: no twist observer
 O_T11, O_T12, O_T21, O_T22, O_TG1, O_TG2,  # ... its sampled mesh mode: Phi (2 x 2) and Gamma of the deflection and its speed
 O_TL1, O_TL2, O_TL3,  # ... its gains (deflection, speed, bias)
 O_VFM,  # ... and the speed [rad/s] below which the motor friction it leaves to the law fades out (the landing speed)
 O_ELAG,  # the current loop's exp(-h / lag) (0 without a lag), computed once, as :func:`_torque` computed it per sample
 O_JP, O_BP,  # the rigid pair's nominal J_m + J_l / N^2 [kg m^2] and B_m + B_l / N^2 [N m s/rad] (:func:`_gear_torque`)
 # state at the base time (the reading's)
 B_THM, B_WM, B_WMD, B_THL, B_WL, B_WLD, B_WP, B_MODE, B_TM, B_OFF, B_INIT, B_TLH, B_TENV,
 B_TGS,  # (O_AMESH > 0) the gear torque the mesh carries in contact: the pair's, low-passed at omega_n [N m]
 B_UT, B_UTS, B_UA, B_UB, B_USIG,  # ... an unloading under way: time since it began, its length t_s [s], q0 - q1, q1
                                  # [rad, load side] and the flank it leaves (:func:`_unload`)
 B_TQ, B_TQD, B_TQB,  # (O_TW > 0) in contact: the mesh deflection q [rad, load side], its speed, the bias of its rest point
 *_SAVED,  # a copy of the base state B_THM .. B_TQB while the delay is bridged
 I_KAP, I_KU,  # identified kappa = J_m,model / J_m - 1 and its uncertainty (motor only; base time only)
 I_ST, _ST1, _ST2, _ST3,  # shadow of the free-motor observer under T_d: errors theta, omega, w; last input
 I_S0, _S01, _S02, _S03,  # the same under the nominal motor friction
 ) = ESL.block("hybrid-observer", "lm1 lm2 lm3 ll1 ll2 ll3 lp1 lp2 lp3 a_o tol w_thr mu0 eps f_cl f_sl tl_max a_slow k_j d_env "
                                  "mu_k g_min k_res k_min f_cm a_mesh w_n tw t11 t12 t21 t22 tg1 tg2 tl1 tl2 tl3 v_fm e_lag j_p b_p "
                                  "thm wm wmd thl wl wld wp mode tm off init tlh tenv tgs u_t u_ts u_a u_b u_sig tq tqd tqb "
                                  + " ".join(f"saved{i}" for i in range(22))
                                  + " kap ku st0 st1 st2 stx s00 s01 s02 s0x")
_N_BASE = B_TQB - B_THM + 1
B_SAVED = _SAVED[0]


#: Motor-only inertia identification: per-sample gain in units of omega_o h, the smallest |G(T_d)| (as a
#: share of the torque limit) a sample needs to inform it, the contact test's allowance beyond its
#: uncertainty and that uncertainty's floor (both relative to the drive torque)
ID_GAIN = 0.5
ID_MIN_TORQUE = 0.25
ID_ALLOWANCE = 0.05
ID_FLOOR = 0.02


def observer_gains(J: float, h: float, omega_o: float) -> tuple:
    """(L1, L2, L3) of the current-estimator form placing eig((I - L C) A) at exp(-omega_o h) (triple).

    A = [[1, h, h^2/(2J)], [0, 1, h/J], [0, 0, 1]], C = [1, 0, 0]: Ackermann's formula
    L = phi(A) O^-1 (0, 0, 1)^T with O = [C A; C A^2; C A^3] and phi(z) = (z - p)^3.
    """
    A = np.array([[1.0, h, h * h / (2.0 * J)], [0.0, 1.0, h / J], [0.0, 0.0, 1.0]])
    L = _ackermann(A, math.exp(-omega_o * h))
    return float(L[0]), float(L[1]), float(L[2])


def _ackermann(A, p):
    """The current-estimator gains L of a 3-state model A read in its first state, placing the eigenvalues of
    (I - L C) A at p (triple): L = phi(A) O^-1 (0, 0, 1)^T, O = [C A; C A^2; C A^3], phi(z) = (z - p)^3."""
    Cm = np.array([[1.0, 0.0, 0.0]])
    I3 = np.eye(3)
    phi = (A - p * I3) @ (A - p * I3) @ (A - p * I3)
    O = np.vstack([Cm @ A, Cm @ A @ A, Cm @ A @ A @ A])
    return phi @ np.linalg.solve(O, np.array([0.0, 0.0, 1.0]))


#: The twist observer's bandwidth in units of the nominal mesh mode's omega_n (:func:`twist_gains`)
TWIST_BANDWIDTH = 2.0


def twist_gains(mode: tuple, h: float, omega_e: float) -> tuple:
    """(Phi11, Phi12, Phi21, Phi22, Gamma1, Gamma2, L1, L2, L3) of the contact's mesh-mode observer.

    With q the load-side mesh deflection beyond the flank, the mesh mode of the engaged pair obeys
    (:func:`gearplay.control.hybrid_design.mesh_terms`, ``mode`` = (mu, omega_n, zeta_n))::

        q'' = omega_n^2 (T_g / k + b - q) - 2 zeta_n omega_n q',   b' = 0

    T_g the rigid pair's gear torque (its rest point is T_g / k) and b a constant bias (what the pair's
    lumped disturbance puts on the wrong body, the stiffness's error). Sampled exactly with T_g held
    over the sample (z = (q, q', b), z+ = Phi z + Gamma T_g / k; the column of b is Gamma's), corrected
    by the measured deflection (current-estimator form, :func:`_ackermann`) with the three eigenvalues of
    (I - L C) Phi at exp(-omega_e h).
    """
    from scipy.linalg import expm

    _, wn, zn = mode
    A = np.zeros((4, 4))  # (q, q', b, input) augmented: the input held over the sample
    A[0, 1] = 1.0
    A[1, 0] = -wn * wn
    A[1, 1] = -2.0 * zn * wn
    A[1, 2] = A[1, 3] = wn * wn
    E = expm(A * h)
    Phi = E[:3, :3]
    L = _ackermann(Phi, math.exp(-omega_e * h))
    return (float(Phi[0, 0]), float(Phi[0, 1]), float(Phi[1, 0]), float(Phi[1, 1]), float(E[0, 3]), float(E[1, 3]),
            float(L[0]), float(L[1]), float(L[2]))


#: Largest h B / J of a model the observer can run: its per-sample model advances the speed by the
#: explicit step omega+ = (1 - h B / J) omega + ..., which must stay well inside the unit circle.
MAX_DAMPING_STEP = 0.5


def check_damping(nom, h: float) -> None:
    """ValueError naming the field if a body's damping is too strong for the observer's sampled model.

    The free motor, the free load and the pair are each advanced per sample by the explicit model
    above; h B / J >= 2 makes it unstable (the estimate grows without bound), so anything above
    :data:`MAX_DAMPING_STEP` is refused with the sample rate that would do.
    """
    N = nom.gear_ratio
    J = nom.motor_inertia + nom.load_inertia / N ** 2
    B = nom.motor_damping + nom.load_damping / N ** 2
    for key, b, j in (("motor_damping", nom.motor_damping, nom.motor_inertia),
                      ("load_damping", nom.load_damping, nom.load_inertia), ("motor_damping", B, J)):
        if h * b / j > MAX_DAMPING_STEP:
            raise ValueError(f"controller.nominal.{key}: the hybrid observer ([sensors]) cannot run a body with "
                             f"h B / J = {h * b / j:.3g} > {MAX_DAMPING_STEP} (its per-sample model is explicit); "
                             f"controller.sample_rate >= {b / j / MAX_DAMPING_STEP:.4g} Hz would do")


def pack(sc, SN, ES) -> None:
    """The observer's gains and thresholds from the nominal model, the encoders and the design keys."""
    from gearplay.control.hybrid_design import MU0_TOLS, REPORT_FLOOR, design_hybrid, gap_tolerance, mesh_mode
    from gearplay.control.hybrid_slots import observes_twist

    d = design_hybrid(sc)
    nom = sc.nominal
    h = 1.0 / sc.controller.sample_rate
    N = nom.gear_ratio
    J = nom.motor_inertia + nom.load_inertia / N ** 2
    check_damping(nom, h)
    wo = d.observer_bandwidth
    ES[:] = 0.0
    ES[O_LM1], ES[O_LM2], ES[O_LM3] = observer_gains(nom.motor_inertia, h, wo)
    ES[O_LL1], ES[O_LL2], ES[O_LL3] = observer_gains(nom.load_inertia, h, wo)
    ES[O_LP1], ES[O_LP2], ES[O_LP3] = observer_gains(J, h, wo)
    ES[O_AO] = 1.0 - math.exp(-wo * h / 4.0)
    ES[O_TOL] = gap_tolerance(sc)
    ES[O_WTHR] = 2.0 * nom.motor_breakaway + 1e-3 * d.torque
    ES[O_MU0] = MU0_TOLS * ES[O_TOL]
    ES[O_EPS] = REPORT_FLOOR * d.landing_speed * h
    ES[O_FCL] = nom.load_coulomb
    ES[O_FSL] = nom.load_breakaway
    ES[O_TLMAX] = d.load_torque_bound
    ES[O_ASLOW] = 1.0 - math.exp(-wo * h / 50.0)
    from gearplay.model.config import resolved_bounds

    ES[O_KJ] = min(resolved_bounds(sc).db_b / nom.b_b, 0.9) if nom.b_b > 0 else 0.0
    ES[O_DENV] = math.exp(-wo * h / 3.0)
    ES[O_MUK] = ID_GAIN * wo * h
    ES[O_GMIN] = ID_MIN_TORQUE * d.torque
    ES[O_KRES] = ID_ALLOWANCE
    ES[O_KMIN] = ID_FLOOR
    ES[O_FCM] = nom.motor_coulomb
    ES[I_KU] = ES[O_KJ]
    lag = sc.actuator.lag if sc.actuator is not None and sc.actuator.lag is not None else 0.0  # SN[SN_LAG]
    ES[O_ELAG] = math.exp(-h / lag) if lag > 0.0 else 0.0  # h = SN[SN_H] (chain.pack_chain)
    ES[O_JP] = nom.motor_inertia + nom.load_inertia / (N * N)  # as the kernels read C[K_JM] + C[K_JL] / (N * N)
    ES[O_BP] = nom.motor_damping + nom.load_damping / (N * N)
    mode = mesh_mode(nom) if not sc.sensors.load_encoder else None
    ES[O_AMESH] = -math.expm1(-mode[1] * h) if mode is not None else 0.0
    ES[O_WN] = mode[1] if mode is not None else 0.0
    mode = mesh_mode(nom) if observes_twist(sc, d) else None
    if mode is not None:  # opt-in: the mesh-aware contact law damps the twist, observe it (docs/hybrid-smc.md item 27)
        ES[O_TW] = nom.load_inertia / (N * N * nom.motor_inertia + nom.load_inertia)
        ES[O_VFM] = d.landing_speed
        (ES[O_T11], ES[O_T12], ES[O_T21], ES[O_T22], ES[O_TG1], ES[O_TG2],
         ES[O_TL1], ES[O_TL2], ES[O_TL3]) = twist_gains(mode, h, TWIST_BANDWIDTH * mode[1])


@njit
def _coulomb(F, w):
    """The Coulomb level F [N m] signed with the speed w (0 at rest)."""
    return F if w > 0.0 else (-F if w < 0.0 else 0.0)


@njit
def _torque(SN, ES, T0, u):
    """(T_bar, T_1): the motor torque averaged over the sample and at its end, from T_0 and command u
    (the lag's e = exp(-h / lag) from ``ES[O_ELAG]``)."""
    lag = SN[SN_LAG]
    if lag <= 0.0:
        return u, u
    h = SN[SN_H]
    e = ES[O_ELAG]
    return u + (T0 - u) * (1.0 - e) * lag / h, u + (T0 - u) * e


@njit
def _gear_torque(C, ES, X, tb):
    """The pair's gear torque [N m, load side] under the mean motor torque tb (contact model; the pair's J and B
    from ``ES[O_JP]``, ``ES[O_BP]``)."""
    N = C[K_N]
    am = (tb - ES[O_BP] * X[B_WM] + X[B_WP]) / ES[O_JP]
    return C[K_JL] * am / N + C[K_BLD] * X[B_WM] / N - N * X[B_WP]


@njit
def _friction_fade(ES, w):
    """sat(w / v_land): the sign of the motor's nominal Coulomb friction ES[O_FCM] at motor speed w, faded out below
    the landing speed -- the friction the twist observer's contact T_L_hat leaves to the law (as
    hybrid_torques._motor_friction adds it back)."""
    return max(-1.0, min(1.0, w / ES[O_VFM]))


@njit
def _twist_bodies(C, ES, X, sig):
    """(theta_m, omega_m, theta_l, omega_l) of the bodies from the rigid body (the pair's state, motor side) and
    the observed twist: the motor ahead of it by (1 - w) q, the load behind by w q (ES[O_TW] = 1 - w)."""
    N = C[K_N]
    tw = ES[O_TW]
    return (X[B_THM] + N * tw * X[B_TQ], X[B_WM] + N * tw * X[B_TQD],
            (X[B_THM] - sig * C[K_BETA]) / N - (1.0 - tw) * X[B_TQ], X[B_WM] / N - (1.0 - tw) * X[B_TQD])


@njit
def _to_gap(C, ES, X):
    """Contact -> gap: the free bodies inherit the pair's state; the load-side disturbance N w_p.

    With the twist observer (ES[O_TW] = 1 - w > 0) the pair's state is the rigid body's (motor side)
    and the bodies part from it by their shares of the deflection: theta_m / N = theta_c + sigma beta / N
    + (1 - w) q, theta_l = theta_c - w q (and so the speeds)."""
    N = C[K_N]
    if ES[O_TW] > 0.0:
        X[B_THM], X[B_WM], X[B_THL], X[B_WL] = _twist_bodies(C, ES, X, X[B_MODE])
        # the pair's disturbance split as the contact's T_L_hat reads it: the motor's nominal friction on the motor
        f = ES[O_FCM] * _friction_fade(ES, X[B_WM])
        X[B_WLD] = N * (X[B_WP] + f)
        X[B_WMD] = -f
    else:
        X[B_THL] = (X[B_THM] - X[B_MODE] * C[K_BETA]) / N - X[B_OFF]
        X[B_WL] = X[B_WM] / N
        X[B_WLD] = N * X[B_WP]
        X[B_WMD] = 0.0
    X[B_MODE] = 0.0


@njit
def _unload(C, ES, X, sig, tg0, tg1):
    """Motor only, elastic nominal mesh: contact -> gap begins the mesh's unloading (O_AMESH > 0).

    The mesh carries tg0 (B_TGS: the pair's gear torque low-passed at omega_n, what the mesh can have followed)
    and the rigid pair's gear torque under the new command is tg1, against the flank sig. The deflection toward
    the flank (load side), q0 = sig tg0 / k, then swings about the new equilibrium q1 = sig tg1 / k < 0 at
    omega = sqrt(k / mu), mu = N^2 J_m J_l / (N^2 J_m + J_l): q(t) = q1 + (q0 - q1) cos(omega t) (damping
    neglected), and the teeth part at q(t_s) = 0, cos(omega t_s) = -q1 / (q0 - q1). Until then the free bodies
    of :func:`_to_gap` still feel the gear torque sig k q(t) (:func:`_unloading`). Without it the load's open-loop
    flight left the pair at the speed it had, and the motor's disturbance estimate took the mesh's reaction for an
    engagement: on realistic-test2 the unloading of a step's driving flank (0.27 N m) threw the load 4 mrad/s
    ahead of its estimate, 3.7e-3 rad (motor side) by the braking landing 0.25 s later, which met the flank at
    0.2 rad/s (docs/hybrid-smc.md item 25).
    """
    k = C[K_KMESH]
    q0 = max(0.0, sig * tg0) / k  # (the rigid pair's load, as _to_gap leaves it: no deflection)
    q1 = sig * tg1 / k
    if not q1 < 0.0 or not q0 > 0.0:
        return
    X[B_UT] = 0.0
    X[B_UTS] = math.acos(-q1 / (q0 - q1)) / ES[O_WN]
    X[B_UA] = q0 - q1
    X[B_UB] = q1
    X[B_USIG] = sig


@njit
def _unloading(C, SN, ES, X):
    """The gear torque [N m, load side] on the free load over this sample while an unloading is under way
    (:func:`_unload`; the motor takes -1/N of it): sig k q at the middle of the sample's part before t_s,
    times that part's share of the sample; 0 otherwise."""
    ts = X[B_UTS]
    t = X[B_UT]
    if not t < ts:
        return 0.0
    h = SN[SN_H]
    part = min(h, ts - t)
    X[B_UT] = t + h
    q = X[B_UB] + X[B_UA] * math.cos(ES[O_WN] * (t + 0.5 * part))
    return X[B_USIG] * C[K_KMESH] * max(q, 0.0) * part / h


@njit
def _to_contact(C, X, sig, keep_motor=False):
    """Gap -> contact on sig: plastic impact of the two estimates (``keep_motor``: the pair at the motor's
    speed estimate), the pair's disturbance w_m + w_l / N."""
    N = C[K_N]
    Jm = C[K_JM]
    Jl = C[K_JL]
    J = Jm + Jl / (N * N)
    X[B_TQ] = X[B_TQB] = 0.0
    X[B_TQD] = X[B_WM] / N - X[B_WL]  # (the twist observer's: the teeth meet at the relative speed)
    if not keep_motor:
        X[B_WM] = (Jm * X[B_WM] + Jl * X[B_WL] / N) / J
    X[B_WP] = X[B_WMD] + X[B_WLD] / N
    X[B_THL] = (X[B_THM] - sig * C[K_BETA]) / N
    X[B_WL] = X[B_WM] / N
    X[B_MODE] = sig
    X[B_OFF] = 0.0
    X[B_TGS] = 0.0
    X[B_UTS] = 0.0


@njit
def _step(C, SN, ES, X, u, has_l):
    """Propagate the estimate X (base-state slots) over one sample under command u, in its mode."""
    h = SN[SN_H]
    N = C[K_N]
    tb, t1 = _torque(SN, ES, X[B_TM], u)
    X[B_TM] = t1
    sig = X[B_MODE]
    if sig != 0.0:
        tg = _gear_torque(C, ES, X, tb)
        if ES[O_TW] > 0.0:
            # the mesh mode about the rest point of the rigid pair's gear torque; the teeth part where the
            # observed deflection does (by more than the readings resolve), not where the rigid pair would
            q = X[B_TQ]
            v = X[B_TQD]
            r = sig * max(0.0, sig * tg) / C[K_KMESH] + X[B_TQB]
            X[B_TQ] = ES[O_T11] * q + ES[O_T12] * v + ES[O_TG1] * r
            X[B_TQD] = ES[O_T21] * q + ES[O_T22] * v + ES[O_TG2] * r
            parts = sig * X[B_TQ] < -ES[O_TOL] / N
        else:
            parts = sig * tg < 0.0
        if parts:
            tg1 = _gear_torque(C, ES, X, u) if ES[O_AMESH] > 0.0 else 0.0  # (the pair's, before _to_gap frees it)
            _to_gap(C, ES, X)
            if ES[O_AMESH] > 0.0:
                _unload(C, ES, X, sig, X[B_TGS], tg1)
        else:
            X[B_TGS] += ES[O_AMESH] * (tg - X[B_TGS])
    sig = X[B_MODE]
    if sig != 0.0:
        a = (tb - ES[O_BP] * X[B_WM] + X[B_WP]) / ES[O_JP]
        X[B_THM] += h * X[B_WM] + 0.5 * h * h * a
        X[B_WM] += h * a
        return tb
    X[B_TENV] = max(abs(tb - C[K_BM] * X[B_WM]), X[B_TENV] * ES[O_DENV])
    fm = _unloading(C, SN, ES, X)  # the mesh still pushing the load while it unloads [N m, load side]
    a = (tb - C[K_BM] * X[B_WM] + X[B_WMD] - fm / N) / C[K_JM]
    X[B_THM] += h * X[B_WM] + 0.5 * h * h * a
    X[B_WM] += h * a
    wl = X[B_WL]
    wld = X[B_WLD]
    if not has_l:
        # open loop: the load's Coulomb friction against its motion and the external torque held
        ext = X[B_TLH]
        F = ES[O_FCL]
        if wl > 0.0:
            wld = -ext - F
        elif wl < 0.0:
            wld = -ext + F
        elif abs(ext) <= ES[O_FSL]:
            wld = 0.0
        else:
            wld = -ext + (F if ext > 0.0 else -F)
        X[B_WLD] = wld
    al = (-C[K_BLD] * wl + wld + fm) / C[K_JL]
    wl2 = wl + h * al
    if not has_l and wl != 0.0 and wl * wl2 < 0.0:
        wl2 = 0.0  # stopped by friction
    X[B_THL] += h * 0.5 * (wl + wl2)
    X[B_WL] = wl2
    return tb


@njit
def _shadow(C, SN, ES, X, i, x):
    """G(x): the free-motor observer's disturbance estimate when a disturbance x [N m] acts alone.

    The observer's error dynamics (slots i .. i+3: errors of theta, omega, w and the last x): the
    error of w grows by the change of x, the errors propagate through the free motor's model and the
    correction removes L e. G(x) = x - (error of w).
    """
    h = SN[SN_H]
    X[i + 2] += x - X[i + 3]
    X[i + 3] = x
    a = (-C[K_BM] * X[i + 1] + X[i + 2]) / C[K_JM]
    X[i] += h * X[i + 1] + 0.5 * h * h * a
    X[i + 1] += h * a
    e = X[i]
    X[i] -= ES[O_LM1] * e
    X[i + 1] -= ES[O_LM2] * e
    X[i + 2] -= ES[O_LM3] * e
    return x - X[i + 2]


@njit
def _shadows(C, SN, ES, X, mode0, tb, wm0):
    """(G(T_d), G(f_m)) of this sample for the motor-only contact test, or (0, 0) in contact.

    T_d = T_bar - B_m omega_m is the drive torque the free motor's model integrates (an inertia error
    kappa = J_m,model / J_m - 1 shows in its disturbance estimate as kappa G(T_d)), f_m = -F_m,c
    sign(omega_m) the nominal motor friction. The shadows restart with the free motor's estimate.
    """
    if X[B_MODE] != 0.0:
        return 0.0, 0.0
    if mode0 != 0.0:
        for i in range(4):
            X[I_ST + i] = 0.0
            X[I_S0 + i] = 0.0
    f = -_coulomb(ES[O_FCM], wm0)
    return _shadow(C, SN, ES, X, I_ST, tb - C[K_BM] * wm0), _shadow(C, SN, ES, X, I_S0, f)


@njit
def _correct(C, SN, ES, X, ym, yl, has_l, g_t, g_0):
    """Correct X with the readings (centred) and decide the mode (g_t, g_0: :func:`_shadows`)."""
    N = C[K_N]
    beta = C[K_BETA]
    tol = ES[O_TOL]
    sig = X[B_MODE]
    if sig != 0.0:
        yc = ym
        tw = ES[O_TW]
        if tw > 0.0:
            # the measured deflection corrects the twist observer; the pair follows the rigid body,
            # the motor's reading less its share of the deflection
            et = (ym - sig * beta) / N - yl - X[B_TQ]
            X[B_TQ] += ES[O_TL1] * et
            X[B_TQD] += ES[O_TL2] * et
            X[B_TQB] += ES[O_TL3] * et
            yc = ym - N * tw * X[B_TQ]
        e = yc - X[B_THM]
        X[B_THM] += ES[O_LP1] * e
        X[B_WM] += ES[O_LP2] * e
        X[B_WP] += ES[O_LP3] * e
        if has_l:
            om = (ym - sig * beta) / N - yl
            X[B_OFF] += ES[O_AO] * (om - X[B_OFF])
            if sig * (ym - N * yl) < beta - 2.0 * tol:
                _to_gap(C, ES, X)  # the measured gap left the flank
        return
    e = ym - X[B_THM]
    X[B_THM] += ES[O_LM1] * e
    X[B_WM] += ES[O_LM2] * e
    X[B_WMD] += ES[O_LM3] * e
    if has_l:
        el = yl - X[B_THL]
        X[B_THL] += ES[O_LL1] * el
        X[B_WL] += ES[O_LL2] * el
        X[B_WLD] += ES[O_LL3] * el
    delta = X[B_THM] - N * X[B_THL]
    s = 1.0 if delta >= 0.0 else -1.0
    if has_l:
        # at the flank by the estimate, or within its tolerance and the motor feels the mesh
        # (a contact declared early would let the contact law push a free motor into the flank)
        thr = ES[O_WTHR] + ES[O_KJ] * X[B_TENV]  # above what the motor's inertia error can show
        if s * delta >= beta or (s * delta >= beta - tol and s * X[B_WMD] < -thr):
            _to_contact(C, X, s)
        return
    # motor only: the mesh shows as a torque on the motor, -sigma T_e / N on flank sigma (the sudden
    # deceleration at engagement), whatever the open-loop gap says; or the predicted gap passes a flank.
    # The torque is what the disturbance estimate holds beyond the identified inertia error and the
    # nominal friction, and must exceed what the identification's uncertainty allows
    r = X[B_WMD] - X[I_KAP] * g_t - g_0
    if abs(r) > ES[O_WTHR] + (X[I_KU] + ES[O_KRES]) * X[B_TENV]:
        # the motor has followed the engaged pair since the engagement, the open-loop load estimate has not
        _to_contact(C, X, -1.0 if r > 0.0 else 1.0, True)
    elif s * delta >= beta + ES[O_MU0]:
        _to_contact(C, X, s)
    elif abs(g_t) >= ES[O_GMIN] and not X[B_UT] < X[B_UTS]:  # (not while the mesh unloads: :func:`_unload`)
        # a free-motor sample under a large drive torque: normalised LMS on kappa within the bounds
        kj = ES[O_KJ]
        X[I_KAP] = max(-kj, min(kj, X[I_KAP] + ES[O_MUK] * r / g_t))
        X[I_KU] = max(ES[O_KMIN], X[I_KU] * (1.0 - ES[O_MUK]))


@njit
def estimate(C, SN, ES, UH, k, t, ym, yl, XH):
    """The observer's estimate at sample k (see the module docstring); writes XH."""
    N = C[K_N]
    beta = C[K_BETA]
    has_l = SN[SN_LOADENC] > 0.0
    d = int(SN[SN_DELAY])
    nu = UH.shape[0]
    ymc = centred(ym, SN[SN_QM])
    ylc = centred(yl, SN[SN_QL]) if has_l else 0.0
    X = ES  # the base state lives in ES's B_* slots
    g_t = g_0 = 0.0
    if X[B_INIT] == 0.0:
        X[B_THM] = ymc
        X[B_THL] = ylc if has_l else ymc / N
        X[B_INIT] = 1.0
        if has_l:
            delta = ymc - N * ylc
            s = 1.0 if delta >= 0.0 else -1.0
            if s * delta >= beta - ES[O_TOL]:
                _to_contact(C, X, s)
    else:
        kb = k - d - 1  # the command that acted from the last reading to this one
        mode0 = X[B_MODE]
        wm0 = X[B_WM]
        tb = _step(C, SN, ES, X, UH[kb & (nu - 1)] if kb >= 0 else 0.0, has_l)
        if not has_l:
            g_t, g_0 = _shadows(C, SN, ES, X, mode0, tb, wm0)
    _correct(C, SN, ES, X, ymc, ylc, has_l, g_t, g_0)
    # the external load torque T_L (the lumped disturbance less the nominal load friction)
    if X[B_MODE] != 0.0:
        w = X[B_WM]
        meas = -N * X[B_WP] - _coulomb(ES[O_FCL], w)
        if has_l:
            X[B_TLH] = meas
        else:
            # motor only: the load is predicted open loop with this in the gap, so it is the slow part of
            # the pair's disturbance (an impact's transient left out) within the bounds' |T_L| bound
            tl = X[B_TLH] + ES[O_ASLOW] * (meas - X[B_TLH])
            X[B_TLH] = max(-ES[O_TLMAX], min(ES[O_TLMAX], tl))
    elif has_l:
        w = X[B_WL]
        X[B_TLH] = -X[B_WLD] - _coulomb(ES[O_FCL], w)
    # predict over the delay from a copy of the base state (restored below)
    for i in range(_N_BASE):
        X[B_SAVED + i] = X[B_THM + i]
    for i in range(d):
        kk = k - d + i
        _step(C, SN, ES, X, UH[kk & (nu - 1)] if kk >= 0 else 0.0, has_l)
    sig = X[B_MODE]
    XH[XH_THM] = X[B_THM]
    XH[XH_WM] = X[B_WM]
    XH[XH_MODE] = sig
    if sig != 0.0 and ES[O_TW] > 0.0:
        XH[XH_THM], XH[XH_WM], XH[XH_THL], XH[XH_WL] = _twist_bodies(C, ES, X, sig)
        # the load's own torque: the motor's nominal Coulomb friction (faded out as the law's) left to the law
        XH[XH_TL] = -N * X[B_WP] - N * ES[O_FCM] * _friction_fade(ES, XH[XH_WM])
        XH[XH_DM] = 0.0
    elif sig != 0.0:
        o = X[B_OFF]
        if not has_l and C[K_KMESH] > 0.0:
            tg = _gear_torque(C, ES, X, X[B_TM])
            o = sig * max(0.0, sig * tg) / C[K_KMESH]
        XH[XH_THL] = (X[B_THM] - sig * beta) / N - o
        XH[XH_WL] = X[B_WM] / N
        XH[XH_TL] = -N * X[B_WP]
        XH[XH_DM] = 0.0
    else:
        delta = X[B_THM] - N * X[B_THL]
        s = 1.0 if delta >= 0.0 else -1.0
        rep = min(s * delta + ES[O_MU0], beta - ES[O_EPS])
        if rep < s * delta:
            rep = s * delta
        XH[XH_THL] = (X[B_THM] - s * rep) / N
        XH[XH_WL] = X[B_WL]
        XH[XH_TL] = -X[B_WLD]
        XH[XH_DM] = -X[B_WMD]
    # restore the base state
    for i in range(_N_BASE):
        X[B_THM + i] = X[B_SAVED + i]
