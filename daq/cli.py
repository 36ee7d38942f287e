"""``daq``: acquisition (record, simulate, recover)."""

from __future__ import annotations

import sys

from daq import commands
from coldphase.lean_imports import import_can_without_mf4
from coldphase.cli import run


def main(argv: list[str] | None = None) -> int:
    if argv is None:  # the `daq` process itself: no caller in it may want python-can's MF4 logger
        import_can_without_mf4()
    return run("daq", "Record CAN and XCP from a vehicle, or simulate one.", commands, argv)


if __name__ == "__main__":
    sys.exit(main())
