"""A drive's log: reading, column mapping and validation.

A log is one row per control sample k:

* ``t`` [s], uniform to 1e-6 relative (t_k = t_0 + k h);
* ``torque`` [N m]: the motor torque command applied from t_k until t_(k+1) (a zero-order hold);
* ``theta_m`` [rad]: the motor encoder reading at t_k;
* ``theta_l`` [rad], optional: the load encoder reading at t_k.

CSV (first line the column names) or parquet. ``columns`` maps the names above to the file's
(``{"torque": "iq_ref"}``), ``torque_scale`` multiplies the torque column (a current-to-torque
constant [N m/A]). gearplay's own ``trajectory.csv`` is a log: its ``torque_zoh`` column (the command
from the row's time on) is taken for ``torque`` when the mapping does not name one.

Every problem is a :class:`LogError` (a ``ValueError``) with one line naming the column and the row.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Optional

import numpy as np

__all__ = ["DriveLog", "LogError", "read_log", "parse_columns", "check_log", "quantum_of", "COLUMNS"]

COLUMNS = ("t", "torque", "theta_m", "theta_l")
REQUIRED = ("t", "torque", "theta_m")
#: fewest samples a log may have
MIN_SAMPLES = 200
#: relative uniformity of the time column
TIME_TOL = 1e-6


class LogError(ValueError):
    """A log that cannot be used (the message is one line naming the problem)."""


@dataclass(frozen=True)
class DriveLog:
    """A validated log (see the module docstring).

    Attributes
    ----------
    t, torque, theta_m : ndarray
        [s], [N m] (already scaled), [rad].
    theta_l : ndarray or None
        [rad]; None without a load encoder.
    source : str
        The file it came from.
    """

    t: np.ndarray
    torque: np.ndarray
    theta_m: np.ndarray
    theta_l: Optional[np.ndarray]
    source: str = ""

    @property
    def n(self) -> int:
        return int(self.t.shape[0])

    @property
    def h(self) -> float:
        """The sample period [s]."""
        return float((self.t[-1] - self.t[0]) / (self.n - 1))

    @property
    def rate(self) -> float:
        """The sample rate [Hz]."""
        return 1.0 / self.h

    @property
    def duration(self) -> float:
        """t_(n-1) - t_0 [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def has_load(self) -> bool:
        return self.theta_l is not None


def parse_columns(text: Optional[str]) -> dict:
    """``"t=time,torque=iq_ref"`` -> ``{"t": "time", "torque": "iq_ref"}`` (LogError naming --columns)."""
    out: dict = {}
    if not text:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        key, sep, val = item.partition("=")
        key, val = key.strip(), val.strip()
        if not sep or not val:
            raise LogError(f"--columns: {item!r} is not NAME=COLUMN (names: {', '.join(COLUMNS)})")
        if key not in COLUMNS:
            raise LogError(f"--columns: unknown name {key!r} (names: {', '.join(COLUMNS)})")
        if key in out:
            raise LogError(f"--columns: {key} given twice")
        out[key] = val
    return out


def _read_table(path: str, wanted: Optional[list]) -> tuple:
    """(column names of the file, {name: float64 array (nulls as NaN)} of ``wanted`` ones)."""
    import pyarrow as pa

    ext = os.path.splitext(path)[1].lower()
    try:
        if ext in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            names = pq.read_schema(path).names
            cols = [c for c in (wanted or names) if c in names]
            table = pq.read_table(path, columns=cols)
        else:
            import pyarrow.csv as pcsv

            with open(path, "rb") as f:
                head = f.readline().decode("utf-8", "replace").strip()
            names = [c.strip() for c in head.split(",")]
            cols = [c for c in (wanted or names) if c in names]
            table = pcsv.read_csv(path, convert_options=pcsv.ConvertOptions(include_columns=cols))
    except FileNotFoundError:
        raise LogError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise LogError(f"{path}: is a directory, not a log file") from None
    except (pa.ArrowInvalid, pa.ArrowTypeError, UnicodeDecodeError, OSError) as exc:
        raise LogError(f"{path}: cannot be read as {'parquet' if ext in ('.parquet', '.pq') else 'CSV'} "
                       f"({' '.join(str(exc).split())[:160]})") from None
    out = {}
    for c in cols:
        col = table.column(c)
        try:
            arr = col.cast(pa.float64()).to_numpy(zero_copy_only=False)
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
            raise LogError(f"{path}: column {c!r} is not numeric") from None
        out[c] = np.asarray(arr, dtype=np.float64)
    return names, out


def read_log(path, columns: Optional[dict] = None, torque_scale: float = 1.0) -> DriveLog:
    """Read and validate a log (CSV or parquet).

    Parameters
    ----------
    path : str or os.PathLike
    columns : dict, optional
        {name: file column} for the names of :data:`COLUMNS` (the rest: their own names; ``torque``
        defaults to ``torque_zoh`` when the file has that column, as gearplay's ``trajectory.csv``).
    torque_scale : float
        The torque column's factor to N m (> 0, finite).

    Returns
    -------
    DriveLog

    Raises
    ------
    LogError
        One line: a missing column, a non-numeric or non-finite value (with its row), time not
        increasing or not uniform, a log too short (:func:`check_log`).
    """
    path = os.fspath(path)
    columns = dict(columns or {})
    if not (isinstance(torque_scale, (int, float)) and math.isfinite(torque_scale) and torque_scale > 0):
        raise LogError(f"--torque-scale: must be a finite number > 0 (got {torque_scale!r})")
    if os.path.isdir(path):
        raise LogError(f"{path}: is a directory, not a log file")
    if not os.path.exists(path):
        raise LogError(f"{path}: no such file")
    names, _ = _read_table(path, wanted=[])
    if "torque" not in columns and "torque_zoh" in names:
        columns["torque"] = "torque_zoh"
    mapping = {k: columns.get(k, k) for k in COLUMNS}
    for k in REQUIRED:
        if mapping[k] not in names:
            shown = ", ".join(names[:12]) + (" ..." if len(names) > 12 else "")
            via = f" (mapped to {mapping[k]!r})" if mapping[k] != k else ""
            raise LogError(f"{path}: missing column {k!r}{via}; the file has: {shown}")
    if "theta_l" in columns and mapping["theta_l"] not in names:
        raise LogError(f"{path}: missing column 'theta_l' (mapped to {mapping['theta_l']!r})")
    has_l = mapping["theta_l"] in names
    wanted = [mapping[k] for k in COLUMNS if k in REQUIRED or has_l]
    _, data = _read_table(path, wanted=wanted)
    theta_l = data[mapping["theta_l"]] if has_l else None
    if theta_l is not None and np.all(np.isnan(theta_l)):
        theta_l = None  # gearplay's trajectory.csv without a load encoder: the column is all nan
    log = DriveLog(t=data[mapping["t"]], torque=data[mapping["torque"]] * float(torque_scale),
                   theta_m=data[mapping["theta_m"]], theta_l=theta_l, source=path)
    check_log(log, {k: mapping[k] for k in COLUMNS})
    return log


def check_log(log: DriveLog, names: Optional[dict] = None) -> None:
    """Raise :class:`LogError` for a log that cannot be used (see :func:`read_log`).

    Checks: at least :data:`MIN_SAMPLES` rows; every value finite; t strictly increasing and
    uniform, |t_(k+1) - t_k - h| <= 1e-6 h (+ the rounding of the printed times).
    """
    names = names or {k: k for k in COLUMNS}
    src = log.source or "log"
    n = log.n
    if n < MIN_SAMPLES:
        raise LogError(f"{src}: too short: {n} rows, at least {MIN_SAMPLES} needed")
    for key in COLUMNS:
        arr = getattr(log, key)
        if arr is None:
            continue
        bad = ~np.isfinite(arr)
        if bad.any():
            i = int(np.argmax(bad))
            raise LogError(f"{src}: column {names[key]!r} row {i + 1} is not a finite number ({float(arr[i])!r})")
    dt = np.diff(log.t)
    if not np.all(dt > 0):
        i = int(np.argmax(~(dt > 0)))
        raise LogError(f"{src}: column {names['t']!r} is not increasing at row {i + 2} "
                       f"(t = {float(log.t[i + 1])!r} after {float(log.t[i])!r})")
    h = (log.t[-1] - log.t[0]) / (n - 1)
    tol = TIME_TOL * h + 8 * np.finfo(float).eps * max(abs(log.t[0]), abs(log.t[-1]))
    dev = np.abs(dt - h)
    if dev.max() > tol:
        i = int(np.argmax(dev))
        raise LogError(f"{src}: column {names['t']!r} is not uniform: step {dt[i]:.9g} s at row {i + 2}, "
                       f"the mean step is {h:.9g} s (tolerance 1e-6 relative)")


def quantum_of(y: np.ndarray) -> float:
    """The counter quantum q [rad] of readings y = floor(theta / q) q, or 0 for continuous readings.

    q is the smallest step between consecutive readings, accepted if every reading is an integer
    multiple of it (to 1e-6 of q, relative to the first); a count per revolution close to an integer
    (2 pi / q) snaps q to 2 pi / round(2 pi / q).
    """
    d = np.abs(np.diff(y))
    d = d[d > 0]
    if d.size == 0:
        return 0.0
    q = float(np.min(d))
    scale = max(1.0, float(np.max(np.abs(y))))
    if q <= 64 * np.finfo(float).eps * scale:
        return 0.0
    m = (y - y[0]) / q
    if np.max(np.abs(m - np.round(m))) > 1e-3:
        return 0.0
    counts = 2.0 * math.pi / q
    if abs(counts - round(counts)) < 1e-3 * counts and round(counts) >= 4:
        q2 = 2.0 * math.pi / round(counts)
        m2 = (y - y[0]) / q2
        if np.max(np.abs(m2 - np.round(m2))) <= 1e-3:
            return q2
    return q
