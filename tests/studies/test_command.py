"""gearplay study: the study kinds, the files, determinism (workers, backend, resume), bad input."""

import json
import os
import shutil
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

from gearplay.apps.cli import main
from gearplay.scenario import load_scenario
from gearplay.sim.run import simulate
from gearplay.results.measures import flatten_metrics, metrics
from gearplay.studies.journal import JOURNAL_DIR
from gearplay.studies.plans import monte_carlo_plan
from gearplay.studies.uncertainty import keep_nominal

SHORT = ["--set", "simulation.duration=1.5", "--set", "simulation.output_rate=200"]


def study(tmp_path, *args, out="out", quiet=True):
    argv = ["study", "physical-test1", *SHORT, *args, "--out", str(tmp_path / out)] + (["--quiet"] if quiet else [])
    return main(argv)


def table(out):
    return pq.read_table(str(out / "runs.parquet")).to_pylist()


def summary(out):
    s = json.loads((out / "summary.json").read_text())
    s.pop("execution")
    return s


def snapshot(d):
    return {p: open(os.path.join(r, p), "rb").read() for r, _, fs in os.walk(d) for p in fs}


def test_monte_carlo_files_and_rows(tmp_path):
    assert study(tmp_path, "--draws", "6", "--seed", "3", "--require", "load_tracking.rms<=0.012", "--workers", "2") == 0
    out = tmp_path / "out"
    names = sorted(p for p in os.listdir(out))
    assert names == [JOURNAL_DIR, "draws.csv", "hist_load_tracking.rms.png", "runs.parquet", "scatter.png", "study.html",
                     "summary.json", "worst.png"]
    rows = table(out)
    t = pq.read_table(str(out / "runs.parquet"))
    assert str(t.schema.field("run").type) == "int64" and [r["run"] for r in rows] == list(range(6))
    sc = load_scenario("physical-test1", {"simulation.duration": 1.5, "simulation.output_rate": 200})
    plan = monte_carlo_plan(sc, 6, 3)
    for r in rows:  # each row is the single simulation of its drawn scenario
        v = plan.values(r["run"])
        assert {k: r[k] for k in v} == v
        ref = flatten_metrics(metrics(simulate(plan.build(v, r["run"]))))
        assert r["status"] == "ok" and all(r[k] == ref[k] for k in ref if isinstance(ref[k], float))
    s = summary(out)
    rms = np.array([r["load_tracking.rms"] for r in rows])
    st = s["metrics"]["load_tracking.rms"]
    assert s["metric"] == "load_tracking.rms"  # runs shorter than 5 s: the fallback metric
    assert st["count"] == 6 and st["max"] == rms.max() and st["max_run"] == int(np.argmax(rms)) and st["min"] == rms.min()
    assert st["q50"] == pytest.approx(np.percentile(rms, 50)) and st["std"] == pytest.approx(rms.std(ddof=1))
    req = s["requirements"]
    fails = [r["run"] for r in rows if not r["load_tracking.rms"] <= 0.012]
    assert req["failing_runs"] == fails and req["pass_rate"] == pytest.approx(1 - len(fails) / 6)
    assert s["worst"]["run"] == int(np.argmax(rms))
    assert s["nominal"] == flatten_metrics(metrics(simulate(keep_nominal(sc))))
    html = (out / "study.html").read_text()
    assert all(f"src='{n}'" in html for n in s["figures"])
    csv_lines = (out / "draws.csv").read_text().splitlines()
    assert len(csv_lines) == 7 and csv_lines[0].startswith("run,plant.load_damping,")


def test_results_do_not_depend_on_workers_or_backend(tmp_path):
    assert study(tmp_path, "--draws", "5", "--workers", "1", out="a") == 0
    assert study(tmp_path, "--draws", "5", "--workers", "2", out="b") == 0
    assert study(tmp_path, "--draws", "5", "--workers", "2", "--backend", "processes", out="c") == 0
    a = tmp_path / "a"
    for other in ("b", "c"):
        assert table(tmp_path / other) == table(a) and summary(tmp_path / other) == summary(a)


def test_resume_ends_with_the_results_of_an_uninterrupted_study(tmp_path):
    assert study(tmp_path, "--draws", "8", "--workers", "2", out="a") == 0
    a = tmp_path / "a"
    # an interrupted study: a journal with the first 3 runs (and a torn 4th line), not complete
    d = tmp_path / "d"
    shutil.copytree(a / JOURNAL_DIR, d / JOURNAL_DIR)
    lines = (a / JOURNAL_DIR / "runs.jsonl").read_text().splitlines(keepends=True)
    (d / JOURNAL_DIR / "runs.jsonl").write_text("".join(lines[:3]) + lines[3][:20])
    meta = json.loads((d / JOURNAL_DIR / "study.json").read_text())
    (d / JOURNAL_DIR / "study.json").write_text(json.dumps(dict(meta, complete=False)))
    assert study(tmp_path, "--draws", "8", out="d") == 2  # refused without --resume: it would be lost
    assert study(tmp_path, "--draws", "8", "--resume", out="d") == 0
    assert table(d) == table(a) and summary(d) == summary(a)
    assert json.loads((d / "summary.json").read_text())["execution"]["from_journal"] == 3
    assert len((d / JOURNAL_DIR / "runs.jsonl").read_text().splitlines()) == 8
    # resuming a finished study runs nothing and writes the same files
    assert study(tmp_path, "--draws", "8", "--resume", out="d") == 0
    assert table(d) == table(a)


def test_a_different_study_is_not_resumed_into_the_same_folder(tmp_path, capsys):
    assert study(tmp_path, "--draws", "3") == 0
    before = snapshot(tmp_path / "out")
    capsys.readouterr()
    assert study(tmp_path, "--draws", "4", "--resume") == 2
    err = capsys.readouterr().err
    assert err.startswith("gearplay: --resume: ") and "holds a different study" in err and err.count("\n") == 1
    assert snapshot(tmp_path / "out") == before


def test_corners_are_ranked_and_name_the_worst(tmp_path, capsys):
    assert study(tmp_path, "--corners", "--workers", "2", quiet=False) == 0
    out = tmp_path / "out"
    rows = table(out)
    assert len(rows) == 16
    keys = ["plant.load_damping", "plant.load_inertia", "plant.motor_damping", "plant.motor_inertia"]
    sc = load_scenario("physical-test1")
    for r in rows:
        for k in keys:
            v0 = getattr(sc.plant, k.split(".")[1])
            assert r[k] in (pytest.approx(0.8 * v0), pytest.approx(1.2 * v0))
    assert len({tuple(r[k] for k in keys) for r in rows}) == 16
    s = summary(out)
    worst = max(rows, key=lambda r: r["load_tracking.rms"])
    assert s["ranking"][0]["run"] == worst["run"] == s["worst"]["run"]
    assert [x["value"] for x in s["ranking"]] == sorted((r["load_tracking.rms"] for r in rows), reverse=True)
    assert f"worst: run {worst['run']}" in capsys.readouterr().out
    assert "corners.png" in s["figures"]


def test_too_many_corners_need_force(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("gearplay.studies.plans.MAX_CORNER_KEYS", 3)
    assert study(tmp_path, "--corners") == 2
    assert capsys.readouterr().err == ("gearplay: --corners: 4 uncertain fields make 2^4 = 16 corners (more than 2^3); "
                                       "add --force to run them all\n")
    assert not (tmp_path / "out").exists()
    assert study(tmp_path, "--corners", "--force") == 0 and len(table(tmp_path / "out")) == 16


def test_sweep_grid_of_two_keys(tmp_path):
    assert study(tmp_path, "--sweep", "plant.backlash=0.05:0.15:3", "--sweep", "controller.torque_limit=0.3,0.5") == 0
    out = tmp_path / "out"
    rows = table(out)
    assert [(r["plant.backlash"], r["controller.torque_limit"]) for r in rows] == [
        (b, t) for b in (0.05, 0.1, 0.15) for t in (0.3, 0.5)]
    sc = load_scenario("physical-test1", {"simulation.duration": 1.5, "simulation.output_rate": 200})
    ref = load_scenario("physical-test1", {"simulation.duration": 1.5, "simulation.output_rate": 200, "plant.backlash": 0.15,
                                           "controller.torque_limit": 0.3, "controller.nominal": {"backlash": 0.1}})
    assert ref.controller.nominal == sc.plant  # the controller keeps its model
    assert rows[4]["load_tracking.rms"] == metrics(simulate(ref))["load_tracking"]["rms"]
    s = summary(out)
    assert len(s["table"]) == 6 and "sweep.png" in s["figures"]


def test_sobol_indices(tmp_path):
    assert study(tmp_path, "--sobol", "8", "--seed", "1", "--metric", "motor_torque.rms") == 0
    s = summary(tmp_path / "out")
    assert s["runs"] == 8 * (4 + 2)
    idx = {d["key"]: d for d in s["sobol"]["indices"]}
    assert set(idx) == {"plant.load_damping", "plant.load_inertia", "plant.motor_damping", "plant.motor_inertia"}
    assert all(np.isfinite(d["S1"]) and np.isfinite(d["ST"]) for d in idx.values())
    assert s["sobol"]["most_important"] == max(idx, key=lambda k: idx[k]["ST"])


def test_worst_case_search_is_seeded_and_bounded(tmp_path):
    assert study(tmp_path, "--worst-case", "--draws", "16", "--workers", "1", out="a") == 0
    assert study(tmp_path, "--worst-case", "--draws", "16", "--workers", "2", out="b") == 0
    a, b = tmp_path / "a", tmp_path / "b"
    assert table(a) == table(b) and summary(a) == summary(b)
    s = summary(a)
    rows = table(a)
    assert s["runs"] == len(rows) == s["search"]["evaluations"]
    worst = max(rows, key=lambda r: r["load_tracking.rms"])
    assert s["search"]["run"] == worst["run"] and s["search"]["value"] == worst["load_tracking.rms"]
    for k, lo, hi in [(k, *b) for k, b in zip(sorted(s["search"]["params"]), s["settings"]["box_bounds"])]:
        assert all(lo <= r[k] <= hi for r in rows)


@pytest.mark.parametrize("args, message", [
    (["--sweep", "plant.backlash"], "--sweep 'plant.backlash': expected KEY=START:STOP:COUNT"),
    (["--sweep", "plant.backlash=1:x:3"], "--sweep 'plant.backlash=1:x:3': START:STOP:COUNT needs"),
    (["--sweep", "plant.colour=1,2"], "--sweep plant.colour: unknown scenario field"),
    (["--require", "load_tracking.rms=<0.1"], "--require 'load_tracking.rms=<0.1': expected METRIC<=VALUE"),
    (["--require", "load_tracking.rmz<=0.1"], "--require load_tracking.rmz: not a metric of this scenario"),
    (["--sweep", "plant.backlash=0.02:0.2"], "--sweep 'plant.backlash=0.02:0.2': a range is START:STOP:COUNT"),
    (["--sweep", "plant.backlash=0.1:0.2:3:4"], "--sweep 'plant.backlash=0.1:0.2:3:4': a range is START:STOP:COUNT"),
    (["--metric", "nope"], "--metric nope: not a metric of this scenario"),
    (["--metric", ""], "--metric '': must be a metric name"),
    (["--metric", " "], "--metric ' ': must be a metric name"),
    (["--sobol", "6"], "--sobol: N must be a power of 2"),
    (["--corners", "--sobol", "8"], "--corners and --sobol: choose one study kind"),
    (["--set", "uncertainty.rel.restitution=0.5", "--set", "plant.restitution=0.9"],
     "uncertainty.rel.restitution: uniform 0.9 * (1 +/- 0.5)"),
    (["--scheduler", "localhost:8786"], "--scheduler 'localhost:8786': expected tcp://HOST:PORT"),
    (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9: cannot connect"),
])
def test_bad_input_is_one_line_and_leaves_out_alone(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    argv = ["study", "physical-test1", *SHORT, "--draws", "2", *args, "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gearplay: {message}") and err.count("\n") == 1, err
    assert sorted(os.listdir(out)) == ["keep.txt"]


def test_plain_progress_lines(capsys):
    from gearplay.studies.progress import make_progress

    with make_progress(4, 1, tty=False) as p:
        p.interval = 0.0
        p.advance()
    assert capsys.readouterr().out.startswith("  2/4 runs (50.0 %)")
    with make_progress(4, quiet=True) as p:
        p.advance()
    assert capsys.readouterr().out == ""


def _kill_a_worker_when_it_starts(times: int):
    """A thread that SIGKILLs ``times`` worker processes of this process, one at a time, as they appear."""
    import multiprocessing
    import signal
    import threading

    before = {p.pid for p in multiprocessing.active_children()}
    killed = []

    def hunt():
        deadline = time.time() + 60
        while len(killed) < times and time.time() < deadline:
            kids = [p for p in multiprocessing.active_children() if p.pid not in before and p.pid not in killed]
            if kids:
                time.sleep(0.3)  # let it take a chunk
                os.kill(kids[0].pid, signal.SIGKILL)
                killed.append(kids[0].pid)
                time.sleep(1.0)
            time.sleep(0.02)

    t = threading.Thread(target=hunt, daemon=True)
    t.start()
    return t, killed


def test_a_killed_worker_process_is_replaced_and_its_runs_rerun(tmp_path):
    """SIGKILL of a --backend processes worker: the lost runs run again on a fresh worker, results unchanged."""
    assert study(tmp_path, "--draws", "4", "--workers", "1", out="a") == 0
    t, killed = _kill_a_worker_when_it_starts(1)
    assert study(tmp_path, "--draws", "4", "--workers", "2", "--backend", "processes", out="k") == 0
    t.join(5)
    assert killed, "no worker process was killed"
    assert table(tmp_path / "k") == table(tmp_path / "a") and summary(tmp_path / "k") == summary(tmp_path / "a")


class _KillsItsWorker:
    """A task whose unpickling ends the worker process that receives it."""

    def __reduce__(self):
        return (os._exit, (3,))


def test_workers_killed_twice_end_the_study_with_one_line(capsys):
    """Chunks lost twice: WorkerLost, a one-line error whose CLI exit status is 1 (no traceback)."""
    from gearplay.apps.cli import _user_error
    from gearplay.studies.executor import ProcessExecutor, WorkerLost

    with pytest.raises(WorkerLost, match="died twice on runs 0..1") as exc:
        with ProcessExecutor(1) as ex:
            list(ex.imap([(0, _KillsItsWorker()), (1, _KillsItsWorker())]))
    assert exc.value.exit_status == 1 and "\n" not in _user_error(exc.value)


def test_a_folder_where_an_output_goes_is_refused_before_the_runs(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "runs.parquet").mkdir(parents=True)
    t0 = time.perf_counter()
    assert study(tmp_path, "--draws", "50") == 2
    assert time.perf_counter() - t0 < 30  # 50 runs were not done first
    err = capsys.readouterr().err
    assert "runs.parquet is a folder" in err and err.count("\n") == 1
    assert sorted(os.listdir(out)) == ["runs.parquet"]  # no journal either


def test_the_temporary_folder_of_a_killed_study_is_cleaned_up(tmp_path):
    """A SIGKILL while the outputs are written leaves .<out>.<pid>.XXXX.tmp/: the next command removes it."""
    import subprocess
    import sys

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)  # a process that has ended
    stale = tmp_path / f".out.{pid}.abcd1234.tmp"
    stale.mkdir()
    (stale / "runs.parquet").write_text("half written")
    live = tmp_path / f".out.{os.getpid()}.efgh5678.tmp"  # a writer that is still running: left alone
    live.mkdir()
    assert study(tmp_path, "--draws", "2") == 0
    assert not stale.exists() and live.exists()
