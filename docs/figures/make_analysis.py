"""Regenerate the figures of docs/analysis.md: ``python docs/figures/make_analysis.py``.

The same figures ``gearplay analyze`` writes (bode.png of elastic-test1, nyquist.png and cycle.png
of physical-test1, the loop's controller pid), saved under docs/figures/analysis-*.png.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import gearplay
from gearplay.analysis.figures import bode_figure, cycle_figure, nyquist_figure
from gearplay.analysis.report import analyze

HERE = Path(__file__).parent


def main() -> None:
    warnings.simplefilter("ignore")
    an = analyze(gearplay.load_scenario("elastic-test1"))
    bode_figure(an, HERE / "analysis-bode-elastic-test1.png", title="elastic-test1: plant per mode, measured FRF")
    an = analyze(gearplay.load_scenario("physical-test1"))
    nyquist_figure(an, HERE / "analysis-nyquist-physical-test1.png", title="physical-test1: harmonic balance")
    cycle_figure(an, HERE / "analysis-cycle-physical-test1.png", title="physical-test1: limit cycle")


if __name__ == "__main__":
    main()
