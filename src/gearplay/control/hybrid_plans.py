"""Plans hybrid-smc's design makes for the reference and for a load at rest.

* the start-up catch-up of a sine that starts moving while the drive rests (:func:`plan_startup`,
  :mod:`gearplay.control.profile`, docs/hybrid-smc.md item 14);
* the rest and hold bands of a load at rest (:func:`rest_bands`, docs/hybrid-smc.md item 7);
* the flank decision of a frictionless load (:func:`free_decision`, docs/hybrid-smc.md item 24).

Pure functions of the scenario and the design's numbers (:func:`gearplay.control.hybrid_design.design_hybrid`
calls them).
"""

from __future__ import annotations

import math


#: longest deceleration phase of the start-up catch-up [s]: a load with (almost) no friction is braked harder
STARTUP_DECEL_MAX = 2.5
#: the catch-up starts at the first contact only until the reference is x0 + V t to within this [rad]
STARTUP_LINEAR_TOL = 1e-4


def plan_startup(sc, share: float, a: float, t_c: float) -> tuple:
    """The start-up catch-up's numbers (V, x0, a, d, t_max) (:mod:`gearplay.control.profile`), or zeros.

    Parameters
    ----------
    sc : Scenario
        Its reference's initial speed V and angle x0 and the initial state; planned only if the
        drive starts at rest (omega_m = omega_l = 0) and V != 0 (a sine; steps and moves start at rest).
    share : float
        The deceleration d as a share of the nominal load's own, (F_c,l + B_l |V|) / J_l; 0: none.
    a : float
        The catch-up's acceleration [rad/s^2, load side] (the step profile's a_ref).
    t_c : float
        The planned crossing time [s]: with the lag E ~ V t_c, d is raised so that the
        deceleration lasts at most STARTUP_DECEL_MAX (a load without friction).

    Returns
    -------
    tuple
        (V [rad/s], x0 [rad], a, d [rad/s^2], t_max [s]); t_max: the latest first contact that starts it,
        while the sine is x0 + V t to within STARTUP_LINEAR_TOL (A (w t)^3 / 6).
    """
    ref, nom = sc.reference, sc.nominal
    w_m, w_l = sc.simulation.initial_state[1], sc.simulation.initial_state[3]
    if ref.kind != "sine" or not ref.period > 0 or share <= 0 or w_m != 0.0 or w_l != 0.0 or not a > 0:
        return (0.0,) * 5
    w = 2.0 * math.pi / ref.period
    V = ref.amplitude * w * math.cos(ref.phase)
    if V == 0.0 or abs(math.sin(ref.phase)) > 1e-12:  # a sine that starts accelerating: not planned
        return (0.0,) * 5
    W = abs(V)
    e = W * t_c + W * W / (2.0 * a)  # u_p^2 (1/(2a) + 1/(2d)) = e
    d = share * (nom.load_coulomb + nom.load_damping * W) / nom.load_inertia
    T = STARTUP_DECEL_MAX
    # the d whose deceleration lasts T (u_p = d T): (T^2 / (2a)) d^2 + (T^2 / 2) d - e = 0
    d_min = (-(T * T / 2.0) + math.sqrt(T ** 4 / 4.0 + 2.0 * T * T * e / a)) / (T * T / a)
    t_max = (6.0 * STARTUP_LINEAR_TOL / abs(ref.amplitude)) ** (1.0 / 3.0) / w
    return (V, ref.offset, a, max(d, d_min), t_max)


#: the rest band and the hold band in units of beta (motor side) where the gap is small, and as shares of the
#: design's rest_tolerance (load side) where it is not (docs/hybrid-smc.md item 7)
REST_BAND, HOLD_BAND = 0.05, 0.07
REST_SHARE, HOLD_SHARE = 0.625, 0.875


def rest_bands(beta: float, N: float, tol: float) -> tuple:
    """(rest, hold) [rad, motor side]: REST_BAND beta and HOLD_BAND beta, or REST_SHARE / HOLD_SHARE of the
    rest tolerance (load side, x N) where those are smaller (a wide gap: the bands stay inside the error a
    resting load may be left with)."""
    out = []
    for band, share in ((REST_BAND, REST_SHARE), (HOLD_BAND, HOLD_SHARE)):
        b, cap = band * beta, share * tol * N
        # the cap only where it is really smaller: on the Table 2 drive both are 1.25e-3 / 1.75e-3 rad (load side)
        # but 0.05 * 0.1 rounds one ulp above 0.625 * 2e-3 * 4, and the beta-scaled value keeps its runs bit for bit
        out.append(cap if cap < b * (1.0 - 1e-9) else b)
    return tuple(out)


#: a frictionless load's flank decision (docs/hybrid-smc.md item 24): the decision's T_L_hat is low-passed with
#: tau = FREE_FILTER_SHARE x the planned crossing time and held for RING_DECAYS / (zeta_n omega_n) of the nominal
#: mesh mode (at most one planned crossing) from each landing the observer reports, and the dead band is
#: FREE_BAND x the design's T_h (unless the key is set)
FREE_FILTER_SHARE = 0.5
RING_DECAYS = 2.0
FREE_BAND = 2.0


def free_decision(senses: bool, load_coulomb: float, t_h: float, t_c: float, mode, given: bool = False) -> tuple:
    """(tau [s], ring [s], T_h [N m]) of a frictionless load's flank decision; (0, 0, t_h): off.

    On with measured feedback where the nominal load's Coulomb friction F_c,l is at most the flank dead band
    T_h: there a moving load's need can stay inside the dead band for seconds (the sine of realistic-test1
    without friction: J_l a_r passes zero at 6.5e-4 N m/s, 3.4 s within +-T_h), and the disturbance estimate's
    scatter, a landing's ring of the mesh mode in it and a need at the band's edge decide the flank. With
    friction the need jumps across the band by 2 F_c,l where the load turns (item 15), and nothing changes.

    Parameters
    ----------
    senses : bool
        Measured feedback (the observer's T_L_hat).
    load_coulomb, t_h : float
        F_c,l and the design's T_h [N m, load side].
    t_c : float
        The planned crossing time [s].
    mode : tuple or None
        (mu, omega_n, zeta_n) of the nominal mesh mode (hybrid_design.mesh_mode); None: rigid (no ring hold).
    given : bool
        T_h is the design key's: kept as it is.

    Returns
    -------
    tuple
        tau, the time constant of the decision's T_L_hat filter; ring, its hold from each landing; the dead
        band, FREE_BAND T_h: without friction the need of a free load scatters with its speed estimate (traced
        on the sine: 6e-4 N m rms against T_h = 1.1e-3), and a band of +-2 T_h keeps that scatter from
        deciding a crossing the tracking error does not ask for.
    """
    if not senses or load_coulomb > t_h or not t_c > 0:
        return (0.0, 0.0, t_h)
    ring = 0.0
    if mode is not None:
        _, wn, zeta = mode
        ring = t_c if not zeta * wn > RING_DECAYS / t_c else RING_DECAYS / (zeta * wn)
    return (FREE_FILTER_SHARE * t_c, ring, t_h if given else FREE_BAND * t_h)


#: the coast push as a share of the torque limit
COAST_PUSH_SHARE = 0.005


def coast_push(sc, elastic: bool, torque: float, given=None) -> float:
    """[N m, motor side] The push a step profile's coast keeps on the braking flank; 0: none.

    On with measured feedback and an elastic nominal mesh. There a braking landing's mesh rings, and where the
    coast needs no gear torque (the profile's coast decelerates as the load's own friction and damping do,
    item 2) the teeth part at the last bounce. The motor encoder alone cannot see it: the free motor and the
    free load then decelerate alike (0.80 against 0.74 rad/s^2 motor side on realistic-test2), and the
    deceleration's push, believed to act through the teeth, crossed the parting (0.8 mrad) at
    sqrt(2 g p / J_m) = 0.10-0.14 rad/s; with a load encoder a parting within its tolerance does the same
    (item 13), the braking landings of 0.05-0.09 rad/s in some runs of the envelope. With a push p_h the coast
    decelerates at a_c + N p_h / J_l (``C[PR_CPUSH]``), so the contact law holds the motor on the braking flank
    through the coast and a bounce closes again under p_h (docs/hybrid-smc.md item 26).

    Parameters
    ----------
    sc : Scenario
        Measured feedback or the exact state (``sc.senses``).
    elastic : bool
        The controller's nominal mesh has a mode (hybrid_design.mesh_mode is not None: elastic teeth).
    torque : float
        The design's torque limit T_lim [N m].
    given : float or None
        The design key ``coast_push``: used as it is where the case applies.

    Returns
    -------
    float
        p_h = COAST_PUSH_SHARE T_lim; 0 with exact state or rigid nominal teeth.
    """
    if not sc.senses or not elastic:
        return 0.0
    return float(given) if given is not None else COAST_PUSH_SHARE * torque
