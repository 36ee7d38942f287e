"""``--cycle`` and ``--cycle-file``: which cycle a run drove, for the commands that find its phases.

Without either, the run's test sheet names it (``[test] cycle``). Loading waits for ``run()``:
the definitions read numpy, and ``--help`` stays light.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from coldphase.cycles import Cycle


def add_cycle_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--cycle", metavar="NAME",
                   help="the cycle driven: ftp75, wltc_3b, udds, hwfet, us06 (default: the test sheet's [test] cycle)")
    p.add_argument("--cycle-file", type=Path, metavar="CSV",
                   help="a cycle of your own: time_s, speed_kmh (or speed_mps, speed_mph) and optionally phase "
                        "columns (docs/cycles.md)")


def cycle_of(args: argparse.Namespace) -> Cycle | None:
    """The cycle the options name, or None (the test sheet's)."""
    from postproc.schedule import chosen_cycle

    return chosen_cycle(args.cycle, args.cycle_file)
