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
    (tmp_path / "layout.py").write_text("P_N = 4\n")  # slot numbers compiled into the kernels
    t2 = _jit._source_tag()
    assert t2 != t1
    (tmp_path / "layout.py").write_text("P_N = 5\n")
    assert _jit._source_tag() != t2


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_cached_functions_are_named_with_the_tag():
    from gearplay.control.paper_smc import law
    from gearplay.control.registry import CONTROLLERS
    from gearplay.model.contact import CONTACTS
    from gearplay.sim.codegen import contact_bundle
    from gearplay.sim.dopri5 import dopri5_entry
    from gearplay.sim.driver import driver_entry

    assert law.py_func.__qualname__.endswith("_" + _jit.TAG)
    # the copies of the loops: one cache entry per (built-in controller, contact model), the contact model's
    # out-of-line parts one per contact model
    pid, rigid = CONTROLLERS["pid"], CONTACTS["rigid"]
    for entry in (driver_entry(pid, rigid), dopri5_entry(pid, rigid)):
        fn = entry.core
        assert fn.py_func.__qualname__.endswith("_pid_rigid_" + _jit.TAG), fn.py_func.__qualname__
        assert fn._cache.__class__.__name__ != "NullCache"
    assert contact_bundle(CONTACTS["elastic"])["_c_advance"].py_func.__qualname__.endswith("_elastic_" + _jit.TAG)


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_spec_kernels_clone_only_their_controller():
    import numpy as np

    from gearplay.control import paper_smc
    from gearplay.control.hybrid_smc import hybrid_law
    from gearplay.control.registry import CONTROLLERS
    from gearplay.model.config import ControllerConfig, Scenario
    from gearplay.model.params import paper_table2
    from gearplay.sim.codegen import spec_kernels
    from gearplay.sim.packing import packed

    P, D, R, RT, RV, C, CS, x0 = packed(Scenario("k", paper_table2(), ControllerConfig()))
    memo: dict = {}
    ks = spec_kernels(CONTROLLERS["paper-smc"], memo)
    from conftest import log_record, y_record

    from gearplay.layout import LOG_S, LOG_X1D

    y, log, log2 = y_record(x0), log_record(), log_record()
    u = ks["_k_law"](C, CS, 0.0, y, 1, R, RT, RV, log)
    assert np.isfinite(u) and np.isfinite(log[LOG_S])
    # the paper law's copy was made and compiled into the wrapper; no other controller was touched
    assert (paper_smc.paper_law, True) in memo
    assert (hybrid_law, True) not in memo
    # the inlined copy agrees with the module's kernel
    assert paper_smc.law(C, CS, 0.0, y, 1, R, RT, RV, log2) == u
    assert (log2[LOG_S], log2[LOG_X1D]) == (log[LOG_S], log[LOG_X1D])


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_a_user_spec_loop_is_cached_on_disk_under_a_hash_of_its_sources():
    from gearplay.control.spec import ControllerSpec
    from gearplay.control import open_loop
    from gearplay.model.contact import CONTACTS
    from gearplay.sim.codegen import spec_slug
    from gearplay.sim.driver import driver_entry

    spec = ControllerSpec("my-zero", supervise=open_loop.supervise, law=open_loop.law,
                          post_sample=open_loop.post_sample, pack=open_loop.pack)
    loop = driver_entry(spec, CONTACTS["rigid"]).core
    assert type(loop._cache).__name__ != "NullCache"
    slug = spec_slug(spec)  # the name and a hash of the kernels' source files: an edit of the user's file, a new entry
    assert slug.startswith("my_zero_u") and slug in loop.py_func.__qualname__
    assert driver_entry(spec, CONTACTS["rigid"]).core is loop  # built once per spec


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


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_a_pointer_is_called_through_its_address_not_linked_into_the_caller():
    """codegen.Pointer: the caller gets the callee's result and tuple return, but not the callee's code."""
    import numba
    import numpy as np

    from gearplay.sim.codegen import Pointer

    @numba.njit(_nrt=False)
    def walk_like_callee(a, b, k, flag):
        b[0, 1] += a.sum()
        return k + 1, not flag

    @numba.njit(_nrt=False)
    def caller(f, a, b, n):
        k, fl = 0, False
        for _ in range(n):
            k, fl = f(a, b, k, fl)
        return k, fl

    a, b = np.ones(3), np.zeros((2, 2))
    p = Pointer(walk_like_callee)
    f = p.typed(a, b, 0, False)
    assert p.typed(np.zeros(5), np.ones((3, 3)), 7, True) is f  # one compile per argument types
    assert caller(f, a, b, 5) == (5, True) and b[0, 1] == 15.0
    (ll,) = caller.inspect_llvm().values()
    assert "walk_like_callee" not in ll  # a direct call would have linked (and inlined) its body here
    direct = numba.njit(_nrt=False)(caller.py_func)  # the callee passed as a dispatcher: linked in
    assert direct(walk_like_callee, a, b, 1) == (1, True)
    (ll_direct,) = direct.inspect_llvm().values()
    assert "walk_like_callee" in ll_direct


@pytest.mark.skipif(not _jit.JIT, reason="numba disabled")
def test_a_constant_argument_does_not_compile_a_function_again():
    """A literal argument (``f(a, 0)``, ``f(a, -1)``) is typed int64: one compile serves every call.

    numba types an integer constant as ``Literal[int](0)`` and, without
    :func:`gearplay._jit.typed_without_literals`, compiles the callee once per
    constant value and once more for int64 (15 of the 166 compiles of realistic-test1's loop).
    """
    import numba
    import numpy as np

    from gearplay.sim.codegen import inline_clone

    def pick(a, k):
        return a[k] * 2.0

    callee = _jit.typed_without_literals(numba.njit(pick))
    plain_callee = numba.njit(pick)

    def calls(f):
        def caller(a, j):
            return f(a, 0) + f(a, -1) + f(a, j)
        return numba.njit(caller)

    a = np.arange(3.0)
    assert calls(callee)(a, 1) == calls(plain_callee)(a, 1) == 2.0 * (0 + 2 + 1)
    assert [str(s) for s in callee.signatures] == ["(Array(float64, 1, 'C', False, aligned=True), int64)"]
    assert len(plain_callee.signatures) == 3  # what numba does by itself: (0), (-1), int64
    clone = inline_clone(numba.njit(cache=False)(pick))  # the loops' copies are typed the same way
    assert calls(clone)(a, 2) == 2.0 * (0 + 2 + 2) and len(clone.signatures) == 1
