"""The controller kinds gearplay knows: ``CONTROLLERS``, kind name -> :class:`ControllerSpec`.

Adding a kind is one module (its kernels, ``pack``, ``describe``; see :mod:`gearplay.control.spec`
and docs/ARCHITECTURE.md) plus one entry here; outside the package it is
:func:`register` (``gearplay.control.register``) or, for an installed package, an entry point in
the group ``gearplay.controllers`` whose object is a ControllerSpec (or a callable returning one):
``[project.entry-points."gearplay.controllers"] my-kind = "my_pkg:SPEC"``. Every list of kinds
(the scenario schema, ``[controller.design]`` keys, ``gearplay compare``, ``study``, ``tune``,
``compile``) is read from this dict.

Import-light: the parts of each spec are imported from its module on first use, so reading the
kinds and their design keys loads no numba (an entry point's module should be light too: give its
kernels through ``module=``).
"""

from __future__ import annotations

from gearplay.control.spec import ControllerSpec, DesignKey

__all__ = ["CONTROLLERS", "spec_of", "kind_names", "design_keys", "design_ranges", "register", "load_plugins",
           "ENTRY_POINT_GROUP", "BUILTIN_KINDS"]

#: The entry-point group of installed controller packages.
ENTRY_POINT_GROUP = "gearplay.controllers"

_PAPER_KEYS = ("smoothing", "gamma", "boundary_layer", "lambda_cm", "lambda_bm", "reading", "gains")
_BOUNDS_KEYS = ("bounds", "coeff_rel", "load_torque_max")

_F, _B = float, bool

CONTROLLERS: dict[str, ControllerSpec] = {
    s.name: s
    for s in (
        ControllerSpec(
            "paper-smc", module="gearplay.control.paper_smc", uses=_PAPER_KEYS + _BOUNDS_KEYS, nominal=True,
            doc="the paper's hybrid sliding-mode controller (section 4, eqs 18-39)",
            design_keys=(
                DesignKey("gap_tolerance", _F, None, "rad", "a gap within this distance of a flank is 'on the flank' (default 1e-9 max(1, beta))",
                          lo=0.0, hi=10.0),
            ),
        ),
        ControllerSpec(
            "hybrid-smc", module="gearplay.control.hybrid_smc", sampled_only=True, estimator="hybrid-observer",
            uses=_BOUNDS_KEYS, nominal=True,
            doc="gearplay's working hybrid controller (docs/hybrid-smc.md)",
            design_keys=(
                DesignKey("gap_tolerance", _F, None, "rad", "as for paper-smc", lo=0.0, hi=10.0),
                DesignKey("bandwidth", _F, None, "1/s", "contact bandwidth; default 1 / planned crossing time",
                          lo=1e-6, hi=1e9),
                DesignKey("observer_bandwidth", _F, None, "1/s",
                          "default 2 pi f_s / 50 (exact state); with [sensors] (the observer) 2 pi f_s / 500, at least "
                          "10 / the planned crossing time (at most 2 pi f_s / 100), and at most the bandwidth whose "
                          "relative-speed scatter is landing_speed / 15",
                          lo=1e-6, hi=1e9),
                DesignKey("gap_bandwidth", _F, None, "1/s", "default 2 pi f_s / 20; with [sensors] 2 pi f_s / 200, at least "
                          "the landing whose crossing takes 1.6 x the bang-bang one (at most 2 pi f_s / 20)", lo=1e-6, hi=1e9),
                DesignKey("landing_speed", _F, None, "rad/s", "impact speed limit of the landing (motor side); "
                          "default 0.01, with [sensors] raised so that the landing crosses the observer's margin "
                          "of two gap tolerances in 0.1 s, up to 0.02", lo=1e-9, hi=1e6),
                DesignKey("creep_speed", _F, None, "rad/s", "default landing_speed / 1000", lo=1e-12, hi=1e6),
                DesignKey("torque_margin", _F, 0.85, "", "fraction of the worst-case torque-limited acceleration planned",
                          lo=0.001, hi=1.0),
                DesignKey("preview", _F, None, "s", "default the planned crossing time; 0 disables", lo=0.0, hi=1e9),
                DesignKey("flank_hysteresis", _F, None, "N m", "load side; default 0.25 x the T_L bound (mesh-aware law: at least 4 x the need's jump at a landing; with a load encoder at least 10 x the need's change for the observer's speed scatter)",
                          lo=0.0, hi=1e6),
                DesignKey("rest_tolerance", _F, 2e-3, "rad", "load side: the error a load at rest may be left with; "
                          "its friction holds it on either flank within 5/8 of it, the law holds a still load where it "
                          "stands within 7/8 of it (at most 0.05 and 0.07 beta / N)", lo=1e-9, hi=10.0),
                DesignKey("coast_tolerance", _F, None, "rad", "load side; default 0.01 beta / N", lo=0.0, hi=10.0),
                DesignKey("contact_ramp", _F, None, "s", "with a load encoder: the time in which the contact law's torque "
                          "into the flank may rise by the full torque limit (a parting the encoders cannot see closes "
                          "softly); default a quarter of the planned crossing time, 0: no limit; exact state and the motor encoder "
                          "alone: none", lo=0.0, hi=1e3),
                DesignKey("coast_push", _F, None, "N m", "measured feedback with an elastic nominal mesh: the push "
                          "(motor side) a step profile's coast keeps on the braking flank, so that a landing's bounce "
                          "closes again; default 0.5 % of the torque limit; 0: none; exact state or rigid teeth: unused",
                          lo=0.0, hi=1e6),
                DesignKey("twist_observer", _B, False, "", "with a load encoder and the mesh-aware contact law (its active "
                          "damping on): the observer sees the mesh twist in contact, the teeth part where it says so and "
                          "the contact's T_L_hat leaves the motor's friction to the law (docs/hybrid-smc.md item 27); off by "
                          "default: it lands the sensed elastic-drive-n10 softly but worsens the envelope's sensed points "
                          "that have the active damping"),
                DesignKey("step_profile", _B, True, "", "shape step references (and point-to-point moves whose planned coast is at least a tenth of the transition) into torque-feasible profiles"),
                DesignKey("startup_share", _F, 0.5, "", "start-up catch-up of a reference that starts moving while the drive "
                          "rests: its deceleration as a share of what the nominal load's friction and damping give "
                          "(the gear torque stays on the driving flank); 0: no catch-up", lo=0.0, hi=1.0),
                DesignKey("design_torque", _F, None, "N m", "planned torque if controller.torque_limit is not set",
                          lo=1e-9, hi=1e6),
                DesignKey("mesh_damping", _F, None, "",
                          "damping ratio the mesh-aware contact law gives the mesh mode of an elastic nominal "
                          "model; 0: the rigid contact law; default 0.5 where the rigid law would make the mode "
                          "unstable, else 0 (docs/hybrid-smc.md)", lo=0.0, hi=2.0),
            ),
        ),
        ControllerSpec(
            "pid", module="gearplay.control.pid", sampled_only=True, uses=_BOUNDS_KEYS,
            doc="cascade position-speed PI baseline (docs/hybrid-smc.md, 'Baseline')",
            design_keys=(
                DesignKey("speed_bandwidth", _F, None, "rad/s", "default min(2 pi f_s / 100, 4 / t_gap)",
                          lo=1e-6, hi=1e9),
                DesignKey("position_factor", _F, 10.0, "", "omega_v / K_p", lo=1.0, hi=1e6, lo_open=True),
                DesignKey("speed_filter", _F, None, "Hz", "[sensors]: cut-off of the filtered-difference speed; default f_s / 20",
                          lo=1e-6, hi=1e7),
                DesignKey("backlash_compensation", _F, 0.0, "rad",
                          "motor side; reversal offset of the position reference (motor-encoder feedback); 0 = off",
                          lo=0.0, hi=10.0),
                DesignKey("step_profile", _B, True, "", "shape step references into torque-feasible profiles"),
                DesignKey("torque_margin", _F, 0.85, "", "profile acceleration as a fraction of the worst case",
                          lo=0.001, hi=1.0),
                DesignKey("design_torque", _F, None, "N m", "torque the step profile plans with if torque_limit is None",
                          lo=1e-9, hi=1e6),
            ),
        ),
        ControllerSpec("none", module="gearplay.control.open_loop", doc="zero motor torque (open loop)"),
        ControllerSpec(
            "keeper", module="gearplay.control.keeper", sampled_only=True,
            doc="PD position keeper on the motor angle (the identification experiment, docs/identification.md)",
            design_keys=(
                DesignKey("position_gain", _F, None, "N m/rad", "K_p; default J omega_k^2, omega_k = 10 rad/s",
                          lo=0.0, hi=1e9),
                DesignKey("speed_gain", _F, None, "N m s/rad", "K_d; default 2 J omega_k", lo=0.0, hi=1e9),
                DesignKey("speed_filter", _F, None, "Hz", "[sensors]: cut-off of the filtered-difference speed; default f_s / 20",
                          lo=1e-6, hi=1e7),
            ),
        ),
    )
}


BUILTIN_KINDS = tuple(CONTROLLERS)
_plugins = {"loaded": False, "errors": {}}


def register(spec: ControllerSpec) -> ControllerSpec:
    """Make ``spec`` a controller kind: selectable as ``controller.kind = spec.name`` in TOML, ``--set``,
    ``compare``, ``study``, ``tune``, its ``[controller.design]`` keys validated; its loops are cached on
    disk under a hash of its source files. Re-registering a user kind replaces it; a built-in is refused."""
    if not isinstance(spec, ControllerSpec):
        raise TypeError(f"register: expected a ControllerSpec, got {type(spec).__name__}")
    if spec.name in BUILTIN_KINDS and CONTROLLERS[spec.name] is not spec:
        raise ValueError(f"controller.kind: {spec.name!r} is a built-in controller kind")
    CONTROLLERS[spec.name] = spec
    return spec


def load_plugins() -> dict:
    """Register the controllers of installed packages (entry-point group ``gearplay.controllers``), once.

    A plugin that fails to load is left out; its error is kept (``spec_of`` names it). Returns
    ``{entry point name: error}``.
    """
    if _plugins["loaded"]:
        return _plugins["errors"]
    _plugins["loaded"] = True
    from importlib.metadata import entry_points

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        try:
            obj = ep.load()
            spec = obj() if callable(obj) and not isinstance(obj, ControllerSpec) else obj
            register(spec)
        except Exception as exc:  # noqa: BLE001 - a broken plugin must not break gearplay
            _plugins["errors"][ep.name] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
    return _plugins["errors"]


def kind_names() -> tuple:
    """The registered kind names, in registry order (installed plugins included)."""
    load_plugins()
    return tuple(CONTROLLERS)


def spec_of(kind: str) -> ControllerSpec:
    """The spec of ``kind``; ValueError naming ``controller.kind`` if unknown."""
    errors = load_plugins()
    try:
        return CONTROLLERS[kind]
    except KeyError:
        why = f"; plugin {kind!r} failed to load: {errors[kind]}" if kind in errors else ""
        raise ValueError(f"controller.kind: unknown {kind!r} (known: {', '.join(CONTROLLERS)}){why}") from None


def design_ranges() -> dict[str, tuple]:
    """``{key: (lo, hi, lo_open)}`` of every ranged design key of every kind (a key shared by two kinds
    has one range; None for an unbounded side)."""
    out: dict[str, tuple] = {}
    for s in CONTROLLERS.values():
        for k in s.design_keys:
            if k.lo is not None or k.hi is not None:
                r = (k.lo, k.hi, k.lo_open)
                if out.setdefault(k.name, r) != r:
                    raise ValueError(f"design key {k.name!r}: two kinds declare different ranges")
    return out


def design_keys() -> dict[str, dict[str, type]]:
    """``{kind: {key: type}}`` of every registered kind."""
    load_plugins()
    return {name: s.key_types() for name, s in CONTROLLERS.items()}
