"""The fuzz campaign's cases in the test suite (benchmarks/fuzz_campaign.py, docs/reliability.md).

Seeded campaign cases -- every documented key of every built-in, inside / on the edges of / outside
its range, through the loader (overrides and TOML text), scenarios built in code and the CLI -- must
each be ``ok`` or a clean rejection: no unhandled exception, no hang, no nonsense (a finished run that
breaks an invariant of :mod:`gearplay.results.invariants`). A small budget runs by default, a larger one
under ``-m slow`` (through the campaign's own worker process, with its wall-clock limit). The
classifier itself is tested on fabricated results: it must be able to say "nonsense".
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import sys
import tempfile
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))

import fuzz_campaign  # noqa: E402
import fuzz_cases as fc  # noqa: E402

import gearplay  # noqa: E402
from gearplay.apps.cli import main  # noqa: E402
from gearplay.results.invariants import violations  # noqa: E402
from gearplay.results.result import COLUMNS, SimulationError  # noqa: E402
from gearplay.scenario import ScenarioError, load_scenario  # noqa: E402

#: the seed of the suite's cases (the 10,000-case campaign of docs/reliability.md uses seed 1)
SEED = 18
#: a case slower than this [s] counts as a hang here (in-process; the campaign's worker enforces its limit)
HANG_S = 15.0


def _run_in_process(case: dict) -> tuple[str, str]:
    """A campaign case in this process: the library paths through fc.run_case, the CLI through main()."""
    if case["path"] != "cli":
        return fc.run_case(case)
    err = io.StringIO()
    with tempfile.TemporaryDirectory() as d, contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        out = os.path.join(d, "out")
        try:
            rc = main(fc.cli_args(case, out))
        except Exception as exc:  # noqa: BLE001 - a traceback out of main is the finding
            return "unhandled", f"{type(exc).__name__}: {exc}"
        wrote = os.path.isfile(os.path.join(out, "trajectory.csv"))
    return fc.classify_cli(rc, err.getvalue(), wrote)


def _check(case: dict) -> None:
    t0 = time.perf_counter()
    cls, detail = _run_in_process(case)
    if time.perf_counter() - t0 > HANG_S:
        # the first run of a case may compile its loop (tens of seconds on a cold numba cache, as in CI):
        # time it again, compiled; only a second slow run is a hang
        t0 = time.perf_counter()
        cls, detail = _run_in_process(case)
        if time.perf_counter() - t0 > HANG_S:
            cls, detail = "hang", f"took {time.perf_counter() - t0:.1f} s (compiled)"
    event(f"{case['path']}: {cls}")
    assert cls in ("ok", "rejected"), f"{cls}: {detail}\n{fuzz_campaign.reproducer(case)}"


@settings(max_examples=40, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(index=st.integers(0, 2**31 - 1))
def test_campaign_cases_are_ok_or_clean_rejections(index):
    _check(fc.draw_case(SEED, index, cli_share=0.1))


@pytest.mark.slow
def test_campaign_1000_cases_through_the_worker():
    res = fuzz_campaign.campaign(1000, SEED + 1, limit=30.0)
    bad = [r for r in res["records"] if r["cls"] not in ("ok", "rejected")]
    assert not bad, fuzz_campaign.report({**res, "records": bad})
    n_ok = sum(r["cls"] == "ok" for r in res["records"])
    assert n_ok > 250  # the campaign runs simulations, not just rejections


# ----------------------------------------------------------------------------
# the cases cover what they claim
# ----------------------------------------------------------------------------
def test_cases_are_reproducible_and_cover_every_key_and_path():
    a = [fc.draw_case(3, i) for i in range(700)]  # 500 already draw every key (measured); 4 ms a case
    assert a[:50] == [fc.draw_case(3, i) for i in range(50)]
    assert {c["path"] for c in a} == set(fc.PATHS) and {c["family"] for c in a} == {"fuzz", "valid", "passive"}
    drawn = {k.split("[")[0] for c in a for k, _ in c["keys"]}
    documented = {k.replace("[]", "") for k in fc.numeric_ranges()} | set(fc.ENUM_KEYS)
    documented = {k for k in documented if ".<field>" not in k}
    assert documented - drawn == set()
    assert {c["scenario"] for c in a} == set(gearplay.scenario.builtin_scenarios())
    vals = [v for c in a for k, v in c["keys"][1:] if k.startswith("plant.")]
    assert any(isinstance(v, float) and math.isnan(v) for v in vals) and any(isinstance(v, str) for v in vals)
    assert any(v == math.inf for v in vals) and any(isinstance(v, float) and v < 0 for v in vals)
    backlash = [v for c in a for k, v in c["keys"][1:] if k == "plant.backlash"]
    assert any(v == 0.0 for v in backlash) and any(isinstance(v, float) and 0 < v < 10 for v in backlash)


# ----------------------------------------------------------------------------
# the classifier can fail
# ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def contact_run():
    """physical-test1 for 0.3 s: a finished run with backlash and contact rows."""
    res = gearplay.simulate(load_scenario("physical-test1", {"simulation.duration": 0.3}))
    assert (res.plant_mode != 0).any() and (res.plant_mode == 0).any()
    return res


@pytest.fixture(scope="module")
def passive_run():
    """No input at all (kind none, no load torque) from a moving initial state: energy only falls."""
    sc = load_scenario("physical-test1", {"simulation.duration": 0.3, "controller.kind": "none",
                                          "disturbance.kind": "none", "simulation.initial_state": [0.0, 3.0, 0.0, 0.0],
                                          "plant.restitution": 0.5})
    return gearplay.simulate(sc)


def _with(res, col: str, rows, value=None, add=None):
    data = res.data.copy()
    j = COLUMNS.index(col)
    if add is not None:
        data[rows, j] += add
    else:
        data[rows, j] = value
    return dataclasses.replace(res, data=data)


def test_classifier_passes_valid_runs(contact_run, passive_run):
    for res in (contact_run, passive_run):
        assert fc.classify_result(res, gearplay.metrics(res))[0] == "ok"


def test_classifier_says_nonsense_for_nan_and_inf(contact_run):
    for col, v in (("theta_m", math.nan), ("omega_l", math.inf), ("torque", -math.inf), ("t", math.nan)):
        cls, detail = fc.classify_result(_with(contact_run, col, 7, v), None)
        assert cls == "nonsense" and "finite" in detail, (col, detail)


def test_classifier_says_nonsense_for_a_gap_beyond_beta(contact_run):
    beta, N = contact_run.scenario.plant.backlash, contact_run.scenario.plant.gear_ratio
    k = int(np.flatnonzero(contact_run.plant_mode != 0)[0])
    cls, detail = fc.classify_result(_with(contact_run, "theta_m", k, add=1e-3 * beta), None)
    assert cls == "nonsense" and "gap" in detail, detail
    free = int(np.flatnonzero(contact_run.plant_mode == 0)[0])  # a backlash row pushed through the flank
    cls, detail = fc.classify_result(_with(contact_run, "theta_l", free, add=-3 * beta / N), None)
    assert cls == "nonsense" and "beyond beta" in detail, detail


def test_classifier_says_nonsense_for_speeds_that_differ_in_rigid_contact(contact_run):
    k = np.flatnonzero(contact_run.plant_mode != 0)[:3]
    cls, detail = fc.classify_result(_with(contact_run, "omega_m", k, add=1e-3), None)
    assert cls == "nonsense" and "rigid contact" in detail, detail


def test_classifier_says_nonsense_for_energy_rising_without_input(passive_run):
    assert violations(passive_run) == []
    n = passive_run.data.shape[0]
    data = passive_run.data.copy()
    data[n // 2:, COLUMNS.index("omega_l")] *= 1.01  # the load speeds up by itself
    data[n // 2:, COLUMNS.index("omega_m")] *= 1.01
    cls, detail = fc.classify_result(dataclasses.replace(passive_run, data=data), None)
    assert cls == "nonsense" and "energy" in detail, detail


def test_classifier_says_nonsense_for_nan_metrics_and_a_torque_beyond_the_limit(contact_run):
    m = gearplay.metrics(contact_run)
    bad = {**m, "load_tracking": {**m["load_tracking"], "rms": math.nan}}
    cls, detail = fc.classify_result(contact_run, bad)
    assert cls == "nonsense" and "load_tracking.rms" in detail
    hidden = {**m, "motor_torque": {**m["motor_torque"], "rms": None}}  # metrics() maps non-finite to None
    assert fc.classify_result(contact_run, hidden)[0] == "nonsense"
    limit = contact_run.scenario.controller.torque_limit
    cls, detail = fc.classify_result(_with(contact_run, "torque", 5, 1.75 * limit), None)
    assert cls == "nonsense" and "torque limit" in detail, detail


def test_exception_classes():
    assert fc.classify_exception(ScenarioError("plant.backlash: must be >= 0 (got -1.0)"))[0] == "rejected"
    assert fc.classify_exception(SimulationError("simulation stopped at t = 1 s: ..."))[0] == "rejected"
    assert fc.classify_exception(ValueError("controller.design.bandwidth: must be in [1e-06, 1e+09]"))[0] == "rejected"
    assert fc.classify_exception(ValueError("sensors / actuator: the chain runs on the compiled engine"))[0] == "rejected"
    assert fc.classify_exception(ValueError("math domain error"))[0] == "unhandled"
    assert fc.classify_exception(ScenarioError("plant.backlash: two\nlines"))[0] == "unhandled"
    assert fc.classify_exception(ZeroDivisionError("float division by zero"))[0] == "unhandled"
    assert fc.classify_exception(TypeError("'<' not supported"))[0] == "unhandled"
    assert fc.classify_cli(0, "", True)[0] == "ok"
    assert fc.classify_cli(2, "gearplay: plant.backlash: must be >= 0 (got -1.0)\n", False)[0] == "rejected"
    assert fc.classify_cli(2, "gearplay: a\ngearplay: b\n", False)[0] == "unhandled"
    assert fc.classify_cli(1, "Traceback (most recent call last):\n  ...\nKeyError: 'x'\n", False)[0] == "unhandled"
    assert fc.classify_cli(0, "", False)[0] == "unhandled"  # exit 0 without the outputs
