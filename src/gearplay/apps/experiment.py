"""``gearplay experiment SCENARIO --out DIR``: design an identification experiment and simulate it.

Writes ``experiment.json`` (the keeper's law and gains, the reference, the multisine's frequencies,
amplitudes and phases: :func:`gearplay.identify.experiment.experiment_record`), ``experiment.csv``
(t, theta_m_ref = N x(t), torque_ff) and ``log.csv``: the experiment run on the scenario's plant through
its ``[sensors]`` -- a log ``gearplay identify`` reads (docs/identification.md).
"""

from __future__ import annotations

__all__ = ["main", "FILES"]

FILES = ("experiment.json", "experiment.csv", "log.csv")


def main(args) -> int:
    import math

    import numpy as np

    from gearplay.apps.cli import _overrides, check_out_dir, write_outputs
    from gearplay.identify.experiment import (MULTISINE_PEAK, design_experiment, excitation, experiment_record,
                                              simulate_experiment)
    from gearplay.results.measures import metrics
    from gearplay.scenario import load_scenario
    from gearplay.textio import atomic_savetxt, atomic_write_text, fmt_num, json_dumps

    out = check_out_dir(args.out)
    sc = load_scenario(args.scenario, _overrides(args.set))
    exp = design_experiment(sc, duration=args.duration)
    res, log = simulate_experiment(sc, exp)
    rec = experiment_record(exp, sc)
    m = metrics(res)
    rec["simulated"] = {"max_impact_velocity_rad_s": m["max_impact_velocity"], "impacts": m["n_impacts"],
                        "peak_torque_nm": m["motor_torque"]["peak_abs"], "time_in_backlash_s": m["time_in_backlash"]}
    n = len(log["t"])
    t = np.arange(n) / exp.sample_rate
    x = exp.amplitude * (1.0 - np.cos(2 * math.pi * t / exp.period))
    plan = np.column_stack([t, exp.gear_ratio * x, excitation(exp, n)])
    cols = ["t", "torque", "theta_m"] + (["theta_l"] if "theta_l" in log else [])
    data = np.column_stack([log[c] for c in cols])

    def writer(tmp):
        atomic_write_text(tmp / "experiment.json", json_dumps(rec))
        atomic_savetxt(tmp / "experiment.csv", plan, "t,theta_m_ref,torque_ff", fmt="%.17g")
        atomic_savetxt(tmp / "log.csv", data, ",".join(cols), fmt="%.17g")

    names = write_outputs(out, writer)
    print(f"gearplay experiment: {sc.name}, {fmt_num(exp.duration)} s at {fmt_num(exp.sample_rate)} Hz")
    print(f"  keeper K_p = {fmt_num(exp.K_p, 4)} N m/rad, K_d = {fmt_num(exp.K_d, 4)} N m s/rad; reversals of "
          f"{fmt_num(2 * exp.gear_ratio * exp.amplitude, 3)} rad (motor) every {fmt_num(exp.period / 2, 3)} s")
    print(f"  multisine {len(exp.frequencies)} lines {fmt_num(exp.frequencies[0])}-{fmt_num(exp.frequencies[-1])} Hz, "
          f"peak {fmt_num(MULTISINE_PEAK * exp.torque_limit, 3)} N m; simulated: peak torque {fmt_num(m['motor_torque']['peak_abs'], 3)} "
          f"N m, largest impact {fmt_num(m['max_impact_velocity'], 3)} rad/s")
    print(f"  wrote {', '.join(names)} to {out}")
    return 0
