"""The paper's Figures 2–8 (Test 1) and 9–14 (Test 2) for one run.

Same quantities and axes as the paper; the zoom insets show the first
reversal (or the start). Fig. 4/10 add the flank the motor must reach,
N theta_l + beta sgn(x1d - N x3d) (dotted).
"""

from __future__ import annotations

import os

import numpy as np

from gearplay.apps.paper.measure import motion_reversals

__all__ = ["make_figures"]

REF = {"color": "k", "ls": "--", "lw": 1.0}
C0, C1, C2, C3 = ({"color": f"C{i}", "lw": 1.1} for i in range(4))


def _load_speed_reference(result) -> np.ndarray:
    """xdot_3d at the output times, as the controller reads it (literal or corrected)."""
    from gearplay.model.reference import load_reference, pack

    sc = result.scenario
    R, RT, RV = pack(sc.reference, sc.simulation.initial_state[2])
    lit = sc.controller.reading == "literal"
    return np.array([load_reference(R, RT, RV, float(x), lit)[1] for x in result.t])


def _zoom(result, revs):
    """The zoom window [s]: 0.1 s before to 0.7 s after the first reversal, else the start."""
    t_end = float(result.t[-1])
    if revs and revs[0] + 0.7 <= t_end:
        return (revs[0] - 0.1, revs[0] + 0.7)
    return (0.0, min(0.8, t_end)) if t_end > 0 else None


def _range(t, ys, z):
    """y limits of the series ``ys`` inside the time window ``z``, padded by 10 % (None: no finite sample)."""
    w = (t >= z[0]) & (t <= z[1])
    vals = np.concatenate([y[w] for y in ys]) if w.any() else np.array([])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return None
    lo, hi = float(vals.min()), float(vals.max())
    pad = 0.1 * (hi - lo) if hi > lo else 0.05 * max(abs(hi), 0.1)
    return (lo - pad, hi + pad)


def make_figures(test: str, result, d: str, tag: str) -> list[tuple[str, str]]:
    """Write the paper's figures for one run into directory ``d``; returns [(file, caption)]."""
    from gearplay.results.plot import timeseries_figure

    t = result.t
    N, beta = result.scenario.plant.gear_ratio, result.scenario.plant.backlash
    revs = motion_reversals(result)
    z = _zoom(result, revs)
    side = np.sign(result.x1d - N * result.x3d)
    flank = N * result.theta_l + beta * side
    s, cm = result.sliding, result.controller_mode
    s_cm = np.where(cm == 0, s, np.nan)
    s_bm = np.where(cm == 1, s, np.nan)
    plant_cm = (result.plant_mode != 0).astype(float)
    law_cm = (cm == 0).astype(float)
    out = []

    def fig(name, series, ylabel, caption, **kw):
        timeseries_figure(series, os.path.join(d, name), xlabel="t [s]", ylabel=ylabel, title=f"{caption} — {tag}", **kw)
        out.append((name, caption))

    motor = [(t, result.x1d, r"$x_{1d}$ ($x_d$)", REF), (t, result.theta_m, r"$\theta_m = x_1$", C0)]
    flank_s = (t, flank, r"flank $N\theta_l + \beta\,\mathrm{sgn}$", {"color": "C3", "ls": ":", "lw": 1.2})
    modes = [(t, plant_cm, "plant (1 = CM, 0 = BM)", {"color": "C0", "lw": 2.0}),
             (t, law_cm, "controller law (1 = CM, 0 = BM)", {"color": "C3", "lw": 1.0, "ls": "--"})]
    sliding = [(t, s_cm, r"$s_{cm}$ (CM law)", C0), (t, s_bm, r"$s_{bm}$ (BM law)", C1)]
    torque = [(t, result.torque, r"$T_m$", C2)]
    if test == "test1":
        fig("fig02_load_angle.png", [(t, result.x3d, r"$x_{3d}$", REF), (t, result.theta_l, r"$\theta_l = x_3$", C0)],
            "load angle [rad]", "Fig. 2: desired position x3d and load position θ_l")
        fig("fig03_motor_angle.png", motor, "motor angle [rad]", "Fig. 3: motor angle θ_m and reference x1d", zoom=z)
        fig("fig04_positions.png", motor + [(t, result.x3d, r"$x_{3d}$", {"color": "0.4", "ls": "-.", "lw": 1.0}),
                                            (t, result.theta_l, r"$\theta_l = x_3$", C1), flank_s],
            "angle [rad]", "Fig. 4: x_d = x1d, θ_m, x3d, θ_l (zoom: motor side at the first reversal)", zoom=z,
            zoom_ylim=_range(t, [result.x1d, result.theta_m, flank], z) if z else None)
        fig("fig05_load_speed.png", [(t, _load_speed_reference(result), r"$\dot x_{3d}$", REF), (t, result.omega_l, r"$\omega_l = x_4$", C0)],
            "load speed [rad/s]", "Fig. 5: desired speed ẋ3d and load speed ω_l")
        fig("fig06_sliding.png", sliding, "sliding variable [rad/s]", "Fig. 6: sliding variables s_cm, s_bm", zoom=z)
        fig("fig07_modes.png", modes, "mode", "Fig. 7: BM/CM of the plant and of the controller", step=True, ylim=(-0.15, 1.3))
        fig("fig08_torque.png", torque, "motor torque [N m]", "Fig. 8: control action T_m", zoom=z)
    else:
        fig("fig09_load_angle.png", [(t, result.x3d, r"$x_{3d}$", REF), (t, result.theta_l, r"$\theta_l = x_3$", C0)],
            "load angle [rad]", "Fig. 9: desired position x3d and load position θ_l")
        fig("fig10_positions.png", motor + [(t, result.theta_l, r"$\theta_l = x_3$", C1), flank_s], "angle [rad]",
            "Fig. 10: x_d = x1d, θ_m, θ_l (zoom: motor side at the first reversing step)", zoom=z,
            zoom_ylim=_range(t, [result.theta_m, flank], z) if z else None)
        fig("fig11_motor_angle.png", motor, "motor angle [rad]", "Fig. 11: motor angle θ_m and reference x_d = x1d")
        fig("fig12_sliding.png", sliding, "sliding variable [rad/s]", "Fig. 12: sliding variables s_cm, s_bm", zoom=z)
        fig("fig13_modes.png", modes, "mode", "Fig. 13: BM/CM of the plant and of the controller", step=True, ylim=(-0.15, 1.3))
        fig("fig14_torque.png", torque, "motor torque [N m]", "Fig. 14: control action T_m", zoom=z)
    return out

