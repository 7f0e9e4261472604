"""The limit-cycle study of a pid drive: every prediction next to the simulated cycle.

:func:`limit_cycles` runs

* the classical describing functions (:mod:`gearplay.analysis.classical`: the gear's dead zone or
  Tustin backlash, each Coulomb friction alone),
* the load-side describing function (:mod:`gearplay.analysis.loadbalance`), first harmonic and
  with more harmonics,
* the simulation check (:mod:`gearplay.analysis.cycles`): one run from a kick, and one run
  started on each load-side prediction; the drive's cycle ("observed") is that of a started run
  that keeps cycling, else the kick's (a cycle and rest may coexist),

and compares, per prediction, the load's fundamental amplitude and the frequency with the
simulated cycle: **match** when the amplitude is within 20 % and the frequency within 10 %, or
when the prediction says none and none appears.

Where the describing function is known to be poor (flagged per row, with the reason):

* the filtering hypothesis: the a-priori index rho = |G(3 j omega) Y_3| / |G(j omega) Y_1| (the
  third harmonic the nonlinearity's output puts back at its input, relative to the fundamental)
  above 0.1, or the simulated input's distortion above :data:`gearplay.analysis.cycles.THD_POOR`;
* the dead zone barely entered (A / delta - 1 < 0.1: the mesh torque is a train of impacts);
* Tustin's model holds the load still in the gap: poor when the load would coast longer than
  a quarter period (its Coulomb friction stops it after J_l V / F_l);
* a bouncing mesh (e* > 0 in :mod:`gearplay.analysis.loadside`): the orbit hinges on the motor's
  speed at the instant of each impact, which the fundamental alone does not give;
* static friction above the Coulomb level (stick-slip: no sinusoid);
* the torque limit reached in the simulated cycle (saturation is not in the balance).
"""

from __future__ import annotations

import math

import numpy as np

AMPLITUDE_TOL = 0.2
FREQUENCY_TOL = 0.1


def _rho_static(G, w, output_of_sin, A):
    """rho for a static (or hysteretic) nonlinearity: |G(3w)| |Y_3| / (|G(w)| |Y_1|) from its output over a period."""
    y = output_of_sin(A)
    Y = np.fft.rfft(y) * (2.0 / y.size)
    g1, g3 = np.asarray(G(np.array([w, 3 * w])))
    return float(abs(g3) * abs(Y[3]) / (abs(g1) * abs(Y[1]))) if abs(Y[1]) > 0 else math.inf


def _classical_flags(sc, b, c) -> tuple:
    from gearplay.analysis.describing import backlash_output

    p = sc.plant
    th = 2 * math.pi * np.arange(4096) / 4096
    notes = []
    if b.name == "dead zone":
        d = b.a_min

        def out(A):
            x = A * np.sin(th)
            return np.where(np.abs(x) > d, x - d * np.sign(x), 0.0)

        rho = _rho_static(b.G, c.omega, out, c.amplitude)
        if c.amplitude / d - 1 < 0.1:
            notes.append(f"the dead zone is barely entered (A / delta - 1 = {c.amplitude / d - 1:.2g}): the mesh torque is a train of impacts")
    elif b.name.startswith("backlash"):
        rho = _rho_static(b.G, c.omega, lambda A: backlash_output(A, p.backlash, 4096), c.amplitude)
        notes.append(_tustin_note(sc, c.omega, c.amplitude))
    else:
        rho = _rho_static(b.G, c.omega, lambda A: np.sign(np.sin(th)), c.amplitude)
    return rho, [n for n in notes if n]


def _tustin_note(sc, omega, A):
    p = sc.plant
    v = A * omega / p.gear_ratio  # the load's speed when it leaves the motor [rad/s]
    quarter = 0.5 * math.pi / omega
    if p.load_coulomb > 0:
        t_stop = p.load_inertia * v / p.load_coulomb
        if t_stop > quarter:
            return (f"Tustin's model holds the load still in the gap; this load coasts {t_stop:.3g} s "
                    f"(J_l V / F_l) against a quarter period of {quarter:.3g} s")
        return ""
    return "Tustin's model holds the load still in the gap; this load has no Coulomb friction: it coasts"


def _plant_notes(sc) -> list:
    p = sc.plant
    notes = []
    if p.motor_breakaway > p.motor_coulomb or p.load_breakaway > p.load_coulomb:
        notes.append("static friction above the Coulomb level: stick-slip is not a sinusoid")
    return notes


def _row(method, pred, sim, notes, rho=None, stable=None) -> dict:
    """One comparison row: the prediction (dict with theta_l, frequency_hz or None), the simulated cycle."""
    row = {"method": method, "predicted": pred, "stable": stable, "rho": rho, "simulated": sim, "notes": list(notes)}
    sim_cycle = sim is not None and sim.get("cycle")
    if pred is None:
        row["verdict"] = "match (none, none)" if not sim_cycle else "miss (none predicted, a cycle appears)"
        return row
    if not sim_cycle:
        row["verdict"] = "miss (predicted, none appears)" if stable else "match (unstable: none appears)"
        return row
    ea = pred["theta_l"] / sim["theta_l"] - 1.0
    ef = pred["frequency_hz"] / sim["frequency_hz"] - 1.0
    row["amplitude_error"], row["frequency_error"] = ea, ef
    ok = abs(ea) <= AMPLITUDE_TOL and abs(ef) <= FREQUENCY_TOL
    row["verdict"] = "match" if ok else "miss"
    if sim.get("saturated"):
        row["notes"].append("the torque limit is reached in the simulated cycle (saturation is not in the balance)")
    if rho is not None and rho > 0.1:
        row["notes"].append(f"filtering hypothesis: rho = {rho:.2g} > 0.1")
    return row


def limit_cycles(sc, loop=None, harmonics: int = 6, check: bool = True) -> dict:
    """Predictions and the simulation check for the scenario's pid (module docstring).

    Parameters
    ----------
    sc : Scenario
        Its pid (``controller.kind`` must have a linear form) on its plant.
    loop : PidLoop, optional
        :func:`gearplay.analysis.loop.pid_loop` of ``sc`` (built if not given).
    harmonics : int
        The largest number of odd harmonics of the load-side balance.
    check : bool
        Run the simulations (False: predictions only).

    Returns
    -------
    dict
        ``classical`` (list of Balance), ``loadside`` (the first-harmonic result),
        ``multi`` (per load-side crossing, the multi-harmonic result), ``kick`` (the kick run's
        measurement), ``started`` (per load-side crossing, the run started on it), ``observed``
        (the drive's cycle: a started run's if it cycles, else the kick's), ``rows``
        (the comparison table), ``runs`` (the Results, for the figures).
    """
    from gearplay.analysis.classical import classical_balances
    from gearplay.analysis.cycles import THD_POOR, kick_state, predicted_state, simulate_hold
    from gearplay.analysis.loadbalance import first_harmonic, multi_harmonic
    from gearplay.analysis.loadside import LoadSide
    from gearplay.analysis.loop import pid_loop

    loop = loop or pid_loop(sc)
    classical = classical_balances(sc, loop)
    ls = first_harmonic(sc, loop)
    multi = [multi_harmonic(sc, loop, c, harmonics) for c in ls["crossings"]]
    out = {"classical": classical, "loadside": ls, "multi": multi, "kick": None, "started": [], "rows": [], "runs": {}}
    if not check:
        return out
    periods = [1.0 / c.frequency_hz for c in ls["crossings"] if c.stable]
    kick, res = simulate_hold(sc, kick_state(sc), periods[0] if periods else None)
    out["kick"], out["runs"]["kick"] = kick, res
    for i, (c, mh) in enumerate(zip(ls["crossings"], multi)):
        if mh is not None:
            x0 = predicted_state(sc, mh["omega"], mh["M"], mh["y0"], mh["v0"])
        else:
            x0 = predicted_state(sc, c.omega, [complex(c.amplitude)], c.extra["y0"], c.extra["v0"])
        m, r = simulate_hold(sc, x0, 1.0 / c.frequency_hz)
        out["started"].append(m)
        out["runs"][f"started{i}"] = r
    # the drive's cycle: a run started on a prediction that keeps cycling, else the kick's (a cycle and rest can
    # coexist: the kick may come to rest where a cycle exists)
    observed = next((st for st in out["started"] if st.get("cycle")), kick)
    out["observed"] = observed
    base = _plant_notes(sc)
    rows = out["rows"]
    for b in classical:
        stables = [c for c in b.crossings if c.stable]
        if not stables:
            tustin = [_tustin_note(sc, 1.0, 0.0)] if b.name.startswith("backlash") and not sc.plant.load_coulomb > 0 else []
            rows.append(_row(b.name, None, observed, base + tustin))
        for c in stables:
            rho, notes = _classical_flags(sc, b, c)
            pred = {"frequency_hz": c.frequency_hz, **b.amplitudes(c.omega, c.amplitude)}
            rows.append(_row(b.name, pred, observed, base + notes, rho, True))
    side = LoadSide.of_plant(sc.plant)
    bounce = ([f"a bouncing mesh (e* = {side.relative_restitution:.2g} > 0): the orbit hinges on the motor's speed at each impact"]
              if side.relative_restitution > 0 else [])
    if not ls["crossings"]:
        rows.append(_row("load side (1 harmonic)", None, observed, base + bounce))
    for c, mh, st in zip(ls["crossings"], multi, out["started"]):
        sim = st if st.get("cycle") else observed
        thd = [f"theta_m's distortion in the simulation {sim['thd_theta_m']:.2g} > {THD_POOR}"] if sim.get("cycle") and (sim.get("thd_theta_m") or 0) > THD_POOR else []
        rho = mh["harmonic_ratio"] if mh else None
        pred1 = {"frequency_hz": c.frequency_hz, "theta_l": c.extra["theta_l"], "theta_m": c.amplitude}
        rows.append(_row("load side (1 harmonic)", pred1, sim, base + bounce + thd, rho, c.stable))
        if mh is not None:
            predh = {"frequency_hz": mh["frequency_hz"], "theta_l": mh["theta_l"], "theta_m": mh["theta_m"]}
            rows.append(_row(f"load side ({mh['harmonics']} harmonics)", predh, sim, base + bounce, None, c.stable))
    return out
