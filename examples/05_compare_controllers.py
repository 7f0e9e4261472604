"""The paper's controller, hybrid-smc and the PID baseline on the same physical plant."""
import os

import gearplay
from gearplay.studies.comparison import compare

duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "100"))
sc = gearplay.load_scenario("physical-test2", overrides={"simulation.duration": duration})
results = compare(sc, ["paper-smc", "hybrid-smc", "pid"])
for kind, res in results.items():
    m = gearplay.metrics(res)
    print(f"{kind:10s} load rms {m['load_tracking']['rms']:.4g} rad, max impact {m['max_impact_velocity']:.3g} rad/s, "
          f"time in backlash {m['time_in_backlash']:.3g} s")
