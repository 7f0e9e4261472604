"""Dotted overrides (``plant.backlash=0.05``) applied to raw scenario data.

Overrides are applied to the raw TOML data *before* validation, so an
overridden value is checked exactly like file content.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import asdict
from typing import Any

from gearplay.model.params import paper_table4_bounds
from gearplay.scenario.errors import ScenarioError, show
from gearplay.scenario.schema import BOUNDS_TABLE4

__all__ = ["apply_overrides", "parse_override", "parse_overrides", "expand_bounds_string", "plain"]

_KEY_RE = re.compile(r"^[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*$")


def plain(v):
    """Plain TOML-like Python data: tuples -> lists, numpy scalars/arrays -> Python."""
    if isinstance(v, dict):
        return {k: plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if hasattr(v, "tolist") and not isinstance(v, (str, bytes)):
        return plain(v.tolist())
    return v


def _split_key(key) -> list[str]:
    if not isinstance(key, str) or not _KEY_RE.match(key.strip()):
        raise ScenarioError(f"override {key!r}: not a dotted key like 'plant.backlash'")
    return key.strip().split(".")


def expand_bounds_string(ctrl: dict) -> None:
    """Replace ``bounds = "paper-table4"`` in a raw ``[controller]`` table by the seven values (in place)."""
    b = ctrl.get("bounds")
    if isinstance(b, str):
        if b != BOUNDS_TABLE4:
            raise ScenarioError(
                f"controller.bounds: must be a table of the seven bounds or the string {BOUNDS_TABLE4!r} (got {show(b)})"
            )
        ctrl["bounds"] = asdict(paper_table4_bounds())


def apply_overrides(raw: dict, overrides: dict | None) -> dict:
    """A copy of ``raw`` with dotted-key ``overrides`` applied (None deletes a key).

    Intermediate tables are created as needed; a value set on a dotted key
    replaces what was there (a table value replaces the whole table).
    """
    data = plain(raw)
    if not overrides:
        return data
    for key, value in overrides.items():
        parts = _split_key(key)
        node = data
        for i, p in enumerate(parts[:-1]):
            nxt = node.get(p)
            if nxt is None:
                nxt = node[p] = {}
            elif parts[: i + 1] == ["controller", "bounds"] and isinstance(nxt, str):
                expand_bounds_string(node)
                nxt = node[p]
            if not isinstance(nxt, dict):
                raise ScenarioError(f"{'.'.join(parts[: i + 1])}: is not a table (cannot set {'.'.join(parts)})")
            node = nxt
        if value is None:
            node.pop(parts[-1], None)
        else:
            node[parts[-1]] = plain(value)
    return data


def parse_override(text: str) -> tuple[str, Any]:
    """``"key=value"`` -> ``(key, value)``.

    The value is parsed as a TOML value (``0.05``, ``true``, ``[0, 15]``,
    ``"pid"``), falling back to the plain string (so ``controller.kind=pid``
    works without quotes).
    """
    if not isinstance(text, str) or "=" not in text:
        raise ScenarioError(f"--set {text!r}: expected key=value, e.g. plant.backlash=0.05")
    key, _, value = text.partition("=")
    key = key.strip()
    if not _KEY_RE.match(key):
        raise ScenarioError(f"--set {text!r}: {key!r} is not a dotted key like plant.backlash")
    value = value.strip()
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    return key, parsed


def parse_overrides(items) -> dict:
    """``["k=v", ...]`` (e.g. repeated ``--set``) -> ``{k: v}``; later items win."""
    out: dict = {}
    for text in items or ():
        k, v = parse_override(text)
        out[k] = v
    return out
