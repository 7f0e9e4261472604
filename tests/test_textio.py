"""gearplay.textio: the one set of write and format helpers."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

from gearplay.textio import (atomic_savetxt, atomic_write_bytes, atomic_write_text, csv_cell, csv_text, finite_or_none,
                             fmt_num, json_clean, json_dumps)


def test_atomic_write_replaces_and_cleans_up(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "héllo\n")
    assert p.read_bytes() == "héllo\n".encode("utf-8")
    atomic_write_bytes(p, b"new")
    assert p.read_bytes() == b"new" and os.listdir(tmp_path) == ["a.txt"]
    # the target is a directory: the replace fails, the temporary is removed
    d = tmp_path / "d"
    d.mkdir()
    with pytest.raises(OSError):
        atomic_write_text(d, "x")
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "d"] and os.listdir(d) == []


def test_atomic_savetxt_is_numpy_savetxt(tmp_path):
    data = np.array([[0.0, 1.0 / 3.0], [1e-12, -2.5e7]])
    atomic_savetxt(tmp_path / "a.csv", data, "t,x")
    np.savetxt(tmp_path / "b.csv", data, delimiter=",", header="t,x", comments="", fmt="%.10g")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_json_never_writes_nan():
    x = {1: (np.float64(1.5), np.int64(2), math.nan), "a": np.array([math.inf, 1.0]), "b": None}
    assert json_clean(x) == {"1": [1.5, 2, None], "a": [None, 1.0], "b": None}
    text = json_dumps(x)
    assert text.endswith("}\n") and json.loads(text) == json_clean(x)
    assert finite_or_none(np.float32(2.0)) == 2.0 and finite_or_none(-math.inf) is None and finite_or_none(None) is None


def test_fmt_num():
    assert fmt_num(None) == "n/a" and fmt_num(3) == "3" and fmt_num(np.int64(3)) == "3"
    assert fmt_num(1.0 / 3.0) == "0.333333" and fmt_num(1.0 / 3.0, 4) == "0.3333" and fmt_num(True) == "True"
    assert fmt_num(math.inf, 4, inf="not settled") == "not settled" and fmt_num(math.inf) == "inf"


def test_csv_cells_round_trip():
    x = 0.1 + 0.2
    assert float(csv_cell(x)) == x and csv_cell(np.float64(x)) == repr(x)
    assert csv_cell(None) == "" and csv_cell(True) == "1" and csv_cell(np.bool_(False)) == "0" and csv_cell(7) == "7"
    assert csv_cell(math.inf) == "inf"
    assert csv_text(["a", "b"], [[1, "x, y"], [None, 2.5]]) == 'a,b\n1,"x, y"\n,2.5\n'
