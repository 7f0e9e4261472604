"""The module ``gearplay.apps.cli`` delegates ``gearplay paper`` to: :func:`main` of :mod:`gearplay.apps.paper.cli`.

Only the entry point lives here; the study itself is split by job across
the package (see :mod:`gearplay.apps.paper.cli`).
"""

from __future__ import annotations

import sys

from gearplay.apps.paper.cli import _parser, main

__all__ = ["main"]

if __name__ == "__main__":  # python -m gearplay.apps.paper.study --out DIR
    sys.exit(main(_parser().parse_args()))
