"""gearplay experiment: the design's numbers, the simulated log, the command's files and errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gearplay.apps.cli import main
from gearplay.identify.experiment import MULTISINE_PEAK, design_experiment, excitation, simulate_experiment
from gearplay.identify.log import quantum_of, read_log
from gearplay.scenario import load_scenario


def test_design_from_rough_values():
    sc = load_scenario("realistic-test1")
    exp = design_experiment(sc, duration=20.0)
    p = sc.plant
    J, N = p.J, p.gear_ratio
    wk = exp.keeper_bandwidth
    assert wk == pytest.approx(2 * math.pi * 1.0)  # 1 Hz: the mesh guess (34 Hz) / 20 is above it
    assert (exp.K_p, exp.K_d) == pytest.approx((J * wk ** 2, 2 * J * wk))
    assert 2 * N * exp.amplitude == pytest.approx(8 * p.backlash)  # stroke: 8 beta, the gap crossed each half period
    assert exp.period == pytest.approx(5.0)
    f = np.asarray(exp.frequencies)
    assert f.min() >= 3.0 - 1e-12 and f.max() <= 3 * 34.1 + 1 and np.all(f == np.round(f))  # 1 Hz grid
    u = excitation(exp, int(exp.sample_rate))  # one period of the 1 Hz grid
    assert np.max(np.abs(u)) == pytest.approx(MULTISINE_PEAK * exp.torque_limit, rel=1e-9)
    assert exp.planned_peak_torque < exp.torque_limit
    assert exp.crossing_speed == pytest.approx(N * exp.amplitude * 2 * math.pi / exp.period)


def test_design_needs_a_torque_limit():
    with pytest.raises(ValueError, match="controller.torque_limit"):
        design_experiment(load_scenario("paper-test1"))


def test_simulated_log_is_a_log_of_encoder_readings():
    sc = load_scenario("realistic-test1")
    exp = design_experiment(sc, duration=2.0)
    res, log = simulate_experiment(sc, exp)
    n = len(log["t"])
    assert n == int(2.0 * 1e4) - sc.sensors.delay - 1
    assert quantum_of(log["theta_m"]) == pytest.approx(2 * math.pi / 2 ** 16, rel=1e-9)
    assert quantum_of(log["theta_l"]) == pytest.approx(2 * math.pi / 2 ** 18, rel=1e-9)
    # the reading at t_k is the counter of the true angle at t_k
    q = 2 * math.pi / 2 ** 16
    np.testing.assert_allclose(log["theta_m"], np.floor(res.theta_m[:n] / q) * q, atol=1e-12)
    assert np.max(np.abs(log["torque"])) <= sc.controller.torque_limit + 1e-12


def test_command_writes_the_experiment(tmp_path, capsys):
    out = tmp_path / "exp"
    assert main(["experiment", "realistic-test1", "--duration", "2", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["experiment.csv", "experiment.json", "log.csv"]
    rec = json.loads((out / "experiment.json").read_text())
    assert rec["keeper"]["K_p_nm_per_rad"] > 0 and len(rec["excitation"]["frequencies_hz"]) == len(rec["excitation"]["phases_rad"])
    log = read_log(out / "log.csv")
    assert log.has_load and log.rate == pytest.approx(1e4)
    plan = np.loadtxt(out / "experiment.csv", delimiter=",", skiprows=1)
    assert plan.shape[1] == 3 and plan[0, 1] == 0.0  # the reference starts at rest


def test_command_bad_scenario_is_one_line(tmp_path, capsys):
    out = tmp_path / "exp"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["experiment", "paper-test1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gearplay: controller.torque_limit")
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
