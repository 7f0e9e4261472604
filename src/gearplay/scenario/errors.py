"""The scenario layer's error: :class:`ScenarioError` and its one-line messages.

Every problem with a scenario is reported as one line that starts with the
dotted field it concerns, e.g. ``plant.motor_inertia: must be > 0 (got -0.02)``;
:func:`format_error` turns one pydantic validation error into that line.
"""

from __future__ import annotations

import json
import re
import typing

from pydantic import BaseModel

from gearplay.textio import fmt_num

__all__ = ["ScenarioError", "show", "dotted", "key_text", "format_error", "one_line"]


class ScenarioError(ValueError):
    """An invalid scenario; the message is one line naming the dotted field."""


def show(v) -> str:
    """``repr(v)``, cut to 60 characters (for the ``(got ...)`` part of a message)."""
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def key_text(key) -> str:
    """A key as TOML writes it: bare if it can be (``plant``), else quoted (``""``, ``"a b"``)."""
    key = str(key)
    return key if _BARE.match(key) else json.dumps(key)


def dotted(parts) -> str:
    """A pydantic location as a dotted field name: ``("a", "b", 1)`` -> ``a.b[1]``; a key that is not
    bare is quoted as in TOML (``plant.""``, ``controller.design."a b"``)."""
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + key_text(p)
    return out or "<root>"


def _model_at(root, parts):
    model = root
    for p in parts:
        f = model.model_fields.get(p) if isinstance(p, str) else None
        if f is None:
            return None
        ann = f.annotation
        cands = [ann] + list(typing.get_args(ann))
        nxt = [c for c in cands if isinstance(c, type) and issubclass(c, BaseModel)]
        if not nxt:
            return None
        model = nxt[0]
    return model


_TYPE_WORDS = {
    "float_type": "must be a number",
    "float_parsing": "must be a number",
    "int_type": "must be an integer",
    "int_parsing": "must be an integer",
    "int_from_float": "must be an integer",
    "string_type": "must be a string",
    "bool_type": "must be true or false",
    "list_type": "must be an array",
    "dict_type": "must be a table",
    "model_type": "must be a table",
    "model_attributes_type": "must be a table",
}

# pydantic's bound errors: (operator, context key of the bound)
_BOUND_WORDS = {
    "greater_than": (">", "gt"),
    "greater_than_equal": (">=", "ge"),
    "less_than": ("<", "lt"),
    "less_than_equal": ("<=", "le"),
}


def format_error(err: dict, root: type[BaseModel]) -> str:
    """One pydantic error (an item of ``ValidationError.errors()``) as a message line.

    Parameters
    ----------
    err : dict
        The error: ``loc``, ``type``, ``ctx``, ``input``, ``msg``.
    root : pydantic model class
        The model that was validated (to list the allowed keys of an unknown one).

    Returns
    -------
    str
        ``"<dotted field>: <problem> (got <value>)"``.
    """
    loc = tuple(err.get("loc", ()))
    where = dotted(loc)
    typ = err.get("type", "")
    ctx = err.get("ctx") or {}
    got = f" (got {show(err.get('input'))})" if "input" in err else ""
    if typ == "extra_forbidden":
        model = _model_at(root, loc[:-1])
        allowed = f" (allowed: {', '.join(model.model_fields)})" if model is not None else ""
        return f"{where}: unknown key{allowed}"
    if typ == "missing":
        return f"{where}: required but missing"
    if typ in _TYPE_WORDS:
        return f"{where}: {_TYPE_WORDS[typ]}{got}"
    if typ == "finite_number":
        return f"{where}: must be finite{got}"
    if typ in _BOUND_WORDS:
        op, key = _BOUND_WORDS[typ]
        return f"{where}: must be {op} {fmt_num(ctx.get(key))}{got}"
    if typ == "literal_error":
        return f"{where}: must be one of {ctx.get('expected')}{got}"
    if typ == "value_error":  # a validator's own message, which names the value
        return f"{where}: {str(err.get('msg', 'invalid value')).removeprefix('Value error, ')}"
    return f"{where}: {err.get('msg', 'invalid value')}{got}"


def one_line(s: str) -> str:
    """``s`` with every run of white space (newlines included) made one blank."""
    return " ".join(str(s).split())
