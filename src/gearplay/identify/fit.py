"""``identify(log, settings) -> Identification``: the output-error fit of the hybrid model to a log.

Stages (docs/identification.md):

1. model-free analysis and linear initial estimates (:mod:`gearplay.identify.initial`);
2. windows and their initial states from the readings (:mod:`gearplay.identify.predict`); for the
   elastic mesh a 1-D scan of the contact frequency f_n (k = mu_l (2 pi f_n)^2, damping ratio 0.05)
   picks the starting stiffness of least cost;
3. ``scipy.optimize.least_squares`` (trust-region reflective, sparse Jacobian, ``x_scale="jac"``)
   with the residuals scaled by the readings' resolution, then once more with each signal scaled
   by its own residual rms (so that both encoders weigh by how well the model can follow them);
4. identifiability: a parameter whose 95 % interval is wider than +/- :data:`MAX_REL_HALF_WIDTH`
   of its value (or whose information is nil) is reported as not identifiable -- with the reason --
   pinned at the ``--scenario`` value (else its initial estimate) and the rest is fitted again;
5. standard errors, intervals, correlation (:mod:`gearplay.identify.intervals`), NRMSE per signal.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from gearplay.identify.initial import Prepared, gap_grid, linear_estimates, prepare, with_gap
from gearplay.identify.log import DriveLog
from gearplay.identify.params import PARAMS, fitted_keys, plant_from
from gearplay.identify.predict import Predictor, make_windows
from gearplay.identify.problem import Problem
from gearplay.identify.signals import SMOOTH_S, play, smooth
from gearplay.identify.intervals import Uncertainty, uncertainty

__all__ = ["FitSettings", "Identification", "identify", "MAX_REL_HALF_WIDTH"]

#: a 95 % interval wider than +/- this fraction of the estimate: not identifiable
MAX_REL_HALF_WIDTH = 0.5
#: damping ratio of the mesh's starting value
START_ZETA = 0.05
#: a window whose residual rms exceeds this multiple of the median window's at the second pass's optimum is left out
#: (a start inside an engagement the engine cannot reproduce: the run starts at zero mesh deflection)
OUTLIER = 5.0
#: the bootstrap resamples blocks of consecutive windows of about this length [s]
BLOCK_S = 1.0
#: least_squares stops when an iteration lowers the cost by less than this fraction (the windows' initial
#: states still settle a little at every evaluation, so a tighter tolerance only buys tiny improvements)
FTOL = 1e-3


@dataclass(frozen=True)
class FitSettings:
    """How to fit (the ``gearplay identify`` options)."""

    model: str = "elastic"
    friction: bool = True
    fixed: tuple = ()  # ((plant key, value), ...)
    base: object = None  # the --scenario Scenario
    window_s: float = 0.2
    workers: int = 2
    bootstrap: int = 1000
    seed: int = 0
    max_nfev: int = 30
    start: tuple = ()  # ((key, value), ...): starting values instead of the initial estimates (studies, tests)
    scan: bool = True  # scan the mesh's contact frequency for the starting stiffness
    inner: int = 2  # Gauss-Newton steps on the windows' initial states per evaluation


@dataclass
class Identification:
    """What a fit found (see :func:`identify`)."""

    prep: Prepared
    settings: FitSettings
    keys: tuple
    values: dict
    initial: dict
    plant: object
    unc: Optional[Uncertainty]
    not_identifiable: dict  # key -> why
    windows: object
    nrmse: dict
    dropped: list  # the start samples of the windows left out as outliers
    predicted: dict  # full-rate predictions over the windows: t, theta_m, theta_l, gap (NaN outside the windows)
    residual: dict  # theta_m, theta_l residuals [rad] at the predicted samples
    sigma: tuple
    cost: float
    nfev: int
    timing: dict = field(default_factory=dict)


def _template(log: DriveLog, plant, base):
    from gearplay.model.config import ControllerConfig, DisturbanceConfig, Scenario, SimulationConfig

    act = base.actuator if base is not None else None
    return Scenario("replay", plant, ControllerConfig(kind="none", sample_rate=log.rate),
                    disturbance=DisturbanceConfig(kind="none"), simulation=SimulationConfig(output_rate=log.rate),
                    actuator=act)


def _initial_nuisance(prep: Prepared, windows, beta: float, N: float) -> np.ndarray:
    """z_w = (theta_m0, omega_m0, s0, v0) of each window from the smoothed readings (or the play operator)."""
    h = prep.h
    xs = smooth(prep.y_m, h, SMOOTH_S, 0)
    wm = smooth(prep.y_m, h, SMOOTH_S, 1)
    if prep.y_l is not None:
        wl = smooth(prep.y_l, h, SMOOTH_S, 1)
        gap = smooth(prep.y_m - N * prep.y_l, h, 0.002, 0) - prep.delta_offset
    else:
        y = play(xs, beta, xs[0])
        gap = xs - y
        wl = np.gradient(y, h) / N
    k = windows.starts
    s0 = np.clip(gap[k] / beta, -1.0, 1.0)
    v0 = wm[k] - N * wl[k]
    if prep.y_l is None:  # the play operator's load rests on a flank: the pair moves as one there
        v0 = np.where(np.abs(s0) >= 1.0, 0.0, v0)
    return np.column_stack([xs[k], wm[k], s0, v0])


def _start_score(prep: Prepared, beta: float, N: float) -> np.ndarray:
    """Where a window may start: in the gap, the farther from the flanks the better (score |gap| - beta < 0);
    on a flank, where the measured gap changes slowest (an engaged mesh at rest, not an impact)."""
    h = prep.h
    if prep.y_l is not None:
        gap = smooth(prep.y_m - N * prep.y_l, h, 0.002, 0) - prep.delta_offset
    else:
        xs = smooth(prep.y_m, h, SMOOTH_S, 0)
        gap = xs - play(xs, beta, xs[0])
    margin = 2.0 * (prep.q_m + N * prep.q_l) + 1e-3 * beta
    dist = np.abs(gap) - beta
    rate = np.abs(np.gradient(gap, h))
    return np.where(dist < -margin, dist / beta, 1.0 + rate / (1.0 + rate))


def _start_values(prep: Prepared, settings: FitSettings, fixed: dict) -> tuple:
    lin = linear_estimates(prep, settings.friction)
    N = prep.gear_ratio
    v = {"backlash": prep.beta, "gear_ratio": N, "load_offset": -prep.delta_offset / N}
    v.update({k: lin[k] for k in lin if k != "fallback"})
    if not settings.friction:
        v.setdefault("motor_coulomb", 0.0)
        v.setdefault("load_coulomb", 0.0)
    mu_l = v["load_inertia"] * N ** 2 * v["motor_inertia"] / (v["load_inertia"] + N ** 2 * v["motor_inertia"])
    fn = 0.05 * prep.log.rate / (2 * math.pi)
    v["mesh_stiffness"] = mu_l * (2 * math.pi * fn) ** 2
    v["mesh_damping"] = 2 * START_ZETA * math.sqrt(v["mesh_stiffness"] * mu_l)
    v.update(dict(settings.start))
    v.update(fixed)
    return v, lin.get("fallback", [])


def _scales(v: dict, log: DriveLog) -> dict:
    J = v["motor_inertia"] + v["load_inertia"] / v["gear_ratio"] ** 2
    T = float(np.sqrt(np.mean(log.torque ** 2))) or 1.0
    return {"motor_damping": 0.01 * T, "load_damping": 0.01 * T * v["gear_ratio"], "motor_coulomb": 0.01 * T,
            "load_coulomb": 0.01 * T * v["gear_ratio"], "mesh_damping": 1e-3 * math.sqrt(v["mesh_stiffness"] * J),
            "load_offset": 1e-4, "backlash": 1e-4}


def _scan_mesh(problem: Problem, values: dict, prep: Prepared, rate: float) -> dict:
    """The starting stiffness: the contact frequency f_n of least cost on a log grid 3 Hz ... rate / 20
    (damping ratio :data:`START_ZETA`), over the (at most 16) windows with the most engagements, their
    initial states settled by three Gauss-Newton steps per candidate."""
    from gearplay.identify.predict import Windows

    pred = problem.pred
    w = pred.windows
    lab = prep.labels != 0
    changes = np.array([np.count_nonzero(np.diff(lab[k:k + w.length].astype(np.int8))) for k in w.starts])
    pick = np.argsort(-changes, kind="stable")[:16]
    pick = np.sort(pick[changes[pick] > 0]) if np.any(changes[pick] > 0) else np.sort(pick)
    sub = Predictor(pred.template, pred.torque, pred.y_m, pred.y_l,
                    Windows(starts=w.starts[pick], length=w.length, stride=w.stride), pred.sigma, pred.workers)
    N = values["gear_ratio"]
    jm, jl = values["motor_inertia"], values["load_inertia"]
    mu_l = jl * N ** 2 * jm / (jl + N ** 2 * jm)
    best = None
    try:
        for fn in np.geomspace(3.0, max(10.0, rate / 20.0), 12):
            k = mu_l * (2 * math.pi * fn) ** 2
            trial = dict(values, mesh_stiffness=k, mesh_damping=2 * START_ZETA * math.sqrt(k * mu_l))
            sp = Problem(sub, problem.keys, problem.fixed, problem.model, problem.scale, problem.Z[pick])
            r = sp.settle(sp.pack(trial), 3)
            cost = float(r @ r)
            if best is None or cost < best[0]:
                best = (cost, trial)
    finally:
        sub.close()
    return best[1]


def _scan_gap(log: DriveLog, prep: Prepared, settings: FitSettings, fixed: dict, keys: tuple) -> Prepared:
    """Motor encoder only: the gap of :func:`gearplay.identify.initial.gap_grid` whose start values replay the
    windows holding the motor's reversals at least cost (their initial states settled by three Gauss-Newton
    steps; the same windows for every candidate)."""
    from gearplay.identify.predict import Windows

    w = make_windows(log.n, log.rate, settings.window_s)
    has = np.array([np.any((prep.turns >= k) & (prep.turns < k + w.length)) for k in w.starts])
    pick = np.nonzero(has)[0][:16] if has.any() else np.arange(min(16, w.count))
    sub = Windows(starts=w.starts[pick], length=w.length, stride=w.stride)
    best = None
    for beta in gap_grid(prep):
        p = with_gap(prep, beta)
        v0, _ = _start_values(p, settings, fixed)
        pinned = dict({k: v0[k] for k in PARAMS if k not in keys and k in v0}, **fixed)
        pred = Predictor(_template(log, plant_from(v0, settings.model, pinned), settings.base), log.torque, p.y_m,
                         None, sub, (max(p.q_m, 1e-7),) * 2, settings.workers)
        try:
            pr = Problem(pred, keys, pinned, settings.model, _scales(v0, log),
                         _initial_nuisance(p, sub, beta, v0["gear_ratio"]))
            r = pr.settle(pr.pack({k: v0[k] for k in keys}), 3)
        finally:
            pred.close()
        cost = float(r @ r)
        if best is None or cost < best[0]:
            best = (cost, p)
    return best[1]


def _least_squares(problem: Problem, x0, max_nfev: int):
    from scipy.optimize import least_squares

    lo, hi = problem.bounds(x0)
    x0 = np.clip(x0, lo, hi)
    return least_squares(problem.fun, x0, jac=problem.jac, bounds=(lo, hi), method="trf", tr_solver="exact",
                         x_scale="jac", max_nfev=max_nfev, ftol=FTOL, xtol=1e-6, gtol=1e-8)


def _reweight_rows(pred: Predictor, R: np.ndarray) -> tuple:
    """Each signal's residual rms [rad] from the windows' residual rows R (the scales of the next pass)."""
    m = len(pred.rows)
    sig = [pred.sigma[0] * float(np.sqrt(np.mean(R[:, :m] ** 2)))]
    if pred.n_sig == 2:
        sig.append(pred.sigma[1] * float(np.sqrt(np.mean(R[:, m:] ** 2))))
    else:
        sig.append(pred.sigma[1])
    return tuple(max(s, 1e-12) for s in sig)


def _why(key: str, rel: float, unc: Optional[Uncertainty], keys: tuple, prep: Prepared, values: dict) -> str:
    """One sentence: why the log does not fix ``key`` (its interval, what it is confounded with, what is missing)."""
    i = keys.index(key)
    parts = [f"its 95 % interval is +/- {100 * rel:.0f} % of the estimate" if math.isfinite(rel)
             else "the log carries no information on it"]
    if unc is not None and len(keys) > 1:
        c = np.abs(unc.correlation[i]).copy()
        c[i] = 0.0
        j = int(np.argmax(c))
        if c[j] > 0.9:
            parts.append(f"it is confounded with {keys[j]} (correlation {unc.correlation[i, j]:+.2f})")
    lab = prep.labels
    gap_frac = float(np.mean(lab == 0))
    if key in ("motor_inertia", "motor_damping", "motor_coulomb") and gap_frac < 0.02:
        parts.append(f"the motor moves freely in the gap for only {100 * gap_frac:.1f} % of the log")
    if key in ("motor_damping", "load_damping"):
        w = float(np.max(np.abs(smooth(prep.y_m, prep.h, SMOOTH_S, 1))))
        parts.append(f"the motor speed stays below {w:.3g} rad/s, where viscous damping is a small part of the torque")
    if key in ("mesh_stiffness", "mesh_damping"):
        parts.append("the log does not excite the mesh mode enough to tell its stiffness from rigid teeth")
    if key == "load_inertia" and prep.y_l is None:
        parts.append("without a load encoder the load is seen only through the motor")
    return "; ".join(parts)


def _screen(keys, values, unc: Uncertainty) -> dict:
    """{key: relative 95 % half-width} of the keys beyond :data:`MAX_REL_HALF_WIDTH` (offset and gear ratio exempt)."""
    out = {}
    for i, k in enumerate(keys):
        if k == "load_offset":
            continue
        half = 0.5 * (unc.ci[i, 1] - unc.ci[i, 0]) / unc.scale  # the statistical interval: what the log carries
        ref = abs(values[k])
        rel = half / ref if ref > 0 else math.inf
        if not math.isfinite(half) or rel > MAX_REL_HALF_WIDTH:
            out[k] = rel if math.isfinite(rel) else math.inf
    return out


def _nrmse(meas: np.ndarray, pred: np.ndarray) -> Optional[float]:
    ok = np.isfinite(meas) & np.isfinite(pred)
    if np.count_nonzero(ok) < 2:
        return None
    d = meas[ok] - np.mean(meas[ok])
    den = float(np.sqrt(np.sum(d ** 2)))
    return float(np.sqrt(np.sum((meas[ok] - pred[ok]) ** 2)) / den) if den > 0 else None


def _predictions(problem: Problem, g, prep: Prepared) -> tuple:
    """Full-rate predictions over the windows, the residuals and the NRMSE per signal."""
    values = problem.values_of(g)
    plant = problem.plant(values)
    pm, pl = problem.pred.run_all(plant, problem.Z, full=True)
    n = prep.log.n
    th_m = np.full(n, np.nan)
    th_l = np.full(n, np.nan)
    w = problem.pred.windows
    for i, k0 in enumerate(w.starts):
        th_m[k0:k0 + w.length] = pm[i]
        th_l[k0:k0 + w.length] = pl[i] + problem.offset(values)
    N = plant.gear_ratio
    pred = {"t": prep.log.t, "theta_m": th_m, "theta_l": th_l if prep.y_l is not None else None}
    resid = {"theta_m": prep.y_m - th_m, "theta_l": (prep.y_l - th_l) if prep.y_l is not None else None}
    nr = {"theta_m": _nrmse(prep.y_m, th_m)}
    if prep.y_l is not None:
        gap_m = prep.y_m - N * prep.y_l
        gap_p = th_m - N * th_l
        pred["gap"] = gap_p
        resid["gap"] = gap_m - gap_p
        nr["theta_l"] = _nrmse(prep.y_l, th_l)
        nr["gap"] = _nrmse(gap_m, gap_p)
    return pred, resid, nr


def resolution(q: float, y) -> float:
    """sigma_0 of a reading [rad]: the quantisation q / sqrt(12), or the noise seen in the second difference
    (rms(y_(k+1) - 2 y_k + y_(k-1)) / sqrt(6): white noise, the motion itself negligible at the log's rate)."""
    if y is None:
        return 1.0
    d2 = float(np.sqrt(np.mean(np.diff(y, 2) ** 2))) / math.sqrt(6.0)
    return max(q / math.sqrt(12.0), d2, 1e-12)


def lack_of_fit(pred: Predictor, r: np.ndarray, floor: tuple) -> float:
    """S = rms of the residuals in units of the readings' resolution sigma_0 (:func:`resolution`), at least 1."""
    R = r.reshape(pred.windows.count, -1)
    m = len(pred.rows)
    parts = [R[:, :m] * pred.sigma[0] / floor[0]]
    if pred.n_sig == 2:
        parts.append(R[:, m:] * pred.sigma[1] / floor[1])
    z = np.concatenate([p.ravel() for p in parts])
    return max(1.0, float(np.sqrt(np.mean(z ** 2))))


def _fit_pass(problem: Problem, values: dict, settings: FitSettings, timing: dict, label: str, floor: tuple,
              max_nfev=None):
    """least_squares from ``values``; returns (result, its uncertainty)."""
    t0 = time.perf_counter()
    res = _least_squares(problem, problem.pack(values), max_nfev or settings.max_nfev)
    problem.jac(res.x)  # G, L and the initial states at the solution
    r = problem.fun(res.x)
    block = max(1, int(round(BLOCK_S / settings.window_s)))
    unc = uncertainty(res.jac, r, res.x, problem.W, settings.bootstrap, settings.seed,
                      scale=lack_of_fit(problem.pred, r, floor), block=block)
    timing[label] = time.perf_counter() - t0
    return res, unc


def _pinned_value(key, base_plant, current):
    """A parameter the log does not fix is held at the ``--scenario`` value, else where the fit left it."""
    if base_plant is not None and key in base_plant.__dict__:
        return float(base_plant.__dict__[key])
    return float(current[key])


def identify(log: DriveLog, settings: FitSettings = FitSettings()) -> Identification:
    """Fit the hybrid model to ``log`` (module docstring).

    Parameters
    ----------
    log : DriveLog
    settings : FitSettings

    Returns
    -------
    Identification

    Raises
    ------
    LogError
        A log the analysis cannot use (no reversal, no gear ratio ...).
    """
    timing = {}
    t_start = time.perf_counter()
    fixed = dict(settings.fixed)
    base_plant = settings.base.plant if settings.base is not None else None
    prep = prepare(log, fixed, base_plant)
    keys = fitted_keys(settings.model, settings.friction, log.has_load, fixed)
    if prep.y_l is None and "gear_ratio" not in fixed:
        fixed["gear_ratio"] = prep.gear_ratio
    if prep.y_l is None and "backlash" not in fixed:
        prep = _scan_gap(log, prep, settings, fixed, keys)
    v0, fallback = _start_values(prep, settings, fixed)
    initial = dict(v0)
    pinned = dict({k: v0[k] for k in PARAMS if k not in keys and k in v0}, **fixed)
    windows = make_windows(log.n, log.rate, settings.window_s, _start_score(prep, v0["backlash"], v0["gear_ratio"]))
    floor = (resolution(prep.q_m, log.theta_m), resolution(prep.q_l, log.theta_l))
    sigma = (max(floor[0], 1e-7), max(floor[1], 1e-7))
    pred = Predictor(_template(log, plant_from(v0, settings.model, pinned), settings.base), log.torque, prep.y_m,
                     prep.y_l, windows, sigma, settings.workers)
    try:
        Z0 = _initial_nuisance(prep, windows, v0["backlash"], v0["gear_ratio"])
        problem = Problem(pred, keys, pinned, settings.model, _scales(v0, log), Z0, inner=settings.inner)
        values = {k: v0[k] for k in keys}
        timing["analysis"] = time.perf_counter() - t_start
        if settings.model == "elastic" and "mesh_stiffness" in keys and settings.scan:
            values = {k: v for k, v in _scan_mesh(problem, dict(v0, **values), prep, log.rate).items() if k in keys}
            initial.update({k: values[k] for k in ("mesh_stiffness", "mesh_damping") if k in values})
        problem.settle(problem.pack(values), 3)
        res, unc = _fit_pass(problem, values, settings, timing, "fit_1", floor, max(2, settings.max_nfev // 3))
        pred.sigma = _reweight_rows(pred, res.fun.reshape(problem.W, -1))
        problem._cache = {}
        values = problem.values_of(res.x)
        res, unc = _fit_pass(problem, values, settings, timing, "fit_2", floor)
        values = problem.values_of(res.x)
        rms = np.sqrt(np.mean(res.fun.reshape(problem.W, -1) ** 2, axis=1))
        keep = rms <= OUTLIER * np.median(rms)
        dropped = [int(k) for k in pred.windows.starts[~keep]]
        why = {k: _why(k, rel, unc, keys, prep, values) for k, rel in _screen(keys, values, unc).items()}
        for k in fallback:
            if k not in why and k in keys and np.mean(prep.labels == 0) < 0.02:
                why[k] = _why(k, math.inf, None, keys, prep, values)
        if why or dropped:
            for k in why:
                pinned[k] = _pinned_value(k, base_plant, values)
            keys = tuple(k for k in keys if k not in why)
            pred.select(keep)
            problem = Problem(pred, keys, pinned, settings.model, _scales(v0, log), problem.Z[keep], inner=settings.inner)
            values = {k: values[k] for k in keys}
            res, unc = _fit_pass(problem, values, settings, timing, "fit_3", floor, max(2, settings.max_nfev // 2))
            values = problem.values_of(res.x)
        t0 = time.perf_counter()
        predicted, resid, nr = _predictions(problem, res.x, prep)
        timing["predictions"] = time.perf_counter() - t0
        all_values = dict(pinned, **values)
        plant = plant_from({k: v for k, v in all_values.items() if k in PARAMS}, settings.model, dict(settings.fixed))
        nfev = problem.n_eval
    finally:
        pred.close()
    timing["total"] = time.perf_counter() - t_start
    return Identification(prep=prep, settings=settings, keys=keys, values=all_values, initial=initial, plant=plant,
                          unc=unc, not_identifiable=why, windows=pred.windows, nrmse=nr, dropped=dropped, predicted=predicted, residual=resid,
                          sigma=pred.sigma, cost=float(res.cost), nfev=nfev, timing=timing)
