"""``gearplay analyze SCENARIO --out DIR [--controller KIND] [--band F1:F2] [--set k=v ...]``.

Writes into DIR (all or nothing, :func:`gearplay.apps.cli.write_outputs`): ``analysis.json``,
``analysis.html`` (self-contained), ``bode.png``, ``loop.png``, ``nyquist.png``, ``cycle.png``
(the last three with a loop) and ``scenario.toml``. The method and its numbers:
docs/analysis.md; the Python API: :mod:`gearplay.analysis`.
"""

from __future__ import annotations

import math

OUT_FILES = ("analysis.json", "analysis.html", "bode.png", "loop.png", "nyquist.png", "cycle.png", "scenario.toml")


def parse_band(text: str):
    """``"F1:F2"`` -> (F1, F2) [Hz] (ValueError naming ``--band``; the sampling range is checked later)."""
    parts = text.split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        f1, f2 = float(parts[0]), float(parts[1])
    except ValueError:
        raise ValueError(f"--band {text}: expected F1:F2 in Hz, e.g. 0.5:200") from None
    if not (math.isfinite(f1) and math.isfinite(f2)):
        raise ValueError(f"--band {text}: F1 and F2 must be finite")
    return f1, f2


def _png(fig) -> bytes:
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def main(args) -> int:
    from gearplay.analysis.figures import bode_figure, cycle_figure, loop_figure, nyquist_figure
    from gearplay.analysis.frf import check_band
    from gearplay.analysis.htmlpage import page
    from gearplay.analysis.report import analysis_json, analyze, summary_lines
    from gearplay.apps.cli import check_out_dir, write_outputs
    from gearplay.scenario import load_scenario, parse_overrides, scenario_to_toml
    from gearplay.textio import atomic_write_bytes, atomic_write_text, json_dumps

    overrides = parse_overrides(args.set)
    out = check_out_dir(args.out)
    band = parse_band(args.band) if args.band else None
    sc = load_scenario(args.scenario, overrides)
    if band is not None:
        check_band(band, sc.controller.sample_rate)
    an = analyze(sc, controller=args.controller, band=band)
    figs = {"bode.png": _png(bode_figure(an, title=f"{sc.name}: plant per mode, measured FRF"))}
    if an["loop"] is not None:
        figs["loop.png"] = _png(loop_figure(an, title=f"{sc.name}: {an['kind']} loop"))
        figs["nyquist.png"] = _png(nyquist_figure(an, title=f"{sc.name}: harmonic balance"))
        figs["cycle.png"] = _png(cycle_figure(an, title=f"{sc.name}: limit cycle"))
    json_text = json_dumps(analysis_json(an))
    html_text = page(an, figs)
    toml_text = scenario_to_toml(sc)

    def writer(tmp):
        atomic_write_text(tmp / "analysis.json", json_text)
        atomic_write_text(tmp / "analysis.html", html_text)
        atomic_write_text(tmp / "scenario.toml", toml_text)
        for name, data in figs.items():
            atomic_write_bytes(tmp / name, data)

    names = write_outputs(out, writer)
    for line in summary_lines(an):
        print(line)
    print(f"  wrote {', '.join(names)} to {out}")
    return 0
