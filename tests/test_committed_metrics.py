"""Every metric of a fixed set of runs equals its committed value, bit for bit.

The cases and the generator are ``benchmarks/make_committed_metrics.py``; the
values were computed before the restructure of issue 10 (commit 3639d46) and
must not move under a change that should not change results. JSON keeps every
float exactly (shortest repr round-trips), so the comparison is ``==`` for the
compiled engines. The scipy reference engine's case is compared to 1e-12
relative: its arithmetic goes through numpy / scipy kernels whose rounding
depends on the CPU they dispatch to (an AMD EPYC and an Intel Xeon differ in the
last digit).
"""

from __future__ import annotations

import json
import os

import pytest
from conftest import load_benchmark

HERE = os.path.dirname(os.path.abspath(__file__))
gen = load_benchmark("make_committed_metrics")

with open(os.path.join(HERE, "data", "committed_metrics.json")) as _f:
    COMMITTED = json.load(_f)


def test_the_committed_file_covers_every_case():
    assert sorted(COMMITTED) == sorted(case for case, _, _ in gen.CASES)


def _diff(a, b, path="", rtol=0.0):
    """Paths where two JSON trees differ (numbers: by more than ``rtol`` relative)."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{path}.{k}: missing on one side" for k in sorted(set(a) ^ set(b))]
        for k in sorted(set(a) & set(b)):
            out += _diff(a[k], b[k], f"{path}.{k}", rtol)
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} vs {len(b)} items"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += _diff(x, y, f"{path}[{i}]", rtol)
        return out
    if rtol and isinstance(a, float) and isinstance(b, float) and abs(a - b) <= rtol * max(abs(a), abs(b)):
        return []
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


@pytest.mark.parametrize("case,name,overrides", gen.CASES, ids=[c for c, _, _ in gen.CASES])
def test_metrics_are_the_committed_ones(case, name, overrides):
    got = json.loads(json.dumps(gen.compute(name, overrides)))
    rtol = 1e-12 if overrides.get("simulation.engine") == "reference" else 0.0  # CPU-dependent numpy / scipy
    diff = _diff(COMMITTED[case], got, rtol=rtol)
    assert not diff, f"{case}: {len(diff)} differences, e.g. " + "; ".join(diff[:5])
