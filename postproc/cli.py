"""``postproc``: decode runs and explain the cold-phase fuel penalty."""

from __future__ import annotations

import sys

from coldphase.cli import run
from postproc import commands


def main(argv: list[str] | None = None) -> int:
    return run("postproc", "Explain, effect by effect, why the cold phase burns more fuel.", commands, argv)


if __name__ == "__main__":
    sys.exit(main())
