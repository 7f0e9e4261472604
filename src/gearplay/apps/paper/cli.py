"""``gearplay paper --out DIR``: an honest reproduction of the paper's section 5.

Runs Test 1 (x3d = 2 sin(2 pi t / 50)) and Test 2 (piecewise-constant x3d) of
Mohammed, Al-Samarraie & Jaber (2022) with the Table 2 plant, the Table 3
controller (lambda = 25, gamma = 100, atan smoothing), the Table 4 bounds and
T_L = 0.00035 sin(2 pi t / 50), from rest, for 100 s, in continuous time
(``ControllerConfig(sample_rate=0)``, the paper's MATLAB setting), for four
variants: plant contact model ``paper`` / ``rigid`` x controller reading
``literal`` / ``corrected`` (docs/errata.md). Then checks every quantitative
or checkable statement of section 5 against the simulation (the *claims
table*), with the numeric criteria of :mod:`gearplay.apps.paper.criteria`,
plus three checks of its own: 10 kHz sampled vs continuous control, atan vs
sign smoothing (the chattering claim) and the 16 corners of a +/-20 % box on
J_m, J_l, B_m, B_l (the robustness claim).

The package, one job per module: ``scenarios`` (the runs' set-up),
``criteria`` (thresholds, the paper's numbers, Finding), ``measure``
(reversals, traversals, first closure, sliding checks on a Result),
``claims`` (each claim with its criterion and evaluator), ``diagnosis``
(the "why" prose), ``runs`` (all simulations and the claims table),
``figures``, ``metrics_json``, ``report_doc`` (report.md/html), ``build``
(writing and installing the outputs), ``report`` (the Document model) and
this entry point.
"""

from __future__ import annotations

import math
import os
import shutil
import sys
import uuid

from gearplay.apps.paper.build import install, write_outputs
from gearplay.apps.paper.criteria import NOT_MEASURABLE, NOT_REPRODUCED, REPRODUCED
from gearplay.apps.paper.runs import count_verdicts, run_study
from gearplay.apps.paper.scenarios import PAPER_DURATION, VARIANTS

__all__ = ["main"]


def main(args) -> int:
    """``gearplay paper``: ``args.out`` (directory), ``args.duration`` (s or None = 100), ``args.quick``.

    Returns
    -------
    int
        0 on success, 2 for bad input (one line on stderr, nothing written),
        1 when a simulation fails (nothing half-written is left).
    """
    from gearplay.apps.cli import check_out_dir

    out = os.path.abspath(os.fspath(check_out_dir(args.out)))  # an empty --out is an error, not the cwd
    duration = PAPER_DURATION if getattr(args, "duration", None) is None else float(args.duration)
    quick = bool(getattr(args, "quick", False))
    if not (math.isfinite(duration) and duration > 0):
        print(f"gearplay paper: --duration must be > 0, got {duration}", file=sys.stderr)
        return 2
    os.makedirs(out, exist_ok=True)
    tmp = os.path.join(out, f".paper-tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}")
    os.mkdir(tmp)
    print(f"gearplay paper: Tests 1 and 2, {len(VARIANTS)} variants, {duration:g} s" + (" (--quick)" if quick else ""))
    try:
        st = run_study(duration, quick)
        write_outputs(st, tmp)
        install(tmp, out)
    except Exception as e:  # noqa: BLE001 - reported with a non-zero status; nothing half-written is left
        from gearplay.results.result import SimulationError

        if not isinstance(e, SimulationError):
            raise
        print(f"gearplay paper: {e}", file=sys.stderr)
        return 1
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    c = count_verdicts(st.claims)
    print(f"  claims: {c[REPRODUCED]} reproduced, {c[NOT_REPRODUCED]} not reproduced, {c[NOT_MEASURABLE]} not measurable")
    print(f"  report:  {os.path.join(out, 'report.html')} (and report.md)")
    print(f"  metrics: {os.path.join(out, 'metrics.json')}")
    print(f"  runs:    {os.path.join(out, 'test1')}/<variant>/, {os.path.join(out, 'test2')}/<variant>/ "
          f"(trajectory.csv, events.csv, metrics.json, figures); variants: {', '.join(VARIANTS)}")
    return 0


def _parser():
    import argparse

    p = argparse.ArgumentParser(prog="gearplay paper", description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="output directory (created; unrelated files in it are kept)")
    p.add_argument("--duration", type=float, default=None, help="run length [s] (default: the paper's 100 s)")
    p.add_argument("--quick", action="store_true", help="skip the 10 kHz, sign and corner runs")
    return p


if __name__ == "__main__":  # python -m gearplay.apps.paper.cli --out DIR
    sys.exit(main(_parser().parse_args()))
