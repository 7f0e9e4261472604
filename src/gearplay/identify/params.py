"""The grey-box model's parameters: which ones a fit estimates, their units, and the plant they make.

The model is gearplay's hybrid plant (:mod:`gearplay.model.realistic`, docs/realistic-plant.md) with
the dead zone 2 beta, the inertias and viscous dampings, Coulomb friction with sticking on each body
(breakaway = Coulomb unless ``plant.motor_static`` / ``plant.load_static`` is pinned with ``--fix``:
a fit of the breakaway excess as well proved ill-conditioned -- its sensitivity vanishes where the
excess does) and either rigid teeth
(``contact = "rigid"``, plastic impacts unless ``plant.restitution`` is pinned) or an elastic mesh on
the load side (k, c). Besides the plant:

* ``gear_ratio`` is estimated when the log has a load encoder and the ratio is not pinned;
* ``load_offset`` [rad, load side] is the load encoder's zero: the reading is theta_l + o_l.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ParamInfo", "PARAMS", "fitted_keys", "plant_from", "FIXABLE"]


@dataclass(frozen=True)
class ParamInfo:
    """One model parameter: its key (``plant.<key>``; ``load_offset`` is not a plant key), unit, symbol,
    whether it must be > 0 (else >= 0, or free for the offset)."""

    key: str
    unit: str
    symbol: str
    positive: bool = False
    free_sign: bool = False


PARAMS = {p.key: p for p in (
    ParamInfo("backlash", "rad", "beta", positive=True),
    ParamInfo("motor_inertia", "kg m^2", "J_m", positive=True),
    ParamInfo("load_inertia", "kg m^2", "J_l", positive=True),
    ParamInfo("motor_damping", "N m s/rad", "B_m"),
    ParamInfo("load_damping", "N m s/rad", "B_l"),
    ParamInfo("motor_coulomb", "N m", "F_c,m"),
    ParamInfo("load_coulomb", "N m", "F_c,l"),
    ParamInfo("mesh_stiffness", "N m/rad", "k", positive=True),
    ParamInfo("mesh_damping", "N m s/rad", "c"),
    ParamInfo("gear_ratio", "-", "N", positive=True),
    ParamInfo("load_offset", "rad", "o_l", free_sign=True),
)}

#: ``--fix`` keys: the fitted ones and the plant keys the model holds fixed otherwise
FIXABLE = tuple(f"plant.{k}" for k in PARAMS if k != "load_offset") + (
    "plant.restitution", "plant.motor_static", "plant.load_static", "plant.stick_velocity")


def fitted_keys(model: str, friction: bool, has_load: bool, fixed: dict) -> tuple:
    """The keys a fit estimates, in :data:`PARAMS` order.

    Parameters
    ----------
    model : ``"rigid"`` | ``"elastic"``
    friction : bool
        Estimate the Coulomb levels (else they are 0 unless pinned).
    has_load : bool
        The log has a load encoder (the gear ratio and the encoder offset can be estimated).
    fixed : dict
        ``{plant key: value}`` pinned by ``--fix`` (keys without the ``plant.`` prefix).
    """
    keys = ["backlash", "motor_inertia", "load_inertia", "motor_damping", "load_damping"]
    if friction:
        keys += ["motor_coulomb", "load_coulomb"]
    if model == "elastic":
        keys += ["mesh_stiffness", "mesh_damping"]
    if has_load:
        keys += ["gear_ratio", "load_offset"]
    return tuple(k for k in keys if k not in fixed)


def plant_from(values: dict, model: str, fixed: dict):
    """The :class:`~gearplay.model.params.PlantParams` of ``values`` (fitted and held values).

    Keys absent from both are 0 (dampings, friction) or the model's default. A pinned breakaway level
    ``*_static`` below the Coulomb level is raised to it.
    """
    from gearplay.model.params import PlantParams

    v = {k: float(x) for k, x in values.items() if k != "load_offset"}
    v.update({k: x for k, x in fixed.items() if k != "load_offset"})
    kw = dict(
        motor_inertia=v["motor_inertia"], load_inertia=v["load_inertia"],
        motor_damping=max(0.0, v.get("motor_damping", 0.0)), load_damping=max(0.0, v.get("load_damping", 0.0)),
        gear_ratio=v["gear_ratio"], backlash=v["backlash"], contact=model,
        restitution=float(v.get("restitution", 0.0)),
        motor_coulomb=max(0.0, v.get("motor_coulomb", 0.0)), load_coulomb=max(0.0, v.get("load_coulomb", 0.0)),
    )
    if "stick_velocity" in v:
        kw["stick_velocity"] = float(v["stick_velocity"])
    for side in ("motor", "load"):
        st = v.get(f"{side}_static")
        if st is not None:
            kw[f"{side}_static"] = max(float(st), kw[f"{side}_coulomb"])
    if model == "elastic":
        kw["mesh_stiffness"] = v["mesh_stiffness"]
        kw["mesh_damping"] = max(0.0, v.get("mesh_damping", 0.0))
        kw.pop("restitution")
    return PlantParams(**kw)
