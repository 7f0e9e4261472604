"""gearplay.sim.codegen: the copies a loop is built from are named after what they were built for."""

from __future__ import annotations

import pytest

from gearplay._jit import JIT
from gearplay.control.registry import spec_of
from gearplay.model.contact import CONTACTS
from gearplay.sim.codegen import _subs_tag, contact_bundle, estimator_kernel, kernel_clones, spec_kernels
from gearplay.sim.driver import _driver_core


def _copies(kind):
    bundle = contact_bundle(CONTACTS["rigid"])
    memo: dict = {}
    spec = spec_of(kind)
    subs = {**spec_kernels(spec, memo), **estimator_kernel(spec, memo), **bundle}
    return subs, kernel_clones(_driver_core, memo, subs=subs)


@pytest.mark.skipif(not JIT, reason="names of numba copies")
def test_copies_for_different_controllers_have_different_names():
    # numba names a symbol after the function's qualified name and a per-process counter: two copies of one
    # function for two controllers under one name could meet in a process that loads one loop from the disk
    # cache and compiles the other (numba issues 5128, 10486)
    sa, a = _copies("pid")
    sb, b = _copies("none")
    assert _subs_tag(sa) != _subs_tag(sb) and _subs_tag(sa) == _subs_tag(dict(sa))
    own = [n for n in a if a[n].py_func.__qualname__.endswith("_s" + _subs_tag(sa))]
    assert own  # the copies that reach the controller's kernels carry the tag of their substitutions
    for n in own:
        assert a[n].py_func.__qualname__ != b[n].py_func.__qualname__
    shared = [n for n in a if n not in own and n in b and not n.startswith(("_k_", "_c_", "_p_"))]
    assert shared and all(a[n] is b[n] for n in shared)  # a copy that reaches none of them is one per process
