"""Write the study's outputs: per-run files and figures, metrics.json, report.md and report.html.

Everything is written into a temporary directory first and then moved into
place one output at a time with a rename (:func:`install`), so a reader
never sees a half-written report and other files in the output directory
stay untouched.
"""

from __future__ import annotations

import os
import shutil

from gearplay.apps.paper.figures import make_figures
from gearplay.apps.paper.metrics_json import study_json
from gearplay.apps.paper.report_doc import build_report
from gearplay.apps.paper.runs import Study
from gearplay.textio import atomic_write_text, json_dumps

__all__ = ["OUTPUT_NAMES", "write_outputs", "install"]

OUTPUT_NAMES = ("test1", "test2", "metrics.json", "report.md", "report.html")


def write_outputs(st: Study, root: str) -> None:
    """Write every output of the study into directory ``root`` (normally a temporary one)."""
    figures = {}
    for (test, v), (r, m, _) in st.runs.items():
        d = os.path.join(root, test, v)
        os.makedirs(d, exist_ok=True)
        r.to_csv(os.path.join(d, "trajectory.csv"))
        r.events_to_csv(os.path.join(d, "events.csv"))
        atomic_write_text(os.path.join(d, "metrics.json"), json_dumps(m, indent=1))
        figures[test, v] = make_figures(test, r, d, f"{test}, {v}")
    atomic_write_text(os.path.join(root, "metrics.json"), json_dumps(study_json(st), indent=1))
    doc = build_report(st, figures, root)
    atomic_write_text(os.path.join(root, "report.md"), doc.to_markdown())
    atomic_write_text(os.path.join(root, "report.html"), doc.to_html())


def install(tmp: str, out: str) -> None:
    """Move each output from ``tmp`` into ``out`` with a rename (other files in ``out`` stay)."""
    for name in OUTPUT_NAMES:
        src, dst = os.path.join(tmp, name), os.path.join(out, name)
        if os.path.isdir(src) and os.path.lexists(dst):
            old = os.path.join(tmp, f".old-{name}")
            os.rename(dst, old)
            os.rename(src, dst)
            shutil.rmtree(old) if os.path.isdir(old) else os.remove(old)
        else:
            os.replace(src, dst)
