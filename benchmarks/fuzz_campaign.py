"""Fuzz campaign: seeded random scenarios through every entry path, classified (docs/reliability.md).

    PYTHONPATH=src python benchmarks/fuzz_campaign.py --cases 10000 --seed 1 --out campaign.md

Cases (benchmarks/fuzz_cases.py) are drawn over every documented key of every built-in scenario,
inside the documented ranges, on their edges and outside them, on the loader path (overrides, TOML
text), on scenarios built in code (``dataclasses.replace`` + ``gearplay.simulate``) and through the
CLI (``gearplay run ... --set ...`` in a subprocess). The library cases run in one long-lived child
process fed through a pipe; a case that does not answer within ``--limit`` seconds is a ``hang``
(the child is killed and a fresh one started). Each case is ``ok``, ``rejected`` (a clean one-line
rejection), ``unhandled`` (any other exception, a dead worker, a CLI traceback or a wrong exit
status), ``hang`` or ``nonsense`` (a finished run that breaks an invariant of
gearplay.results.invariants). The report: counts per class and entry path, the speed, and a
reproducer for every case that is neither ok nor rejected. Exit status 1 if there is one.

Options: ``--case I`` runs case I of the seed alone and prints its reproducer and class.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import select
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import fuzz_cases as fc  # noqa: E402

#: wall-clock limit of one case [s] (a valid case costs milliseconds on a warm cache)
LIMIT = 30.0
#: the combinations run once before the campaign (outside the limit) so that every compiled loop is loaded
WARM = [(kind, contact, rate) for kind in ("paper-smc", "hybrid-smc", "pid", "none", "keeper")
        for contact in ("rigid", "paper", "elastic") for rate in (10000.0, 0.0)]


# ----------------------------------------------------------------------------
# the worker: one child process, JSON lines in and out
# ----------------------------------------------------------------------------
def worker_main() -> int:
    """The child: reads one JSON request per line from stdin, answers one JSON line on the protocol fd."""
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # anything the library prints goes to stderr, not into the protocol
    import gearplay  # noqa: F401
    import gearplay.results.measures  # noqa: F401
    import gearplay.sim.run  # noqa: F401

    proto.write(json.dumps({"ready": True}) + "\n")
    for line in sys.stdin:
        req = json.loads(line)
        t0 = time.perf_counter()
        if req["op"] == "warm":
            cls, detail = fc.run_case(warm_case(*req["combo"]))
        else:
            cls, detail = fc.run_case(req["case"])
        proto.write(json.dumps({"cls": cls, "detail": detail, "seconds": time.perf_counter() - t0}) + "\n")
    return 0


def warm_case(kind: str, contact: str, rate: float) -> dict:
    """A loader case that runs the compiled loop of (kind, contact, rate)."""
    keys = [["simulation.duration", 0.01], ["controller.kind", kind], ["controller.sample_rate", rate]]
    name = "elastic-test1" if contact == "elastic" else "physical-test1"
    if contact == "paper":
        keys.append(["plant.contact", "paper"])
    return {"index": -1, "path": "loader", "scenario": name, "family": "warm", "keys": keys}


class Worker:
    """The long-lived child process that runs the library cases, restarted after a hang or a crash."""

    def __init__(self, log):
        self.log = log
        self.proc = None
        self.restarts = 0
        self._start()

    def _start(self):
        self.proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--worker"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self.log, text=True, bufsize=1)
        ready = self.proc.stdout.readline()
        if not ready:
            raise RuntimeError("fuzz worker did not start (see its log)")

    def _restart(self):
        self.kill()
        self.restarts += 1
        self._start()

    def kill(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()  # the child this object started, by its handle
        if self.proc is not None:
            self.proc.wait()

    def request(self, req: dict, limit: float | None) -> dict:
        """Send one request; its answer, ``hang`` after ``limit`` seconds, ``unhandled`` if the child died."""
        t0 = time.perf_counter()
        try:
            self.proc.stdin.write(json.dumps(req) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            self._restart()
            return self.request(req, limit)
        ready, _, _ = select.select([self.proc.stdout], [], [], limit)
        if not ready:
            self._restart()
            return {"cls": "hang", "detail": f"no answer within {limit:g} s", "seconds": time.perf_counter() - t0}
        line = self.proc.stdout.readline()
        if not line:
            rc = self.proc.wait()
            self._restart()
            return {"cls": "unhandled", "detail": f"the worker process died (exit status {rc})",
                    "seconds": time.perf_counter() - t0}
        return json.loads(line)


# ----------------------------------------------------------------------------
# CLI cases
# ----------------------------------------------------------------------------
def run_cli_case(case: dict, limit: float) -> dict:
    """``gearplay run`` of a cli case in a subprocess (its own temporary folder as the working folder)."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "out")
        cmd = [sys.executable, "-m", "gearplay.apps.cli", *fc.cli_args(case, out)]
        try:
            p = subprocess.run(cmd, cwd=d, capture_output=True, text=True, timeout=limit)
        except subprocess.TimeoutExpired:
            return {"cls": "hang", "detail": f"gearplay run did not end within {limit:g} s",
                    "seconds": time.perf_counter() - t0}
        wrote = os.path.isfile(os.path.join(out, "trajectory.csv"))
        cls, detail = fc.classify_cli(p.returncode, p.stderr, wrote)
    return {"cls": cls, "detail": detail, "seconds": time.perf_counter() - t0}


# ----------------------------------------------------------------------------
# the campaign
# ----------------------------------------------------------------------------
def campaign(n_cases: int, seed: int, *, limit: float = LIMIT, cli_share: float = 0.04, first: int = 0,
             progress=None, log=None) -> dict:
    """Run cases ``first .. first + n_cases - 1`` of ``seed``; returns the records and the timings."""
    log = log or subprocess.DEVNULL
    worker = Worker(log)
    records = []
    try:
        t0 = time.perf_counter()
        for combo in WARM:
            worker.request({"op": "warm", "combo": combo}, None)
        t_warm = time.perf_counter() - t0
        t1 = time.perf_counter()
        for i in range(first, first + n_cases):
            case = fc.draw_case(seed, i, cli_share=cli_share)
            if case["path"] == "cli":
                rep = run_cli_case(case, limit * 2)  # a fresh process also imports and loads the compiled loops
            else:
                rep = worker.request({"op": "case", "case": case}, limit)
            records.append({**case, **rep})
            if progress and (len(records) % progress == 0):
                counts = collections.Counter(r["cls"] for r in records)
                print(f"  {len(records)} cases, {time.perf_counter() - t1:.0f} s: {dict(counts)}", file=sys.stderr,
                      flush=True)
        wall = time.perf_counter() - t1
    finally:
        worker.kill()
    return {"records": records, "wall_s": wall, "warm_s": t_warm, "restarts": worker.restarts, "seed": seed,
            "limit": limit}


def reproducer(r: dict) -> str:
    """Python (or a command line) that replays record ``r``."""
    keys = r["keys"]
    if r["path"] == "cli":
        return "gearplay " + " ".join(a if " " not in a else repr(a) for a in fc.cli_args(r, "OUT"))
    if r["path"] == "code":
        lines = [f"sc = load_scenario({r['scenario']!r}, {{{keys[0][0]!r}: {keys[0][1]!r}}})"]
        lines += [f"sc = put(sc, {k!r}, {v!r})  # benchmarks/fuzz_cases.put: dataclasses.replace" for k, v in keys[1:]]
        return "\n".join(lines + ["gearplay.simulate(sc)"])
    ov = "{" + ", ".join(f"{k!r}: {v!r}" for k, v in keys) + "}"
    via = "  # written as TOML text and loaded from the file" if r["path"] == "toml" else ""
    return f"gearplay.simulate(load_scenario({r['scenario']!r}, {ov})){via}"


def report(res: dict) -> str:
    """The campaign as markdown: counts per class and path, speed, reproducers."""
    recs = res["records"]
    n = len(recs)
    by = collections.Counter((r["path"], r["cls"]) for r in recs)
    lines = [f"# Fuzz campaign: {n} cases, seed {res['seed']}", "",
             f"Wall time {res['wall_s']:.1f} s ({n / max(res['wall_s'], 1e-9):.1f} cases/s; warm-up "
             f"{res['warm_s']:.1f} s before it), limit {res['limit']:g} s per case, {res['restarts']} worker "
             f"restart(s).", "", "| entry path | " + " | ".join(fc.CLASSES) + " | total |",
             "| --- |" + " ---: |" * (len(fc.CLASSES) + 1)]
    for path in fc.PATHS + ("all",):
        row = [sum(v for (p, c), v in by.items() if c == cls and path in (p, "all")) for cls in fc.CLASSES]
        lines.append(f"| {path} | " + " | ".join(str(x) for x in row) + f" | {sum(row)} |")
    fam = collections.Counter((r["family"], r["cls"]) for r in recs)
    lines += ["", "| family | " + " | ".join(fc.CLASSES) + " |", "| --- |" + " ---: |" * len(fc.CLASSES)]
    for f in sorted({f for f, _ in fam}):
        lines.append(f"| {f} | " + " | ".join(str(fam[(f, c)]) for c in fc.CLASSES) + " |")
    ok = [dict(kv.split("=") for kv in r["detail"].split()) for r in recs if r["cls"] == "ok" and r["detail"]]
    if ok:
        lines += ["", f"What the {len(ok)} finished library runs exercised (each checked against every invariant):", "",
                  "| | runs |", "| --- | ---: |"]
        for field in ("engine", "contact", "kind"):
            for v, c in sorted(collections.Counter(o[field] for o in ok).items()):
                lines.append(f"| {field} = {v} | {c} |")
        lines += [f"| with contact rows | {sum(int(o['contact_rows']) > 0 for o in ok)} |",
                  f"| with events | {sum(int(o['events']) > 0 for o in ok)} |",
                  f"| passive (energy checked) | {sum(o['passive'] == '1' for o in ok)} |",
                  f"| measurement / actuation chain | {sum(o['chain'] == '1' for o in ok)} |",
                  f"| friction | {sum(o['friction'] == '1' for o in ok)} |"]
    keys = collections.Counter(k for r in recs for k, _ in r["keys"][1:])
    secs = [r["seconds"] for r in recs]
    lines += ["", f"{len(keys)} distinct keys fuzzed; slowest case {max(secs, default=0):.2f} s, median "
              f"{sorted(secs)[len(secs) // 2] if secs else 0:.4f} s.", ""]
    bad = [r for r in recs if r["cls"] not in ("ok", "rejected")]
    lines.append(f"## Findings ({len(bad)})")
    for r in bad:
        lines += ["", f"### case {r['index']}: {r['cls']} ({r['path']}, {r['scenario']}, {r['seconds']:.2f} s)", "",
                  f"{r['detail']}", "", "```", reproducer(r), "```"]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=300)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--first", type=int, default=0, help="index of the first case")
    ap.add_argument("--limit", type=float, default=LIMIT, help="wall-clock limit of one case [s]")
    ap.add_argument("--cli-share", type=float, default=0.04, help="share of cases run through the CLI")
    ap.add_argument("--case", type=int, default=None, help="run this one case and print it")
    ap.add_argument("--out", default=None, help="write the markdown report here (else print it)")
    ap.add_argument("--json", default=None, help="write every case and its class here (JSON lines)")
    ap.add_argument("--log", default=None, help="the worker's stderr goes here (default: discarded)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker_main()
    if args.case is not None:
        case = fc.draw_case(args.seed, args.case, cli_share=args.cli_share)
        print(reproducer(case))
        rep = run_cli_case(case, args.limit * 2) if case["path"] == "cli" else dict(
            zip(("cls", "detail"), fc.run_case(case)))
        print(rep["cls"], rep["detail"])
        return 0 if rep["cls"] in ("ok", "rejected") else 1
    log = open(args.log, "w") if args.log else None
    res = campaign(args.cases, args.seed, limit=args.limit, cli_share=args.cli_share, first=args.first,
                   progress=max(1, args.cases // 20), log=log)
    text = report(res)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            for r in res["records"]:
                fh.write(json.dumps(r) + "\n")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    print(text if not args.out else text.split("## Findings")[0] + f"(findings: {args.out})")
    return 0 if all(r["cls"] in ("ok", "rejected") for r in res["records"]) else 1


if __name__ == "__main__":
    sys.exit(main())
