"""The hybrid two-mass plant with backlash: mode dynamics, impacts, events.

State x = (theta_m, omega_m, theta_l, omega_l) [rad, rad/s, rad, rad/s];
input T_m [N m]; load torque T_L(t) = T0 + A sin(W t + phi) [N m].
Gap delta = theta_m - N theta_l [rad, motor side]; the flanks are at
delta = +beta (positive contact: the motor pushes the load forward) and
delta = -beta.

Backlash mode (eq 14, with the sign typo of eqs 11/12 corrected)::

    J_m domega_m/dt = T_m - B_m omega_m
    J_l domega_l/dt = -B_l omega_l - T_L

Contact mode on flank sigma (eq 6, one rigid body)::

    J domega_m/dt = T_m - B omega_m - T_L / N,   omega_l = omega_m / N,
    theta_l = (theta_m - sigma beta) / N

Gear torque on the load in contact (eq 3)::

    T_g = J_l domega_l/dt + B_l omega_l + T_L

Mode rules
----------
``rigid``: contact on flank sigma lasts while sigma T_g >= 0 (teeth cannot
pull); it ends when sigma T_g crosses zero. ``paper`` (section 3.3, with
theta_m read as its derivative): contact lasts while sigma omega_m > 0; the
rigid coupling may pull. In both models the flanks are hard walls.

Impact (re-contact at relative speed v = omega_m - N omega_l)::

    mu = J_m (J_l/N^2) / J,  v' = -e v  (Newton restitution)
    J_m omega_m + (J_l/N^2)(N omega_l) conserved,
    energy lost = 1/2 mu (1 - e^2) v^2.

Below ``stick_velocity`` an impact is plastic (e = 0) whatever ``restitution``.
Each mode is linear with a constant input between samples, and T_L is a
sinusoid, so :func:`axis_step` propagates it in closed form.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.model.config import DisturbanceConfig
from gearplay.model.params import PlantParams
from gearplay.model.trig import sincos

# the slots of P and D and the plant modes: gearplay.layout
from gearplay.layout import (  # noqa: E402
    CONTACT_ELASTIC,
    CONTACT_PAPER,
    CONTACT_RIGID,
    D_AMP,
    D_OFFSET,
    D_PHASE,
    D_SIZE,
    D_W,
    FREE,
    P_BETA,
    P_BL,
    P_BM,
    P_CONTACT,
    P_CMESH,
    P_E,
    P_FCL,
    P_FCM,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_KMESH,
    P_N,
    P_SIZE,
    P_VSTICK,
    P_VSTR,
)



def pack_plant(p: PlantParams) -> np.ndarray:
    P = np.zeros(P_SIZE)
    P[P_JM] = p.motor_inertia
    P[P_JL] = p.load_inertia
    P[P_BM] = p.motor_damping
    P[P_BL] = p.load_damping
    P[P_N] = p.gear_ratio
    P[P_BETA] = p.backlash
    P[P_E] = p.restitution
    P[P_CONTACT] = {"paper": CONTACT_PAPER, "elastic": CONTACT_ELASTIC}.get(p.contact, CONTACT_RIGID)
    P[P_VSTICK] = p.stick_velocity
    P[P_KMESH] = p.mesh_stiffness
    P[P_CMESH] = p.mesh_damping
    P[P_FCM] = p.motor_coulomb
    P[P_FCL] = p.load_coulomb
    P[P_FSM] = p.motor_breakaway
    P[P_FSL] = p.load_breakaway
    P[P_VSTR] = p.stribeck_velocity
    return P


def pack_disturbance(d: DisturbanceConfig) -> np.ndarray:
    """D = (offset [N m], amplitude [N m], W [rad/s], phase [rad])."""
    D = np.zeros(D_SIZE)
    if d.kind == "none":
        return D
    D[D_OFFSET] = d.offset
    if d.kind == "sine":
        D[D_AMP] = d.amplitude
        D[D_W] = 2.0 * math.pi / d.period
        D[D_PHASE] = d.phase
    elif d.kind == "constant":
        D[D_OFFSET] = d.offset + d.amplitude
    return D


@njit
def load_torque(D, t):
    """T_L(t) [N m] and its derivative."""
    s, c = sincos(D[D_W] * t + D[D_PHASE])
    return D[D_OFFSET] + D[D_AMP] * s, D[D_AMP] * D[D_W] * c


@njit
def _e1e2(a, tau):
    """E1 = (1 - exp(-a tau))/a and E2 = int_0^tau E1 (exact limits at a -> 0)."""
    z = a * tau
    if abs(z) < 1e-3:
        e2 = tau * tau * 0.5 * (1.0 - z / 3.0 + z * z / 12.0 - z * z * z / 60.0)
        e1 = tau * (1.0 - z * 0.5 + z * z / 6.0 - z * z * z / 24.0)
        return e1, e2
    e1 = -math.expm1(-z) / a
    return e1, (tau - e1) / a


@njit
def axis_step(th0, w0, a, c0, cs, cc, W, t0, tau):
    """Closed-form solution of theta' = w, w' = -a w + c0 + cs sin(W t) + cc cos(W t).

    From (th0, w0) at t0 over tau >= 0; returns (theta, w, w') at t0 + tau.
    """
    e1, e2 = _e1e2(a, tau)
    ex = 1.0 - a * e1  # exp(-a tau)
    th = th0 + w0 * e1 + c0 * e2
    w = w0 * ex + c0 * e1
    t1 = t0 + tau
    if (cs != 0.0 or cc != 0.0) and W != 0.0:
        den = a * a + W * W
        Pp = (a * cs + W * cc) / den
        Qp = (a * cc - W * cs) / den
        s0 = math.sin(W * t0)
        k0 = math.cos(W * t0)
        s1 = math.sin(W * t1)
        k1 = math.cos(W * t1)
        wp0 = Pp * s0 + Qp * k0
        wp1 = Pp * s1 + Qp * k1
        w += wp1 - wp0 * ex
        # antiderivative of wp: (-Pp cos + Qp sin)/W ; difference written stably
        dth = (-Pp * (k1 - k0) + Qp * (s1 - s0)) / W
        th += dth - wp0 * e1
        f = c0 + cs * s1 + cc * k1
    else:
        f = c0 + cc
        if cc != 0.0:  # W == 0: constant cosine term
            th += cc * e2
            w += cc * e1
    return th, w, -a * w + f


@njit
def mode_axis(P, D, u, mode):
    """Coefficients (a, c0, cs, cc) of the motor axis and of the load axis."""
    N = P[P_N]
    off = D[D_OFFSET]
    amp = D[D_AMP]
    cph = math.cos(D[D_PHASE])
    sph = math.sin(D[D_PHASE])
    if mode == FREE:
        Jm = P[P_JM]
        Jl = P[P_JL]
        return (P[P_BM] / Jm, u / Jm, 0.0, 0.0,
                P[P_BL] / Jl, -off / Jl, -amp * cph / Jl, -amp * sph / Jl)
    J = P[P_JM] + P[P_JL] / (N * N)
    B = P[P_BM] + P[P_BL] / (N * N)
    return (B / J, (u - off / N) / J, -amp * cph / (N * J), -amp * sph / (N * J),
            0.0, 0.0, 0.0, 0.0)


@njit
def state_at(P, D, x0, t0, u, mode, tau, out):
    """State at t0 + tau into ``out``; returns (domega_m/dt, domega_l/dt)."""
    am, c0m, csm, ccm, al, c0l, csl, ccl = mode_axis(P, D, u, mode)
    W = D[D_W]
    th, w, wd = axis_step(x0[0], x0[1], am, c0m, csm, ccm, W, t0, tau)
    out[0] = th
    out[1] = w
    if mode == FREE:
        thl, wl, wdl = axis_step(x0[2], x0[3], al, c0l, csl, ccl, W, t0, tau)
        out[2] = thl
        out[3] = wl
        return wd, wdl
    N = P[P_N]
    out[2] = (th - mode * P[P_BETA]) / N
    out[3] = w / N
    return wd, wd / N


@njit
def free_accelerations(P, D, t, x, u):
    """(domega_m/dt, domega_l/dt) of the two free bodies (eq 14)."""
    TL, _ = load_torque(D, t)
    return (u - P[P_BM] * x[1]) / P[P_JM], (-P[P_BL] * x[3] - TL) / P[P_JL]


@njit
def gear_torque(P, D, t, wm, wdm):
    """T_g [N m] transmitted to the load in contact (eq 3)."""
    N = P[P_N]
    TL, _ = load_torque(D, t)
    return P[P_JL] / N * wdm + P[P_BL] / N * wm + TL


@njit
def contact_gear_torque(P, D, t, x, u):
    """T_g if the two bodies moved as one at state x with input u."""
    N = P[P_N]
    J = P[P_JM] + P[P_JL] / (N * N)
    B = P[P_BM] + P[P_BL] / (N * N)
    TL, _ = load_torque(D, t)
    wdm = (u - B * x[1] - TL / N) / J
    return gear_torque(P, D, t, x[1], wdm)


@njit
def impact(P, x, sigma):
    """Apply the impact map in place at flank sigma; returns (v_rel, energy_lost, bounced)."""
    N = P[P_N]
    m1 = P[P_JM]
    m2 = P[P_JL] / (N * N)
    v1 = x[1]
    v2 = N * x[3]
    vrel = v1 - v2
    mu = m1 * m2 / (m1 + m2)
    e = P[P_E]
    if e == 0.0 or abs(vrel) < P[P_VSTICK]:
        e = 0.0
    dv1 = (1.0 + e) * mu * vrel / m1
    dv2 = (1.0 + e) * mu * vrel / m2
    if e == 0.0:
        v = (m1 * v1 + m2 * v2) / (m1 + m2)
        x[1] = v
        x[3] = v / N
    else:
        x[1] = v1 - dv1
        x[3] = (v2 + dv2) / N
    x[2] = (x[0] - sigma * P[P_BETA]) / N
    return vrel, 0.5 * mu * (1.0 - e * e) * vrel * vrel, e > 0.0


def kinetic_energy(p: PlantParams, x) -> float:
    """1/2 J_m omega_m^2 + 1/2 J_l omega_l^2 [J]."""
    x = np.asarray(x)
    return 0.5 * p.motor_inertia * x[..., 1] ** 2 + 0.5 * p.load_inertia * x[..., 3] ** 2


def angular_momentum(p: PlantParams, x) -> float:
    """Motor-side momentum J_m omega_m + (J_l/N^2) N omega_l [kg m^2 rad/s]."""
    x = np.asarray(x)
    return p.motor_inertia * x[..., 1] + p.load_inertia / p.gear_ratio * x[..., 3]
