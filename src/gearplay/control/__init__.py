"""Controllers: one module per controller kind, and the registry that names them.

* :mod:`gearplay.control.registry` -- ``CONTROLLERS``: kind name -> spec
  (design keys, pack function, kernels, describe()), :func:`register`;
* :mod:`gearplay.control.spec` -- :class:`ControllerSpec`, :class:`DesignKey`
  (what a controller is, and the kernel signatures);
* :mod:`gearplay.control.packing` -- ``pack_controller(scenario) -> (C, CS)``
  and the :class:`~gearplay.control.packing.Controller` protocol of
  plain-Python controllers;
* :mod:`.paper_smc` (the paper's section 4), :mod:`.hybrid_smc` (the working
  controller, docs/hybrid-smc.md), :mod:`.pid` (cascade baseline),
  :mod:`.keeper`, :mod:`.open_loop`, :mod:`.gains` (eqs 27/38).

The public names for a controller of one's own (examples/04_user_controller.py):
``ControllerSpec``, ``DesignKey``, ``register``, ``kernel`` (the decorator of
its numba kernels) and the layout :data:`gearplay.layout.CL` with its header
slots. They are loaded on first access: importing this package loads no
numba (the scenario loader reads the design keys through it).
"""

from __future__ import annotations

__all__ = ["ControllerSpec", "DesignKey", "register", "kernel", "kind_names", "spec_of"]

_WHERE = {"ControllerSpec": "gearplay.control.spec", "DesignKey": "gearplay.control.spec",
          "register": "gearplay.control.registry", "kind_names": "gearplay.control.registry",
          "spec_of": "gearplay.control.registry"}


def __getattr__(name):
    if name == "kernel":
        from gearplay._jit import njit

        return njit
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'gearplay.control' has no attribute {name!r}")
