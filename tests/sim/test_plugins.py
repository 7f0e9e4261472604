"""A contact model and a controller of one's own, from this file alone, on the sampled driver and the CLI.

The toy contact model ``spring`` is a linear torsional spring-damper without a gap (the mesh
keys of ``[plant]``, load side)::

    T_e = k (theta_m / N - theta_l) + c (omega_m / N - omega_l)
    J_m omega_m' = u - B_m omega_m - f_m - T_e / N
    J_l omega_l' = T_e - B_l omega_l - f_l - T_L

one linear mode per stick state (friction through gearplay.model.friction), mode +1 always. Its
free motion is the two-mass oscillator, d = theta_m / N - theta_l obeys
d'' = -k (1 / (N^2 J_m) + 1 / J_l) d (B = 0): checked against the matrix exponential.
The toy controller ``toy-p`` is T_m = kp (N x3d - theta_m) - kd omega_m. The files a person
touches to add either are the ones docs/ARCHITECTURE.md lists (checked below).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
import scipy.linalg

from gearplay._jit import njit
from gearplay.control import ControllerSpec, DesignKey, kernel, register
from gearplay.layout import (
    CL,
    CSL,
    D_OFFSET,
    K_N,
    LK_COUPLED,
    LOG_S,
    LOG_X1D,
    P_BL,
    P_BM,
    P_CMESH,
    P_FSL,
    P_FSM,
    P_JL,
    P_JM,
    P_KMESH,
    P_N,
)
from gearplay.model.contact import CONTACTS, ContactModel, register_contact
from gearplay.model.disturbance import load_torque
from gearplay.model.friction import body_event_g, body_events, friction_levels
from gearplay.model.modes import bodies_after, body_accelerations, body_reset, free_torques, has_friction, resolve_bodies
from gearplay.model.params import paper_table2
from gearplay.model.reference import load_reference

from conftest import free_plant_scenario

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# ---------------------------------------------------------------------------------------------
# the toy contact model: this module is its mode table (gearplay.model.contact.TABLE)
# ---------------------------------------------------------------------------------------------
N_LM = 4  # motor stuck x load stuck


@njit
def _mesh(P, x):
    return P[P_KMESH] * (x[0] / P[P_N] - x[2]) + P[P_CMESH] * (x[1] / P[P_N] - x[3])


@njit
def _applied(P, TL, x, u):
    tm, tl = free_torques(P, TL, x, u)
    te = _mesh(P, x)
    return tm - te / P[P_N], tl + te


@njit
def linear_mode(P, mode, dm, dl, aux):
    return 2 * (1 if (dm == 0 and P[P_FSM] > 0.0) else 0) + (1 if (dl == 0 and P[P_FSL] > 0.0) else 0)


@njit
def mode_matrix(P, lm, A, E, b):
    N, Jm, Jl, k, c = P[P_N], P[P_JM], P[P_JL], P[P_KMESH], P[P_CMESH]
    A[:, :] = 0.0
    E[:] = 0.0
    b[:] = 0.0
    if (lm // 2) % 2 == 0:
        A[0, 1] = 1.0
        A[1, 0] = -k / (N * N * Jm)
        A[1, 1] = (-P[P_BM] - c / (N * N)) / Jm
        A[1, 2] = k / (N * Jm)
        A[1, 3] = c / (N * Jm)
        b[1] = 1.0 / Jm
    if lm % 2 == 0:
        A[2, 3] = 1.0
        A[3, 0] = k / (N * Jl)
        A[3, 1] = c / (N * Jl)
        A[3, 2] = -k / Jl
        A[3, 3] = (-P[P_BL] - c) / Jl
        E[3] = -1.0 / Jl
    return LK_COUPLED


@njit
def forcing(P, D, x, u, mode, dm, dl, lm, g):
    fm, fl = friction_levels(P, x)
    g[:] = 0.0
    if (lm // 2) % 2 == 0:
        g[1] = (u - dm * fm) / P[P_JM]
    if lm % 2 == 0:
        g[3] = (-dl * fl - D[D_OFFSET]) / P[P_JL]


@njit
def accelerations(P, TL, x, u, mode, dm, dl):
    tm, tl = _applied(P, TL, x, u)
    return body_accelerations(P, x, tm, tl, dm, dl)


@njit
def project(P, x, mode):
    return None


@njit
def active_events(P, mode, dm, dl, aux, kinds, sigmas):
    return body_events(P, mode, dm, dl, kinds, sigmas, 0)  # friction only: the spring has no events


@njit
def event_g(kind, sigma, P, TL, dTL, x, am, al, u, mode, dm, dl):
    tm, tl = _applied(P, TL, x, u)
    dte = P[P_KMESH] * (x[1] / P[P_N] - x[3]) + P[P_CMESH] * (am / P[P_N] - al)
    return body_event_g(kind, P, x, am, al, dm, dl, u, TL, tm, tl, -dte / P[P_N] - P[P_BM] * am,
                        dte - P[P_BL] * al - dTL)


@njit
def located_g(kind, sigma, P, x):
    return math.nan


@njit
def reset(kind, sigma, P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    TL, _ = load_torque(D, t)
    tm, tl = _applied(P, TL, x, u)
    dm2, dl2, n_ev = body_reset(kind, P, t, x, tm, tl, dm, dl, EV, n_ev)
    return mode, dm2, dl2, aux, n_ev


@njit
def initial(P, D, t, x, u):
    dm, dl = (1 if x[1] > 0 else (-1 if x[1] < 0 else 0)), (1 if x[3] > 0 else (-1 if x[3] < 0 else 0))
    if has_friction(P):
        TL, _ = load_torque(D, t)
        tm, tl = _applied(P, TL, x, u)
        dm, dl = resolve_bodies(P, x, tm, tl, dm, dl)
    return 1, dm, dl, 0


@njit
def sample_start(P, D, t, x, u, mode, dm, dl, aux, EV, n_ev):
    if not has_friction(P) or (dm != 0 and dl != 0):
        return mode, dm, dl, aux, n_ev
    TL, _ = load_torque(D, t)
    tm, tl = _applied(P, TL, x, u)
    dm, dl, n_ev = bodies_after(P, t, x, tm, tl, dm, dl, EV, n_ev)
    return mode, dm, dl, aux, n_ev


@njit
def bound_consts(P, D):
    return (0.0,)


@njit
def no_event(K, mode, dm, dl, aux, tau, x, u, TL):
    return False


# ---------------------------------------------------------------------------------------------
# the toy controller
# ---------------------------------------------------------------------------------------------
TP_KP, TP_KD = CL.block("toy-p", "kp kd")


def _pack(sc, C, CS):
    C[TP_KP] = sc.controller.option("kp", 1.0)
    C[TP_KD] = sc.controller.option("kd", 0.1)


@kernel
def _supervise(C, CS, t, y):
    return 0


@kernel
def _law(C, CS, t, y, cmode, R, RT, RV, LOG):
    x1d = C[K_N] * load_reference(R, RT, RV, t, False)[0]
    LOG[LOG_S] = x1d - y[0]
    LOG[LOG_X1D] = x1d
    return C[TP_KP] * (x1d - y[0]) - C[TP_KD] * y[1]


@kernel
def _post_sample(C, CS, t, y, u, cmode):
    return None


TOY_P = ControllerSpec("toy-p", pack=_pack, supervise=_supervise, law=_law, post_sample=_post_sample,
                       sampled_only=True, doc="a test's P-D", design_keys=(DesignKey("kp", float, 1.0, "N m/rad", lo=0.0),
                                                                          DesignKey("kd", float, 0.1, "N m s/rad", lo=0.0)))


@pytest.fixture(scope="module", autouse=True)
def _registered():
    register_contact(ContactModel("spring", __name__, keys=("mesh_stiffness", "mesh_damping"), doc="a test's spring"))
    register(TOY_P)
    yield
    from gearplay.control.registry import CONTROLLERS

    CONTACTS.pop("spring", None)
    CONTROLLERS.pop("toy-p", None)


def _spring_plant(k=50.0, c=0.0, **kw):
    return replace(paper_table2(), contact="spring", mesh_stiffness=k, mesh_damping=c, motor_damping=0.0,
                   load_damping=0.0, **kw)


def test_the_toy_spring_is_the_two_mass_oscillator():
    p = _spring_plant()
    x0 = np.array([0.02, 0.0, 0.0, 0.0])
    # the toy controller with zero gains: T_m = 0 (and the loop the CLI test below runs, compiled once)
    sc = free_plant_scenario(p, x0, duration=1.0, kind="toy-p")
    sc = sc.replace(controller=replace(sc.controller, options=(("kd", 0.0), ("kp", 0.0))))
    res = __import__("gearplay").simulate(sc)
    assert np.all(res.torque_zoh == 0.0)
    N, Jm, Jl, k = p.gear_ratio, p.motor_inertia, p.load_inertia, p.mesh_stiffness
    A = np.array([[0, 1, 0, 0], [-k / (N * N * Jm), 0, k / (N * Jm), 0], [0, 0, 0, 1], [k / (N * Jl), 0, -k / Jl, 0]])
    want = np.array([scipy.linalg.expm(A * t) @ x0 for t in res.t])
    assert res.engine == "driver"  # it ran on the compiled driver, not the reference engine
    assert np.max(np.abs(res.x - want)) < 1e-9
    # undamped: the mechanical energy of the two inertias and the spring stays what it was at t = 0
    d = res.theta_m / N - res.theta_l
    energy = 0.5 * Jm * res.omega_m ** 2 + 0.5 * Jl * res.omega_l ** 2 + 0.5 * k * d ** 2
    assert np.max(np.abs(energy / energy[0] - 1.0)) < 1e-9
    assert not [e for e in res.events if e.kind in ("impact", "separation")]  # the spring has one mode
    w = math.sqrt(k * (1 / (N * N * Jm) + 1 / Jl))
    assert 2 * math.pi / w < 1.0  # at least one period was checked


def test_toy_controller_and_contact_through_the_cli(tmp_path):
    from gearplay.apps.cli import main

    base = ["run", "physical-test1", "--set", "plant.contact=spring", "--set", "plant.mesh_stiffness=200",
            "--set", "plant.mesh_damping=0.5", "--set", "controller.kind=toy-p", "--set", "simulation.duration=2"]
    assert main([*base, "--out", str(tmp_path / "a")]) == 0
    assert main([*base, "--set", "controller.design.kp=3", "--out", str(tmp_path / "b")]) == 0
    a, b = ((tmp_path / d / "trajectory.csv").read_text() for d in "ab")
    assert a != b  # the design key reaches the kernel
    assert main([*base, "--set", "controller.design.kp=-1", "--out", str(tmp_path / "c")]) == 2
    assert not (tmp_path / "c").exists()


def _how_to_files(title):
    text = open(os.path.join(ROOT, "docs", "ARCHITECTURE.md")).read()
    sec = text.split(f"## {title}", 1)[1].split("\n## ", 1)[0]
    return set(re.findall(r"^\d+\. \*\*[^*]+\*\* `([^`]+)`", sec, flags=re.M))


@pytest.mark.parametrize("title,files", [
    ("How to add a controller", {"src/gearplay/control/<kind>.py", "src/gearplay/control/registry.py"}),
    ("How to add a contact model", {"src/gearplay/model/contact/<name>.py", "src/gearplay/model/contact/__init__.py"}),
])
def test_the_how_to_sections_list_the_files_this_test_needed(title, files):
    # this file needed exactly one module of kernels and one registration per piece; the docs say the same
    assert _how_to_files(title) == files
    for f in files:
        assert os.path.isdir(os.path.dirname(os.path.join(ROOT, f)))
        if "<" not in f:
            assert os.path.exists(os.path.join(ROOT, f))


def _fake_install(tmp_path):
    """examples/plugin as pip would install it: its package on the path plus a dist-info with the entry point."""
    site = tmp_path / "site"
    dist = site / "gearplay_example_pd-0.1.0.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: gearplay-example-pd\nVersion: 0.1.0\n")
    ep = re.search(r'\[project\.entry-points\."gearplay\.controllers"\]\n(.+)\n',
                   open(os.path.join(ROOT, "examples", "plugin", "pyproject.toml")).read()).group(1)
    (dist / "entry_points.txt").write_text(f"[gearplay.controllers]\n{ep.replace(chr(34), '')}\n")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(site), os.path.join(ROOT, "examples", "plugin"), env.get("PYTHONPATH", "")])
    return env


def _cli(env, *args):
    code = "import sys; from gearplay.apps.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, timeout=600)


def test_an_installed_plugin_is_found_through_its_entry_point_and_validated(tmp_path, monkeypatch):
    """In-process and without a run (the default set): the entry point of the installed example plugin
    registers ``example-pd`` once, with its design keys checked by the scenario loader. The runs through
    ``run``, ``compare`` and ``study`` in fresh processes are the slow test below."""
    from gearplay.control import registry
    from gearplay.scenario import load_scenario

    env = _fake_install(tmp_path)
    for path in reversed(env["PYTHONPATH"].split(os.pathsep)[:2]):
        monkeypatch.syspath_prepend(path)
    monkeypatch.setattr(registry, "_plugins", {"loaded": False, "errors": {}})
    assert "example-pd" not in registry.CONTROLLERS
    try:
        assert registry.load_plugins() == {}
        assert "example-pd" in registry.kind_names()
        assert set(registry.design_keys()["example-pd"]) == {"kp", "kd"}
        sc = load_scenario("physical-test1", {"controller.kind": "example-pd", "controller.design.kp": 3.0})
        assert sc.controller.kind == "example-pd" and dict(sc.controller.options)["kp"] == 3.0
        with pytest.raises(ValueError, match=r"controller\.design\.kq"):
            load_scenario("physical-test1", {"controller.kind": "example-pd", "controller.design.kq": 1.0})
    finally:  # the other tests of this worker see the built-in registry again
        registry.CONTROLLERS.pop("example-pd", None)
        for name in [m for m in sys.modules if m.startswith("gearplay_example_pd")]:
            del sys.modules[name]


@pytest.mark.slow
def test_an_installed_plugin_is_a_kind_in_run_compare_and_study(tmp_path):
    env = _fake_install(tmp_path)
    short = ["--set", "simulation.duration=1"]
    for kp in ("2", "3"):
        p = _cli(env, "run", "physical-test1", "--set", "controller.kind=example-pd", "--set",
                 f"controller.design.kp={kp}", *short, "--out", str(tmp_path / f"kp{kp}"))
        assert p.returncode == 0, p.stderr
    assert (tmp_path / "kp2" / "trajectory.csv").read_text() != (tmp_path / "kp3" / "trajectory.csv").read_text()
    p = _cli(env, "compare", "physical-test1", "--controllers", "example-pd,none", *short, "--out", str(tmp_path / "cmp"))
    assert p.returncode == 0, p.stderr
    p = _cli(env, "study", "physical-test1", "--set", "controller.kind=example-pd", "--draws", "3", "--workers", "1",
             *short, "--out", str(tmp_path / "mc"))
    assert p.returncode == 0, p.stderr
    p = _cli(env, "run", "physical-test1", "--set", "controller.kind=example-pd", "--set", "controller.design.kq=1",
             *short, "--out", str(tmp_path / "bad"))
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "controller.design.kq" in p.stderr


def test_a_registered_kind_is_cached_under_a_hash_of_its_sources():
    """Two users' kinds of one name (example 04 and the example plugin both say "example-pd") must not
    share a compiled loop: a registered spec is not built in, its cache slug carries its sources' hash."""
    from gearplay.control.registry import CONTROLLERS
    from gearplay.sim.codegen import spec_slug

    assert spec_slug(CONTROLLERS["toy-p"]).startswith("toy_p_u")
    assert spec_slug(CONTROLLERS["pid"]) == "pid"


# ---------------------------------------------------------------------------------------------
# a post_sample that reads the sample's own law record (the seventh argument, control/spec.py)
# ---------------------------------------------------------------------------------------------
TL_SEEN, TL_BAD = CSL.block("toy-log", "seen bad")


@kernel
def _log_law(C, CS, t, y, cmode, R, RT, RV, LOG):
    LOG[LOG_S] = t  # the record says which call wrote it
    return 1e-3 * (CS[TL_BAD] + (1.0 if t > 0.0 and CS[TL_SEEN] == 0.0 else 0.0))


@kernel
def _log_post(C, CS, t, y, u, cmode, LOG):
    CS[TL_SEEN] += 1.0
    if LOG[LOG_S] != t:  # another call's record (an output row's): counted, and the law then pushes
        CS[TL_BAD] += 1.0


TOY_LOG = ControllerSpec("toy-log", pack=lambda sc, C, CS: None, supervise=_supervise, law=_log_law,
                         post_sample=_log_post, sampled_only=True, doc="a test's record reader")


def test_post_sample_reads_the_record_of_the_samples_own_law_call():
    """On the exact-state loop, where the engine also calls the law for an output row's x1d between a sample's
    law call and its post_sample (``_pending_refs``, with its own record); hybrid-smc's item 24 runs the
    sensed loop with the same record (tests/control/test_hybrid_free.py)."""
    import gearplay

    register(TOY_LOG)
    try:
        assert TOY_LOG.post_reads_log and not TOY_P.post_reads_log
        sc = gearplay.load_scenario("physical-test1", overrides={"controller.kind": "toy-log", "simulation.duration": 0.05})
        res = gearplay.simulate(sc)
        assert res.engine == "driver" and np.all(res.torque_zoh == 0.0)  # every sample saw its own record
    finally:
        from gearplay.control.registry import CONTROLLERS

        CONTROLLERS.pop("toy-log", None)
