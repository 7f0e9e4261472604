"""gearplay: gearbox-connected two-mass drives with backlash.

Quick start::

    import gearplay
    sc = gearplay.load_scenario("paper-test1", overrides={"simulation.duration": 20})
    res = gearplay.simulate(sc)
    print(gearplay.metrics(res)["load_tracking"])
    res.plot("summary.png")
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
