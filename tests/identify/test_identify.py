"""gearplay identify on one short log of the independent simulator, its files, and its bad inputs."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import truth
from gearplay.apps.cli import main
from gearplay.identify.fit import identify
from gearplay.identify.log import DriveLog, LogError
from gearplay.scenario import load_scenario

RATE = 2500.0
DUR = 4.0
PLANT = truth.TruePlant(J_m=0.02, J_l=0.165, B_m=0.002, B_l=0.007, N=4.0, beta=0.1, F_m=0.004, F_l=0.02,
                        eps_m=3e-5, eps_l=3e-5)  # rigid teeth, steep tanh friction


@pytest.fixture(scope="module")
def short_log(tmp_path_factory):
    """4 s at 2.5 kHz: a PD keeper on sine reversals (motor stroke 8 beta, 1.6 s period) plus a multisine."""
    J = PLANT.J_m + PLANT.J_l / 16
    w = 2 * math.pi * 1.5
    rig = truth.Rig(sample_rate=RATE, duration=DUR, torque_limit=0.4, K_p=J * w * w, K_d=1.4 * J * w, speed_filter=30.0,
                    ref_amplitude=0.1, ref_period=1.6)
    d, X = truth.simulate_log(PLANT, rig, u_ff=truth.multisine(DUR, RATE, 3.0, 60.0, 0.02, seed=3), seed=3)
    path = tmp_path_factory.mktemp("log") / "log.csv"
    truth.write_csv(path, d)
    return path


@pytest.fixture(scope="module")
def identified(short_log, tmp_path_factory):
    """The outputs of ``gearplay identify`` on the short log."""
    out = tmp_path_factory.mktemp("id") / "id"
    rc = main(["identify", str(short_log), "--out", str(out), "--model", "rigid", "--fix", "plant.gear_ratio=4",
               "--bootstrap", "100"])
    assert rc == 0
    return out


def test_short_log_recovers_the_plant(identified):
    """The estimates ``gearplay identify`` wrote for the short log (one fit serves this test and the files')."""
    est = json.loads((identified / "identification.json").read_text())["estimates"]
    v = {k: e["value"] for k, e in est.items()}
    assert v["backlash"] == pytest.approx(0.1, rel=0.02)
    assert v["motor_inertia"] == pytest.approx(0.02, rel=0.05)
    assert v["load_inertia"] == pytest.approx(0.165, rel=0.05)
    assert v["motor_coulomb"] == pytest.approx(0.004, rel=0.2)
    assert v["load_coulomb"] == pytest.approx(0.02, rel=0.2)
    for k, e in est.items():  # every interval is an interval about its estimate
        if e.get("identifiable"):
            lo, hi = e["ci95"]
            assert lo <= e["value"] <= hi
    assert sum(bool(e.get("identifiable")) for e in est.values()) >= 5
    assert json.loads((identified / "identification.json").read_text())["fit"]["nrmse"]["gap"] < 0.05


def test_command_writes_its_files(identified):
    out = identified
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(["identified.toml", "identification.json", "fit.png", "zoom.png", "residuals.png",
                            "estimates.png", "identification.html"])
    rec = json.loads((out / "identification.json").read_text())
    est = rec["estimates"]
    assert est["gear_ratio"]["fixed"] and est["backlash"]["identifiable"]
    assert est["backlash"]["ci95"][0] <= est["backlash"]["value"] <= est["backlash"]["ci95"][1]
    assert set(rec["fit"]["nrmse"]) == {"theta_m", "theta_l", "gap"}
    assert len(rec["correlation"]["matrix"]) == len(rec["correlation"]["keys"])
    assert rec["model"]["windows_used"] and rec["log"]["gap_crossings"] >= 2
    html = (out / "identification.html").read_text()
    assert html.count("data:image/png;base64,") == 4


def test_identified_scenario_runs_with_hybrid_smc(identified, tmp_path):
    sc = load_scenario(str(identified / "identified.toml"))
    rec = json.loads((identified / "identification.json").read_text())
    assert sc.controller.kind == "hybrid-smc" and sc.plant.backlash == pytest.approx(rec["estimates"]["backlash"]["value"])
    assert sc.sensors.motor_counts == 2 ** 16 and sc.sensors.load_counts == 2 ** 18
    run = tmp_path / "run"
    assert main(["run", str(identified / "identified.toml"), "--set", "simulation.duration=1", "--no-plot",
                 "--out", str(run)]) == 0
    assert json.loads((run / "metrics.json").read_text())["load_tracking"]["rms"] is not None


def _bad(tmp_path, cols):
    path = tmp_path / "bad.csv"
    names = list(cols)
    np.savetxt(path, np.column_stack([cols[c] for c in names]), delimiter=",", header=",".join(names), comments="")
    return path


@pytest.mark.parametrize("what, words", [
    ("monotonic", "no reversal"),
    ("quiet", "the torque is constant"),
    ("no_theta_m", "missing column 'theta_m'"),
])
def test_bad_log_is_one_line_and_out_untouched(tmp_path, capsys, what, words):
    t = np.arange(2000) / 1000.0
    cols = {"t": t, "torque": 0.01 * np.sin(7 * t), "theta_m": 0.5 * t, "theta_l": 0.125 * t - 0.02}
    if what == "quiet":
        cols["torque"] = np.zeros_like(t)
        cols["theta_m"] = np.sin(t * 3)
    if what == "no_theta_m":
        cols.pop("theta_m")
    out = tmp_path / "out"
    out.mkdir()
    (out / "identified.toml").write_text("old\n")
    assert main(["identify", str(_bad(tmp_path, cols)), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("gearplay: ") and words in err[0], err
    assert (out / "identified.toml").read_text() == "old\n" and len(list(out.iterdir())) == 1


def test_bad_options_are_one_line(short_log, tmp_path, capsys):
    for argv, words in ((["--fix", "plant.colour=3"], "--fix plant.colour"),
                        (["--fix", "plant.gear_ratio=abc"], "is not a number"),
                        (["--window", "-1"], "--window"),
                        (["--columns", "torque"], "--columns")):
        assert main(["identify", str(short_log), "--out", str(tmp_path / "o")] + argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err
    assert not (tmp_path / "o").exists()


def test_motor_only_without_gear_ratio_is_refused():
    t = np.arange(3000) / 1000.0
    log = DriveLog(t=t, torque=0.01 * np.sin(9 * t), theta_m=np.sin(2 * t), theta_l=None, source="m.csv")
    with pytest.raises(LogError, match="plant.gear_ratio"):
        identify(log)
