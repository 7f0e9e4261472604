"""The study journal: finished runs streamed to ``OUT/.gearplay-study/`` as they finish.

``study.json`` holds the fingerprint of the study (kind, settings, the
resolved scenario: :func:`gearplay.studies.plans.fingerprint`), a short
description and ``complete``; ``runs.jsonl`` one JSON line per finished run,
flushed at once (and fsync'ed at most every second), so Ctrl-C, a killed
process or a killed worker loses at most the runs in flight.

* ``--resume``: the journal's fingerprint must be this study's (else the
  study is refused, the folder untouched); the runs in it are not run again.
* Without ``--resume``, an unfinished journal is refused (it would be lost);
  a complete one is replaced (its results are in the output files, which are
  replaced only when the new study has finished).

The rows are read back sorted by run (:meth:`Journal.rows`), so the outputs do
not depend on the order the runs finished in. Floats are written with
Python's shortest round-trip repr: a row read back is bit-identical.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from pathlib import Path

from gearplay.textio import atomic_write_text, json_dumps

__all__ = ["Journal", "JOURNAL_DIR", "JournalError"]

JOURNAL_DIR = ".gearplay-study"


class JournalError(ValueError):
    """A journal that cannot be used for this study (one line; nothing is changed)."""


def _scan(path: Path) -> dict:
    """{run: byte offset} of the complete lines of ``runs.jsonl`` (a torn last line is ignored)."""
    offsets = {}
    if not path.exists():
        return offsets
    with open(path, "rb") as fh:
        while True:
            pos = fh.tell()
            line = fh.readline()
            if not line or not line.endswith(b"\n"):
                break
            try:
                offsets[int(json.loads(line)["run"])] = pos
            except (ValueError, KeyError, TypeError):
                break
    return offsets


class Journal:
    """The journal of one study in ``out``.

    Parameters
    ----------
    out : path
        The study's ``--out`` folder.
    fingerprint : str
    about : dict
        What the study is (kind, scenario name, runs), for messages.
    resume : bool
    """

    def __init__(self, out, fingerprint: str, about: dict, resume: bool):
        self.dir = Path(out) / JOURNAL_DIR
        self.fingerprint, self.about, self.resume = fingerprint, about, resume
        self.offsets: dict = {}
        self._fh = None
        self._synced = 0.0

    # -- opening ------------------------------------------------------------
    def check(self) -> int:
        """Check the journal against this study before anything is written; the number of runs done."""
        meta_path = self.dir / "study.json"
        if not meta_path.exists():
            return 0
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise JournalError(f"--out {self.dir.parent}: {meta_path} is unreadable; remove {self.dir} to start over") from None
        offsets = _scan(self.dir / "runs.jsonl")
        if self.resume and meta.get("fingerprint") != self.fingerprint:
            a = meta.get("about", {})
            raise JournalError(
                f"--resume: {self.dir.parent} holds a different study ({a.get('kind')} of {a.get('scenario')}, "
                f"{a.get('runs')} runs, fingerprint {str(meta.get('fingerprint'))[:12]}); use another --out")
        if not self.resume and not meta.get("complete"):
            raise JournalError(
                f"--out {self.dir.parent}: holds an unfinished study ({len(offsets)} of {meta.get('about', {}).get('runs')} "
                f"runs done); continue it with --resume, or choose another --out")
        self.offsets = offsets if self.resume else {}
        return len(self.offsets)

    def open(self) -> None:
        """Create (or continue) the journal."""
        if not self.resume and self.dir.exists():
            shutil.rmtree(self.dir)  # a complete journal of an earlier study (check() refused anything else)
        self.dir.mkdir(parents=True, exist_ok=True)
        self._write_meta(False)
        path = self.dir / "runs.jsonl"
        if path.exists():  # cut a torn last line (a process killed mid-write)
            end = max((off for off in self.offsets.values()), default=-1)
            if end >= 0:
                with open(path, "rb") as fh:
                    fh.seek(end)
                    fh.readline()
                    size = fh.tell()
            else:
                size = 0
            os.truncate(path, size)
        self._fh = open(path, "a", encoding="utf-8")

    def _write_meta(self, complete: bool) -> None:
        atomic_write_text(self.dir / "study.json", json_dumps(
            {"fingerprint": self.fingerprint, "about": self.about, "complete": complete}))

    # -- writing ------------------------------------------------------------
    def done(self, run: int) -> bool:
        return run in self.offsets

    def append(self, row: dict) -> None:
        """Write one finished run (flushed now, fsync'ed at most once a second)."""
        pos = self._fh.tell()
        self._fh.write(json.dumps(row, separators=(",", ":")) + "\n")
        self._fh.flush()
        self.offsets[int(row["run"])] = pos
        now = time.monotonic()
        if now - self._synced > 1.0:
            os.fsync(self._fh.fileno())
            self._synced = now

    def close(self, complete: bool = False) -> None:
        if self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None
        if complete:
            self._write_meta(True)

    # -- reading ------------------------------------------------------------
    def row(self, run: int) -> dict:
        with open(self.dir / "runs.jsonl", "rb") as fh:
            fh.seek(self.offsets[run])
            return json.loads(fh.readline())

    def rows(self):
        """The journal's rows, sorted by run (one line in memory at a time)."""
        if self._fh is not None:
            self._fh.flush()
        with open(self.dir / "runs.jsonl", "rb") as fh:
            for run in sorted(self.offsets):
                fh.seek(self.offsets[run])
                yield json.loads(fh.readline())
