"""docs/scenario.md lists every scenario key with the range the schema and the designs enforce."""

from __future__ import annotations

import os
import re

import pytest

from gearplay.control.registry import design_keys

DESIGN_KEYS = design_keys()
from gearplay.control.registry import design_ranges
from gearplay.scenario.schema import field_ranges
from gearplay.textio import fmt_num

DESIGN_RANGES = design_ranges()

DOC = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "scenario.md")
ROWS = {}
for line in open(DOC, encoding="utf-8"):
    m = re.match(r"^\| `([^`]+)` \|(.*)\|\s*$", line)
    if m:
        ROWS[m.group(1)] = [c.strip() for c in m.group(2).split("|")]


def _text(lo, lo_open, hi, hi_open) -> str:
    return f"{'(' if lo_open else '['}{fmt_num(lo)}, {fmt_num(hi)}{')' if hi_open else ']'}"


@pytest.mark.parametrize("key, rng", sorted(field_ranges().items()))
def test_schema_range_documented(key, rng):
    assert key in ROWS, f"{key} missing from docs/scenario.md"
    lo, lo_open = (rng["ge"], False) if "ge" in rng else (rng["gt"], True)
    hi, hi_open = (rng["le"], False) if "le" in rng else (rng["lt"], True)
    assert ROWS[key][-1].startswith(_text(lo, lo_open, hi, hi_open)), (key, ROWS[key])


@pytest.mark.parametrize("key", sorted({k for v in DESIGN_KEYS.values() for k in v}))
def test_design_key_documented(key):
    row = ROWS.get(f"controller.design.{key}")
    assert row is not None, f"controller.design.{key} missing from docs/scenario.md"
    if key in DESIGN_RANGES:
        lo, hi, lo_open = DESIGN_RANGES[key]
        assert row[-1].startswith(_text(lo, lo_open, hi, False)), (key, row)
    kinds = {k for k, v in DESIGN_KEYS.items() if key in v}
    assert {k.strip() for k in row[0].split(",")} == kinds, (key, row)
