"""gearplay compare: library entry point and the CLI command end to end (short runs)."""

import csv
import dataclasses
from types import SimpleNamespace

import pytest

from gearplay.studies import comparison as cmp
from gearplay.apps.cli import main as cli_main
from gearplay.model.config import ControllerConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.results.measures import flatten_metrics, metrics
from gearplay.model.params import paper_table2
from gearplay.results.result import Result
from gearplay.scenario.load import load_scenario


def short(duration=3.0, **ctrl):
    ctrl.setdefault("torque_limit", 0.4)
    return Scenario("cmp", paper_table2(), ControllerConfig(sample_rate=10000.0, **ctrl),
                    simulation=SimulationConfig(duration=duration))


def test_compare_changes_only_the_kind():
    sc = short()
    res = cmp.compare(sc, ["paper-smc", "hybrid-smc", "pid"])
    assert list(res) == ["paper-smc", "hybrid-smc", "pid"]
    for k, r in res.items():
        assert isinstance(r, Result)
        assert r.scenario.controller.kind == k
        assert r.scenario.controller.torque_limit == 0.4 and r.scenario.plant == sc.plant
        assert r.scenario.reference == sc.reference and r.t[-1] == pytest.approx(3.0)
    # the soft landing shows already in the first 3 s (one gap closure + one crossing)
    assert metrics(res["hybrid-smc"])["max_impact_velocity"] < 0.0125


def test_kinds_are_validated_and_design_keys_of_other_kinds_dropped():
    with pytest.raises(ValueError, match="unknown controller kind"):
        cmp.compare(short(), ["hybrid-smc", "lqr"])
    with pytest.raises(ValueError, match="at least one"):
        cmp.compare(short(), " , ")
    sc = short(kind="hybrid-smc", options=(("bandwidth", 5.0), ("gap_tolerance", 1e-9)))
    assert cmp.with_kind(sc, "pid").controller.options == ()
    assert cmp.with_kind(sc, "paper-smc").controller.options == (("gap_tolerance", 1e-9),)
    assert cmp.with_kind(sc, "hybrid-smc").controller.options == sc.controller.options


def test_flatten_metrics_of_a_step_run():
    sc = short(duration=4.0).replace(reference=ReferenceConfig(kind="steps", times=(0.0, 2.0), values=(0.5, 0.0)))
    r = cmp.compare(sc, ["hybrid-smc"])["hybrid-smc"]
    row = flatten_metrics(metrics(r))
    assert row["n_impacts"] == len(metrics(r)["impacts"])
    assert row["steps.0.target"] == 0.5 and row["steps.1.target"] == 0.0
    assert row["steps.max_settling_time_2pct"] == max(row["steps.0.settling_time_2pct"], row["steps.1.settling_time_2pct"])
    assert set(cmp.CSV_COLUMNS) - {"controller", "status"} <= set(row)


def test_cli_compare_end_to_end(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["compare", "paper-test1", "--controllers", "paper-smc,hybrid-smc,pid",
            "--set", "simulation.duration=2", "--set", "controller.torque_limit=0.4", "--out", str(out)]
    assert cli_main(args) == 0
    assert sorted(p.name for p in out.iterdir()) == ["comparison.csv", "comparison.md", "overlay.png"]
    rows = list(csv.DictReader((out / "comparison.csv").open()))
    assert [r["controller"] for r in rows] == ["paper-smc", "hybrid-smc", "pid"]
    assert all(r["status"] == "ok" for r in rows)
    # the csv holds the metrics of each run, as gearplay.metrics computes them
    sc = load_scenario("paper-test1", {"simulation.duration": 2, "controller.torque_limit": 0.4})
    m = metrics(cmp.compare(sc, ["hybrid-smc"])["hybrid-smc"])
    assert float(rows[1]["load_tracking.rms"]) == pytest.approx(m["load_tracking"]["rms"], rel=1e-12)
    assert int(rows[1]["n_impacts"]) == m["n_impacts"]
    md = (out / "comparison.md").read_text()
    assert "| hybrid-smc | ok |" in md and "omega_b" in md and "K_v" in md
    assert (out / "overlay.png").stat().st_size > 10000
    assert "wrote" in capsys.readouterr().out
    # a rerun replaces the files, leaves others alone
    (out / "notes.txt").write_text("keep")
    args[3] = "hybrid-smc"
    assert cli_main(args) == 0
    assert [r["controller"] for r in csv.DictReader((out / "comparison.csv").open())] == ["hybrid-smc"]
    assert (out / "notes.txt").read_text() == "keep"


def test_cli_compare_reports_configuration_errors_without_writing(tmp_path, capsys):
    out = tmp_path / "x"
    # the paper's scenario sets no torque limit, which hybrid-smc plans with
    assert cli_main(["compare", "paper-test1", "--controllers", "hybrid-smc", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gearplay:") and "torque_limit" in err and not out.exists()
    assert cli_main(["compare", "paper-test1", "--controllers", "nope", "--out", str(out)]) == 2
    assert "unknown controller kind" in capsys.readouterr().err and not out.exists()


def test_a_controller_whose_run_stops_gets_a_failed_row(tmp_path):
    # with a budget of one event, hybrid-smc stops at its first gap closure (t = 0.18 s);
    # paper-smc has not closed the gap within 1 s (its reaching is that slow)
    sc = short(duration=1.0)
    sc = sc.replace(simulation=dataclasses.replace(sc.simulation, max_events=1))
    res = cmp.run_controllers(sc, ["paper-smc", "hybrid-smc"])
    assert isinstance(res["hybrid-smc"], Exception) and isinstance(res["paper-smc"], Result)
    cols, rows = cmp._rows(res, {"paper-smc": metrics(res["paper-smc"])})
    assert rows[0]["status"] == "ok" and rows[1]["status"].startswith("failed: simulation stopped")
    assert "event budget" in cmp._csv_text(cols, rows)
    with pytest.raises(Exception, match="event budget"):
        cmp.compare(sc, ["hybrid-smc"])


def test_main_with_a_namespace(tmp_path):
    out = tmp_path / "n"
    ns = SimpleNamespace(scenario="drive-n10", controllers="hybrid-smc,pid", set=["simulation.duration=1.5"], out=str(out))
    assert cmp.main(ns) == 0
    rows = list(csv.DictReader((out / "comparison.csv").open()))
    assert [r["controller"] for r in rows] == ["hybrid-smc", "pid"]
