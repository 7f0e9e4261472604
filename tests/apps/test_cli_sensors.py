"""``gearplay run`` with [sensors] / [actuator] (issue 12): bad input is one line naming the field, exit 2, nothing written."""

from __future__ import annotations

import pytest

from gearplay.apps.cli import main

BAD = [
    (["--set", "sensors.motor_counts=3"], "sensors.motor_counts: must be 0 (the exact angle) or >= 4 counts per revolution (got 3)"),
    (["--set", "sensors.load_counts=-8"], "sensors.load_counts: must be >= 0 (got -8)"),
    (["--set", "sensors.motor_noise=-0.001"], "sensors.motor_noise: must be >= 0 (got -0.001)"),
    (["--set", "sensors.load_noise=nan"], "sensors.load_noise: must be finite (got nan)"),
    (["--set", "sensors.delay=1001"], "sensors.delay: must be <= 1000 (got 1001)"),
    (["--set", "sensors.delay=1.5"], "sensors.delay: must be an integer (got 1.5)"),
    (["--set", "actuator.lag=0"], "actuator.lag: must be > 0 (got 0)"),
    (["--set", "actuator.lag=-1e-3"], "actuator.lag: must be > 0 (got -0.001)"),
    (["--set", "actuator.rate_limit=0"], "actuator.rate_limit: must be > 0 (got 0)"),
    (["--set", "sensors.gain=2"], "sensors.gain: unknown key"),
    (["--set", "controller.sample_rate=0", "--set", "controller.kind=paper-smc", "--set", "sensors.delay=0"],
     "sensors: measured (encoder) feedback needs sampled control, controller.sample_rate > 0"),
    (["--set", "controller.sample_rate=0", "--set", "controller.kind=paper-smc", "--set", "actuator.lag=1e-3"],
     "actuator: the current-loop lag and rate limit need sampled control"),
]


def _one_line(capsys) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearplay: "), cap.err
    assert "Traceback" not in cap.err and cap.out == ""
    return lines[0][len("gearplay: "):]


@pytest.mark.parametrize("extra, expected", BAD, ids=[e for _, e in BAD])
def test_run_rejects_in_one_line_and_writes_nothing(capsys, tmp_path, extra, expected):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("keep\n")
    assert main(["run", "physical-test1", "--set", "simulation.duration=0.01", *extra, "--out", str(out), "--no-plot"]) == 2
    assert _one_line(capsys).startswith(expected)
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"] and (out / "keep.txt").read_text() == "keep\n"


def test_run_realistic_writes_the_sensing_columns(tmp_path):
    out = tmp_path / "out"
    assert main(["run", "realistic-test1", "--set", "simulation.duration=0.2", "--out", str(out), "--no-plot"]) == 0
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    for name in ("theta_m_meas", "theta_l_est", "mode_est", "motor_torque"):
        assert name in header
