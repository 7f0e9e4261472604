"""Issue 22's limit-cycle targets, prediction against simulation (the campaign of benchmarks/analysis_table.py).

Slow (about 10 s per case, two simulations each): ``pytest -m slow tests/analysis/test_campaign.py``.
"""

from __future__ import annotations

import pytest

import gearplay
from gearplay.analysis.limitcycles import limit_cycles

pytestmark = pytest.mark.slow


def _rows(name, **over):
    r = limit_cycles(gearplay.load_scenario(name, {"controller.kind": "pid", **over}))
    return r, {row["method"]: row for row in r["rows"]}


@pytest.mark.parametrize("name, over", [
    ("physical-test1", {}),
    ("drive-n10", {}),
    # the default pid does not hunt on this drive (the load's friction stops its coasting); with the
    # position gain raised (factor 10 -> 8 -> 6) it does (from the predicted state; the kick rests: both coexist)
    ("physical-test1", {"plant.load_coulomb": 0.005, "controller.design.position_factor": 6.0}),
])
def test_hunting_is_predicted_within_the_targets(name, over):
    r, rows = _rows(name, **over)
    assert r["started"][0]["cycle"] and r["observed"] is r["started"][0]
    if r["kick"]["cycle"]:  # the run started on the prediction and the run from a kick end on the same cycle
        assert r["started"][0]["frequency_hz"] == pytest.approx(r["kick"]["frequency_hz"], rel=1e-3)
    row = rows["load side (6 harmonics)"]
    assert row["verdict"] == "match"
    assert abs(row["amplitude_error"]) <= 0.2 and abs(row["frequency_error"]) <= 0.1
    # the first harmonic alone is low in frequency (the filtering hypothesis, measured: |M_3| / |M_1| of the balance)
    assert rows["load side (1 harmonic)"]["frequency_error"] < -0.1


def test_no_hunting_predicted_and_none_appears():
    r, rows = _rows("elastic-test1")
    assert not r["observed"]["cycle"]
    assert rows["load side (1 harmonic)"]["verdict"] == "match (none, none)"
    # the classical dead zone predicts one: known poor, flagged
    dz = rows["dead zone"]
    assert dz["verdict"].startswith("miss") and any("barely entered" in n for n in dz["notes"])


def test_friction_removes_the_default_pids_cycle():
    r, rows = _rows("physical-test1", **{"plant.load_coulomb": 0.005})
    assert not r["observed"]["cycle"]
    assert all(row["verdict"].startswith("match") for row in r["rows"])
