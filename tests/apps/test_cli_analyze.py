"""``gearplay analyze``: the outputs, and bad input as one line with exit status 2, nothing destroyed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from gearplay.apps.analyze import OUT_FILES, parse_band
from gearplay.apps.cli import main


def _snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _one_error_line(capsys) -> str:
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1, cap.err
    assert lines[0].startswith("gearplay: ") and "Traceback" not in cap.err
    return lines[0]


@pytest.fixture()
def existing_out(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "sentinel.txt").write_text("keep me\n")
    (out / "analysis.json").write_text("{}\n")
    return out


def test_analyze_writes_every_output(tmp_path, capsys):
    out = tmp_path / "an"
    assert main(["analyze", "drive-n10", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(OUT_FILES)
    d = json.loads((out / "analysis.json").read_text())
    assert d["controller"] == "pid" and d["scenario"] == "drive-n10"
    assert d["models"]["contact"]["inputs"] == ["T_m", "T_L"]
    assert d["loop"]["margins"]["closed_loop_stable"] is True
    frf = d["frf"][0]["outputs"]["omega_m"]["errors_where_coherence_gt_0.95"]
    assert frf["max_db"] < 1.0 and frf["max_deg"] < 5.0
    rows = d["limit_cycles"]["table"]
    assert {r["method"] for r in rows} >= {"backlash (Tustin)", "load side (1 harmonic)"}
    assert d["limit_cycles"]["kick"]["cycle"] is True  # the default pid hunts on drive-n10
    html = (out / "analysis.html").read_text()
    assert html.count("data:image/png;base64,") == 4
    stdout = capsys.readouterr().out
    assert "limit cycle, load side" in stdout and "wrote analysis.html" in stdout


def test_plant_only(tmp_path):
    out = tmp_path / "plant"
    assert main(["analyze", "physical-test1", "--controller", "none", "--band", "1:40", "--out", str(out)]) == 0
    d = json.loads((out / "analysis.json").read_text())
    assert d["loop"] is None and d["limit_cycles"] is None
    assert d["band_hz"] == [1.0, 40.0]
    assert not (out / "nyquist.png").exists()


@pytest.mark.parametrize("args, msg", [
    (["--controller", "hybrid-smc"], "--controller hybrid-smc: hybrid-smc has no linear form"),
    (["--controller", "paper-smc"], "--controller paper-smc: paper-smc has no linear form"),
    (["--band", "1:6000"], "--band 1:6000: F2 must be below the Nyquist frequency sample_rate / 2 = 5000 Hz"),
    (["--band", "0:10"], "--band 0:10: needs 0 < F1 < F2"),
    (["--band", "fast"], "--band fast: expected F1:F2 in Hz"),
    (["--set", "plant.backlash=-1"], "plant.backlash"),
])
def test_bad_input_is_one_line_and_leaves_out_alone(existing_out, capsys, args, msg):
    before = _snapshot(existing_out)
    assert main(["analyze", "physical-test1", "--out", str(existing_out), *args]) == 2
    line = _one_error_line(capsys)
    assert msg in line
    assert _snapshot(existing_out) == before


def test_parse_band():
    assert parse_band("0.5:200") == (0.5, 200.0)
    with pytest.raises(ValueError, match="^--band 1:2:3"):
        parse_band("1:2:3")
