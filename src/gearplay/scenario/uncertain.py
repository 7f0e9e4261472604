"""``[uncertainty]``: the distributions of a study, checked against the physical ranges of the schema.

Two forms, both describing the *true* system (the controller keeps its model):

* ``[uncertainty.rel]``: plant field -> relative half-width in [0, 1):
  uniform in value * (1 +/- rel); ``box = "<name>"`` fills it from
  :data:`~gearplay.scenario.schema.NAMED_BOXES` (``"paper-table4"``: the
  paper's Table 4 box), explicit ``rel`` entries winning;
* ``[uncertainty.<section>.<field>]`` for any float field of a true-system
  section (:func:`~gearplay.scenario.schema.uncertain_fields`: ``[plant]``,
  ``[disturbance]``, and every later section the schema declares):
  ``dist = "uniform"`` with ``rel`` or ``low`` and ``high``, or
  ``dist = "normal"`` with ``std`` (mean: the scenario's value), truncated to
  the optional ``low`` / ``high`` and always to the field's physical range.

A distribution whose support leaves the physical range (the same ``ge`` /
``le`` the schema checks a file with) is refused with one line naming it.
Pure Python (the scenario layer stays import-light); the sampling is in
:mod:`gearplay.studies.uncertainty`.
"""

from __future__ import annotations

import math

from gearplay.model.config import Distribution
from gearplay.scenario.errors import ScenarioError
from gearplay.scenario.schema import NAMED_BOXES, UNCERTAIN_FIELDS, UNCERTAIN_SECTIONS, uncertain_fields
from gearplay.textio import fmt_num

__all__ = ["build_distributions", "support", "box_bounds", "range_text", "inside", "NORMAL_BOX_SIGMAS"]

#: The box of a normal distribution (corners, sweeps of the box, Sobol', worst case): mean +/- this many
#: standard deviations, cut to its truncation bounds.
NORMAL_BOX_SIGMAS = 3.0


def range_text(rng: dict) -> str:
    """``{"ge": 0, "le": 1}`` -> ``[0, 1]`` (``(`` / ``)`` for strict bounds, +/-inf when absent)."""
    lo = rng.get("ge", rng.get("gt", -math.inf))
    hi = rng.get("le", rng.get("lt", math.inf))
    return f"{'(' if 'gt' in rng else '['}{fmt_num(lo)}, {fmt_num(hi)}{')' if 'lt' in rng else ']'}"


def inside(x: float, rng: dict) -> bool:
    """Whether ``x`` satisfies the schema range ``rng``."""
    return (x >= rng.get("ge", -math.inf) and x > rng.get("gt", -math.inf)
            and x <= rng.get("le", math.inf) and x < rng.get("lt", math.inf))


def support(d: Distribution, value) -> tuple[float, float]:
    """(lo, hi): the values distribution ``d`` can take around the scenario's ``value``.

    uniform rel: value * (1 -/+ rel); uniform absolute: (low, high); normal:
    (low, high) cut to the field's physical range (+/-inf where neither bounds it).
    """
    if d.dist == "uniform":
        if d.rel is not None:
            a, b = value * (1.0 - d.rel), value * (1.0 + d.rel)
            return (min(a, b), max(a, b))
        return (d.low, d.high)
    rng = uncertain_fields().get(d.key, {})
    lo = max(d.low if d.low is not None else -math.inf, rng.get("ge", rng.get("gt", -math.inf)))
    hi = min(d.high if d.high is not None else math.inf, rng.get("le", rng.get("lt", math.inf)))
    return (lo, hi)


def box_bounds(d: Distribution, value) -> tuple[float, float]:
    """The finite box of ``d`` (corners, Sobol', worst case): its support, a normal one cut to mean +/- 3 std."""
    lo, hi = support(d, value)
    if d.dist == "normal":
        lo = max(lo, value - NORMAL_BOX_SIGMAS * d.std)
        hi = min(hi, value + NORMAL_BOX_SIGMAS * d.std)
    return (lo, hi)


def _check_form(loc: str, d: Distribution, value) -> None:
    if d.dist == "uniform":
        if d.std is not None:
            raise ScenarioError(f"{loc}.std: only a normal distribution has a standard deviation (use rel, or low and high)")
        absolute = d.low is not None or d.high is not None
        if d.rel is not None and absolute:
            raise ScenarioError(f"{loc}: give rel or low and high, not both")
        if d.rel is None and not (d.low is not None and d.high is not None):
            raise ScenarioError(f"{loc}: a uniform distribution needs rel, or both low and high")
        if absolute and not d.low <= d.high:
            raise ScenarioError(f"{loc}: low must be <= high (got low = {fmt_num(d.low)}, high = {fmt_num(d.high)})")
    else:
        if d.std is None:
            raise ScenarioError(f"{loc}: a normal distribution needs std (its standard deviation)")
        if d.rel is not None:
            raise ScenarioError(f"{loc}.rel: only a uniform distribution has rel (a normal one has std)")
        if d.low is not None and d.high is not None and not d.low < d.high:
            raise ScenarioError(f"{loc}: low must be < high (got low = {fmt_num(d.low)}, high = {fmt_num(d.high)})")
    if value is None and (d.rel is not None or d.dist == "normal"):
        raise ScenarioError(f"{loc}: {d.key} is not set in the scenario, so it has no value to vary around (use low and high)")


def _check_physical(loc: str, d: Distribution, value) -> None:
    """The support must stay inside the physical range the schema declares for the field."""
    rng = uncertain_fields().get(d.key, {})
    if d.dist == "uniform":
        lo, hi = support(d, value)
        what = (f"uniform {fmt_num(value)} * (1 +/- {fmt_num(d.rel)}) = [{fmt_num(lo)}, {fmt_num(hi)}]" if d.rel is not None
                else f"uniform [{fmt_num(lo)}, {fmt_num(hi)}]")
        if not (inside(lo, rng) and inside(hi, rng)):
            raise ScenarioError(f"{loc}: {what} leaves the physical range {range_text(rng)} of {d.key}")
        return
    for name in ("low", "high"):
        b = getattr(d, name)
        if b is not None and not inside(b, rng):
            raise ScenarioError(f"{loc}.{name}: {fmt_num(b)} leaves the physical range {range_text(rng)} of {d.key}")
    lo, hi = support(d, value)
    if not lo < hi:
        raise ScenarioError(f"{loc}: the truncated normal has no room: [{fmt_num(lo)}, {fmt_num(hi)}] inside {range_text(rng)}")


def build_distributions(u, sections: dict) -> tuple[tuple, tuple]:
    """(rel, dists) of a validated ``UncertaintyModel`` ``u``, checked against the scenario's values.

    Parameters
    ----------
    u : UncertaintyModel
        The validated ``[uncertainty]`` table.
    sections : dict
        ``{section: dataclass}`` of the built scenario (the values the
        distributions vary around).

    Returns
    -------
    (rel, dists)
        ``rel``: sorted ((plant field, rel), ...) (the named box filled in);
        ``dists``: :class:`~gearplay.model.config.Distribution` entries sorted by key.

    Raises
    ------
    ScenarioError
        An unknown field, a field given twice, an incomplete distribution,
        or a support outside the field's physical range.
    """
    rel = dict(NAMED_BOXES[u.box]) if u.box is not None else {}
    rel.update(u.rel)
    for key, r in rel.items():
        if key not in UNCERTAIN_FIELDS:
            raise ScenarioError(f"uncertainty.rel.{key}: not a numeric plant field (allowed: {', '.join(UNCERTAIN_FIELDS)})")
        d = Distribution(f"plant.{key}", "uniform", rel=float(r))
        _check_physical(f"uncertainty.rel.{key}", d, getattr(sections["plant"], key))
    known = uncertain_fields()
    dists = []
    for sec in UNCERTAIN_SECTIONS:
        for name, m in (getattr(u, sec, None) or {}).items():
            key = f"{sec}.{name}"
            loc = f"uncertainty.{key}"
            if key not in known:
                allowed = ", ".join(k.split(".", 1)[1] for k in known if k.startswith(sec + "."))
                raise ScenarioError(f"{loc}: not a numeric field of [{sec}] (allowed: {allowed})")
            if sec == "plant" and name in rel:
                raise ScenarioError(f"{loc}: plant.{name} is also in [uncertainty.rel] (give one distribution per field)")
            d = Distribution(key, m.dist, rel=m.rel, low=m.low, high=m.high, std=m.std)
            value = getattr(sections[sec], name)
            _check_form(loc, d, value)
            _check_physical(loc, d, value)
            dists.append(d)
    return tuple(sorted(rel.items())), tuple(sorted(dists, key=lambda d: d.key))
