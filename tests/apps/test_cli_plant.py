"""``gearplay run`` / ``show`` with the plant keys of issue 11 and the [sensors] / [actuator] keys of issue 12:
bad input is one line naming the field, exit 2, nothing written; show prints the mesh."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from gearplay.apps.cli import main
from gearplay.model import mesh
from gearplay.scenario import load_scenario

ELASTIC = ["--set", "plant.contact=elastic", "--set", "plant.mesh_stiffness=5000", "--set", "plant.mesh_damping_ratio=0.05"]

BAD = [
    (["--set", "plant.contact=elastic", "--set", "plant.mesh_stiffness=-5"], "plant.mesh_stiffness: must be >= 0 (got -5)"),
    (["--set", "plant.contact=elastic", "--set", "plant.mesh_stiffness=5", "--set", "plant.mesh_damping=-1"],
     "plant.mesh_damping: must be >= 0 (got -1)"),
    (["--set", "plant.load_coulomb=0.02", "--set", "plant.load_static=0.01"],
     "plant.load_static: breakaway friction 0.01 N m is below load_coulomb = 0.02 N m"),
    (["--set", "plant.mesh_stiffness=5000"], 'plant.mesh_stiffness: only used with contact = "elastic" (contact is "rigid")'),
    (["--set", "plant.contact=paper", "--set", "plant.mesh_damping=1"], 'plant.mesh_damping: only used with contact = "elastic"'),
    (["--set", "plant.mesh_frequency=200"], 'plant.mesh_frequency: only used with contact = "elastic"'),
    (["--set", "plant.contact=elastic"], 'plant.mesh_stiffness: required with contact = "elastic"'),
    (["--set", "plant.motor_coulomb=nan"], "plant.motor_coulomb: must be finite (got nan)"),
    (["--set", "plant.load_coulomb=inf"], "plant.load_coulomb: must be finite (got inf)"),
    (["--set", "plant.load_static=nan"], "plant.load_static: must be finite (got nan)"),
    (["--set", "plant.stribeck_velocity=0.1"], "plant.stribeck_velocity: a Stribeck curve needs"),
    ([*ELASTIC, "--set", "plant.mesh_frequency=100"],
     "plant.mesh_frequency: give plant.mesh_stiffness or plant.mesh_frequency, not both"),
    # issue 12: the measurement and actuation chain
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


@pytest.mark.parametrize("extra, expected", BAD, ids=[e for _, e in BAD])
def test_show_rejects_in_one_line(capsys, extra, expected):
    assert main(["show", "physical-test1", *extra]) == 2
    assert _one_line(capsys).startswith(expected)


def _plant_file(tmp_path: Path, lines: str) -> Path:
    f = tmp_path / "sc.toml"
    f.write_text("[plant]\nmotor_inertia = 0.02\nload_inertia = 0.165\nmotor_damping = 0.002\nload_damping = 0.007\n"
                 "gear_ratio = 4\nbacklash = 0.1\n" + lines)
    return f


@pytest.mark.parametrize("lines, expected", [
    ('contact = "elastic"\nmesh_stiffness = 5000\nmesh_frequency = 30\n',
     "plant.mesh_frequency: give plant.mesh_stiffness or plant.mesh_frequency, not both"),
    ('contact = "elastic"\nmesh_frequency = 30\nmesh_damping = 1\nmesh_damping_ratio = 0.1\n',
     "plant.mesh_damping_ratio: give plant.mesh_damping or plant.mesh_damping_ratio, not both"),
    ('mesh_damping_ratio = 0.1\n', 'plant.mesh_damping_ratio: only used with contact = "elastic" (contact is "rigid")'),
    ('contact = "elastic"\nmesh_stiffness = -1\n', "plant.mesh_stiffness: must be >= 0 (got -1)"),
    ('load_coulomb = 0.02\nload_static = 0.015\n', "plant.load_static: breakaway friction 0.015 N m is below"),
])
def test_scenario_file_rejections(capsys, tmp_path, lines, expected):
    f = _plant_file(tmp_path, lines)
    assert main(["show", str(f)]) == 2
    assert _one_line(capsys).startswith(expected)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out)]) == 2
    assert _one_line(capsys).startswith(expected) and not out.exists()


def test_show_prints_the_mesh_and_loads_back(capsys, tmp_path):
    f = _plant_file(tmp_path, 'contact = "elastic"\nmesh_frequency = 200.0\nmesh_damping_ratio = 0.05\n'
                              "load_coulomb = 0.02\nload_static = 0.03\nstribeck_velocity = 0.01\n")
    assert main(["show", str(f)]) == 0
    text = capsys.readouterr().out
    data = tomllib.loads(text)
    sc = load_scenario(f)
    assert data["plant"]["mesh_stiffness"] == sc.plant.mesh_stiffness and "mesh_frequency" not in data["plant"]
    assert "#   contact frequency     f_n  = 200 Hz" in text
    assert "#   damping ratio         zeta = 0.05 " in text
    e = mesh.restitution_of_damping_ratio(0.05)
    assert f"#   effective restitution e    = {e:.6g} " in text and f"{e:.6g}" == "0.858758"
    assert "#   mesh period           1/f_n = 0.005 s" in text
    shown = tmp_path / "shown.toml"
    shown.write_text(text)
    assert load_scenario(shown) == sc


def test_show_of_a_rigid_scenario_has_no_mesh_comments(capsys):
    assert main(["show", "physical-test1"]) == 0
    assert "f_n" not in capsys.readouterr().out


def test_run_realistic_writes_the_sensing_columns(tmp_path):
    out = tmp_path / "out"
    assert main(["run", "realistic-test1", "--set", "simulation.duration=0.2", "--out", str(out), "--no-plot"]) == 0
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    for name in ("theta_m_meas", "theta_l_est", "mode_est", "motor_torque"):
        assert name in header
