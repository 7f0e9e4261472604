"""``gearplay compare``: one scenario, several controllers, one table.

::

    gearplay compare SCENARIO --controllers paper-smc,hybrid-smc,pid [--set k=v ...] --out DIR

Only ``controller.kind`` changes between the runs (the design keys of
``[controller.design]`` that the new kind does not know are dropped). DIR
receives, atomically (a temporary sibling folder, then moved into place):

* ``comparison.md``  the metrics table and the design numbers of each controller;
* ``comparison.csv`` one row per controller: the columns :data:`CSV_COLUMNS`,
  then per step ``steps.<i>.<field>``, values from
  :func:`gearplay.results.measures.flatten_metrics` (the one flattener, shared
  with ``gearplay study``);
* ``overlay.png``    load position error, motor torque, gap with the flanks,
  impact speeds (:func:`gearplay.results.plot.overlay_figure`).

A controller whose simulation stops (event budget, non-finite state) gets a
row saying so; an invalid scenario or kind is an error (exit status 2).
:func:`compare` is the library entry point (used by ``gearplay paper``).
"""

from __future__ import annotations

import dataclasses
import re

from gearplay.results.measures import flatten_metrics
from gearplay.textio import atomic_write_text, csv_text, fmt_num

__all__ = ["compare", "run_controllers", "with_kind", "main", "CSV_COLUMNS"]

#: Fixed leading columns of comparison.csv (per-step columns follow).
CSV_COLUMNS = (
    "controller",
    "status",
    "load_tracking.rms",
    "load_tracking.max_abs",
    "load_tracking.rms_after_5s",
    "load_tracking.max_abs_after_5s",
    "motor_torque.peak_abs",
    "motor_torque.rms",
    "motor_torque.total_variation",
    "motor_torque.total_variation_per_s",
    "motor_torque.hf_rms",
    "n_impacts",
    "max_impact_velocity",
    "impact_energy_lost",
    "n_backlash_intervals",
    "max_backlash_interval_after_first",
    "time_in_backlash",
    "controller_mode_switches",
    "steps.max_settling_time_2pct",
    "steps.max_overshoot_pct",
    "steps.max_steady_state_error",
)


def _kinds(kinds) -> list[str]:
    from gearplay.control.registry import kind_names

    CONTROLLER_KINDS = kind_names()

    if isinstance(kinds, str):
        kinds = kinds.split(",")
    out = []
    for k in kinds:
        k = str(k).strip()
        if not k:
            continue
        if k not in CONTROLLER_KINDS:
            raise ValueError(f"--controllers: unknown controller kind {k!r} (known: {', '.join(CONTROLLER_KINDS)})")
        if k not in out:
            out.append(k)
    if not out:
        raise ValueError("--controllers: give at least one controller kind, e.g. paper-smc,hybrid-smc,pid")
    return out


def with_kind(scenario, kind: str):
    """The scenario with ``controller.kind = kind``; design keys and top-level keys the kind does not read are
    dropped (:meth:`gearplay.model.config.ControllerConfig.with_kind`)."""
    return scenario.replace(controller=scenario.controller.with_kind(kind))


def run_controllers(scenario, kinds) -> dict:
    """{kind: Result or SimulationError}: every kind run on ``scenario``.

    Configuration errors (ValueError, e.g. a kind that needs a torque limit)
    propagate; a simulation that stops is returned as its SimulationError.
    """
    from gearplay.results.result import SimulationError
    from gearplay.sim.run import simulate

    out = {}
    for k in _kinds(kinds):
        try:
            out[k] = simulate(with_kind(scenario, k))
        except SimulationError as exc:
            out[k] = exc
    return out


def compare(scenario, kinds) -> dict:
    """{kind: Result}: ``scenario`` simulated with each controller kind.

    Only ``controller.kind`` changes. Raises the first SimulationError (or
    ValueError) met.
    """
    res = run_controllers(scenario, kinds)
    for k, r in res.items():
        if isinstance(r, Exception):
            raise r
    return res


# ----------------------------------------------------------------------------
# table
# ----------------------------------------------------------------------------
_PER_STEP = re.compile(r"steps\.\d+\.")


def _rows(results: dict, metrics_of: dict) -> tuple[list[str], list[dict]]:
    rows = []
    extra = []
    for k, r in results.items():
        if isinstance(r, Exception):
            rows.append({"controller": k, "status": "failed: " + " ".join(str(r).split())})
            continue
        row = {"controller": k, "status": "ok"}
        row.update(flatten_metrics(metrics_of[k]))
        for key in row:
            if _PER_STEP.match(key) and key not in extra:
                extra.append(key)
        rows.append(row)
    return list(CSV_COLUMNS) + extra, rows


def _csv_text(columns, rows) -> str:
    return csv_text(columns, ([row.get(c) for c in columns] for row in rows))


def _g(v) -> str:
    """A table cell: 4 significant digits, ``n/a`` for None, ``not settled`` for an infinite settling time."""
    return fmt_num(v, 4, inf="not settled")


def _design_lines(scenario, kind) -> list[str]:
    """``- kind: ...`` lines from the controller spec's describe() (gearplay.control.registry)."""
    from gearplay.control.registry import spec_of

    sc = with_kind(scenario, kind)
    try:
        lines = spec_of(kind).part("describe")(sc)
    except ValueError as exc:  # pragma: no cover - the run itself would have failed first
        return [f"- {kind}: {exc}"]
    return [f"- {kind}: {line}" for line in lines] or [f"- {kind}: no design numbers"]


def _markdown(scenario, results, metrics_of, columns, rows, files) -> str:
    sc = scenario
    lim = sc.controller.torque_limit
    lines = [
        f"# Controller comparison: {sc.name}",
        "",
        (sc.description or "").strip() or "(no description)",
        "",
        f"Plant: J_m = {sc.plant.motor_inertia:g}, J_l = {sc.plant.load_inertia:g} kg m^2, B_m = {sc.plant.motor_damping:g}, "
        f"B_l = {sc.plant.load_damping:g} N m s/rad, N = {sc.plant.gear_ratio:g}, beta = {sc.plant.backlash:g} rad, "
        f"contact '{sc.plant.contact}', restitution {sc.plant.restitution:g}. Controller sampled at "
        f"{sc.controller.sample_rate:g} Hz, |T_m| <= {'unlimited' if lim is None else f'{lim:g} N m'}; "
        f"{sc.simulation.duration:g} s simulated. Only controller.kind differs between the rows.",
        "",
        "| controller | status | rms err after 5 s [rad] | max err after 5 s [rad] | peak torque [N m] | impacts | max impact speed [rad/s] | backlash intervals | longest after the first [s] | time in backlash [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        lines.append(
            "| " + " | ".join(
                [row["controller"], row["status"]]
                + [_g(row.get(c)) for c in ("load_tracking.rms_after_5s", "load_tracking.max_abs_after_5s", "motor_torque.peak_abs",
                                             "n_impacts", "max_impact_velocity", "n_backlash_intervals",
                                             "max_backlash_interval_after_first", "time_in_backlash")]
            ) + " |"
        )
    step_rows = [r for r in rows if "steps.max_settling_time_2pct" in r]
    if step_rows:
        lines += [
            "",
            "Steps (2 % settling, overshoot and steady-state error of every level change; worst case):",
            "",
            "| controller | worst settling time [s] | worst overshoot [%] | worst steady-state error [rad] |",
            "|---|---|---|---|",
        ]
        for row in step_rows:
            lines.append(f"| {row['controller']} | {_g(row['steps.max_settling_time_2pct'])} | {_g(row['steps.max_overshoot_pct'])} | "
                         f"{_g(row['steps.max_steady_state_error'])} |")
    lines += ["", "Design numbers (docs/hybrid-smc.md explains the rules):", ""]
    for k in results:
        lines += _design_lines(scenario, k)
    lines += ["", "Files: " + ", ".join(files) + ". All metrics: comparison.csv (definitions in docs/metrics.md).", ""]
    return "\n".join(lines)


# ----------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------
def main(args) -> int:
    """``gearplay compare``; ``args`` has scenario, controllers, set, out."""
    from gearplay.apps.cli import check_out_dir, write_outputs
    from gearplay.results.measures import metrics
    from gearplay.scenario import load_scenario, parse_overrides

    kinds = _kinds(args.controllers or "")
    overrides = parse_overrides(args.set or [])
    out = check_out_dir(args.out, ("comparison.md", "comparison.csv", "overlay.png"))
    sc = load_scenario(args.scenario, overrides)
    # configuration errors surface before anything runs
    from gearplay.control.packing import pack_controller

    for k in kinds:
        pack_controller(with_kind(sc, k))
    results = run_controllers(sc, kinds)
    metrics_of = {k: metrics(r) for k, r in results.items() if not isinstance(r, Exception)}
    columns, rows = _rows(results, metrics_of)
    ok = {k: r for k, r in results.items() if not isinstance(r, Exception)}
    files = ["comparison.md", "comparison.csv"] + (["overlay.png"] if ok else [])
    md = _markdown(sc, results, metrics_of, columns, rows, files)
    table = _csv_text(columns, rows)

    def writer(tmp):
        atomic_write_text(tmp / "comparison.csv", table)
        atomic_write_text(tmp / "comparison.md", md)
        if ok:
            from gearplay.results.plot import overlay_figure, use_agg

            use_agg()
            overlay_figure(ok, path=str(tmp / "overlay.png"), title=f"{sc.name}: " + ", ".join(ok))

    names = write_outputs(out, writer)
    print(f"gearplay compare: {sc.name}, {len(kinds)} controllers, {sc.simulation.duration:g} s")
    for row in rows:
        if row["status"] != "ok":
            print(f"  {row['controller']:<11} {row['status']}")
            continue
        print(f"  {row['controller']:<11} rms err after 5 s {_g(row.get('load_tracking.rms_after_5s'))} rad, "
              f"max impact {_g(row.get('max_impact_velocity'))} rad/s, {row.get('n_impacts')} impacts")
    print(f"  wrote {', '.join(names)} to {out}")
    return 0
