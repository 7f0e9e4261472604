"""Regenerate docs/figures/identify-fit.png and identify-zoom.png (docs/identification.md).

``gearplay experiment realistic-test1``'s log (simulated on the true realistic-test1 drive), identified
with the elastic model and the gear ratio pinned at 4.
"""
import pathlib

import gearplay
from gearplay.identify import figures
from gearplay.identify.experiment import design_experiment, simulate_experiment
from gearplay.identify.fit import FitSettings, identify
from gearplay.identify.log import DriveLog

here = pathlib.Path(__file__).parent
sc = gearplay.load_scenario("realistic-test1")
_, d = simulate_experiment(sc, design_experiment(sc))
log = DriveLog(t=d["t"], torque=d["torque"], theta_m=d["theta_m"], theta_l=d["theta_l"], source="realistic-test1 experiment")
ident = identify(log, FitSettings(fixed=(("gear_ratio", 4.0),)))
figures.fit_figure(ident, here / "identify-fit.png")
figures.zoom_figure(ident, here / "identify-zoom.png")
for k in ident.keys:
    print(k, ident.values[k])
