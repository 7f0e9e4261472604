"""Performance metrics of a simulation :class:`~gearplay.results.result.Result`.

:func:`metrics` returns one JSON-serialisable dict (plain ``float``/``int``/
``list``/``dict``/``None``; never NaN or infinity: a value that does not
exist is ``None``). Every key, its unit and its definition are listed in
``docs/metrics.md``; the key names are an interface other tools rely on.

Conventions
-----------
* Sample statistics (RMS, maxima, total variation) are taken over the
  output samples (``simulation.output_rate``), which are uniformly spaced,
  so the sample RMS is the time RMS up to the sampling error.
* "after 5 s" means the samples with ``t >= 5`` s (the start-up transient,
  including the first closing of the gap, is left out).
* Mode intervals and impacts come from the *event list*, whose times are
  exact (located to ~1e-13 s by the engine), not from the sampled modes.
* ``motor_torque.hf_rms`` is the one filtered statistic: the motor torque
  through a zero-phase high-pass (:func:`gearplay.results.highpass.hf_rms`).
"""

from __future__ import annotations

import math

import numpy as np

from gearplay._jit import njit
from gearplay.layout import OUT_CMODE, OUT_S, OUT_T, OUT_THL, OUT_TORQUE, OUT_X3D
from gearplay.results.highpass import hf_rms
from gearplay.textio import finite_or_none

__all__ = ["metrics", "flatten_metrics", "backlash_intervals", "step_metrics", "TRANSIENT", "STEP_KEYS"]

TRANSIENT = 5.0  # [s] start of the "after 5 s" statistics

STEP_KINDS = ("steps", "point-to-point")

#: Per-step fields that :func:`flatten_metrics` keeps, as ``steps.<i>.<field>``.
STEP_KEYS = ("time", "target", "settling_time_2pct", "overshoot_pct", "steady_state_error")


# ----------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------
@njit
def _running_max(m, nan, a):
    """(max(m, a), whether a NaN has been seen): numpy's max propagates NaN, comparisons do not."""
    if a > m:
        return a, nan
    return m, nan or a != a


@njit
def _series_stats(data, t_late):
    """One pass over a Result's (n, 13) array: the sample statistics of :func:`metrics`.

    Returns (sum e^2, max|e|, sum e^2 and max|e| and count for t >= t_late, max|T|,
    sum T^2, sum |dT|, sum s^2 and max|s| for t >= t_late, controller-mode switches),
    e = theta_l - x3d. A NaN anywhere in a series makes its maximum NaN (as numpy's).
    One compiled pass instead of numpy over the strided columns (docs/performance.md, Batches).
    """
    n = data.shape[0]
    se = 0.0
    me = 0.0
    sel = 0.0
    mel = 0.0
    nl = 0
    mT = 0.0
    sT = 0.0
    tv = 0.0
    ssl = 0.0
    msl = 0.0
    sw = 0
    nan_e = False
    nan_el = False
    nan_T = False
    nan_sl = False
    for i in range(n):
        e = data[i, OUT_THL] - data[i, OUT_X3D]
        ae = abs(e)
        T = data[i, OUT_TORQUE]
        aT = abs(T)
        se += e * e
        sT += T * T
        me, nan_e = _running_max(me, nan_e, ae)
        mT, nan_T = _running_max(mT, nan_T, aT)
        if i > 0:
            tv += abs(T - data[i - 1, OUT_TORQUE])
            if data[i, OUT_CMODE] != data[i - 1, OUT_CMODE]:
                sw += 1
        if data[i, OUT_T] >= t_late:
            sl = data[i, OUT_S]
            asl = abs(sl)
            nl += 1
            sel += e * e
            ssl += sl * sl
            mel, nan_el = _running_max(mel, nan_el, ae)
            msl, nan_sl = _running_max(msl, nan_sl, asl)
    nan = math.nan
    return (se, nan if nan_e else me, sel, nan if nan_el else mel, nl, nan if nan_T else mT, sT, tv, ssl,
            nan if nan_sl else msl, sw)


def _rms_of(sum_sq, n, peak=None, values=None):
    """sqrt(sum_sq / n); if the sum of squares overflowed while the series' maximum ``peak`` is finite
    (a diverging run with values beyond ~1e154), the rms of ``values()`` scaled by the peak, which
    cannot overflow (rms <= peak)."""
    if n <= 0:
        return None
    if math.isinf(sum_sq) and peak is not None and math.isfinite(peak) and peak > 0 and values is not None:
        v = np.asarray(values(), dtype=float) / peak
        return finite_or_none(peak * math.sqrt(float(np.mean(v * v))))
    return finite_or_none(math.sqrt(sum_sq / n))


def _actual_torque(result) -> np.ndarray:
    """T_m [N m]: the sensing column ``motor_torque`` (after the actuator) if the result has it, else ``torque``."""
    if result.sensing and "motor_torque" in result.sensing:
        return result.sensing["motor_torque"]
    return result.torque


def _duration(result) -> float:
    t = result.t
    return float(t[-1] - t[0]) if t.size else 0.0


# ----------------------------------------------------------------------------
# backlash intervals and impacts (from the event list)
# ----------------------------------------------------------------------------
def backlash_intervals(result) -> list[dict]:
    """Intervals of the plant's backlash mode (plant_mode == 0) [s].

    Built from the event list: the run starts in backlash iff
    ``plant_mode[0] == 0``; a ``separation`` opens an interval, a
    ``contact`` or ``flank-change`` (contact to contact) closes it, an
    ``impact`` happens in backlash (it opens an interval if the record says
    the plant was in contact, which a consistent run never does) and leaves
    the plant there unless a ``contact`` event follows at the same time (a
    bounce or a plastic impact the teeth do not hold). An interval still
    open at the end closes at the final output time. Zero-length intervals
    (an opening and a closing at the same instant) are dropped.

    Returns a list of ``{"start", "end", "duration"}`` dicts, in time order.
    """
    t = result.t
    if t.size == 0:
        return []
    t_end = float(t[-1])
    in_bl = int(result.plant_mode[0]) == 0
    start = float(t[0]) if in_bl else None
    out = []

    def close(t1):
        if t1 > start:
            out.append({"start": start, "end": t1, "duration": t1 - start})

    for ev in result.events:
        te = min(float(ev["time"]), t_end)
        typ = ev["type"]
        if typ in ("separation", "impact"):
            if not in_bl:
                in_bl, start = True, te
        elif typ in ("contact", "flank-change"):
            if in_bl:
                close(te)
                in_bl, start = False, None
    if in_bl:
        close(t_end)
    return out


def _impacts(result) -> list[dict]:
    return [
        {
            "time": float(e["time"]),
            "relative_velocity": float(e["relative_velocity"]),
            "side": int(e["side"]),
            "energy_lost": float(e["energy_lost"]),
            "bounced": bool(e["bounced"]),
        }
        for e in result.events
        if e["type"] == "impact"
    ]


# ----------------------------------------------------------------------------
# step responses
# ----------------------------------------------------------------------------
def _levels(result):
    """(step time, previous level, target, end of level) for each level change."""
    sc = result.scenario
    ref = sc.reference
    t = result.t
    if ref.kind not in STEP_KINDS or t.size == 0 or not ref.values:
        return []
    times = list(ref.times) if ref.times else [0.0]
    values = list(ref.values)
    t0, t_end = float(t[0]), float(t[-1])
    prev = float(sc.simulation.initial_state[2])
    levels = []
    n = len(values)
    for i in range(n):
        # values[i] holds on (times[i], times[i+1]]; values[0] from the start
        ts = t0 if i == 0 else float(times[i])
        te = float(times[i + 1]) if i + 1 < n and i + 1 < len(times) else t_end
        target = float(values[i])
        if ts >= t_end:
            break
        levels.append((i, ts, prev, target, min(te, t_end)))
        prev = target
    return levels


def _settling(t, e, band, t_step):
    """Time after t_step from which |e| <= band to the end of the window.

    ``t``, ``e`` are the window's samples. The last crossing of the band is
    located by linear interpolation between samples. None if the last sample
    is outside the band.
    """
    out = np.abs(e) > band
    if not out.any():
        return 0.0 if t[0] <= t_step + 1e-12 else float(t[0] - t_step)
    k = int(np.flatnonzero(out)[-1])
    if k == len(t) - 1:
        return None
    # crossing of |e| = band between samples k (outside) and k+1 (inside)
    ea, eb = e[k], e[k + 1]
    lim = band if ea > 0 else -band
    frac = (ea - lim) / (ea - eb) if ea != eb else 1.0
    frac = min(max(frac, 0.0), 1.0)
    return float(t[k] + frac * (t[k + 1] - t[k]) - t_step)


def step_metrics(result, *, settle_band: float = 0.02) -> list[dict]:
    """Step-response figures of a ``steps`` or ``point-to-point`` reference.

    One dict per level change (levels equal to the previous one are not
    steps and are skipped; the first level is a step from the initial load
    angle ``simulation.initial_state[2]``; levels starting at or after the
    end of the run are left out). With ``d = target - previous``:

    * ``settling_time_2pct`` [s]: time after the step from which
      ``|theta_l - target| <= settle_band |d|`` up to the end of the level
      (interpolated between samples); None if not settled by then;
    * ``overshoot_pct`` [%]: ``100 max(sign(d) (theta_l - target)) / |d|``
      over the level, 0 if theta_l never passes the target;
    * ``steady_state_error`` [rad]: ``|theta_l - target|`` at the last
      sample of the level (just before the next step, or the run's end).

    For ``point-to-point`` the step time is the start of the blend.
    Returns [] for other reference kinds.
    """
    t = result.t
    th = result.theta_l
    out = []
    for i, ts, prev, target, te in _levels(result):
        d = target - prev
        if d == 0.0:
            continue
        w = (t >= ts - 1e-12) & (t <= te + 1e-12)
        if not w.any():
            continue
        tw, ew = t[w], th[w] - target
        band = settle_band * abs(d)
        over = float(np.max(np.sign(d) * ew))
        out.append(
            {
                "level": i,
                "time": ts,
                "end": te,
                "initial": prev,
                "target": target,
                "step_size": d,
                "settling_time_2pct": finite_or_none(_settling(tw, ew, band, ts)),
                "overshoot_pct": finite_or_none(max(over, 0.0) * 100.0 / abs(d)),
                "steady_state_error": finite_or_none(abs(ew[-1])),
            }
        )
    return out


# ----------------------------------------------------------------------------
# all metrics
# ----------------------------------------------------------------------------
def metrics(result, *, settle_band: float = 0.02) -> dict:
    """All metrics of one run as a JSON-serialisable dict.

    Parameters
    ----------
    result : Result
        From :func:`gearplay.simulate`.
    settle_band : float, optional
        Settling band of the step metrics, as a fraction of the step size
        (default 0.02: the 2 % band of ``settling_time_2pct``).

    Returns
    -------
    dict
        Plain ``float`` / ``int`` / ``bool`` / ``list`` / ``dict`` / ``None``
        values, never NaN or infinity (a value that does not exist is
        ``None``): ``json.dumps(m, allow_nan=False)`` always works. Every key,
        its unit and its definition: docs/metrics.md (the key names are an
        interface). In short, with the load position error
        e_k = theta_l(t_k) - x3d(t_k) [rad] over the n output samples and the
        n_5 samples with t_k >= 5 s:

        * ``duration`` [s] t_end - t_0, ``n_samples`` n;
        * ``load_tracking``: ``rms`` = sqrt(sum e_k^2 / n), ``max_abs`` =
          max |e_k| [rad], and both over t >= 5 s (``rms_after_5s``,
          ``max_abs_after_5s``; None without such samples);
        * ``motor_torque``: ``peak_abs`` = max |T_m|, ``rms``,
          ``total_variation`` = sum |T_m(k+1) - T_m(k)| [N m] (the
          chattering index), ``total_variation_per_s`` [N m/s] and
          ``hf_rms`` [N m]: the RMS of T_m after a zero-phase 4th-order
          Butterworth high-pass at 100 Hz (:func:`~gearplay.results.highpass.hf_rms`; T_m is the
          actual motor torque ``result.sensing["motor_torque"]`` when the
          result has it, else the ``torque`` column; None at an output
          rate <= 200 Hz or for too short a run);
        * ``backlash_intervals`` (list of ``{start, end, duration}`` [s], see
          :func:`backlash_intervals`), ``time_in_backlash`` [s] (their sum),
          ``backlash_fraction`` = time_in_backlash / duration;
        * ``impacts`` (list of ``{time, relative_velocity, side,
          energy_lost, bounced}``), ``n_impacts``, ``max_impact_velocity`` =
          max |v| [rad/s, motor side, v = omega_m - N omega_l before the
          impact] (0.0 without impacts), ``impact_energy_lost`` = sum of
          1/2 mu (1 - e^2) v^2 [J] (mu the reduced inertia, e the restitution);
        * ``sliding``: ``rms_after_5s``, ``max_abs_after_5s`` of the active
          sliding variable s [rad/s], the result's ``sliding`` column (for
          paper-smc s_cm = de_cm/dt + lambda_cm e_cm, paper eq. 18, in contact
          mode and s_bm = de_bm/dt + lambda_bm e_bm, eq. 30, in backlash mode);
        * ``controller_mode_switches``: sample-to-sample changes of the
          controller mode;
        * ``steps`` (only for a ``steps`` or ``point-to-point`` reference):
          :func:`step_metrics`.

    Notes
    -----
    Sample statistics are over the uniformly spaced output samples
    (``simulation.output_rate``), so the sample RMS is the time RMS up to
    the sampling error; the series statistics are one compiled pass over
    ``result.data``. Backlash intervals and impacts come from the event
    list, whose times are exact (~1e-13 s), not from the sampled modes.
    """
    t = result.t
    n = int(t.size)
    se, me, sel, mel, nl, mT, sT, tv, ssl, msl, switches = _series_stats(result.data, TRANSIENT)
    late = t >= TRANSIENT

    def err():
        return result.theta_l - result.x3d
    dur = _duration(result)
    intervals = backlash_intervals(result)
    impacts = _impacts(result)
    t_bl = float(sum(iv["duration"] for iv in intervals))
    switches = int(switches)

    m = {
        "duration": dur,
        "n_samples": int(t.size),
        "load_tracking": {
            "rms": _rms_of(se, n, me, err),
            "max_abs": finite_or_none(me) if n else None,
            "rms_after_5s": _rms_of(sel, nl, mel, lambda: err()[late]),
            "max_abs_after_5s": finite_or_none(mel) if nl else None,
        },
        "motor_torque": {
            "peak_abs": finite_or_none(mT) if n else None,
            "rms": _rms_of(sT, n, mT, lambda: result.torque),
            "total_variation": finite_or_none(tv),
            "total_variation_per_s": finite_or_none(tv / dur) if dur > 0 else None,
            "hf_rms": hf_rms(_actual_torque(result), result.scenario.simulation.output_rate),
        },
        "backlash_intervals": intervals,
        "time_in_backlash": t_bl,
        "backlash_fraction": finite_or_none(t_bl / dur) if dur > 0 else None,
        "impacts": impacts,
        "n_impacts": len(impacts),
        "max_impact_velocity": max((abs(i["relative_velocity"]) for i in impacts), default=0.0),
        "impact_energy_lost": float(sum(i["energy_lost"] for i in impacts)),
        "sliding": {
            "rms_after_5s": _rms_of(ssl, nl, msl, lambda: result.sliding[late]),
            "max_abs_after_5s": finite_or_none(msl) if nl else None,
        },
        "controller_mode_switches": switches,
    }
    if result.scenario.reference.kind in STEP_KINDS:
        m["steps"] = step_metrics(result, settle_band=settle_band)
    return m


# ----------------------------------------------------------------------------
# flat rows (comparison.csv, draws.csv, study summaries)
# ----------------------------------------------------------------------------
def _scalar(v):
    """A flat-row value: bools as 0/1, ints as they are, floats finite or None; None for anything else."""
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, int):
        return v
    if isinstance(v, float):
        return finite_or_none(v)
    return None


def _leaves(m: dict, prefix: str, out: dict) -> None:
    for k, v in m.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            _leaves(v, key + ".", out)
        elif v is None or isinstance(v, (bool, int, float)):
            out[key] = _scalar(v)


def _worst_step(steps: list, key: str):
    """Largest ``key`` over the steps; an unsettled level makes the worst settling time +inf."""
    vals = [s.get(key) for s in steps]
    if not vals:
        return None
    if any(v is None for v in vals):
        return math.inf if key == "settling_time_2pct" else None
    return max(vals)


def flatten_metrics(m) -> dict:
    """One flat row of a metrics dict: scalar values under dotted names.

    Parameters
    ----------
    m : dict
        From :func:`metrics` (or any dict of numbers, e.g. a study's
        ``metrics_fn``); anything else gives ``{}``.

    Returns
    -------
    dict
        In this order:

        * every scalar leaf (number, bool or None) of ``m``, nested keys
          joined with dots (``load_tracking.rms_after_5s``); bools as 0/1,
          ints as ints, floats finite or None; strings and lists are left
          out;
        * if ``m`` has ``backlash_intervals``: ``n_backlash_intervals`` and
          ``max_backlash_interval_after_first`` [s] (the longest interval
          but the first, which holds the start-up closing of the gap; None
          if there is at most one);
        * if ``m`` has ``steps``: ``steps.max_settling_time_2pct`` [s]
          (+inf if a level did not settle), ``steps.max_overshoot_pct`` [%],
          ``steps.max_steady_state_error`` [rad] (None if a level lacks the
          value), then ``steps.<i>.<field>`` for each step i and each field
          of :data:`STEP_KEYS`.

    Notes
    -----
    The one flattener of gearplay: the columns of ``comparison.csv``
    (:mod:`gearplay.studies.comparison`) and of ``draws.csv`` and the
    statistics of ``summary.json`` (:mod:`gearplay.studies.study`) are these
    keys. The impacts list needs no summary: ``n_impacts`` and
    ``max_impact_velocity`` are leaves already.
    """
    out: dict = {}
    if not isinstance(m, dict):
        return out
    _leaves(m, "", out)
    bl = m.get("backlash_intervals")
    if isinstance(bl, list):
        out["n_backlash_intervals"] = len(bl)
        out["max_backlash_interval_after_first"] = _scalar(max((float(iv["duration"]) for iv in bl[1:]), default=None))
    steps = m.get("steps")
    if isinstance(steps, list):
        for key in ("settling_time_2pct", "overshoot_pct", "steady_state_error"):
            v = _worst_step(steps, key)
            out[f"steps.max_{key}"] = v if v == math.inf else _scalar(v)
        for i, st in enumerate(steps):
            for key in STEP_KEYS:
                out[f"steps.{i}.{key}"] = _scalar(st.get(key))
    return out
