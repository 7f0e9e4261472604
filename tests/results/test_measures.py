"""gearplay.metrics: crafted Results with known answers, and one real run."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, ReferenceConfig, Scenario, SimulationConfig
from gearplay.results.measures import backlash_intervals, metrics, step_metrics
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.layout import EVT_CONTACT, EVT_FLIP, EVT_IMPACT, EVT_SEPARATION, OUT_CMODE, OUT_S, OUT_T, OUT_THL, OUT_TORQUE, OUT_X3D
from gearplay.results.result import COLUMNS, Result

FS = 1000.0  # output rate of the crafted results [Hz]


def _col(name):
    return COLUMNS.index(name)


def crafted(duration=10.0, *, reference=None, initial_state=(0.0, 0.0, 0.0, 0.0), events=(), plant=None, fs=FS,
            sensing=None, **cols):
    """A Result from hand-made arrays at output rate ``fs``: columns (and sensing columns) as functions of t or arrays."""
    sc = Scenario(
        "crafted",
        plant or paper_table2(),
        reference=reference or ReferenceConfig(),
        simulation=SimulationConfig(duration=duration, output_rate=fs, initial_state=initial_state),
    )
    t = np.arange(int(round(duration * fs)) + 1) / fs
    out = np.zeros((t.size, len(COLUMNS)))
    out[:, OUT_T] = t
    for name, v in cols.items():
        out[:, _col(name)] = v(t) if callable(v) else v
    ev = np.array(events, dtype=float).reshape(-1, 6)
    sens = None if sensing is None else {k: (v(t) if callable(v) else np.broadcast_to(v, t.shape)) for k, v in sensing.items()}
    return Result.from_arrays(sc, out, ev, sens)


def _ev(time, typ, side=1, vrel=0.0, eloss=0.0, bounced=False):
    return (time, typ, side, vrel, eloss, 1.0 if bounced else 0.0)


# ----------------------------------------------------------------------------
# time-series statistics
# ----------------------------------------------------------------------------
def test_sine_tracking_error_and_torque_statistics():
    A, P = 0.03, 2.0
    r = crafted(
        20.0,
        x3d=lambda t: 2.0 * np.sin(2 * np.pi * t / 50.0),
        theta_l=lambda t: 2.0 * np.sin(2 * np.pi * t / 50.0) + A * np.sin(2 * np.pi * t / P),
        torque=lambda t: 0.4 * np.sin(2 * np.pi * t),  # 1 Hz, 20 periods
        sliding=lambda t: np.where(t < 5.0, 100.0, 0.5 * np.cos(2 * np.pi * t)),
    )
    m = metrics(r)
    lt = m["load_tracking"]
    assert lt["rms"] == pytest.approx(A / math.sqrt(2), rel=1e-3)
    assert lt["max_abs"] == pytest.approx(A, rel=1e-9)
    assert lt["rms_after_5s"] == pytest.approx(A / math.sqrt(2), rel=1e-3)
    assert lt["max_abs_after_5s"] == pytest.approx(A, rel=1e-9)
    mt = m["motor_torque"]
    assert mt["peak_abs"] == pytest.approx(0.4, rel=1e-12)
    assert mt["rms"] == pytest.approx(0.4 / math.sqrt(2), rel=1e-3)
    # a sine of amplitude a travels 4a per period; the peaks are on the sample grid
    assert mt["total_variation"] == pytest.approx(4 * 0.4 * 20, rel=1e-9)
    assert mt["total_variation_per_s"] == pytest.approx(4 * 0.4, rel=1e-9)
    # the transient before 5 s (s = 100) is left out of the sliding statistics
    assert m["sliding"]["max_abs_after_5s"] == pytest.approx(0.5, rel=1e-9)
    assert m["sliding"]["rms_after_5s"] == pytest.approx(0.5 / math.sqrt(2), rel=1e-3)
    assert "steps" not in m
    assert step_metrics(r) == []
    json.dumps(m, allow_nan=False)


def test_chattering_torque_total_variation():
    # +/-1 alternating every sample: each of the n-1 increments is 2
    r = crafted(1.0, torque=lambda t: np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0))
    m = metrics(r)
    n = r.t.size
    assert m["motor_torque"]["total_variation"] == pytest.approx(2.0 * (n - 1))
    assert m["motor_torque"]["total_variation_per_s"] == pytest.approx(2.0 * (n - 1) / 1.0)
    assert m["motor_torque"]["rms"] == pytest.approx(1.0)


def test_short_run_has_none_not_nan_after_5s():
    r = crafted(2.0, theta_l=lambda t: 0.1 * t)
    m = metrics(r)
    assert m["load_tracking"]["rms_after_5s"] is None
    assert m["load_tracking"]["max_abs_after_5s"] is None
    assert m["sliding"] == {"rms_after_5s": None, "max_abs_after_5s": None}
    assert m["load_tracking"]["max_abs"] == pytest.approx(0.2)
    json.dumps(m, allow_nan=False)


def test_controller_mode_switches():
    r = crafted(1.0, controller_mode=lambda t: ((t > 0.2) & (t < 0.5)) | (t > 0.8))
    assert metrics(r)["controller_mode_switches"] == 3


# ----------------------------------------------------------------------------
# backlash intervals and impacts from the event list
# ----------------------------------------------------------------------------
def test_backlash_intervals_from_events_exact_times():
    # times deliberately off the 1 ms sample grid
    ev = [
        _ev(0.3123456, EVT_IMPACT, 1, 0.48, 0.0008),
        _ev(0.3123456, EVT_CONTACT, 1),
        _ev(2.5004321, EVT_SEPARATION, 1),
        _ev(2.8000007, EVT_IMPACT, -1, -0.9, 0.002, bounced=True),  # bounce: stays in backlash
        _ev(3.1111111, EVT_IMPACT, -1, -0.2, 0.0004),
        _ev(3.1111111, EVT_CONTACT, -1),
        _ev(9.0000005, EVT_SEPARATION, -1),
    ]
    mode = lambda t: np.select([t < 0.3123456, t < 2.5004321, t < 3.1111111, t < 9.0000005], [0, 1, 0, -1], 0)  # noqa: E731
    r = crafted(10.0, events=ev, plant_mode=mode)
    iv = backlash_intervals(r)
    assert [(i["start"], i["end"]) for i in iv] == [(0.0, 0.3123456), (2.5004321, 3.1111111), (9.0000005, 10.0)]
    for i in iv:
        assert i["duration"] == pytest.approx(i["end"] - i["start"], abs=1e-15)
    m = metrics(r)
    assert m["backlash_intervals"] == iv
    assert m["time_in_backlash"] == pytest.approx(0.3123456 + (3.1111111 - 2.5004321) + (10.0 - 9.0000005), abs=1e-12)
    assert m["backlash_fraction"] == pytest.approx(m["time_in_backlash"] / 10.0)
    assert m["n_impacts"] == 3
    assert [(i["time"], i["relative_velocity"]) for i in m["impacts"]] == [(0.3123456, 0.48), (2.8000007, -0.9), (3.1111111, -0.2)]
    assert m["max_impact_velocity"] == pytest.approx(0.9)
    assert m["impact_energy_lost"] == pytest.approx(0.0008 + 0.002 + 0.0004)
    json.dumps(m, allow_nan=False)


def test_backlash_intervals_start_in_contact_and_flank_changes():
    ev = [
        _ev(1.25, EVT_SEPARATION, 1),
        _ev(1.75, EVT_IMPACT, 1, 0.1, 1e-5),
        _ev(1.75, EVT_CONTACT, 1),
        _ev(4.0, EVT_FLIP, -1),  # contact -> contact: no backlash
    ]
    r = crafted(5.0, events=ev, plant_mode=lambda t: np.select([t < 1.25, t < 1.75, t < 4.0], [1, 0, 1], -1))
    assert backlash_intervals(r) == [{"start": 1.25, "end": 1.75, "duration": 0.5}]
    m = metrics(r)
    assert m["time_in_backlash"] == pytest.approx(0.5)
    assert m["n_impacts"] == 1


def test_no_events_whole_run_in_backlash_or_contact():
    r = crafted(3.0)  # plant_mode all 0, no events
    assert backlash_intervals(r) == [{"start": 0.0, "end": 3.0, "duration": 3.0}]
    m = metrics(r)
    assert m["backlash_fraction"] == pytest.approx(1.0)
    assert m["impacts"] == [] and m["n_impacts"] == 0 and m["max_impact_velocity"] == 0.0
    r = crafted(3.0, plant_mode=1.0)
    assert backlash_intervals(r) == []
    assert metrics(r)["time_in_backlash"] == 0.0


# ----------------------------------------------------------------------------
# step responses
# ----------------------------------------------------------------------------
def _step_response(t):
    """Level 0 (0 -> 1 on [0, 10]): 1 - exp(-t/0.5).

    Level 1 (1 -> -1 on (10, 20]): linear to -1.2 by t = 11 (10 % overshoot),
    linear to -0.99 by t = 12, then holds at -0.99 (sse 0.01).
    Level 2 (-1 -> 2 on (20, 25]): never moves (never settles).
    """
    y = np.empty_like(t)
    a = t <= 10.0
    y[a] = 1.0 - np.exp(-t[a] / 0.5)
    y1_end = 1.0 - math.exp(-10.0 / 0.5)
    y[~a] = -0.99
    b = (t > 10.0) & (t <= 11.0)
    y[b] = y1_end + (t[b] - 10.0) * (-1.2 - y1_end)
    c = (t > 11.0) & (t <= 12.0)
    y[c] = -1.2 + (t[c] - 11.0) * 0.21
    y[t > 20.0] = -0.99
    return y


STEP_REF = ReferenceConfig(kind="steps", times=(0.0, 10.0, 20.0), values=(1.0, -1.0, 2.0))


def test_step_metrics_known_answers():
    r = crafted(25.0, reference=STEP_REF, theta_l=_step_response)
    st = metrics(r)["steps"]
    assert [s["time"] for s in st] == [0.0, 10.0, 20.0]
    assert [s["target"] for s in st] == [1.0, -1.0, 2.0]
    assert [s["step_size"] for s in st] == pytest.approx([1.0, -2.0, 3.0])
    s0, s1, s2 = st
    # first order: |e| = exp(-t/tau) <= 0.02 from tau ln 50
    assert s0["settling_time_2pct"] == pytest.approx(0.5 * math.log(50.0), abs=2e-5)
    assert s0["overshoot_pct"] == 0.0
    assert s0["steady_state_error"] == pytest.approx(math.exp(-20.0), rel=1e-6)
    # piecewise linear: e = theta + 1 crosses -0.04 at 11 + 0.16/0.21
    assert s1["settling_time_2pct"] == pytest.approx(1.0 + 0.16 / 0.21, abs=1e-9)
    assert s1["overshoot_pct"] == pytest.approx(10.0, abs=1e-9)
    assert s1["steady_state_error"] == pytest.approx(0.01, abs=1e-12)
    assert s2["settling_time_2pct"] is None
    assert s2["overshoot_pct"] == 0.0
    assert s2["steady_state_error"] == pytest.approx(2.99)
    json.dumps(st, allow_nan=False)


def test_step_band_is_a_parameter():
    r = crafted(25.0, reference=STEP_REF, theta_l=_step_response)
    s0 = step_metrics(r, settle_band=0.05)[0]
    assert s0["settling_time_2pct"] == pytest.approx(0.5 * math.log(20.0), abs=2e-5)


def test_first_level_is_a_step_from_the_initial_load_angle():
    ref = ReferenceConfig(kind="steps", times=(0.0, 2.0), values=(1.0, 1.5))
    # starts at the first target: no level change there; the second level is 0.5
    r = crafted(4.0, reference=ref, initial_state=(4.0, 0.0, 1.0, 0.0), theta_l=lambda t: np.where(t <= 2.0, 1.0, 1.5))
    st = step_metrics(r)
    assert len(st) == 1 and st[0]["level"] == 1 and st[0]["step_size"] == pytest.approx(0.5)
    # an ideal jump between two samples: the band (0.01) is crossed, by linear
    # interpolation of e from -0.5 to 0, at 0.49/0.5 of the first sample interval
    assert st[0]["settling_time_2pct"] == pytest.approx(0.98 / FS, abs=1e-12)
    # from 0.5 the first level is a step of size 0.5
    r = crafted(4.0, reference=ref, initial_state=(2.0, 0.0, 0.5, 0.0), theta_l=lambda t: np.where(t <= 2.0, 1.0, 1.5))
    st = step_metrics(r)
    assert [s["step_size"] for s in st] == pytest.approx([0.5, 0.5])


def test_steps_beyond_the_run_are_left_out():
    r = crafted(15.0, reference=STEP_REF, theta_l=_step_response)
    st = step_metrics(r)
    assert [s["time"] for s in st] == [0.0, 10.0]
    assert st[1]["end"] == 15.0


# ----------------------------------------------------------------------------
# a real simulation
# ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def real():
    from gearplay.sim.run import simulate

    sc = Scenario(
        "t1",
        paper_table2(contact="paper"),
        ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
        simulation=SimulationConfig(duration=20.0),
    )
    return simulate(sc)


def test_real_run_metrics_consistent(real):
    m = metrics(real)
    text = json.dumps(m, allow_nan=False)
    assert json.loads(text) == m
    iv = m["backlash_intervals"]
    assert m["time_in_backlash"] == pytest.approx(sum(i["duration"] for i in iv), abs=1e-12)
    assert m["backlash_fraction"] == pytest.approx(m["time_in_backlash"] / (real.t[-1] - real.t[0]))
    impacts = [e for e in real.events if e["type"] == "impact"]
    assert m["n_impacts"] == len(impacts) == len(m["impacts"]) > 0
    assert m["max_impact_velocity"] == pytest.approx(max(abs(e["relative_velocity"]) for e in impacts))
    assert m["impact_energy_lost"] == pytest.approx(sum(e["energy_lost"] for e in impacts))
    # the event-built intervals agree with the sampled plant mode away from their ends
    t, mode = real.t, real.plant_mode
    inside = np.zeros(t.size, bool)
    near = np.zeros(t.size, bool)
    dt = t[1] - t[0]
    for i in iv:
        assert i["start"] < i["end"]
        inside |= (t > i["start"] + dt) & (t < i["end"] - dt)
        near |= np.abs(t - i["start"]) <= dt
        near |= np.abs(t - i["end"]) <= dt
    assert np.all(mode[inside] == 0)
    assert np.all(mode[~inside & ~near] != 0)
    assert m["controller_mode_switches"] == int(np.count_nonzero(np.diff(real.controller_mode)))
    assert m["motor_torque"]["peak_abs"] == pytest.approx(np.max(np.abs(real.torque)))


def test_real_run_step_metrics(real):
    from gearplay.sim.run import simulate

    sc = real.scenario.replace(
        reference=ReferenceConfig(kind="steps", times=(0, 15, 35, 55, 75), values=(1, -2, 0.5, -1.5, -0.75)),
        simulation=SimulationConfig(duration=20.0),
    )
    r = simulate(sc)
    m = metrics(r)
    json.dumps(m, allow_nan=False)
    st = m["steps"]
    assert [s["time"] for s in st] == [0.0, 15.0]
    k = int(np.flatnonzero(r.t <= 15.0)[-1])
    assert st[0]["steady_state_error"] == pytest.approx(abs(r.theta_l[k] - 1.0), abs=1e-15)
    assert st[1]["steady_state_error"] == pytest.approx(abs(r.theta_l[-1] + 2.0), abs=1e-15)
    for s in st:
        assert s["overshoot_pct"] >= 0.0
        assert s["settling_time_2pct"] is None or 0.0 <= s["settling_time_2pct"] <= s["end"] - s["time"]


@pytest.mark.parametrize("with_nan", [False, True])
def test_series_stats_match_numpy(with_nan):
    """The one-pass compiled statistics equal numpy's over the strided columns (NaN -> None in metrics)."""
    from gearplay.results.measures import _series_stats

    rng = np.random.default_rng(3)
    n = 5003
    data = rng.normal(size=(n, 12))
    data[:, OUT_T] = np.linspace(0.0, 10.0, n)
    data[:, OUT_CMODE] = rng.integers(0, 2, n)
    if with_nan:
        data[4000, OUT_THL] = np.nan  # the load angle late in the run
        data[10, OUT_TORQUE] = np.nan  # the torque early
    late = data[:, OUT_T] >= 5.0
    e = data[:, OUT_THL] - data[:, OUT_X3D]
    T = data[:, OUT_TORQUE]
    s = data[:, OUT_S]
    se, me, sel, mel, nl, mT, sT, tv, ssl, msl, sw = _series_stats(data, 5.0)
    np.testing.assert_allclose([se, sel, sT, ssl], [np.sum(e * e), np.sum(e[late] ** 2), np.sum(T * T), np.sum(s[late] ** 2)],
                               rtol=1e-12)
    assert nl == int(late.sum())
    for got, want in ((me, np.max(np.abs(e))), (mel, np.max(np.abs(e[late]))), (mT, np.max(np.abs(T))),
                      (msl, np.max(np.abs(s[late])))):
        if np.isnan(want):
            assert np.isnan(got)
        else:
            assert got == want
    np.testing.assert_allclose(tv, np.sum(np.abs(np.diff(T))), rtol=1e-12)
    assert sw == int(np.count_nonzero(np.diff(data[:, OUT_CMODE])))


# ----------------------------------------------------------------------------
# flat rows (the one flattener of comparison.csv, draws.csv, summary.json)
# ----------------------------------------------------------------------------
def test_flatten_metrics_keeps_scalar_leaves_of_any_dict():
    from gearplay.results.measures import flatten_metrics

    m = {"a": 1.0, "b": {"c": 2, "d": None, "e": [1, 2], "n": math.nan}, "f": True, "g": [{"x": 1}], "s": "text"}
    assert flatten_metrics(m) == {"a": 1.0, "b.c": 2, "b.d": None, "b.n": None, "f": 1}
    assert flatten_metrics(None) == {} and flatten_metrics([1.0]) == {}


def test_flatten_metrics_summarises_intervals_and_steps():
    from gearplay.results.measures import STEP_KEYS, flatten_metrics

    ref = ReferenceConfig(kind="steps", times=(0.0, 4.0), values=(1.0, 0.5))
    # settles on the first level, never reaches the second
    r = crafted(8.0, reference=ref, theta_l=lambda t: np.where(t < 4.0, 1.0 - np.exp(-5.0 * t), 1.0),
                events=[_ev(0.5, EVT_CONTACT), _ev(1.0, EVT_SEPARATION), _ev(1.25, EVT_CONTACT),
                        _ev(2.0, EVT_SEPARATION), _ev(2.75, EVT_CONTACT)])
    m = metrics(r)
    row = flatten_metrics(m)
    leaves = [k for k in row if not k.startswith(("steps.", "n_backlash", "max_backlash"))]
    assert leaves[:3] == ["duration", "n_samples", "load_tracking.rms"]  # the dict's order
    assert row["load_tracking.rms"] == m["load_tracking"]["rms"] and row["n_impacts"] == m["n_impacts"]
    assert row["n_backlash_intervals"] == len(m["backlash_intervals"]) == 3
    assert row["max_backlash_interval_after_first"] == pytest.approx(0.75)
    st = m["steps"]
    assert st[0]["settling_time_2pct"] is not None and st[1]["settling_time_2pct"] is None
    assert row["steps.max_settling_time_2pct"] == math.inf  # a level did not settle
    assert row["steps.max_overshoot_pct"] == max(s["overshoot_pct"] for s in st)
    assert row["steps.max_steady_state_error"] == pytest.approx(0.5)
    for i in range(2):
        for k in STEP_KEYS:
            assert row[f"steps.{i}.{k}"] == st[i][k]
    assert list(row)[-1] == f"steps.1.{STEP_KEYS[-1]}"
    # one interval or none: no "after the first"
    one = dict(m, backlash_intervals=m["backlash_intervals"][:1])
    del one["steps"]
    f1 = flatten_metrics(one)
    assert f1["n_backlash_intervals"] == 1 and f1["max_backlash_interval_after_first"] is None
    assert not any(k.startswith("steps.") for k in f1)


# ----------------------------------------------------------------------------
# motor_torque.hf_rms: zero-phase 4th-order Butterworth high-pass at 100 Hz
# ----------------------------------------------------------------------------
def _gain(f, fs, fc=100.0):
    """Effective (forward-backward) gain of the high-pass: |H|^2 = 1 / (1 + (tan(pi fc/fs) / tan(pi f/fs))^8)."""
    r = math.tan(math.pi * fc / fs) / math.tan(math.pi * f / fs)
    return 1.0 / (1.0 + r ** 8)


def _rms(x):
    return math.sqrt(float(np.mean(np.square(x))))


@pytest.mark.parametrize("fs", [1000.0, 10000.0])
def test_hf_rms_of_a_300_hz_sine_is_its_rms(fs):
    """In the pass band: hf_rms = G(300 Hz) x RMS of the sine.

    The sine starts and ends on a zero crossing after whole periods, so the odd-extension padding continues it
    exactly and what is left of the filter's start-up is 1e-6 of it: the prediction holds to 1e-6. Against the
    nominal A/sqrt(2) the tolerance is the filter's own deviation from flat, 1 - G(300 Hz) (Butterworth: no
    ripple, G = 0.99985 at 10 kHz, 0.99999 at 1 kHz), plus 1/n for the sample mean of sin^2 over n = fs T + 1
    samples with both ends on a zero.
    """
    A = 0.2
    r = crafted(1.0, fs=fs, torque=lambda t: A * np.sin(2 * np.pi * 300.0 * t))
    got = metrics(r)["motor_torque"]["hf_rms"]
    g = _gain(300.0, fs)
    assert got == pytest.approx(g * _rms(r.torque), rel=1e-6)
    assert abs(got / (A / math.sqrt(2)) - 1.0) <= (1.0 - g) + 1.0 / r.t.size


@pytest.mark.parametrize("fs", [1000.0, 10000.0])
def test_hf_rms_of_a_5_hz_sine_is_nil(fs):
    """In the stop band: G(5 Hz) = 3.0e-11 (1 kHz) / 3.9e-11 (10 kHz) of the RMS in steady state.

    With ends on zero crossings the padding is exact and only the start-up transient, decayed by 1e-6 before the
    first sample, adds to it: bound 1e-9 of the RMS (25 x G; scipy's default 15-sample padding gives 3.5e-4
    at 10 kHz, which this bound rejects). With the ends mid-swing the odd extension flips the curvature there:
    the documented edge bound 6.4e-5 (f / 5 Hz)^2 sqrt(1 s / T) of the RMS, checked here at 1e-4.
    """
    from gearplay.results.highpass import hf_rms

    A = 0.3
    t = np.arange(int(fs) + 1) / fs
    x = A * np.sin(2 * np.pi * 5.0 * t)
    assert _gain(5.0, fs) < 4e-11
    assert hf_rms(x, fs) <= 1e-9 * _rms(x)
    for phase in np.linspace(0.0, np.pi, 9):
        y = A * np.sin(2 * np.pi * 5.0 * t + phase)
        assert hf_rms(y, fs) <= 1e-4 * _rms(y)


def test_hf_rms_of_a_constant_is_zero():
    r = crafted(2.0, torque=0.37)
    assert metrics(r)["motor_torque"]["hf_rms"] == 0.0
    assert metrics(crafted(2.0, fs=10000.0, torque=-0.2))["motor_torque"]["hf_rms"] == 0.0


@pytest.mark.parametrize("fs", [1000.0, 10000.0])
def test_hf_rms_of_a_torque_step(fs):
    """A jump of h in mid-run: hf_rms = h sqrt(S / n), S = sum of the squared zero-phase step response.

    Parseval for the discrete step (|X|^2 = 1 / (4 sin^2(w/2))) through the effective gain G:
    S = (1/pi) int_0^pi G(w)^2 / (4 sin^2(w/2)) dw, G(w) = 1 / (1 + (tan(pi fc/fs) / tan(w/2))^8), exact for
    an infinite record (the step is 1 s from both ends, 240+ time constants). In continuous time
    S -> fs (1/(pi wc)) int_0^inf u^14 / (1 + u^8)^2 du, wc = 2 pi 100 rad/s: within 1 % at 10 kHz.
    """
    from scipy.integrate import quad

    h = 0.25
    r = crafted(2.0, fs=fs, torque=lambda t: np.where(t < 1.0, 0.1, 0.1 + h))
    got = metrics(r)["motor_torque"]["hf_rms"]
    assert got is not None and 0.0 < got < h
    k = math.tan(math.pi * 100.0 / fs)
    S, _ = quad(lambda w: (1.0 / (1.0 + (k / math.tan(w / 2)) ** 8)) ** 2 / (4.0 * math.sin(w / 2) ** 2), 1e-9, math.pi,
                limit=200, points=[2 * math.atan(k)])
    assert got == pytest.approx(h * math.sqrt(S / math.pi / r.t.size), rel=1e-6)
    if fs == 10000.0:
        c, _ = quad(lambda u: u ** 14 / (1.0 + u ** 8) ** 2, 0.0, math.inf)
        analog = h * math.sqrt(fs * c / (math.pi * 2 * math.pi * 100.0) / r.t.size)
        assert got == pytest.approx(analog, rel=1e-2)


def test_hf_rms_does_not_grow_with_the_sample_rate_under_noise():
    """White noise of one standard deviation per sample: total variation per s grows with fs, hf_rms does not.

    E|x_k+1 - x_k| = 2 sigma / sqrt(pi), so total_variation_per_s ~ 1.13 sigma fs; hf_rms^2 = sigma^2 times the
    mean of G^2 over the band, 1 - O(fc / fs): 0.88 sigma at 1 kHz, 0.99 sigma at 10 kHz.
    """
    sigma = 0.01
    rng = np.random.default_rng(12)
    hf, tv = {}, {}
    for fs in (1000.0, 10000.0):
        r = crafted(5.0, fs=fs, torque=lambda t: 0.1 + sigma * rng.standard_normal(t.size))
        mt = metrics(r)["motor_torque"]
        hf[fs], tv[fs] = mt["hf_rms"], mt["total_variation_per_s"]
        assert tv[fs] == pytest.approx(2 * sigma / math.sqrt(math.pi) * fs, rel=0.03)
        k = math.tan(math.pi * 100.0 / fs)
        from scipy.integrate import quad

        band, _ = quad(lambda w: (1.0 / (1.0 + (k / math.tan(w / 2)) ** 8)) ** 2, 1e-9, math.pi, points=[2 * math.atan(k)])
        assert hf[fs] == pytest.approx(sigma * math.sqrt(band / math.pi), rel=0.03)
    assert tv[10000.0] / tv[1000.0] == pytest.approx(10.0, rel=0.05)
    assert hf[10000.0] / hf[1000.0] < 1.5


def test_hf_rms_none_when_it_cannot_be_computed():
    from gearplay.results.highpass import hf_padlen, hf_rms

    chatter = lambda t: np.where(np.arange(t.size) % 2 == 0, 0.1, -0.1)  # noqa: E731
    # cutoff at or above Nyquist: output rate <= 200 Hz
    for fs in (100.0, 200.0):
        m = metrics(crafted(5.0, fs=fs, torque=chatter))
        assert m["motor_torque"]["hf_rms"] is None
        json.dumps(m, allow_nan=False)
    assert hf_padlen(200.0) is None and hf_padlen(1000.0) == 61 and hf_padlen(10000.0) == 575
    # too few samples for the padding: n <= padlen -> None, n = padlen + 1 -> a value
    pad = hf_padlen(1000.0)
    x = np.where(np.arange(pad + 1) % 2 == 0, 0.1, -0.1)
    assert hf_rms(x[:pad], 1000.0) is None
    assert hf_rms(x, 1000.0) > 0.0
    assert metrics(crafted(0.05, torque=chatter))["motor_torque"]["hf_rms"] is None  # 51 samples at 1 kHz
    # a NaN torque: None, not NaN
    r = crafted(1.0, torque=lambda t: np.where(t == 0.5, np.nan, 0.0))
    assert metrics(r)["motor_torque"]["hf_rms"] is None


def test_hf_rms_uses_the_actual_motor_torque_when_the_result_has_it():
    chatter = lambda t: np.where(np.arange(t.size) % 2 == 0, 0.1, -0.1)  # noqa: E731
    smooth = crafted(1.0, torque=chatter, sensing={"motor_torque": 0.05})
    m = metrics(smooth)["motor_torque"]
    assert m["hf_rms"] == 0.0  # the actual torque is constant ...
    assert m["total_variation"] == pytest.approx(0.2 * 1000)  # ... the other statistics stay on the torque column
    assert metrics(crafted(1.0, torque=chatter))["motor_torque"]["hf_rms"] > 0.09
    assert metrics(crafted(1.0, torque=0.05, sensing={"motor_torque": chatter}))["motor_torque"]["hf_rms"] > 0.09
    # other sensing columns do not change it
    r = crafted(1.0, torque=chatter, sensing={"theta_l_est": 0.0})
    assert metrics(r)["motor_torque"]["hf_rms"] == metrics(crafted(1.0, torque=chatter))["motor_torque"]["hf_rms"]


def test_hf_rms_is_a_flat_and_comparison_column():
    from gearplay.results.measures import flatten_metrics
    from gearplay.studies.comparison import CSV_COLUMNS

    r = crafted(1.0, torque=lambda t: 0.1 * np.sin(2 * np.pi * 300.0 * t))
    row = flatten_metrics(metrics(r))
    keys = list(row)
    assert keys.index("motor_torque.hf_rms") == keys.index("motor_torque.total_variation_per_s") + 1
    assert row["motor_torque.hf_rms"] == metrics(r)["motor_torque"]["hf_rms"]
    assert CSV_COLUMNS.index("motor_torque.hf_rms") == CSV_COLUMNS.index("motor_torque.total_variation_per_s") + 1


def test_every_metric_key_is_documented():
    """docs/metrics.md lists every key of metrics() (the keys are an interface), hf_rms included."""
    import os

    doc = open(os.path.join(os.path.dirname(__file__), "..", "..", "docs", "metrics.md")).read()
    ref = ReferenceConfig(kind="steps", times=(0.0, 4.0), values=(1.0, 0.5))
    m = metrics(crafted(8.0, reference=ref, theta_l=lambda t: np.minimum(t, 1.0)))
    keys = [k for k, v in m.items() if not isinstance(v, dict)]
    keys += [f"{k}.{kk}" for k, v in m.items() if isinstance(v, dict) for kk in v]
    missing = [k for k in keys if f"`{k}`" not in doc]
    assert not missing, f"not in docs/metrics.md: {missing}"
    assert "motor_torque.hf_rms" in keys


@pytest.mark.parametrize("scale", [1.0, 1e200])
def test_rms_of_a_huge_but_finite_run_is_a_number(scale):
    """Fuzz campaign, issue 18: a diverging loop left theta_l ~ 1e156 and T_m ~ 1e161 (finite); the sums of
    squares overflowed and the rms came out None, as if the run held NaN or inf. The rms is the peak-scaled
    one then: finite, and the same relative value as at an ordinary scale."""
    A, P = 0.03, 2.0
    r = crafted(
        20.0,
        theta_l=lambda t: scale * A * np.sin(2 * np.pi * t / P),
        torque=lambda t: scale * 0.4 * np.sin(2 * np.pi * t),
        sliding=lambda t: scale * 0.5 * np.cos(2 * np.pi * t),
    )
    m = metrics(r)
    assert m["load_tracking"]["rms"] == pytest.approx(scale * A / math.sqrt(2), rel=1e-3)
    assert m["load_tracking"]["rms_after_5s"] == pytest.approx(scale * A / math.sqrt(2), rel=1e-3)
    assert m["motor_torque"]["rms"] == pytest.approx(scale * 0.4 / math.sqrt(2), rel=1e-3)
    assert m["sliding"]["rms_after_5s"] == pytest.approx(scale * 0.5 / math.sqrt(2), rel=1e-3)
    json.dumps(m, allow_nan=False)
