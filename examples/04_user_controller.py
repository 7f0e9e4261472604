"""Bring your own controller, two ways: plain Python (scipy engine) or numba kernels (compiled engines).

1. Any object with ``mode(t, x)`` and ``torque(t, x, mode)`` (the ``Controller`` protocol of
   ``gearplay.control.packing``) runs through ``gearplay.simulate(scenario, controller=obj)`` on the
   scipy engine; both must be pure functions (the solver calls them at trial points).
2. A ``ControllerSpec`` whose kernels are numba functions with the common signature
   (``gearplay.control.spec``) runs on the compiled engines at full speed: the loop is compiled
   with the kernels inlined and cached on disk. ``gearplay.control.register(spec)`` makes it a
   kind like the built-ins (``controller.kind = "example-pd"`` in TOML, ``--set``, ``compare``,
   ``study``); an installed package does the same through the entry-point group
   ``gearplay.controllers`` (examples/plugin/).

Both implement the same motor-side PD on the load reference, so their results agree.
"""
import math
import os

import numpy as np

import gearplay
from gearplay.control import ControllerSpec, DesignKey, kernel, register
from gearplay.layout import CL, K_N, LOG_S, LOG_X1D
from gearplay.model.reference import load_reference

KP, KD = 2.0, 0.2


class LoadPD:
    """T_m = kp (N x3d - theta_m) - kd omega_m on the motor, a textbook baseline (plain Python)."""

    def __init__(self, N, kp=KP, kd=KD):
        self.N, self.kp, self.kd = N, kp, kd

    def mode(self, t, x):
        return 0

    def torque(self, t, x, mode):
        x3d = 2.0 * math.sin(2 * math.pi * t / 50)
        s = self.N * x3d - x[0]
        return self.kp * s - self.kd * x[1], s, self.N * x3d, x3d


# --- the same law as numba kernels: its gains live in its own block of C (gearplay.layout) -------
PD_KP, PD_KD = CL.block("example-pd", "kp kd")


def pack(sc, C, CS):
    """Fill the block from the scenario's [controller.design] (defaults below)."""
    C[PD_KP] = sc.controller.option("kp", KP)
    C[PD_KD] = sc.controller.option("kd", KD)


@kernel
def supervise(C, CS, t, y):
    return 0


@kernel
def law(C, CS, t, y, cmode, R, RT, RV, LOG):
    x3d = load_reference(R, RT, RV, t, False)[0]
    N = C[K_N]
    s = N * x3d - y[0]
    LOG[LOG_S] = s  # the result's "sliding" column
    LOG[LOG_X1D] = N * x3d  # its "x1d" column
    return C[PD_KP] * s - C[PD_KD] * y[1]


@kernel
def post_sample(C, CS, t, y, u, cmode):
    return None


PD_SPEC = ControllerSpec("example-pd", pack=pack, supervise=supervise, law=law, post_sample=post_sample,
                         design_keys=(DesignKey("kp", float, KP, "N m/rad", lo=0.0), DesignKey("kd", float, KD, "N m s/rad", lo=0.0)),
                         doc="motor-side PD on the load reference (examples/04_user_controller.py)")
register(PD_SPEC)

duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "20"))
sc = gearplay.load_scenario("paper-test1", overrides={"simulation.duration": min(duration, 20.0),
                                                      "controller.sample_rate": 1000.0})
res_py = gearplay.simulate(sc, controller=LoadPD(sc.plant.gear_ratio))
res_nb = gearplay.simulate(gearplay.load_scenario("paper-test1", overrides={
    "simulation.duration": min(duration, 20.0), "controller.sample_rate": 1000.0, "controller.kind": "example-pd"}))
m_py, m_nb = gearplay.metrics(res_py), gearplay.metrics(res_nb)
print("PD, plain Python (scipy engine):", m_py["load_tracking"], "impacts:", m_py["n_impacts"])
print("PD, numba spec (compiled engine):", m_nb["load_tracking"], "impacts:", m_nb["n_impacts"])
print("largest difference of the load angle:", float(np.max(np.abs(res_py.theta_l - res_nb.theta_l))), "rad")
