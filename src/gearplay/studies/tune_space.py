"""What ``gearplay tune`` searches: the design keys of a controller kind and their search ranges.

Range rule (docs/tuning.md)
---------------------------
For each tuned key, in this order:

1. ``--keys name:LO:HI``: that range (inside the key's declared range);
2. a key with a range hint of its own (``backlash_compensation``: [0, 2 beta], beta the nominal
   backlash; the declared [0, 10] rad is no search range);
3. the declared range ``DesignKey.lo .. hi`` when it is bounded and not huge;
4. a huge or unbounded declared range (hi / lo > 1e4, or lo = 0 and hi > 1e3 x the default, or
   lo = 0 and no default):
   d / 10 .. 10 d around the value ``d`` the design uses for this scenario (the scenario's own
   ``[controller.design]`` value, the registry default, or what the design derives: pid's
   ``speed_bandwidth`` from :func:`gearplay.control.pid.design_pid`, ``speed_filter`` f_s / 20,
   hybrid-smc's from :func:`gearplay.control.hybrid_design.design_hybrid`), cut to the declared
   range. Without such a value the key needs ``--keys name:LO:HI`` (the default set leaves it out).

A range with lo > 0 and hi / lo >= 10 (a decade or more) is searched in log scale, any other
linearly. The optimiser works on u in [0, 1]^D: x = lo (hi / lo)^u (log) or lo + u (hi - lo).
An open lower bound (``lo_open``) is moved 1 % of the way to the default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

from gearplay.studies.plans import PlanError
from gearplay.textio import fmt_num

__all__ = ["TuneKey", "tune_keys", "derived_value", "design_scenario", "DESIGN_PREFIX"]

#: Column prefix of a design key in the journal and tune.json (a dotted scenario key).
DESIGN_PREFIX = "controller.design."
#: A declared range wider than this ratio (hi / lo) is huge: searched around the design's value instead.
HUGE_RATIO = 1e4


@dataclass(frozen=True)
class TuneKey:
    """One tuned design key: its search range and scale, and the untuned design's value."""

    name: str
    lo: float
    hi: float
    log: bool
    untuned: Optional[float]
    integer: bool = False
    origin: str = "declared"

    @property
    def column(self) -> str:
        return DESIGN_PREFIX + self.name

    def value(self, u: float) -> float:
        """The key's value at u in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        x = self.lo * (self.hi / self.lo) ** u if self.log else self.lo + u * (self.hi - self.lo)
        x = min(max(x, self.lo), self.hi)
        return float(round(x)) if self.integer else float(x)

    def position(self, x: Optional[float]) -> float:
        """u of value ``x`` (clipped to the range); the middle for None."""
        if x is None or not math.isfinite(x):
            return 0.5
        x = min(max(float(x), self.lo), self.hi)
        if self.log:
            return math.log(x / self.lo) / math.log(self.hi / self.lo)
        return (x - self.lo) / (self.hi - self.lo)

    def as_dict(self) -> dict:
        return {"key": self.name, "lo": self.lo, "hi": self.hi, "scale": "log" if self.log else "linear",
                "untuned": self.untuned, "range_from": self.origin}


def _design_object(sc):
    """The kind's derived design (a dataclass), or None for a kind without one."""
    kind = sc.controller.kind
    try:
        if kind == "pid":
            from gearplay.control.pid import design_pid

            return design_pid(sc)
        if kind == "hybrid-smc":
            from gearplay.control.hybrid_design import design_hybrid

            return design_hybrid(sc)
    except ValueError:
        return None
    return None


def _keeper(sc, which: int):
    if sc.controller.kind != "keeper":
        return None
    from gearplay.control.keeper import keeper_gains

    return keeper_gains(sc)[which]


#: The defaults the designs derive where no design object holds them (their registry docs say how).
_DERIVED = {
    "speed_filter": lambda sc: sc.controller.sample_rate / 20.0 if sc.controller.sample_rate else None,
    "design_torque": lambda sc: sc.controller.torque_limit,
    "gap_tolerance": lambda sc: 1e-9 * max(1.0, sc.nominal.backlash),
    "coast_tolerance": lambda sc: 0.01 * sc.nominal.backlash / sc.nominal.gear_ratio,
    "position_gain": lambda sc: _keeper(sc, 0),
    "speed_gain": lambda sc: _keeper(sc, 1),
}


def derived_value(sc, key) -> Optional[float]:
    """The value the design uses for ``key`` (a :class:`~gearplay.control.spec.DesignKey`) in ``sc``, or None."""
    v = sc.controller.option(key.name, None)
    if v is None:
        v = key.default
    if v is None and key.name in _DERIVED:
        v = _DERIVED[key.name](sc)
    if v is None:
        v = getattr(_design_object(sc), key.name, None)
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def _hint(sc, name: str):
    if name == "backlash_compensation":
        return 0.0, 2.0 * sc.nominal.backlash
    return None


def _is_huge(lo, hi, d) -> bool:
    if lo is None or hi is None:
        return True
    if lo > 0:
        return hi / lo > HUGE_RATIO
    return d is None or d <= 0 or hi > 1e3 * d


def _auto_range(sc, k, d) -> tuple[float, float, str]:
    hint = _hint(sc, k.name)
    if hint is not None:
        return hint[0], hint[1], "hint"
    if not _is_huge(k.lo, k.hi, d):
        return float(k.lo), float(k.hi), "declared"
    if d is None or d <= 0:
        raise PlanError(f"--keys {k.name}: its declared range [{fmt_num(k.lo)}, {fmt_num(k.hi)}] is no search range and "
                        f"the design has no value to search around; give one: --keys {k.name}:LO:HI")
    lo = d / 10.0 if k.lo is None else max(k.lo, d / 10.0)
    hi = d * 10.0 if k.hi is None else min(k.hi, d * 10.0)
    return lo, hi, "default/10..default*10"


def _explicit(k, text: str, lo_t: str, hi_t: str) -> tuple[float, float]:
    try:
        lo, hi = float(lo_t), float(hi_t)
    except ValueError:
        raise PlanError(f"--keys {text!r}: expected NAME:LO:HI with two numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise PlanError(f"--keys {text!r}: need finite LO < HI")
    for v in (lo, hi):
        try:
            k.check(v)
        except ValueError as exc:
            raise PlanError(f"--keys {text!r}: {exc}") from None
    return lo, hi


def _parse_items(text: Optional[str], spec) -> list[tuple[str, Optional[tuple[str, str]], str]]:
    """(name, (LO, HI) texts or None, item text) of ``--keys``; every numeric key of ``spec`` without it."""
    if text is None:
        return [(k.name, None, k.name) for k in spec.design_keys if k.type in (float, int)]
    items = []
    for item in text.split(","):
        item = item.strip()
        parts = item.split(":")
        if not item or not parts[0] or len(parts) not in (1, 3):
            raise PlanError(f"--keys {text!r}: expected NAME or NAME:LO:HI, comma-separated (e.g. speed_bandwidth:5:200)")
        items.append((parts[0], (parts[1], parts[2]) if len(parts) == 3 else None, item))
    return items


def _lookup(name: str, spec):
    from gearplay.control.registry import CONTROLLERS

    by_name = {k.name: k for k in spec.design_keys}
    if name in by_name:
        k = by_name[name]
        if k.type not in (float, int):
            raise PlanError(f"--keys {name}: not a numeric design key ({k.type.__name__}); only numbers are tuned")
        return k
    other = [s.name for s in CONTROLLERS.values() if any(k.name == name for k in s.design_keys)]
    known = ", ".join(k.name for k in spec.design_keys if k.type in (float, int)) or "none"
    if other:
        raise PlanError(f"--keys {name}: a design key of {', '.join(other)}, not of {spec.name} ({spec.name}'s: {known})")
    raise PlanError(f"--keys {name}: unknown design key of {spec.name} (known: {known})")


def tune_keys(sc, text: Optional[str]) -> tuple:
    """The :class:`TuneKey` s of ``--keys`` (None: every numeric key the registry declares for the kind).

    Raises
    ------
    PlanError
        An unknown key, a key of another kind, a non-numeric key, a bad or out-of-range
        ``NAME:LO:HI``, a key given twice, or a kind without numeric design keys.
    """
    from gearplay.control.registry import spec_of

    spec = spec_of(sc.controller.kind)
    items = _parse_items(text, spec)
    out, seen, skipped = [], set(), []
    for name, rng, item in items:
        k = _lookup(name, spec)
        if name in seen:
            raise PlanError(f"--keys {name}: given twice")
        seen.add(name)
        d = derived_value(sc, k)
        if rng is not None:
            lo, hi = _explicit(k, item, *rng)
            origin = "--keys"
        else:
            try:
                lo, hi, origin = _auto_range(sc, k, d)
            except PlanError:
                if text is not None:
                    raise
                skipped.append(name)  # the default set: a key without a search range is left out
                continue
        if k.lo_open and lo <= k.lo:
            lo = k.lo + 0.01 * ((d if d is not None and d > k.lo else hi) - k.lo)
        if not lo < hi:
            raise PlanError(f"--keys {name}: empty search range [{fmt_num(lo)}, {fmt_num(hi)}]; give one: --keys {name}:LO:HI")
        out.append(TuneKey(name, float(lo), float(hi), lo > 0 and hi / lo >= 10.0, d, k.type is int, origin))
    if not out:
        raise PlanError(f"--keys: {spec.name} has no numeric design key with a search range"
                        + (f" ({', '.join(skipped)}: give NAME:LO:HI)" if skipped else ""))
    return tuple(out)


def design_scenario(sc, values: dict):
    """``sc`` with the design keys ``{name: value}`` set in ``[controller.design]`` (range-checked)."""
    from dataclasses import replace

    from gearplay.control.registry import spec_of

    keys = {k.name: k for k in spec_of(sc.controller.kind).design_keys}
    for name, v in values.items():
        keys[name].check(v)
    opts = dict(sc.controller.options)
    opts.update(values)
    return replace(sc, controller=replace(sc.controller, options=tuple(sorted(opts.items()))))
