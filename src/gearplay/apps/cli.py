"""The ``gearplay`` command-line interface.

Subcommands::

    gearplay scenarios                       list the built-in scenarios
    gearplay show NAME|FILE [--set k=v ...]  print the resolved scenario (TOML)
    gearplay run NAME|FILE [--set k=v ...] --out DIR [--no-plot]
    gearplay paper --out DIR [--duration S] [--quick]
    gearplay compare SCENARIO --controllers a,b,c [--set k=v ...] --out DIR
    gearplay bench [--quick] [--out FILE]
    gearplay study SCENARIO [--corners|--sweep K=..|--sobol N|--worst-case] [--draws N] [--require ..] --out DIR
    gearplay tune SCENARIO --metric KEY [--keys K,..] [--stat worst|q95|mean] [--require ..] [--budget N] --out DIR
    gearplay compile [--engines E,..|all] [--controllers K,..|all] [--contacts C,..|all] [--loops E:K:C,..]
                     [--workers W]
    gearplay analyze SCENARIO --out DIR [--controller KIND] [--band F1:F2] [--set k=v ...]
    gearplay experiment SCENARIO --out DIR [--duration S]
    gearplay identify LOG --out DIR [--model rigid|elastic] [--no-friction] [--fix K=V ..] [--scenario BASE]

Bad input (an invalid scenario or ``--set``, a failed simulation, an unusable
``--out``) is reported as one line ``gearplay: <message>`` on stderr with exit
status 2; Ctrl-C as the one line ``gearplay: interrupted`` with exit status 130,
``--out`` left as it was. Heavy modules (numpy, numba, matplotlib, the engine) are imported
inside the command functions only, so ``gearplay --help`` stays fast.
"""

from __future__ import annotations

import argparse
import os
import sys

from gearplay.textio import atomic_write_text, fmt_num, json_dumps

__all__ = ["main", "build_parser", "CLIError", "check_out_dir", "clean_stale_tmp", "write_outputs"]

RUN_FILES = ("trajectory.csv", "events.csv", "metrics.json", "scenario.toml", "summary.png")


class CLIError(Exception):
    """A user error detected by the CLI itself (reported as one line, exit 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of usage + error
        self.exit(2, f"gearplay: {message} (see '{self.prog} --help')\n")


# ----------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------
def _overrides(items) -> dict:
    from gearplay.scenario import parse_overrides

    return parse_overrides(items)


def path_arg(text: str) -> str:
    """argparse ``type`` of every path argument: an empty or blank path is a usage error.

    ``Path("")`` is the current folder: ``--out ''`` would write into (and replace files of)
    whatever folder the command runs in.
    """
    if not isinstance(text, str) or not text.strip():
        import argparse

        raise argparse.ArgumentTypeError(f"must be a path, got {text!r}")
    return text


def check_out_dir(path_text: str, files=()):
    """Validate ``--out DIR`` before anything runs: a directory or creatable (not empty or blank).

    ``files``: the names (or glob patterns) the command will write into DIR; a folder of that
    name in DIR is refused now, not after the work. Temporary folders left next to DIR (or in it)
    by a killed earlier command are removed (:func:`clean_stale_tmp`).
    """
    import fnmatch
    from pathlib import Path

    if not isinstance(path_text, str) or not path_text.strip():
        raise CLIError(f"--out: must be a path, got {path_text!r}")
    out = Path(path_text)
    if out.exists() and not out.is_dir():
        raise CLIError(f"--out {path_text}: exists and is not a directory")
    if out.is_dir():
        for entry in sorted(os.listdir(out)):
            if any(fnmatch.fnmatchcase(entry, f) for f in files) and (out / entry).is_dir() \
                    and not (out / entry).is_symlink():
                raise CLIError(f"--out {path_text}: {out / entry} is a folder; this command writes a file of that name")
    clean_stale_tmp(out)
    anc = out.absolute()
    while not (anc.exists() or anc.is_symlink()):
        anc = anc.parent
    if not anc.is_dir():
        raise CLIError(f"--out {path_text}: {anc} is not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise CLIError(f"--out {path_text}: {anc} is not writable")
    return out


def _tmp_prefix(name: str) -> str:
    """Prefix of :func:`write_outputs`' temporary folder, with the writing process's pid."""
    return f".{name}.{os.getpid()}."


def clean_stale_tmp(out) -> int:
    """Remove the temporary folders of :func:`write_outputs` whose process is gone (killed while writing).

    They are ``.<name>.<pid>.XXXX.tmp`` next to ``out`` and ``.gearplay-<pid>-XXXX.tmp`` in it; one of a
    running process is left alone. Returns how many were removed.
    """
    import re
    import shutil
    from pathlib import Path

    out = Path(out).absolute()
    pats = [(out.parent, re.compile(rf"^\.{re.escape(out.name)}\.(\d+)\.[^/]*\.tmp$")),
            (out, re.compile(r"^\.gearplay-(\d+)-[^/]*\.tmp$"))]
    removed = 0
    for folder, pat in pats:
        try:
            names = os.listdir(folder)
        except OSError:
            continue
        for n in names:
            m = pat.match(n)
            if m is None or _alive(int(m.group(1))) or not (folder / n).is_dir():
                continue
            shutil.rmtree(folder / n, ignore_errors=True)
            removed += 1
    return removed


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True  # exists, not ours
    return True


def write_outputs(out, writer) -> list[str]:
    """Run ``writer(tmpdir)`` and move what it wrote into ``out``, all or nothing.

    The files are written into a temporary sibling folder of ``out``; only
    when ``writer`` succeeded are they moved into place (``out`` itself is
    renamed into place if it did not exist; otherwise each file replaces its
    namesake, with rollback on failure). Files in ``out`` that ``writer``
    does not produce are left alone; on any failure ``out`` is left exactly
    as it was (folders created for it are removed again). Returns the names
    written.
    """
    import shutil
    import tempfile
    from pathlib import Path

    out = Path(out).absolute()
    created: list[Path] = []  # missing ancestors we create (removed on failure)
    p = out.parent
    while not p.exists():
        created.append(p)
        p = p.parent
    tmp = None
    try:
        for d in reversed(created):
            d.mkdir()
        try:
            tmp = Path(tempfile.mkdtemp(prefix=_tmp_prefix(out.name), suffix=".tmp", dir=out.parent))
        except PermissionError:
            if not out.is_dir():
                raise
            tmp = Path(tempfile.mkdtemp(prefix=f".gearplay-{os.getpid()}-", suffix=".tmp", dir=out))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; it may become DIR
        writer(tmp)
        if _interrupt.hit:  # Ctrl-C that did not surface as KeyboardInterrupt: move nothing into place
            raise KeyboardInterrupt
        names = sorted(os.listdir(tmp))
        if not out.exists():
            os.rename(tmp, out)
            tmp = None
            return names
        for n in names:
            target = out / n
            if target.is_dir() and not target.is_symlink():
                raise CLIError(f"--out {out}: {target} is a directory, cannot replace it with a file")
        backup = tmp / ".previous"
        backup.mkdir()
        moved: list[tuple[str, bool]] = []
        try:
            for n in names:
                target = out / n
                had = target.exists() or target.is_symlink()
                if had:
                    os.replace(target, backup / n)
                moved.append((n, had))
                os.replace(tmp / n, target)
        except BaseException:
            try:
                for n, had in reversed(moved):
                    target = out / n
                    if not (tmp / n).exists() and (target.exists() or target.is_symlink()):
                        os.replace(target, tmp / n)
                    if had:
                        os.replace(backup / n, target)
            except BaseException:
                keep, tmp = tmp, None  # never delete the backups
                raise CLIError(f"--out {out}: could not restore the previous files; they are kept in {keep / '.previous'}")
            raise
        return names
    except BaseException:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
            tmp = None
        for d in created:  # innermost first
            try:
                d.rmdir()
            except OSError:
                pass
        raise
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


# ----------------------------------------------------------------------------
# commands
# ----------------------------------------------------------------------------
def cmd_scenarios(args) -> int:
    from gearplay.scenario.load import builtin_scenarios, load_scenario

    names = builtin_scenarios()
    width = max((len(n) for n in names), default=0)
    for name in names:
        desc = load_scenario(name).description.strip().splitlines()
        print(f"{name:<{width}}  {desc[0] if desc else ''}".rstrip())
    return 0


def cmd_show(args) -> int:
    from gearplay.scenario import load_scenario, scenario_to_toml

    sc = load_scenario(args.scenario, _overrides(args.set))
    sys.stdout.write(scenario_to_toml(sc))
    return 0


def _metrics_fn():
    try:
        from gearplay.results.measures import metrics
    except ModuleNotFoundError as exc:
        if exc.name == "gearplay.results.measures":
            raise CLIError("'metrics' is not available in this build") from None
        raise
    return metrics


def cmd_run(args) -> int:
    overrides = _overrides(args.set)
    out = check_out_dir(args.out, RUN_FILES)
    from gearplay.scenario import load_scenario, scenario_to_toml
    from gearplay.sim.run import simulate

    sc = load_scenario(args.scenario, overrides)
    metrics = _metrics_fn()
    res = simulate(sc)
    m = metrics(res)
    toml_text = scenario_to_toml(sc)
    json_text = json_dumps(m)

    def writer(tmp):
        res.to_csv(tmp / "trajectory.csv")
        res.events_to_csv(tmp / "events.csv")
        atomic_write_text(tmp / "metrics.json", json_text)
        atomic_write_text(tmp / "scenario.toml", toml_text)
        if not args.no_plot:
            res.plot(tmp / "summary.png", title=sc.name)

    names = write_outputs(out, writer)
    lt = m.get("load_tracking") or {}
    mt = m.get("motor_torque") or {}
    print(f"gearplay run: {sc.name} ({sc.controller.kind}, {sc.simulation.duration:g} s, {len(res.t)} samples, {len(res.events_raw)} events)")
    rows = [
        ("load tracking error rms [rad]", lt.get("rms")),
        ("load tracking error max [rad]", lt.get("max_abs")),
        ("  after 5 s: rms [rad]", lt.get("rms_after_5s")),
        ("motor torque peak [N m]", mt.get("peak_abs")),
        ("time in backlash [s]", m.get("time_in_backlash")),
        ("impacts", m.get("n_impacts")),
    ]
    for label, v in rows:
        if v is not None or label.startswith("load tracking"):
            print(f"  {label:<32} {fmt_num(v)}")
    print(f"  wrote {', '.join(names)} to {out}")
    return 0


# subcommand -> the module whose ``main(args)`` runs it (imported on use: `--help` stays fast)
_COMMANDS = {
    "paper": "gearplay.apps.paper.cli",
    "compare": "gearplay.studies.comparison",
    "bench": "gearplay.apps.bench",
    "study": "gearplay.studies.command",
    "tune": "gearplay.studies.tune",
    "precompile": "gearplay.apps.precompile",
    "analyze": "gearplay.apps.analyze",
}


def _delegate(name: str):
    def run(args) -> int:
        import importlib

        modname = _COMMANDS.get(name, f"gearplay.apps.{name}")
        try:
            mod = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name != modname:
                raise
            mod = None
        fn = getattr(mod, "main", None)
        if fn is None:
            print(f"gearplay: {name!r} is not available in this build", file=sys.stderr)
            return 2
        return fn(args)

    run.__name__ = f"cmd_{name}"
    return run


# ----------------------------------------------------------------------------
# parser and entry point
# ----------------------------------------------------------------------------
def _add_study_parser(sub, set_opt) -> None:
    """``gearplay study`` (docs/studies.md)."""
    sp = sub.add_parser("study", help="robustness studies: Monte Carlo, corners, sweeps, Sobol', worst case (docs/studies.md)")
    sp.add_argument("scenario", metavar="SCENARIO", type=path_arg)
    kind = sp.add_argument_group("study kind (default: Monte Carlo over [uncertainty])")
    kind.add_argument("--corners", action="store_true", help="all 2^k corners of the box, ranked")
    kind.add_argument("--force", action="store_true", help="allow --corners with more than 12 fields")
    kind.add_argument("--sweep", action="append", default=[], metavar="KEY=A:B:N|KEY=V1,V2",
                      help="a grid axis, e.g. plant.backlash=0.02:0.2:10 (repeatable: a grid)")
    kind.add_argument("--sobol", type=int, default=None, metavar="N", help="Sobol' indices from N (D + 2) runs (N a power of 2)")
    kind.add_argument("--worst-case", action="store_true", help="differential-evolution search of the box for the worst --metric")
    sp.add_argument("--draws", type=int, default=None, metavar="N", help="Monte Carlo draws / worst-case budget")
    sp.add_argument("--seed", type=int, default=None, metavar="S")
    sp.add_argument("--metric", default=None, metavar="KEY", help="the study metric (default load_tracking.rms_after_5s)")
    sp.add_argument("--require", action="append", default=[], metavar="'KEY<=V'", help="a pass criterion (repeatable)")
    sp.add_argument("--resume", action="store_true", help="continue the study journaled in --out")
    sp.add_argument("--workers", type=int, default=None, metavar="W")
    sp.add_argument("--backend", default="threads", choices=("threads", "processes"), help="local workers (default threads)")
    sp.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on a Dask distributed cluster")
    sp.add_argument("--quiet", action="store_true", help="no progress and no report")
    set_opt(sp)
    sp.add_argument("--out", required=True, metavar="DIR", type=path_arg)
    sp.set_defaults(func=_delegate("study"))


def _add_tune_parser(sub, set_opt) -> None:
    """``gearplay tune`` (docs/tuning.md)."""
    sp = sub.add_parser("tune", help="robust tuning of a controller's [controller.design] keys over the box (docs/tuning.md)")
    sp.add_argument("scenario", metavar="SCENARIO", type=path_arg)
    sp.add_argument("--controller", default=None, metavar="KIND", help="the kind to tune (default: the scenario's)")
    sp.add_argument("--keys", default=None, metavar="K1,K2:LO:HI,..",
                    help="design keys, optionally with a search range (default: every numeric key of the kind)")
    sp.add_argument("--metric", required=True, metavar="KEY", help="the metric to minimise, e.g. load_tracking.rms_after_5s")
    sp.add_argument("--stat", default="worst", choices=("worst", "q95", "mean"), help="over the set of plants (default worst)")
    sp.add_argument("--require", action="append", default=[], metavar="'KEY<=V'",
                    help="a constraint on every plant of the set (repeatable)")
    sp.add_argument("--draws", type=int, default=2, metavar="N", help="draws of the box in the first set (default 2)")
    sp.add_argument("--budget", type=int, default=1000, metavar="RUNS", help="runs of the tuning loop (default 1000)")
    sp.add_argument("--check-draws", type=int, default=200, metavar="N",
                    help="fresh draws the untuned and tuned designs are checked on (default 200)")
    sp.add_argument("--rounds", type=int, default=4, metavar="R", help="at most R rounds of tune + worst-case search (default 4)")
    sp.add_argument("--tolerance", type=float, default=0.05, metavar="TOL",
                    help="stop when the worst case found is within TOL of the set's worst (default 0.05)")
    sp.add_argument("--seed", type=int, default=None, metavar="S")
    sp.add_argument("--workers", type=int, default=None, metavar="W")
    sp.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="run on a Dask distributed cluster")
    sp.add_argument("--resume", action="store_true", help="continue the tune journaled in --out")
    sp.add_argument("--quiet", action="store_true", help="no progress and no report")
    set_opt(sp)
    sp.add_argument("--out", required=True, metavar="DIR", type=path_arg)
    sp.set_defaults(func=_delegate("tune"))


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="gearplay",
        description="Simulate and control gearbox-connected two-mass drives with backlash.",
    )
    from gearplay import __version__

    p.add_argument("--version", action="version", version=f"gearplay {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def set_opt(sp):
        sp.add_argument(
            "--set",
            action="append",
            default=[],
            metavar="KEY=VALUE",
            help="override a scenario field, e.g. plant.backlash=0.05 or controller.kind=pid (repeatable)",
        )

    sp = sub.add_parser("scenarios", help="list the built-in scenarios")
    sp.set_defaults(func=cmd_scenarios)

    sp = sub.add_parser("show", help="print a fully resolved scenario as TOML")
    sp.add_argument("scenario", metavar="NAME|FILE", type=path_arg, help="built-in scenario name or TOML file")
    set_opt(sp)
    sp.set_defaults(func=cmd_show)

    sp = sub.add_parser("run", help="run one simulation and write its outputs")
    sp.add_argument("scenario", metavar="NAME|FILE", type=path_arg, help="built-in scenario name or TOML file")
    set_opt(sp)
    sp.add_argument("--out", required=True, metavar="DIR", type=path_arg, help="output folder (created if needed)")
    sp.add_argument("--no-plot", action="store_true", help="do not write summary.png")
    sp.set_defaults(func=cmd_run)

    sp = sub.add_parser("paper", help="reproduce the paper's figures and tables")
    sp.add_argument("--out", required=True, metavar="DIR", type=path_arg)
    sp.add_argument("--duration", type=float, default=None, metavar="S", help="simulated time per test [s]")
    sp.add_argument("--quick", action="store_true", help="skip the 10 kHz, sign(.), corner and comparison runs")
    sp.set_defaults(func=_delegate("paper"))

    sp = sub.add_parser("compare", help="run one scenario with several controllers")
    sp.add_argument("scenario", metavar="SCENARIO", type=path_arg)
    sp.add_argument("--controllers", required=True, metavar="A,B,C", help="comma-separated controller kinds")
    set_opt(sp)
    sp.add_argument("--out", required=True, metavar="DIR", type=path_arg)
    sp.set_defaults(func=_delegate("compare"))

    sp = sub.add_parser("bench", help="benchmark the engines")
    sp.add_argument("--quick", action="store_true")
    sp.add_argument("--out", default=None, metavar="FILE", type=path_arg,
                    help="also write the markdown table to FILE (default: print only)")
    sp.set_defaults(func=_delegate("bench"))

    _add_study_parser(sub, set_opt)
    _add_tune_parser(sub, set_opt)

    sp = sub.add_parser("experiment", help="design an identification experiment and simulate its log (docs/identification.md)")
    sp.add_argument("scenario", metavar="SCENARIO", help="the drive's rough values: built-in name or TOML file")
    set_opt(sp)
    sp.add_argument("--duration", type=float, default=20.0, metavar="S", help="length of the experiment [s] (default 20)")
    sp.add_argument("--out", required=True, metavar="DIR")
    sp.set_defaults(func=_delegate("experiment"))

    sp = sub.add_parser("identify", help="fit the hybrid model to a drive's log (docs/identification.md)")
    sp.add_argument("log", metavar="LOG", help="CSV or parquet: t, torque, theta_m[, theta_l]")
    sp.add_argument("--out", required=True, metavar="DIR")
    sp.add_argument("--model", choices=("rigid", "elastic"), default=None, help="contact model (default: BASE's, else elastic)")
    sp.add_argument("--friction", action=argparse.BooleanOptionalAction, default=True,
                    help="estimate the Coulomb friction levels (default on)")
    sp.add_argument("--fix", action="append", default=[], metavar="KEY=VALUE",
                    help="pin a parameter, e.g. plant.gear_ratio=4 (repeatable)")
    sp.add_argument("--scenario", default=None, metavar="BASE",
                    help="scenario whose controller and sections identified.toml keeps (and its values for what the log cannot tell)")
    sp.add_argument("--columns", default=None, metavar="t=NAME,...", help="map the log's column names, e.g. torque=iq_ref")
    sp.add_argument("--torque-scale", type=float, default=1.0, metavar="K", help="torque = K x the torque column (e.g. N m/A)")
    sp.add_argument("--window", type=float, default=0.2, metavar="S", help="length of the replay windows [s] (default 0.2)")
    sp.add_argument("--bootstrap", type=int, default=1000, metavar="N", help="bootstrap draws (default 1000)")
    sp.add_argument("--workers", type=int, default=None, metavar="W", help="threads (default 2)")
    sp.set_defaults(func=_delegate("identify"))

    sp = sub.add_parser("compile", help="compile the engines ahead of their first run (numba cache)")
    sp.add_argument("--engines", default="all", metavar="E,..", help="sampled, continuous or all (default)")
    sp.add_argument("--controllers", default="paper-smc,hybrid-smc", metavar="K,..",
                    help="controller kinds or all (default: paper-smc,hybrid-smc)")
    sp.add_argument("--contacts", default="all", metavar="C,..", help="contact models or all (default)")
    sp.add_argument("--loops", default=None, metavar="E:K:C,..",
                    help="these engine:kind:contact loops instead of the three lists' combinations")
    sp.add_argument("--workers", type=int, default=None, metavar="W", help="parallel compiles (default: cores)")
    sp.set_defaults(func=_delegate("precompile"))

    sp = sub.add_parser("analyze", help="frequency domain: plant per mode, measured FRF, loop margins, limit cycles (docs/analysis.md)")
    sp.add_argument("scenario", metavar="SCENARIO")
    sp.add_argument("--controller", default=None, metavar="KIND",
                    help="the loop's controller kind (default: the scenario's if linear, else pid; none: plant only)")
    sp.add_argument("--band", default=None, metavar="F1:F2", help="the FRF's band [Hz] (default from the plant and the loop)")
    set_opt(sp)
    sp.add_argument("--out", required=True, metavar="DIR")
    sp.set_defaults(func=_delegate("analyze"))
    return p


def _user_error(exc: BaseException) -> str | None:
    """The one-line message for an input/environment error, else None."""
    if isinstance(exc, (CLIError, ValueError)) or hasattr(exc, "exit_status"):
        msg = str(exc)
    elif "gearplay.results.result" in sys.modules and isinstance(exc, sys.modules["gearplay.results.result"].SimulationError):
        msg = str(exc)
    elif isinstance(exc, OSError):
        msg = exc.strerror or str(exc)
        if exc.filename is not None:
            msg = f"{exc.filename}: {msg}"
    else:
        return None
    return " ".join(msg.split()) or type(exc).__name__


#: Exit status after Ctrl-C (SIGINT): 128 + 2, as a shell reports a process ended by SIGINT.
EXIT_INTERRUPTED = 130


class _Interrupt:
    """Ctrl-C during :func:`main`, remembered.

    Python raises KeyboardInterrupt wherever the main thread is when SIGINT
    arrives. Inside numba's compiler that can come out as something else (a
    ``RuntimeError: no compiled object yet``, or an "Exception ignored"
    report of a finaliser, the interrupt lost). While :func:`main` runs, the
    SIGINT handler also sets :attr:`hit`, so any of these still ends as the
    one line and status 130, and :func:`write_outputs` moves nothing into
    place after an interrupt. A SIGINT that is ignored (a background job)
    stays ignored; the handler is only installed from the main thread.
    """

    def __init__(self):
        self.hit = False
        self._signal = None
        self._hook = None

    def _handler(self, signum, frame):
        self.hit = True
        raise KeyboardInterrupt

    def _unraisable(self, unraisable):
        if not self.hit:  # after an interrupt: a consequence of it, not news
            self._hook(unraisable)

    def __enter__(self):
        import signal
        import threading

        self.hit = False
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._signal = signal.signal(signal.SIGINT, self._handler)
        self._hook, sys.unraisablehook = sys.unraisablehook, self._unraisable
        return self

    def __exit__(self, *exc):
        import signal

        if self._signal is not None:
            signal.signal(signal.SIGINT, self._signal)
            self._signal = None
        if not self.hit:  # after an interrupt the process ends: half-built compiled code may complain at exit
            sys.unraisablehook = self._hook
        return False


_interrupt = _Interrupt()


def main(argv=None) -> int:
    """Entry point of the ``gearplay`` console script.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status: 0 success; 2 a user error (bad scenario, ``--set``
        or ``--out``, a failed simulation, a usage error), reported as one
        line ``gearplay: <message>`` on stderr; :data:`EXIT_INTERRUPTED`
        (130) after Ctrl-C, reported as the one line ``gearplay:
        interrupted``; a subcommand's own status otherwise (``compile``: 1
        if a compile failed).

    Raises
    ------
    Exception
        Only a programming error (anything that is not a user error) keeps
        its traceback.

    Notes
    -----
    Ctrl-C: the compiled loops do not look at signals, so a run in progress
    stops when its loop returns (a batch: each worker after its current
    run), and a loop being compiled (its first use on a cold cache; ``gearplay
    compile`` warms it) when its compile ends. Output folders are written all at once at the end
    (:func:`write_outputs`), so an interrupted command leaves ``--out`` as
    it was.
    """
    with _interrupt:
        try:
            parser = build_parser()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # --help, --version, usage errors
                return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
            try:
                rc = int(args.func(args) or 0)
            except Exception as exc:
                if _interrupt.hit:
                    raise KeyboardInterrupt from exc
                msg = _user_error(exc)
                if msg is None:
                    raise
                print(f"gearplay: {msg}", file=sys.stderr)
                return int(getattr(exc, "exit_status", 2))
            if _interrupt.hit:  # the interrupt was swallowed on the way (see _Interrupt)
                raise KeyboardInterrupt
            return rc
        except KeyboardInterrupt:
            print("gearplay: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
