"""What ``gearplay identify`` writes: ``identification.json`` and ``identified.toml``.

``identification.json`` holds every estimate with its unit, standard errors (Jacobian and window
bootstrap), the three 95 % intervals (Jacobian, bootstrap, reported = their union, widened by the
lack-of-fit factor), the initial estimate; the parameters the log does not fix with the reason and the
value they are held at; the correlation matrix; NRMSE and residual rms per signal; the windows used
and left out; what the log showed (quanta, reversals, crossings) and the timing.

``identified.toml`` is a complete scenario: the ``--scenario`` BASE (or a default hybrid-smc drive at
the log's sample rate, its torque limit the largest logged torque, the log's encoders as ``[sensors]``)
whose ``[plant]`` holds the estimates, with a comment block naming what was held and why.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay.identify.params import PARAMS

__all__ = ["identification_record", "identified_scenario", "identified_toml"]


def _round_up(x: float) -> float:
    """x rounded up to two significant digits."""
    if not x > 0:
        return 1.0
    e = math.floor(math.log10(x)) - 1
    return math.ceil(x / 10 ** e) * 10 ** e


def _estimate_rows(ident) -> dict:
    out = {}
    unc = ident.unc
    for i, k in enumerate(ident.keys):
        info = PARAMS[k]
        out[k] = {
            "value": ident.values[k], "unit": info.unit, "symbol": info.symbol, "identifiable": True,
            "se_jacobian": float(unc.se_jac[i]), "se_bootstrap": float(unc.se_boot[i]),
            "ci95": [float(unc.ci[i, 0]), float(unc.ci[i, 1])],
            "ci95_jacobian": [float(unc.ci_jac[i, 0]), float(unc.ci_jac[i, 1])],
            "ci95_bootstrap": [float(unc.ci_boot[i, 0]), float(unc.ci_boot[i, 1])],
            "initial": ident.initial.get(k),
        }
    for k, why in ident.not_identifiable.items():
        info = PARAMS[k]
        src = "scenario" if ident.settings.base is not None else "fit"
        out[k] = {"value": None, "unit": info.unit, "symbol": info.symbol, "identifiable": False, "why": why,
                  "held_at": ident.values.get(k), "held_from": src, "initial": ident.initial.get(k)}
    for k, v in ident.settings.fixed:
        if k in PARAMS:
            out[k] = {"value": float(v), "unit": PARAMS[k].unit, "symbol": PARAMS[k].symbol, "fixed": True}
        else:
            out[k] = {"value": float(v), "fixed": True}
    return out


def identification_record(ident, toml_name: str = "identified.toml") -> dict:
    """The content of identification.json (module docstring)."""
    prep, w, unc = ident.prep, ident.windows, ident.unc
    log = prep.log
    res = ident.residual
    rms = {k: (float(np.sqrt(np.nanmean(v ** 2))) if v is not None else None) for k, v in res.items()}
    return {
        "log": {"source": log.source, "samples": log.n, "sample_rate_hz": log.rate, "duration_s": log.duration,
                "load_encoder": log.has_load, "quantum_motor_rad": prep.q_m, "quantum_load_rad": prep.q_l,
                "motor_reversals": prep.reversals, "gap_crossings": prep.crossings,
                "gear_ratio_from": prep.gear_ratio_source},
        "model": {"contact": ident.settings.model, "friction": ident.settings.friction,
                  "fixed": {k: float(v) for k, v in ident.settings.fixed}, "window_s": w.length / log.rate,
                  "residual_stride": w.stride, "windows_used": [float(log.t[k]) for k in w.starts],
                  "windows_left_out": [float(log.t[k]) for k in ident.dropped],
                  "residual_scale_rad": {"theta_m": ident.sigma[0], "theta_l": ident.sigma[1] if log.has_load else None}},
        "estimates": _estimate_rows(ident),
        "correlation": {"keys": list(ident.keys), "matrix": unc.correlation.tolist()},
        "fit": {"nrmse": ident.nrmse, "residual_rms_rad": rms, "lack_of_fit_factor": unc.scale,
                "bootstrap_draws": unc.draws, "cost": ident.cost, "evaluations": ident.nfev},
        "plant": {k: v for k, v in ident.plant.__dict__.items()},
        "scenario_file": toml_name,
        "timing_s": ident.timing,
    }


def identified_scenario(ident):
    """The identified plant in the ``--scenario`` BASE, or in a default hybrid-smc scenario (module docstring)."""
    from gearplay.model.config import ControllerConfig, DisturbanceConfig, ReferenceConfig, Scenario, SensorsConfig, \
        SimulationConfig

    base = ident.settings.base
    if base is not None:
        return base.replace(plant=ident.plant, name=f"{base.name}-identified")
    prep = ident.prep
    log = prep.log
    counts = lambda q: int(round(2 * math.pi / q)) if q > 0 else 0  # noqa: E731
    sensors = SensorsConfig(motor_counts=counts(prep.q_m), load_counts=counts(prep.q_l), load_encoder=log.has_load)
    ctrl = ControllerConfig(kind="hybrid-smc", sample_rate=float(round(log.rate, 6)),
                            torque_limit=_round_up(float(np.max(np.abs(log.torque)))))
    return Scenario("identified", ident.plant, ctrl, reference=ReferenceConfig(),
                    disturbance=DisturbanceConfig(kind="none"), simulation=SimulationConfig(duration=50.0),
                    description=f"identified from {log.source} by gearplay identify", sensors=sensors)


def identified_toml(ident) -> str:
    """identified.toml: :func:`identified_scenario` as TOML, after a comment block on how it was identified."""
    from gearplay.scenario import scenario_to_toml

    sc = identified_scenario(ident)
    lines = [f"identified by gearplay identify from {ident.prep.log.source}; "
             f"model {ident.settings.model}, friction {'on' if ident.settings.friction else 'off'}",
             "estimates and 95 % intervals: identification.json"]
    for k, v in ident.settings.fixed:
        lines.append(f"plant.{k} = {v:g} pinned (--fix)")
    for k, why in ident.not_identifiable.items():
        src = "the --scenario value" if ident.settings.base is not None else "where the fit left it"
        lines.append(f"plant.{k}: not identifiable from this log ({why}); held at {ident.values.get(k):.6g} ({src})")
    if ident.settings.base is None:
        lines.append("controller, reference, [sensors]: a default hybrid-smc drive at the log's rate; "
                     "torque limit = the largest logged torque")
    return "".join(f"# {x}\n" for x in lines) + scenario_to_toml(sc)
