"""Robustness before you build: the true plant drawn inside an uncertainty box."""
import dataclasses
import os

import gearplay
from gearplay.model.config import UncertaintyConfig
from gearplay.studies.study import monte_carlo

duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "100"))
draws = 8 if duration < 50 else 50
sc = gearplay.load_scenario("physical-test1", overrides={"simulation.duration": duration})
# J_m, J_l, B_m, B_l each within +/-20 % (inside the paper's Table 4 box); the controller keeps its nominal model
sc = dataclasses.replace(sc, uncertainty=UncertaintyConfig(
    rel=(("load_damping", 0.2), ("load_inertia", 0.2), ("motor_damping", 0.2), ("motor_inertia", 0.2)), draws=draws))
study = monte_carlo(sc, seed=1, workers=2)
s = study.summary
key = "load_tracking.rms"
print(f"{draws} draws: {key} min {s['metrics'][key]['min']:.3g} max {s['metrics'][key]['max']:.3g} rad; "
      f"diverged: {s['diverged']} of {s['runs']}")
