"""Regenerate docs/figures/overview.png (the README figure).

Paper Test 1 (x3d = 2 sin(2 pi t/50)) on the physically consistent plant (rigid contact,
plastic impacts): the paper's controller in its literal reading, unlimited torque, and
hybrid-smc with |T_m| <= 0.4 N m at 10 kHz.
"""
import pathlib

import gearplay
from gearplay.results.plot import timeseries_figure

here = pathlib.Path(__file__).parent
paper = gearplay.simulate(gearplay.load_scenario("paper-test1", {"controller.reading": "literal"}))
hybrid = gearplay.simulate(gearplay.load_scenario("physical-test1"))
series = [
    (paper.t, paper.x3d, "reference $x_{3d}$", {"color": "k", "ls": "--", "lw": 1.0}),
    (paper.t, paper.theta_l, "paper-smc (literal reading)", {"color": "tab:red"}),
    (hybrid.t, hybrid.theta_l, "hybrid-smc, $|T_m| \\leq 0.4$ N m", {"color": "tab:blue"}),
]
timeseries_figure(series, here / "overview.png", "t [s]", "load angle $\\theta_l$ [rad]",
                  "Paper Test 1 on the rigid-contact plant")
m_p, m_h = gearplay.metrics(paper), gearplay.metrics(hybrid)
print("paper-smc literal: rms", m_p["load_tracking"]["rms"], "hybrid-smc: rms", m_h["load_tracking"]["rms"])
