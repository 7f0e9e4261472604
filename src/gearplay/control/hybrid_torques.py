"""The torques hybrid-smc's two laws compute from the model: friction, the contact clamp, the free load's own torque.

* :func:`_motor_friction`: the motor's Coulomb friction on the exact-state path (0 with measured feedback);
* :func:`_clamp_torque`: the contact law's clamp, the motor torque at which the teeth stay together with the
  least gear torque (the motor then decelerates like the free load);
* :func:`free_load_torque`: the load-side disturbance estimate T_L_hat as the free load's own torque, which the
  clamp and the backlash law's free-load deceleration read (docs/hybrid-smc.md item 22);
* :func:`_free_decision`: a frictionless load's T_L_hat for the flank decision, and the decision committed
  (docs/hybrid-smc.md item 24);
* :func:`_rest_crossing`: a frictionless load's crossing at a resting reference, accelerated with a share of the
  torque limit only (docs/hybrid-smc.md item 28).

Kernels of :mod:`gearplay.control.hybrid_smc` (the slots: :mod:`gearplay.control.hybrid_slots`).
"""

from __future__ import annotations

import math

from gearplay._jit import njit
from gearplay.control.hybrid_slots import H_FCM, H_FMO, H_MARGIN, H_NF, H_RING, H_TLIM, H_TLMAX, H_VMAX, S_INIT, S_ON, S_SIGP, S_TF, S_TL, S_TLAND, S_TLD
from gearplay.layout import K_BLD, K_JL, K_N, PR_CFRIC, XH_MODE

#: docs/hybrid-smc.md item 22: a free load is decelerated by its friction, its damping and the external torque
#: T_L alone, so the disturbance estimate is read as a free load's own torque only within FREE_LOAD_BOUNDS x
#: (F_c,l + |T_L| bound), nominal friction and the bounds' T_L bound. Beyond it the estimate holds what the
#: model leaves out of the push itself (an inertia error kappa shows as kappa x the applied torque): followed
#: by the motor, it would feed the torque back into itself (loop gain ~ N^2 J_m kappa / J_l > 1 for a drive
#: 35 % lighter than its model).
FREE_LOAD_BOUNDS = 5.0

#: docs/hybrid-smc.md item 28: with C[H_NF] > 0 (a frictionless load, measured feedback) and the reference at rest,
#: the backlash law accelerates toward its flank with at most REST_CROSSING_SHARE x the torque limit (it brakes as
#: before, along its braking curve). Such a load has no flank to rest on; each correction is a crossing, and a
#: crossing's step of T_lim in the motor torque is what the 100 Hz high-pass of motor_torque.hf_rms sees. A quarter
#: of the limit makes the crossing of 2 beta 24 % longer on the Table 2 drive (0.49 against 0.40 s).
REST_CROSSING_SHARE = 0.25


@njit
def sat(v):
    if v > 1.0:
        return 1.0
    if v < -1.0:
        return -1.0
    return v


@njit
def _clip(u, lim):
    if u > lim:
        return lim
    if u < -lim:
        return -lim
    return u


@njit
def _friction_shape(C, x, w):
    """sat(w / v_land): the sign of the motor's Coulomb friction, faded out below the landing speed (a
    pair at rest is held by static friction: a sign flipping with the speed's rounding would flip the
    torque); 0 with measured feedback (the observer's own model carries the friction there), except in
    contact where the observer leaves it to the law (C[H_FMO] > 0: the twist observer, item 27)."""
    if not math.isnan(x[XH_MODE]):
        return sat(w / C[H_VMAX]) if C[H_FMO] > 0.0 and x[XH_MODE] != 0.0 else 0.0
    return sat(w / C[H_VMAX])


@njit
def _motor_friction(C, CS, x, w):
    """(F_c,m + theta_F) sat(w / v_land) [N m]: the motor's Coulomb friction at motor speed w on the
    exact-state path, the nominal level plus the one identified in the backlash phases
    (:func:`gearplay.control.hybrid_smc._rls_update`).

    In contact the rigid-pair balance N (u - B w - J w') holds T_L + N F_m(w); the free load holds T_L
    alone. Taking N F_m(w) out of the contact estimate (and adding F_m(w) to the torques the pair model
    computes) gives T_L_hat one meaning in both modes, so the load's need does not jump at every change
    of mode. Fitted as a damping instead (theta_B), the friction is right only at the speeds it was
    fitted at; where the need is near zero, the need read in contact and the one read in free motion
    then pick different flanks, and the drive hunts between them (elastic-drive-n10: hf_rms 0.18 N m,
    docs/robustness.md, 'Resonant drives').
    """
    return (C[H_FCM] + CS[S_TF]) * _friction_shape(C, x, w)


@njit
def free_load_torque(C, TL):
    """T_L_hat [N m, load side] as the free load's own torque: within +-FREE_LOAD_BOUNDS (F_c,l + |T_L| bound)."""
    return _clip(TL, FREE_LOAD_BOUNDS * (C[K_JL] * C[PR_CFRIC] + C[H_TLMAX]))


@njit
def _clamp_torque(C, w, Jm, Bm, TL, sig, fm):
    """The contact law's clamp [N m]: the motor torque at which the rigid pair, at motor speed ``w``
    with motor inertia / damping ``Jm``, ``Bm``, motor friction ``fm`` (:func:`_motor_friction`) and
    load-side disturbance ``TL`` (read as the free load's own torque, :func:`free_load_torque`), keeps the
    gear torque at ``sig`` x the contact margin (the motor then decelerates like the free load)."""
    N = C[K_N]
    Jl = C[K_JL]
    J = Jm + Jl / (N * N)
    TL = free_load_torque(C, TL)  # (item 22)
    return w * (Bm - Jm * C[K_BLD] / Jl) + fm - Jm * N / Jl * TL + sig * C[H_MARGIN] * N * J / Jl


@njit
def _free_decision(C, CS, t, on, sig):
    """A frictionless load's flank decision (C[H_NF] > 0, docs/hybrid-smc.md item 24), after the observer's
    update: its T_L_hat low-passed (coefficient C[H_NF]) and held for C[H_RING] from each landing the observer
    reports (the mesh mode rings in a rigid pair's estimate), and the flank ``sig`` the sample's law call wanted
    (its record's LOG_FLANK) committed, which :func:`gearplay.control.hybrid_flank._wanted_flank` keeps inside the
    dead band (a Schmitt trigger instead of the teeth's flank)."""
    if on != 0.0 and CS[S_ON] == 0.0 and CS[S_INIT] == 1.0:
        CS[S_TLAND] = t
    elif t - CS[S_TLAND] > C[H_RING]:
        CS[S_TLD] += C[H_NF] * (CS[S_TL] - CS[S_TLD])
    CS[S_SIGP] = sig


@njit
def _rest_crossing(C, u, sig, va, v3r, mv):
    """The backlash law's torque ``u`` [N m] toward flank ``sig`` with a frictionless load's cap at rest (item 28).

    Capped at sig x REST_CROSSING_SHARE T_lim where C[H_NF] > 0, the reference rests (``v3r`` = 0), no move from
    rest is ahead (``mv`` = 0) and the motor is not moving away from that flank faster than v_land / 2 (approach
    speed ``va`` >= -C[H_VMAX] / 2: a crossing reversed under way must turn the motor round with the full torque).
    Only the push toward the flank is capped (sig u > 0), so a crossing that started at full torque still brakes
    on its curve. ``u`` unchanged everywhere else.
    """
    if C[H_NF] > 0.0 and v3r == 0.0 and mv == 0.0 and va >= -0.5 * C[H_VMAX]:
        cap = REST_CROSSING_SHARE * C[H_TLIM]
        if sig * u > cap:
            return sig * cap
    return u
