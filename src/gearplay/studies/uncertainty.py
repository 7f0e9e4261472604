"""Drawing the true system of a study run from the scenario's ``[uncertainty]``.

The distributions (:mod:`gearplay.scenario.uncertain`) are addressed by dotted
key (``"plant.backlash"``, ``"disturbance.amplitude"``), so any numeric field
of a true-system section, present or added later, is drawn the same way.

Draw rule (run i of seed s)
---------------------------
One generator ``numpy.random.default_rng([s, i])``; the distributions in key
order, each consuming one number:

* uniform relative: x = v (1 + rel u), u ~ U(-1, 1) (``rng.uniform(-1, 1)``);
  for ``[uncertainty.rel]`` alone this is bit for bit the rule of the first
  ``gearplay study`` (the plant fields in name order);
* uniform absolute: x = ``rng.uniform(low, high)``;
* normal, truncated to [lo, hi] (its ``low`` / ``high`` and the physical
  range): x = mu + sigma Phi^-1(Phi(a) + w (Phi(b) - Phi(a))), w ~ U(0, 1),
  a = (lo - mu) / sigma, b = (hi - mu) / sigma (inverse CDF; mu the
  scenario's value).

so a draw depends on (seed, run index) only: not on the number of draws, the
workers, the order of execution, a resume or the scheduler. Each draw also
gets its own noise seed ``simulation.seed`` (:func:`run_seed`) for noisy
parts of the model; the controller's model is pinned to the nominal one
(:func:`keep_nominal`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from gearplay.model.config import Distribution
from gearplay.scenario.uncertain import box_bounds, support

__all__ = ["distributions", "draw_values", "apply_values", "keep_nominal", "box", "nominal_value", "run_seed"]


def distributions(scenario) -> tuple:
    """Every distribution of ``scenario.uncertainty`` (``rel`` entries as uniform ``plant.*`` ones), sorted by key."""
    u = scenario.uncertainty
    out = [Distribution(f"plant.{name}", "uniform", rel=float(r)) for name, r in u.rel]
    out += list(u.dists)
    return tuple(sorted(out, key=lambda d: d.key))


def nominal_value(scenario, key: str):
    """The scenario's value of the dotted ``key`` (``"plant.backlash"``)."""
    sec, name = key.split(".", 1)
    return getattr(getattr(scenario, sec), name)


def _truncated_normal(mu: float, sigma: float, lo: float, hi: float, w: float) -> float:
    """The w-quantile (w in [0, 1)) of N(mu, sigma^2) truncated to [lo, hi] (inverse CDF)."""
    from scipy.special import ndtr, ndtri

    a = ndtr((lo - mu) / sigma) if math.isfinite(lo) else 0.0
    b = ndtr((hi - mu) / sigma) if math.isfinite(hi) else 1.0
    p = a + w * (b - a)
    x = mu + sigma * float(ndtri(p)) if 0.0 < p < 1.0 else (lo if p <= 0.0 else hi)
    return min(max(x, lo), hi)


def draw_values(scenario, dists, seed: int, index: int) -> dict:
    """{key: value} of run ``index``: the module's draw rule over ``dists`` (from :func:`distributions`)."""
    rng = np.random.default_rng([seed, index])
    out = {}
    for d in dists:  # key order (distributions() sorts them)
        v = nominal_value(scenario, d.key)
        if d.dist == "uniform" and d.rel is not None:
            out[d.key] = v * (1.0 + d.rel * rng.uniform(-1.0, 1.0))
        elif d.dist == "uniform":
            out[d.key] = float(rng.uniform(d.low, d.high))
        else:
            lo, hi = support(d, v)
            out[d.key] = _truncated_normal(float(v), float(d.std), lo, hi, float(rng.random()))
    return out


def run_seed(seed: int, index: int) -> int:
    """The noise seed of run ``index``: ``default_rng([seed, index, 1]).integers(2**63 - 1)``."""
    return int(np.random.default_rng([seed, index, 1]).integers(0, 2**63 - 1))


def keep_nominal(scenario):
    """The scenario with the controller's model pinned to its un-perturbed nominal model."""
    return replace(scenario, controller=replace(scenario.controller, nominal=scenario.nominal))


def apply_values(base, values: dict, seed=None):
    """``base`` with the dotted fields of ``values`` set (each section rebuilt and validated).

    Raises ValueError (from the section's own checks) for an invalid value.
    ``seed`` (optional) becomes ``simulation.seed``.
    """
    by_section: dict = {}
    for key, v in values.items():
        sec, name = key.split(".", 1)
        by_section.setdefault(sec, {})[name] = v
    changes = {sec: replace(getattr(base, sec), **ch) for sec, ch in by_section.items()}
    if seed is not None:
        changes["simulation"] = replace(changes.get("simulation", base.simulation), seed=seed)
    return replace(base, **changes)


def box(scenario) -> list:
    """[(key, lo, hi)] of the scenario's distributions: the box of corners, Sobol' and the worst case.

    Uniform: its bounds; normal: mean +/- 3 std cut to its truncation and the physical range.
    """
    return [(d.key, *map(float, box_bounds(d, nominal_value(scenario, d.key)))) for d in distributions(scenario)]
