"""``gearplay compile``: fill numba's cache for the loops a session will use, in parallel.

A loop is compiled on its first call, per engine (sampled, continuous),
controller kind and contact model (seconds each, tens for the first one of a
process; docs/performance.md), and cached on disk (numba's ``__pycache__``
next to the sources, or ``NUMBA_CACHE_DIR``). On a fresh machine, a
container image or a cluster node, this command does those first calls ahead
of time: ``--workers`` subprocesses, each running a 1 ms simulation of its
share of the loops one after the other (the real entry points, so exactly
what a later run loads; one process compiles the helpers its loops share
once). Items already cached take a fraction of a second (the load). The
measurement chain and friction are run-time stages of the same loop.

    gearplay compile                          # both engines, paper-smc and hybrid-smc, every contact model
    gearplay compile --controllers all --engines sampled --contacts rigid,elastic
    gearplay compile --loops sampled:pid:rigid,continuous:none:paper   # these loops only

Measured on a fresh cache (2026-12-24, 2 cores): the 18 built-in loops of the test suite in
106 s with ``--workers 2`` (docs/performance.md); ``make test`` does not warm them first, since its two workers, compiling
as they go, overlap the compiles with the other worker's tests (4 min 30 s against 106 s + 3 min 4 s).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

__all__ = ["main", "warm", "plan", "child"]

ENGINES = ("sampled", "continuous")
DEFAULT_KINDS = ("paper-smc", "hybrid-smc")

_CHILD = "import sys; from gearplay.apps.precompile import child; sys.exit(child(sys.argv[1:]))"


def warm(engine: str, kind: str, contact: str = "rigid") -> str | None:
    """Run a 1 ms simulation of controller ``kind`` with contact model ``contact`` on ``engine``
    (compiles or loads its loop).

    Returns None, or why the pair does not exist (the scenario check's
    message, e.g. a sampled-data design on the continuous engine).
    """
    from dataclasses import replace

    from gearplay.model.config import ControllerConfig, Scenario, SimulationConfig
    from gearplay.model.contact import uses_mesh
    from gearplay.model.params import paper_table2
    from gearplay.sim.run import simulate

    rate = 10000.0 if engine == "sampled" else 0.0
    # a torque limit: hybrid-smc plans from it; the loop compiled is the same with or without one
    ctrl = ControllerConfig(kind=kind, sample_rate=rate, torque_limit=5.0)
    try:
        plant = replace(paper_table2(), contact=contact, **(dict(mesh_stiffness=1e4, mesh_damping=1.0)
                                                           if uses_mesh(contact) else {}))
        sc = Scenario(f"warm-{engine}-{kind}-{contact}", plant, ctrl, simulation=SimulationConfig(duration=1e-3))
        simulate(sc)
    except ValueError as exc:
        return " ".join(str(exc).split())
    return None


def plan(engines_text: str, kinds_text: str, contacts_text: str = "all", loops_text: str | None = None
         ) -> list[tuple[str, str, str]]:
    """The (engine, kind, contact) triples of ``--engines`` / ``--controllers`` / ``--contacts``, or the
    ``engine:kind:contact`` items of ``--loops`` (which replaces the three); ValueError naming the bad item."""
    from gearplay.control.registry import kind_names
    from gearplay.model.contact import CONTACTS

    if loops_text is not None:
        out = []
        for item in (x.strip() for x in loops_text.split(",")):
            if not item:
                continue
            parts = item.split(":")
            if len(parts) != 3:
                raise ValueError(f"--loops: {item!r} is not ENGINE:KIND:CONTACT")
            for x, allowed, what in zip(parts, (ENGINES, kind_names(), tuple(CONTACTS)), ("engine", "kind", "contact")):
                if x not in allowed:
                    raise ValueError(f"--loops: {item!r}: unknown {what} {x!r} (one of {', '.join(allowed)})")
            out.append(tuple(parts))
        if not out:
            raise ValueError("--loops: empty list")
        return list(dict.fromkeys(out))

    def items(text, allowed, flag):
        if text.strip() == "all":
            return list(allowed)
        out = [x.strip() for x in text.split(",") if x.strip()]
        if not out:
            raise ValueError(f"{flag}: empty list")
        for x in out:
            if x not in allowed:
                raise ValueError(f"{flag}: unknown {x!r} (one of {', '.join(allowed)}, or all)")
        return list(dict.fromkeys(out))

    engines = items(engines_text, ENGINES, "--engines")
    kinds = items(kinds_text, kind_names(), "--controllers")
    contacts = items(contacts_text, tuple(CONTACTS), "--contacts")
    return [(e, k, c) for e in engines for k in kinds for c in contacts]


def child(items: list[str]) -> int:
    """Warm the loops ``items`` (``ENGINE:KIND:CONTACT``) one after the other in this process.

    Prints one JSON line per item as it ends: ``{"item", "wall"[s], "skip"}`` or ``{"item", "error"}``.
    """
    for item in items:
        t0 = time.perf_counter()
        try:
            rep = {"item": item, "skip": warm(*item.split(":"))}
        except Exception as exc:  # reported by the parent, the other items still compile
            rep = {"item": item, "error": " ".join(f"{type(exc).__name__}: {exc}".split())}
        rep["wall"] = time.perf_counter() - t0
        print(json.dumps(rep), flush=True)
    return 0


def main(args) -> int:
    """``gearplay compile``: warm the numba cache for the planned loops; 1 if one failed."""
    jobs = plan(args.engines, args.controllers, getattr(args, "contacts", "all"), getattr(args, "loops", None))
    workers = args.workers
    if workers is None:
        from gearplay.studies.batch import default_workers

        workers = default_workers()
    if workers < 1:
        raise ValueError(f"--workers: must be a positive integer, got {workers}")
    workers = min(workers, len(jobs))
    cache = os.environ.get("NUMBA_CACHE_DIR") or "numba's default (__pycache__ next to the sources)"
    print(f"gearplay compile: {len(jobs)} loop(s), {workers} at a time; cache: {cache}")
    t0 = time.perf_counter()
    procs: list = []
    try:
        failed = _drain(jobs, workers, procs)
    except BaseException:  # Ctrl-C: end the compiles still running (their cache entries are written atomically)
        for p in procs:
            p.kill()
            p.wait()
        raise
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 1 if failed else 0


def _report(rep: dict) -> bool:
    """Print one item's line; True if it failed."""
    e, k, c = rep["item"].split(":")
    what = f"  {e:<10} {k + ' ' + c:<20}"
    if "error" in rep:
        print(f"{what} FAILED: {rep['error']}", file=sys.stderr)
        return True
    print(f"{what} skipped: {rep['skip']}" if rep["skip"] else f"{what} {rep['wall']:6.1f} s", flush=True)
    return False


def _drain(jobs: list, workers: int, procs: list) -> int:
    """Compile ``jobs`` in ``workers`` subprocesses (item i in process i mod workers, in order), printing each
    item as it ends; the number that failed. ``procs`` receives the subprocesses (to kill them on Ctrl-C)."""
    import queue
    import threading

    lines: queue.Queue = queue.Queue()
    errs: list = [[] for _ in range(workers)]
    for i in range(workers):
        items = [":".join(j) for j in jobs[i::workers]]
        p = subprocess.Popen([sys.executable, "-c", _CHILD, *items], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
        procs.append(p)
        threading.Thread(target=lambda p=p: [lines.put(x) for x in p.stdout] + [lines.put(None)], daemon=True).start()
        threading.Thread(target=lambda p=p, e=errs[i]: e.extend(p.stderr), daemon=True).start()
    failed, reported, open_streams = 0, set(), workers
    while open_streams:
        line = lines.get()
        if line is None:
            open_streams -= 1
            continue
        try:
            rep = json.loads(line)
        except ValueError:  # something the compile printed on stdout
            continue
        reported.add(rep["item"])
        failed += _report(rep)
    for i, p in enumerate(procs):
        p.wait()
        lost = [":".join(j) for j in jobs[i::workers] if ":".join(j) not in reported]
        if lost:  # the process died (e.g. a crash inside the compiler): its remaining items failed
            last = ([x.strip() for x in errs[i] if x.strip()] or [f"exit status {p.returncode}"])[-1]
            for item in lost:
                failed += _report({"item": item, "error": last})
    return failed
