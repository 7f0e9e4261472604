"""gearplay: gearbox-connected two-mass drives with backlash.

Quick start::

    import gearplay
    sc = gearplay.load_scenario("paper-test1", overrides={"simulation.duration": 20})
    res = gearplay.simulate(sc)
    print(gearplay.metrics(res)["load_tracking"])
    res.plot("summary.png")

Public API (imported on first use, so ``import gearplay`` and ``gearplay
--help`` stay fast):

``load_scenario(name_or_path, overrides=None) -> Scenario``
    A built-in scenario (``gearplay scenarios``) or a TOML file, with dotted
    overrides (``{"plant.backlash": 0.05}``), validated; a bad value is a
    ``ValueError`` naming the field.
``simulate(scenario, *, engine=None) -> Result``
    One run on the engine the scenario selects (sampled-data, continuous or
    the scipy reference); raises :class:`SimulationError` if it cannot finish.
``simulate_batch(scenarios, *, workers=None, ...) -> list``
    Many runs in parallel, bit-identical to the single runs; a failed run
    is a ``RunError`` in its slot.
``metrics(result) -> dict``
    Every figure of merit of a run, JSON-serialisable (docs/metrics.md).
``Scenario``, ``Result``, ``SimulationError``
    The frozen scenario, the run's time series and events, the error of a
    run that stopped.

Studies (Monte Carlo, corners, sweeps) are in :mod:`gearplay.studies.study`,
the controller comparison in :mod:`gearplay.studies.comparison`, figures in
:mod:`gearplay.results.plot`. Units are SI throughout: rad, rad/s, N m,
kg m^2, s; motor-side quantities unless named otherwise.
"""

__version__ = "0.1.0"

__all__ = ["load_scenario", "simulate", "simulate_batch", "metrics", "Scenario", "Result", "SimulationError"]


_LAZY = {
    "load_scenario": ("scenario.load", "load_scenario"),
    "simulate": ("sim.run", "simulate"),
    "metrics": ("results.measures", "metrics"),
    "Scenario": ("model.config", "Scenario"),
    "Result": ("results.result", "Result"),
    "SimulationError": ("results.result", "SimulationError"),
    "simulate_batch": ("studies.batch", "simulate_batch"),
}


def __getattr__(name):  # lazy: keep `gearplay --help` fast
    if name not in _LAZY:
        raise AttributeError(name)
    import importlib

    mod, attr = _LAZY[name]
    obj = getattr(importlib.import_module(f"{__name__}.{mod}"), attr)
    globals()[name] = obj
    return obj
