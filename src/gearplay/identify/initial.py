"""Initial estimates that need no user guess: the gear ratio, the gap, contact labels, inertias,
dampings and friction from linear regressions on the log.

Gear ratio (load encoder): first N = median(omega_m / omega_l) over the samples where the load moves
at more than a third of its top speed (then the teeth are in contact nearly all the time), then three
times the least-squares N of theta_m = N theta_l + c_s over the samples firmly on flank s (the gap
within two encoder resolutions of the flank; an offset per flank), the flanks recomputed with it.

Gap from the reversals. With a load encoder the measured gap delta = theta_m - N theta_l rests on
its two flanks most of the time: the most frequent value of each half of its range gives the flanks
delta_-, delta_+, so beta = (delta_+ - delta_-) / 2 and the encoders' relative zero is
(delta_+ + delta_-) / 2. Motor encoder only: the candidates :func:`gap_grid` (up to half the motor's
stroke between reversals), each with the contact labels of the play operator
(:func:`gearplay.identify.signals.play`: the load stays where the motor leaves it) and the regressions
below; the fit (:func:`gearplay.identify.fit.identify`) keeps the candidate whose replay of the windows
around the reversals costs least.

Linear estimates, from Savitzky-Golay speeds omega and accelerations a of the centred readings, the
torque u and the sign s = sgn(omega) filtered alike. With a load encoder, the two bodies' equations
with the gear torque T_g eliminated (J_m a_m = u - B_m omega_m - F_c,m s_m - T_g / N and
J_l a_l = T_g - B_l omega_l - F_c,l s_l) hold at every sample, in contact and in the gap, for any mesh::

    u = J_m a_m + B_m omega_m + F_c,m s_m + (J_l a_l + B_l omega_l + F_c,l s_l) / N

Motor encoder only, by the contact labels (rigid teeth, the excitation below the mesh mode)::

    contact:       u = (J_m + J_l / N^2) a_m + (B_m + B_l / N^2) omega_m + (F_c,m + F_c,l / N) s_m
    gap:           u = J_m a_m + B_m omega_m + F_c,m s_m

Both are linear in (J_m, J_l, B_m, B_l, F_c,m, F_c,l), solved by ``scipy.optimize.lsq_linear`` with
every value >= 0, each group of rows scaled to unit residual (two passes). Rows within a smoothing
window of a label change are left out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from gearplay.identify.log import DriveLog, LogError, quantum_of
from gearplay.identify.signals import (SMOOTH_S, centred, crossing_count, erode, gap_levels, labels_from_gap, play,
                                       smooth, speed_floor, turning_points)

__all__ = ["Prepared", "prepare", "linear_estimates", "gap_grid", "with_gap"]


@dataclass(frozen=True)
class Prepared:
    """A log with what the model-free analysis found in it (see the module docstring).

    Attributes
    ----------
    log : DriveLog
    q_m, q_l : float
        Encoder quanta [rad] (0: continuous readings).
    y_m, y_l : ndarray
        Centred readings [rad] (y_l None without a load encoder).
    gear_ratio : float
    gear_ratio_source : str
        ``"fixed"``, ``"scenario"`` or ``"log"``.
    beta : float
        Initial gap estimate [rad, motor side].
    delta_offset : float
        The measured gap's zero [rad, motor side]: delta_meas = theta_m - N theta_l + delta_offset.
    labels : ndarray of int8
        +1 / -1 in contact on the +beta / -beta flank, 0 in the gap.
    reversals : int
        Motor reversals found.
    crossings : int
        Gap crossings (flank to flank) in the labels.
    turns : ndarray
        The samples of the motor's reversals.
    """

    log: DriveLog
    q_m: float
    q_l: float
    y_m: np.ndarray
    y_l: Optional[np.ndarray]
    gear_ratio: float
    gear_ratio_source: str
    beta: float
    delta_offset: float
    labels: np.ndarray
    reversals: int
    crossings: int
    turns: np.ndarray = None

    @property
    def h(self) -> float:
        return self.log.h


def _noise_floor(q: float, y: np.ndarray) -> float:
    """A position resolution [rad]: the quantum, else the rms of the second difference / sqrt(6)."""
    if q > 0:
        return q
    d2 = np.diff(y, 2)
    return max(float(np.sqrt(np.mean(d2 ** 2)) / math.sqrt(6.0)), 1e-12)


def _gear_ratio(wm, wl, src) -> float:
    top = np.max(np.abs(wl))
    sel = np.abs(wl) > top / 3.0
    if top <= 0 or np.count_nonzero(sel) < 10:
        raise LogError(f"{src}: the load encoder never moves: the gear ratio cannot be estimated "
                       "(pin it with --fix plant.gear_ratio=N)")
    N = float(np.median(wm[sel] / wl[sel]))
    if not N > 0:
        raise LogError(f"{src}: theta_l runs against theta_m (ratio {N:.3g}): flip the sign of the load encoder")
    return N


def _gear_ratio_on_flanks(y_m, y_l, N0, beta, off, res) -> float:
    """N of y_m = N y_l + c_s over the samples firmly on flank s (gap within 2 resolutions of the flank,
    gap computed with N0): least squares with an offset per flank."""
    d = y_m - N0 * y_l - off
    up = d > beta - 2.0 * res
    lo = d < -beta + 2.0 * res
    if np.count_nonzero(up) < 10 or np.count_nonzero(lo) < 10:
        return N0
    sel = up | lo
    A = np.column_stack([y_l[sel], up[sel].astype(float), lo[sel].astype(float)])
    coef, *_ = np.linalg.lstsq(A, y_m[sel], rcond=None)
    return float(coef[0]) if coef[0] > 0 else N0


def prepare(log: DriveLog, fixed: dict, base_plant=None) -> Prepared:
    """The model-free analysis of a log (module docstring).

    Parameters
    ----------
    log : DriveLog
    fixed : dict
        Pinned plant values (``gear_ratio``, ``backlash`` are used here when given).
    base_plant : PlantParams, optional
        The ``--scenario`` plant: its gear ratio when the log has no load encoder and none is pinned.

    Raises
    ------
    LogError
        No reversal (nothing crosses the gap), a load encoder that never moves, or a motor-only log
        without a gear ratio.
    """
    src = log.source or "log"
    h = log.h
    q_m = quantum_of(log.theta_m)
    y_m = centred(log.theta_m, q_m)
    if np.ptp(log.torque) <= 0.0:
        raise LogError(f"{src}: the torque is constant: nothing excites the drive")
    wm = smooth(y_m, h, SMOOTH_S, 1)
    res_m = _noise_floor(q_m, log.theta_m)
    xs = smooth(y_m, h, SMOOTH_S, 0)
    thr = max(20.0 * res_m, 1e-6 * float(np.ptp(y_m)))
    turns = turning_points(xs, thr)
    if len(turns) == 0:
        raise LogError(f"{src}: no reversal: the motor never turns back by more than {thr:.3g} rad, "
                       "so the log cannot excite the gap")
    q_l, y_l = 0.0, None
    if log.has_load:
        q_l = quantum_of(log.theta_l)
        y_l = centred(log.theta_l, q_l)
    if "gear_ratio" in fixed:
        N, nsrc = float(fixed["gear_ratio"]), "fixed"
    elif y_l is not None:
        N, nsrc = _gear_ratio(wm, smooth(y_l, h, SMOOTH_S, 1), src), "log"
    elif base_plant is not None:
        N, nsrc = float(base_plant.gear_ratio), "scenario"
    else:
        raise LogError(f"{src}: plant.gear_ratio: a log without theta_l cannot tell the gear ratio: "
                       "give --fix plant.gear_ratio=N or --scenario BASE")
    if y_l is not None:
        beta, off, lab = _gap_from_load(y_m, y_l, N, q_m, q_l, h, fixed.get("backlash"), src)
        if nsrc == "log":  # refine: theta_m - N theta_l is constant on each flank
            for _ in range(3):
                N = _gear_ratio_on_flanks(y_m, y_l, N, beta, off, q_m + N * q_l + 1e-9 * beta)
                beta, off, lab = _gap_from_load(y_m, y_l, N, q_m, q_l, h, fixed.get("backlash"), src)
    else:
        beta, off, lab = _gap_from_motor(log, y_m, q_m, fixed.get("backlash"), turns, xs)
    return Prepared(log=log, q_m=q_m, q_l=q_l, y_m=y_m, y_l=y_l, gear_ratio=N, gear_ratio_source=nsrc, beta=beta,
                    delta_offset=off, labels=lab, reversals=len(turns), crossings=crossing_count(lab), turns=turns)


def _gap_from_load(y_m, y_l, N, q_m, q_l, h, beta_fixed, src):
    delta = smooth(y_m - N * y_l, h, 0.002, 0)
    res = q_m + N * q_l
    lo, hi = gap_levels(delta, max(res, 1e-6 * float(np.ptp(delta))))
    off = 0.5 * (lo + hi)
    beta = float(beta_fixed) if beta_fixed is not None else 0.5 * (hi - lo)
    if not beta > 2.0 * res:
        raise LogError(f"{src}: no gap crossing: theta_m - N theta_l spans {hi - lo:.3g} rad, within the encoders' "
                       "resolution: the teeth never change flank")
    tol = max(4.0 * res, 0.03 * beta)
    lab = labels_from_gap(delta - off, beta, tol)
    if crossing_count(lab) == 0:
        raise LogError(f"{src}: no gap crossing: theta_m - N theta_l stays on one flank (no reversal of the load)")
    return beta, off, lab


def _play_labels(xs, beta, q_m):
    y = play(xs, beta, xs[0])
    tol = max(2.0 * max(q_m, 1e-9), 0.02 * beta)
    return labels_from_gap(xs - y, beta, tol)


def _gap_from_motor(log, y_m, q_m, beta_fixed, turns, xs):
    """Motor encoder only: the labels of the play operator for beta (pinned, else the middle of
    :func:`gap_grid`: :func:`gearplay.identify.fit.identify` then picks beta by the model's cost)."""
    beta = float(beta_fixed) if beta_fixed is not None else float(np.sqrt(np.prod(_gap_range(xs, turns, q_m))))
    return beta, 0.0, _play_labels(xs, beta, q_m)


def _gap_range(xs, turns, q_m) -> tuple:
    swings = np.abs(np.diff(xs[np.concatenate(([0], turns, [len(xs) - 1]))]))
    top = 0.5 * float(np.max(swings)) if swings.size else 1e-3
    return max(10.0 * max(q_m, 1e-9), top * 1e-2), top


def gap_grid(prep: Prepared, n: int = 14) -> np.ndarray:
    """Candidate gaps [rad] of a motor-only log: log-spaced from ten encoder counts (or 1 % of the top) to half
    the largest stroke between the motor's reversals (a larger gap would never be crossed)."""
    xs = smooth(prep.y_m, prep.h, SMOOTH_S, 0)
    lo, hi = _gap_range(xs, prep.turns, prep.q_m)
    return np.geomspace(lo, hi, n)


def with_gap(prep: Prepared, beta: float) -> Prepared:
    """``prep`` with the gap beta and the play operator's labels for it (motor encoder only)."""
    from dataclasses import replace

    xs = smooth(prep.y_m, prep.h, SMOOTH_S, 0)
    lab = _play_labels(xs, beta, prep.q_m)
    return replace(prep, beta=float(beta), labels=lab, crossings=crossing_count(lab))


def linear_estimates(prep: Prepared, friction: bool = True) -> dict:
    """J_m, J_l, B_m, B_l (and F_c,m, F_c,l) from the regressions of the module docstring.

    Returns
    -------
    dict
        ``{plant key: value}``; a group without rows leaves its parameters at a fallback
        (J_m = J_l / N^2 when there is no free motion: ``"fallback"`` lists those keys).
    """
    from scipy.optimize import lsq_linear

    h, N, log = prep.h, prep.gear_ratio, prep.log
    half = int(round(SMOOTH_S / h / 2)) + 1
    am = smooth(prep.y_m, h, SMOOTH_S, 2)
    wm = smooth(prep.y_m, h, SMOOTH_S, 1)
    uf = smooth(log.torque, h, SMOOTH_S, 0)
    sm = smooth(np.sign(wm), h, SMOOTH_S, 0)
    lab = prep.labels
    contact = erode(lab != 0, half) & (np.abs(wm) > speed_floor(prep.q_m, h))
    gap = erode(lab == 0, half)
    ncol = 6 if friction else 4
    groups = []

    def cols(jm, jl, bm, bl, fm, fl):
        c = [jm, jl, bm, bl] + ([fm, fl] if friction else [])
        return np.column_stack(c)

    if prep.y_l is not None:
        # the torque balance of the two bodies, the mesh torque eliminated: valid in contact and in the gap
        al = smooth(prep.y_l, h, SMOOTH_S, 2)
        wl = smooth(prep.y_l, h, SMOOTH_S, 1)
        sl = smooth(np.sign(wl), h, SMOOTH_S, 0)
        s = (np.abs(wm) > speed_floor(prep.q_m, h)) & (np.abs(wl) > speed_floor(prep.q_l, h))  # both slipping
        s[:half] = False
        s[-half:] = False
        groups.append((cols(am[s], al[s] / N, wm[s], wl[s] / N, sm[s], sl[s] / N), uf[s]))
    elif np.count_nonzero(contact) > 20:
        s = contact
        groups.append((cols(am[s], am[s] / N ** 2, wm[s], wm[s] / N ** 2, sm[s], sm[s] / N), uf[s]))
    if prep.y_l is None and np.count_nonzero(gap) > 20:
        z = np.zeros(np.count_nonzero(gap))
        groups.append((cols(am[gap], z, wm[gap], z, sm[gap], z), uf[gap]))
    if not groups:
        raise LogError(f"{log.source or 'log'}: no usable samples for the initial estimates")
    scales = [max(float(np.sqrt(np.mean(b ** 2))), 1e-12) if np.any(b) else None for _, b in groups]
    x = None
    active = np.ones(ncol, dtype=bool)
    for _ in range(3):
        A = np.vstack([a / (s or 1.0) for (a, _), s in zip(groups, scales)])
        b = np.concatenate([bb / (s or 1.0) for (_, bb), s in zip(groups, scales)])
        lower = np.zeros(ncol)
        lower[:2] = 1e-12
        x = np.zeros(ncol)
        x[active] = lsq_linear(A[:, active], b, bounds=(lower[active], np.full(active.sum(), np.inf))).x
        scales = [max(float(np.sqrt(np.mean((a @ x - bb) ** 2))), 1e-15) for a, bb in groups]
        # a damping the regression cannot tell from friction (relative standard error > 50 %) starts at 0
        cov = np.linalg.pinv(A[:, active].T @ A[:, active]) * float(np.mean((A @ x - b) ** 2))
        se = np.zeros(ncol)
        se[active] = np.sqrt(np.maximum(np.diag(cov), 0.0))
        weak = active & (np.arange(ncol) >= 2) & (np.arange(ncol) < 4) & ~(x > 2.0 * se)
        if not weak.any():
            break
        active &= ~weak
    keys = ["motor_inertia", "load_inertia", "motor_damping", "load_damping"] + (
        ["motor_coulomb", "load_coulomb"] if friction else [])
    out = dict(zip(keys, (float(v) for v in x)))
    fallback = []
    J = out["motor_inertia"] + out["load_inertia"] / N ** 2
    if (prep.y_l is None and np.count_nonzero(gap) <= 20) or out["motor_inertia"] < 0.02 * J:
        out["motor_inertia"] = 0.5 * J
        out["load_inertia"] = 0.5 * J * N ** 2
        fallback += ["motor_inertia", "load_inertia"]
    if out["load_inertia"] < 0.02 * J * N ** 2:
        out["load_inertia"] = 0.5 * J * N ** 2
        fallback.append("load_inertia")
    out["fallback"] = fallback
    return out
