"""``daq``: acquisition (record, simulate, recover)."""

from __future__ import annotations

import sys

from daq import commands
from coldphase.cli import run


def main(argv: list[str] | None = None) -> int:
    return run("daq", "Record CAN and XCP from a vehicle, or simulate one.", commands, argv)


if __name__ == "__main__":
    sys.exit(main())
