"""Where the runs of a study execute: threads, processes, or a Dask distributed cluster.

Every executor takes an iterator of ``(run index, scenario)`` and yields one
row per run *as the runs finish* (any order), so the caller can stream them
to disk. A row is ``{"run", "status", "error", <every flat metric>}``
computed where the run executed (:func:`run_row`), never the trajectory, so
memory stays bounded and little crosses the network. Only a window of runs
is submitted ahead (a few per worker): an interrupt loses at most those.

``threads`` (default)
    Worker threads of this process pulling the next run (the compiled
    engines release the GIL). Daemon threads: Ctrl-C returns at once, the
    runs in progress are abandoned.
``processes``
    A process pool (fork server or spawn), runs sent in chunks (for runs that hold the GIL:
    the scipy reference engine).
``dask``
    ``--scheduler tcp://HOST:PORT``: a :class:`distributed.Client` on an
    existing scheduler; chunks are submitted with ``pure=False`` and
    collected with ``as_completed``. A worker that dies takes its chunk with
    it; Dask reschedules the chunk on another worker. Workers need gearplay
    importable and should fill numba's cache once (``gearplay compile``, or
    ``dask worker ... --preload gearplay.studies.dask_preload``).
"""

from __future__ import annotations

import itertools
import math
import queue
import threading

from gearplay.results.measures import flatten_metrics
from gearplay.studies.batch import RunError, _ignore_sigint, _run_one, process_context

__all__ = ["run_row", "run_rows", "refused_row", "ThreadExecutor", "ProcessExecutor", "DaskExecutor", "make_executor",
           "SchedulerError", "WorkerLost"]


class SchedulerError(ValueError):
    """The Dask scheduler cannot be reached or used (one line)."""


class WorkerLost(RuntimeError):
    """Worker processes died on the same runs twice: the study stops (one line, exit status 1)."""

    exit_status = 1


def _status(err: RunError) -> str:
    return "diverged" if err.diverged else "refused"


def refused_row(index: int, exc: Exception) -> dict:
    """The row of a run whose scenario was refused before it ran."""
    return {"run": index, "status": "refused", "error": f"{type(exc).__name__}: {' '.join(str(exc).split())}"}


def run_row(index: int, scenario) -> dict:
    """Run one scenario: ``{"run", "status" (ok / diverged / refused), "error", flat metrics...}``.

    ``scenario`` may be the ValueError that refused building it (a refused row).
    """
    if isinstance(scenario, Exception):
        return refused_row(index, scenario)
    out = _run_one(index, scenario, False, None)
    if isinstance(out, RunError):
        return {"run": index, "status": _status(out), "error": f"{out.kind}: {out.message}"}
    row = {"run": index, "status": "ok", "error": ""}
    row.update(flatten_metrics(out))
    return row


def run_rows(tasks: list) -> list:
    """:func:`run_row` of each ``(index, scenario)`` (a chunk of a process or Dask task)."""
    return [run_row(i, sc) for i, sc in tasks]


def _chunks(tasks, size: int):
    chunk = []
    for t in tasks:
        chunk.append(t)
        if len(chunk) >= size:
            yield chunk
            chunk = []
    if chunk:
        yield chunk


class ThreadExecutor:
    """Worker threads pulling runs from the shared iterator."""

    backend = "threads"

    def __init__(self, workers: int):
        self.workers = workers

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def imap(self, tasks):
        """Rows of ``tasks`` as they finish; stops the workers (after their current run) on exit."""
        it = iter(tasks)
        lock, stop, q = threading.Lock(), threading.Event(), queue.Queue()

        def worker():
            try:
                while not stop.is_set():
                    with lock:
                        task = next(it, None)
                    if task is None:
                        break
                    q.put(("row", run_row(*task)))
            except BaseException as exc:  # a programming error: end the study with it
                stop.set()
                q.put(("error", exc))
            finally:
                q.put(("done", None))

        threads = [threading.Thread(target=worker, daemon=True, name=f"gearplay-study-{k}") for k in range(self.workers)]
        for t in threads:
            t.start()
        try:
            finished = 0
            while finished < len(threads):
                try:
                    kind, x = q.get(timeout=0.25)
                except queue.Empty:
                    continue
                if kind == "row":
                    yield x
                elif kind == "error":
                    raise x
                else:
                    finished += 1
        finally:
            stop.set()


class ProcessExecutor:
    """A process pool (:func:`gearplay.studies.batch.process_context`); runs sent in chunks, a window of 2
    chunks per worker."""

    backend = "processes"

    def __init__(self, workers: int, chunk: int = 1):
        self.workers, self.chunk = workers, max(1, chunk)
        self.pool = None

    def __enter__(self):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self._ctx = process_context()
        self._before = set(multiprocessing.active_children())
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx, initializer=_ignore_sigint)
        return self

    def __exit__(self, exc_type, *exc):
        import multiprocessing

        if exc_type is not None:
            for p in set(multiprocessing.active_children()) - self._before:
                p.terminate()
        self.pool.shutdown(wait=exc_type is None, cancel_futures=exc_type is not None)
        return False

    def _restart(self):
        """A fresh pool after a worker died (the broken pool's other workers are ended)."""
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in set(multiprocessing.active_children()) - self._before:
            p.terminate()
        self.pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._ctx, initializer=_ignore_sigint)

    def imap(self, tasks):
        """Rows as chunks finish. A worker that dies (killed, out of memory) breaks the pool and loses the chunks
        in flight: they are run again, once, on a fresh pool; chunks lost a second time end the study
        (:class:`WorkerLost`), the rows that finished having been yielded."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        chunks = _chunks(tasks, self.chunk)
        pending: dict = {}  # future -> (chunk, times lost before)
        again: list = []  # lost chunks to run again
        try:
            while True:
                while len(pending) < 2 * self.workers:
                    c, lost = again.pop(0) if again else (next(chunks, None), 0)
                    if c is None:
                        break
                    pending[self.pool.submit(run_rows, c)] = (c, lost)
                if not pending:
                    return
                done, _ = wait(pending, timeout=0.25, return_when=FIRST_COMPLETED)
                broken = False
                for f in done:
                    c, lost = pending.pop(f)
                    try:
                        rows = f.result()
                    except BrokenProcessPool:
                        broken = True
                        again.append((c, lost + 1))
                        continue
                    yield from rows
                if broken:
                    again += [(c, lost + 1) for c, lost in pending.values()]
                    pending.clear()
                    twice = [c for c, lost in again if lost > 1]
                    if twice:
                        runs = sorted(i for c in twice for i, _ in c)
                        raise WorkerLost(f"worker processes died twice on runs {runs[0]}..{runs[-1]}; the runs that "
                                         "finished are kept: rerun with --resume (or --backend threads)")
                    self._restart()
        finally:
            for f in pending:
                f.cancel()


def _probe_tcp(address: str, timeout: float) -> None:
    """Raise OSError at once if nothing listens at a ``tcp://host:port`` address (dask's client would retry
    a refused connection until its timeout); other addresses are left to dask."""
    import socket
    from urllib.parse import urlsplit

    u = urlsplit(address)
    if u.scheme != "tcp" or not u.hostname or u.port is None:
        return
    with socket.create_connection((u.hostname, u.port), timeout=timeout):
        pass


#: How long a study waits for the first Dask worker to join [s]: a freshly started ``dask worker`` with
#: gearplay's preload imports numba, scipy and the package (5-10 s on a busy 2-core machine)
WORKER_WAIT = 60.0


class DaskExecutor:
    """Chunks submitted to a Dask distributed scheduler; a window of 2 chunks per worker thread.

    ``timeout`` [s] bounds the connection to the scheduler (nothing listening fails at once);
    ``worker_timeout`` [s] how long to wait for the first worker to join.
    """

    backend = "dask"

    def __init__(self, address: str, chunk: int = 1, timeout: float = 5.0, worker_timeout: float = WORKER_WAIT):
        self.address, self.chunk, self.timeout, self.worker_timeout = address, max(1, chunk), timeout, worker_timeout
        self.client = None
        self.workers = 0

    def __enter__(self):
        try:
            from distributed import Client
        except ImportError:
            raise SchedulerError("--scheduler: dask.distributed is not installed (pip install 'gearplay[dask]')") from None
        try:
            _probe_tcp(self.address, self.timeout)
            self.client = Client(self.address, timeout=self.timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerError(f"--scheduler {self.address}: cannot connect ({' '.join(str(exc).split()) or type(exc).__name__})") from None
        try:
            self.client.wait_for_workers(1, timeout=self.worker_timeout)
        except (TimeoutError, OSError):
            self.client.close()
            raise SchedulerError(f"--scheduler {self.address}: no worker joined within {self.worker_timeout:g} s") from None
        self.workers = sum(self.client.nthreads().values())
        return self

    def __exit__(self, exc_type, *exc):
        if self.client is not None:
            self.client.close()
        return False

    def imap(self, tasks):
        from distributed import as_completed

        chunks = _chunks(tasks, self.chunk)
        window = max(2, 2 * self.workers)
        first = [self.client.submit(run_rows, c, pure=False) for c in itertools.islice(chunks, window)]
        if not first:
            return
        ac = as_completed(first, loop=self.client.loop)
        try:
            for f in ac:
                rows = f.result()
                f.release()
                c = next(chunks, None)
                if c is not None:
                    ac.add(self.client.submit(run_rows, c, pure=False))
                yield from rows
        finally:
            for f in list(ac.futures):
                f.cancel()


def make_executor(backend: str, workers: int, n_runs: int, scheduler: str | None = None):
    """The executor of ``--backend`` / ``--scheduler`` (chunk size: ~16 chunks per worker, at most 32 runs)."""
    if scheduler:
        return DaskExecutor(scheduler, chunk=max(1, min(8, math.ceil(n_runs / 256))))
    if backend == "processes":
        return ProcessExecutor(workers, chunk=max(1, min(32, n_runs // (16 * workers))))
    if backend == "threads":
        return ThreadExecutor(workers)
    raise ValueError(f"--backend: must be threads or processes (got {backend!r})")
