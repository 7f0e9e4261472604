"""Paths from the user (issue 18: ``--out ''`` wrote into the current folder and replaced its files)."""

from __future__ import annotations

import os

import pytest

from gearplay.apps.cli import CLIError, check_out_dir, main

COMMANDS = {
    "run": ["run", "physical-test1", "--set", "simulation.duration=0.1"],
    "paper": ["paper", "--quick", "--duration", "0.1"],
    "compare": ["compare", "physical-test1", "--controllers", "none", "--set", "simulation.duration=0.1"],
    "study": ["study", "physical-test1", "--draws", "2", "--set", "simulation.duration=0.1"],
}


@pytest.fixture()
def user_folder(tmp_path, monkeypatch):
    """A user's working folder holding a trajectory.csv of their own (the current directory)."""
    (tmp_path / "trajectory.csv").write_text("mine\n")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _snapshot(folder):
    return {p: (folder / p).read_bytes() for p in sorted(os.listdir(folder))}


@pytest.mark.parametrize("blank", ["", " ", "\t "])
@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_blank_out_is_one_line_exit_2_and_writes_nothing(command, blank, user_folder, capsys):
    before = _snapshot(user_folder)
    assert main([*COMMANDS[command], "--out", blank]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "must be a path" in err[0], err
    assert _snapshot(user_folder) == before


@pytest.mark.parametrize("argv", [["run", "", "--out", "x"], ["show", " "], ["study", "", "--out", "x"],
                                  ["bench", "--out", ""]])
def test_other_blank_paths_are_usage_errors(argv, user_folder, capsys):
    before = _snapshot(user_folder)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "must be a path" in err[0]
    assert _snapshot(user_folder) == before


def test_check_out_dir_refuses_blank_paths():
    for blank in ("", "   "):
        with pytest.raises(CLIError, match="must be a path"):
            check_out_dir(blank)


def test_bench_writes_only_where_out_says(user_folder, capsys, monkeypatch):
    """Without --out the table is printed, nothing is written; --out to a folder or a missing folder fails first."""
    from gearplay.apps import bench

    monkeypatch.setattr(bench, "run_bench", lambda quick, log: {"stub": True})
    monkeypatch.setattr(bench, "to_markdown", lambda rep: "| table |")
    before = _snapshot(user_folder)
    assert main(["bench", "--quick"]) == 0
    assert "| table |" in capsys.readouterr().out
    assert _snapshot(user_folder) == before
    assert main(["bench", "--quick", "--out", "sub/results.md"]) == 2
    assert main(["bench", "--quick", "--out", "."]) == 2
    assert main(["bench", "--quick", "--out", "results.md"]) == 0
    assert (user_folder / "results.md").read_text() == "| table |"
