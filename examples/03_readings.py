"""Literal vs corrected readings of the paper (docs/errata.md) on both plant models."""
import os

import gearplay

duration = float(os.environ.get("GEARPLAY_EXAMPLE_DURATION", "100"))
for contact in ("paper", "rigid"):
    for reading in ("literal", "corrected"):
        sc = gearplay.load_scenario(
            "paper-test1",
            overrides={"plant.contact": contact, "controller.reading": reading,
                       "controller.sample_rate": 0.0, "simulation.duration": duration},
        )
        m = gearplay.metrics(gearplay.simulate(sc))
        lt = m["load_tracking"]
        print(f"{contact:5s} {reading:9s} rms={lt['rms']:.4f} rad  max={lt['max_abs']:.4f} rad  "
              f"peak|T|={m['motor_torque']['peak_abs']:.3f} N m  impacts={m['n_impacts']}")
