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
    "load_scenario": ("scenario", "load_scenario"),
    "simulate": ("simulate", "simulate"),
    "metrics": ("metrics", "metrics"),
    "Scenario": ("config", "Scenario"),
    "Result": ("result", "Result"),
    "SimulationError": ("result", "SimulationError"),
    "simulate_batch": ("batch", "simulate_batch"),
}


def __getattr__(name):  # lazy: keep `gearplay --help` fast
    if name not in _LAZY:
        raise AttributeError(name)
    import importlib

    mod, attr = _LAZY[name]
    obj = getattr(importlib.import_module(f"{__name__}.{mod}"), attr)
    # importing gearplay.simulate / gearplay.metrics binds the *submodule* under the same
    # name in this package; bind the function instead so later look-ups see it
    globals()[name] = obj
    return obj
