"""Figures of the analysis (matplotlib, Agg; each returns its Figure and saves it atomically if given a path).

* :func:`bode_figure`: per output, the contact and gap models' Bode plots with the measured FRF
  at both amplitudes, and the coherence;
* :func:`loop_figure`: the loop gain L, S = 1 / (1 + L) and T = L S, with the margins;
* :func:`nyquist_figure`: the classical formulation's Nyquist curve with -1 / N(A), and the
  load-side formulation's curve with its describing function's locus, the crossings marked;
* :func:`cycle_figure`: the simulated cycle (load and motor angles) against the predicted one.
"""

from __future__ import annotations

import math

import numpy as np

from gearplay.results.plot import _figure, save_figure

LABELS = {"omega_m": "omega_m / T_m", "omega_l": "omega_l / T_m", "dtheta_m_meas": "motor encoder difference / u",
          "dtheta_l_meas": "load encoder difference / u"}


def _finish(fig, path, title):
    if title:
        fig.suptitle(title)
    if path is not None:
        save_figure(fig, path)
    return fig


def _db(z):
    with np.errstate(divide="ignore"):
        return 20 * np.log10(np.abs(z))


def bode_figure(an: dict, path=None, title=None):
    """Bode per output: contact model, gap model, measured (both amplitudes) and coherence."""
    frs = an["frf"]
    names = list(frs[0].H)
    fig, axes = _figure(3 * len(names), height_per_row=1.6, width=9.0)
    for j, nm in enumerate(names):
        am, ap, ac = axes[3 * j], axes[3 * j + 1], axes[3 * j + 2]
        f = frs[0].freqs
        am.semilogx(f, _db(frs[0].predicted[nm]), "k-", lw=1.2, label="contact model")
        ap.semilogx(f, np.degrees(np.unwrap(np.angle(frs[0].predicted[nm]))), "k-", lw=1.2)
        if np.all(np.abs(frs[0].gap[nm]) > 0):  # (the load is not driven in the gap: no gap model)
            am.semilogx(f, _db(frs[0].gap[nm]), "k--", lw=0.9, label="gap model")
            ap.semilogx(f, np.degrees(np.unwrap(np.angle(frs[0].gap[nm]))), "k--", lw=0.9)
        for fr, mk, col in zip(frs, ("o", "s"), ("tab:blue", "tab:red")):
            lab = f"measured, {fr.amplitude:.3g} N m ({100 * fr.contact_fraction:.0f} % in contact)"
            am.semilogx(fr.freqs, _db(fr.H[nm]), mk, ms=3.5, color=col, mfc="none", label=lab)
            ph = np.degrees(np.angle(fr.H[nm] / fr.predicted[nm])) + np.degrees(np.unwrap(np.angle(fr.predicted[nm])))
            ap.semilogx(fr.freqs, ph, mk, ms=3.5, color=col, mfc="none")
            ac.semilogx(fr.freqs, fr.coherence[nm], mk + "-", ms=3, lw=0.6, color=col)
        am.set_ylabel("dB")
        am.set_title(LABELS.get(nm, nm), fontsize=9)
        ap.set_ylabel("deg")
        ac.set_ylabel("coherence")
        ac.set_ylim(-0.05, 1.05)
        ac.axhline(0.95, color="0.6", lw=0.6, ls=":")
        am.legend(fontsize=7, loc="best")
        for a in (am, ap, ac):
            a.grid(True, which="both", lw=0.3)
    axes[-1].set_xlabel("frequency [Hz]")
    return _finish(fig, path, title)


def loop_figure(an: dict, path=None, title=None):
    """|L|, |S|, |T| and the phase of L, with the gain crossover and the margins."""
    from gearplay.analysis.loop import loop_response

    loop, m = an["loop"], an["margins"]
    f = np.logspace(-2, math.log10(0.999 * 0.5 / loop.h), 1500)
    r = loop_response(loop, f)
    fig, (a1, a2) = _figure(2, height_per_row=2.4)
    a1.semilogx(f, _db(r["L"]), label="L (loop gain at the torque)")
    a1.semilogx(f, _db(r["S"]), label=f"S = 1/(1+L), Ms = {m['Ms']:.3g}")
    a1.semilogx(f, _db(r["T"]), label=f"T = L/(1+L), bandwidth {m['bandwidth_hz'] or float('nan'):.3g} Hz")
    a1.axhline(0, color="0.5", lw=0.6)
    a1.set_ylabel("dB")
    a1.set_ylim(max(-80, a1.get_ylim()[0]), None)
    a1.legend(fontsize=8)
    ph = np.degrees(np.unwrap(np.angle(r["L"])))
    if m["gain_crossover_hz"]:  # the branch with the phase at the crossover in (-360, 0]
        ph = ph - 360.0 * math.ceil(np.interp(m["gain_crossover_hz"], f, ph) / 360.0)
    a2.semilogx(f, ph, label="phase of L")
    a2.axhline(-180, color="0.5", lw=0.6)
    if m["gain_crossover_hz"]:
        for a in (a1, a2):
            a.axvline(m["gain_crossover_hz"], color="tab:green", lw=0.8, ls="--")
        a2.annotate(f"PM {m['phase_margin_deg']:.3g} deg", (m["gain_crossover_hz"], -180 + m["phase_margin_deg"]), fontsize=8)
    a2.set_ylabel("deg")
    a2.set_xlabel("frequency [Hz]")
    for a in (a1, a2):
        a.grid(True, which="both", lw=0.3)
    return _finish(fig, path, title)


def _mark(ax, z, text, color):
    ax.plot([z.real], [z.imag], "o", color=color, ms=7, mfc="none", mew=1.5)
    ax.annotate(text, (z.real, z.imag), textcoords="offset points", xytext=(6, 6), fontsize=8, color=color)


def _limits(ax, pts):
    pts = np.asarray([p for p in pts if np.isfinite(p)])
    if pts.size:
        r = max(3.0 * np.max(np.abs(pts)), 1e-12)
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)


def nyquist_figure(an: dict, path=None, title=None):
    """Left: the gear's classical formulation; right: the load-side formulation (crossings = predicted cycles)."""
    from gearplay.analysis.loadbalance import nyquist_curve
    from gearplay.analysis.loadside import LoadSide

    cy = an["cycles"]
    fig, axes = _figure(1, figsize=(12.0, 5.6))
    fig.clear()
    ax1, ax2 = fig.subplots(1, 2)
    b = cy["classical"][0]
    g = np.asarray(b.G(b.w_grid))
    with np.errstate(divide="ignore", invalid="ignore"):
        q = -1.0 / np.asarray(b.N(b.a_grid))
    ax1.plot(g.real, g.imag, "tab:blue", lw=1.2, label="G(j omega), omega increasing ->")
    ax1.plot(q.real, q.imag, "k", lw=1.2, label=f"-1/N(A), {b.name}")
    pts = [z for c in b.crossings for z in [complex(np.asarray(b.G(np.array([c.omega])))[0])]]
    for c, z in zip(b.crossings, pts):
        _mark(ax1, z, f"{c.frequency_hz:.3g} Hz, A = {c.amplitude:.3g} ({'stable' if c.stable else 'unstable'})", "tab:red")
    _limits(ax1, pts or [q[np.isfinite(q)][-1] if np.isfinite(q).any() else 1.0])
    ax1.set_title(f"{b.name}: input {b.input}", fontsize=9)
    ls = cy["loadside"]
    A, ny = ls["locus"]
    side = LoadSide.of_plant(an["scenario"].plant)
    gl = ls["curve"]
    ax2.plot(gl.real, gl.imag, "tab:blue", lw=1.2, label="-(J_m s^2 + B_m s + K_m) / (K_y + J' s^2)")
    ax2.plot(ny.real, ny.imag, "k.-", ms=2.5, lw=0.8, label="N_y(A): load-side describing function")
    zs = []
    for c, mh in zip(ls["crossings"], cy["multi"]):
        z = complex(nyquist_curve(side, an["loop"].gains, np.array([c.omega]))[0])
        zs.append(z)
        extra = f", {mh['harmonics']} harmonics: {mh['frequency_hz']:.3g} Hz" if mh else ""
        _mark(ax2, z, f"{c.frequency_hz:.3g} Hz, theta_m {c.amplitude:.3g} rad{extra}", "tab:red")
    _limits(ax2, zs + [v for v in ny if np.isfinite(v)])
    ax2.set_title("load side: input theta_m [rad], output N theta_l and the gear torque", fontsize=9)
    for a in (ax1, ax2):
        a.axhline(0, color="0.7", lw=0.5)
        a.axvline(0, color="0.7", lw=0.5)
        a.set_xlabel("Re")
        a.set_ylabel("Im")
        a.legend(fontsize=7, loc="lower left")
        a.grid(True, lw=0.3)
    return _finish(fig, path, title)


def cycle_figure(an: dict, path=None, title=None):
    """The simulated cycle (the last few periods of the run) against the predicted fundamental."""
    cy = an["cycles"]
    runs = cy["runs"]
    key = next((f"started{i}" for i, st in enumerate(cy["started"]) if st.get("cycle")), "kick")
    res = runs[key]
    meas = cy["observed"]
    fig, (a1, a2) = _figure(2, height_per_row=2.2)
    t = res.t
    T = 1.0 / meas["frequency_hz"] if meas.get("cycle") else (t[-1] - t[0]) / 10
    sel = t >= t[-1] - 4 * T
    a1.plot(t[sel], res.theta_l[sel], "k", lw=1.0, label="simulated theta_l")
    a2.plot(t[sel], res.theta_m[sel], "k", lw=1.0, label="simulated theta_m")
    ls = cy["loadside"]["crossings"]
    if ls:
        c, mh = ls[0], cy["multi"][0]
        # the prediction's phase is free: align its zero crossing with the simulated one
        y = res.theta_l[sel] - np.mean(res.theta_l[sel])
        up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
        t0 = t[sel][up[0]] if up.size else t[sel][0]
        preds = [(c.frequency_hz, c.extra["theta_l"], c.amplitude, c.extra["load_phase"], "1 harmonic", "--")]
        if mh:
            preds.append((mh["frequency_hz"], mh["theta_l"], mh["theta_m"], mh["load_phase"], f"{mh['harmonics']} harmonics", ":"))
        for f, al, am, phi, lab, st in preds:
            ph = 2 * math.pi * f * (t[sel] - t0)  # theta_l's phase; theta_m leads it by -load_phase
            a1.plot(t[sel], np.mean(res.theta_l[sel]) + al * np.sin(ph), st, lw=1.3, label=f"predicted fundamental, {lab}: {f:.3g} Hz, {al:.3g} rad")
            a2.plot(t[sel], np.mean(res.theta_m[sel]) + am * np.sin(ph - phi), st, lw=1.3, label=f"predicted, {lab}: {am:.3g} rad")
    cap = (f"simulated: {meas['frequency_hz']:.3g} Hz, fundamental {meas['theta_l']:.3g} rad" if meas.get("cycle")
           else f"simulated: no cycle ({meas.get('why')})")
    a1.set_title(cap, fontsize=9)
    a1.set_ylabel("theta_l [rad]")
    a2.set_ylabel("theta_m [rad]")
    a2.set_xlabel("t [s]")
    for a in (a1, a2):
        a.legend(fontsize=7, loc="upper right")
        a.grid(True, lw=0.3)
    return _finish(fig, path, title)
