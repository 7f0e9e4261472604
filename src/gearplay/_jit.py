"""The one place that decides whether numba compiles the hot loop.

Set ``GEARPLAY_NOJIT=1`` to run every kernel as plain Python (slow, but
debuggable, and a check that the kernels are ordinary Python).
"""

import os

if os.environ.get("GEARPLAY_NOJIT", "") not in ("", "0"):

    def njit(*args, **kwargs):
        if len(args) == 1 and callable(args[0]) and not kwargs:
            return args[0]
        return lambda f: f

    def prange(*a):
        return range(*a)

    JIT = False
else:
    from numba import njit as _njit, prange  # noqa: F401

    def njit(*args, **kwargs):
        kwargs.setdefault("cache", True)
        kwargs.setdefault("nogil", True)
        if len(args) == 1 and callable(args[0]):
            return _njit(**kwargs)(args[0])
        return _njit(*args, **kwargs)

    JIT = True
