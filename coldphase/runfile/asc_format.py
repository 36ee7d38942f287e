"""Vector's ASCII log (CANalyzer, CANoe).

Read with python-can's ``can.ASCReader``, frames only (coldphase/runfile/canlog.py).
"""

from __future__ import annotations

from pathlib import Path

from coldphase.runfile.base import Recovered, RunData
from coldphase.runfile.canlog import not_recoverable, read_log

KIND = "ASC"


def read(path: Path) -> RunData:
    import can  # python-can's io package loads only for a log

    # absolute times (the log's start line + each offset): an ECU file in a second file is aligned on them
    return read_log(path, KIND, lambda p: can.ASCReader(p, relative_timestamp=False))


def recover(path: Path, out: Path | None) -> Recovered:
    return not_recoverable(path, KIND)
