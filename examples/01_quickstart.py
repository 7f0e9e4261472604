"""Quick start: load a built-in scenario, simulate, compute metrics, plot.

Run:  python examples/01_quickstart.py [OUTDIR]
"""
import json
import os
import sys

import gearplay

out = sys.argv[1] if len(sys.argv) > 1 else "results/examples"
os.makedirs(out, exist_ok=True)
duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "100"))

# The paper's Test 1 (section 5.1) with the literal reading of its equations
sc = gearplay.load_scenario(
    "paper-test1",
    overrides={"simulation.duration": duration, "controller.reading": "literal", "plant.contact": "paper"},
)
res = gearplay.simulate(sc)
m = gearplay.metrics(res)
print(json.dumps(m["load_tracking"], indent=2))
print("impacts:", [round(i["relative_velocity"], 3) for i in m["impacts"]])
res.plot(os.path.join(out, "01_quickstart.png"), title="paper Test 1, literal reading")
