"""Your own drive: change the plant and the reference with dotted overrides.

The controller's nominal model defaults to the plant, so changing the plant retunes it.
"""
import os
import sys

import gearplay

out = sys.argv[1] if len(sys.argv) > 1 else "results/examples"
os.makedirs(out, exist_ok=True)
duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "30"))

sc = gearplay.load_scenario(
    "paper-test2",
    overrides={
        "plant.gear_ratio": 6.0,
        "plant.backlash": 0.05,
        "plant.load_inertia": 0.3,
        "plant.restitution": 0.3,
        "controller.reading": "literal",
        "simulation.duration": duration,
    },
)
res = gearplay.simulate(sc)
m = gearplay.metrics(res)
print("backlash intervals:", len(m["backlash_intervals"]), "max impact speed:", m["max_impact_velocity"])
for step in m["steps"]:
    print(step["time"], step["target"], step["settling_time_2pct"], step["steady_state_error"])
res.to_csv(os.path.join(out, "02_own_drive.csv"))
