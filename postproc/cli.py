"""``postproc``: decode runs and explain the cold-phase fuel penalty."""

from __future__ import annotations

import sys

from coldphase.lean_imports import import_can_without_mf4
from coldphase.cli import run
from postproc import commands


def main(argv: list[str] | None = None) -> int:
    if argv is None:  # the `postproc` process itself: MF4 is read through asammdf's own API, never python-can's
        import_can_without_mf4()  # logger, so a report of an .mcap run does not import asammdf (0.25 s)
    return run("postproc", "Explain, effect by effect, why the cold phase burns more fuel.", commands, argv)


if __name__ == "__main__":
    sys.exit(main())
