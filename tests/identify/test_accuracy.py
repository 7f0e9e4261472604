"""The identification campaign (slow): random drives no test names, three experiments, the issue's targets.

``pytest -m slow tests/identify/test_accuracy.py``. Logs: tests/identify/campaign.py (20 s at 10 kHz,
2^16 / 2^18-count encoders, gearplay's experiment on gearplay's plant and on the independent simulator
with a steep tanh friction, and "someone else's" experiment on the simulator); the numbers of
docs/identification.md come from ``python benchmarks/identify_accuracy.py`` on more cases.
"""

from __future__ import annotations

import numpy as np
import pytest

import campaign
from gearplay.identify.fit import FitSettings, identify

SEEDS = [(300, "gp/gearplay"), (301, "gp/truth"), (302, "other/truth"), (303, "gp/gearplay"), (304, "gp/truth"),
         (305, "other/truth")]


@pytest.fixture(scope="module")
def results():
    out = []
    for seed, kind in SEEDS:
        case = campaign.make_case(seed, kind)
        model = "elastic" if "mesh_stiffness" in case.true else "rigid"
        ident = identify(case.log, FitSettings(model=model, fixed=(("gear_ratio", case.true["gear_ratio"]),)))
        out.append((case, campaign.evaluate(case, ident)))
    return out


@pytest.mark.slow
def test_true_values_inside_the_95_percent_intervals(results):
    """The true value inside the reported 95 % interval for at least 90 % of the estimated parameters."""
    inside = [r[4] for _, rows in results for r in rows if r[4] is not None]
    assert len(inside) >= 30
    assert np.mean(inside) >= 0.9, f"{sum(inside)} / {len(inside)}"


@pytest.mark.slow
def test_gap_and_inertias_within_their_targets(results):
    """beta within 2 %, J_m and J_l within 3 % (every case with both encoders)."""
    for case, rows in results:
        for k, t, v, err, _, ok in rows:
            if k in ("backlash", "motor_inertia", "load_inertia"):
                assert ok and abs(err) <= campaign.TARGETS[k], (case.name, k, t, v)
