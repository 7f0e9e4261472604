"""``gearplay compile``: fill numba's cache for the loops a session will use, in parallel.

A loop is compiled on its first call, per engine (sampled, continuous) and
controller kind (tens of seconds each; docs/performance.md), and
cached on disk (numba's ``__pycache__`` next to the sources, or
``NUMBA_CACHE_DIR``). On a fresh machine, a container image or a cluster
node, this command does those first calls ahead of time: one subprocess per
(engine, kind), ``--workers`` at a time, each running a 1 ms simulation of
that pair (the real entry points, so exactly what a later run loads). Items
already cached take about a second (the load). A loop is compiled per
(engine, controller kind, contact model): ``--contacts`` (default all) says
which contact models; the measurement chain and friction are run-time stages
of the same loop.

    gearplay compile                          # both engines, paper-smc and hybrid-smc, every contact model
    gearplay compile --controllers all --engines sampled --contacts rigid,elastic
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

__all__ = ["main", "warm", "plan"]

ENGINES = ("sampled", "continuous")
DEFAULT_KINDS = ("paper-smc", "hybrid-smc")

_CHILD = (
    "import json, sys, time; t0 = time.perf_counter(); "
    "from gearplay.apps.precompile import warm; "
    "skip = warm(sys.argv[1], sys.argv[2], sys.argv[3]); "
    "print(json.dumps({'wall': time.perf_counter() - t0, 'skip': skip}))"
)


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


def plan(engines_text: str, kinds_text: str, contacts_text: str = "all") -> list[tuple[str, str, str]]:
    """The (engine, kind, contact) triples of ``--engines`` / ``--controllers`` / ``--contacts``; ValueError
    naming the bad item."""
    from gearplay.control.registry import kind_names
    from gearplay.model.contact import CONTACTS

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


def main(args) -> int:
    """``gearplay compile``: warm the numba cache for the ``--engines`` x ``--controllers`` pairs; 1 if one failed."""
    jobs = plan(args.engines, args.controllers, getattr(args, "contacts", "all"))
    workers = args.workers
    if workers is None:
        from gearplay.studies.batch import default_workers

        workers = default_workers()
    if workers < 1:
        raise ValueError(f"--workers: must be a positive integer, got {workers}")
    cache = os.environ.get("NUMBA_CACHE_DIR") or "numba's default (__pycache__ next to the sources)"
    print(f"gearplay compile: {len(jobs)} loop(s), {workers} at a time; cache: {cache}")
    t0 = time.perf_counter()
    pending = list(jobs)
    running: list = []
    try:
        failed = _drain(pending, running, workers)
    except BaseException:  # Ctrl-C: end the compiles still running (their cache entries are written atomically)
        for *_, p in running:
            p.kill()
            p.wait()
        raise
    print(f"done in {time.perf_counter() - t0:.1f} s")
    return 1 if failed else 0


def _drain(pending: list, running: list, workers: int) -> int:
    """Run the (engine, kind) jobs of ``pending``, ``workers`` subprocesses at a time; the number that failed."""
    failed = 0
    while pending or running:
        while pending and len(running) < workers:
            e, k, c = pending.pop(0)
            p = subprocess.Popen([sys.executable, "-c", _CHILD, e, k, c], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True)
            running.append((e, f"{k} {c}", p))
        e, k, p = running[0]
        out, err = p.communicate()
        running.pop(0)
        if p.returncode == 0:
            rep = json.loads(out.strip().splitlines()[-1])
            if rep["skip"]:
                print(f"  {e:<10} {k:<20} skipped: {rep['skip']}")
            else:
                print(f"  {e:<10} {k:<20} {rep['wall']:6.1f} s")
        else:
            failed += 1
            last = (err.strip().splitlines() or ["no output"])[-1]
            print(f"  {e:<10} {k:<20} FAILED: {last}", file=sys.stderr)
    return failed
