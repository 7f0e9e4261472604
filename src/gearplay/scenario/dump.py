"""Scenarios back to data and TOML text: :func:`scenario_to_dict`, :func:`scenario_to_toml`.

The TOML text is written by tomli-w; ``load_scenario`` of what
:func:`scenario_to_toml` writes gives an equal :class:`~gearplay.model.config.Scenario`.
tomli-w writes no comments, so the notes on absent fields (no torque limit, no
nominal model, derived bounds) go into the comment block at the top of the file.
"""

from __future__ import annotations

import math
from dataclasses import asdict, fields

import tomli_w

from gearplay.model.config import Scenario
from gearplay.model.contact import uses_mesh
from gearplay.model.mesh import mesh_properties
from gearplay.model.params import CoefficientBounds, PlantParams, paper_table4_bounds
from gearplay.scenario.overrides import plain
from gearplay.scenario.schema import BOUNDS_TABLE4, PHYSICAL_KEYS
from gearplay.textio import fmt_num

__all__ = ["scenario_to_dict", "scenario_to_toml", "toml_dumps", "mesh_comments"]


def _check_finite(v, where: str) -> None:
    if isinstance(v, dict):
        for k, x in v.items():
            _check_finite(x, f"{where}.{k}" if where else str(k))
    elif isinstance(v, list):
        for i, x in enumerate(v):
            _check_finite(x, f"{where}[{i}]")
    elif isinstance(v, float) and not math.isfinite(v):
        raise ValueError(f"{where}: cannot write a non-finite float ({v}) to a scenario file")


def toml_dumps(data: dict) -> str:
    """``data`` as TOML text (tomli-w): scalars and arrays inline, nested dicts as tables.

    Tuples and numpy values are written as arrays and Python numbers; a NaN or
    infinite float raises ValueError naming its dotted key (a scenario file
    holds finite numbers only).
    """
    data = plain(data)
    _check_finite(data, "")
    return tomli_w.dumps(data)


def _to_float(x) -> float:
    return float(x)


def _as_is(x):
    return x


def _plant_dict(p: PlantParams, _f=_to_float) -> dict:
    """``[plant]``: every field, except the mesh keys of a non-elastic contact and an unset static friction."""
    plant = {"contact": p.contact}
    keys = ["backlash", "gear_ratio", "motor_inertia", "load_inertia", "motor_damping", "load_damping",
            "restitution", "stick_velocity"]
    if uses_mesh(p.contact):
        keys += ["mesh_stiffness", "mesh_damping"]
    keys += ["motor_coulomb", "load_coulomb", "motor_static", "load_static", "stribeck_velocity"]
    plant.update({k: _f(getattr(p, k)) for k in keys if getattr(p, k) is not None})
    return plant


def scenario_to_dict(sc: Scenario, *, coerce: bool = True) -> dict:
    """The fully resolved raw data of a scenario (loads back to an equal Scenario).

    ``coerce=False`` leaves every value as the scenario holds it (no ``float()``), so that a
    scenario built in code can be checked by the schema (:func:`gearplay.scenario.load.checked`).

    ``None`` fields (``torque_limit``, ``nominal``, ``bounds``,
    ``plant.motor_static`` / ``load_static``: breakaway = the Coulomb level)
    are left out, which is what "absent" means in a file; so are the mesh
    keys unless ``plant.contact = "elastic"`` (they are an error with the
    other contact models). The mesh is written as ``mesh_stiffness`` and
    ``mesh_damping`` (resolved), never in the alternative forms.
    """
    _f = _to_float if coerce else _as_is
    plant = _plant_dict(sc.plant, _f)
    c = sc.controller
    ctrl: dict = {"kind": c.kind, "sample_rate": _f(c.sample_rate)}
    if c.torque_limit is not None:
        ctrl["torque_limit"] = _f(c.torque_limit)
    uses = _uses(c.kind)
    ctrl.update({k: (_f(getattr(c, k)) if isinstance(getattr(c, k), (int, float)) and coerce else getattr(c, k))
                 for k in ("smoothing", "gamma", "boundary_layer", "lambda_cm", "lambda_bm", "reading", "gains",
                           "coeff_rel", "load_torque_max") if k in uses})
    if c.nominal is not None:
        ctrl["nominal"] = {k: _f(getattr(c.nominal, k)) for k in PHYSICAL_KEYS}
    if c.bounds is not None and "bounds" in uses:
        ctrl["bounds"] = {f.name: _f(getattr(c.bounds, f.name)) for f in fields(CoefficientBounds)}
    if c.options:
        ctrl["design"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in c.options}
    r = sc.reference
    ref = {
        "kind": r.kind,
        "amplitude": _f(r.amplitude),
        "period": _f(r.period),
        "phase": _f(r.phase),
        "offset": _f(r.offset),
        "times": [_f(x) for x in r.times],
        "values": [_f(x) for x in r.values],
        "transition": _f(r.transition),
    }
    d = sc.disturbance
    dist = {"kind": d.kind, "amplitude": _f(d.amplitude), "period": _f(d.period), "phase": _f(d.phase), "offset": _f(d.offset)}
    s = sc.simulation
    sim = {
        "duration": _f(s.duration),
        "output_rate": _f(s.output_rate),
        "initial_state": [_f(x) for x in s.initial_state],
        "engine": s.engine,
        "rtol": _f(s.rtol),
        "atol": _f(s.atol),
        "max_events": int(s.max_events) if coerce else s.max_events,
        "seed": int(s.seed) if coerce else s.seed,
    }
    u = sc.uncertainty
    unc = {"draws": int(u.draws) if coerce else u.draws, "rel": {k: _f(v) for k, v in u.rel}}
    for d in u.dists:
        sec, name = d.key.split(".", 1)
        spec = {"dist": d.dist}
        spec.update({k: _f(getattr(d, k)) for k in ("rel", "low", "high", "std") if getattr(d, k) is not None})
        unc.setdefault(sec, {})[name] = spec
    out = {
        "name": sc.name,
        "description": sc.description,
        "plant": plant,
        "controller": ctrl,
        "reference": ref,
        "disturbance": dist,
        "simulation": sim,
        "uncertainty": unc,
    }
    if sc.sensors is not None:
        out["sensors"] = asdict(sc.sensors)
    if sc.actuator is not None:
        out["actuator"] = {k: _f(v) for k in ("lag", "rate_limit") if (v := getattr(sc.actuator, k)) is not None}
    return out


def _uses(kind) -> tuple:
    """The top-level [controller] keys ``kind`` reads (all of them for a kind this process does not know:
    the loader then names the unknown kind)."""
    from gearplay.control.registry import CONTROLLERS, load_plugins
    from gearplay.control.spec import CONTROLLER_KEYS

    load_plugins()
    spec = CONTROLLERS.get(kind) if isinstance(kind, str) else None
    return spec.uses if spec is not None else CONTROLLER_KEYS


def scenario_to_toml(sc: Scenario) -> str:
    """The fully resolved scenario as TOML text; loading it gives an equal Scenario.

    Every field is written; fields that are ``None`` (no torque limit, no
    separate nominal model, bounds derived from ``coeff_rel``) are absent and
    explained in the comment block at the top.
    """
    c = sc.controller
    notes = ["gearplay scenario (fully resolved; units SI: rad, rad/s, N m, kg m^2, s, Hz)"]
    if c.torque_limit is None:
        notes.append("controller.torque_limit not set: the actuator is unlimited")
    if c.nominal is None:
        notes.append("no [controller.nominal]: the controller's model is the plant itself")
    if c.bounds is None:
        notes.append("no [controller.bounds]: bounds derived from coeff_rel and load_torque_max")
    elif c.bounds == paper_table4_bounds():
        notes.append(f'[controller.bounds]: the paper\'s Table 4 values (bounds = "{BOUNDS_TABLE4}")')
    p = sc.plant
    for side in ("motor", "load"):
        if getattr(p, f"{side}_static") is None and getattr(p, f"{side}_coulomb") > 0:
            notes.append(f"plant.{side}_static not set: the breakaway friction is {side}_coulomb")
    text = toml_dumps(scenario_to_dict(sc))
    return "".join(f"# {n}\n" for n in notes) + "\n" + _after_plant(text, mesh_comments(p))


def mesh_comments(p: PlantParams) -> list[str]:
    """Comment lines (without ``#``) with the derived numbers of an elastic mesh; [] for another contact.

    Contact frequency, damping ratio, effective restitution of one free impact,
    mesh period and contact duration (:func:`gearplay.model.mesh.mesh_properties`).
    """
    if p.contact != "elastic":
        return []
    m = mesh_properties(p)
    return [
        "derived from mesh_stiffness, mesh_damping and the inertias (gearplay.model.mesh), load side:",
        f"  contact frequency     f_n  = {fmt_num(m.frequency_hz)} Hz (plant.mesh_frequency)",
        f"  damping ratio         zeta = {fmt_num(m.damping_ratio)} (plant.mesh_damping_ratio)",
        f"  effective restitution e    = {fmt_num(m.restitution)} (one free impact, the mesh never pulls)",
        f"  mesh period           1/f_n = {fmt_num(m.period_s)} s, contact duration {fmt_num(m.contact_s)} s",
        f"  reduced inertia       mu_l = {fmt_num(m.reduced_inertia)} kg m^2",
    ]


def _after_plant(text: str, comments: list[str]) -> str:
    """``text`` (tomli-w output) with ``comments`` inserted at the end of the ``[plant]`` table."""
    if not comments:
        return text
    block = "".join(f"# {c}\n" for c in comments)
    start = text.find("[plant]\n")
    end = text.find("\n[", start)  # tomli-w puts a blank line before the next table header
    if start < 0 or end < 0:
        return text + block
    return text[:end] + "\n" + block + text[end:]
