"""Dask worker preload: fill (or load) numba's cache before the first study task arrives.

::

    dask worker tcp://HOST:8786 --preload gearplay.studies.dask_preload

runs :func:`gearplay.apps.precompile.warm` for the sampled and continuous
engines of paper-smc and hybrid-smc when the worker starts, so the study's
first runs on that worker do not pay the compile (tens of seconds per loop on
a cold cache, about a second to load a warm one). Set
``GEARPLAY_PRELOAD_KINDS`` (comma-separated controller kinds) to change the
kinds warmed.
"""

from __future__ import annotations

import os

__all__ = ["dask_setup"]


def dask_setup(worker=None) -> None:
    """Dask's preload hook: warm every (engine, kind) pair the studies are likely to use."""
    from gearplay.apps.precompile import warm

    kinds = [k.strip() for k in os.environ.get("GEARPLAY_PRELOAD_KINDS", "paper-smc,hybrid-smc").split(",") if k.strip()]
    for engine in ("sampled", "continuous"):
        for kind in kinds:
            warm(engine, kind)
