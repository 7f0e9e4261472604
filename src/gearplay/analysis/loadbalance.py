"""Harmonic balance of the pid drive with the load-side describing function (:mod:`gearplay.analysis.loadside`).

Three stages:

1. **Search** on the element without damping and friction, which is rate independent: its
   response to theta_m = A sin(omega t) is N_y(A) A with N_y a function of beta / A only. The first
   harmonic of the motor's equation, divided by A, is::

       Delta(omega, A) = J_m s^2 + B_m s + K_m(s) + (K_y(s) + J' s^2) N_y(A),   s = j omega

   so a cycle is a crossing of the describing function's locus N_y(A) with the curve
   G_ls(omega) = -(J_m s^2 + B_m s + K_m) / (K_y + J' s^2) (the "Nyquist curve" of this
   formulation), refined by Newton on the exact element.
2. **Continuation** in lambda from 0 to 1 of the load's damping and both Coulomb levels (the
   element's B', F' and the motor's F_m times lambda) and of the torque limit (T_lim / lambda); a
   cycle that friction removes loses its solution on the way (reported with the lambda where
   Newton failed). Stability by Loeb's
   criterion (:func:`gearplay.analysis.balance.loeb_stable`) on the full first-harmonic Delta.
3. **More harmonics**: the balance with the odd harmonics 1, 3, ..., 2H - 1 of theta_m solved by
   ``scipy.optimize.least_squares`` from the first-harmonic solution (the amplitude and frequency
   once the filtering hypothesis is dropped); the ratio |M_3| / |M_1| measures how far the
   hypothesis holds.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from gearplay.analysis.balance import Crossing, curve_intersections, loeb_stable, refine
from gearplay.analysis.loadside import LoadSide, residuals, response

#: beta / A of the search grid: from A = 50 beta down to A = beta / 4 (the motor inside the play)
R_GRID = np.r_[np.geomspace(0.02, 0.5, 40), np.linspace(0.52, 4.0, 100)]


def _scale(side, gains, w, A):
    Ky, Km = gains(np.array([w]))
    s = 1j * w
    return abs(side.motor_inertia * s * s) + abs(Km[0]) + abs(Ky[0]) + abs(side.inertia * s * s)


def delta1(side: LoadSide, gains, w: float, A: float) -> complex:
    """The first-harmonic Delta(omega, A) = R_1 / A of the full element (module docstring), [N m/rad]."""
    return complex(residuals(side, gains, [complex(A)], w)[0]) / A


def locus(side: LoadSide, r_grid=R_GRID):
    """N_y(A) = Y_1 / A of the rate-independent element (no damping, no friction) over beta / A = ``r_grid``.

    Returns
    -------
    (A, N_y, periodic) : arrays
        Amplitudes [rad], the describing function (NaN where the walk found no periodic orbit).
    """
    s0 = replace(side, damping=0.0, coulomb=0.0, motor_coulomb=0.0)
    A = side.beta / np.asarray(r_grid, dtype=float)
    ny = np.empty(A.size, dtype=complex)
    ok = np.zeros(A.size, dtype=bool)
    for i, a in enumerate(A):
        r = response(s0, [complex(a)], 1.0, periods=40, shoot=False)
        ok[i] = r.periodic and r.contact
        ny[i] = r.Y[0] / a if ok[i] else np.nan
    return A, ny, ok


def nyquist_curve(side: LoadSide, gains, w):
    """G_ls(omega) = -(J_m s^2 + B_m s + K_m) / (K_y + J' s^2) (module docstring)."""
    w = np.asarray(w, dtype=float)
    s = 1j * w
    Ky, Km = gains(w)
    return -(side.motor_inertia * s * s + side.motor_damping * s + Km) / (Ky + side.inertia * s * s)


def _continue(side_full: LoadSide, gains, w: float, A: float, steps, w_lo: float, w_hi: float):
    """Track a crossing from the undamped, frictionless element to ``side_full`` (lambda in ``steps``)."""
    lim = side_full.torque_limit
    for lam in steps:
        side = replace(side_full, damping=lam * side_full.damping, coulomb=lam * side_full.coulomb,
                       motor_coulomb=lam * side_full.motor_coulomb, torque_limit=None if lim is None else lim / lam)
        r = refine(lambda ww, aa, side=side: delta1(side, gains, ww, aa) / _scale(side, gains, ww, aa), w, A)
        if r is None or r[2] > 1e-6 or not (w_lo <= r[0] <= w_hi) or not response(side, [complex(r[1])], r[0]).contact:
            return None, lam
        w, A = r[0], r[1]
    return (w, A), 1.0


def first_harmonic(sc, loop, w_grid=None) -> dict:
    """Stages 1 and 2: the predicted cycles of the load-side formulation (module docstring).

    Returns
    -------
    dict
        ``crossings``: list of :class:`~gearplay.analysis.balance.Crossing` (input theta_m [rad];
        ``extra``: ``theta_l`` [rad], the load's fundamental amplitude, ``load_phase`` [rad] its
        phase against theta_m's, ``y0``, ``v0``: the load's state at the cycle's phase 0); ``removed``: the crossings friction removes, with their
        ``lambda``; ``locus`` (A, N_y) and ``w_grid`` for the figure.
    """
    side = LoadSide.of_plant(sc.plant, torque_limit=sc.controller.torque_limit)
    gains = loop.gains
    if w_grid is None:
        w_grid = np.logspace(-2, math.log10(0.999 * math.pi / loop.h), 4000)
    A, ny, ok = locus(side)
    g = nyquist_curve(side, gains, w_grid)
    order = np.argsort(A)  # the locus in increasing A
    A, ny = A[order], ny[order]
    s0 = replace(side, damping=0.0, coulomb=0.0, motor_coulomb=0.0, torque_limit=None)
    starts = []
    for fi, fj in curve_intersections(g, ny):
        i, j = int(fi), int(fj)
        w0 = float(w_grid[i] * (w_grid[i + 1] / w_grid[i]) ** (fi - i))
        a0 = float(A[j] + (fj - j) * (A[j + 1] - A[j]))
        r = refine(lambda ww, aa: delta1(s0, gains, ww, aa) / _scale(s0, gains, ww, aa), w0, a0)
        if (r is not None and r[2] < 1e-6 and w_grid[0] <= r[0] <= w_grid[-1]
                and not any(abs(r[0] / w - 1) < 1e-6 for w, _ in starts)
                and response(s0, [complex(r[1])], r[0]).contact):
            starts.append((r[0], r[1]))
    friction = side.coulomb > 0 or side.motor_coulomb > 0 or side.torque_limit is not None
    steps = (0.25, 0.5, 0.75, 1.0) if friction else (1.0,)
    crossings, removed = [], []
    for w0, a0 in starts:
        sol, lam = _continue(side, gains, w0, a0, steps, w_grid[0], w_grid[-1])
        if sol is None:
            removed.append({"frequency_hz": w0 / (2 * math.pi), "amplitude": a0, "lambda": lam})
            continue
        w, a = sol
        stable = loeb_stable(lambda ww, aa: delta1(side, gains, ww, aa), w, a)
        resp = response(side, [complex(a)], w)
        res = abs(delta1(side, gains, w, a)) / _scale(side, gains, w, a)
        extra = {"theta_l": float(abs(resp.Y[0]) / sc.plant.gear_ratio), "theta_m": float(a),
                 "load_phase": float(np.angle(resp.Y[0])), "y0": resp.y0, "v0": resp.v0}
        crossings.append(Crossing(a, w, stable, res, "theta_m [rad]", extra))
    return {"crossings": sorted(crossings, key=lambda c: c.omega), "removed": removed,
            "locus": (A, ny), "w_grid": w_grid, "curve": g}


def _solve_h(side, gains, w0, a0, M0):
    """least_squares on the harmonics' residuals from (w0, M0); (omega, M, cost) or None."""
    from scipy.optimize import least_squares

    H = len(M0)
    scale = _scale(side, gains, w0, a0) * a0

    def unpack(v):
        M = np.zeros(H, dtype=complex)
        M[0] = v[1] * a0
        M[1:] = (v[2::2] + 1j * v[3::2]) * a0
        return math.exp(v[0]) * w0, M

    def fun(v):
        w, M = unpack(v)
        R = residuals(side, gains, M, w) / scale
        return np.r_[R.real, R.imag]

    M0 = np.asarray(M0, dtype=complex) / a0
    v0 = np.r_[0.0, M0[0].real, np.column_stack([M0[1:].real, M0[1:].imag]).ravel()]
    try:
        sol = least_squares(fun, v0, diff_step=1e-5, xtol=1e-12, ftol=1e-12, max_nfev=40 * (2 * H))
    except (ArithmeticError, RuntimeError, ValueError):
        return None
    if sol.cost > 1e-14:
        return None
    w, M = unpack(sol.x)
    return w, M, float(sol.cost)


def multi_harmonic(sc, loop, crossing: Crossing, harmonics: int = 4) -> dict | None:
    """Stage 3: the balance with up to ``harmonics`` odd harmonics of theta_m from a first-harmonic crossing.

    The harmonics are added one at a time (each solve starts from the previous one); the result is
    the last that converged.

    Returns
    -------
    dict or None
        ``frequency_hz``, ``M`` (the motor angle's harmonics [rad]), ``theta_l`` (the load's
        fundamental amplitude [rad]), ``theta_m``, ``harmonic_ratio`` |M_3| / |M_1|, ``y0``, ``v0``,
        ``harmonics`` (how many), ``trend`` (frequency [Hz] and theta_l per number of harmonics);
        None if not even two harmonics converged.
    """
    side = LoadSide.of_plant(sc.plant, torque_limit=sc.controller.torque_limit)
    gains = loop.gains
    w, M = crossing.omega, np.array([complex(crossing.amplitude)])
    trend = [{"harmonics": 1, "frequency_hz": w / (2 * math.pi), "theta_l": crossing.extra.get("theta_l")}]
    best = None
    for H in range(2, int(harmonics) + 1):
        r = _solve_h(side, gains, w, crossing.amplitude, np.r_[M, 0.0])
        if r is None:
            break
        w, M, cost = r
        resp = response(side, M, w)
        best = {"frequency_hz": w / (2 * math.pi), "omega": w, "M": M, "theta_m": float(abs(M[0])),
                "theta_l": float(abs(resp.Y[0]) / sc.plant.gear_ratio), "harmonic_ratio": float(abs(M[1]) / abs(M[0])),
                "load_phase": float(np.angle(resp.Y[0] / M[0])),
                "y0": resp.y0, "v0": resp.v0, "cost": cost, "harmonics": H}
        trend.append({"harmonics": H, "frequency_hz": best["frequency_hz"], "theta_l": best["theta_l"]})
    if best is not None:
        best["trend"] = trend
    return best
