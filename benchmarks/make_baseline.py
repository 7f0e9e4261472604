"""Regenerate ``baseline_original_engine.npz`` from the engine of a given git revision.

Copies ``src/gearplay`` to a temporary folder, replaces its ``engine.py`` by
the one of ``REV`` (default ea79029, the sampled engine before the fast
path), runs the two scenarios of ``check_baseline.py`` there in a fresh
interpreter (its own numba cache) and stores every 100th output row and the
event table::

    .venv/bin/python benchmarks/make_baseline.py [REV]
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

RUN = r"""
import sys
import numpy as np
sys.path.insert(0, {here!r})
from check_baseline import scenarios
from gearplay.sim.run import simulate
import gearplay
assert gearplay.__file__.startswith({tmp!r}), gearplay.__file__
out = {{}}
for name, sc in scenarios().items():
    r = simulate(sc)
    out[name + "_rows"] = r.data[::100]
    out[name + "_events"] = r.events_raw
np.savez_compressed({dest!r}, **out)
"""


def main() -> int:
    rev = sys.argv[1] if len(sys.argv) > 1 else "ea79029"
    engine = subprocess.run(["git", "show", f"{rev}:src/gearplay/engine.py"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    with tempfile.TemporaryDirectory(prefix="gearplay-baseline-") as tmp:
        pkg = os.path.join(tmp, "gearplay")
        shutil.copytree(os.path.join(ROOT, "src", "gearplay"), pkg, ignore=shutil.ignore_patterns("__pycache__"))
        with open(os.path.join(pkg, "engine.py"), "w") as fh:
            fh.write(engine)
        dest = os.path.join(HERE, "baseline_original_engine.npz")
        env = dict(os.environ, PYTHONPATH=tmp, NUMBA_CACHE_DIR=os.path.join(tmp, "numba-cache"))
        subprocess.run([sys.executable, "-c", RUN.format(here=HERE, tmp=tmp, dest=dest)], env=env, check=True)
    print(f"wrote {dest} from the engine of {rev}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
