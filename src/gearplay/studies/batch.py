"""Many simulations at once: ``simulate_batch(scenarios) -> list``.

Each scenario is run by :func:`gearplay.sim.run.simulate` itself, so a run
in a batch is bit-identical to the same run on its own, and (runs sharing
nothing) the results do not depend on the number of workers or on how the
runs are split between them.

Backends (docs/performance.md explains the choice):

``thread`` (default)
    A thread pool in this process. The compiled engines release the GIL
    (``nogil``), so the runs proceed in parallel; only the Python around them
    (packing, :class:`~gearplay.results.result.Result`, the metrics) takes turns on
    the GIL, a small part of a run. No start-up cost, no pickling, any
    ``metrics_fn`` (lambdas, closures) works.
``process``
    A :class:`concurrent.futures.ProcessPoolExecutor` (:func:`process_context`: fork server or spawn,
    contiguous chunks of ``ceil(n / (4 workers))`` runs). For runs that hold
    the GIL: ``simulation.engine = "reference"`` (scipy), or an expensive
    pure-Python ``metrics_fn``. Costs a start-up per worker (import,
    loading the compiled engine from numba's cache); ``metrics_fn`` must be
    picklable (a module-level function), and a script calling it needs the
    usual ``if __name__ == "__main__":`` guard.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

__all__ = ["simulate_batch", "RunError", "failures", "default_workers"]

BACKENDS = ("thread", "process")


@dataclass(frozen=True)
class RunError:
    """A run of a batch that did not finish (its slot in the result list).

    ``kind`` is the exception's class name (``SimulationError`` for a run
    that stopped: event budget, non-finite state; ``ScenarioError`` /
    ``ValueError`` for a scenario the engine refused, e.g. a perturbed
    plant whose initial state lies outside the play); ``message`` its text.
    """

    index: int
    kind: str
    message: str

    @property
    def diverged(self) -> bool:
        """True if the simulation itself stopped (as opposed to being refused)."""
        return self.kind == "SimulationError"

    def to_dict(self) -> dict:
        return {"index": self.index, "kind": self.kind, "message": self.message}


def failures(results: Sequence) -> list[RunError]:
    """The :class:`RunError` entries of a :func:`simulate_batch` result."""
    return [r for r in results if isinstance(r, RunError)]


def default_workers() -> int:
    """Usable CPU cores (the affinity mask if the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - non-Linux
        return max(1, os.cpu_count() or 1)


def _default_metrics(result):
    from gearplay.results.measures import metrics

    return metrics(result)


def _run_one(index: int, scenario, keep_trajectories: bool, metrics_fn):
    from gearplay.results.result import SimulationError
    from gearplay.sim.run import simulate

    try:
        res = simulate(scenario)
    except (SimulationError, ValueError) as exc:  # ScenarioError is a ValueError
        return RunError(index, type(exc).__name__, " ".join(str(exc).split()))
    if keep_trajectories:
        return res
    return (metrics_fn or _default_metrics)(res)


def _run_chunk(start: int, scenarios: list, keep_trajectories: bool, metrics_fn, stop=None) -> list:
    """The runs of one chunk in order; stops before the next run once ``stop`` (a threading.Event) is set."""
    out = []
    for i, sc in enumerate(scenarios):
        if stop is not None and stop.is_set():
            break
        try:
            out.append(_run_one(start + i, sc, keep_trajectories, metrics_fn))
        except BaseException:
            if stop is not None:
                stop.set()  # the other workers stop after their current run
            raise
    return out


#: What a worker process needs, imported once by the fork server instead of by every worker
PRELOAD = ("gearplay.studies.executor", "gearplay.sim.run", "gearplay.results.measures")


def process_context():
    """The multiprocessing context of the process backends.

    ``"forkserver"`` where the platform has it (Linux, macOS): a server process imports
    :data:`PRELOAD` (numba, scipy and the package: ~2 s of CPU) once per parent process, and each
    worker is forked from it; a worker still starts like a spawned one (the parent's ``sys.path``,
    working directory and main module are set up again in it, nothing else of the parent's state is
    inherited), so the runs and their results are the same. One difference: the environment
    variables are the parent's when the server started (its first pool), not at each pool.
    ``"spawn"`` elsewhere (Windows).
    """
    import multiprocessing

    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(list(PRELOAD))  # read when the server starts (the first pool)
        return ctx
    return multiprocessing.get_context("spawn")


def _ignore_sigint() -> None:
    """Worker-process initializer: Ctrl-C is the parent's to handle (it ends the workers)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _chunks(n: int, workers: int) -> list[tuple[int, int]]:
    """Contiguous [start, stop) blocks: a deterministic split, ~4 per worker."""
    size = max(1, math.ceil(n / (4 * workers)))
    return [(a, min(a + size, n)) for a in range(0, n, size)]


def simulate_batch(
    scenarios: Sequence,
    *,
    workers: Optional[int] = None,
    keep_trajectories: bool = False,
    metrics_fn: Optional[Callable] = None,
    backend: str = "thread",
) -> list:
    """Run many scenarios; one entry per scenario, in input order.

    Parameters
    ----------
    scenarios : sequence of Scenario
    workers : int, optional
        Parallel workers; default: the usable CPU cores. 1 runs everything
        in this thread.
    keep_trajectories : bool
        Return the :class:`~gearplay.results.result.Result` of each run instead of
        its metrics (memory: ~10 MB per 100 s run at 1 kHz output).
    metrics_fn : callable, optional
        ``metrics_fn(result) -> object`` applied to each finished run;
        default :func:`gearplay.results.measures.metrics`. Ignored with
        ``keep_trajectories``.
    backend : ``"thread"`` | ``"process"``
        See the module docstring.

    Returns
    -------
    list
        Per scenario, in input order: the metrics (or the Result), or a
        :class:`RunError` if that run failed (a failed run never aborts the
        batch).

    Raises
    ------
    ValueError
        ``backend`` unknown or ``workers`` not a positive integer.
    KeyboardInterrupt
        Ctrl-C: the runs not started are dropped; a thread worker stops after
        its current run (a compiled loop cannot be stopped midway), process
        workers are terminated.

    Notes
    -----
    Every run is :func:`gearplay.simulate` itself, so a batch result is
    bit-identical to the single run whatever the workers, the backend or
    the chunking (contiguous blocks of ceil(n / (4 workers)) runs). Any
    other exception of ``metrics_fn`` propagates and ends the batch the same
    way.
    """
    scenarios = list(scenarios)
    if backend not in BACKENDS:
        raise ValueError(f"backend: must be one of {BACKENDS}, got {backend!r}")
    n = len(scenarios)
    if workers is None:
        workers = default_workers()
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers: must be a positive integer, got {workers!r}")
    workers = min(workers, max(n, 1))
    if n == 0:
        return []
    if workers == 1:
        return _run_chunk(0, scenarios, keep_trajectories, metrics_fn)
    if backend == "thread":
        return _run_threads(scenarios, workers, keep_trajectories, metrics_fn)
    return _run_processes(scenarios, workers, keep_trajectories, metrics_fn)


def _run_threads(scenarios: list, workers: int, keep_trajectories: bool, metrics_fn) -> list:
    """The thread backend. On an exception or Ctrl-C here, the queued chunks are cancelled and each
    worker stops after its current run (a compiled loop cannot be stopped midway)."""
    import threading
    from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait

    stop = threading.Event()
    pool = ThreadPoolExecutor(max_workers=workers)
    try:
        futs = [pool.submit(_run_chunk, a, scenarios[a:b], keep_trajectories, metrics_fn, stop)
                for a, b in _chunks(len(scenarios), workers)]
        wait(futs, return_when=FIRST_EXCEPTION)
        return [r for f in futs for r in f.result()]
    except BaseException:
        stop.set()
        raise
    finally:
        pool.shutdown(wait=not stop.is_set(), cancel_futures=True)


def _run_processes(scenarios: list, workers: int, keep_trajectories: bool, metrics_fn) -> list:
    """The process backend (:func:`process_context`). The workers ignore SIGINT; on an exception or Ctrl-C here the
    queued chunks are cancelled and the workers terminated."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    n = len(scenarios)
    out: list = [None] * n
    ctx = process_context()
    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_ignore_sigint)
    ok = False
    try:
        futs = {pool.submit(_run_chunk, a, scenarios[a:b], keep_trajectories, metrics_fn): a for a, b in _chunks(n, workers)}
        for f, a in futs.items():
            for i, r in enumerate(f.result()):
                out[a + i] = r
        ok = True
        return out
    finally:
        if not ok:
            for p in set(multiprocessing.active_children()) - before:
                p.terminate()
        pool.shutdown(wait=ok, cancel_futures=not ok)
