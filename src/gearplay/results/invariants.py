"""Physical invariants of a finished run: what no valid result may show (:func:`violations`).

A run that finishes must not be silent nonsense. :func:`violations` lists, as one line each, the
invariants a :class:`~gearplay.results.result.Result` (and its metrics) breaks:

* **finite**: no NaN or infinity in the time, the state, the applied torque, the plant mode, the
  references, the load torque; in the events; in any numeric leaf of :func:`metrics`, and no core
  metric (tracking rms, torque rms / peak) left ``None`` on a run with samples (``metrics`` maps a
  non-finite figure to ``None``);
* **time**: ``t`` strictly increasing from 0, one row per output sample up to the duration;
* **gap** (rigid teeth, contact ``"rigid"`` / ``"paper"``): |theta_m - N theta_l| <= beta in every
  row, and = beta on the engaged flank in contact rows (``plant_mode`` +/-1); an elastic mesh: the
  engaged flank's deflection is >= 0 in contact rows;
* **rigid contact**: omega_m = N omega_l in contact rows of a rigid-teeth plant;
* **torque limit**: |applied torque| (and the actuator's motor torque) <= ``controller.torque_limit``;
* **passive energy**: with no input at all (controller kind ``"none"``, zero applied torque, no
  load torque) the mechanical energy 1/2 J_m omega_m^2 + 1/2 J_l omega_l^2 (+ 1/2 k d^2 of an
  engaged elastic mesh, d the load-side deflection) never rises above its earlier minimum: damping,
  friction, impacts (e <= 1) and the mesh damping only take energy out.

The tolerances (:data:`GAP_TOL`, :data:`SPEED_TOL`, :data:`ENERGY_TOL`) are relative to the row's
own scale plus an absolute floor, far above the rounding of valid runs (docs/reliability.md) and far
below the defects they catch (a gap of 1.57 rad with beta = 0, a speed mismatch of 0.036 rad/s).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["violations", "is_passive", "mechanical_energy", "GAP_TOL", "SPEED_TOL", "ENERGY_TOL"]

#: gap tolerance [rad, motor side]: (absolute, relative to beta, relative to |theta_m| + N |theta_l|)
GAP_TOL = (1e-9, 1e-6, 1e-11)
#: rigid-contact speed tolerance [rad/s]: (absolute, relative to |omega_m| + N |omega_l|)
SPEED_TOL = (1e-8, 1e-6)
#: passive-energy tolerance: (absolute [J], relative to the largest energy of the run)
ENERGY_TOL = (1e-14, 1e-6)

#: columns that must be finite in every row (the controller's own columns, sliding, x1d,
#: controller_mode, are its business: a kind may leave them NaN)
FINITE_COLUMNS = ("t", "theta_m", "omega_m", "theta_l", "omega_l", "torque", "plant_mode", "x3d", "T_L", "torque_zoh")
#: metrics that are numbers on every run with samples
CORE_METRICS = (("load_tracking", "rms"), ("load_tracking", "max_abs"), ("motor_torque", "rms"),
                ("motor_torque", "peak_abs"))


def _first(mask) -> int:
    return int(np.argmax(mask))


def _finite_checks(result) -> list[str]:
    from gearplay.results.result import COLUMNS

    out = []
    data = result.data
    for name in FINITE_COLUMNS:
        col = data[:, COLUMNS.index(name)]
        bad = ~np.isfinite(col)
        if bad.any():
            k = _first(bad)
            out.append(f"finite: {name} is {col[k]} at row {k} (t = {result.t[k]:.9g} s)")
    ev = result.events_raw
    if ev.size and not np.all(np.isfinite(ev)):
        out.append(f"finite: {int((~np.isfinite(ev)).any(axis=1).sum())} event row(s) hold NaN or inf")
    return out


def _time_checks(result) -> list[str]:
    t = result.t
    sim = result.scenario.simulation
    n_expected = int(np.floor(sim.duration * sim.output_rate + 1e-9)) + 1
    out = []
    if t.size != n_expected:
        out.append(f"time: {t.size} rows, expected {n_expected} (duration x output_rate + 1)")
    if t.size and t[0] != 0.0:
        out.append(f"time: first row at t = {t[0]!r}, not 0")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        out.append(f"time: not strictly increasing at row {_first(np.diff(t) <= 0) + 1}")
    return out


def _gap_checks(result) -> list[str]:
    p = result.scenario.plant
    N, beta = p.gear_ratio, p.backlash
    thm, wm, thl, wl = result.theta_m, result.omega_m, result.theta_l, result.omega_l
    gap = thm - N * thl
    mode = result.plant_mode
    scale = np.abs(thm) + N * np.abs(thl)
    tol = GAP_TOL[0] + GAP_TOL[1] * beta + GAP_TOL[2] * scale
    contact = mode != 0
    out = []
    if p.contact == "elastic":  # a compliant mesh deflects beyond beta; engaged means a deflection >= 0
        bad = contact & (mode * gap < beta - tol)
        if bad.any():
            k = _first(bad)
            out.append(f"gap: contact row {k} (t = {result.t[k]:.9g} s, flank {mode[k]:+.0f}) has gap {gap[k]:.9g} "
                       f"inside the play beta = {beta:.9g}")
        return out
    bad = np.abs(gap) > beta + tol
    if bad.any():
        k = _first(bad)
        out.append(f"gap: |theta_m - N theta_l| = {abs(gap[k]):.9g} beyond beta = {beta:.9g} at row {k} "
                   f"(t = {result.t[k]:.9g} s)")
    bad = contact & (np.abs(mode * gap - beta) > tol)
    if bad.any():
        k = _first(bad)
        out.append(f"gap: contact row {k} (t = {result.t[k]:.9g} s, flank {mode[k]:+.0f}) has gap {gap[k]:.9g}, "
                   f"not on the flank +/-{beta:.9g}")
    v = wm - N * wl
    vtol = SPEED_TOL[0] + SPEED_TOL[1] * (np.abs(wm) + N * np.abs(wl))
    bad = contact & (np.abs(v) > vtol)
    if bad.any():
        k = _first(bad)
        out.append(f"rigid contact: omega_m - N omega_l = {v[k]:.6g} rad/s in contact row {k} "
                   f"(t = {result.t[k]:.9g} s; {int(bad.sum())} such rows)")
    return out


def _torque_checks(result) -> list[str]:
    limit = result.scenario.controller.torque_limit
    if limit is None:
        return []
    out = []
    cols = {"torque": result.torque}
    if result.sensing and "motor_torque" in result.sensing:
        cols["motor_torque"] = result.sensing["motor_torque"]
    for name, u in cols.items():
        bad = np.abs(u) > limit * (1 + 1e-12) + 1e-300
        if bad.any():
            k = _first(bad)
            out.append(f"torque limit: |{name}| = {abs(u[k]):.9g} N m beyond controller.torque_limit = {limit:.9g} "
                       f"at row {k} (t = {result.t[k]:.9g} s)")
    return out


def is_passive(result) -> bool:
    """True if the run had no input: controller kind ``"none"``, zero applied torque, no load torque."""
    sc = result.scenario
    return (sc.controller.kind == "none" and not np.any(result.torque) and not np.any(result.T_L)
            and not np.any(result.torque_zoh))


def mechanical_energy(result) -> np.ndarray:
    """1/2 J_m omega_m^2 + 1/2 J_l omega_l^2 (+ 1/2 k d^2 of an engaged elastic mesh) [J] per row."""
    p = result.scenario.plant
    e = 0.5 * p.motor_inertia * result.omega_m ** 2 + 0.5 * p.load_inertia * result.omega_l ** 2
    if p.contact == "elastic":
        d = np.maximum(np.abs(result.gap) - p.backlash, 0.0) / p.gear_ratio  # load side
        e = e + 0.5 * p.mesh_stiffness * d ** 2
    return e


def _energy_checks(result) -> list[str]:
    if result.t.size < 2 or not is_passive(result):
        return []
    e = mechanical_energy(result)
    if not np.all(np.isfinite(e)):
        return []  # reported by the finite checks
    low = np.minimum.accumulate(e)
    rise = e - low
    tol = ENERGY_TOL[0] + ENERGY_TOL[1] * float(np.max(e))
    if np.max(rise) > tol:
        k = _first(rise > tol)
        return [f"energy: rose by {rise[k]:.6g} J (to {e[k]:.9g} J) by row {k} (t = {result.t[k]:.9g} s) "
                f"with no input"]
    return []


def _metric_checks(m: dict) -> list[str]:
    out = []

    def walk(v, where):
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, f"{where}.{k}" if where else str(k))
        elif isinstance(v, (list, tuple)):
            for i, x in enumerate(v):
                walk(x, f"{where}[{i}]")
        elif isinstance(v, float) and not math.isfinite(v):
            out.append(f"metrics: {where} = {v}")

    walk(m, "")
    if m.get("n_samples", 0):
        for sec, key in CORE_METRICS:
            if (m.get(sec) or {}).get(key) is None:
                out.append(f"metrics: {sec}.{key} is None on a run with {m['n_samples']} samples (non-finite)")
    return out


def violations(result, metrics: dict | None = None) -> list[str]:
    """The invariants ``result`` (and its ``metrics``, if given) breaks, one line each; [] if none.

    Parameters
    ----------
    result : Result
        A finished run.
    metrics : dict, optional
        :func:`gearplay.metrics` of it, checked for non-finite leaves and missing core figures.

    Returns
    -------
    list of str
        ``"<invariant>: what and where"`` per broken invariant (the first offending row).
    """
    out = _finite_checks(result) + _time_checks(result)
    if not out:  # the physics checks need a finite state
        out += _gap_checks(result) + _torque_checks(result) + _energy_checks(result)
    if metrics is not None:
        out += _metric_checks(metrics)
    return out
