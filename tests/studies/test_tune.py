"""gearplay tune: the tuned design is better on the set, requirements, determinism, resume, the files, bad input."""

import json
import os
import shutil

import pytest

from gearplay.apps.cli import main
from gearplay.scenario import load_scenario
from gearplay.studies.journal import JOURNAL_DIR
from gearplay.studies.plans import PlanError
from gearplay.studies.tune_space import tune_keys

SHORT = ["--set", "simulation.duration=1.5", "--set", "simulation.output_rate=200"]
# pid on the rigid-contact plant, 1.5 s runs: a tune of ~150 runs takes a few seconds
BASE = ["physical-test1", "--controller", "pid", "--metric", "load_tracking.rms", *SHORT, "--check-draws", "6",
        "--rounds", "2"]


def tune(tmp_path, *args, out="out", quiet=True):
    return main(["tune", *BASE, *args, "--out", str(tmp_path / out)] + (["--quiet"] if quiet else []))


def doc(out, strip=True):
    d = json.loads((out / "tune.json").read_text())
    if strip:
        d.pop("execution")
        d["runs"].pop("from_journal")
    return d


def snapshot(d):
    return {p: open(os.path.join(r, p), "rb").read() for r, _, fs in os.walk(d) for p in fs}


def test_tuning_a_mistuned_pid_finds_a_better_design_and_writes_the_files(tmp_path, capsys):
    # speed_bandwidth = 4 rad/s is far below the default 20: the rms on the set is about twice the tuned one
    assert tune(tmp_path, "--keys", "speed_bandwidth:3:150,position_factor", "--set", "controller.design.speed_bandwidth=4",
                "--budget", "160", "--workers", "2", quiet=False) == 0
    out = tmp_path / "out"
    assert sorted(os.listdir(out)) == [JOURNAL_DIR, "convergence.png", "tune.html", "tune.json", "tuned.toml"]
    d = doc(out)
    before, after = d["before"]["set"]["objective"], d["after"]["set"]["objective"]
    assert after < 0.7 * before, (before, after)
    assert d["after"]["check"]["objective"] < 0.7 * d["before"]["check"]["objective"]
    assert d["keys"][0]["untuned"] == 4.0 and d["tuned_design"]["speed_bandwidth"] > 8.0
    assert len(d["set"]) == 5 and d["history"] and d["rounds"][0]["worst_case"]["evaluations"] > 0
    assert d["runs"]["tuning"] <= 160 and d["runs"]["check"] == 12
    # tuned.toml is the scenario with the tuned design: it runs as is and gives the tuned nominal value
    tuned = load_scenario(str(out / "tuned.toml"))
    assert dict(tuned.controller.options)["speed_bandwidth"] == d["tuned_design"]["speed_bandwidth"]
    assert tuned.controller.kind == "pid" and tuned.simulation.duration == 1.5
    assert main(["run", str(out / "tuned.toml"), "--out", str(tmp_path / "run"), "--no-plot"]) == 0
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["load_tracking"]["rms"] <= after  # the nominal plant is in the set
    html = (out / "tune.html").read_text()
    assert "convergence.png" in html and "before / after" in html
    text = capsys.readouterr().out
    assert "worst of load_tracking.rms: set" in text and "wrote convergence.png" in text


def test_a_requirement_moves_the_design_and_is_met_on_every_plant(tmp_path):
    # faster speed loops track better but land harder: at most 1.2 rad/s forces a slower loop than the default
    keys = ["--keys", "speed_bandwidth:3:150", "--budget", "120"]
    assert tune(tmp_path, *keys, out="free") == 0
    assert tune(tmp_path, *keys, "--require", "max_impact_velocity<=1.2", out="req") == 0
    free, req = doc(tmp_path / "free"), doc(tmp_path / "req")
    r = req["after"]["set"]["requirements"][0]
    assert r["require"] == "max_impact_velocity<=1.2" and r["met"] and r["worst"] <= 1.2
    assert not req["before"]["set"]["requirements"][0]["met"]  # the default design lands too hard
    assert req["after"]["set"]["feasible"] and not req["notes"]
    assert req["tuned_design"]["speed_bandwidth"] < free["tuned_design"]["speed_bandwidth"]
    assert req["after"]["set"]["objective"] > free["after"]["set"]["objective"]  # the constraint costs rms


def test_a_requirement_no_design_meets_is_reported_with_the_best_found(tmp_path, capsys):
    assert tune(tmp_path, "--keys", "speed_bandwidth:3:150", "--budget", "100", "--require", "load_tracking.rms<=1e-6",
                quiet=False) == 0
    d = doc(tmp_path / "out")
    r = d["after"]["set"]["requirements"][0]
    assert not r["met"] and not d["after"]["set"]["feasible"] and r["worst"] > 1e-3
    assert len(d["notes"]) == 1 and d["notes"][0].startswith("no design found meets load_tracking.rms<=1e-06")
    assert "no design found meets" in capsys.readouterr().out


def test_the_same_seed_gives_the_same_tune_in_1_and_2_workers(tmp_path):
    args = ["--keys", "speed_bandwidth,position_factor", "--budget", "130", "--seed", "5"]
    assert tune(tmp_path, *args, "--workers", "1", out="a") == 0
    assert tune(tmp_path, *args, "--workers", "2", out="b") == 0
    assert doc(tmp_path / "a") == doc(tmp_path / "b")
    assert (tmp_path / "a" / "tuned.toml").read_bytes() == (tmp_path / "b" / "tuned.toml").read_bytes()
    assert tune(tmp_path, "--keys", "speed_bandwidth,position_factor", "--budget", "130", "--seed", "6", out="c") == 0
    assert doc(tmp_path / "c")["set"] != doc(tmp_path / "a")["set"]  # another seed draws other plants


def test_resume_continues_an_interrupted_tune(tmp_path):
    args = ["--keys", "speed_bandwidth:3:150", "--budget", "100", "--workers", "2"]
    assert tune(tmp_path, *args, out="a") == 0
    a = tmp_path / "a"
    lines = (a / JOURNAL_DIR / "runs.jsonl").read_text().splitlines(keepends=True)
    d = tmp_path / "d"
    shutil.copytree(a / JOURNAL_DIR, d / JOURNAL_DIR)
    (d / JOURNAL_DIR / "runs.jsonl").write_text("".join(lines[:30]) + lines[30][:15])  # killed mid-line
    meta = json.loads((d / JOURNAL_DIR / "study.json").read_text())
    (d / JOURNAL_DIR / "study.json").write_text(json.dumps(dict(meta, complete=False)))
    assert tune(tmp_path, *args, out="d") == 2  # not overwritten without --resume
    assert tune(tmp_path, *args, "--resume", out="d") == 0
    assert doc(d) == doc(a)
    assert json.loads((d / "tune.json").read_text())["execution"]["from_journal"] == 30
    assert len((d / JOURNAL_DIR / "runs.jsonl").read_text().splitlines()) == len(lines)
    # another tune is not resumed into the folder
    assert tune(tmp_path, "--keys", "speed_bandwidth:3:100", "--budget", "100", "--resume", out="d") == 2


def test_default_keys_and_search_ranges():
    pid = {k.name: k for k in tune_keys(load_scenario("realistic-test1", {"controller.kind": "pid"}), None)}
    assert list(pid) == ["speed_bandwidth", "position_factor", "speed_filter", "backlash_compensation", "torque_margin",
                         "design_torque"]
    wv = pid["speed_bandwidth"]  # declared (0, 1e9]: around the derived 20 rad/s, log scale
    assert (wv.lo, wv.hi, wv.log, wv.untuned) == (2.0, 200.0, True, 20.0)
    assert pid["speed_filter"].untuned == 500.0 and pid["speed_filter"].hi == 5000.0  # f_s / 20
    bc = pid["backlash_compensation"]
    assert (bc.lo, bc.hi, bc.log) == (0.0, 0.2, False)  # [0, 2 beta], linear
    assert pid["position_factor"].lo > 1.0  # the open bound is kept out
    tm = pid["torque_margin"]
    assert (tm.lo, tm.hi, tm.log) == (0.001, 1.0, True)  # declared, three decades
    k = tune_keys(load_scenario("physical-test1", {"controller.kind": "pid"}), "speed_bandwidth:5:50")[0]
    assert (k.lo, k.hi, k.origin) == (5.0, 50.0, "--keys")
    assert k.value(0.0) == 5.0 and k.value(1.0) == 50.0 and k.value(0.5) == pytest.approx(50 ** 0.5 * 5 ** 0.5)
    assert k.position(k.value(0.3)) == pytest.approx(0.3)
    hy = {k.name: k for k in tune_keys(load_scenario("realistic-test1"), None)}
    assert hy["landing_speed"].untuned == 0.01 and hy["bandwidth"].log


@pytest.mark.parametrize("extra, expected", [
    (["--keys", "bogus"], "--keys bogus: unknown design key of pid (known: speed_bandwidth, "),
    (["--keys", "bandwidth"], "--keys bandwidth: a design key of hybrid-smc, not of pid"),
    (["--keys", "step_profile"], "--keys step_profile: not a numeric design key (bool)"),
    (["--keys", "speed_bandwidth:50:5"], "--keys 'speed_bandwidth:50:5': need finite LO < HI"),
    (["--keys", "speed_bandwidth:0:5"], "--keys 'speed_bandwidth:0:5': controller.design.speed_bandwidth: must be in"),
    (["--keys", "speed_bandwidth:1"], "--keys 'speed_bandwidth:1': expected NAME or NAME:LO:HI"),
    (["--keys", "speed_bandwidth,speed_bandwidth"], "--keys speed_bandwidth: given twice"),
    (["--require", "load_tracking.rms=<1"], "--require 'load_tracking.rms=<1': expected METRIC<=VALUE"),
    (["--require", "bogus<=1"], "--require bogus: not a metric of this scenario"),
    (["--budget", "0"], "--budget: must be an integer >= 1 (got 0)"),
    (["--budget", "20"], "--budget: must be >= "),
    (["--controller", "lqr"], "--controller 'lqr': unknown 'lqr' (known: paper-smc, hybrid-smc, pid"),
    (["--draws", "-1"], "--draws: must be an integer >= 0"),
    (["--workers", "0"], "--workers: must be >= 1"),
    (["--set", "plant.bogus=1"], "plant.bogus: unknown key"),
], ids=lambda v: v if isinstance(v, str) else " ".join(v))
def test_bad_input_is_one_line_and_leaves_out_alone(tmp_path, capsys, extra, expected):
    out = tmp_path / "out"
    out.mkdir()
    (out / "tune.json").write_text("old\n")
    capsys.readouterr()
    assert tune(tmp_path, *extra) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gearplay: {expected}") and err.count("\n") == 1 and "Traceback" not in err, err
    assert snapshot(out) == {"tune.json": b"old\n"}


def test_bad_metric_stat_and_out(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    for argv, expected in [
        (["tune", *BASE[:3], "--metric", "bogus", *SHORT, "--out", str(tmp_path / "o")], "--metric bogus: not a metric"),
        (["tune", *BASE, "--stat", "median", "--out", str(tmp_path / "o")], "argument --stat: invalid choice"),
        (["tune", *BASE, "--out", str(f)], f"--out {f}: exists and is not a directory"),
        (["tune", *BASE, "--out", str(f / "sub")], f"--out {f / 'sub'}: "),
        (["tune", "physical-test1", "--metric", "load_tracking.rms", "--set", "uncertainty.rel={}", "--out",
          str(tmp_path / "o")], "gearplay tune: the scenario has no [uncertainty] distributions"),
    ]:
        capsys.readouterr()
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith(f"gearplay: {expected}") and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists() and f.read_text() == "x"


def test_a_tune_on_a_dask_cluster_is_the_local_tune(tmp_path):
    distributed = pytest.importorskip("distributed")
    args = ["--keys", "speed_bandwidth:3:150", "--budget", "100"]
    assert tune(tmp_path, *args, "--workers", "2", out="local") == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0") as cluster:
        assert tune(tmp_path, *args, "--scheduler", cluster.scheduler_address, out="dask") == 0
    assert json.loads((tmp_path / "dask" / "tune.json").read_text())["execution"]["backend"] == "dask"
    assert doc(tmp_path / "dask") == doc(tmp_path / "local")
