"""Reading and validating a drive's log (gearplay.identify.log): every bad log is one line naming it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearplay.identify.log import LogError, parse_columns, quantum_of, read_log


def _write(path, cols: dict):
    names = list(cols)
    arr = np.column_stack([np.asarray(cols[c], dtype=float) for c in names])
    np.savetxt(path, arr, delimiter=",", header=",".join(names), comments="", fmt="%.17g")
    return path


def _good(n=1000, h=1e-4):
    t = np.arange(n) * h
    return {"t": t, "torque": 0.1 * np.sin(2 * np.pi * 5 * t), "theta_m": np.sin(t), "theta_l": 0.25 * np.sin(t)}


def test_reads_the_columns(tmp_path):
    log = read_log(_write(tmp_path / "a.csv", _good()))
    assert log.n == 1000 and log.has_load
    assert log.h == pytest.approx(1e-4, rel=1e-12)
    assert log.rate == pytest.approx(1e4, rel=1e-9)


def test_mapping_scale_and_parquet(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    g = _good()
    cols = {"time": g["t"], "iq_ref": g["torque"], "enc_m": g["theta_m"]}
    path = tmp_path / "a.parquet"
    pq.write_table(pa.table(cols), path)
    log = read_log(path, parse_columns("t=time,torque=iq_ref,theta_m=enc_m"), torque_scale=0.5)
    assert not log.has_load
    np.testing.assert_allclose(log.torque, 0.5 * g["torque"])


def test_gearplay_trajectory_is_a_log(tmp_path):
    """trajectory.csv: its torque_zoh column (the command from the row's time on) is the torque."""
    g = _good()
    cols = {"t": g["t"], "theta_m": g["theta_m"], "torque": np.roll(g["torque"], 1), "theta_l": g["theta_l"],
            "torque_zoh": g["torque"]}
    log = read_log(_write(tmp_path / "trajectory.csv", cols))
    np.testing.assert_array_equal(log.torque, g["torque"])


@pytest.mark.parametrize("change, words", [
    (lambda c: c.pop("theta_m"), "missing column 'theta_m'"),
    (lambda c: c["theta_m"].__setitem__(500, np.nan), "column 'theta_m' row 501 is not a finite number"),
    (lambda c: c["t"].__setitem__(300, c["t"][298]), "is not increasing at row 301"),
    (lambda c: c["t"].__setitem__(slice(600, None), c["t"][600:] + 1e-7), "is not uniform"),
])
def test_bad_logs_name_the_problem(tmp_path, change, words):
    cols = _good()
    change(cols)
    with pytest.raises(LogError) as e:
        read_log(_write(tmp_path / "bad.csv", cols))
    msg = str(e.value)
    assert words in msg and "\n" not in msg


def test_too_short_and_not_a_file(tmp_path):
    with pytest.raises(LogError, match="too short"):
        read_log(_write(tmp_path / "s.csv", _good(n=50)))
    with pytest.raises(LogError, match="no such file"):
        read_log(tmp_path / "missing.csv")
    with pytest.raises(LogError, match="is a directory"):
        read_log(tmp_path)
    (tmp_path / "junk.csv").write_text("t,torque,theta_m\n1,2,abc\n")
    with pytest.raises(LogError):
        read_log(tmp_path / "junk.csv")


def test_bad_options():
    with pytest.raises(LogError, match="--columns: unknown name 'speed'"):
        parse_columns("speed=w")
    with pytest.raises(LogError, match="NAME=COLUMN"):
        parse_columns("torque")
    with pytest.raises(LogError, match="--torque-scale"):
        read_log("x.csv", torque_scale=-1.0)


def test_quantum_of_a_counter():
    q = 2 * math.pi / 2 ** 16
    theta = np.linspace(0, 0.01, 5000) + 0.3 * q
    y = np.floor(theta / q) * q
    assert quantum_of(y) == pytest.approx(q, rel=1e-12)
    assert quantum_of(np.sin(np.linspace(0, 3, 5000))) == 0.0  # continuous readings
