"""The ``[plant]`` section -> :class:`~gearplay.model.params.PlantParams`: the elastic-mesh keys and their forms.

The mesh (``contact = "elastic"``) is given on the load side either as
``mesh_stiffness`` k [N m/rad] and ``mesh_damping`` c [N m s/rad], or through
the alternative keys ``mesh_frequency`` f_n [Hz] and ``mesh_damping_ratio``
zeta [-], converted here through the reduced load-side inertia
mu_l = J_l N^2 J_m / (J_l + N^2 J_m) (:mod:`gearplay.model.mesh`)::

    k = mu_l (2 pi f_n)^2,        c = 2 zeta sqrt(k mu_l)

Each quantity in one form only (both -> an error naming both keys); the forms
may be mixed (``mesh_frequency`` with ``mesh_damping``, ``mesh_stiffness``
with ``mesh_damping_ratio``). A dotted override of one form replaces the
other form given in the file (``--set plant.mesh_frequency=300`` on a file
with ``mesh_stiffness``), see :func:`drop_replaced_forms`. Any mesh key with
another contact model is an error, as is an elastic contact without
stiffness. A scenario without the new keys gives the same PlantParams as
before, field for field.
"""

from __future__ import annotations

from gearplay.model import mesh
from gearplay.model.contact import uses_mesh
from gearplay.model.params import PlantParams
from gearplay.scenario.errors import ScenarioError
from gearplay.scenario.schema import MESH_DAMPING, MESH_FORMS, MESH_KEYS, MESH_STIFFNESS, PlantModel
from gearplay.textio import fmt_num

__all__ = ["build_plant", "drop_replaced_forms"]

_LIMITS = {"mesh_stiffness": (MESH_STIFFNESS["le"], "N m/rad"), "mesh_damping": (MESH_DAMPING["le"], "N m s/rad")}


def _converted(stored: str, alt: str, value: float, given: float) -> float:
    """``value`` (computed for ``stored`` from ``alt`` = ``given``), checked against the range of ``stored``."""
    hi, unit = _LIMITS[stored]
    what = f"plant.{alt}: {fmt_num(given)}{' Hz' if alt == 'mesh_frequency' else ''} gives {stored} = {fmt_num(value)} {unit}"
    if not value <= hi:
        raise ScenarioError(f"{what}, above its limit {fmt_num(hi)}")
    if stored == "mesh_stiffness" and not value > 0:  # mu_l (2 pi f)^2 underflows
        raise ScenarioError(f"{what} (must be > 0)")
    return value


def _mesh_values(p: PlantModel) -> dict:
    """k and c [load side] from whichever forms the section gives (empty for a non-elastic contact)."""
    given = [k for k in MESH_KEYS if k in p.model_fields_set]
    if not uses_mesh(p.contact):
        if given:
            raise ScenarioError(f'plant.{given[0]}: only used with contact = "elastic" (contact is "{p.contact}")')
        return {}
    for stored, alt in MESH_FORMS:
        if stored in given and alt in given:
            raise ScenarioError(f"plant.{alt}: give plant.{stored} or plant.{alt}, not both")
    if "mesh_stiffness" not in given and "mesh_frequency" not in given:
        raise ScenarioError(f'plant.mesh_stiffness: required with contact = "{p.contact}" (or give plant.mesh_frequency)')
    mu = mesh.reduced_load_inertia(p.motor_inertia, p.load_inertia, p.gear_ratio)
    if "mesh_frequency" in given:
        k, _ = mesh.stiffness_damping(p.mesh_frequency, 0.0, mu)
        k = _converted("mesh_stiffness", "mesh_frequency", k, p.mesh_frequency)
    else:
        k = p.mesh_stiffness
    if "mesh_damping_ratio" in given:
        c = mesh.damping_of_ratio(k, p.mesh_damping_ratio, mu)  # (k = 0: PlantParams names mesh_stiffness below)
        c = _converted("mesh_damping", "mesh_damping_ratio", c, p.mesh_damping_ratio)
    else:
        c = p.mesh_damping
    return {"mesh_stiffness": k, "mesh_damping": c}


def build_plant(p: PlantModel) -> PlantParams:
    """The validated ``[plant]`` section as :class:`PlantParams` (alternative mesh keys converted).

    Raises
    ------
    ScenarioError
        A mesh key with a non-elastic contact, both forms of one quantity,
        an elastic contact without stiffness, a converted value above the
        range of the stored key; and, from PlantParams, e.g. a static friction
        below the Coulomb level (``plant.load_static: ...``).
    """
    values = p.model_dump(exclude={"mesh_frequency", "mesh_damping_ratio"})
    values.update(_mesh_values(p))
    try:
        return PlantParams(**values)
    except ValueError as exc:
        raise ScenarioError(" ".join(str(exc).split())) from None


def drop_replaced_forms(raw: dict, overrides: dict | None) -> dict:
    """``raw`` without the file's form of a mesh quantity that ``overrides`` sets in the other form.

    ``{"plant.mesh_frequency": 300}`` over a file with ``mesh_stiffness``
    replaces the stiffness (the override wins) instead of being rejected as
    both forms; both forms in the file, or both in the overrides, are still
    an error. Returns ``raw`` itself when nothing is dropped, else a copy.
    """
    plant = raw.get("plant") if isinstance(raw, dict) else None
    if not overrides or not isinstance(plant, dict):
        return raw
    named = {k.strip() for k in overrides if isinstance(k, str)}
    setting = {k.strip() for k, v in overrides.items() if isinstance(k, str) and v is not None}
    drop = set()
    for a, b in MESH_FORMS:
        for mine, other in ((a, b), (b, a)):
            if f"plant.{mine}" in setting and f"plant.{other}" not in named and other in plant:
                drop.add(other)
    if not drop:
        return raw
    return {**raw, "plant": {k: v for k, v in plant.items() if k not in drop}}
