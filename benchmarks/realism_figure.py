"""docs/figures/realism-reversal.png: realistic-test1's reversal at t = 12.5 s, estimate against truth.

    python benchmarks/realism_figure.py [OUT.png]
"""

from __future__ import annotations

import os
import sys

from gearplay import simulate
from gearplay.results.plot import estimate_figure, use_agg
from gearplay.scenario.load import load_scenario


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = argv[0] if argv else os.path.join(os.path.dirname(__file__), "..", "docs", "figures", "realism-reversal.png")
    use_agg()
    r = simulate(load_scenario("realistic-test1", {"simulation.duration": 14.0}))
    estimate_figure(r, out, window=(12.05, 13.2), title="realistic-test1: the reversal at 12.5 s, estimate vs truth")
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
