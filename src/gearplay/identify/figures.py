"""The figures of an identification: measured against predicted, a gap crossing, residuals, estimates.

Every figure is a PNG written with matplotlib's Agg backend; predictions are the windows' replays
(gaps between windows left blank), measurements the centred readings.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fit_figure", "zoom_figure", "residual_figure", "estimates_figure", "crossing_time"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def fit_figure(ident, path) -> None:
    """The whole log: motor angle, load angle and gap theta_m - N theta_l, measured and predicted, and the torque."""
    plt = _plt()
    prep, pr = ident.prep, ident.predicted
    t = prep.log.t
    N = ident.plant.gear_ratio
    has_l = prep.y_l is not None
    n = 4 if has_l else 2
    fig, ax = plt.subplots(n, 1, figsize=(11, 2.3 * n), sharex=True)
    ax[0].plot(t, prep.y_m, color="0.6", lw=1.2, label="measured")
    ax[0].plot(t, pr["theta_m"], color="C0", lw=0.8, label="predicted")
    ax[0].set_ylabel("theta_m [rad]")
    ax[0].legend(loc="upper right", fontsize=8)
    i = 1
    if has_l:
        ax[1].plot(t, prep.y_l, color="0.6", lw=1.2)
        ax[1].plot(t, pr["theta_l"], color="C1", lw=0.8)
        ax[1].set_ylabel("theta_l [rad]")
        ax[2].plot(t, prep.y_m - N * prep.y_l, color="0.6", lw=1.2)
        ax[2].plot(t, pr["gap"], color="C2", lw=0.8)
        b = ident.plant.backlash
        for s in (-1, 1):
            ax[2].axhline(s * b + prep.delta_offset, color="k", lw=0.5, ls=":")
        ax[2].set_ylabel("theta_m - N theta_l [rad]")
        i = 3
    ax[i].plot(t, prep.log.torque, color="C3", lw=0.5)
    ax[i].set_ylabel("torque [N m]")
    ax[i].set_xlabel("t [s]")
    fig.suptitle(f"measured and predicted ({ident.windows.count} windows of "
                 f"{ident.windows.length / prep.log.rate:.3g} s)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def crossing_time(ident) -> tuple:
    """(start, end) [s] of a gap crossing (the teeth leave one flank and reach the other) inside the fitted
    windows -- the middle one of those found -- or a stretch in the log's middle."""
    prep = ident.prep
    lab = prep.labels.astype(np.int8)
    t = prep.log.t
    ok = np.isfinite(ident.predicted["theta_m"])
    nz = np.nonzero(lab)[0]
    found = []
    for a, b in zip(nz[:-1], nz[1:]):
        if lab[a] != lab[b] and b > a + 1 and ok[a:b + 1].mean() > 0.5:
            found.append((float(t[a]), float(t[b])))
    if not found:
        m = float(t[prep.log.n // 2])
        return m - 0.3, m + 0.3
    return found[len(found) // 2]


def zoom_figure(ident, path, half_width: float = 0.15) -> None:
    """A gap crossing and ``half_width`` [s] either side: the gap (or the motor angle without a load encoder)
    and the motor speed."""
    plt = _plt()
    from gearplay.identify.signals import smooth

    prep, pr = ident.prep, ident.predicted
    t = prep.log.t
    a, b = crossing_time(ident)
    sel = (t >= a - half_width) & (t <= b + half_width)
    N = ident.plant.gear_ratio
    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    if prep.y_l is not None:
        ax[0].plot(t[sel], (prep.y_m - N * prep.y_l)[sel], color="0.6", lw=1.5, label="measured")
        ax[0].plot(t[sel], pr["gap"][sel], color="C2", lw=1.0, label="predicted")
        ax[0].set_ylabel("theta_m - N theta_l [rad]")
    else:
        ax[0].plot(t[sel], prep.y_m[sel], color="0.6", lw=1.5, label="measured")
        ax[0].plot(t[sel], pr["theta_m"][sel], color="C0", lw=1.0, label="predicted")
        ax[0].set_ylabel("theta_m [rad]")
    ax[0].legend(fontsize=8)
    h = prep.h
    ax[1].plot(t[sel], smooth(prep.y_m, h, 0.002, 1)[sel], color="0.6", lw=1.2, label="measured (2 ms Savitzky-Golay)")
    ax[1].plot(t[sel], np.gradient(pr["theta_m"], h)[sel], color="C0", lw=1.0, label="predicted")
    ax[1].set_ylabel("omega_m [rad/s]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend(fontsize=8)
    fig.suptitle(f"a gap crossing, t = {a:.3f} ... {b:.3f} s", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def residual_figure(ident, path) -> None:
    """Residuals (measured - predicted) against time and their amplitude spectral density (Welch)."""
    from scipy.signal import welch

    plt = _plt()
    prep, res = ident.prep, ident.residual
    t = prep.log.t
    names = [k for k in ("theta_m", "theta_l") if res.get(k) is not None]
    fig, ax = plt.subplots(len(names), 2, figsize=(11, 2.6 * len(names)), squeeze=False)
    q = {"theta_m": prep.q_m, "theta_l": prep.q_l}
    for i, k in enumerate(names):
        r = res[k]
        ok = np.isfinite(r)
        ax[i, 0].plot(t, r, lw=0.4, color=f"C{i}")  # NaN between windows: gaps
        if q[k] > 0:
            for s in (-0.5, 0.5):
                ax[i, 0].axhline(s * q[k], color="k", lw=0.5, ls=":")
        ax[i, 0].set_ylabel(f"{k} residual [rad]")
        rr = np.where(ok, r, 0.0)
        f, p = welch(rr - np.mean(rr[ok]), fs=prep.log.rate, nperseg=min(8192, len(rr)))
        ax[i, 1].loglog(f[1:], np.sqrt(p[1:]), lw=0.8, color=f"C{i}")
        if q[k] > 0:
            ax[i, 1].axhline(q[k] / np.sqrt(12 * prep.log.rate / 2), color="k", lw=0.5, ls=":",
                             label="white quantisation q/sqrt(12) level")
            ax[i, 1].legend(fontsize=7)
        ax[i, 1].set_ylabel("ASD [rad/sqrt(Hz)]")
    ax[-1, 0].set_xlabel("t [s]")
    ax[-1, 1].set_xlabel("f [Hz]")
    fig.suptitle("residuals: measured - predicted (dotted: +/- q/2)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def estimates_figure(ident, path) -> None:
    """Each estimate with its 95 % interval, relative to the estimate; the initial estimate as a cross."""
    plt = _plt()
    keys = [k for k in ident.keys if k != "load_offset"]
    unc = ident.unc
    fig, ax = plt.subplots(figsize=(8, 0.45 * (len(keys) + len(ident.not_identifiable)) + 1.5))
    y = 0
    labels = []
    for k in keys:
        i = ident.keys.index(k)
        v = ident.values[k]
        lo, hi = unc.ci[i] / v if v else (np.nan, np.nan)
        ax.plot([lo, hi], [y, y], color="C0", lw=3, solid_capstyle="butt")
        ax.plot([1.0], [y], "o", color="C0")
        if k in ident.initial and v:
            ax.plot([ident.initial[k] / v], [y], "x", color="C3")
        labels.append(f"{k} = {v:.4g}")
        y += 1
    for k in ident.not_identifiable:
        ax.plot([1.0], [y], "s", color="0.6")
        labels.append(f"{k}: not identifiable")
        y += 1
    ax.set_yticks(range(len(labels)))
    ax.set_yticklabels(labels, fontsize=8)
    ax.axvline(1.0, color="k", lw=0.5)
    ax.set_xlabel("value / estimate (bar: 95 % interval, x: initial estimate)")
    lo_all = [unc.ci[ident.keys.index(k)][0] / ident.values[k] for k in keys if ident.values[k]]
    hi_all = [unc.ci[ident.keys.index(k)][1] / ident.values[k] for k in keys if ident.values[k]]
    ini = [ident.initial[k] / ident.values[k] for k in keys if k in ident.initial and ident.values[k]]
    lo_x = min(lo_all + ini + [0.9])
    hi_x = max(hi_all + ini + [1.1])
    ax.set_xlim(max(lo_x - 0.05, -1.0), min(hi_x + 0.05, 3.0))
    ax.invert_yaxis()
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
