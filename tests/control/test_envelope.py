"""The operating envelope of issue 20 (benchmarks/envelope.py): a regression guard.

The sweep itself is the benchmark script; here it runs in full (``-m slow``, about 20 s warm) and
every point where hybrid-smc met every target in the committed ``benchmarks/envelope.json`` must
still meet them. The short corner tests of the default set are in tests/control/test_hybrid_design.py
(20 kHz, a 2^14-count motor encoder, one count of noise) and tests/control/test_hybrid_mesh.py.
"""

from __future__ import annotations

import importlib.util
import json
import os

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
_path = os.path.join(HERE, "..", "..", "benchmarks", "envelope.py")
_spec = importlib.util.spec_from_file_location("envelope", _path)
envelope = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(envelope)


def test_every_axis_has_a_figure_and_the_committed_sweep_covers_it():
    with open(envelope.OUT) as fh:
        data = json.load(fh)
    assert set(data) == set(envelope.AXES)
    for axis, (_, _, points) in envelope.AXES.items():
        assert os.path.exists(os.path.join(envelope.FIG, f"envelope_{axis}.png"))
        for label, _ in envelope.CONTROLLERS:
            assert [r["value"] for r in data[axis][label]] == [v for v, _, _ in points]


@pytest.mark.slow
def test_no_point_that_passed_fails_now():
    with open(envelope.OUT) as fh:
        committed = json.load(fh)
    now = envelope.run(out_path=None)
    regressions = [(axis, old["value"]) for axis in committed
                   for old, new in zip(committed[axis]["hybrid-smc"], now[axis]["hybrid-smc"])
                   if envelope.passes(old) and not envelope.passes(new)]
    assert not regressions, regressions
