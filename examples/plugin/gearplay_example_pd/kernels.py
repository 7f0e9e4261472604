"""Kernels of ``example-pd`` (signatures: ``gearplay.control.spec``).

    e   = N x3d(t) - theta_m          (motor-side position error [rad])
    T_m = kp e - kd omega_m           [N m], limited by the engine to controller.torque_limit
"""

from gearplay.control import kernel
from gearplay.layout import CL, K_N, LOG_EXTRA, LOG_S, LOG_X1D
from gearplay.model.reference import load_reference

#: This kind's block of the packed parameters C.
PD_KP, PD_KD = CL.block("example-pd", "kp kd")


def pack(sc, C, CS):
    """The gains from ``[controller.design]`` (defaults: the spec's)."""
    C[PD_KP] = sc.controller.option("kp", 2.0)
    C[PD_KD] = sc.controller.option("kd", 0.2)


def describe(sc):
    return [f"kp = {sc.controller.option('kp', 2.0):g} N m/rad, kd = {sc.controller.option('kd', 0.2):g} N m s/rad"]


@kernel
def supervise(C, CS, t, y):
    return 0


@kernel
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    x1d = C[K_N] * load_reference(R, RT, RV, t, False)[0]
    e = x1d - y[0]
    LOG[LOG_S] = e
    LOG[LOG_X1D] = x1d
    LOG[LOG_EXTRA] = e  # the spec's signal "motor_error"
    return C[PD_KP] * e - C[PD_KD] * y[1]


@kernel
def post_sample(C, CS, t, y, u, cmode):
    return None
