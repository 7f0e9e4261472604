"""gearplay.results.plot: figures are valid PNGs, saved atomically, with the right content."""

from __future__ import annotations

import os
import struct

import numpy as np
import pytest

from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig
from gearplay.model.params import paper_table2, paper_table4_bounds
from gearplay.results.plot import overlay_figure, save_figure, summary_figure, timeseries_figure

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def png_size(path):
    """(width, height) from the IHDR chunk; asserts the PNG signature."""
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == PNG_SIGNATURE
    assert head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


@pytest.fixture(scope="module")
def runs():
    from gearplay.sim.run import simulate

    sc = Scenario(
        "t1",
        paper_table2(contact="paper"),
        ControllerConfig(reading="literal", bounds=paper_table4_bounds()),
        simulation=SimulationConfig(duration=15.0),
    )
    r1 = simulate(sc)
    r2 = simulate(sc.replace(controller=ControllerConfig(reading="literal", bounds=paper_table4_bounds(), lambda_cm=10.0, lambda_bm=10.0)))
    return {"lambda 25": r1, "lambda 10": r2}


def test_summary_figure_png(runs, tmp_path):
    r = runs["lambda 25"]
    path = tmp_path / "summary.png"
    fig = summary_figure(r, path=path, title="Test 1")
    assert path.stat().st_size > 1000
    w, h = png_size(path)
    fw, fh = fig.get_size_inches()
    assert (w, h) == (round(fw * 110), round(fh * 110))
    assert os.listdir(tmp_path) == ["summary.png"]  # no temporary left behind
    axes = [a for a in fig.axes if a.get_label() != "<colorbar>"]
    assert len(axes) == 4
    # panel 2: the gap with both flanks and one marker per impact at its flank
    beta = r.scenario.plant.backlash
    ys = sorted({float(line.get_ydata()[0]) for line in axes[1].get_lines() if line.get_linestyle() == "--"})
    assert ys == pytest.approx([-beta, beta])
    n_imp = sum(e["type"] == "impact" for e in r.events)
    marks = [line for line in axes[1].get_lines() if line.get_marker() == "x"]
    assert len(marks) == 1 and len(marks[0].get_xdata()) == n_imp > 0
    assert np.allclose(np.abs(marks[0].get_ydata()), beta)
    # panel 4 is drawn as steps
    assert all(line.get_drawstyle() == "steps-post" for line in axes[3].get_lines())
    # Result.plot goes through the same function
    p2 = tmp_path / "via_result.png"
    r.plot(p2)
    png_size(p2)


def test_summary_figure_without_path_writes_nothing(runs, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    fig = summary_figure(runs["lambda 25"])
    assert len(fig.axes) == 4
    assert os.listdir(tmp_path) == []


def test_overlay_figure(runs, tmp_path):
    path = tmp_path / "overlay.png"
    fig = overlay_figure(runs, path=str(path), title="compare")
    png_size(path)
    assert os.listdir(tmp_path) == ["overlay.png"]
    ax = fig.axes
    labels = [t.get_text() for t in ax[0].get_legend().get_texts()]
    assert labels == list(runs)
    # impact panel: one marker per impact of each run
    n = {k: sum(e["type"] == "impact" for e in r.events) for k, r in runs.items()}
    marks = [line for line in ax[3].get_lines() if line.get_marker() == "o"]
    assert sorted(len(m.get_xdata()) for m in marks) == sorted(v for v in n.values() if v)
    for m in marks:
        assert np.all(np.asarray(m.get_ydata()) > 0)
    with pytest.raises(ValueError):
        overlay_figure({})


def test_timeseries_figure_zoom_step_and_styles(tmp_path):
    t = np.linspace(0.0, 10.0, 2001)
    y = np.sin(t)
    path = tmp_path / "ts.png"
    fig = timeseries_figure(
        [(t, y, "sin", {"color": "C3", "ls": "--"}), (t, np.cos(t), None), (t, 0.5 * y, "half", {"drawstyle": "default"})],
        path,
        xlabel="t [s]",
        ylabel="y",
        title="demo",
        zoom=(2.0, 3.0),
        ylim=(-2.0, 2.0),
        step=True,
        hlines=[(0.5, {"label": "flank"}), -0.5],
    )
    png_size(path)
    ax = fig.axes[0]
    assert ax.get_ylim() == (-2.0, 2.0)
    assert ax.get_xlabel() == "t [s]" and ax.get_ylabel() == "y"
    lines = ax.get_lines()
    assert lines[0].get_drawstyle() == "steps-post" and lines[0].get_linestyle() == "--"
    assert lines[2].get_drawstyle() == "default"  # a series' own style wins
    assert [tx.get_text() for tx in ax.get_legend().get_texts()] == ["sin", "half", "flank"]
    # the zoom inset shows the window and fits its y range to the data there
    assert len(ax.child_axes) == 1
    axin = ax.child_axes[0]
    assert axin.get_xlim() == pytest.approx((2.0, 3.0))
    lo, hi = axin.get_ylim()
    w = (t >= 2.0) & (t <= 3.0)
    dlo = min(y[w].min(), np.cos(t[w]).min(), 0.5 * y[w].min())
    dhi = max(y[w].max(), np.cos(t[w]).max(), 0.5 * y[w].max())
    pad = 0.08 * (dhi - dlo)  # the data of the window plus an 8 % margin
    assert (lo, hi) == pytest.approx((dlo - pad, dhi + pad), rel=1e-12)


def test_timeseries_figure_phase_plot_and_existing_axes(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.subplots()
    th = np.linspace(0, 2 * np.pi, 100)
    out = timeseries_figure([(np.cos(th), np.sin(th), "circle")], tmp_path / "phase.png", xlabel="x", ylabel="y", ax=ax)
    assert out is fig
    png_size(tmp_path / "phase.png")


def test_bad_series_raise_before_writing(tmp_path):
    path = tmp_path / "bad.png"
    with pytest.raises(ValueError):
        timeseries_figure([(np.arange(3.0), np.arange(4.0), "x")], path)
    with pytest.raises(ValueError):
        timeseries_figure([(np.arange(3.0),)], path)
    with pytest.raises(ValueError):
        timeseries_figure([(np.arange(3.0), np.arange(3.0))], path, zoom=(2.0, 1.0))
    assert os.listdir(tmp_path) == []


def test_failed_save_leaves_nothing_behind(tmp_path):
    fig = timeseries_figure([(np.arange(10.0), np.arange(10.0), "x")])
    # the target is a directory: os.replace fails after the temporary was written
    target = tmp_path / "adir"
    target.mkdir()
    with pytest.raises(OSError):
        save_figure(fig, target)
    assert os.listdir(tmp_path) == ["adir"] and os.listdir(target) == []
    # a failing render keeps an existing file untouched and removes the temporary
    good = tmp_path / "keep.png"
    good.write_bytes(b"old")

    def broken_savefig(fh, **kw):
        fh.write(b"partial")
        raise RuntimeError("render failed")

    fig.savefig = broken_savefig
    with pytest.raises(RuntimeError):
        save_figure(fig, good)
    assert good.read_bytes() == b"old"
    assert sorted(os.listdir(tmp_path)) == ["adir", "keep.png"]


# ----------------------------------------------------------------------------
# estimate vs truth
# ----------------------------------------------------------------------------
def _with_sensing(r, *, load_encoder=True, torque=True, mode=True):
    """A synthetic sensed run: delayed quantised encoders, offset estimates, a lagging actual torque."""
    from gearplay.results.result import Result

    t = r.t
    step = 2 * np.pi / 2 ** 12
    s = {
        "theta_m_meas": np.floor(r.theta_m / step) * step,
        "theta_l_meas": np.floor(r.theta_l / step) * step if load_encoder else np.full(t.size, np.nan),
        "theta_m_est": r.theta_m + 2e-3 * np.sin(2 * np.pi * 3 * t),
        "omega_m_est": r.omega_m + 0.01,
        "theta_l_est": r.theta_l + 2e-4 * np.sin(2 * np.pi * 3 * t),
        "omega_l_est": r.omega_l - 0.005,
    }
    if mode:
        s["mode_est"] = np.concatenate([np.zeros(8), r.plant_mode[:-8]])
    if torque:
        s["motor_torque"] = 0.9 * r.torque
    return Result.from_arrays(r.scenario, r.data, r.events_raw, s)


def _line(ax, label):
    found = [ln for ln in ax.get_lines() if ln.get_label() == label]
    assert len(found) == 1, (label, [ln.get_label() for ln in ax.get_lines()])
    return found[0]


def test_estimate_figure_shows_estimates_against_the_truth(runs, tmp_path):
    from gearplay.results.plot import estimate_figure

    r = _with_sensing(runs["lambda 25"])
    path = tmp_path / "est.png"
    fig = estimate_figure(r, path=path)
    png_size(path)
    assert os.listdir(tmp_path) == ["est.png"]
    ax = fig.axes
    assert len(ax) == 5  # load angle errors, gap, omega_m, omega_l, torque
    np.testing.assert_allclose(_line(ax[0], r"estimate $\hat\theta_l - \theta_l$").get_ydata(), r.theta_l_est - r.theta_l)
    np.testing.assert_allclose(_line(ax[0], r"encoder $\theta_{l,meas} - \theta_l$").get_ydata(), r.theta_l_meas - r.theta_l)
    # gap: the true and the estimated gap, motor side, the flanks and the estimator's flank
    N, beta = r.scenario.plant.gear_ratio, r.scenario.plant.backlash
    np.testing.assert_allclose(_line(ax[1], r"true $\theta_m - N\theta_l$").get_ydata(), r.gap)
    np.testing.assert_allclose(_line(ax[1], r"estimated $\hat\theta_m - N\hat\theta_l$").get_ydata(),
                               r.theta_m_est - N * r.theta_l_est)
    ys = sorted({float(ln.get_ydata()[0]) for ln in ax[1].get_lines() if ln.get_linestyle() == "--" and len(ln.get_ydata()) == 2})
    assert ys == pytest.approx([-beta, beta])
    mode = _line(ax[1], r"estimator flank (mode$_{est}\,\beta$)")
    assert mode.get_drawstyle() == "steps-post"
    np.testing.assert_allclose(mode.get_ydata(), r.mode_est * beta)
    np.testing.assert_allclose(_line(ax[2], r"estimated $\hat\omega_m$").get_ydata(), r.omega_m_est)
    np.testing.assert_allclose(_line(ax[3], r"true $\omega_l$").get_ydata(), r.omega_l)
    np.testing.assert_allclose(_line(ax[4], "actual (after the actuator)").get_ydata(), r.motor_torque)
    # Result.plot(estimates=True) is the same figure
    fig2 = r.plot(tmp_path / "via_result.png", estimates=True)
    assert len(fig2.axes) == 5
    png_size(tmp_path / "via_result.png")


def test_estimate_figure_window_and_missing_signals(runs):
    from gearplay.results.plot import estimate_figure

    r = _with_sensing(runs["lambda 25"], load_encoder=False, torque=False, mode=False)
    fig = r.plot(estimates=True, window=(12.3, 13.0))  # the Test 1 reversal at 12.5 s
    ax = fig.axes
    assert len(ax) == 4  # no actual torque recorded: no torque panel
    w = (r.t >= 12.3) & (r.t <= 13.0)
    assert ax[-1].get_xlim() == pytest.approx((12.3, 13.0))
    for a in ax:
        for ln in a.get_lines():
            x = np.asarray(ln.get_xdata(), dtype=float)
            if x.size > 2:  # data lines only hold the window's rows
                np.testing.assert_array_equal(x, r.t[w])
    labels0 = [ln.get_label() for ln in ax[0].get_lines()]
    assert r"encoder $\theta_{l,meas} - \theta_l$" not in labels0  # no load encoder: all NaN, not drawn
    assert not any("estimator flank" in ln.get_label() for ln in ax[1].get_lines())
    # only some estimates: the missing one is marked, the truth still drawn
    from gearplay.results.result import Result

    part = Result.from_arrays(r.scenario, r.data, r.events_raw, {"omega_m_est": r.omega_m_est})
    fig = estimate_figure(part)
    texts = [t.get_text() for t in fig.axes[3].texts]
    assert texts == [r"estimated $\hat\omega_l$: not recorded"]
    assert [t.get_text() for t in fig.axes[0].texts] == ["no load angle estimate or reading"]


def test_estimate_figure_refuses_bad_input_before_writing(runs, tmp_path):
    from gearplay.results.plot import estimate_figure

    plain = runs["lambda 25"]
    path = tmp_path / "e.png"
    with pytest.raises(ValueError, match="no sensing columns"):
        estimate_figure(plain, path=path)
    with pytest.raises(ValueError, match="no sensing columns"):
        plain.plot(path, estimates=True)
    r = _with_sensing(plain)
    with pytest.raises(ValueError, match=r"need t0 < t1"):
        estimate_figure(r, path=path, window=(2.0, 1.0))
    with pytest.raises(ValueError, match=r"holds no sample of the run \[0, 15\] s"):
        estimate_figure(r, path=path, window=(20.0, 21.0))
    with pytest.raises(ValueError, match="window is for estimates=True"):
        r.plot(path, window=(1.0, 2.0))
    assert os.listdir(tmp_path) == []
