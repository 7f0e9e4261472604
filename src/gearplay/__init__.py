"""gearplay: gearbox-connected two-mass drives with backlash.

Quick start::

    import gearplay
    sc = gearplay.load_scenario("paper-test1", overrides={"simulation.duration": 20})
    res = gearplay.simulate(sc)
    print(gearplay.metrics(res)["load_tracking"])
    res.plot("summary.png")
"""

__version__ = "0.1.0"

__all__ = ["load_scenario", "simulate", "metrics", "Scenario", "Result", "SimulationError"]


def __getattr__(name):  # lazy: keep `gearplay --help` fast
    if name == "load_scenario":
        from .scenario import load_scenario

        return load_scenario
    if name == "simulate":
        from .simulate import simulate

        return simulate
    if name == "metrics":
        from .metrics import metrics

        return metrics
    if name == "Scenario":
        from .config import Scenario

        return Scenario
    if name in ("Result", "SimulationError"):
        from . import result

        return getattr(result, name)
    raise AttributeError(name)
