"""gearplay._jit: cache names carry the package's source tag; stale cache files are pruned."""

from __future__ import annotations

import os
import time

import pytest

from gearplay import _jit


def test_tag_follows_the_sources(tmp_path, monkeypatch):
    (tmp_path / "a.py").write_text("from ._jit import njit\nx = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("from .._jit import njit\ny = 2\n")
    (tmp_path / "cli.py").write_text("print('no kernels here')\n")
    monkeypatch.setattr(_jit, "_PKG_DIR", str(tmp_path))
    t0 = _jit._source_tag()
    assert len(t0) == 12 and t0 == _jit._source_tag()
    (tmp_path / "cli.py").write_text("print('still no kernels')\n")  # not a kernel source
    assert _jit._source_tag() == t0
    (tmp_path / "sub" / "b.py").write_text("from .._jit import njit\ny = 3\n")  # an edit of a callee's file alone
    t1 = _jit._source_tag()
    assert t1 != t0
    (tmp_path / "notes.txt").write_text("not a source\n")
    assert _jit._source_tag() == t1


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_cached_functions_are_named_with_the_tag():
    from gearplay.sim import continuous
    from gearplay.sim import sampled as engine
    from gearplay.control.kernels import law

    assert law.py_func.__qualname__.endswith("_" + _jit.TAG)
    # the per-kind copies of the loops: one cache entry per controller kind
    for fn in (engine._entry(2), continuous._entry(2)):
        assert fn.py_func.__qualname__.endswith("_k2_" + _jit.TAG), fn.py_func.__qualname__


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_kind_fixed_kernels_compile_only_their_controller():
    import numpy as np

    from gearplay.control import kernels
    from gearplay.control.hybrid_smc import hybrid_law
    from gearplay.control.paper_smc import paper_law
    from gearplay.sim.sampled import inline_clone
    from gearplay.model.params import paper_table2
    from gearplay.model.config import ControllerConfig, Scenario
    from gearplay.sim.packing import packed as _packed

    P, D, R, RT, RV, C, CS, x0 = _packed(Scenario("k", paper_table2(), ControllerConfig()))
    memo: dict = {}
    law_paper = inline_clone(kernels.law, memo, kind=kernels.KIND_CODE["paper-smc"])
    assert law_paper.py_func.__globals__["FIXED_KIND"] == 0 and kernels.FIXED_KIND == -1
    u, s, x1d, x3d = law_paper(C, CS, 0.0, x0, 1, R, RT, RV)
    assert np.isfinite(u)
    # the paper law's copy was compiled, the hybrid law's was not even typed (its branch pruned)
    assert len(memo[(paper_law, True)].signatures) == 1
    assert len(memo[(hybrid_law, True)].signatures) == 0
    # the run-time dispatch (FIXED_KIND = -1) agrees
    assert kernels.law(C, CS, 0.0, x0, 1, R, RT, RV) == (u, s, x1d, x3d)


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_prune_removes_only_old_files_of_other_tags(tmp_path, monkeypatch):
    monkeypatch.setattr(_jit, "_CACHE_DIRS", {str(tmp_path)})
    other = "0123456789ab" if _jit.TAG != "0123456789ab" else "ba9876543210"
    names = {
        f"engine.run_sampled_{other}-795.py311.nbi": True,  # other tag, old: removed
        f"engine._sample_general_{other}-524.py311.2.nbc": True,
        f"engine.run_sampled_{_jit.TAG}-795.py311.nbi": False,  # current tag: kept
        "engine.run_sampled-795.py311.nbi": False,  # not ours to judge (no tag)
        f"notes_{other}.txt": False,
    }
    old = time.time() - 2 * _jit.STALE_CACHE_AGE
    for name in names:
        p = tmp_path / name
        p.write_text("x")
        os.utime(p, (old, old))
    young = tmp_path / f"paper_smc.paper_law_{other}-12.py311.1.nbc"
    young.write_text("x")  # another process may be loading it
    assert _jit.prune_stale_caches() == 2
    for name, gone in names.items():
        assert (tmp_path / name).exists() != gone, name
    assert young.exists()
