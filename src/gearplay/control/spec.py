"""What a controller is to gearplay: a frozen :class:`ControllerSpec`.

A spec names the controller kind, declares its ``[controller.design]`` keys (types, defaults,
units, ranges), the top-level ``[controller]`` keys it reads (``uses``: any other one set to a
non-default value is a one-line error), the signals its law logs (``signals``), and says where its
parts are:

``pack(scenario, C, CS) -> None``
    designs the controller (its own frozen dataclass of derived values is the usual way) and fills
    the kind's block of the packed parameters ``C`` and its initial discrete state ``CS``. The
    header of C (layout :mod:`gearplay.layout`: ``K_KIND``, ``K_LIMIT`` the torque limit [N m],
    ``K_N`` the nominal gear ratio, ``K_BETA`` the nominal half play [rad], ``K_H`` the sample period
    [s]) is filled already, and with ``nominal=True`` the shared block of the nominal model and the
    uncertainty bounds (``K_JM`` ... ``K_CMESH``, :func:`gearplay.control.packing.pack_nominal`).
    Raises ``ValueError("controller.<field>: ...")`` for a plant or setting its design cannot handle.
``supervise(C, CS, t, y) -> cmode``
    which law runs (``CM`` = 0 contact-mode law, ``BM`` = 1 backlash-mode law).
``law(C, CS, t, y, cmode, R, RT, RV, LOG) -> u``
    the torque before the actuator limit [N m]. ``LOG`` is the record of signals to log: the law may
    write ``LOG[LOG_S]`` (the active sliding or error variable, the result's ``sliding`` column),
    ``LOG[LOG_X1D]`` (the motor reference, column ``x1d``) and, from ``LOG_EXTRA`` on, the spec's
    ``signals`` in order (``Result.signals``); slots it leaves alone read 0.
``post_sample(C, CS, t, y, u, cmode) -> None`` or ``post_sample(C, CS, t, y, u, cmode, LOG) -> None``
    the discrete-state update after a sample (integrators, hysteresis, observers), given the applied
    (limited) torque u, and with the seventh argument the record ``LOG`` the sample's own ``law``
    call wrote (a decision of the law that the state must remember: the law itself never writes
    ``CS``, since the engines call it again at output rows). Sampled control only: in continuous
    time CS stays at its initial value, as a right-hand side must hold no hidden state.
``describe(scenario) -> list[str]``
    the design's derived values in a few lines (``gearplay compare``).

``y`` is always the measurement record of layout ``XH_*``: the four states theta_m, omega_m,
theta_l, omega_l (the exact state without ``[sensors]``, the estimator's estimate with them), then
the estimator's contact flank ``XH_MODE``, load-side disturbance ``XH_TL`` and motor-side
disturbance ``XH_DM`` (NaN when nothing estimates them). ``R, RT, RV``: the reference
(:func:`gearplay.model.reference.load_reference`). The load reference x3d of the result is the
scenario's, not the controller's.

The kernels are numba functions (``@gearplay.control.kernel``) with exactly these signatures; the
compiled engines inline them into a loop compiled once per spec and cached on disk (a user's spec
under a hash of its source files). A kernel must not allocate arrays and ``supervise`` must not write
``CS``. Parts are given either as callables or as names in the spec's ``module`` (default attribute
names ``pack``, ``supervise``, ``law``, ``post_sample``, ``describe``), so the registry stays
import-light: the scenario loader reads a spec's design keys without importing numba.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

__all__ = ["DesignKey", "ControllerSpec", "CONTROLLER_KEYS"]

_TYPES = (float, int, bool, str, tuple)

#: The top-level [controller] keys a kind may read (``ControllerSpec.uses``); the ones every kind reads
#: (kind, sample_rate, torque_limit, nominal, design) are not listed.
CONTROLLER_KEYS = ("smoothing", "gamma", "boundary_layer", "lambda_cm", "lambda_bm", "reading", "gains", "bounds",
                   "coeff_rel", "load_torque_max")


@dataclass(frozen=True)
class DesignKey:
    """One ``[controller.design]`` key.

    Parameters
    ----------
    name : str
    type : type
        ``float``, ``int``, ``bool``, ``str`` or ``tuple`` (an array of numbers).
    default : object or None
        The value the design uses when the key is not set (None: derived by the
        design, see ``doc``).
    unit : str
    doc : str
    lo, hi : float, optional
        The physical range of a numeric key (docs/scenario.md); None: unbounded on that side.
    lo_open : bool
        The range excludes ``lo``.
    """

    name: str
    type: type
    default: Any = None
    unit: str = ""
    doc: str = ""
    lo: Optional[float] = None
    hi: Optional[float] = None
    lo_open: bool = False

    def __post_init__(self):
        if self.type not in _TYPES:
            raise TypeError(f"design key {self.name!r}: type must be one of {_TYPES}, got {self.type!r}")

    def check(self, v) -> None:
        """Raise ``ValueError("controller.design.<key>: must be in [lo, hi] (got v)")`` for a numeric
        value outside the key's range (non-finite values are always outside)."""
        if self.type not in (float, int) or isinstance(v, bool) or (self.lo is None and self.hi is None):
            return
        import math

        lo = -math.inf if self.lo is None else self.lo
        hi = math.inf if self.hi is None else self.hi
        ok = math.isfinite(v) and (v > lo if self.lo_open else v >= lo) and v <= hi
        if not ok:
            from gearplay.textio import fmt_num

            raise ValueError(f"controller.design.{self.name}: must be in {'(' if self.lo_open else '['}"
                             f"{fmt_num(lo)}, {fmt_num(hi)}] (got {v!r})")


_PARTS = ("pack", "supervise", "law", "post_sample", "describe")


@dataclass(frozen=True)
class ControllerSpec:
    """A controller kind: its name, design keys, packing, kernels and description.

    Parameters
    ----------
    name : str
        The kind, as written in ``controller.kind``.
    design_keys : tuple of DesignKey
    module : str, optional
        Dotted name of the module that holds the parts not given as callables.
    pack, supervise, law, post_sample, describe : callable or str, optional
        The parts (see the module docstring); a str is an attribute name in
        ``module``; None means the default attribute name in ``module``.
    sampled_only : bool
        The design needs ``controller.sample_rate > 0`` (no continuous engine).
    estimator : str
        What the kernels see in a ``[sensors]`` run: the name of an estimator of
        :data:`gearplay.control.estimators.ESTIMATORS` (default ``"difference"``).
    uses : tuple of str
        The top-level ``[controller]`` keys the kind reads beyond ``kind``, ``sample_rate``,
        ``torque_limit``, ``nominal`` and ``design`` (e.g. paper-smc's ``gamma``); the others must
        keep their defaults.
    signals : tuple of str
        Names of the law's own logged signals, ``LOG[LOG_EXTRA + i]`` (``Result.signals``); at most
        ``LOG_SIZE - LOG_EXTRA``.
    nominal : bool
        Fill the shared block of the nominal model and the bounds before ``pack``.
    doc : str
        One line for listings.
    """

    name: str
    design_keys: tuple = ()
    module: Optional[str] = None
    pack: Any = None
    supervise: Any = None
    law: Any = None
    post_sample: Any = None
    describe: Any = None
    sampled_only: bool = False
    doc: str = ""
    estimator: str = "difference"
    uses: tuple = ()
    signals: tuple = ()
    nominal: bool = False
    _cache: dict = field(default_factory=dict, compare=False, repr=False, hash=False)

    def __post_init__(self):
        names = [k.name for k in self.design_keys]
        if len(set(names)) != len(names):
            raise ValueError(f"controller {self.name!r}: design keys declared twice")
        unknown = [k for k in self.uses if k not in CONTROLLER_KEYS]
        if unknown:
            raise ValueError(f"controller {self.name!r}: uses unknown [controller] keys {unknown} (known: {CONTROLLER_KEYS})")
        if len(self.signals) > 6:
            raise ValueError(f"controller {self.name!r}: at most 6 signals of its own")
        bad = [n for n in self.signals if not str(n).isidentifier()]
        if bad or len(set(self.signals)) != len(self.signals):
            raise ValueError(f"controller {self.name!r}: signals must be distinct identifiers (got {self.signals})")
        if self.module is None:
            missing = [p for p in _PARTS[:4] if not callable(getattr(self, p))]
            if missing:
                raise ValueError(f"controller {self.name!r}: give {', '.join(missing)} or a module")

    # -- design keys ------------------------------------------------------------------
    def key_types(self) -> dict[str, type]:
        """``{key: type}`` of the accepted ``[controller.design]`` keys."""
        return {k.name: k.type for k in self.design_keys}

    def defaults(self) -> dict[str, Any]:
        """``{key: default}`` (None: the design derives it)."""
        return {k.name: k.default for k in self.design_keys}

    def check_design(self, key: str, v) -> None:
        """Range check of design key ``key`` (:meth:`DesignKey.check`); unknown keys pass."""
        for k in self.design_keys:
            if k.name == key:
                k.check(v)

    # -- parts --------------------------------------------------------------------------
    def part(self, which: str) -> Callable:
        """The callable ``which`` (one of pack, supervise, law, post_sample, describe), imported on first use."""
        if which not in _PARTS:
            raise KeyError(which)
        got = self._cache.get(which)
        if got is not None:
            return got
        val = getattr(self, which)
        if not callable(val):
            if self.module is None:
                if which == "describe":
                    return _no_description
                raise AttributeError(f"controller {self.name!r} has no {which}")
            mod = importlib.import_module(self.module)
            val = getattr(mod, val or which, None)
            if val is None:
                if which == "describe":
                    val = _no_description
                else:
                    raise AttributeError(f"controller {self.name!r}: {self.module} has no {which}")
        self._cache[which] = val
        return val

    def kernels(self) -> tuple:
        """(supervise, law, post_sample)."""
        return self.part("supervise"), self.part("law"), self.part("post_sample")

    @property
    def post_reads_log(self) -> bool:
        """True if ``post_sample`` takes the law's record ``LOG`` as a seventh argument."""
        fn = self.part("post_sample")
        return getattr(fn, "py_func", fn).__code__.co_argcount == 7

    def estimator_parts(self) -> tuple:
        """(pack, estimate) of the spec's estimator (:mod:`gearplay.control.estimators`)."""
        from gearplay.control.estimators import estimator_parts

        return estimator_parts(self.estimator)

    @property
    def slug(self) -> str:
        """The name as a Python identifier fragment (cache names of the compiled loops)."""
        return "".join(ch if ch.isalnum() else "_" for ch in self.name)


def _no_description(sc) -> list:
    return []
