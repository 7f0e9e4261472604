"""Limit cycles of the pid drive: predicted by harmonic balance, checked by simulation, side by side.

The check runs the scenario's pid on the compiled engine (``gearplay.simulate``, the realistic
loop) holding a constant position (reference 0 without the step profile, no load torque), started
from the predicted cycle's state (theta_m and its speed from the motor's harmonics at phase 0, the load from the
element's orbit; the integrator at 0) or, with no prediction, from a kick (the load displaced by
half the play). It measures over the last half of the run:

* the cycle's frequency from the upward zero crossings of theta_l - mean (their spread says
  whether it is periodic);
* the fundamental amplitudes of theta_l and theta_m (projection on sin / cos over the whole
  periods) and their half peak-to-peak;
* the total harmonic distortion of theta_m (the input of the load-side describing function) and
  of the load-side deflection theta_m / N - theta_l (the dead zone's input): the filtering
  hypothesis is measured, THD > :data:`THD_POOR` marks it as failing;
* "none" when theta_l's half peak-to-peak over the last quarter is below
  1e-3 beta / N, or when it decays (the last eighth below 0.7 times the one before).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: total harmonic distortion of a describing function's input above which the filtering hypothesis fails
THD_POOR = 0.1


def hold_scenario(sc, duration: float, output_rate: float, x0):
    """The scenario holding a constant position: reference 0 (not shaped: ``step_profile = false``), no load
    torque, state ``x0``."""
    opts = dict(sc.controller.options)
    opts["step_profile"] = False
    ctrl = dataclasses.replace(sc.controller, options=tuple(sorted(opts.items())))
    ref = dataclasses.replace(sc.reference, kind="steps", times=(0.0,), values=(0.0,))
    dist = dataclasses.replace(sc.disturbance, kind="none")
    sim = dataclasses.replace(sc.simulation, duration=float(duration), output_rate=float(output_rate),
                              initial_state=tuple(float(v) for v in x0))
    return sc.replace(controller=ctrl, reference=ref, disturbance=dist, simulation=sim)


def _fundamental(t, y, f):
    w = 2 * math.pi * f
    c = np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(c, y, rcond=None)
    fit = c[:, :2] @ coef[:2]
    resid = y - coef[2] - fit
    a1 = float(math.hypot(coef[0], coef[1]))
    thd = float(np.sqrt(np.mean(resid**2)) / (a1 / math.sqrt(2))) if a1 > 0 else math.inf
    return a1, thd


def measure_cycle(res) -> dict:
    """The cycle of a hold run (module docstring).

    Returns
    -------
    dict
        ``cycle`` (bool), ``frequency_hz``, ``period_spread`` (std / mean of the periods),
        ``theta_l``, ``theta_m`` (fundamental amplitudes [rad]), ``theta_l_peak``, ``theta_m_peak``
        (half peak-to-peak [rad]), ``thd_theta_m``, ``thd_deflection``, ``torque_peak`` [N m],
        ``saturated`` (the torque limit reached), ``why`` (for no cycle).
    """
    sc = res.scenario
    p = sc.plant
    t = res.t
    n = t.size
    half = slice(n // 2, n)
    th_l = res.theta_l
    quarter = th_l[3 * n // 4:]
    e1, e2 = th_l[3 * n // 4: 7 * n // 8], th_l[7 * n // 8:]
    floor = 1e-3 * p.backlash / p.gear_ratio
    out = {"cycle": False, "frequency_hz": None, "period_spread": None, "theta_l": None, "theta_m": None,
           "theta_l_peak": float(np.ptp(quarter) / 2), "theta_m_peak": float(np.ptp(res.theta_m[3 * n // 4:]) / 2),
           "thd_theta_m": None, "thd_deflection": None, "torque_peak": float(np.max(np.abs(res.torque[half]))),
           "saturated": False, "why": None}
    lim = sc.controller.torque_limit
    out["saturated"] = bool(lim is not None and out["torque_peak"] >= lim * (1 - 1e-9))
    if out["theta_l_peak"] < floor:
        out["why"] = f"the load rests (half peak-to-peak {out['theta_l_peak']:.3g} rad < {floor:.3g})"
        return out
    if np.ptp(e2) < 0.7 * np.ptp(e1):
        out["why"] = "the motion decays"
        return out
    th, y = t[half], th_l[half] - np.mean(th_l[half])
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if up.size < 4:
        out["why"] = "fewer than three periods in the last half"
        return out
    tz = th[up] - y[up] * (th[up + 1] - th[up]) / (y[up + 1] - y[up])
    per = np.diff(tz)
    f = 1.0 / float(np.mean(per))
    sel = (th >= tz[0]) & (th < tz[-1])
    a_l, _ = _fundamental(th[sel], th_l[half][sel], f)
    a_m, thd_m = _fundamental(th[sel], res.theta_m[half][sel], f)
    defl = res.theta_m[half][sel] / p.gear_ratio - th_l[half][sel]
    _, thd_x = _fundamental(th[sel], defl, f)
    out.update(cycle=True, frequency_hz=f, period_spread=float(np.std(per) / np.mean(per)), theta_l=a_l, theta_m=a_m,
               thd_theta_m=thd_m, thd_deflection=thd_x)
    return out


def simulate_hold(sc, x0, period_s: float | None):
    """Run :func:`hold_scenario` from ``x0`` for ~25 predicted periods (10 ... 60 s) and measure it."""
    import gearplay
    from gearplay.sim.run import n_control_samples

    T = period_s if period_s and math.isfinite(period_s) else 2.0
    duration = min(max(25.0 * T, 10.0), 60.0)
    rate = min(sc.controller.sample_rate, max(1000.0, 400.0 / T))
    hs = hold_scenario(sc, duration, rate, x0)
    # torque_input = 0: the realistic loop for every plant (one compiled loop for pid)
    res = gearplay.simulate(hs, torque_input=np.zeros(n_control_samples(hs)))
    m = measure_cycle(res)
    m["duration_s"] = duration
    m["x0"] = [float(v) for v in x0]
    return m, res


def predicted_state(sc, omega: float, M, y0: float, v0: float):
    """The simulation's initial state from a predicted cycle: theta_m, omega_m from the harmonics M at t = 0."""
    M = np.asarray(M, dtype=complex)
    k = 2 * np.arange(M.size) + 1
    th_m = float(np.sum(M).real)
    w_m = float(np.sum(1j * k * omega * M).real)
    n, b = sc.plant.gear_ratio, sc.plant.backlash
    y = min(max(y0, th_m - b), th_m + b)
    return (th_m, w_m, y / n, v0 / n)


def kick_state(sc):
    """The start without a prediction: the load displaced by half the play (motor side beta / 2), at rest."""
    n, b = sc.plant.gear_ratio, sc.plant.backlash
    return (0.0, 0.0, -0.5 * b / n, 0.0)
