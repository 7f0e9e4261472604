"""Progress of a study: a rich bar on a terminal, plain periodic lines otherwise, nothing with ``--quiet``."""

from __future__ import annotations

import sys
import time

__all__ = ["make_progress", "PLAIN_INTERVAL", "eta_text"]

#: Seconds between two plain progress lines (not a terminal).
PLAIN_INTERVAL = 10.0


def eta_text(seconds: float) -> str:
    """``3 min 05 s`` / ``42 s`` / ``1 h 02 min``."""
    s = int(round(max(0.0, seconds)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class _Quiet:
    def __init__(self, total, done=0):
        self.total, self.done = total, done

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def advance(self, n: int = 1) -> None:
        self.done += n

    def set_total(self, total: int) -> None:
        self.total = total


class _Plain(_Quiet):
    """One line every :data:`PLAIN_INTERVAL` s: runs done, rate, ETA (on stdout)."""

    def __init__(self, total, done=0, stream=None, interval=PLAIN_INTERVAL):
        super().__init__(total, done)
        self.start_done, self.stream, self.interval = done, stream or sys.stdout, interval
        self.t0 = self.last = time.monotonic()

    def advance(self, n: int = 1) -> None:
        self.done += n
        now = time.monotonic()
        if now - self.last >= self.interval:
            self.last = now
            rate = (self.done - self.start_done) / max(now - self.t0, 1e-9)
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            pct = 100.0 * self.done / self.total if self.total else 100.0
            print(f"  {self.done}/{self.total} runs ({pct:.1f} %), {rate:.3g} runs/s, ETA {eta_text(eta) if eta < 1e9 else '?'}",
                  file=self.stream, flush=True)


class _Rich(_Quiet):
    def __init__(self, total, done=0, label="runs"):
        super().__init__(total, done)
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        self.bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                            TextColumn("{task.fields[rate]}"), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            transient=False)
        self.task = self.bar.add_task(label, total=total, completed=done, rate="")
        self.t0, self.start_done = time.monotonic(), done

    def __enter__(self):
        self.bar.start()
        return self

    def __exit__(self, *exc):
        self.bar.stop()
        return False

    def advance(self, n: int = 1) -> None:
        self.done += n
        rate = (self.done - self.start_done) / max(time.monotonic() - self.t0, 1e-9)
        self.bar.update(self.task, advance=n, rate=f"{rate:.3g} runs/s")

    def set_total(self, total: int) -> None:
        self.total = total
        self.bar.update(self.task, total=total)


def make_progress(total: int, done: int = 0, quiet: bool = False, label: str = "runs", tty=None):
    """The progress display: quiet, rich (stdout is a terminal) or plain lines."""
    if quiet:
        return _Quiet(total, done)
    tty = sys.stdout.isatty() if tty is None else tty
    return _Rich(total, done, label) if tty else _Plain(total, done)
