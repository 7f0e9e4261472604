"""Controllers: one module per controller kind, and the registry that names them.

* :mod:`gearplay.control.registry` -- ``CONTROLLERS``: kind name -> spec
  (design keys, pack function, kernels, describe());
* :mod:`gearplay.control.packing` -- ``pack_controller(scenario) -> (C, CS)``
  and the :class:`~gearplay.control.packing.Controller` protocol of
  plain-Python controllers;
* :mod:`.paper_smc` (the paper's section 4), :mod:`.hybrid_smc` (the working
  controller, docs/hybrid-smc.md), :mod:`.pid` (cascade baseline),
  :mod:`.gains` (eqs 27/38).

This package's ``__init__`` imports nothing: the scenario loader reads the
design keys without loading numba.
"""
