"""Contact models: the registry ``CONTACTS``, name -> :class:`ContactModel`.

A contact model is one module exporting a *mode table* (numba functions with the signatures of
:mod:`gearplay.model.contact.rigid`): its linear modes (``N_LM``, ``linear_mode``,
``mode_matrix``, ``forcing``, ``accelerations``, ``project``), its event functions
(``active_events``, ``event_g``: each g an upward crossing of zero, with a rounding guard;
``located_g``: the unguarded function that places an event, or NaN) and its resets (``reset``,
``initial``, ``sample_start``), and optionally an a-priori no-event bound for the fast path
(``bound_consts``, ``no_event``; return False to let the driver check the event functions, at about
100 ns per sample more; :mod:`gearplay.model.modes` has the free bodies' and the gap's pieces of such a
bound; ``tests/apps/test_bench.py`` checks the built-in models' bounds against the exact solution).
The engines compile one copy of their loops per contact model (:mod:`gearplay.sim.codegen`).

Adding a model is its module plus one line below (or, outside the package,
:func:`register_contact`); ``plant.contact = "<name>"`` then selects it. The modules are imported
when a loop is built, so the scenario loader reads the names without numba.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["ContactModel", "CONTACTS", "register_contact", "contact_of", "uses_mesh", "TABLE", "MESH_PARAMS"]

#: The [plant] keys of a compliant mesh (load side); a contact model that reads them lists them in ``keys``.
MESH_PARAMS = ("mesh_stiffness", "mesh_damping")

#: The functions (and the constant ``N_LM``) a contact model's module exports.
TABLE = ("linear_mode", "mode_matrix", "forcing", "accelerations", "project", "active_events", "event_g", "located_g",
         "reset", "initial", "sample_start", "bound_consts", "no_event")


@dataclass(frozen=True)
class ContactModel:
    """A contact model: its name (``plant.contact``), the module of its mode table, the plant keys it uses.

    Parameters
    ----------
    name : str
    module : str
        Dotted module name exporting :data:`TABLE` and ``N_LM``.
    keys : tuple of str
        ``[plant]`` keys beyond the six physical ones and friction that the model reads
        (``mesh_stiffness``, ``mesh_damping``); with another model they must be 0.
    doc : str
    """

    name: str
    module: str
    keys: tuple = ()
    doc: str = ""

    def table(self):
        """The module of the mode table (imported on first use)."""
        return importlib.import_module(self.module)

    @property
    def slug(self) -> str:
        return "".join(ch if ch.isalnum() else "_" for ch in self.name)


CONTACTS: dict[str, ContactModel] = {m.name: m for m in (
    ContactModel("rigid", "gearplay.model.contact.rigid", doc="teeth cannot pull; re-contact is an impact"),
    ContactModel("paper", "gearplay.model.contact.paper", doc="the mode rule of the paper's section 3.3"),
    ContactModel("elastic", "gearplay.model.contact.elastic", keys=("mesh_stiffness", "mesh_damping"),
                 doc="a compliant mesh that never pulls (docs/realistic-plant.md)"),
)}

BUILTIN = tuple(CONTACTS)


def register_contact(model: ContactModel) -> ContactModel:
    """Make ``model`` selectable as ``plant.contact = model.name`` (a user's model; its loops are compiled
    once per process and cached on disk like the built-ins')."""
    if not isinstance(model, ContactModel):
        raise TypeError(f"register_contact: expected a ContactModel, got {type(model).__name__}")
    if model.name in BUILTIN:
        raise ValueError(f"plant.contact: {model.name!r} is a built-in contact model")
    CONTACTS[model.name] = model
    return model


def uses_mesh(name: str) -> bool:
    """True if contact model ``name`` reads the mesh keys (they must then be given; else they must be 0)."""
    m = CONTACTS.get(name)
    return m is not None and "mesh_stiffness" in m.keys


def contact_of(name: str) -> ContactModel:
    """The model of ``plant.contact = name``; ValueError naming the field if unknown."""
    try:
        return CONTACTS[name]
    except KeyError:
        raise ValueError(f"plant.contact: unknown {name!r} (known: {', '.join(CONTACTS)})") from None
