"""A user-defined controller in plain Python, run by the reference (scipy) engine.

Any object with ``mode(t, x)`` and ``torque(t, x, mode)`` (the ``Controller`` protocol of
``gearplay.control``) works; both must be pure functions (the solver calls them at trial points).
"""
import math
import os

import gearplay
from gearplay.sim.scipy_engine import simulate_reference


class LoadPD:
    """T_m = kp (N x3d - theta_m) - kd omega_m on the motor, a textbook baseline."""

    def __init__(self, N, kp=2.0, kd=0.2):
        self.N, self.kp, self.kd = N, kp, kd

    def mode(self, t, x):
        return 0

    def torque(self, t, x, mode):
        x3d = 2.0 * math.sin(2 * math.pi * t / 50)
        s = self.N * x3d - x[0]
        return self.kp * s - self.kd * x[1], s, self.N * x3d, x3d


duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "20"))
sc = gearplay.load_scenario("paper-test1", overrides={"simulation.duration": min(duration, 20.0),
                                                      "controller.sample_rate": 1000.0})
res = simulate_reference(sc, controller=LoadPD(sc.plant.gear_ratio))
m = gearplay.metrics(res)
print("PD:", m["load_tracking"], "impacts:", m["n_impacts"])
