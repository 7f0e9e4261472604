"""gearplay.results.result: the optional sensing columns of a Result (container, files, pickling)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from gearplay.layout import OUT_T, OUT_THL, OUT_THM, OUT_TORQUE
from gearplay.model.config import Scenario, SimulationConfig
from gearplay.model.params import paper_table2
from gearplay.results.result import COLUMNS, SENSING_COLUMNS, UNITS, Result

N = 7


def _result(sensing=None):
    sc = Scenario("sensing", paper_table2(), simulation=SimulationConfig(duration=(N - 1) * 1e-3, output_rate=1000.0))
    out = np.zeros((N, len(COLUMNS)))
    out[:, OUT_T] = np.arange(N) * 1e-3
    out[:, OUT_THM] = np.linspace(0.0, 0.3, N)
    out[:, OUT_THL] = np.linspace(0.0, 0.075, N) + 1e-11  # a value that needs all 10 digits
    out[:, OUT_TORQUE] = [0.1, -0.2, 0.4, 0.4, 0.0, 1.0 / 3.0, -0.25]
    return Result.from_arrays(sc, out, np.zeros((0, 6)), sensing)


def _sensing():
    rng = np.random.default_rng(5)
    s = {name: rng.normal(size=N) for name in SENSING_COLUMNS}
    s["theta_l_meas"] = np.full(N, np.nan)  # no load encoder
    s["mode_est"] = np.array([0, 0, 1, 1, 1, 0, -1], dtype=float)
    return s


def test_every_sensing_column_has_a_unit_and_no_name_clashes():
    assert set(SENSING_COLUMNS) <= set(UNITS) and set(COLUMNS) <= set(UNITS)
    assert not set(SENSING_COLUMNS) & set(COLUMNS)
    assert UNITS["motor_torque"].startswith("N m") and UNITS["omega_l_est"].startswith("rad/s")


def test_default_result_has_no_sensing_and_an_unchanged_csv(tmp_path):
    r = _result()
    assert r.sensing is None and r.sensing_columns == ()
    with pytest.raises(AttributeError, match="theta_l_est: this result has no such sensing column"):
        r.theta_l_est  # noqa: B018
    assert not hasattr(r, "motor_torque")
    r.to_csv(tmp_path / "trajectory.csv")
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()
    # the file as it has always been: the 13 standard columns, %.10g, nothing else
    assert lines[0] == ",".join(COLUMNS)
    assert lines[1:] == [",".join(f"{v:.10g}" for v in row) for row in r.data]
    r.to_npz(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz") as z:
        assert sorted(z.files) == ["columns", "data", "events"]


def test_sensing_columns_are_attributes_in_canonical_order():
    s = _sensing()
    shuffled = {k: s[k] for k in reversed(SENSING_COLUMNS)}
    r = _result(shuffled)
    assert r.sensing_columns == SENSING_COLUMNS
    for name in SENSING_COLUMNS:
        np.testing.assert_array_equal(getattr(r, name), s[name])
        assert getattr(r, name).dtype == float
    # a result records only the columns it has
    part = _result({"omega_m_est": s["omega_m_est"], "theta_m_meas": s["theta_m_meas"]})
    assert part.sensing_columns == ("theta_m_meas", "omega_m_est")
    with pytest.raises(AttributeError, match=r"recorded: theta_m_meas, omega_m_est"):
        part.theta_l_est  # noqa: B018
    assert _result({}).sensing is None  # no columns: no sensing


def test_bad_sensing_columns_are_refused():
    with pytest.raises(ValueError, match=r"unknown column 'theta_x'"):
        _result({"theta_x": np.zeros(N)})
    with pytest.raises(ValueError, match=r"Result.sensing\['omega_m_est'\]: expected shape \(7,\).*got \(6,\)"):
        _result({"omega_m_est": np.zeros(N - 1)})
    with pytest.raises(ValueError, match=r"expected shape \(7,\)"):
        _result({"omega_m_est": np.zeros((N, 1))})
    with pytest.raises(TypeError, match="Result.sensing"):
        _result([np.zeros(N)])


def test_csv_with_sensing_has_the_extra_columns_after_the_standard_ones(tmp_path):
    plain, rich = _result(), _result(_sensing())
    plain.to_csv(tmp_path / "plain.csv")
    rich.to_csv(tmp_path / "rich.csv")
    p_lines = (tmp_path / "plain.csv").read_text().splitlines()
    r_lines = (tmp_path / "rich.csv").read_text().splitlines()
    assert r_lines[0] == ",".join(COLUMNS + SENSING_COLUMNS)
    k = len(COLUMNS)
    for pl, rl in zip(p_lines[1:], r_lines[1:], strict=True):
        assert rl.split(",")[:k] == pl.split(",")  # the standard columns, byte for byte
    back = np.loadtxt(tmp_path / "rich.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(back[:, :k], rich.data, rtol=1e-9, atol=1e-300)
    for j, name in enumerate(SENSING_COLUMNS):
        np.testing.assert_allclose(back[:, k + j], rich.sensing[name], rtol=1e-9, equal_nan=True)
    assert np.isnan(back[:, k + 1]).all()  # theta_l_meas without a load encoder: "nan"


def test_pickle_and_npz_round_trip_with_sensing(tmp_path):
    r = _result(_sensing())
    back = pickle.loads(pickle.dumps(r))
    assert back.sensing_columns == r.sensing_columns
    np.testing.assert_array_equal(back.data, r.data)
    for name in SENSING_COLUMNS:
        np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
    plain = pickle.loads(pickle.dumps(_result()))
    assert plain.sensing is None
    r.to_npz(tmp_path / "r.npz")
    with np.load(tmp_path / "r.npz") as z:
        assert list(z["sensing_columns"]) == list(SENSING_COLUMNS)
        np.testing.assert_array_equal(z["sensing"], np.column_stack([r.sensing[c] for c in SENSING_COLUMNS]))
        np.testing.assert_array_equal(z["data"], r.data)


def test_dataframe_with_sensing():
    pd = pytest.importorskip("pandas")
    r = _result(_sensing())
    df = r.to_dataframe()
    assert list(df.columns) == list(COLUMNS + SENSING_COLUMNS)
    np.testing.assert_array_equal(df["mode_est"].to_numpy(), r.mode_est)
    assert isinstance(_result().to_dataframe(), pd.DataFrame) and list(_result().to_dataframe().columns) == list(COLUMNS)
