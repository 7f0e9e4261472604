"""``gearplay identify LOG --out DIR``: fit the hybrid model to a drive's log (docs/identification.md).

Writes ``identified.toml`` (a complete, runnable scenario with the estimates), ``identification.json``
(estimates, standard errors, 95 % intervals, correlation, NRMSE, windows), the figures ``fit.png``,
``zoom.png``, ``residuals.png``, ``estimates.png`` and ``identification.html`` holding them. A bad log
or option is one line ``gearplay: ...`` with exit status 2, and nothing in ``--out`` is touched.
"""

from __future__ import annotations

import math

__all__ = ["main", "parse_fix", "FILES"]

FILES = ("identified.toml", "identification.json", "fit.png", "zoom.png", "residuals.png", "estimates.png",
         "identification.html")


def parse_fix(items) -> tuple:
    """``["plant.gear_ratio=4", ...]`` -> ``(("gear_ratio", 4.0), ...)`` (ValueError naming --fix)."""
    from gearplay.identify.params import FIXABLE

    out = {}
    for item in items or ():
        key, sep, val = item.partition("=")
        key = key.strip()
        if not sep:
            raise ValueError(f"--fix {item}: expected KEY=VALUE, e.g. plant.gear_ratio=4")
        if key not in FIXABLE:
            raise ValueError(f"--fix {key}: not a model parameter (one of {', '.join(FIXABLE)})")
        try:
            v = float(val)
        except ValueError:
            raise ValueError(f"--fix {key}: {val.strip()!r} is not a number") from None
        if not math.isfinite(v) or v < 0 or (v == 0 and key in ("plant.gear_ratio", "plant.backlash",
                                                                 "plant.motor_inertia", "plant.load_inertia",
                                                                 "plant.mesh_stiffness")):
            raise ValueError(f"--fix {key}: must be a finite number {'> 0' if key != 'plant.motor_damping' else '>= 0'} "
                             f"(got {val.strip()})")
        out[key.removeprefix("plant.")] = v
    return tuple(sorted(out.items()))


def _settings(args):
    from gearplay.identify.fit import FitSettings
    from gearplay.scenario import load_scenario

    base = load_scenario(args.scenario) if args.scenario else None
    model = args.model or ("elastic" if base is None or base.plant.contact == "elastic" else "rigid")
    if not (args.window > 0 and math.isfinite(args.window)):
        raise ValueError(f"--window: must be a duration > 0 s (got {args.window})")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers: must be >= 1 (got {args.workers})")
    if args.bootstrap < 10:
        raise ValueError(f"--bootstrap: at least 10 draws (got {args.bootstrap})")
    return FitSettings(model=model, friction=args.friction, fixed=parse_fix(args.fix), base=base,
                       window_s=float(args.window), workers=args.workers or 2, bootstrap=int(args.bootstrap))


def _html(ident, record, tmp) -> str:
    from gearplay.apps.paper.report import Document
    from gearplay.textio import fmt_num

    doc = Document(f"Identification of {record['log']['source']}")
    lg, fit = record["log"], record["fit"]
    doc.paragraph(f"{lg['samples']} samples at {fmt_num(lg['sample_rate_hz'])} Hz "
                  f"({fmt_num(lg['duration_s'])} s), load encoder: {'yes' if lg['load_encoder'] else 'no'}; "
                  f"model `{ident.settings.model}`, friction {'on' if ident.settings.friction else 'off'}; "
                  f"{ident.windows.count} windows, {len(ident.dropped)} left out; lack-of-fit factor "
                  f"{fmt_num(fit['lack_of_fit_factor'], 3)}.")
    rows = []
    for k, e in record["estimates"].items():
        if e.get("fixed"):
            rows.append([k, fmt_num(e["value"]), e.get("unit", ""), "pinned (--fix)", "", ""])
        elif e["identifiable"]:
            rows.append([k, fmt_num(e["value"]), e["unit"], f"[{fmt_num(e['ci95'][0])}, {fmt_num(e['ci95'][1])}]",
                         fmt_num(e["se_bootstrap"], 3), fmt_num(e["initial"])])
        else:
            rows.append([k, "not identifiable", e["unit"], e["why"], "", fmt_num(e["initial"])])
    doc.heading("Estimates", 2)
    doc.table(["parameter", "estimate", "unit", "95 % interval", "se (bootstrap)", "initial"], rows)
    doc.heading("Fit", 2)
    doc.table(["signal", "NRMSE", "residual rms [rad]"],
              [[k, fmt_num(v, 4), fmt_num(fit["residual_rms_rad"].get(k), 3)] for k, v in fit["nrmse"].items()])
    for name, cap in (("fit.png", "measured and predicted over the whole log"),
                      ("zoom.png", "a gap crossing"), ("residuals.png", "residuals and their spectra"),
                      ("estimates.png", "the estimates and their 95 % intervals")):
        doc.figure(tmp / name, name, cap)
    return doc.to_html()


def main(args) -> int:
    from gearplay.apps.cli import check_out_dir, write_outputs
    from gearplay.identify import figures
    from gearplay.identify.fit import identify
    from gearplay.identify.log import parse_columns, read_log
    from gearplay.identify.report import identification_record, identified_toml
    from gearplay.textio import atomic_write_text, fmt_num, json_dumps

    out = check_out_dir(args.out)
    settings = _settings(args)
    log = read_log(args.log, parse_columns(args.columns), args.torque_scale)
    ident = identify(log, settings)
    record = identification_record(ident)
    toml_text = identified_toml(ident)

    def writer(tmp):
        from gearplay.scenario import load_scenario

        atomic_write_text(tmp / "identified.toml", toml_text)
        load_scenario(str(tmp / "identified.toml"))  # it must load back as a scenario
        atomic_write_text(tmp / "identification.json", json_dumps(record))
        figures.fit_figure(ident, tmp / "fit.png")
        figures.zoom_figure(ident, tmp / "zoom.png")
        figures.residual_figure(ident, tmp / "residuals.png")
        figures.estimates_figure(ident, tmp / "estimates.png")
        atomic_write_text(tmp / "identification.html", _html(ident, record, tmp))

    names = write_outputs(out, writer)
    print(f"gearplay identify: {log.source} ({log.n} samples, {fmt_num(log.rate)} Hz, "
          f"{'motor and load' if log.has_load else 'motor'} encoder), model {settings.model}, "
          f"{fmt_num(ident.timing['total'], 3)} s")
    for k, e in record["estimates"].items():
        if e.get("fixed"):
            print(f"  {k:<16} {fmt_num(e['value'])} (pinned)")
        elif e["identifiable"]:
            print(f"  {k:<16} {fmt_num(e['value'])} {e['unit']}  95 % [{fmt_num(e['ci95'][0])}, {fmt_num(e['ci95'][1])}]")
        else:
            print(f"  {k:<16} not identifiable: {e['why']}")
    print(f"  wrote {', '.join(names)} to {out}")
    return 0
