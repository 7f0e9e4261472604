"""Controller kind ``keeper``: a low-gain PD position keeper on the motor angle.

The identification experiment's keeper (``gearplay experiment``, docs/identification.md):
it follows N times the load reference with the motor angle and nothing else, so that an
excitation torque added on top (``simulate(sc, torque_input=...)``) reaches the plant
almost unchanged above the keeper's bandwidth::

    u_k = K_p (N x3d(t_k) - theta_m,k) + K_d (N xdot_3d(t_k) - omega_m,k)

theta_m,k, omega_m,k: the exact motor state, or with ``[sensors]`` the kind's estimator
(:mod:`gearplay.control.estimators`: the centred encoder reading and the filtered backward
difference, cut-off ``controller.design.speed_filter``). x3d: the scenario's ``[reference]``.
No load feedback, no model, no mode: the keeper is the same law in contact and in the gap.

Design keys (``[controller.design]``): ``position_gain`` K_p [N m/rad] and ``speed_gain``
K_d [N m s/rad]; by default a critically damped pair at omega_k = 10 rad/s on the nominal rigid
inertia J = J_m + J_l / N^2: K_p = J omega_k^2, K_d = 2 J omega_k.
"""

from __future__ import annotations

from gearplay._jit import _bool, njit
from gearplay.layout import CL, CM, K_N, LOG_S, LOG_X1D
from gearplay.model.reference import load_reference

KP_P, KP_D = CL.block("keeper", "K_p K_d")  # [N m/rad], [N m s/rad]

#: the default keeper bandwidth omega_k [rad/s]
DEFAULT_BANDWIDTH = 10.0


def keeper_gains(sc) -> tuple:
    """(K_p [N m/rad], K_d [N m s/rad]): the design keys, else J omega_k^2 and 2 J omega_k (omega_k = 10 rad/s)."""
    c = sc.controller
    J = sc.nominal.J
    kp = c.option("position_gain")
    kd = c.option("speed_gain")
    kp = J * DEFAULT_BANDWIDTH ** 2 if kp is None else float(kp)
    kd = 2.0 * J * DEFAULT_BANDWIDTH if kd is None else float(kd)
    return kp, kd


def pack(sc, C, CS) -> None:
    """The two gains into the kind's block of ``C``."""
    if not sc.controller.sample_rate > 0:
        raise ValueError("controller.sample_rate: keeper is a sampled-data law, needs sample_rate > 0")
    C[KP_P], C[KP_D] = keeper_gains(sc)


@njit
def supervise(C, CS, t, y):
    return CM  # one law


@njit
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    """The PD torque; logs the motor position error N x3d - theta_m (column ``sliding``) and N x3d (``x1d``)."""
    N = C[K_N]
    x, v, a, side = load_reference(R, RT, RV, t, _bool(False))
    e = N * x - y[0]
    LOG[LOG_S] = e
    LOG[LOG_X1D] = N * x
    return C[KP_P] * e + C[KP_D] * (N * v - y[1])


@njit
def post_sample(C, CS, t, y, u, cmode):
    return None


def describe(sc) -> list:
    """The gains in one line (``gearplay compare``)."""
    kp, kd = keeper_gains(sc)
    return [f"K_p = {kp:.4g} N m/rad, K_d = {kd:.4g} N m s/rad (motor angle, N x the load reference)"]
