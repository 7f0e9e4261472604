"""Every script in examples/ runs (with a short duration)."""
import os
import pathlib
import runpy
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("[0-9][0-9]_*.py"))


def test_examples_exist():
    assert len(EXAMPLES) >= 4


# scripts that register a controller kind change the process's registry: they run in a process of their own
OWN_PROCESS = {"04_user_controller.py"}


@pytest.mark.parametrize("script", [p for p in EXAMPLES if p.name not in OWN_PROCESS],
                         ids=[p.name for p in EXAMPLES if p.name not in OWN_PROCESS])
def test_example_runs_in_process(script, tmp_path, monkeypatch, capsys):
    """As ``python SCRIPT OUT`` runs it, in this process (a fresh interpreter's imports cost ~2.5 s a script)."""
    import matplotlib.pyplot as plt

    monkeypatch.setenv("GEARPLAY_EXAMPLE_DURATION", "5")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", [str(script), str(tmp_path)])
    try:
        runpy.run_path(str(script), run_name="__main__")
    finally:
        plt.close("all")
    assert capsys.readouterr().out.strip(), "an example should print what it found"


@pytest.mark.parametrize("script", [p for p in EXAMPLES if p.name in OWN_PROCESS],
                         ids=[p.name for p in EXAMPLES if p.name in OWN_PROCESS])
def test_example_runs(script, tmp_path):
    env = dict(os.environ, GEARPLAY_EXAMPLE_DURATION="5", MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(script), str(tmp_path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip(), "an example should print what it found"
