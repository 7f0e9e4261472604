"""gearplay.studies.study: Monte Carlo draws, corners, sweeps, summaries and the ``gearplay study`` files."""

import argparse
import csv
import json
import os
from dataclasses import replace

import numpy as np
import pytest

from gearplay.studies.batch import RunError
from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig, UncertaintyConfig
from gearplay.control.packing import pack_controller
from gearplay.results.measures import metrics
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.sim.run import simulate
from gearplay.studies.study import corner_scenarios, corners, draw_scenarios, main, monte_carlo, sweep

BOX = (("backlash", 0.3), ("load_inertia", 0.2), ("motor_inertia", 0.2))


def _sc(duration=2.0, rel=BOX, draws=6, plant=None):
    return Scenario(
        "t1",
        plant or paper_table2(contact="paper"),
        ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
        simulation=SimulationConfig(duration=duration),
        uncertainty=UncertaintyConfig(rel=rel, draws=draws),
    )


def test_draws_are_reproducible_and_do_not_depend_on_the_number_of_draws():
    sc = _sc()
    p5, _ = draw_scenarios(sc, 5, seed=3)
    p3, _ = draw_scenarios(sc, 3, seed=3)
    assert p3 == p5[:3]
    assert draw_scenarios(sc, 5, seed=3)[0] == p5
    assert draw_scenarios(sc, 5, seed=4)[0] != p5
    assert draw_scenarios(sc)[0] == draw_scenarios(sc, sc.uncertainty.draws, sc.simulation.seed)[0]


def test_draws_perturb_the_true_plant_only():
    sc = _sc()
    params, scs = draw_scenarios(sc, 20, seed=1)
    C0, _ = pack_controller(sc)
    for p, s in zip(params, scs):
        for name, rel in BOX:
            v0 = getattr(sc.plant, name)
            assert getattr(s.plant, name) == p[name]
            assert v0 * (1 - rel) <= p[name] <= v0 * (1 + rel)
            assert p[name] != v0
        assert s.plant.motor_damping == sc.plant.motor_damping and s.plant.gear_ratio == sc.plant.gear_ratio
        # the controller keeps the un-perturbed model: same packed parameters (gains, model terms)
        assert s.controller.nominal == sc.plant
        assert np.array_equal(pack_controller(s)[0], C0)


def test_draws_are_uniform_over_the_box():
    sc = _sc()
    params, _ = draw_scenarios(sc, 2000, seed=7)
    for name, rel in BOX:
        z = np.array([(p[name] / getattr(sc.plant, name) - 1.0) / rel for p in params])
        assert z.min() >= -1.0 and z.max() <= 1.0
        assert z.min() < -0.99 and z.max() > 0.99
        assert abs(z.mean()) < 0.05  # standard error of the mean 0.013
        assert abs(np.mean(z**2) - 1.0 / 3.0) < 0.03  # variance of U(-1, 1)


def test_monte_carlo_summary_is_computed_from_the_runs():
    sc = _sc()
    res = monte_carlo(sc, draws=4, seed=1, workers=2)
    assert len(res.outcomes) == 4 and not res.failures
    # each run is the single simulation of its drawn scenario
    _, scs = draw_scenarios(sc, 4, seed=1)
    assert res.outcomes == [metrics(simulate(s)) for s in scs]
    assert res.nominal == metrics(simulate(replace(sc, controller=replace(sc.controller, nominal=sc.plant))))
    s = res.summary
    key = "load_tracking.rms"
    vals = np.array([o["load_tracking"]["rms"] for o in res.outcomes])
    st = s["metrics"][key]
    assert st["count"] == 4
    assert st["min"] == vals.min() and st["max"] == vals.max() and st["mean"] == pytest.approx(vals.mean(), rel=1e-15)
    assert st["p50"] == pytest.approx(np.percentile(vals, 50), rel=1e-15)
    assert st["argmax"] == int(np.argmax(vals)) and st["argmin"] == int(np.argmin(vals))
    # 2 s runs have no "after 5 s" statistics: the worst run is the one of largest RMS error
    assert all(o["load_tracking"]["rms_after_5s"] is None for o in res.outcomes)
    assert s["worst_key"] == "load_tracking.rms"
    worst = int(np.argmax(vals))
    assert s["worst"]["run"] == worst and s["worst"]["params"] == res.params[worst]
    assert s["runs"] == 4 and s["ok"] == 4 and s["failed"] == s["diverged"] == s["refused"] == 0
    json.dumps(s, allow_nan=False)


def test_monte_carlo_does_not_depend_on_the_workers():
    sc = _sc()
    a = monte_carlo(sc, draws=5, seed=2, workers=1)
    b = monte_carlo(sc, draws=5, seed=2, workers=2)
    assert a.params == b.params and a.outcomes == b.outcomes


def test_invalid_draws_and_diverged_runs_are_counted_not_raised():
    # restitution 0.9 +/- 50 % reaches 1.35 > 1 (an invalid plant): those draws are refused
    sc = _sc(rel=(("restitution", 0.5),), plant=paper_table2(contact="paper", restitution=0.9))
    res = monte_carlo(sc, draws=8, seed=0, workers=2)
    bad = [i for i, p in enumerate(res.params) if p["restitution"] > 1.0]
    assert bad and len(bad) < 8
    assert [o.index for o in res.failures] == bad
    assert all(isinstance(res.outcomes[i], RunError) and res.outcomes[i].kind in ("ValueError", "ScenarioError") for i in bad)
    s = res.summary
    assert s["refused"] == len(bad) and s["diverged"] == 0 and s["ok"] == 8 - len(bad)
    # an event budget the runs exceed: every draw diverges
    sc2 = replace(_sc(), simulation=SimulationConfig(duration=2.0, max_events=1))
    s2 = monte_carlo(sc2, draws=3, seed=0, workers=1).summary
    assert s2["diverged"] == 3 and s2["ok"] == 0 and s2["metrics"] == {}


def test_corners_are_the_vertices_of_the_box():
    sc = _sc()
    params, scs = corner_scenarios(sc, ["motor_inertia", "backlash"])
    assert len(params) == 4
    got = {(p["motor_inertia"], p["backlash"]) for p in params}
    assert got == {(0.02 * a, 0.1 * b) for a in (0.8, 1.2) for b in (0.7, 1.3)}
    assert all(s.controller.nominal == sc.plant for s in scs)
    assert len(corner_scenarios(sc)[0]) == 8
    assert len(corner_scenarios(sc, [("gear_ratio", 0.1)])[0]) == 2
    with pytest.raises(ValueError, match="not in the scenario"):
        corner_scenarios(sc, ["motor_damping"])
    res = corners(sc, ["motor_inertia"], workers=2)
    assert res.outcomes == [metrics(simulate(s)) for s in corner_scenarios(sc, ["motor_inertia"])[1]]


def test_sweep_applies_the_dotted_key_like_an_override():
    sc = _sc(rel=())
    res = sweep(sc, "controller.gamma", [50.0, 100.0, -1.0], workers=2)
    assert res.params == [{"controller.gamma": 50.0}, {"controller.gamma": 100.0}, {"controller.gamma": -1.0}]
    assert res.outcomes[1] == metrics(simulate(sc))  # gamma = 100 is the scenario's own value
    assert res.outcomes[0] == metrics(simulate(replace(sc, controller=replace(sc.controller, gamma=50.0))))
    assert isinstance(res.outcomes[2], RunError) and "controller.gamma" in res.outcomes[2].message
    assert res.summary["refused"] == 1


def _toml_file(tmp_path, sc):
    from gearplay.scenario import scenario_to_toml

    path = tmp_path / "mc.toml"
    path.write_text(scenario_to_toml(sc), encoding="utf-8")
    return path


def test_main_writes_the_study_files(tmp_path, capsys):
    """The first version's entry point (gearplay.studies.study.main) runs today's command; same draws."""
    path = _toml_file(tmp_path, _sc())
    out = tmp_path / "out"
    args = argparse.Namespace(scenario=str(path), draws=3, workers=1, seed=5, out=str(out))
    assert main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 3 and summary["settings"]["seed"] == 5
    with open(out / "draws.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3
    params, _ = draw_scenarios(_sc(), 3, seed=5)
    assert [float(r["plant.motor_inertia"]) for r in rows] == [p["motor_inertia"] for p in params]
    assert all(r["status"] == "ok" for r in rows)
    assert {"draws.csv", "runs.parquet", "summary.json", "study.html"} <= set(os.listdir(out))
    assert not [n for n in os.listdir(out) if n.endswith(".tmp")]  # no temporary files left behind
    assert "3 runs" in capsys.readouterr().out


def test_main_needs_an_uncertainty_section(tmp_path):
    path = _toml_file(tmp_path, _sc(rel=()))
    args = argparse.Namespace(scenario=str(path), draws=2, workers=1, seed=0, out=str(tmp_path / "o"))
    with pytest.raises(ValueError, match="uncertainty"):
        main(args)
    assert not (tmp_path / "o").exists()


def test_main_checks_out_before_running_and_leaves_it_alone_on_failure(tmp_path, monkeypatch):
    from gearplay.apps.cli import CLIError

    path = _toml_file(tmp_path, _sc())
    target = tmp_path / "file"
    target.write_text("x")
    ran = []
    monkeypatch.setattr("gearplay.studies.command._nominal", lambda *a, **k: ran.append(1))
    with pytest.raises(CLIError, match="not a directory"):
        main(argparse.Namespace(scenario=str(path), draws=2, workers=1, seed=0, out=str(target)))
    assert not ran and target.read_text() == "x"
