"""``gearplay bench [--quick] [--out FILE]``: how fast, and how accurate, the engines are.

One table, printed as markdown (and written to ``--out FILE`` if given; ``make bench`` writes
``benchmarks/results.md``):

* our sampled-data engine (paper Test 1, 10 kHz) on its fast path and on the
  exact per-sample path alone (the algorithm before the fast path), against
  the independent scipy engine in sampled mode (:mod:`gearplay.sim.scipy_engine`,
  DOP853 at rtol 1e-11) as the tight reference;
* continuous-time control (``sample_rate = 0``): our DOPRI5 engine
  (:mod:`gearplay.sim.dopri5`), scipy ``solve_ivp`` with events through
  :mod:`gearplay.sim.scipy_engine` with RK45 and LSODA at rtol 1e-8, and
  DOP853 at rtol 1e-11 as the tight reference;
* python-control ``input_output_response`` of a ``NonlinearIOSystem``: no
  events, so the play is a compliant dead zone (a unilateral spring-damper,
  stiff enough to imitate the rigid flank, damped enough to imitate the
  plastic impact) integrated with small steps; on the ``rigid`` variant of
  Test 1 (a compliant contact cannot imitate the paper's pulling contact rule);
* a batch of runs (1000, or 16 with ``--quick``) through
  :func:`gearplay.studies.batch.simulate_batch`;
* ``gearplay study`` rows: Monte Carlo and corner studies in a fresh process
  (warm cache), peak memory at two numbers of draws, and a Dask
  ``LocalCluster`` against local threads;
* start-up: first call in a fresh process with a cold numba cache
  (``NUMBA_CACHE_DIR`` set to an empty folder; skipped with ``--quick``) and
  with a warm one, ``gearplay --help``, and the peak memory of one run.

Timings are wall-clock (``time.perf_counter``), the minimum over repeats
for our engines (one run for the slow ones); ratios are to our engine of
the same mode, measured in the same process. Accuracy: the largest
difference of any state (theta_m, omega_m, theta_l, omega_l) over the output
samples, and the largest difference of the event times (events matched in
order; a different sequence of event types is reported as such).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import replace

import numpy as np

from gearplay.apps.realistic_rows import bench_realistic, realistic_markdown
from gearplay.textio import atomic_write_text

__all__ = ["main", "run_bench", "to_markdown", "test1"]


# python-control: compliant play (see module docstring), chosen by a probe on the rigid Test 1
# (docs/performance.md): k = 1e5 N m/rad with zeta = 100 is the softest/least damped contact that
# neither bounces off after the (plastic) impacts nor drifts; the damping makes it stiff, so an
# implicit method: LSODA (BDF and Radau stop with "step size below spacing" over 100 s)
PC_STIFFNESS = 1e5  # [N m/rad, motor side]
PC_ZETA = 100.0  # damping ratio of the contact (reduced inertia)
PC_METHOD = "LSODA"
PC_MAX_STEP = 1e-3  # [s]
PC_RTOL = 1e-8


def test1(duration: float = 100.0, sample_rate: float = 10000.0, contact: str = "paper"):
    """Paper Test 1 as in the issue: Table 2 plant, literal reading, Table 4 bounds."""
    from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig
    from gearplay.model.params import paper_table2, paper_table4_bounds

    return Scenario(
        "t1",
        paper_table2(contact=contact),
        ControllerConfig(reading="literal", bounds=paper_table4_bounds(), sample_rate=sample_rate),
        simulation=SimulationConfig(duration=duration),
    )


# ----------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------
def _timed(fn, repeats: int = 1):
    """(min wall time [s], last result) of ``repeats`` calls."""
    best = math.inf
    out = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _engine_run(sc, exact: bool):
    """Our sampled engine, fast path (``run_sampled``) or exact path only, as simulate() runs it."""
    from gearplay.sim.run import run_compiled

    return run_compiled(sc, exact=exact)


@contextlib.contextmanager
def _reference_method(method: str, rtol: float, atol: float):
    """:func:`gearplay.sim.scipy_engine.simulate_reference` with another solve_ivp method / tolerance."""
    import functools

    from gearplay.sim.scipy_engine import simulate_reference

    yield functools.partial(simulate_reference, method=method, rtol=rtol, atol=atol)


def _compare(res, ref) -> dict:
    """Max state difference over the output samples and max event-time difference."""
    a = res.data
    b = ref.data
    if a.shape == b.shape and np.allclose(a[:, 0], b[:, 0], rtol=0, atol=1e-9):
        dx = float(np.max(np.abs(a[:, 1:5] - b[:, 1:5]))) if len(a) else 0.0
    else:
        bi = np.column_stack([np.interp(a[:, 0], b[:, 0], b[:, c]) for c in range(1, 5)])
        dx = float(np.max(np.abs(a[:, 1:5] - bi)))
    out = {"max_state_err": dx, "n_events": len(res.events_raw), "n_events_ref": len(ref.events_raw)}
    ea, eb = res.events_raw, ref.events_raw
    same = len(ea) == len(eb) and np.array_equal(ea[:, 1:3], eb[:, 1:3])
    m = 0
    while m < min(len(ea), len(eb)) and ea[m, 1] == eb[m, 1] and ea[m, 2] == eb[m, 2]:
        m += 1
    out["events_match"] = bool(same)
    out["n_matched"] = m
    out["max_event_err"] = float(np.max(np.abs(ea[:m, 0] - eb[:m, 0]))) if m else None
    return out


def _row(name, mode, wall, ratio_to, acc=None, note="", scenario="Test 1 (paper contact)"):
    return {"method": name, "mode": mode, "scenario": scenario, "wall": wall, "ratio_to": ratio_to, "acc": acc, "note": note}


def _try_row(name, mode, fn, **kw):
    try:
        return fn()
    except Exception as exc:  # a benchmark row that cannot run is reported, not fatal
        msg = " ".join(str(exc).split())[:160]
        return _row(name, mode, None, None, None, f"failed: {type(exc).__name__}: {msg}", **kw)


def _pc_system(sc):
    """Closed loop as a python-control NonlinearIOSystem with a compliant play (no events)."""
    import control as ct

    from gearplay.control.registry import spec_of
    from gearplay.layout import D_AMP, D_OFFSET, D_PHASE, D_W, K_LIMIT, LOG_SIZE, P_BETA, P_BL, P_BM, P_JL, P_JM, P_N, XH_SIZE
    from gearplay.sim.packing import packed

    P, D, R, RT, RV, C, CS, x0 = packed(sc)
    supervise, law, _ = spec_of(sc.controller.kind).kernels()
    Jm, Jl, Bm, Bl, N, beta = (float(P[i]) for i in (P_JM, P_JL, P_BM, P_BL, P_N, P_BETA))
    mu = Jm * (Jl / N**2) / (Jm + Jl / N**2)
    k = PC_STIFFNESS
    c = 2.0 * PC_ZETA * math.sqrt(k * mu)
    lim = float(C[K_LIMIT])
    xc = np.full(XH_SIZE, np.nan)  # the kernels' record: the state, no estimator
    log = np.zeros(LOG_SIZE)

    def upd(t, x, u_in, params):
        d = x[0] - N * x[2]
        dc = min(max(d, -beta), beta)
        # the controller measures the gap clipped to the play (a penetration is no gap)
        xc[0] = x[0]
        xc[1] = x[1]
        xc[2] = (x[0] - dc) / N
        xc[3] = x[3]
        cm = supervise(C, CS, t, xc)
        u = min(max(law(C, CS, t, xc, cm, R, RT, RV, log), -lim), lim)
        TL = D[D_OFFSET] + D[D_AMP] * math.sin(D[D_W] * t + D[D_PHASE])
        pen = d - dc
        tc = 0.0
        if pen != 0.0:
            tc = k * pen + c * (x[1] - N * x[3])
            if tc * pen < 0.0:  # a tooth cannot pull
                tc = 0.0
        return np.array([x[1], (u - Bm * x[1] - tc) / Jm, x[3], (-Bl * x[3] - TL + N * tc) / Jl])

    return ct.nlsys(upd, None, inputs=0, states=4, outputs=4, name="gearplay_test1"), x0


def _pc_run(sc, t_eval):
    import control as ct

    from gearplay.layout import EV_COLS, OUT_COLS, OUT_T, OUT_THM, X_SIZE
    from gearplay.results.result import Result

    sysm, x0 = _pc_system(sc)
    resp = ct.input_output_response(
        sysm, t_eval, 0.0, x0, solve_ivp_method=PC_METHOD,
        solve_ivp_kwargs={"max_step": PC_MAX_STEP, "rtol": PC_RTOL, "atol": PC_RTOL * 1e-2},
    )
    X = np.asarray(resp.states).T
    data = np.zeros((len(t_eval), OUT_COLS))
    data[:, OUT_T] = t_eval
    data[:, OUT_THM:OUT_THM + X_SIZE] = X
    return Result.from_arrays(sc, data, np.zeros((0, EV_COLS)))


def _subprocess_json(code: str, env_extra: dict | None = None, timeout: float = 600.0) -> dict:
    env = dict(os.environ)
    env.update(env_extra or {})
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=timeout)
    if p.returncode != 0:
        raise RuntimeError(f"subprocess failed ({p.returncode}): {p.stderr.strip()[-300:]}")
    return json.loads(p.stdout.strip().splitlines()[-1])


_FIRST_CALL = """
import json, time
t0 = time.perf_counter()
from gearplay.apps.bench import test1
from gearplay.sim.run import simulate
sc = test1(duration=0.01, sample_rate={rate!r})
t1 = time.perf_counter()
simulate(sc)
t2 = time.perf_counter()
print(json.dumps({{"import": t1 - t0, "first_call": t2 - t1}}))
"""

_MEMORY = """
import json
def status():
    d = {{}}
    with open("/proc/self/status") as f:
        for line in f:
            k, _, v = line.partition(":")
            if k in ("VmRSS", "VmHWM"):
                d[k] = int(v.split()[0]) / 1024.0
    return d
from gearplay.apps.bench import test1
from gearplay.sim.run import simulate
simulate(test1(duration=0.01))
before = status()
r = simulate(test1(duration={duration!r}))
after = status()
print(json.dumps({{"rss_before": before["VmRSS"], "peak_before": before["VmHWM"], "peak": after["VmHWM"],
                   "data_mb": (r.data.nbytes + r.events_raw.nbytes) / 2**20, "rows": int(r.data.shape[0])}}))
"""

_HELP = "import sys; from gearplay.apps.cli import main; sys.exit(main(['--help']))"


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    from gearplay.studies.batch import default_workers

    vers = {"python": platform.python_version()}
    for mod in ("numpy", "numba", "scipy", "control"):
        try:
            vers[mod] = __import__(mod).__version__
        except Exception:  # pragma: no cover - optional
            vers[mod] = "not installed"
    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover
        load = None
    return {"cpu": cpu, "cores": os.cpu_count(), "usable_cores": default_workers(), "platform": platform.platform(),
            "versions": vers, "loadavg": load}


# ----------------------------------------------------------------------------
# the benchmark
# ----------------------------------------------------------------------------
def _bench_batches(rep: dict, quick: bool, n_batch: int, log) -> None:
    """The batch rows: ``n_batch`` runs of Test 1 (J_m spread over +/-10 %) per mode and backend."""
    from gearplay.studies.batch import default_workers, failures, simulate_batch

    workers = default_workers()
    bdur = 5.0 if quick else 100.0
    for rate, orate in ((10000.0, 1000.0), (0.0, 1000.0), (0.0, 100.0)):
        base = test1(bdur, rate)
        base = replace(base, simulation=replace(base.simulation, output_rate=orate))
        scs = [replace(base, plant=replace(base.plant, motor_inertia=base.plant.motor_inertia * (0.9 + 0.2 * i / max(1, n_batch - 1))))
               for i in range(n_batch)]
        backends = ("thread",) if quick or rate == 0.0 else ("thread", "process")
        mode = "sampled 10 kHz" if rate else "continuous"
        for backend in backends:
            log(f"[bench] batch of {n_batch} x {bdur:g} s ({mode}, output {orate:g} Hz, {backend}) ...")
            entry = {"mode": mode, "runs": n_batch, "duration": bdur, "output_rate": orate, "workers": workers,
                     "backend": backend}
            try:
                t0 = time.perf_counter()
                out = simulate_batch(scs, workers=workers, backend=backend)
                entry.update(wall=time.perf_counter() - t0, failed=len(failures(out)))
            except Exception as exc:
                entry.update(wall=None, error=f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}")
            rep["batch"].append(entry)


def _bench_startup(rep: dict, quick: bool, dur: float, log) -> None:
    """Start-up (cold / warm first call, ``gearplay --help``) and memory, each in a fresh subprocess."""
    st = rep["startup"]
    log("[bench] start-up (subprocesses) ...")
    for rate, label in ((10000.0, "sampled"), (0.0, "continuous")):
        try:
            if not quick:
                with tempfile.TemporaryDirectory(prefix="gearplay-numba-") as d:
                    st[f"cold_{label}"] = _subprocess_json(_FIRST_CALL.format(rate=rate), {"NUMBA_CACHE_DIR": d})
                    st[f"warm_{label}"] = _subprocess_json(_FIRST_CALL.format(rate=rate), {"NUMBA_CACHE_DIR": d})
            else:
                st[f"warm_{label}"] = _subprocess_json(_FIRST_CALL.format(rate=rate))
        except Exception as exc:
            st[f"error_{label}"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"
    try:
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            p = subprocess.run([sys.executable, "-c", _HELP], capture_output=True, text=True, timeout=60)
            best = min(best, time.perf_counter() - t0)
        st["help"] = best if p.returncode == 0 else None
    except Exception as exc:  # pragma: no cover
        st["help_error"] = str(exc)
    try:
        st["memory"] = _subprocess_json(_MEMORY.format(duration=dur))
        st["memory"]["duration"] = dur
    except Exception as exc:
        st["memory_error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"


_STUDY = """
import json, resource, sys, time
t0 = time.perf_counter()
from gearplay.apps.cli import main
rc = main({argv!r})
s = json.load(open({summary!r}))
print(json.dumps({{"rc": rc, "inner": time.perf_counter() - t0, "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "runs": s["runs"], "ok": s["ok"], "execution": s["execution"]}}))
"""


def _study_cases(quick: bool) -> list:
    """(label, argv) of the study rows (``--quick``: fewer runs)."""
    mc, ct, mem = (20, 50, (100, 1000)) if quick else (1000, 1000, (100, 10000))
    box6 = ["--set", "uncertainty.rel.backlash=0.2", "--set", "uncertainty.rel.gear_ratio=0.05"]
    cont = ["--set", "controller.sample_rate=0", "--set", "uncertainty.box=paper-table4"]
    short = ["--set", "simulation.duration=0.5", "--set", "simulation.output_rate=100"]
    return [
        (f"Monte Carlo, {mc} draws of physical-test1 (100 s, 10 kHz, hybrid-smc)", ["physical-test1", "--draws", str(mc)]),
        (f"Monte Carlo, {ct} draws of paper-test1, continuous-time paper-smc", ["paper-test1", *cont, "--draws", str(ct)]),
        ("64 corners of physical-test1 (100 s, 10 kHz)", ["physical-test1", "--corners", *box6]),
        ("64 corners of paper-test1, continuous-time paper-smc", ["paper-test1", "--corners", *cont, *box6]),
        (f"memory: {mem[0]} draws of 0.5 s", ["physical-test1", "--draws", str(mem[0]), *short]),
        (f"memory: {mem[1]} draws of 0.5 s", ["physical-test1", "--draws", str(mem[1]), *short]),
    ]


def _run_study(argv: list, d: str) -> dict:
    out = os.path.join(d, "out")
    t0 = time.perf_counter()
    r = _subprocess_json(_STUDY.format(argv=["study", *argv, "--quiet", "--out", out], summary=os.path.join(out, "summary.json")),
                         timeout=3600.0)
    r["wall"] = time.perf_counter() - t0
    return r


def _bench_studies(rep: dict, quick: bool, log) -> None:
    """``gearplay study`` rows: wall time in a fresh process (warm numba cache), peak RSS; Dask vs local."""
    rows = rep["studies"] = []
    for label, argv in _study_cases(quick):
        log(f"[bench] study: {label} ...")
        try:
            with tempfile.TemporaryDirectory(prefix="gearplay-study-") as d:
                rows.append(dict(_run_study(argv, d), label=label))
        except Exception as exc:
            rows.append({"label": label, "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"})
    n = 10 if quick else 100
    argv = ["physical-test1", "--draws", str(n)]
    try:
        from distributed import LocalCluster

        log(f"[bench] study: {n} draws of physical-test1 on a local Dask cluster ...")
        workers = machine()["usable_cores"]
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                          preload=["gearplay.studies.dask_preload"]) as cluster, tempfile.TemporaryDirectory() as d:
            dask = _run_study([*argv, "--scheduler", cluster.scheduler_address], d)
        with tempfile.TemporaryDirectory() as d:
            local = _run_study([*argv, "--workers", str(workers)], d)
        rows.append(dict(local, label=f"{n} draws of physical-test1, local threads ({workers})"))
        rows.append(dict(dask, label=f"{n} draws of physical-test1, Dask LocalCluster ({workers} processes x 1 thread)",
                         overhead_per_run=(dask["execution"]["wall_s"] - local["execution"]["wall_s"]) / n))
    except Exception as exc:
        rows.append({"label": "Dask", "error": f"{type(exc).__name__}: {' '.join(str(exc).split())[:200]}"})


def _studies_markdown(rep: dict) -> list:
    L = ["", "Studies (`gearplay study` in a fresh process, warm numba cache; wall includes start-up, the nominal run, "
         "the figures and the files; the run phase is the time from the first to the last run):", "",
         "| study | runs | wall | run phase | per run | peak RSS | note |", "|---|---|---|---|---|---|---|"]
    for r in rep.get("studies", []):
        if r.get("error"):
            L.append(f"| {r['label']} | - | - | - | - | - | {r['error']} |")
            continue
        ex = r["execution"]
        note = f"Dask overhead {r['overhead_per_run'] * 1e3:+.1f} ms per run" if "overhead_per_run" in r else ""
        L.append(f"| {r['label']} | {r['runs']} ({r['ok']} ok) | {r['wall']:.1f} s | {ex['wall_s']:.1f} s | "
                 f"{_ms(ex['wall_s'] / max(1, r['runs']))} | {r['peak_mb']:.0f} MB | {note} |")
    return L


def run_bench(quick: bool = False, log=print) -> dict:
    """Run every measurement; returns a dict for :func:`to_markdown`."""
    from gearplay.sim.run import simulate

    dur = 5.0 if quick else 100.0
    reps = 3 if quick else 5
    ref_dur_sampled = 1.0 if quick else dur
    pc_dur = 2.0 if quick else dur
    n_batch = 16 if quick else 1000
    rep = {"quick": quick, "machine": machine(), "duration": dur, "rows": [], "batch": [], "startup": {}, "notes": []}
    rows = rep["rows"]
    t_start = time.perf_counter()

    # -- sampled-data, 10 kHz -----------------------------------------------------------
    sc_s = test1(dur, 10000.0)
    log(f"[bench] sampled 10 kHz, {dur:g} s ...")
    simulate(sc_s)  # load / compile
    w_fast, r_fast = _timed(lambda: simulate(sc_s), reps)
    rows.append(_row("gearplay sampled (fast path)", "sampled 10 kHz", w_fast, w_fast))
    _engine_run(test1(0.01, 10000.0), True)  # compile the exact-path entry point
    w_exact, r_exact = _timed(lambda: _engine_run(sc_s, True), max(1, reps // 2))
    rows.append(_row("gearplay sampled, exact path only", "sampled 10 kHz", w_exact, w_fast, _compare(r_exact, r_fast),
                     "every sample on the exact path (the original per-sample algorithm; benchmarks/check_baseline.py compares it with the original engine); accuracy: vs the fast path"))
    rows[0]["acc_exact"] = _compare(r_fast, r_exact)

    def sampled_ref():
        from gearplay.sim.scipy_engine import simulate_reference

        scr = test1(ref_dur_sampled, 10000.0)
        w, r = _timed(lambda: simulate_reference(scr))
        ours = simulate(scr)
        w_ours, _ = _timed(lambda: simulate(scr), reps)
        rows[0]["acc"] = _compare(ours, r)
        rows[0]["acc_horizon"] = ref_dur_sampled
        note = "tight reference for the sampled rows (one solve_ivp per sample)"
        if ref_dur_sampled != dur:
            note += "; ratio to ours over the same horizon"
        return _row("scipy DOP853 rtol 1e-11 (reference_engine)", "sampled 10 kHz", w, w_ours, None, note,
                    scenario=f"Test 1 (paper contact), {ref_dur_sampled:g} s")

    # -- continuous-time control ---------------------------------------------------------------
    sc_c = test1(dur, 0.0)
    log(f"[bench] continuous, {dur:g} s ...")
    cont = {}

    def ours_cont():
        simulate(sc_c)
        w, r = _timed(lambda: simulate(sc_c), reps)
        cont["w"], cont["r"] = w, r
        return _row("gearplay continuous (DOPRI5)", "continuous", w, w, None, f"rtol {sc_c.simulation.rtol:g}, atol {sc_c.simulation.atol:g}")

    rows.append(_try_row("gearplay continuous (DOPRI5)", "continuous", ours_cont))

    def ours_cont_sparse():
        sc10 = replace(sc_c, simulation=replace(sc_c.simulation, output_rate=10.0))
        simulate(sc10)
        w, _ = _timed(lambda: simulate(sc10), reps)
        return _row("gearplay continuous (DOPRI5), output at 10 Hz", "continuous", w, cont.get("w"), None,
                    "the same integration; 1,001 output rows instead of 100,001 (each row evaluates the law "
                    "and the load torque)")

    rows.append(_try_row("gearplay continuous (DOPRI5), output at 10 Hz", "continuous", ours_cont_sparse))

    _bench_batches(rep, quick, n_batch, log), _bench_studies(rep, quick, log)

    # the slow references after all of our timings (their minutes of Python leave the process slower)
    log("[bench] sampled reference (scipy DOP853, one solve_ivp per sample) ...")
    rows.append(_try_row("scipy DOP853 rtol 1e-11 (reference_engine)", "sampled 10 kHz", sampled_ref,
                         scenario=f"Test 1 (paper contact), {ref_dur_sampled:g} s"))

    def tight_cont():
        from gearplay.sim.scipy_engine import simulate_reference

        w, r = _timed(lambda: simulate_reference(sc_c))
        cont["ref"] = r
        if "r" in cont:
            for row in rows:
                if row["method"] == "gearplay continuous (DOPRI5)":
                    row["acc"] = _compare(cont["r"], r)
        return _row("scipy DOP853 rtol 1e-11 (reference_engine)", "continuous", w, cont.get("w"), None, "tight reference for the continuous rows")

    rows.append(_try_row("scipy DOP853 rtol 1e-11 (reference_engine)", "continuous", tight_cont))
    for method in ("RK45", "LSODA"):
        def scipy_row(method=method):
            with _reference_method(method, 1e-8, 1e-10) as sim_ref:
                w, r = _timed(lambda: sim_ref(sc_c))
            acc = _compare(r, cont["ref"]) if "ref" in cont else None
            return _row(f"scipy {method} rtol 1e-8 + events (reference_engine)", "continuous", w, cont.get("w"), acc, "atol 1e-10")

        log(f"[bench] scipy {method} ...")
        rows.append(_try_row(f"scipy {method} rtol 1e-8 + events (reference_engine)", "continuous", scipy_row))

    # -- python-control (rigid variant, compliant play) -----------------------------------------
    def pc_row():
        import control  # noqa: F401  (optional dependency: reported as failed if absent)

        from gearplay.sim.scipy_engine import simulate_reference

        scr = test1(pc_dur, 0.0, contact="rigid")
        ref = simulate_reference(scr)
        simulate(scr)
        w_ours, r_ours = _timed(lambda: simulate(scr), reps)
        w, r = _timed(lambda: _pc_run(scr, ref.t))
        acc = _compare(r, ref)
        acc["max_event_err"] = None
        acc["no_events"] = True
        note = (f"no events: compliant play k = {PC_STIFFNESS:g} N m/rad, zeta = {PC_ZETA:g}, {PC_METHOD} "
                f"rtol {PC_RTOL:g}, max_step {PC_MAX_STEP:g} s; ours on the same scenario: {w_ours * 1e3:.1f} ms, "
                f"max state err {_compare(r_ours, ref)['max_state_err']:.1e}")
        return _row("python-control input_output_response", "continuous", w, w_ours, acc, note,
                    scenario=f"Test 1, rigid contact, {pc_dur:g} s")

    log("[bench] python-control ...")
    rows.append(_try_row("python-control input_output_response", "continuous", pc_row,
                         scenario=f"Test 1, rigid contact, {pc_dur:g} s"))

    _bench_startup(rep, quick, dur, log), bench_realistic(rep, quick, log)
    rows.sort(key=lambda r: r["mode"] != "sampled 10 kHz")  # stable: sampled rows first
    rep["elapsed"] = time.perf_counter() - t_start
    return rep


# ----------------------------------------------------------------------------
# output
# ----------------------------------------------------------------------------
def _ms(x):
    """A wall time for the tables: ms below 10 s, s above; ``-`` if not measured."""
    if x is None:
        return "-"
    return f"{x * 1e3:.1f} ms" if x < 10 else f"{x:.1f} s"


def _e(x):
    """An error for the tables: 2 significant digits in exponent form; ``-`` if not measured."""
    return "-" if x is None else f"{x:.1e}"


def to_markdown(rep: dict) -> str:
    m = rep["machine"]
    v = m["versions"]
    L = []
    L.append(f"# gearplay bench{' (--quick)' if rep['quick'] else ''}")
    L.append("")
    L.append(f"Machine: {m['cpu']}, {m['cores']} cores ({m['usable_cores']} usable), {m['platform']}; "
             f"python {v['python']}, numba {v['numba']}, numpy {v['numpy']}, scipy {v['scipy']}, control {v['control']}."
             + (f" Load average at start: {', '.join(f'{x:.2f}' for x in m['loadavg'])}." if m.get("loadavg") else ""))
    L.append("")
    L.append(f"Paper Test 1 (Table 2 plant, paper contact rule, literal reading, Table 4 bounds), {rep['duration']:g} s simulated, "
             "output at 1 kHz. Wall time per run (min over repeats for ours); *ratio* = wall / wall of our engine of the same "
             "mode in this process; accuracy against the tight reference of the same mode (max |state difference| over the "
             "output samples, max |event time difference| over the matched events).")
    L.append("")
    L.append("| method | mode | scenario | wall / run | ratio | max state err | max event-time err | events | notes |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for r in rep["rows"]:
        ratio = "-" if r["wall"] is None or not r.get("ratio_to") else f"{r['wall'] / r['ratio_to']:.3g}"
        a = r.get("acc") or {}
        ev = "-"
        if a.get("no_events"):
            ev = f"none (ref: {a['n_events_ref']})"
        elif a:
            ev = f"{a['n_events']} vs {a['n_events_ref']}" + ("" if a.get("events_match", True) else f" (types differ after {a.get('n_matched')})")
        note = r.get("note", "")
        if r.get("acc_horizon") and r["acc_horizon"] != rep["duration"]:
            note = (note + "; " if note else "") + f"accuracy over the first {r['acc_horizon']:g} s"
        if r.get("acc_exact"):
            ae = r["acc_exact"]
            note = (note + "; " if note else "") + f"vs exact path: state {_e(ae['max_state_err'])}, events {_e(ae.get('max_event_err'))}"
        L.append(f"| {r['method']} | {r['mode']} | {r['scenario']} | {_ms(r['wall'])} | {ratio} | "
                 f"{_e(a.get('max_state_err'))} | {_e(a.get('max_event_err'))} | {ev} | {note} |")
    L.append("")
    L.append("Batches (`gearplay.studies.batch.simulate_batch`, Test 1 with J_m spread over +/-10 %):")
    L.append("")
    L.append("| mode | runs x duration | output | workers | backend | wall | per run | runs/s | failed |")
    L.append("|---|---|---|---|---|---|---|---|---|")
    for b in rep["batch"]:
        head = (f"| {b['mode']} | {b['runs']} x {b['duration']:g} s | {b.get('output_rate', 1000.0):g} Hz | "
                f"{b['workers']} | {b['backend']} |")
        if b.get("wall") is None:
            L.append(f"{head} - | - | - | {b.get('error')} |")
            continue
        L.append(f"{head} {b['wall']:.2f} s | {_ms(b['wall'] / b['runs'])} | {b['runs'] / b['wall']:.1f} | {b['failed']} |")
    L += _studies_markdown(rep) + realistic_markdown(rep)
    L.append("")
    st = rep["startup"]
    L.append("Start-up and memory (fresh subprocesses):")
    L.append("")
    for label in ("sampled", "continuous"):
        for kind in ("cold", "warm"):
            d = st.get(f"{kind}_{label}")
            if d:
                L.append(f"* first {label} run, {kind} numba cache: {d['first_call']:.2f} s (+ {d['import']:.2f} s imports)")
            elif kind == "cold" and rep["quick"]:
                L.append(f"* first {label} run, cold numba cache: not measured with --quick")
        if st.get(f"error_{label}"):
            L.append(f"* {label}: {st[f'error_{label}']}")
    if st.get("help") is not None:
        L.append(f"* `gearplay --help`: {st['help'] * 1e3:.0f} ms")
    mem = st.get("memory")
    if mem:
        L.append(f"* one {mem['duration']:g} s sampled run, 1 kHz output ({mem['rows']} rows): peak RSS {mem['peak']:.0f} MB; "
                 f"the process after imports and loading the compiled engine: {mem['rss_before']:.0f} MB; the run's result "
                 f"arrays: {mem['data_mb']:.1f} MB")
    elif st.get("memory_error"):
        L.append(f"* memory: {st['memory_error']}")
    L.append("")
    L.append("What bounds each figure, and the targets: docs/performance.md.")
    L.append("")
    L.append(f"Benchmark wall time: {rep['elapsed']:.0f} s.")
    L.append("")
    return "\n".join(L)


def main(args) -> int:
    """``gearplay bench [--quick] [--out FILE]``."""
    quick = bool(getattr(args, "quick", False))
    out = getattr(args, "out", None)
    if out is not None:
        _check_out_file(out)  # before an hour of benchmarking, not after
    rep = run_bench(quick=quick, log=lambda s: print(s, file=sys.stderr, flush=True))
    md = to_markdown(rep)
    print(md)
    if out is not None:
        atomic_write_text(out, md)
        print(f"wrote {out}", file=sys.stderr)
    return 0


def _check_out_file(out: str) -> None:
    """``--out FILE``: not blank, not a folder, in an existing writable folder (CLIError otherwise)."""
    from gearplay.apps.cli import CLIError

    if not out.strip():
        raise CLIError(f"--out: must be a file path, got {out!r}")
    if os.path.isdir(out):
        raise CLIError(f"--out {out}: is a directory, not a file")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise CLIError(f"--out {out}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise CLIError(f"--out {out}: folder {parent} is not writable")
