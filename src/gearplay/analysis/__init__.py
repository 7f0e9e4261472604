"""The frequency domain: plant per mode, measured frequency response, loops and margins, limit cycles.

``gearplay analyze`` (docs/analysis.md) runs every piece; each is a function of this package
(imported on first use, like :mod:`gearplay`)::

    from gearplay import analysis
    sc = gearplay.load_scenario("elastic-test1")
    models = analysis.mode_models(sc)              # {"contact": StateSpace, "gap": StateSpace} (python-control)
    table = analysis.modal_table(sc.plant)         # resonance / anti-resonance, damping ratios, inertia ratio
    small, large = analysis.frf_pair(sc, (0.5, 100.0))   # the measured FRF at two amplitudes (H1, coherence)
    pid = gearplay.load_scenario("elastic-test1", {"controller.kind": "pid"})
    loop = analysis.pid_loop(pid)                  # the sampled loop (python-control, dt = 1 / sample_rate)
    analysis.loop_margins(loop)                    # gain / phase margins, Ms, bandwidth
    study = analysis.limit_cycles(pid, loop)       # describing functions, harmonic balance, simulation check
    an = analysis.analyze(sc)                      # all of it (analysis_json(an) is analysis.json)

Describing functions: :func:`dead_zone_df`, :func:`mesh_df`, :func:`backlash_df` (Tustin),
:func:`coulomb_df`, :func:`saturation_df`, :func:`fourier_df`; harmonic balance:
:func:`solve_balance`; the load-side describing function: :mod:`gearplay.analysis.loadside`,
:mod:`gearplay.analysis.loadbalance`.
"""

__all__ = ["analyze", "analysis_json", "mode_models", "modal_table", "contact_model", "gap_model", "frf_pair",
           "measure_frf", "pid_loop", "loop_margins", "limit_cycles", "dead_zone_df", "mesh_df", "backlash_df",
           "coulomb_df", "saturation_df", "fourier_df", "solve_balance"]

_LAZY = {
    "analyze": "report", "analysis_json": "report",
    "mode_models": "plant", "modal_table": "plant", "contact_model": "plant", "gap_model": "plant",
    "frf_pair": "frf", "measure_frf": "frf",
    "pid_loop": "loop", "loop_margins": "loop",
    "limit_cycles": "limitcycles",
    "dead_zone_df": "describing", "mesh_df": "describing", "backlash_df": "describing", "coulomb_df": "describing",
    "saturation_df": "describing", "fourier_df": "describing",
    "solve_balance": "balance",
}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(name)
    import importlib

    obj = getattr(importlib.import_module(f"{__name__}.{_LAZY[name]}"), name)
    globals()[name] = obj
    return obj
