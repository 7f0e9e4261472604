"""The identification campaign: logs of random drives no test names, and how well a fit recovers them.

A case is a random plant (:func:`random_plant`) and one of three experiments:

``gp/gearplay``
    ``gearplay experiment`` designed from rough values (the truth times factors in [0.7, 1.3]) and
    simulated by gearplay itself (Coulomb friction with a breakaway level 1.2-1.5 x, its elastic mesh
    or rigid teeth, 2^16 / 2^18-count encoders);
``gp/truth``
    the same designed experiment run on the independent simulator :mod:`truth` (steep tanh friction,
    its own mesh / impact logic and keeper);
``other/truth``
    "someone else's" experiment on :mod:`truth`: a PD keeper (1.5 Hz, damping 0.7) on slow sine
    reversals N A sin(2 pi t / T) (N A = 3 ... 5 beta, T = 4 ... 6 s) plus a random-phase multisine
    (2 ... 80 Hz, rms 6 % of the torque limit).

Ranges: N in {3, 4, 5, 6, 8, 10}; J_m log-uniform 0.005 ... 0.05 kg m^2; J_l / N^2 = (1 ... 10) J_m;
beta 0.03 ... 0.15 rad; mesh 2 ... 30 kN m/rad with damping ratio 0.03 ... 0.15, or rigid (one case in
four); torque limit 13 J N m; Coulomb levels 0.5 ... 2 % (motor) and 2 ... 8 % (load) of the limit;
B_m = (0.05 ... 0.3 1/s) J_m, B_l = (0.02 ... 0.15 1/s) J_l; tanh speed scale 1e-5 ... 1e-4 rad/s.
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import truth  # noqa: E402

KINDS = ("gp/gearplay", "gp/truth", "other/truth")
#: the accuracy targets of the issue (relative)
TARGETS = {"backlash": 0.02, "motor_inertia": 0.03, "load_inertia": 0.03, "motor_coulomb": 0.10, "load_coulomb": 0.10,
           "mesh_stiffness": 0.10, "motor_damping": 0.25, "load_damping": 0.25}
TARGETS_MOTOR_ONLY = {"backlash": 0.05, "J": 0.05}


@dataclass
class Case:
    """One log of the campaign with the truth it came from."""

    name: str
    kind: str
    load_encoder: bool
    true: dict  # gearplay plant keys -> true value (mesh keys only for an elastic plant)
    log: object  # DriveLog
    rough: object  # the Scenario the experiment was designed from
    extra: dict = field(default_factory=dict)


def _logu(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def random_plant(rng) -> tuple:
    """(TruePlant, true values in gearplay's keys, torque limit [N m])."""
    N = float(rng.choice([3, 4, 5, 6, 8, 10]))
    Jm = _logu(rng, 0.005, 0.05)
    Jl = N * N * Jm * _logu(rng, 1.0, 10.0)
    beta = float(rng.uniform(0.03, 0.15))
    J = Jm + Jl / N ** 2
    T = 13.0 * J
    Fm, Fl = T * _logu(rng, 0.005, 0.02), T * _logu(rng, 0.02, 0.08)
    Bm, Bl = Jm * _logu(rng, 0.05, 0.3), Jl * _logu(rng, 0.02, 0.15)
    rigid = rng.uniform() < 0.25
    k = c = 0.0
    if not rigid:
        k = _logu(rng, 2e3, 3e4)
        mu = Jl * N ** 2 * Jm / (Jl + N ** 2 * Jm)
        c = 2.0 * float(rng.uniform(0.03, 0.15)) * math.sqrt(k * mu)
    eps = _logu(rng, 1e-5, 1e-4)
    tp = truth.TruePlant(J_m=Jm, J_l=Jl, B_m=Bm, B_l=Bl, N=N, beta=beta, F_m=Fm, F_l=Fl, k=k, c=c, eps_m=eps, eps_l=eps)
    true = dict(backlash=beta, motor_inertia=Jm, load_inertia=Jl, motor_damping=Bm, load_damping=Bl, gear_ratio=N,
                motor_coulomb=Fm, load_coulomb=Fl)
    if not rigid:
        true.update(mesh_stiffness=k, mesh_damping=c)
    return tp, true, T


def gearplay_scenario(true: dict, T: float, load_encoder: bool = True, static: float = 1.0, rate: float = 10000.0):
    """A gearplay scenario of the plant (Coulomb friction, breakaway ``static`` x), 2^16 / 2^18 encoders."""
    from gearplay.model.config import ControllerConfig, DisturbanceConfig, Scenario, SensorsConfig, SimulationConfig
    from gearplay.model.params import PlantParams

    kw = {k: v for k, v in true.items()}
    kw["contact"] = "elastic" if "mesh_stiffness" in kw else "rigid"
    if static > 1.0:
        kw["motor_static"] = static * kw["motor_coulomb"]
        kw["load_static"] = static * kw["load_coulomb"]
    plant = PlantParams(**kw)
    return Scenario("campaign", plant, ControllerConfig(kind="keeper", sample_rate=rate, torque_limit=T),
                    disturbance=DisturbanceConfig(kind="none"), simulation=SimulationConfig(output_rate=rate),
                    sensors=SensorsConfig(motor_counts=2 ** 16, load_counts=2 ** 18, load_encoder=load_encoder))


def rough_scenario(true: dict, T: float, rng, rate: float = 10000.0):
    """What the engineer guesses: inertias, gap and stiffness within +/- 30 %, the gear ratio and limit exact."""
    g = dict(true)
    for k in ("motor_inertia", "load_inertia", "backlash", "mesh_stiffness"):
        if k in g:
            g[k] *= float(rng.uniform(0.7, 1.3))
    for k in ("motor_damping", "load_damping", "motor_coulomb", "load_coulomb", "mesh_damping"):
        g.pop(k, None)
    g.update(motor_damping=0.0, load_damping=0.0)
    if "mesh_stiffness" in g:
        g["mesh_damping"] = 0.0
    return gearplay_scenario(g, T, rate=rate)


def _log_from(d: dict, load_encoder: bool, source: str):
    from gearplay.identify.log import DriveLog, check_log

    log = DriveLog(t=d["t"], torque=d["torque"], theta_m=d["theta_m"],
                   theta_l=d["theta_l"] if load_encoder else None, source=source)
    check_log(log)
    return log


def make_case(seed: int, kind: str, load_encoder: bool = True, duration: float = 20.0, rate: float = 10000.0) -> Case:
    """The case of ``seed`` (its plant, rough values and noise all drawn from it) with experiment ``kind``."""
    from gearplay.identify.experiment import design_experiment, excitation, simulate_experiment

    rng = np.random.default_rng(seed)
    tp, true, T = random_plant(rng)
    rough = rough_scenario(true, T, rng, rate)
    name = f"{kind}#{seed}{'' if load_encoder else ' (motor only)'}"
    n = int(round(duration * rate))
    if kind == "gp/gearplay":
        sc = gearplay_scenario(true, T, load_encoder, static=float(rng.uniform(1.2, 1.5)), rate=rate)
        exp = design_experiment(rough, duration)
        _, d = simulate_experiment(sc, exp)
        return Case(name, kind, load_encoder, true, _log_from(d, load_encoder, name), rough)
    if kind == "gp/truth":
        exp = design_experiment(rough, duration)
        rig = truth.Rig(sample_rate=rate, duration=duration, torque_limit=T, K_p=exp.K_p, K_d=exp.K_d,
                        speed_filter=exp.speed_filter, ref_amplitude=exp.amplitude, ref_period=exp.period,
                        ref_from_rest=True)
        u = excitation(exp, n)
    else:
        J = tp.J_m + tp.J_l / tp.N ** 2
        w = 2 * math.pi * 1.5
        rig = truth.Rig(sample_rate=rate, duration=duration, torque_limit=T, K_p=J * w * w, K_d=1.4 * J * w,
                        speed_filter=30.0, ref_amplitude=float(rng.uniform(3, 5)) * tp.beta / tp.N,
                        ref_period=float(rng.uniform(4, 6)))
        u = truth.multisine(duration, rate, 2.0, 80.0, 0.06 * T, seed=seed)
    d, _ = truth.simulate_log(tp, rig, u_ff=u, seed=seed)
    return Case(name, kind, load_encoder, true, _log_from(d, load_encoder, name), rough)


def evaluate(case: Case, ident) -> list:
    """One row per parameter with a target: (key, true, estimate or None, rel. error, inside the 95 % interval,
    identifiable)."""
    rows = []
    if case.load_encoder:
        keys = [k for k in TARGETS if k in case.true] + (["mesh_damping"] if "mesh_damping" in case.true else [])
        for k in keys:
            t = case.true[k]
            if k in ident.keys:
                i = ident.keys.index(k)
                v = ident.values[k]
                lo, hi = ident.unc.ci[i]
                rows.append((k, t, v, v / t - 1.0, bool(lo <= t <= hi), True))
            else:
                rows.append((k, t, None, None, None, False))
        return rows
    N = case.true["gear_ratio"]
    Jt = case.true["motor_inertia"] + case.true["load_inertia"] / N ** 2
    v = ident.values
    for k, t, est in (("backlash", case.true["backlash"], v["backlash"]),
                      ("J", Jt, v["motor_inertia"] + v["load_inertia"] / N ** 2)):
        inside = None
        if k == "backlash" and k in ident.keys:
            lo, hi = ident.unc.ci[ident.keys.index(k)]
            inside = bool(lo <= t <= hi)
        rows.append((k, t, est, est / t - 1.0, inside, True))
    return rows
