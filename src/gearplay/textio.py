"""The one set of file-writing and number-formatting helpers of gearplay.

Everything that writes a result file goes through :func:`atomic_write_text`
/ :func:`atomic_write_bytes` / :func:`atomic_savetxt` (write a temporary file
in the same folder, then :func:`os.replace`: a reader never sees half a file
and an interrupted write leaves the old one in place). Everything that puts a
number into JSON goes through :func:`json_clean` (NaN and infinity become
``null``, numpy scalars and arrays become Python numbers and lists); every
number shown to a person goes through :func:`fmt_num`; every CSV file is built
by :func:`csv_text` (cells by :func:`csv_cell`: floats as their shortest
round-trip ``repr``, None as an empty cell).

Import-light (no numpy at import): the CLI imports it.
"""

from __future__ import annotations

import json
import math
import os

__all__ = ["atomic_write_text", "atomic_write_bytes", "atomic_savetxt", "json_clean", "json_dumps", "finite_or_none",
           "fmt_num", "csv_cell", "csv_text"]


def _tmp_path(path) -> str:
    """A temporary sibling of ``path``, unique per process and call (threads may write at once)."""
    path = os.fspath(path)
    d, name = os.path.split(path)
    return os.path.join(d, f".{name}.{os.getpid()}.{os.urandom(6).hex()}.tmp")


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder + ``os.replace``)."""
    tmp = _tmp_path(path)
    try:
        with open(tmp, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_savetxt(path, data, header: str, fmt: str = "%.10g") -> None:
    """``numpy.savetxt`` as CSV (``header`` as the first line, no comment mark), written atomically."""
    import io

    import numpy as np

    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=header, comments="", fmt=fmt)
    atomic_write_text(path, buf.getvalue())


def finite_or_none(x):
    """``x`` as a finite Python float, or None (None, NaN and +/-inf give None)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def json_clean(x):
    """``x`` with every value JSON can hold: dict keys as str, tuples and arrays as lists,
    numpy scalars as Python numbers, NaN / infinity as None."""
    if isinstance(x, dict):
        return {str(k): json_clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_clean(v) for v in x]
    if hasattr(x, "tolist") and not isinstance(x, (str, bytes)):
        return json_clean(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def json_dumps(x, **kwargs) -> str:
    """``json.dumps(json_clean(x))`` with ``indent=2`` and a final newline by default; never writes NaN."""
    kwargs.setdefault("indent", 2)
    return json.dumps(json_clean(x), allow_nan=False, **kwargs) + "\n"


def fmt_num(v, digits: int = 6, none: str = "n/a", inf: str | None = None) -> str:
    """A number for people: ``digits`` significant digits (``%g``), integers as they are.

    ``none`` is shown for None; ``inf`` (if given) for an infinite value.
    """
    if v is None:
        return none
    if isinstance(v, bool):
        return str(v)
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if inf is not None and math.isinf(v):
            return inf
        return f"{v:.{digits}g}"
    return str(v)


def csv_cell(v) -> str:
    """One CSV cell: None as ``""``, bools as ``1``/``0``, floats as ``repr`` (shortest round-trip
    text; ``inf``, ``nan``), numpy scalars as the Python number they hold, anything else as ``str``."""
    if v is None:
        return ""
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, float):
        return repr(v)
    return str(v)


def csv_text(header, rows) -> str:
    """CSV text (``\\n`` line ends, :mod:`csv` quoting): the ``header`` row, then ``rows``, every
    cell through :func:`csv_cell`."""
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([csv_cell(h) for h in header])
    for r in rows:
        w.writerow([csv_cell(v) for v in r])
    return buf.getvalue()
