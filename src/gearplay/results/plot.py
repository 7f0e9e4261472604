"""Figures of simulation results (matplotlib).

All functions build a :class:`matplotlib.figure.Figure` and return it; when
``path`` is given the figure is saved as PNG (``dpi`` 110 by default)
*atomically*: rendered into memory, written to a temporary file next to
``path`` and moved into place with :func:`os.replace`
(:func:`gearplay.textio.atomic_write_bytes`), so a failed or interrupted save
leaves neither a partial file nor the temporary behind.

Headless by construction: the figures are ``matplotlib.figure.Figure``
objects rendered by the Agg canvas, created without pyplot, so no GUI
backend or display is needed, the user's pyplot backend is never switched
and there is no global figure state to close (a saved figure is still
returned for further use). :func:`use_agg` selects Agg for pyplot too, for
callers that want pyplot on a headless machine.

Functions
---------
summary_figure(result)      load tracking, gap with flanks and impacts, torque, modes
estimate_figure(result)     measured and estimated signals of a run with sensors against the true ones
overlay_figure(results)     several controllers on one scenario
timeseries_figure(series)   generic curves with an optional zoom inset
save_figure(fig, path)      the atomic PNG save used by all of them
"""

from __future__ import annotations

import io

import numpy as np

from gearplay.textio import atomic_write_bytes

__all__ = [
    "summary_figure",
    "estimate_figure",
    "overlay_figure",
    "timeseries_figure",
    "save_figure",
    "use_agg",
    "DPI",
]

DPI = 110


# ----------------------------------------------------------------------------
# infrastructure
# ----------------------------------------------------------------------------
def use_agg() -> None:
    """Select the Agg backend for pyplot (call before importing pyplot)."""
    import matplotlib

    matplotlib.use("Agg")


def _figure(nrows: int, height_per_row: float = 2.0, width: float = 9.0, sharex: bool = True, figsize=None):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize or (width, max(3.0, height_per_row * nrows + 0.8)), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, axes


def save_figure(fig, path, dpi: int = DPI) -> None:
    """Save ``fig`` as PNG at ``path`` atomically.

    The PNG is rendered into memory first, then written with
    :func:`gearplay.textio.atomic_write_bytes` (temporary sibling +
    :func:`os.replace`). A failing render writes nothing; a failing write
    removes its temporary; either way an existing file at ``path`` is left
    untouched and the exception is re-raised.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(path, buf.getvalue())


def _finish(fig, path, title, dpi=DPI):
    if title:
        fig.suptitle(title)
    if path is not None:
        save_figure(fig, path, dpi=dpi)
    return fig


def _impact_arrays(result):
    """(time, side, |v_rel|) of the impact events."""
    ev = result.events
    imp = [e for e in ev if e["type"] == "impact"]
    t = np.array([e["time"] for e in imp], dtype=float)
    side = np.array([e["side"] for e in imp], dtype=float)
    v = np.array([abs(e["relative_velocity"]) for e in imp], dtype=float)
    return t, side, v


def _flanks(ax, beta, **kw):
    style = dict(color="0.35", ls="--", lw=0.9)
    style.update(kw)
    ax.axhline(beta, **style)
    style.pop("label", None)
    ax.axhline(-beta, **style)


# ----------------------------------------------------------------------------
# summary of one run
# ----------------------------------------------------------------------------
def summary_figure(result, path=None, title=None, dpi: int = DPI):
    """Four panels sharing t: load tracking, gap, motor torque, modes.

    (1) x3d and theta_l [rad]; (2) gap delta = theta_m - N theta_l [rad]
    with the flanks +/-beta dashed and the impacts marked on their flank;
    (3) motor torque T_m [N m]; (4) plant mode (0 backlash, +/-1 contact on
    the +/-beta flank) and controller mode (1 = backlash-mode law).
    Saved as PNG to ``path`` if given. Returns the Figure.
    """
    t = result.t
    beta = result.scenario.plant.backlash
    fig, ax = _figure(4)

    ax[0].plot(t, result.x3d, color="k", ls="--", lw=1.0, label=r"$x_{3d}$")
    ax[0].plot(t, result.theta_l, color="C0", lw=1.2, label=r"$\theta_l$")
    ax[0].set_ylabel("load angle [rad]")
    ax[0].legend(loc="best", fontsize="small")

    ax[1].plot(t, result.gap, color="C1", lw=1.0, label=r"$\delta = \theta_m - N\theta_l$")
    _flanks(ax[1], beta, label=r"$\pm\beta$")
    ti, side, _ = _impact_arrays(result)
    if ti.size:
        ax[1].plot(ti, side * beta, ls="none", marker="x", color="C3", ms=5, label=f"impacts ({ti.size})")
    ax[1].set_ylabel("gap [rad]")
    ax[1].legend(loc="best", fontsize="small")

    ax[2].plot(t, result.torque, color="C2", lw=0.9)
    ax[2].set_ylabel(r"$T_m$ [N m]")

    ax[3].plot(t, result.plant_mode, color="C0", lw=1.2, drawstyle="steps-post", label="plant mode")
    ax[3].plot(t, result.controller_mode, color="C3", lw=1.0, ls="--", drawstyle="steps-post", label="controller mode")
    ax[3].set_yticks([-1, 0, 1])
    ax[3].set_ylim(-1.3, 1.3)
    ax[3].set_ylabel("mode")
    ax[3].set_xlabel("t [s]")
    ax[3].legend(loc="best", fontsize="small")
    for a in ax:
        a.grid(True, alpha=0.3)
    return _finish(fig, path, title if title is not None else result.scenario.name, dpi)


# ----------------------------------------------------------------------------
# estimate vs truth (runs with sensors)
# ----------------------------------------------------------------------------
def _sensed(result, name, w):
    """The sensing column ``name`` on the window ``w``, or None if the result lacks it or it is all NaN there."""
    v = (result.sensing or {}).get(name)
    if v is None:
        return None
    v = v[w]
    return v if np.isfinite(v).any() else None


def _window(t, window):
    """Boolean mask of the samples in ``window`` = (t0, t1) (all without); ValueError for an empty or reversed one."""
    if window is None:
        return np.ones(t.size, bool)
    t0, t1 = (float(v) for v in window)
    if not t1 > t0:
        raise ValueError(f"estimate_figure: window: need t0 < t1, got {tuple(window)!r}")
    w = (t >= t0) & (t <= t1)
    if not w.any():
        lo, hi = (float(t[0]), float(t[-1])) if t.size else (0.0, 0.0)
        raise ValueError(f"estimate_figure: window ({t0:g}, {t1:g}) s holds no sample of the run [{lo:g}, {hi:g}] s")
    return w


def _pair(ax, t, truth, est, labels, ylabel):
    """Truth (solid) and estimate (dashed) on one axes; 'not recorded' if there is no estimate."""
    ax.plot(t, truth, color="k", lw=1.1, label=labels[0])
    if est is not None:
        ax.plot(t, est, color="C1", lw=1.0, ls="--", label=labels[1])
    else:
        ax.text(0.5, 0.85, f"{labels[1]}: not recorded", transform=ax.transAxes, ha="center", color="0.4")
    ax.set_ylabel(ylabel)
    ax.legend(loc="best", fontsize="small")


def _gap_panel(ax, result, t, w):
    """True and estimated gap (motor side) with the flanks and the estimator's flank."""
    n_ratio = result.scenario.plant.gear_ratio
    beta = result.scenario.plant.backlash
    thm, thl = _sensed(result, "theta_m_est", w), _sensed(result, "theta_l_est", w)
    est = thm - n_ratio * thl if thm is not None and thl is not None else None
    _pair(ax, t, result.gap[w], est, (r"true $\theta_m - N\theta_l$", r"estimated $\hat\theta_m - N\hat\theta_l$"),
          "gap [rad]")
    _flanks(ax, beta, label=r"$\pm\beta$")
    mode = _sensed(result, "mode_est", w)
    if mode is not None:
        ax.plot(t, mode * beta, color="C2", lw=0.9, ls=":", drawstyle="steps-post", label=r"estimator flank (mode$_{est}\,\beta$)")
    ax.legend(loc="best", fontsize="small")


def estimate_figure(result, path=None, window=None, title=None, dpi: int = DPI):
    """What the controller saw against the truth, for a run with sensing columns (:attr:`Result.sensing`).

    Panels sharing t (the rows in ``window`` = (t0, t1) [s] only, e.g. a
    reversal zoom; the whole run without):

    (1) load angle errors [rad]: the estimate's theta_l_est - theta_l and
        the encoder's theta_l_meas - theta_l (quantisation, noise and delay;
        absent without a load encoder);
    (2) gap, motor side [rad]: true delta = theta_m - N theta_l and
        estimated theta_m_est - N theta_l_est, the flanks +/-beta dashed and
        the estimator's flank mode_est x beta (0 = in the gap) as steps;
    (3) motor speed omega_m and omega_m_est [rad/s];
    (4) load speed omega_l and omega_l_est [rad/s];
    (5) only with ``motor_torque``: the torque column (the controller's
        command) and the actual motor torque after the actuator [N m].

    A signal the result does not carry is left out (marked "not recorded").
    Raises ValueError (nothing written) without sensing columns or for a
    window t1 <= t0 or with no sample. Saved as PNG to ``path`` if given.
    Returns the Figure.
    """
    if not result.sensing:
        raise ValueError("estimate_figure: the result has no sensing columns (only a run with sensors records them)")
    t_all = result.t
    w = _window(t_all, window)
    t = t_all[w]
    has_torque = "motor_torque" in result.sensing
    fig, ax = _figure(5 if has_torque else 4)

    thl = result.theta_l[w]
    drawn = False
    for name, label, style in (("theta_l_est", r"estimate $\hat\theta_l - \theta_l$", dict(color="C1", lw=1.0)),
                               ("theta_l_meas", r"encoder $\theta_{l,meas} - \theta_l$", dict(color="C0", lw=0.8, alpha=0.7))):
        v = _sensed(result, name, w)
        if v is not None:
            ax[0].plot(t, v - thl, label=label, **style)
            drawn = True
    ax[0].axhline(0.0, color="0.35", lw=0.7)
    if drawn:
        ax[0].legend(loc="best", fontsize="small")
    else:
        ax[0].text(0.5, 0.5, "no load angle estimate or reading", transform=ax[0].transAxes, ha="center", color="0.4")
    ax[0].set_ylabel("load angle error [rad]")

    _gap_panel(ax[1], result, t, w)
    _pair(ax[2], t, result.omega_m[w], _sensed(result, "omega_m_est", w), (r"true $\omega_m$", r"estimated $\hat\omega_m$"),
          r"$\omega_m$ [rad/s]")
    _pair(ax[3], t, result.omega_l[w], _sensed(result, "omega_l_est", w), (r"true $\omega_l$", r"estimated $\hat\omega_l$"),
          r"$\omega_l$ [rad/s]")
    if has_torque:
        ax[4].plot(t, result.torque[w], color="C3", lw=0.8, label="commanded (torque column)")
        ax[4].plot(t, result.sensing["motor_torque"][w], color="k", lw=1.0, label="actual (after the actuator)")
        ax[4].set_ylabel(r"$T_m$ [N m]")
        ax[4].legend(loc="best", fontsize="small")
    ax[-1].set_xlabel("t [s]")
    if window is not None:
        ax[-1].set_xlim(float(window[0]), float(window[1]))
    for a in ax:
        a.grid(True, alpha=0.3)
    return _finish(fig, path, title if title is not None else f"{result.scenario.name}: estimate vs truth", dpi)


# ----------------------------------------------------------------------------
# several controllers on one scenario
# ----------------------------------------------------------------------------
def overlay_figure(results: dict, path=None, title=None, dpi: int = DPI):
    """Compare runs (e.g. controllers on one scenario); legend by the dict keys.

    Panels sharing t: load position error theta_l - x3d [rad]; motor torque
    [N m]; gap delta with the flanks +/-beta dashed; impact speeds |v_rel|
    [rad/s, motor side] of every impact (stems) vs time.
    """
    if not results:
        raise ValueError("overlay_figure: no results to plot")
    fig, ax = _figure(4)
    betas = set()
    for k, (name, r) in enumerate(results.items()):
        c = f"C{k % 10}"
        t = r.t
        ax[0].plot(t, r.theta_l - r.x3d, color=c, lw=1.0, label=str(name))
        ax[1].plot(t, r.torque, color=c, lw=0.8, alpha=0.85)
        ax[2].plot(t, r.gap, color=c, lw=0.9)
        betas.add(float(r.scenario.plant.backlash))
        ti, _, v = _impact_arrays(r)
        if ti.size:
            ax[3].vlines(ti, 0.0, v, color=c, lw=0.8, alpha=0.7)
            ax[3].plot(ti, v, ls="none", marker="o", ms=3.5, color=c, label=f"{name} ({ti.size})")
    for b in sorted(betas):
        _flanks(ax[2], b)
    ax[0].set_ylabel(r"$\theta_l - x_{3d}$ [rad]")
    ax[0].legend(loc="best", fontsize="small")
    ax[1].set_ylabel(r"$T_m$ [N m]")
    ax[2].set_ylabel("gap [rad]")
    ax[3].set_ylabel(r"impact $|v_{rel}|$ [rad/s]")
    ax[3].set_ylim(bottom=0.0)
    if ax[3].get_legend_handles_labels()[0]:
        ax[3].legend(loc="best", fontsize="small")
    else:
        ax[3].text(0.5, 0.5, "no impacts", transform=ax[3].transAxes, ha="center", va="center", color="0.4")
    ax[3].set_xlabel("t [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    return _finish(fig, path, title, dpi)


# ----------------------------------------------------------------------------
# generic curves
# ----------------------------------------------------------------------------
def _norm_series(series):
    out = []
    for i, s in enumerate(series):
        if not 2 <= len(s) <= 4:
            raise ValueError(f"series[{i}]: expected (t, y[, label[, style]]), got {len(s)} items")
        t = np.asarray(s[0], dtype=float)
        y = np.asarray(s[1], dtype=float)
        if t.shape != y.shape or t.ndim != 1:
            raise ValueError(f"series[{i}]: t and y must be 1-D of equal length, got {t.shape} and {y.shape}")
        label = s[2] if len(s) > 2 else None
        style = dict(s[3]) if len(s) > 3 and s[3] else {}
        out.append((t, y, label, style))
    return out


def _draw(ax, series, step):
    for t, y, label, style in series:
        kw = dict(style)
        if step:
            kw.setdefault("drawstyle", "steps-post")
        ax.plot(t, y, label=label, **kw)


def timeseries_figure(
    series,
    path=None,
    xlabel: str = "t [s]",
    ylabel: str = "",
    title=None,
    zoom=None,
    *,
    ylim=None,
    xlim=None,
    step: bool = False,
    zoom_ylim=None,
    zoom_bounds=(0.55, 0.08, 0.4, 0.4),
    hlines=(),
    legend_loc="best",
    figsize=(8.0, 4.0),
    dpi: int = DPI,
    ax=None,
):
    """One axes of curves, with an optional zoom inset.

    Parameters
    ----------
    series : list of (t, y, label, style_kwargs)
        ``label`` (None: not in the legend) and ``style_kwargs`` (passed to
        ``Axes.plot``) may be omitted. ``t`` may be any abscissa.
    path : str or Path, optional
        PNG written atomically if given.
    zoom : (t0, t1), optional
        Adds an inset (``inset_axes`` + ``indicate_inset_zoom``) showing
        t0 <= t <= t1; its y range fits the data in that window unless
        ``zoom_ylim`` is given. ``zoom_bounds`` = (x0, y0, w, h) of the
        inset in axes coordinates.
    ylim, xlim : (lo, hi), optional
    step : bool
        Draw with ``drawstyle="steps-post"`` (mode plots); a series' own
        style wins.
    hlines : list of (y, style_kwargs) or of y
        Horizontal reference lines (e.g. the flanks +/-beta), drawn in the
        inset too.
    ax : matplotlib Axes, optional
        Draw into an existing axes (then no new figure; the axes' figure is
        returned and saved).

    Returns the Figure.
    """
    ser = _norm_series(series)
    if zoom is not None:
        z0, z1 = (float(v) for v in zoom)
        if not z1 > z0:
            raise ValueError(f"zoom: need t0 < t1, got {zoom!r}")
    if ax is None:
        fig, axs = _figure(1, figsize=figsize, sharex=False)
        ax = axs[0]
    else:
        fig = ax.figure
    lines = []
    for h in hlines:
        y, kw = (h[0], dict(h[1]) if len(h) > 1 else {}) if isinstance(h, (tuple, list)) else (h, {})
        kw.setdefault("color", "0.35")
        kw.setdefault("ls", "--")
        kw.setdefault("lw", 0.9)
        lines.append((float(y), kw))
    _draw(ax, ser, step)
    for y, kw in lines:
        ax.axhline(y, **kw)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if xlim is not None:
        ax.set_xlim(*xlim)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.grid(True, alpha=0.3)
    if any(lbl for _, _, lbl, _ in ser) or any("label" in kw for _, kw in lines):
        ax.legend(loc=legend_loc, fontsize="small")
    if zoom is not None:
        axin = ax.inset_axes(list(zoom_bounds))
        nolabel = [(t, y, None, st) for t, y, _, st in ser]
        _draw(axin, nolabel, step)
        for y, kw in lines:
            axin.axhline(y, **{k: v for k, v in kw.items() if k != "label"})
        axin.set_xlim(z0, z1)
        if zoom_ylim is not None:
            axin.set_ylim(*zoom_ylim)
        else:
            lo, hi = _window_range(ser, z0, z1)
            if lo is not None:
                pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.05
                axin.set_ylim(lo - pad, hi + pad)
        axin.tick_params(labelsize="x-small")
        axin.grid(True, alpha=0.3)
        ax.indicate_inset_zoom(axin, edgecolor="0.3")
    return _finish(fig, path, title, dpi)


def _window_range(series, t0, t1):
    lo, hi = None, None
    for t, y, _, _ in series:
        w = (t >= t0) & (t <= t1) & np.isfinite(y)
        if w.any():
            a, b = float(np.min(y[w])), float(np.max(y[w]))
            lo = a if lo is None else min(lo, a)
            hi = b if hi is None else max(hi, b)
    return lo, hi
