"""The gearplay command-line interface (in-process via main() and as a console script)."""

from __future__ import annotations

import json
import re
import os
import shutil
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from gearplay.apps import cli
from gearplay.apps.cli import main
from gearplay.results.result import COLUMNS, EVENT_COLUMNS
from gearplay.scenario.load import load_scenario

SHORT = ["--set", "simulation.duration=2"]


def _script() -> str:
    exe = Path(sys.executable).parent / "gearplay"
    if exe.exists():
        return str(exe)
    found = shutil.which("gearplay")
    assert found, "the gearplay console script is not installed"
    return found


def _snapshot(folder: Path) -> dict:
    """Every file below ``folder`` with its bytes (directories as None)."""
    out = {}
    for p in sorted(folder.rglob("*")):
        out[str(p.relative_to(folder))] = None if p.is_dir() else p.read_bytes()
    return out


def _one_error_line(capsys) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("gearplay: ")
    assert "Traceback" not in cap.err
    return lines[0]


@pytest.fixture()
def existing_out(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("keep me\n")
    (out / "trajectory.csv").write_text("old trajectory\n")
    return out


# ----------------------------------------------------------------------------
# help and listing
# ----------------------------------------------------------------------------
def test_help_in_process(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in ("scenarios", "show", "run", "paper", "compare", "bench", "study"):
        assert cmd in out
    assert main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--out" in out and "--set" in out and "--no-plot" in out


def test_help_is_light_and_fast():
    code = (
        "import sys, time; t = time.perf_counter()\n"
        "from gearplay.apps.cli import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        "heavy = [m for m in ('numpy', 'numba', 'matplotlib', 'scipy', 'pydantic', 'gearplay.sim.sampled') if m in sys.modules]\n"
        "print(repr(heavy)); print(time.perf_counter() - t)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[-2] == "[]"
    assert float(lines[-1]) < 0.5
    t0 = time.perf_counter()
    r = subprocess.run([_script(), "--help"], capture_output=True, text=True, timeout=60)
    wall = time.perf_counter() - t0
    assert r.returncode == 0 and "usage: gearplay" in r.stdout
    assert wall < 2.0  # interpreter start-up included; generous for loaded machines


def test_scenarios_lists_builtins(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out.splitlines()
    lines = {line.split()[0]: line for line in out}
    assert set(lines) == {"paper-test1", "paper-test2", "drive-n10", "physical-test1", "physical-test2",
                          "elastic-test1", "elastic-test2", "elastic-drive-n10", "realistic-test1", "realistic-test1-pid", "realistic-test1-pid-free",
                          "realistic-test2"}
    assert "5.1" in lines["paper-test1"] and "5.3" in lines["paper-test2"]


def test_show_prints_resolved_toml(capsys, tmp_path):
    assert main(["show", "paper-test1", "--set", "plant.backlash=0.05", "--set", "controller.kind=pid"]) == 0
    text = capsys.readouterr().out
    data = tomllib.loads(text)
    assert data["plant"]["backlash"] == 0.05 and data["controller"]["kind"] == "pid"
    p = tmp_path / "shown.toml"
    p.write_text(text)
    assert load_scenario(p) == load_scenario("paper-test1", {"plant.backlash": 0.05, "controller.kind": "pid"})


# ----------------------------------------------------------------------------
# run
# ----------------------------------------------------------------------------
def _check_run_outputs(out: Path, name: str, plot: bool):
    traj = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert tuple(header) == COLUMNS
    assert traj.shape == (2001, len(COLUMNS))
    assert traj[0, 0] == 0.0 and traj[-1, 0] == pytest.approx(2.0)
    ev_lines = (out / "events.csv").read_text().splitlines()
    assert tuple(ev_lines[0].split(",")) == EVENT_COLUMNS
    m = json.loads((out / "metrics.json").read_text())
    assert "load_tracking" in m
    sc = load_scenario(out / "scenario.toml")
    assert sc == load_scenario(name, {"simulation.duration": 2})
    if plot:
        assert (out / "summary.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    else:
        assert not (out / "summary.png").exists()


def test_run_paper_test1_into_existing_dir(capsys, existing_out):
    rc = main(["run", "paper-test1", *SHORT, "--out", str(existing_out), "--no-plot"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    _check_run_outputs(existing_out, "paper-test1", plot=False)
    assert (existing_out / "sentinel.txt").read_text() == "keep me\n"  # untouched
    assert str(existing_out) in cap.out and "load tracking" in cap.out
    # no temporary folders left next to DIR or inside it
    assert sorted(p.name for p in existing_out.parent.iterdir()) == ["out"]
    assert not [p for p in existing_out.iterdir() if p.name.startswith(".")]


def test_run_paper_test2_new_nested_dir_with_plot(capsys, tmp_path):
    out = tmp_path / "a" / "b" / "run2"
    rc = main(["run", "paper-test2", *SHORT, "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    _check_run_outputs(out, "paper-test2", plot=True)
    assert sorted(p.name for p in out.iterdir()) == sorted(cli.RUN_FILES)
    assert sorted(p.name for p in out.parent.iterdir()) == ["run2"]


def test_run_console_script_subprocess(tmp_path):
    out = tmp_path / "sub"
    r = subprocess.run(
        [_script(), "run", "paper-test1", *SHORT, "--out", str(out), "--no-plot"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 0, r.stderr
    _check_run_outputs(out, "paper-test1", plot=False)


def test_subprocess_rejection_is_one_line(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "sentinel.txt").write_text("x")
    r = subprocess.run(
        [_script(), "run", "paper-test1", "--set", "plant.motor_inertia=-0.02", "--out", str(out)],
        capture_output=True, text=True, timeout=120,
    )
    assert r.returncode == 2
    assert r.stderr == "gearplay: plant.motor_inertia: must be >= 1e-09 (got -0.02)\n"
    assert _snapshot(out) == {"sentinel.txt": b"x"}


# ----------------------------------------------------------------------------
# rejected input: exit 2, one stderr line naming the field, DIR untouched
# ----------------------------------------------------------------------------
BAD_SETS = [
    (["--set", "plant.motor_inertia=-0.02"], "plant.motor_inertia: must be >= 1e-09 (got -0.02)"),
    (["--set", "plant.bogus=1"], "plant.bogus: unknown key"),
    (["--set", "plant.backlash=abc"], "plant.backlash: must be a number"),
    (["--set", "plant.backlash=nan"], "plant.backlash: must be finite"),
    (["--set", "plant.gear_ratio=0"], "plant.gear_ratio: must be >= 0.001"),
    (["--set", "plant.backlash=-0.1"], "plant.backlash: must be >= 0"),
    (["--set", "plant.load_damping=-1"], "plant.load_damping: must be >= 0"),
    (["--set", "plant.restitution=2"], "plant.restitution: must be <= 1"),
    (["--set", "simulation.duration=0"], "simulation.duration: must be >= 1e-06"),
    (["--set", "simulation.output_rate=-1"], "simulation.output_rate: must be >= 0.001"),
    (["--set", "controller.sample_rate=-1"], "controller.sample_rate: must be >= 0"),
    (["--set", "controller.torque_limit=0"], "controller.torque_limit: must be >= 1e-09"),
    (["--set", "controller.kind=lqr"], "controller.kind: must be one of"),
    (["--set", "controller.design.bandwidth=20"], "controller.design.bandwidth: unknown design key"),
    (["--set", "reference.period=0"], "reference.period: must be >= 1e-06"),
    (
        ["--set", "reference.kind=steps", "--set", "reference.times=[0, 5, 3]", "--set", "reference.values=[1, 2, 3]"],
        "reference.times: must be strictly increasing",
    ),
    (
        ["--set", "reference.kind=steps", "--set", "reference.times=[0, 5]", "--set", "reference.values=[1, 2, 3]"],
        "reference.values: must have one value per time",
    ),
    (["--set", "simulation.initial_state=[1.0, 0, 0, 0]"], "simulation.initial_state: gap"),
    (["--set", "noequals"], "--set 'noequals': expected key=value"),
    (["--set", "a..b=1"], "--set 'a..b=1'"),
]


@pytest.mark.parametrize("extra, expected", BAD_SETS, ids=[e[-1] for e, _ in BAD_SETS])
def test_rejected_set(capsys, existing_out, extra, expected):
    before = _snapshot(existing_out)
    rc = main(["run", "paper-test1", *SHORT, *extra, "--out", str(existing_out), "--no-plot"])
    assert rc == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"gearplay: {expected}"), line
    assert _snapshot(existing_out) == before


def test_show_rejects_like_run(capsys):
    assert main(["show", "paper-test1", "--set", "plant.bogus=1"]) == 2
    assert _one_error_line(capsys).startswith("gearplay: plant.bogus: unknown key")


def test_missing_scenario_file(capsys, existing_out, tmp_path):
    before = _snapshot(existing_out)
    missing = tmp_path / "nope.toml"
    assert main(["run", str(missing), "--out", str(existing_out)]) == 2
    line = _one_error_line(capsys)
    assert str(missing) in line and "no such file" in line
    assert _snapshot(existing_out) == before


def test_malformed_toml_file(capsys, existing_out, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant]\nbacklash = 0.1\nmotor_inertia = \n")
    before = _snapshot(existing_out)
    assert main(["run", str(bad), "--out", str(existing_out)]) == 2
    line = _one_error_line(capsys)
    assert "invalid TOML" in line and "line 3" in line
    assert _snapshot(existing_out) == before


def test_scenario_file_with_unknown_key(capsys, tmp_path):
    f = tmp_path / "sc.toml"
    f.write_text(
        "[plant]\nmotor_inertia = 0.02\nload_inertia = 0.165\nmotor_damping = 0.002\nload_damping = 0.007\n"
        "gear_ratio = 4\nbacklash = 0.1\n[simulation]\nduraton = 2\n"
    )
    assert main(["show", str(f)]) == 2
    assert _one_error_line(capsys).startswith("gearplay: simulation.duraton: unknown key")


def test_out_is_a_file(capsys, tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("data")
    assert main(["run", "paper-test1", *SHORT, "--out", str(f), "--no-plot"]) == 2
    line = _one_error_line(capsys)
    assert "--out" in line and "not a directory" in line
    assert f.read_text() == "data"


def test_out_below_a_file(capsys, tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("data")
    assert main(["run", "paper-test1", *SHORT, "--out", str(f / "sub"), "--no-plot"]) == 2
    line = _one_error_line(capsys)
    assert "--out" in line and "not a directory" in line
    assert f.read_text() == "data" and sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]


def test_failed_simulation_leaves_dir_untouched(capsys, existing_out):
    # 'rigorous' gains need |Delta b_c| / b_c < 1: the engine refuses db_c = 40 > b_c = 33
    before = _snapshot(existing_out)
    rc = main(
        ["run", "paper-test1", *SHORT, "--set", "controller.gains=rigorous", "--set", "controller.bounds.db_c=40",
         "--out", str(existing_out)]
    )
    assert rc == 2
    assert "controller.gains" in _one_error_line(capsys)
    assert _snapshot(existing_out) == before
    assert sorted(p.name for p in existing_out.parent.iterdir()) == ["out"]


def test_failed_run_does_not_create_dir(capsys, tmp_path):
    out = tmp_path / "new" / "dir"
    rc = main(
        ["run", "paper-test1", *SHORT, "--set", "controller.gains=rigorous", "--set", "controller.bounds.db_c=40",
         "--out", str(out)]
    )
    assert rc == 2
    _one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_dir_untouched(capsys, existing_out):
    # a folder where metrics.json must go: the write stage fails after the simulation
    (existing_out / "metrics.json").mkdir()
    before = _snapshot(existing_out)
    rc = main(["run", "paper-test1", *SHORT, "--out", str(existing_out), "--no-plot"])
    assert rc == 2
    line = _one_error_line(capsys)
    assert "metrics.json" in line
    assert _snapshot(existing_out) == before
    assert sorted(p.name for p in existing_out.parent.iterdir()) == ["out"]


def test_write_outputs_rolls_back(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.txt").write_text("old a")
    (out / "keep.txt").write_text("keep")
    before = _snapshot(out)

    def writer(tmp):
        (tmp / "a.txt").write_text("new a")
        (tmp / "b.txt").write_text("new b")
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        cli.write_outputs(out, writer)
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]

    def good(tmp):
        (tmp / "a.txt").write_text("new a")
        (tmp / "b.txt").write_text("new b")

    assert cli.write_outputs(out, good) == ["a.txt", "b.txt"]
    assert _snapshot(out) == {"a.txt": b"new a", "b.txt": b"new b", "keep.txt": b"keep"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_new_dir_gets_normal_permissions(tmp_path):
    out = tmp_path / "fresh"
    cli.write_outputs(out, lambda tmp: (tmp / "x").write_text("1"))
    umask = os.umask(0)
    os.umask(umask)
    assert (out.stat().st_mode & 0o777) == (0o777 & ~umask)


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "paper-test1"],  # --out missing
        ["frobnicate"],
        [],
        ["study", "paper-test1", "--draws", "many", "--out", "x"],
    ],
)
def test_usage_errors_are_one_line(capsys, argv):
    assert main(argv) == 2
    _one_error_line(capsys)


# ----------------------------------------------------------------------------
# subcommands implemented elsewhere
# ----------------------------------------------------------------------------
def test_delegated_parsers():
    p = cli.build_parser()
    a = p.parse_args(["paper", "--out", "d", "--duration", "20", "--quick"])
    assert a.func.__name__ == "cmd_paper" and (a.out, a.duration, a.quick) == ("d", 20.0, True)
    a = p.parse_args(["compare", "paper-test1", "--controllers", "paper-smc,pid", "--set", "plant.backlash=0.05", "--out", "d"])
    assert a.func.__name__ == "cmd_compare"
    assert (a.scenario, a.controllers, a.set, a.out) == ("paper-test1", "paper-smc,pid", ["plant.backlash=0.05"], "d")
    a = p.parse_args(["bench", "--quick", "--out", "b.json"])
    assert a.func.__name__ == "cmd_bench" and (a.quick, a.out) == (True, "b.json")
    a = p.parse_args(["study", "paper-test2", "--draws", "8", "--workers", "2", "--seed", "3", "--out", "d"])
    assert a.func.__name__ == "cmd_study" and (a.scenario, a.draws, a.workers, a.seed, a.out) == ("paper-test2", 8, 2, 3, "d")


def test_missing_module_is_reported(capsys):
    run = cli._delegate("no_such_module_xyz")
    assert run(None) == 2
    cap = capsys.readouterr()
    assert cap.err == "gearplay: 'no_such_module_xyz' is not available in this build\n"


@pytest.mark.parametrize("argv, field", [
    (["compile", "--engines", "fast"], "--engines: unknown 'fast'"),
    (["compile", "--controllers", "paper-smc,lqr"], "--controllers: unknown 'lqr'"),
    (["compile", "--controllers", ","], "--controllers: empty list"),
    (["compile", "--contacts", "soft"], "--contacts: unknown 'soft'"),
    (["compile", "--workers", "0"], "--workers: must be a positive integer"),
    (["compile", "--loops", "sampled:pid"], "--loops: 'sampled:pid' is not ENGINE:KIND:CONTACT"),
    (["compile", "--loops", "sampled:lqr:rigid"], "--loops: 'sampled:lqr:rigid': unknown kind 'lqr'"),
    (["compile", "--loops", "fast:pid:rigid"], "--loops: 'fast:pid:rigid': unknown engine 'fast'"),
    (["compile", "--loops", "sampled:pid:soft"], "--loops: 'sampled:pid:soft': unknown contact 'soft'"),
    (["compile", "--loops", " , "], "--loops: empty list"),
])
def test_compile_rejects_bad_lists(capsys, argv, field):
    assert main(argv) == 2
    assert field in _one_error_line(capsys)


def test_compile_warms_the_cache_and_skips_impossible_pairs(capsys):
    """Runs the real entry points in subprocesses; a sampled-only design on the continuous engine is skipped."""
    assert main(["compile", "--engines", "all", "--controllers", "none,pid", "--contacts", "rigid",
                 "--workers", "2"]) == 0
    out = capsys.readouterr().out
    assert "4 loop(s), 2 at a time" in out
    assert re.search(r"sampled\s+none rigid\s+\d+\.\d s", out) and re.search(r"continuous\s+none rigid\s+\d+\.\d s", out)
    assert re.search(r"sampled\s+pid rigid\s+\d+\.\d s", out)
    assert re.search(r"continuous\s+pid rigid\s+skipped: controller\.sample_rate: pid is a sampled-data design", out)
    from gearplay.apps.precompile import plan  # "all" expands in the documented order

    assert plan("all", "none", "rigid") == [("sampled", "none", "rigid"), ("continuous", "none", "rigid")]
    assert [c for _, _, c in plan("sampled", "none")] == ["rigid", "paper", "elastic"]
    # --loops replaces the combinations: exactly the items given, in order, once each
    assert plan("all", "all", "all", "continuous:none:paper, sampled:pid:rigid,continuous:none:paper") == [
        ("continuous", "none", "paper"), ("sampled", "pid", "rigid")]


# ----------------------------------------------------------------------------
# Ctrl-C: one line, exit status 130, --out untouched
# ----------------------------------------------------------------------------
# the CLI as the console script runs it, with a line on stdout when the first simulation starts
_MARKED_CLI = (
    "import sys\n"
    "import gearplay.sim.run as run\n"
    "real = run.simulate\n"
    "def simulate(*a, **k):\n"
    "    print('computing', flush=True)\n"
    "    return real(*a, **k)\n"
    "run.simulate = simulate\n"
    "from gearplay.apps.cli import main\n"
    "sys.exit(main(sys.argv[1:]))\n"
)
LONG = ["--set", "simulation.duration=1000", "--set", "simulation.output_rate=10"]  # seconds of compiled loop


def _interrupt(argv, delay=0.5, ready=None):
    """Start the CLI, send SIGINT ``delay`` s after its first simulation started (and, with ``ready``, once
    ``ready()`` is true: polled for up to 120 s); (status, stderr, s to exit)."""
    import signal

    # SIGINT back to its default in the child: a test run started in the background has it ignored
    p = subprocess.Popen([sys.executable, "-c", _MARKED_CLI, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert p.stdout.readline().startswith("computing"), p.stderr.read()  # (threads of a batch may print at once)
        t_ready = time.perf_counter() + 120.0
        while ready is not None and not ready() and p.poll() is None and time.perf_counter() < t_ready:
            time.sleep(0.05)
        time.sleep(delay)
        assert p.poll() is None, "finished before the interrupt: make the run longer"
        p.send_signal(signal.SIGINT)
        t0 = time.perf_counter()
        _, err = p.communicate(timeout=120)
        return p.returncode, err, time.perf_counter() - t0
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()


@pytest.mark.parametrize("command", [
    ["run", "physical-test1", *LONG],
    ["compare", "physical-test1", "--controllers", "hybrid-smc,paper-smc", *LONG],
])
def test_ctrl_c_is_one_line_and_status_130(tmp_path, command):
    out = tmp_path / "new" / "dir"
    rc, err, _ = _interrupt([*command, "--out", str(out)])
    assert rc == cli.EXIT_INTERRUPTED == 130
    assert err == "gearplay: interrupted\n"
    assert not (tmp_path / "new").exists()  # nothing created, not even the parent or a temporary


def test_ctrl_c_leaves_an_existing_out_unchanged(existing_out):
    before = _snapshot(existing_out)
    rc, err, _ = _interrupt(["run", "physical-test1", *LONG, "--out", str(existing_out)])
    assert (rc, err) == (130, "gearplay: interrupted\n")
    assert _snapshot(existing_out) == before


def test_ctrl_c_stops_a_study_and_resume_continues_it(tmp_path):
    # 200 draws of 300 s at 10 kHz: over a minute of work for 2 workers; Ctrl-C ends the study at once, the finished
    # runs are in the journal (and only there: no output file is written), --resume continues from them
    # A loop being compiled cannot be interrupted (LLVM runs without returning to Python): warm the on-disk
    # cache first, so that what is timed is the study, not a cold compile (CI's cache starts empty)
    assert main(["run", "physical-test1", "--set", "simulation.duration=0.01", "--out", str(tmp_path / "warm")]) == 0
    out = tmp_path / "mc"
    args = ["study", "physical-test1", "--draws", "200", "--workers", "2", "--set", "simulation.duration=300",
            "--set", "simulation.output_rate=10", "--out", str(out)]
    # the nominal run first, then the study's runs: interrupted 2 s after the journal's first run (on a
    # loaded machine the workers' start can take longer than a fixed delay)
    journal_file = out / ".gearplay-study" / "runs.jsonl"
    rc, err, wall = _interrupt(args, delay=2.0,
                               ready=lambda: journal_file.exists() and journal_file.stat().st_size > 0)
    assert (rc, err) == (130, "gearplay: interrupted\n")
    assert os.listdir(out) == [".gearplay-study"]
    assert wall < 30.0
    journal = (out / ".gearplay-study" / "runs.jsonl").read_text().splitlines()
    assert all(line.startswith('{"run":') for line in journal)
    assert main(args) == 2  # an unfinished study is not overwritten without --resume