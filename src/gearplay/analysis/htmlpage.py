"""``analysis.html``: one self-contained page (figures embedded as PNG data) with the analysis's tables."""

from __future__ import annotations

import base64
import html

from gearplay.textio import fmt_num

FIGURES = (("bode.png", "Plant per mode and the measured frequency response"), ("loop.png", "The loop"),
           ("nyquist.png", "Harmonic balance"), ("cycle.png", "The simulated cycle against the prediction"))


def _table(head, rows) -> str:
    h = "".join(f"<th>{html.escape(str(x))}</th>" for x in head)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{b}</tbody></table>"


def _n(v, d=4):
    return fmt_num(v, d)


def modal_rows(an) -> list:
    mt = an["modal"]
    head = [("contact", mt.contact), ("inertia ratio J_l / (N^2 J_m)", _n(mt.inertia_ratio))]
    if mt.resonance_hz is None:  # a rigid pair: no resonance; its poles
        return head + [("poles [1/s]", ", ".join(_n(complex(q["re"], q["im"]).real, 4) for q in mt.poles))]
    return [*head,
            ("resonance [Hz] (model / closed form sqrt(k/mu_l) / 2 pi)", f"{_n(mt.resonance_hz, 10)} / {_n(mt.resonance_closed_hz, 10)}"),
            ("resonance damping ratio", _n(mt.resonance_zeta)),
            ("anti-resonance [Hz] (model / sqrt(k/J_l) / 2 pi)", f"{_n(mt.antiresonance_hz, 10)} / {_n(mt.antiresonance_closed_hz, 10)}"),
            ("anti-resonance damping ratio", _n(mt.antiresonance_zeta))]


def frf_rows(an) -> list:
    rows = []
    for f in an["frf"]:
        for nm in f.H:
            e = f.errors(nm)
            band = "-" if not e["lines"] else f"{_n(e['f_lo'], 3)} - {_n(e['f_hi'], 3)}"
            rows.append((_n(f.amplitude, 3), f"{100 * f.contact_fraction:.1f}", nm, e["lines"], band, _n(e["max_db"], 3),
                         _n(e["max_deg"], 3), _n(float(f.coherence[nm].min()), 3)))
    return rows


def cycle_rows(an) -> list:
    rows = []
    for r in an["cycles"]["rows"]:
        p, s = r["predicted"], r["simulated"]
        sim_ok = s is not None and s.get("cycle")
        rows.append((r["method"], "none" if p is None else _n(p["frequency_hz"], 4), "-" if p is None else _n(p["theta_l"], 4),
                     "-" if r["stable"] is None else ("yes" if r["stable"] else "no"),
                     _n(s["frequency_hz"], 4) if sim_ok else "none", _n(s["theta_l"], 4) if sim_ok else "-",
                     r["verdict"], "; ".join(r["notes"]) or "-"))
    return rows


def page(an: dict, figures: dict) -> str:
    """The HTML text; ``figures`` maps the names of :data:`FIGURES` to PNG bytes (absent ones are left out)."""
    sc = an["scenario"]
    parts = [f"<h1>gearplay analyze: {html.escape(sc.name)}</h1>",
             f"<p>{html.escape(sc.description)}</p>"]
    parts += [f"<p class='note'>{html.escape(n)}</p>" for n in an["notes"]]
    parts.append("<h2>Plant per mode</h2>" + _table(("quantity", "value"), modal_rows(an)))
    parts.append("<h2>Measured frequency response</h2><p>Multisine on the compiled engine, H1 estimate "
                 "(scipy csd / welch), against the contact-mode model (ZOH).</p>"
                 + _table(("amplitude [N m]", "in contact [%]", "output", "lines coh > 0.95", "band [Hz]", "max |dB|",
                           "max |deg|", "min coherence"), frf_rows(an)))
    m = an["margins"]
    if m:
        parts.append("<h2>Loop (" + html.escape(an["kind"]) + ")</h2>" + _table(("quantity", "value"), [
            ("phase margin [deg] at [Hz]", f"{_n(m['phase_margin_deg'], 4)} at {_n(m['gain_crossover_hz'], 4)}"),
            ("gain margin [dB] at [Hz]", f"{_n(m['gain_margin_db'], 4)} at {_n(m['phase_crossover_hz'], 4)}"),
            ("lower gain margin [dB] at [Hz]", f"{_n(m['lower_gain_margin_db'], 4)} at {_n(m['lower_phase_crossover_hz'], 4)}"),
            ("sensitivity peak Ms at [Hz]", f"{_n(m['Ms'], 4)} at {_n(m['Ms_hz'], 4)}"),
            ("bandwidth of T [Hz]", _n(m["bandwidth_hz"], 4)),
            ("closed loop stable (max pole radius)", f"{m['closed_loop_stable']} ({_n(m['max_pole_radius'], 8)})")]))
    if an["cycles"]:
        parts.append("<h2>Limit cycles</h2><p>theta_l: the load angle's fundamental amplitude [rad]. Match: amplitude "
                     "within 20 %, frequency within 10 %, or none predicted and none simulated.</p>"
                     + _table(("method", "predicted [Hz]", "predicted theta_l", "stable", "simulated [Hz]", "simulated theta_l",
                               "verdict", "notes"), cycle_rows(an)))
    for name, cap in FIGURES:
        if name in figures:
            b64 = base64.b64encode(figures[name]).decode("ascii")
            parts.append(f"<h2>{html.escape(cap)}</h2><img alt='{name}' src='data:image/png;base64,{b64}'>")
    t = an["timing"]
    parts.append(f"<p class='note'>{_n(t['total'], 3)} s (" + ", ".join(f"{k} {_n(v, 3)} s" for k, v in t.items() if k != "total") + ")</p>")
    style = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
             "table{border-collapse:collapse;margin:0.5em 0 1.5em}td,th{border:1px solid #bbb;padding:3px 7px;font-size:13px}"
             "th{background:#eee}img{max-width:100%}.note{color:#555;font-size:13px}")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>gearplay analyze: " + html.escape(sc.name)
            + f"</title><style>{style}</style></head><body>" + "\n".join(parts) + "</body></html>\n")
