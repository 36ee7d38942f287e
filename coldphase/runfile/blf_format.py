"""Vector's binary logging format (CANalyzer, CANoe, python-can's BLFWriter).

Read with python-can's ``can.BLFReader``, frames only (coldphase/runfile/canlog.py).
"""

from __future__ import annotations

from pathlib import Path

from coldphase.runfile.base import Recovered, RunData
from coldphase.runfile.canlog import not_recoverable, read_log

KIND = "BLF"


def read(path: Path) -> RunData:
    import can  # python-can's io package loads only for a log

    return read_log(path, KIND, lambda p: can.BLFReader(p))


def recover(path: Path, out: Path | None) -> Recovered:
    return not_recoverable(path, KIND)
