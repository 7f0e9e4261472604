"""The one place that decides whether (and how) numba compiles the kernels.

Set ``GEARPLAY_NOJIT=1`` to run every kernel as plain Python (slow, but
debuggable, and a check that the kernels are ordinary Python).

Cache names carry a hash of the package's sources
-------------------------------------------------
numba's on-disk cache (``cache=True``) checks only the time stamp of the file
a function is defined in. A kernel that calls a function of another module
(``law`` -> ``paper_law`` -> ``load_reference`` -> ``sincos``) would be
loaded from the cache, with the old callee compiled into it, after an edit of
the callee's file alone -- or after an upgrade of gearplay that changed only
that file (pip leaves numba's cache files behind). So every cached function
is cached under ``<qualname>_<TAG>``, ``TAG`` a hash of the package's
kernel sources (the files that import this module): any change of them
gives new cache entries. Entries of
other tags are removed by :func:`prune_stale_caches` once they are an hour
old (another process may still be loading them).
"""

import hashlib
import os
import re
import time

import numpy as np

_PKG_DIR = os.path.dirname(os.path.abspath(__file__))
STALE_CACHE_AGE = 3600.0  # [s] cache files of other source tags older than this are removed


def _source_tag() -> str:
    """Short hash of the package's kernel sources (path and contents).

    A kernel source is a ``.py`` file that imports this module (every numba
    function of the package is compiled through :func:`njit`, so only those
    files can contribute compiled code), plus ``layout.py`` and every module
    that allocates slots (``CL.block`` / ``CSL.block``, e.g.
    ``control/hybrid_slots.py``), whose slot numbers the kernels compile in as
    constants; editing the CLI or the report does not recompile the engines.
    """
    h = hashlib.sha1()
    for dirpath, dirnames, filenames in os.walk(_PKG_DIR):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        for name in sorted(filenames):
            if name.endswith(".py"):
                path = os.path.join(dirpath, name)
                with open(path, "rb") as fh:
                    text = fh.read()
                # kernel sources, and the layouts whose slot numbers they compile in as constants
                # (layout.py and any module that allocates slots: CL.block / CSL.block)
                slots = b"CL.block(" in text or b"CSL.block(" in text
                if b"_jit import" not in text and not slots and os.path.relpath(path, _PKG_DIR) != "layout.py":
                    continue
                h.update(os.path.relpath(path, _PKG_DIR).encode() + b"\0" + text)
    return h.hexdigest()[:12]


_CACHE_DIRS: set = set()

# Constants passed to a numba function are typed as literals (Literal[int](0)), and numba
# compiles the callee once for the literal types before unifying them with int64: one
# wasted compile per literal argument pattern (25 of the 147 compiles of both loops).
# Kernels write ``_i64(0)`` / ``_bool(False)`` where a constant is passed on (a call, typed
# int64 / bool; a numpy scalar *global* would make the function uncachable).
_i64 = np.int64
_bool = np.bool_

if os.environ.get("GEARPLAY_NOJIT", "") not in ("", "0"):

    def njit(*args, **kwargs):
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda f: f

    def prange(*a):
        return range(*a)

    JIT = False
    TAG = ""

    def typed_without_literals(disp):
        """Without numba: ``disp`` itself."""
        return disp
else:
    from numba import njit as _njit, prange  # noqa: F401
    from numba.core import types as _types

    JIT = True
    TAG = _source_tag()

    def _compile(fn, kwargs):
        if kwargs.get("cache"):
            fn.__qualname__ = f"{fn.__qualname__}_{TAG}"
        disp = _njit(**kwargs)(fn)
        typed_without_literals(disp)
        cache = getattr(disp, "_cache", None)
        path = getattr(cache, "cache_path", None)
        if path:
            _CACHE_DIRS.add(path)
        return disp

    def typed_without_literals(disp):
        """Make the numba function ``disp`` compile for the plain types of literal arguments.

        numba types a constant argument of a call in compiled code as a literal
        (``Literal[int](0)``, ``Literal[bool](True)``) and compiles the callee once per
        constant value; here the call is typed with int64 / bool instead, so one
        compile serves every call. Returns ``disp``.
        """
        plain = disp.get_call_template

        def get_call_template(args, kws):
            return plain(tuple(_types.unliteral(a) for a in args), {k: _types.unliteral(v) for k, v in kws.items()})

        disp.get_call_template = get_call_template
        return disp

    def njit(*args, **kwargs):
        """``numba.njit`` with ``cache=True, nogil=True`` by default and the source tag in the cache name."""
        kwargs.setdefault("cache", True)
        kwargs.setdefault("nogil", True)
        if len(args) == 1 and callable(args[0]):
            return _compile(args[0], kwargs)
        if args:
            return _njit(*args, **kwargs)
        return lambda fn: _compile(fn, kwargs)


_STALE = re.compile(r"^[A-Za-z0-9_]+\.[A-Za-z0-9_.<>]+_([0-9a-f]{12})-\d+\.py\d+\.(?:\d+\.)?nb[ic]$")


def prune_stale_caches(now: float | None = None) -> int:
    """Remove cache files of this package compiled from other versions of its sources.

    Only files named ``<module>.<function>_<tag>-<line>.py<ver>[.<n>].nb[ic]``
    with a tag other than :data:`TAG` and older than :data:`STALE_CACHE_AGE`
    are touched. Returns how many were removed.
    """
    if not JIT:
        return 0
    now = time.time() if now is None else now
    removed = 0
    for cache_dir in sorted(_CACHE_DIRS):
        try:
            names = os.listdir(cache_dir)
        except OSError:
            continue
        for name in names:
            m = _STALE.match(name)
            if m is None or m.group(1) == TAG:
                continue
            path = os.path.join(cache_dir, name)
            try:
                if now - os.path.getmtime(path) > STALE_CACHE_AGE:
                    os.remove(path)
                    removed += 1
            except OSError:
                pass
    return removed


#: functions every copy calls out of line (:func:`out_of_line`; :func:`gearplay.sim.codegen.inline_clone`)
OUT_OF_LINE: set = set()


def out_of_line(fn):
    """Mark the numba function ``fn``: its copies are ordinary calls (still without reference counting),
    never inlined. For a rarely run helper with several call sites (tabulating a mode's Phi, locating
    an event), so that its code is compiled once, not once per call site."""
    OUT_OF_LINE.add(getattr(fn, "py_func", fn))
    return fn
